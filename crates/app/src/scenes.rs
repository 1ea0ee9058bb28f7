//! The two scenes: `teapot` (water poured from a teapot into a cup on a table in a small room)
//! and `box` (the report's `SPH_FLUID`: a block of water in a small closed box, for turning
//! gravity). Loading a scene despawns the previous one and starts a fresh fluid world.

use bevy::gltf::GltfAssetLabel;
use bevy::prelude::*;
use bevy::world_serialization::{WorldAssetRoot, WorldInstanceReady};
use bevy_sph::core::emitter::FluidBlock;
use bevy_sph::core::settings::{Aabb, SolverSettings};
use bevy_sph::prelude::*;
use bevy_sph::{EffectSpec, TimeStepMode, ViscosityModel};

/// Which scene.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Reflect)]
pub enum SceneKind {
    /// Water poured from a teapot into a cup (the default).
    #[default]
    Teapot,
    /// A block of water in a small closed box.
    Box,
}

impl SceneKind {
    /// Its command-line name.
    pub fn name(self) -> &'static str {
        match self {
            SceneKind::Teapot => "teapot",
            SceneKind::Box => "box",
        }
    }

    /// From a command-line name.
    pub fn parse(s: &str) -> Option<Self> {
        match s.to_ascii_lowercase().as_str() {
            "teapot" | "tea_pot" => Some(SceneKind::Teapot),
            "box" | "sph_fluid" => Some(SceneKind::Box),
            _ => None,
        }
    }
}

/// Ask for a scene to be (re)loaded.
#[derive(Message, Debug, Clone, Copy, PartialEq, Eq)]
pub struct LoadScene {
    /// The scene.
    pub kind: SceneKind,
    /// Keep the current [`SphSettings`] (a reset) instead of the scene's own.
    pub keep_settings: bool,
}

/// The scene on screen.
#[derive(Resource, Debug, Clone, PartialEq)]
pub struct ActiveScene {
    /// Which one.
    pub kind: SceneKind,
    /// How many loads so far (resets included).
    pub loads: u32,
}

/// Command-line choices that every scene load applies.
#[derive(Resource, Debug, Clone, Default, PartialEq)]
pub struct SceneOverrides {
    /// Particle budget.
    pub particles: Option<usize>,
    /// Pressure solver.
    pub solver: Option<SolverKind>,
    /// Where the fluid is stepped (`--backend`).
    pub backend: Option<bevy_sph::Backend>,
    /// A scene file (an asset path) whose fluid, settings and effects replace the scene's at
    /// the first load and at every reset (R); opening a scene (1, 2) drops it.
    pub scene_file: Option<String>,
}

/// The scene file of [`SceneOverrides::scene_file`], while it is in use.
#[derive(Resource, Debug, Default, Clone)]
pub struct SceneFile(pub Option<Handle<SphSceneAsset>>);

/// Checks a scene file before the app starts: reads, parses, validates and builds it.
pub fn check_scene_file(path: &std::path::Path) -> Result<(), String> {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| format!("{name}: cannot read: {e}"))?;
    SphSceneAsset::from_ron(&text, &name)
        .map(|_| ())
        .map_err(|e| e.to_string())
}

/// A particle radius chosen in the inspector, applied by the next reset.
#[derive(Resource, Debug, Clone, Copy, Default, PartialEq)]
pub struct PendingRadius(pub Option<f32>);

/// Marks what belongs to the current scene (despawned on the next load).
#[derive(Component, Debug, Default)]
pub struct SceneEntity;

/// The teapot's spout emitter.
#[derive(Component, Debug, Default)]
pub struct SpoutEmitter;

/// Where the camera starts in a scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraHome {
    /// Point looked at.
    pub focus: Vec3,
    /// Distance from it (m).
    pub distance: f32,
    /// Turn about +Y (rad).
    pub yaw: f32,
    /// Elevation (rad, negative looks down).
    pub pitch: f32,
}

