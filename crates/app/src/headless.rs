//! `teapot --headless`: an app scene without a window or a GPU, measured.
//!
//! The scene is built exactly as the windowed app builds it (the same [`ScenesPlugin`], glTF
//! models, colliders, emitter, settings and effects), with `MinimalPlugins` instead of a
//! window and a renderer. The fluid's clock is held until the scene is ready (every glTF
//! collider hierarchy built, every collider sampled, the spout emitter attached, a scene file
//! applied); then the app runs one 1/60 s fixed step per update until `seconds` of simulated
//! time have passed, and [`HeadlessReport`] says what it cost.

use crate::cli::Options;
use crate::scenes::{SceneKind, SceneOverrides, ScenesPlugin, SpoutEmitter};
use bevy::gltf::GltfPlugin;
use bevy::mesh::MeshPlugin;
use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use bevy::world_serialization::WorldSerializationPlugin;
use bevy_sph::prelude::*;
use bevy_sph::{SphColliderBody, SphSceneFile};
use serde::Serialize;
use std::time::{Duration, Instant};

/// Frame rate of the headless run: one fixed step per update.
pub const HEADLESS_HZ: f64 = 60.0;

/// Longest wall time the scene may take to load before the run gives up (s).
pub const LOAD_TIMEOUT_S: f64 = 60.0;

/// Wall time per substep (ms) of each phase of the fluid's step, averaged over the run
/// (`PhaseTimes`; their sum is [`HeadlessReport::ms_per_substep`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct PhaseMs {
    /// Emitters, kill volumes, domain and quarantine checks.
    pub emit: f64,
    /// Sorting, grid, neighbour lists, densities and DFSPH factors.
    pub neighbors: f64,
    /// DFSPH divergence solve.
    pub divergence: f64,
    /// Gravity, viscosity and the scene's other effects.
    pub non_pressure: f64,
    /// Pressure solve or pressure forces.
    pub pressure: f64,
    /// Position update and analytic colliders.
    pub integrate: f64,
}

/// The step guards that acted during the run, summed over its fixed steps.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct GuardCounts {
    /// Substeps the CFL condition wanted below `dt_min`, and fixed steps split past the cap.
    pub cfl_clamped: u32,
    /// Fixed steps split because a particle would have moved more than half its diameter (or
    /// for the other bounds of `FrameStats::fixed_step_splits`).
    pub fixed_step_splits: u32,
    /// Substeps shortened by the explicit-viscosity bound.
    pub viscosity_limited: u32,
    /// Velocities the separation-speed guard scaled back.
    pub pressure_clamped: usize,
    /// Particles quarantined for non-finite values.
    pub non_finite: usize,
    /// Substeps whose solve stopped at its iteration cap.
    pub solver_capped: u32,
    /// Substeps of a compressible solver whose flow outran a tenth of its speed of sound.
    pub too_soft: u32,
    /// Simulated time dropped at `max_substeps` (s).
    pub dropped_s: f64,
}

