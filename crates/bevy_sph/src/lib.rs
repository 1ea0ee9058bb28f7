//! # bevy_sph — SPH water for Bevy
//!
//! Add [`SphPlugins`], put components on entities, and water behaves. The simulation is the
//! [`core`] crate (`sph`), a Bevy-free SPH engine; this crate is a thin adapter around it:
//! sync colliders and emitters in, step in the fixed timestep, write statistics and render
//! data back. Particles live in the [`FluidParticles`] resource and are never entities.
//! Units are SI (m, s, kg/m³); shapes are given in the entity's local frame, scaled by its
//! transform.
//!
//! [`SphPlugins`] is the group; `SphPlugins::new(schedule)` hands one schedule (default
//! [`FixedUpdate`](bevy::app::FixedUpdate)) to every member:
//!
//! | plugin | what it does |
//! | --- | --- |
//! | [`SphPlugin`] | settings, effects, the fluid resource, the clock `Time<Sph>` (pause, single step, slow motion), the systems in [`SphSystems`]; scene files with `AssetPlugin` |
//! | [`SphDiagnosticsPlugin`] | particle count, step time, substeps, density error, time per effect in Bevy's `DiagnosticsStore` (in [`SphSystems::Writeback`]) |
//! | `SphRenderPlugin` (feature `render`) | every particle in one instanced draw, coloured by speed, density or pressure |
//!
//! | component / resource | meaning |
//! | --- | --- |
//! | [`SphCollider`] | a box, tank, sphere, cylinder, cup, plane or the entity's mesh; boundary particles or analytic; static or kinematic |
//! | [`SphColliderHierarchy`] | on a glTF scene root: colliders for the meshes it names, once the scene has spawned |
//! | [`FluidEmitter`] | a nozzle at the entity's transform, pouring along its forward axis |
//! | [`FluidKillVolume`] | removes the particles that enter it |
//! | [`SphSettings`], [`SphGravity`] | numerics, gravity |
//! | `Time<`[`Sph`]`>` ([`SphTime`]) | the fluid's clock: pause, single step, relative speed |
//! | [`SphEffects`] | the opt-in effects the fluid runs (viscosity, XSPH, surface tension and adhesion, vorticity confinement, boundary friction) |
//! | [`SphSettings::backend`], [`FluidParticles::backend`] | `cpu`, `gpu` or `auto`: where the fluid is stepped ([`gpu`]: Bevy's render device, asynchronous read-back, fall-back to the CPU) |
//! | [`SphSceneAsset`], [`LoadSphScene`] | a scene file (RON) through the `AssetServer`, and the message that applies it |
//!
//! ## Quick start
//!
//! ```no_run
//! use bevy::prelude::*;
//! use bevy_sph::prelude::*;
//!
//! fn main() {
//!     App::new()
//!         // 8 mm particles: the cup below is ten particles across
//!         .insert_resource(SphSettings { particle_radius: 0.008, ..default() })
//!         .add_plugins((DefaultPlugins, SphPlugins::default()))
//!         .add_systems(Startup, setup)
//!         .run();
//! }
//!
//! fn setup(mut commands: Commands) {
//!     // a cup of boundary particles, and a nozzle above it pointing down
//!     commands.spawn((SphCollider::cup(0.08, 0.12, 0.016), Transform::default()));
//!     commands.spawn((
//!         FluidEmitter { speed: 1.0, radius: 0.02, ..default() },
//!         Transform::from_xyz(0.0, 0.3, 0.0).looking_to(Vec3::NEG_Y, Vec3::X),
//!     ));
//!     commands.spawn((
//!         Camera3d::default(),
//!         // this camera draws the water (as a surface)
//!         FluidRender::default(),
//!         Transform::from_xyz(0.4, 0.4, 0.5).looking_at(Vec3::new(0.0, 0.1, 0.0), Vec3::Y),
//!     ));
//! }
//! ```
//!
//! ## Colliders
//!
//! An [`SphCollider`] is a core [`Shape`](sph::shape::Shape) (the vocabulary of scene files
//! too: local frame, metres, half extents) and two choices. [`ColliderRepresentation::BoundaryParticles`]
//! (the default) samples the surface into boundary particles (Akinci 2012) that take part in
//! the SPH sums: it holds water, and it is the only choice for a mesh.
//! [`ColliderRepresentation::Analytic`] ([`SphCollider::analytic`]) pushes out the particles
//! that enter the shape: cheaper and leakier, and the only choice for [`SphCollider::plane`].
//! [`SphCollider::from_mesh`] samples the triangles of the entity's own
//! [`Mesh3d`](bevy::prelude::Mesh3d) once the mesh has loaded. The boundary is resampled when
//! the shape, the entity's scale or the particle radius changes; moving it is cheap. The
//! plugin adds an [`SphColliderBody`] with the boundary's particle count.
//!
//! [`BoundaryMotion::Static`](sph::boundary::BoundaryMotion) (the default) never moves;
//! [`BoundaryMotion::Kinematic`](sph::boundary::BoundaryMotion)
//! ([`SphCollider::kinematic`]) follows its transform: move it like any entity. Its linear and
//! angular velocity are the change of its pose since the last step divided by the step; its
//! boundary particles travel from the old pose to the new one over the substeps and push the
//! fluid with that velocity. The pose is the entity's `Transform` composed with its
//! ancestors' *at the step*, not the `GlobalTransform` Bevy propagates later in `PostUpdate`:
//! a collider moved in the schedule before [`SphSystems::SyncColliders`] is where the step
//! puts it, with no lag (emitters and kill volumes likewise).
//!
//! ```
//! use bevy::prelude::*;
//! use bevy_sph::prelude::*;
//!
//! #[derive(Component)]
//! struct Sway;
//!
//! fn spawn(mut commands: Commands, mut meshes: ResMut<Assets<Mesh>>) {
//!     let cup = SphCollider::cup(0.08, 0.12, 0.016).kinematic();
//!     commands.spawn((Sway, cup, Transform::default()));
//!     let ball = SphCollider::sphere(0.05).analytic();
//!     commands.spawn((ball, Transform::from_xyz(0.3, 0.1, 0.0)));
//!     let ring = Mesh3d(meshes.add(Torus::new(0.04, 0.08)));
//!     commands.spawn((ring, SphCollider::from_mesh(), Transform::from_xyz(-0.3, 0.1, 0.0)));
//! }
//!
//! fn sway(time: Res<Time>, mut cups: Query<&mut Transform, With<Sway>>) {
//!     for mut transform in &mut cups {
//!         transform.translation.x = 0.05 * (2.0 * time.elapsed_secs()).sin();
//!     }
//! }
//! ```
//!
//! ## glTF scenes
//!
//! Put an [`SphColliderHierarchy`] beside the
//! [`WorldAssetRoot`](bevy::world_serialization::WorldAssetRoot) of a glTF scene. Once the
//! scene has spawned, each mesh whose node or mesh name is listed gets an
//! [`SphCollider::from_mesh`] (`SphColliderHierarchy::default()` takes every mesh; its
//! `representation` and `motion` apply to all). The component then removes itself and sends
//! [`SphCollidersReady`]; if the file fails to load, the error is logged and
//! [`SphColliderHierarchyFailed`] is sent instead.
//!
//! ```
//! use bevy::gltf::GltfAssetLabel;
//! use bevy::prelude::*;
//! use bevy::world_serialization::WorldAssetRoot;
//! use bevy_sph::prelude::*;
//!
//! fn spawn_cup(mut commands: Commands, assets: Res<AssetServer>) {
//!     let scene = assets.load(GltfAssetLabel::Scene(0).from_asset("models/cup.glb"));
//!     commands.spawn((WorldAssetRoot(scene), SphColliderHierarchy::named(["cup_body"])));
//! }
//!
//! fn report(
//!     mut ready: MessageReader<SphCollidersReady>,
//!     mut failed: MessageReader<SphColliderHierarchyFailed>,
//! ) {
//!     for m in ready.read() {
//!         info!("scene {}: {} colliders", m.root, m.colliders);
//!     }
//!     for m in failed.read() {
//!         error!("scene {}: {}", m.root, m.error);
//!     }
//! }
//! ```
//!
//! ## Emitters, kill volumes and the particle budget
//!
//! A [`FluidEmitter`] pours from a disc of `radius` at its entity along the forward axis
//! (local −Z) at `speed`: `rate: None` is a full stream at rest density, `Some(n)` at most n
//! particles per second. A [`FluidKillVolume`] removes the particles in an axis-aligned box
//! around its entity (scaled; rotation ignored), and so does leaving the domain box
//! ([`SphSettings::domain`]). Emission stops at [`SphSettings::max_particles`] and resumes
//! as particles are removed. [`FluidParticles::world_mut`] adds fluid directly (`fill_block`,
//! `add_particles`), within the same budget.
//!
//! ```
//! use bevy::prelude::*;
//! use bevy_sph::core::emitter::FluidBlock;
//! use bevy_sph::prelude::*;
//!
//! fn spawn(mut commands: Commands, mut fluid: ResMut<FluidParticles>) {
//!     commands.spawn((
//!         FluidEmitter { rate: Some(2000.0), speed: 1.5, radius: 0.02, ..default() },
//!         Transform::from_xyz(0.0, 0.5, 0.0).looking_to(Vec3::NEG_Y, Vec3::X),
//!     ));
//!     let drain = FluidKillVolume { half_extents: Vec3::new(2.0, 0.1, 2.0) };
//!     commands.spawn((drain, Transform::from_xyz(0.0, -1.0, 0.0)));
//!     let (min, max) = (Vec3::splat(-0.1), Vec3::splat(0.1));
//!     fluid.world_mut().fill_block(&FluidBlock { min, max, velocity: Vec3::ZERO });
//! }
//! ```
//!
//! ## Settings
//!
//! [`SphSettings`] holds the numerics: the solver (the core's [`SolverSettings`](crate::core::settings::SolverSettings): DFSPH, the default, is
//! incompressible to `max_density_error_pct`; `Wcsph` and `Muller2003` are compressible), the
//! kernel, particle radius, viscosity, budget and time-step mode; [`SphGravity`] the gravity.
//! Changes apply at the next fixed step. The fluid is built from the settings present when the
//! plugin is added, so insert them first if a startup system fills fluid. Refused values (see
//! [`SphSettings::validate`]) leave the old ones in force, log a warning and stay in
//! [`FluidParticles::settings_error`] until fixed. The particle radius fixes the particles'
//! mass, so it applies on reset: at the fixed step after [`FluidParticles::clear_fluid`].
//!
//! Fixed steps are split into substeps. [`TimeStepMode::Cfl`] (the default) takes the largest
//! substep the stability bounds allow, clamped to `dt_min..=dt_max`; [`TimeStepMode::Fixed`]
//! substeps are split when they exceed them (at `cfl` = 0.5 for the fastest speed,
//! `sph::world::FIXED_SPLIT_CFL`, and 1 for the speed of sound). The bounds
//! ([`StepLimits`](crate::core::world::StepLimits)) are CFL, `cfl` · 2r over the fastest speed
//! (and over the speed of sound for WCSPH), and explicit viscosity, dt ≤ 0.1 (2r)²/ν;
//! [`FrameStats::viscosity_limited`] counts the substeps the latter shrank. At millimetre
//! radii the default ν = 0.01 m²/s forces tiny substeps: use ν ≈ 1e-3 m²/s. Past
//! `max_substeps` per fixed step the remaining time is dropped.
//!
//! `max_separation_speed` (10 m/s by default, `f32::INFINITY` for off) keeps fluid spawned into
//! a collider from exploding: the pressure solve may not make a particle faster than that (see
//! [`sph::guards`](crate::core::guards)); [`FrameStats::pressure_clamped`] counts what it
//! scaled back. For the compressible solvers [`FrameStats::too_soft`] counts substeps whose
//! flow outran a tenth of the speed of sound: raise the stiffness, or walls may leak.
//!
//! [`FrameStats::viscosity_limited`]: crate::core::stats::FrameStats::viscosity_limited
//! [`FrameStats::pressure_clamped`]: crate::core::stats::FrameStats::pressure_clamped
//! [`FrameStats::too_soft`]: crate::core::stats::FrameStats::too_soft
//!
//! ```
//! use bevy::prelude::*;
//! use bevy_sph::core::settings::SolverSettings;
//! use bevy_sph::{TimeStepMode, prelude::*};
//!
//! let settings = SphSettings {
//!     // the core's solver settings: DFSPH at 0.05 % mean density error
//!     solver: SolverSettings::dfsph(0.05),
//!     particle_radius: 0.004,
//!     kinematic_viscosity: 1.0e-3,
//!     time_step: TimeStepMode::Cfl { cfl: 0.4, dt_min: 1.0e-5, dt_max: 2.0e-3 },
//!     max_particles: 50_000,
//!     ..default()
//! };
//! let moon = SphGravity(Vec3::new(0.0, -1.62, 0.0));
//! assert!(settings.validate(moon.0).is_ok());
//! App::new().insert_resource(settings).insert_resource(moon);
//!
//! fn refine(mut settings: ResMut<SphSettings>, mut fluid: ResMut<FluidParticles>) {
//!     settings.particle_radius = 0.003;
//!     fluid.clear_fluid(); // the new radius applies at the next fixed step
//! }
//! fn check(fluid: Res<FluidParticles>) {
//!     if let Some(why) = fluid.settings_error() {
//!         warn!("settings refused: {why}");
//!     }
//! }
//! ```
//!
//! ## Effects
//!
//! Pressure and gravity always act; everything else is declared, and what is not declared
//! costs nothing (no pass over the particles, no buffer, no system). [`SphEffects`] lists the
//! effects (the core's [`EffectSpec`]); a game that declares nothing gets
//! [`SphEffects::game_water`] (viscosity, surface tension with adhesion, wall friction), which
//! [`SphPlugin::with_effects`] or [`SphPlugin::without_effects`] replace. Declare more with
//! [`SphPlugin::with_effect`] or edit the resource at run time; a program's own forces are
//! [`CustomForce`](crate::core::effects::custom::CustomForce)s added to the world. Changes
//! apply at the next fixed step, a list that does not validate is refused whole (the effects in force stay, the reason
//! is in [`FluidParticles::effects_error`]). At most one bulk viscosity (`Viscosity` or
//! `ImplicitViscosity`) may be declared, and one that is replaces the settings' `viscosity`
//! (which is shorthand for a `Viscosity` effect). Each effect's time per fixed step is in
//! `last_frame().times.effect_ms` and, for the effects that run, in the diagnostic
//! [`diagnostics::effect_ms`]; `world().effect_memory_bytes()` is what their buffers hold.
//!
//! ```
//! use bevy::prelude::*;
//! use bevy_sph::core::effects::EffectKind;
//! use bevy_sph::{EffectSpec, ViscosityModel, prelude::*};
//!
//! // a viscosity and surface tension only (the default game water also has wall friction)
//! let plugin = SphPlugin::default()
//!     .without_effects()
//!     .with_effect(EffectSpec::Viscosity { model: ViscosityModel::Standard, kinematic_viscosity: 1e-3 })
//!     .with_effect(EffectSpec::SurfaceTension { surface_tension: 0.0728, adhesion: 0.5 });
//! let mut app = App::new();
//! app.add_plugins((MinimalPlugins, plugin));
//! app.update();
//! let world = app.world().resource::<FluidParticles>().world();
//! assert_eq!(world.effects().len(), 2);
//! assert_eq!(world.base_viscosity(), None, "the declared viscosity replaces the settings'");
//!
//! // at run time: stronger adhesion, and no surface tension at all
//! fn wetter(mut effects: ResMut<SphEffects>) {
//!     effects.set(EffectSpec::SurfaceTension { surface_tension: 0.0728, adhesion: 2.0 });
//! }
//! fn dry(mut effects: ResMut<SphEffects>, fluid: Res<FluidParticles>) {
//!     effects.remove(EffectKind::SurfaceTension);
//!     if let Some(why) = fluid.effects_error() {
//!         warn!("effects refused: {why}");
//!     }
//! }
//! ```
//!
//! ## Scene files
//!
//! With `AssetPlugin`, a scene file (the core's [`Scene`](crate::core::scene::Scene) in RON,
//! as in `assets/scenes/*.ron`) loads as an [`SphSceneAsset`]; the loader parses it, checks
//! every field and builds its world off the main thread. [`LoadSphScene`] replaces the fluid by
//! the file's once it has loaded: particles, settings, gravity, effects, boundaries, colliders,
//! emitters and kill volumes (collider, emitter and kill-volume entities stay). A file that is
//! refused (malformed, or a negative radius, a zero density, a NaN, a billion particles) changes
//! nothing: [`SphSceneFailed`] and [`FluidParticles::scene_error`] name the file and the field.
//! A reloaded file is applied again if it is valid; a broken edit keeps the last good scene.
//!
//! ```no_run
//! use bevy::prelude::*;
//! use bevy_sph::prelude::*;
//!
//! fn open(assets: Res<AssetServer>, mut load: MessageWriter<LoadSphScene>) {
//!     load.write(LoadSphScene(assets.load::<SphSceneAsset>("scenes/honey.ron")));
//! }
//! fn report(mut failed: MessageReader<SphSceneFailed>) {
//!     for f in failed.read() {
//!         error!("{}", f.error); // "scenes/honey.ron: `settings.particle_radius`: …"
//!     }
//! }
//! App::new()
//!     .add_plugins((DefaultPlugins, SphPlugins::default()))
//!     .add_systems(Startup, open)
//!     .add_systems(Update, report)
//!     .run();
//! ```
//!
//! ## Stepping and scheduling
//!
//! The fluid keeps its own clock, `Time<`[`Sph`]`>`: [`SphTime::toggle_pause`] pauses it,
//! [`SphTime::step_once`] takes single steps while paused, [`SphTime::set_relative_speed`]
//! slows it down; its `elapsed()` is the simulated time. [`SphPlugins::new`] runs every
//! member in another schedule; each run advances the fluid by that schedule's delta time.
//! Order your systems against [`SphSystems`], chained `First` → `Prepare` → `SyncColliders` →
//! `Emit` → `Step` → `Writeback` → `Last`: before `SyncColliders` to move colliders and
//! emitters for this step, after `Step` to read its result.
//!
//! ```no_run
//! use bevy::prelude::*;
//! use bevy_sph::prelude::*;
//!
//! fn keys(keys: Res<ButtonInput<KeyCode>>, mut clock: ResMut<Time<Sph>>) {
//!     if keys.just_pressed(KeyCode::Space) {
//!         clock.toggle_pause();
//!     }
//! }
//! fn steer(emitters: Query<&mut FluidEmitter>) {}
//! fn measure(fluid: Res<FluidParticles>) {}
//!
//! App::new()
//!     // one fluid step per frame instead of per fixed step
//!     .add_plugins((DefaultPlugins, SphPlugins::new(Update)))
//!     .add_systems(Update, (keys, steer.before(SphSystems::SyncColliders)))
//!     .add_systems(Update, measure.after(SphSystems::Step))
//!     .run();
//! ```
//!
//! ## Reading the fluid
//!
//! [`FluidParticles::world`] is the core's [`FluidWorld`](crate::core::world::FluidWorld):
//! `positions()`, `velocities()`, and from the last step `densities()` (ρ/ρ0) and
//! `pressures()` (Pa), one entry per particle. [`FluidParticles::last_frame`] has the
//! statistics of the last fixed step: substeps and their sizes, phase times, pressure
//! iterations, the last substep's density error. [`SphDiagnosticsPlugin`] records them in
//! Bevy's `DiagnosticsStore` under the paths in [`diagnostics`]: `sph/particles`,
//! `sph/step_ms`, `sph/substeps`, `sph/density_error_pct`, `sph/pressure_iterations`.
//!
//! ```
//! use bevy::diagnostic::DiagnosticsStore;
//! use bevy::prelude::*;
//! use bevy_sph::{diagnostics, prelude::*};
//!
//! fn in_cup(fluid: Res<FluidParticles>) {
//!     let world = fluid.world();
//!     let inside = world.positions().iter().filter(|p| p.y > 0.0 && p.xz().length() < 0.08);
//!     let fastest = world.velocities().iter().map(|v| v.length()).fold(0.0, f32::max);
//!     let (n, substeps) = (inside.count(), fluid.last_frame().substeps);
//!     info!("{n} particles in the cup, {fastest:.2} m/s at most, {substeps} substeps");
//! }
//! fn step_time(store: Res<DiagnosticsStore>) {
//!     if let Some(ms) = store.get(&diagnostics::STEP_MS).and_then(|d| d.smoothed()) {
//!         info!("fluid step: {ms:.1} ms");
//!     }
//! }
//! ```
//!
//! ## Rendering
//!
//! With the `render` feature, `SphRenderPlugin` draws the fluid into every camera that has a
//! `FluidRender` component; a camera without one draws no fluid and is left untouched.
//! `FluidRender::mode` is `FluidRenderMode::Surface` (the default: a smoothed, transparent
//! screen-space water surface, set up by `FluidSurface`) or `FluidRenderMode::Particles`
//! (every particle as a shaded sphere, for debugging). `SphRenderSettings` chooses what the
//! particle colour shows (`ParticleColorMode::Speed`, `Density` or `Pressure`, each over its
//! own range), the drawn size (`radius_scale`) and whether the fluid is drawn at all
//! (`visible`). To draw the fluid your own way, disable the plugin and read
//! [`FluidParticles`].
//!
//! ```no_run
//! use bevy::prelude::*;
//! use bevy_sph::prelude::*;
//!
//! let colours = SphRenderSettings { color_mode: ParticleColorMode::Density, ..default() };
//! App::new().add_plugins((DefaultPlugins, SphPlugins::default())).insert_resource(colours).run();
//! // or without particle rendering
//! App::new().add_plugins((DefaultPlugins, SphPlugins::default().build().disable::<SphRenderPlugin>()));
//! ```
//!
//! ## Headless
//!
//! Without a window (servers, tests) use [`MinimalPlugins`](bevy::MinimalPlugins) and leave the
//! render plugin out; add `TransformPlugin` if things move. Shapes need nothing else; mesh and
//! glTF colliders also need `AssetPlugin`, `MeshPlugin`, `WorldSerializationPlugin` and
//! `GltfPlugin`. Fixed steps follow the clock, so a test drives it by hand:
//!
//! ```
//! use bevy::{prelude::*, time::TimeUpdateStrategy};
//! use bevy_sph::{core::emitter::FluidBlock, prelude::*};
//! use std::time::Duration;
//!
//! let mut app = App::new();
//! let tick = TimeUpdateStrategy::ManualDuration(Duration::from_secs_f64(1.0 / 60.0));
//! app.insert_resource(SphSettings { particle_radius: 0.02, ..default() })
//!     .add_plugins((MinimalPlugins, TransformPlugin))
//!     .add_plugins(SphPlugins::default().build().disable::<SphRenderPlugin>())
//!     .insert_resource(tick);
//! app.world_mut().spawn((SphCollider::tank(Vec3::splat(0.2), 0.04), Transform::default()));
//! let (min, max) = (Vec3::splat(-0.18), Vec3::new(0.18, 0.0, 0.18));
//! let mut fluid = app.world_mut().resource_mut::<FluidParticles>();
//! let n = fluid.world_mut().fill_block(&FluidBlock { min, max, velocity: Vec3::ZERO });
//! for _ in 0..30 {
//!     app.update();
//! }
//! let fluid = app.world().resource::<FluidParticles>();
//! assert!(fluid.len() == n && fluid.last_frame().substeps > 0);
//! assert!(fluid.world().positions().iter().all(|p| p.y > -0.25), "the tank holds it");
//! ```