/// The cup on the table: its inner floor (the glb's origin) is here.
pub const CUP_POSITION: Vec3 = Vec3::new(0.0, 0.762, 0.0);
/// The teapot's tilt about −Z… (rad): the spout points down into the cup.
pub const TEAPOT_TILT: f32 = 1.05;
/// Where the spout opening is, in the scene.
pub const SPOUT_TIP: Vec3 = Vec3::new(-0.05, 0.95, 0.0);
/// The spout opening in the teapot model's own frame (upright, spout toward +X), as
/// `assetgen::teapot_spout_tip()` computes it; a test checks they agree.
pub const SPOUT_TIP_LOCAL: Vec3 = Vec3::new(0.180, 0.132, 0.0);
/// Inner radius of the spout opening (m): `assetgen::TEAPOT_SPOUT_INNER_RADIUS`.
pub const SPOUT_RADIUS: f32 = 0.006;
/// Speed of the water leaving the spout (m/s).
pub const SPOUT_SPEED: f32 = 0.5;

/// The teapot's transform: tilted by [`TEAPOT_TILT`], its spout opening at [`SPOUT_TIP`].
pub fn teapot_transform() -> Transform {
    let rotation = Quat::from_rotation_z(-TEAPOT_TILT);
    Transform::from_translation(SPOUT_TIP - rotation * SPOUT_TIP_LOCAL).with_rotation(rotation)
}

/// Inside of the small box (m, centred at the origin, floor at y = −half).
pub const BOX_HALF: Vec3 = Vec3::new(0.2, 0.2, 0.2);

/// A scene's own settings (before [`SceneOverrides`]).
pub fn scene_settings(kind: SceneKind) -> SphSettings {
    match kind {
        SceneKind::Teapot => SphSettings {
            // 8000 particles of 5 mm fill about 0.75 of the 1.36 l cup
            particle_radius: 0.0025,
            max_particles: 8000,
            // the viscosity is declared in `scene_effects`
            viscosity: ViscosityModel::None,
            solver: SolverSettings::dfsph(0.05),
            time_step: TimeStepMode::Cfl {
                cfl: 0.4,
                dt_min: 1.0e-5,
                dt_max: 4.0e-3,
            },
            // water that falls off the table is recycled
            domain: Aabb::new(Vec3::new(-2.5, 0.6, -2.5), Vec3::new(2.5, 3.0, 2.5)),
            max_substeps: 40,
            ..default()
        },
        SceneKind::Box => SphSettings {
            particle_radius: 0.008,
            max_particles: 8000,
            // the viscosity is declared in `scene_effects`
            viscosity: ViscosityModel::None,
            solver: SolverSettings::dfsph(0.05),
            time_step: TimeStepMode::Cfl {
                cfl: 0.4,
                dt_min: 1.0e-5,
                dt_max: 5.0e-3,
            },
            domain: Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0)),
            max_substeps: 40,
            ..default()
        },
    }
}

/// The effects a scene declares, and no more (what is not declared costs nothing).
pub fn scene_effects(kind: SceneKind) -> SphEffects {
    match kind {
        // the plugin's game water (sph::effects::EffectSpec::GAME_WATER): viscosity
        // ν = 10⁻³ m²/s (its step bound 0.1 (2r)²/ν = 2.5 ms stays above the stream's CFL
        // step), water's σ with the adhesion of docs/effects.md (the stream holds together and
        // wets the cup) and wall friction at ν_b = ν (the same step bound)
        SceneKind::Teapot => SphEffects::game_water(),
        // the report's box: explicit viscosity only
        SceneKind::Box => SphEffects::new([EffectSpec::Viscosity {
            model: ViscosityModel::Standard,
            kinematic_viscosity: 2.0e-3,
        }]),
    }
}

/// A scene's settings with the command-line overrides applied.
pub fn settings_for(kind: SceneKind, overrides: &SceneOverrides) -> SphSettings {
    let mut s = scene_settings(kind);
    if let Some(n) = overrides.particles {
        s.max_particles = n;
    }
    if let Some(solver) = overrides.solver {
        s.set_solver_kind(solver);
    }
    if let Some(backend) = overrides.backend {
        s.backend = backend;
    }
    s
}

/// Where the camera starts.
pub fn camera_home(kind: SceneKind) -> CameraHome {
    match kind {
        // from above the cup's rim, so the water in it shows while it fills
        SceneKind::Teapot => CameraHome {
            focus: Vec3::new(-0.06, 0.84, 0.0),
            distance: 0.8,
            yaw: 0.3,
            pitch: -0.62,
        },
        SceneKind::Box => CameraHome {
            focus: Vec3::new(0.0, -0.05, 0.0),
            distance: 1.05,
            yaw: 0.6,
            pitch: -0.4,
        },
    }
}