/// What a headless run measured (printed as one JSON line).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HeadlessReport {
    /// The scene (`teapot`, `box`, or the scene file's path).
    pub scene: String,
    /// The backend that stepped the fluid at the end (`cpu` or `gpu`).
    pub backend: &'static str,
    /// The adapter the GPU backend ran on, or was passed over (none: no device looked at).
    pub adapter: Option<String>,
    /// Why this backend (`--backend`, the adapter, the scene's effects).
    pub backend_reason: String,
    /// Why the GPU backend was refused or stopped, if it was (the run then continued on the
    /// CPU).
    pub backend_error: Option<String>,
    /// The solver.
    pub solver: &'static str,
    /// Worker threads of the CPU backend.
    pub threads: usize,
    /// Particle radius (m).
    pub particle_radius: f32,
    /// Fluid particles at the end.
    pub particles: usize,
    /// Most fluid particles at the end of any fixed step.
    pub particles_max: usize,
    /// Boundary particles of the scene.
    pub boundary_particles: usize,
    /// Simulated time (s).
    pub simulated_s: f64,
    /// Wall time of the simulated part (s), scene loading excluded.
    pub wall_s: f64,
    /// Wall time to load the scene (s).
    pub load_wall_s: f64,
    /// Fixed steps (1/60 s each).
    pub fixed_steps: u64,
    /// Substeps.
    pub substeps: u64,
    /// Substeps whose neighbour lists were rebuilt from the last build's candidates
    /// (`FrameStats::lists_reused`).
    pub lists_reused: u64,
    /// Wall time per substep (ms), the step's own phases (the fluid's work).
    pub ms_per_substep: f64,
    /// [`Self::ms_per_substep`] by phase.
    pub phase_ms_per_substep: PhaseMs,
    /// Wall time per fixed step (ms), everything the app did in the update.
    pub ms_per_fixed_step: f64,
    /// Wall seconds per simulated second (1 is real time; lower is faster).
    pub wall_s_per_simulated_s: f64,
    /// Simulated seconds per wall second.
    pub real_time_factor: f64,
    /// Density (or pressure) iterations per substep.
    pub pressure_iterations_per_substep: f64,
    /// Mean over the fixed steps of the mean compression at their last substep (%).
    pub density_error_avg_pct: f64,
    /// Largest mean compression of any substep (%).
    pub density_error_avg_peak_pct: f64,
    /// Largest single-particle compression of any substep (%).
    pub density_error_max_pct: f64,
    /// Largest fluid speed (m/s).
    pub max_speed: f32,
    /// The step guards that acted.
    pub guards: GuardCounts,
}

/// Why a headless run could not be made.
#[derive(Debug, Clone, PartialEq)]
pub struct HeadlessError(pub String);

impl std::fmt::Display for HeadlessError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "teapot --headless: {}", self.0)
    }
}

impl std::error::Error for HeadlessError {}

/// The headless app: the scene of `options` on `MinimalPlugins`, with the asset, mesh, glTF and
/// scene plugins it needs, one 1/60 s fixed step per update, the fluid's clock paused.
pub fn headless_app(options: &Options) -> App {
    let mut app = App::new();
    if let Some(path) = &options.scene_file {
        crate::register_scene_file_source(&mut app, path);
    }
    app.add_plugins((
        MinimalPlugins,
        AssetPlugin {
            file_path: crate::asset_dir(),
            ..default()
        },
        TransformPlugin,
        MeshPlugin,
        ImagePlugin::default(),
        WorldSerializationPlugin,
        GltfPlugin::default(),
    ))
    .init_asset::<StandardMaterial>()
    .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f64(
        1.0 / HEADLESS_HZ,
    )))
    .insert_resource(Time::<Fixed>::from_hz(HEADLESS_HZ))
    .insert_resource({
        let mut clock = Time::<bevy_sph::Sph>::default();
        clock.pause();
        clock
    })
    .add_plugins(ScenesPlugin {
        initial: options.scene,
        overrides: SceneOverrides {
            particles: options.particles,
            solver: options.solver,
            backend: options.backend,
            scene_file: options
                .scene_file
                .as_ref()
                .map(|p| crate::scene_file_asset_path(p)),
        },
    })
    .add_plugins(SphPlugins::default().build().disable::<SphRenderPlugin>())
    .init_resource::<Accumulator>()
    .add_systems(
        FixedUpdate,
        accumulate
            .run_if(bevy_sph::clock::sph_clock_advanced)
            .in_set(SphSystems::Last),
    );
    // no window and no renderer: unless asked for the CPU, a device of its own for the GPU
    // backend, as Bevy's render resources (without one the plugin says why and runs on the CPU)
    if options.backend != Some(bevy_sph::Backend::Cpu) {
        insert_headless_device(&mut app);
    }
    app.finish();
    app.cleanup();
    app
}