pub mod clock;
pub mod collider;
pub mod diagnostics;
pub mod effects;
pub mod emitter;
pub mod fluid;
pub mod gpu;
mod plugin;
#[cfg(feature = "render")]
pub mod render;
pub mod scene_file;
pub mod settings;

pub use clock::{Sph, SphTime};
pub use collider::{
    ColliderRepresentation, SphCollider, SphColliderBody, SphColliderHierarchy,
    SphColliderHierarchyFailed, SphCollidersReady,
};
pub use diagnostics::SphDiagnosticsPlugin;
pub use effects::SphEffects;
pub use emitter::{FluidEmitter, FluidKillVolume};
pub use fluid::FluidParticles;
pub use gpu::SphBackendStatus;
pub use plugin::{SphPlugin, SphPlugins, SphSystems};
#[cfg(feature = "render")]
pub use render::{
    FluidRender, FluidRenderMode, FluidSurface, ParticleColorMode, SphRenderPlugin,
    SphRenderSettings,
};
pub use scene_file::{LoadSphScene, SphSceneAsset, SphSceneFailed, SphSceneFile, SphSceneLoaded};
pub use settings::{
    Backend, KernelKind, SolverKind, SphGravity, SphSettings, TimeStepMode, ViscosityModel,
};
/// One opt-in effect and its parameters: the core's `sph::effects::EffectSpec`.
pub use sph::effects::EffectSpec;

/// The Bevy-free SPH core.
pub use sph as core;

/// Everything a game needs.
pub mod prelude {
    pub use crate::{
        ColliderRepresentation, EffectSpec, FluidEmitter, FluidKillVolume, FluidParticles,
        LoadSphScene, SolverKind, Sph, SphCollider, SphColliderHierarchy,
        SphColliderHierarchyFailed, SphCollidersReady, SphEffects, SphGravity, SphPlugin,
        SphPlugins, SphSceneAsset, SphSceneFailed, SphSceneLoaded, SphSettings, SphSystems,
        SphTime,
    };
    #[cfg(feature = "render")]
    pub use crate::{
        FluidRender, FluidRenderMode, FluidSurface, ParticleColorMode, SphRenderPlugin,
        SphRenderSettings,
    };
    pub use sph::boundary::BoundaryMotion;
    pub use sph::error::ValidationError;
    pub use sph::shape::Shape;
}