/// The block of water the box starts with.
pub fn box_block() -> FluidBlock {
    FluidBlock {
        min: Vec3::new(-0.19, -0.19, -0.19),
        max: Vec3::new(0.0, 0.12, 0.19),
        velocity: Vec3::ZERO,
    }
}

/// Loads scenes on [`LoadScene`].
pub struct ScenesPlugin {
    /// The first scene.
    pub initial: SceneKind,
    /// Command-line overrides.
    pub overrides: SceneOverrides,
}

impl Plugin for ScenesPlugin {
    fn build(&self, app: &mut App) {
        let settings = settings_for(self.initial, &self.overrides);
        app.add_message::<LoadScene>()
            .insert_resource(self.overrides.clone())
            .init_resource::<PendingRadius>()
            .init_resource::<SceneFile>()
            .insert_resource(settings)
            .insert_resource(scene_effects(self.initial))
            .insert_resource(ActiveScene {
                kind: self.initial,
                loads: 0,
            })
            .add_observer(attach_spout_emitter);
        let initial = self.initial;
        let file = self.overrides.scene_file.clone();
        app.add_systems(
            Startup,
            move |mut w: MessageWriter<LoadScene>,
                  assets: Option<Res<AssetServer>>,
                  mut scene_file: ResMut<SceneFile>| {
                if let (Some(path), Some(assets)) = (&file, assets) {
                    scene_file.0 = Some(assets.load::<SphSceneAsset>(path.clone()));
                }
                w.write(LoadScene {
                    kind: initial,
                    keep_settings: false,
                });
            },
        )
        .add_systems(Update, (load_scene, report_scene_files).chain());
    }
}

#[allow(clippy::too_many_arguments)]
fn load_scene(
    mut commands: Commands,
    mut requests: MessageReader<LoadScene>,
    old: Query<Entity, With<SceneEntity>>,
    current: Res<SphSettings>,
    overrides: Res<SceneOverrides>,
    mut pending_radius: ResMut<PendingRadius>,
    mut active: ResMut<ActiveScene>,
    (mut scene_file, mut apply_file): (ResMut<SceneFile>, MessageWriter<LoadSphScene>),
    assets: Res<AssetServer>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<StandardMaterial>>,
) {
    let Some(&request) = requests.read().last() else {
        return;
    };
    for e in &old {
        commands.entity(e).despawn();
    }
    let settings = if request.keep_settings {
        let mut s = current.clone();
        if let Some(r) = pending_radius.0.take() {
            s.particle_radius = r;
        }
        s
    } else {
        pending_radius.0 = None;
        settings_for(request.kind, &overrides)
    };
    let gravity = SphGravity::default();
    let (settings, mut fluid) = match FluidParticles::new(settings.to_core(gravity.0)) {
        Ok(f) => (settings, f),
        Err(e) => {
            error!("teapot: the scene's settings are refused ({e}); using its defaults");
            let s = settings_for(request.kind, &overrides);
            let f = FluidParticles::new(s.to_core(gravity.0)).expect("scene defaults are valid");
            (s, f)
        }
    };
    if settings.guards().validate("").is_ok() {
        fluid.world_mut().guards = settings.guards();
    }
    if request.kind == SceneKind::Box {
        fluid.world_mut().fill_block(&box_block());
    }
    commands.insert_resource(fluid);
    if settings != *current {
        commands.insert_resource(settings);
    }
    commands.insert_resource(gravity);
    // a load or a reset restores the scene's declared effects
    commands.insert_resource(scene_effects(request.kind));
    active.kind = request.kind;
    active.loads += 1;
    match request.kind {
        SceneKind::Teapot => spawn_teapot_scene(&mut commands, &assets),
        SceneKind::Box => spawn_box_scene(&mut commands, &mut meshes, &mut materials),
    }
    spawn_lights(&mut commands, request.kind);
    info!("teapot: scene {} loaded", request.kind.name());
    // the scene file replaces the fluid at the first load and at a reset
    if active.loads > 1 && !request.keep_settings {
        scene_file.0 = None;
    }
    if let Some(handle) = &scene_file.0 {
        apply_file.write(LoadSphScene(handle.clone()));
    }
}