/// Inserts `RenderDevice`, `RenderQueue` and `RenderAdapterInfo` made from a headless wgpu
/// device, where one can be made (the GPU backend runs on them as on a windowed app's).
fn insert_headless_device(app: &mut App) {
    use bevy::render::renderer::{RenderAdapterInfo, RenderDevice, RenderQueue, WgpuWrapper};
    match bevy_sph::gpu::sph_gpu::GpuContext::headless() {
        Ok(ctx) => {
            app.insert_resource(RenderDevice::from(ctx.device().clone()))
                .insert_resource(RenderQueue(std::sync::Arc::new(WgpuWrapper::new(
                    ctx.queue().clone(),
                ))))
                .insert_resource(RenderAdapterInfo(WgpuWrapper::new(
                    ctx.adapter_info().clone(),
                )));
        }
        Err(e) => warn!("teapot --headless: no GPU device ({e})"),
    }
}

/// True once everything the scene builds from assets is in the fluid: no collider hierarchy
/// waiting for its glTF, every boundary collider sampled, the teapot's emitter attached, and
/// a scene file (if any) applied.
pub fn scene_ready(app: &mut App, kind: SceneKind) -> bool {
    scene_ready_in(app.world_mut(), kind)
}

/// [`scene_ready`] on a world (for a system of the windowed app).
pub fn scene_ready_in(world: &mut World, kind: SceneKind) -> bool {
    let waiting = world
        .query_filtered::<(), With<SphColliderHierarchy>>()
        .iter(world)
        .count();
    let unsampled = world
        .query::<(&SphCollider, Option<&SphColliderBody>)>()
        .iter(world)
        .filter(|(c, body)| {
            c.representation == ColliderRepresentation::BoundaryParticles
                && body.is_none_or(|b| b.boundary.is_none())
        })
        .count();
    let spout = world
        .query_filtered::<(), With<SpoutEmitter>>()
        .iter(world)
        .count();
    let file_pending = world
        .get_resource::<SphSceneFile>()
        .is_some_and(|f| f.is_pending());
    let emitter_ready = kind != SceneKind::Teapot || spout > 0;
    waiting == 0 && unsampled == 0 && emitter_ready && !file_pending
}