/// Logs applied scene files (and makes the inspector re-read the settings), prints refused
/// ones.
fn report_scene_files(
    mut loaded: MessageReader<SphSceneLoaded>,
    mut failed: MessageReader<SphSceneFailed>,
    mut active: ResMut<ActiveScene>,
) {
    for l in loaded.read() {
        info!("teapot: scene file {} ({} particles)", l.path, l.particles);
        active.set_changed();
    }
    for f in failed.read() {
        eprintln!("teapot: scene file refused, the scene stays: {}", f.error);
    }
}

fn gltf(assets: &AssetServer, path: &'static str) -> WorldAssetRoot {
    WorldAssetRoot(assets.load(GltfAssetLabel::Scene(0).from_asset(path)))
}

fn spawn_teapot_scene(commands: &mut Commands, assets: &AssetServer) {
    commands.spawn((
        SceneEntity,
        Name::new("room"),
        gltf(assets, "models/room.glb"),
    ));
    commands.spawn((
        SceneEntity,
        Name::new("table"),
        gltf(assets, "models/table.glb"),
        SphColliderHierarchy::named(["table_top"]),
    ));
    commands.spawn((
        SceneEntity,
        Name::new("cup"),
        gltf(assets, "models/cup.glb"),
        Transform::from_translation(CUP_POSITION),
        SphColliderHierarchy::named(["cup_body"]),
    ));
    commands.spawn((
        SceneEntity,
        Name::new("teapot"),
        gltf(assets, "models/teapot.glb"),
        teapot_transform(),
        TeapotRoot,
    ));
}

/// The teapot's scene root.
#[derive(Component, Debug, Default)]
pub struct TeapotRoot;

/// Once the teapot has spawned, its `spout_tip` node becomes the emitter.
fn attach_spout_emitter(
    ready: On<WorldInstanceReady>,
    roots: Query<(), With<TeapotRoot>>,
    children: Query<&Children>,
    names: Query<&Name>,
    mut commands: Commands,
) {
    let root = ready.entity;
    if roots.get(root).is_err() {
        return;
    }
    let tip = children
        .iter_descendants(root)
        .find(|&e| names.get(e).is_ok_and(|n| n.as_str() == "spout_tip"));
    match tip {
        Some(tip) => {
            commands.entity(tip).insert((
                SpoutEmitter,
                FluidEmitter {
                    rate: None,
                    speed: SPOUT_SPEED,
                    radius: SPOUT_RADIUS,
                    enabled: true,
                },
            ));
        }
        None => error!("teapot: models/teapot.glb has no node named spout_tip: no water"),
    }
}

fn spawn_box_scene(
    commands: &mut Commands,
    meshes: &mut Assets<Mesh>,
    materials: &mut Assets<StandardMaterial>,
) {
    let h = BOX_HALF;
    let wall = 0.016;
    commands.spawn((
        SceneEntity,
        Name::new("box"),
        Transform::default(),
        Visibility::default(),
        SphCollider::tank(h, wall),
    ));
    // the box drawn as a frame of 12 edges and a floor
    let edge = materials.add(StandardMaterial {
        base_color: Color::srgb(0.75, 0.75, 0.78),
        metallic: 0.6,
        perceptual_roughness: 0.35,
        ..default()
    });
    let t = 0.006;
    for axis in 0..3 {
        for (a, b) in [(-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0)] {
            let mut size = Vec3::splat(t);
            size[axis] = 2.0 * h[axis] + 2.0 * t;
            let mut at = Vec3::ZERO;
            let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
            at[u] = a * (h[u] + t / 2.0);
            at[v] = b * (h[v] + t / 2.0);
            commands.spawn((
                SceneEntity,
                Mesh3d(meshes.add(Cuboid::from_size(size))),
                MeshMaterial3d(edge.clone()),
                Transform::from_translation(at),
            ));
        }
    }
    commands.spawn((
        SceneEntity,
        Mesh3d(meshes.add(Cuboid::new(2.0 * h.x, 0.004, 2.0 * h.z))),
        MeshMaterial3d(materials.add(Color::srgb(0.32, 0.34, 0.38))),
        Transform::from_xyz(0.0, -h.y - 0.002, 0.0),
    ));
    commands.spawn((
        SceneEntity,
        Mesh3d(meshes.add(Cuboid::new(3.0, 0.02, 3.0))),
        MeshMaterial3d(materials.add(Color::srgb(0.2, 0.21, 0.23))),
        Transform::from_xyz(0.0, -h.y - 0.3, 0.0),
    ));
}

fn spawn_lights(commands: &mut Commands, kind: SceneKind) {
    let (sun, at) = match kind {
        SceneKind::Teapot => (Vec3::new(1.2, 2.6, 1.6), CUP_POSITION),
        SceneKind::Box => (Vec3::new(1.0, 2.0, 0.8), Vec3::ZERO),
    };
    commands.spawn((
        SceneEntity,
        DirectionalLight {
            illuminance: 9000.0,
            shadow_maps_enabled: true,
            ..default()
        },
        Transform::from_translation(sun).looking_at(at, Vec3::Y),
    ));
    commands.spawn((
        SceneEntity,
        PointLight {
            intensity: 60_000.0,
            range: 8.0,
            ..default()
        },
        Transform::from_xyz(-0.8, 2.2, 1.2),
    ));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scene_names_round_trip() {
        for k in [SceneKind::Teapot, SceneKind::Box] {
            assert_eq!(SceneKind::parse(k.name()), Some(k));
        }
        assert_eq!(SceneKind::parse("kitchen"), None);
    }

    #[test]
    fn scene_settings_are_valid_and_follow_the_overrides() {
        for k in [SceneKind::Teapot, SceneKind::Box] {
            let s = scene_settings(k);
            s.validate(SphGravity::default().0).expect("valid");
            assert_eq!(s.max_particles, 8000, "the report's cap");
            let o = SceneOverrides {
                particles: Some(123),
                solver: Some(SolverKind::Wcsph),
                backend: Some(bevy_sph::Backend::Cpu),
                scene_file: None,
            };
            let s = settings_for(k, &o);
            assert_eq!((s.max_particles, s.solver_kind()), (123, SolverKind::Wcsph));
            assert_eq!(s.backend, bevy_sph::Backend::Cpu);
        }
    }

    #[test]
    fn scenes_declare_only_what_they_need() {
        use bevy_sph::core::effects::EffectKind;
        let kinds =
            |k| -> Vec<EffectKind> { scene_effects(k).0.iter().map(|e| e.kind()).collect() };
        assert_eq!(kinds(SceneKind::Box), vec![EffectKind::Viscosity]);
        assert_eq!(
            kinds(SceneKind::Teapot),
            vec![
                EffectKind::Viscosity,
                EffectKind::SurfaceTension,
                EffectKind::BoundaryFriction
            ]
        );
        for k in [SceneKind::Teapot, SceneKind::Box] {
            let effects = scene_effects(k);
            effects.validate().expect("valid");
            assert!(
                effects.0.iter().all(|e| e.is_active()),
                "{k:?}: nothing declared off"
            );
            // the declared viscosity is the only one: the settings' is off
            let mut world = bevy_sph::core::world::FluidWorld::new(
                scene_settings(k).to_core(SphGravity::default().0),
            )
            .unwrap();
            assert_eq!(world.base_viscosity(), None);
            world.set_effects(effects.to_core()).unwrap();
            assert_eq!(world.effects().len(), effects.0.len());
        }
        // the teapot's wall friction does not shorten the steps below the viscosity's bound
        let mut world = bevy_sph::core::world::FluidWorld::new(
            scene_settings(SceneKind::Teapot).to_core(SphGravity::default().0),
        )
        .unwrap();
        world
            .set_effects(vec![scene_effects(SceneKind::Teapot).0[0]])
            .unwrap();
        let viscosity_only = world.step_limits(0.4).viscous;
        world
            .set_effects(scene_effects(SceneKind::Teapot).to_core())
            .unwrap();
        assert_eq!(world.step_limits(0.4).viscous, viscosity_only);
        assert!((viscosity_only - 2.5e-3).abs() < 1e-6, "{viscosity_only}");
    }

    #[test]
    fn the_teapot_spout_is_above_the_cup_opening() {
        let t = teapot_transform();
        let tip = t.transform_point(SPOUT_TIP_LOCAL);
        assert!((tip - SPOUT_TIP).length() < 1e-5);
        let rim = CUP_POSITION.y + 0.12;
        assert!(tip.y > rim + 0.03, "spout {tip} above the rim at {rim}");
        assert!(tip.x.abs() < 0.06, "over the opening");
    }

    #[test]
    fn the_box_block_fits_the_box() {
        let b = box_block();
        assert!(b.min.cmpge(-BOX_HALF).all() && b.max.cmple(BOX_HALF).all());
    }
}