/// Runs the scene of `options` for `seconds` of simulated time and reports what it cost.
pub fn run(options: &Options, seconds: f64) -> Result<HeadlessReport, HeadlessError> {
    if !(seconds.is_finite() && seconds > 0.0) {
        return Err(HeadlessError(format!(
            "--seconds must be a number > 0 (got {seconds})"
        )));
    }
    let load_start = Instant::now();
    let mut app = headless_app(options);
    // a few updates so that the startup systems have spawned the scene
    for _ in 0..3 {
        app.update();
    }
    while !scene_ready(&mut app, options.scene) {
        if load_start.elapsed().as_secs_f64() > LOAD_TIMEOUT_S {
            return Err(HeadlessError(format!(
                "the scene did not finish loading in {LOAD_TIMEOUT_S} s (are the assets in {}?)",
                crate::asset_dir()
            )));
        }
        if let Some(error) = app.world().resource::<FluidParticles>().scene_error() {
            return Err(HeadlessError(format!("scene file refused: {error}")));
        }
        app.update();
        std::thread::sleep(Duration::from_millis(1));
    }
    let load_wall_s = load_start.elapsed().as_secs_f64();
    app.world_mut().resource_mut::<Time<Sph>>().unpause();

    let start = Instant::now();
    let mut updates = 0u64;
    loop {
        let simulated = app.world().resource::<Accumulator>().simulated;
        if simulated >= seconds {
            break;
        }
        app.update();
        updates += 1;
        if let Some(error) = app.world().resource::<FluidParticles>().settings_error() {
            return Err(HeadlessError(format!("settings refused: {error}")));
        }
        if updates > (seconds * HEADLESS_HZ * 4.0) as u64 + 10 {
            return Err(HeadlessError(format!(
                "the fluid did not advance: {simulated:.3} s simulated in {updates} updates"
            )));
        }
    }
    let wall_s = start.elapsed().as_secs_f64();
    let report = app.world().resource::<Accumulator>();
    let fluid = app.world().resource::<FluidParticles>();
    let world = fluid.world();
    let scene = match &options.scene_file {
        Some(path) => path.display().to_string(),
        None => options.scene.name().to_string(),
    };
    let substeps = report.substeps.max(1) as f64;
    Ok(HeadlessReport {
        scene,
        backend: fluid.backend().choice.backend.name(),
        adapter: fluid.backend().choice.adapter.clone(),
        backend_reason: fluid.backend().choice.reason.clone(),
        backend_error: fluid.backend_error().map(str::to_string),
        solver: world.settings().solver.name(),
        threads: bevy_sph::core::rayon_threads(),
        particle_radius: world.settings().particle_radius,
        particles: fluid.len(),
        particles_max: report.particles_max,
        boundary_particles: world.boundaries.particle_count(),
        simulated_s: report.simulated,
        wall_s,
        load_wall_s,
        fixed_steps: report.fixed_steps,
        substeps: report.substeps,
        lists_reused: report.lists_reused,
        ms_per_substep: report.times.total_ms() / substeps,
        phase_ms_per_substep: PhaseMs {
            emit: report.times.emit_ms / substeps,
            neighbors: report.times.neighbors_ms / substeps,
            divergence: report.times.divergence_ms / substeps,
            non_pressure: report.times.non_pressure_ms / substeps,
            pressure: report.times.pressure_ms / substeps,
            integrate: report.times.integrate_ms / substeps,
        },
        ms_per_fixed_step: 1000.0 * wall_s / report.fixed_steps.max(1) as f64,
        wall_s_per_simulated_s: wall_s / report.simulated,
        real_time_factor: report.simulated / wall_s,
        pressure_iterations_per_substep: report.iterations as f64 / substeps,
        density_error_avg_pct: 100.0 * report.error_avg_sum / report.fixed_steps.max(1) as f64,
        density_error_avg_peak_pct: 100.0 * report.error_avg_peak as f64,
        density_error_max_pct: 100.0 * report.error_max_peak as f64,
        max_speed: report.max_speed,
        guards: report.guards,
    })
}

/// Sums of the fixed steps' statistics, added after every step of the fluid.
#[derive(Resource, Default)]
struct Accumulator {
    simulated: f64,
    fixed_steps: u64,
    substeps: u64,
    lists_reused: u64,
    times: bevy_sph::core::stats::PhaseTimes,
    iterations: u64,
    particles_max: usize,
    error_avg_sum: f64,
    error_avg_peak: f32,
    error_max_peak: f32,
    max_speed: f32,
    guards: GuardCounts,
}

/// Adds the step that just ran (in [`SphSystems::Last`], only when the fluid advanced).
fn accumulate(fluid: Res<FluidParticles>, mut sums: ResMut<Accumulator>) {
    sums.add(&fluid);
}

impl Accumulator {
    fn add(&mut self, fluid: &FluidParticles) {
        let f = fluid.last_frame();
        self.simulated += f.simulated;
        self.fixed_steps += 1;
        self.substeps += u64::from(f.substeps);
        self.lists_reused += u64::from(f.lists_reused);
        self.times.accumulate(&f.times);
        self.iterations += u64::from(f.pressure_iterations);
        self.particles_max = self.particles_max.max(fluid.len());
        self.error_avg_sum += f64::from(f.last.density_error_avg);
        self.error_avg_peak = self.error_avg_peak.max(f.density_error_avg_peak);
        self.error_max_peak = self.error_max_peak.max(f.density_error_max_peak);
        self.max_speed = self.max_speed.max(f.max_speed);
        let g = &mut self.guards;
        g.cfl_clamped += f.cfl_clamped;
        g.fixed_step_splits += f.fixed_step_splits;
        g.viscosity_limited += f.viscosity_limited;
        g.pressure_clamped += f.pressure_clamped;
        g.non_finite += f.non_finite;
        g.solver_capped += f.solver_capped;
        g.too_soft += f.too_soft;
        g.dropped_s += f.dropped;
    }
}
