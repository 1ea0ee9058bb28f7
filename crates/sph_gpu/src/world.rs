//! The GPU world: a [`FluidWorld`]'s particles, boundaries and settings on the device, and
//! the step that advances them there.

use crate::buffers::{Buffers, Sizes};
use crate::context::GpuContext;
use crate::error::GpuError;
use crate::grid::{sort_boundary, table_size};
use crate::params::{MAX_KILL_VOLUMES, Params, slot};
use crate::pipelines::{Pass, Pipelines, SCAN_BLOCK, groups};
use glam::Vec3;
use sph::boundary::{Boundaries, BoundaryId, BoundarySet};
use sph::effects::{EffectSpec, surface_tension};
use sph::emitter::{EmitterState, KillVolume};
use sph::guards::StepGuards;
use sph::kernel::{CubicSpline, Kernel, KernelKind, WendlandC2};
use sph::scene::Scene;
use sph::settings::{SimulationSettings, SolverSettings, TimeStepMode, ViscosityModel};
use sph::stats::{FrameStats, SOFT_MACH, StepStats};
use sph::world::{FIXED_SPLIT_CFL, FluidWorld, MAX_FIXED_SPLIT, StepLimits, VISCOUS_NUMBER};
use std::sync::Arc;
use std::sync::atomic::{AtomicU8, Ordering};
use std::time::Instant;

/// Iterations encoded between two convergence checks once the first check (after as many
/// iterations as the previous step needed) found the solve not converged (the default of
/// [`GpuWorld::set_check_every`]). See the crate documentation for the measurement behind it.
pub const CHECK_EVERY: u32 = 4;

/// The pressure solvers the GPU runs.
#[derive(Debug, Clone, Copy)]
enum GpuSolver {
    Dfsph {
        divergence_solve: bool,
        warm_start: bool,
    },
    Wcsph {
        stiffness: f32,
        exponent: f32,
    },
}

/// Which DFSPH solve a batch of iterations belongs to.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Solve {
    Density,
    Divergence,
}

/// A snapshot of the fluid read back from the device, in the device's (cell-sorted) order:
/// index k of every array is the same particle.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct GpuState {
    /// Positions (m).
    pub positions: Vec<Vec3>,
    /// Velocities (m/s).
    pub velocities: Vec<Vec3>,
    /// Normalised densities ρ/ρ0 of the last step (at its start), 1 before the first step.
    pub densities: Vec<f32>,
    /// Pressures (Pa) of the last step: p = ρ0 ρ̂² κ with κ what the step's solves applied.
    pub pressures: Vec<f32>,
    /// Stable particle ids (those of the [`FluidWorld`] it was built from; new ones for
    /// emitted particles).
    pub ids: Vec<u32>,
}

/// An asynchronous read-back of the positions ([`GpuWorld::request_positions`]).
pub struct PendingPositions {
    readback: Readback,
    step: u64,
}

impl PendingPositions {
    /// The step count of the world when the read-back was requested: the positions are those
    /// at the end of that step.
    pub fn step(&self) -> u64 {
        self.step
    }
}

impl std::fmt::Debug for PendingPositions {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PendingPositions")
            .field("bytes", &self.readback.bytes)
            .field("step", &self.step)
            .finish()
    }
}

/// Positions, velocities and ids of the fluid read back from the device
/// ([`GpuWorld::request_snapshot`]), in the device's (cell-sorted) order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct GpuSnapshot {
    /// Positions (m).
    pub positions: Vec<Vec3>,
    /// Velocities (m/s).
    pub velocities: Vec<Vec3>,
    /// Stable particle ids.
    pub ids: Vec<u32>,
    /// The world's step count when it was requested: the state at the end of that step.
    pub step: u64,
}

/// An asynchronous read-back of positions, velocities and ids
/// ([`GpuWorld::request_snapshot`]).
pub struct PendingSnapshot {
    readback: Readback,
    n: u64,
    step: u64,
}

impl PendingSnapshot {
    /// The step count of the world when the read-back was requested.
    pub fn step(&self) -> u64 {
        self.step
    }
}

/// Set by the map callback: `None` while the device works, then the mapping's result.
type ReadbackState = std::sync::Arc<std::sync::Mutex<Option<Result<(), String>>>>;

/// A staging buffer being mapped for reading (the shared part of the asynchronous
/// read-backs).
struct Readback {
    staging: wgpu::Buffer,
    bytes: u64,
    state: ReadbackState,
}

impl Readback {
    /// Checks the device without blocking: true once the mapping is done, a failed mapping
    /// is [`GpuError::DeviceLost`].
    fn ready(&self, ctx: &GpuContext) -> Result<bool, GpuError> {
        ctx.device()
            .poll(wgpu::PollType::Poll)
            .map_err(|e| GpuError::DeviceLost(e.to_string()))?;
        let state = self
            .state
            .lock()
            .map_err(|e| GpuError::DeviceLost(e.to_string()))?
            .clone();
        match state {
            None => Ok(false),
            Some(Err(e)) => Err(GpuError::DeviceLost(e)),
            Some(Ok(())) => Ok(true),
        }
    }

    /// Reads the mapped bytes with `read` and unmaps (only after [`Readback::ready`]).
    fn take<T>(self, read: impl FnOnce(&[u8]) -> T) -> T {
        let out = {
            let raw = self.staging.slice(..self.bytes.max(16)).get_mapped_range();
            read(&raw[..self.bytes as usize])
        };
        self.staging.unmap();
        out
    }
}

/// `vec4<f32>` entries as `Vec3`s (w dropped).
/// `bytes` read back from the device as values of `T`, copied: a `Vec<u8>` promises no
/// alignment (an empty one is not even 4-aligned), so it is never cast in place.
fn pod_vec<T: bytemuck::Pod>(bytes: &[u8]) -> Vec<T> {
    bytes
        .chunks_exact(std::mem::size_of::<T>())
        .map(bytemuck::pod_read_unaligned)
        .collect()
}

fn vec3s(bytes: &[u8]) -> Vec<Vec3> {
    pod_vec::<[f32; 4]>(bytes)
        .iter()
        .map(|p| Vec3::new(p[0], p[1], p[2]))
        .collect()
}

impl std::fmt::Debug for PendingSnapshot {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PendingSnapshot")
            .field("particles", &self.n)
            .field("step", &self.step)
            .finish()
    }
}

/// A fluid simulation stepped on the GPU, built from the same description as the CPU's
/// [`FluidWorld`] and reporting the same [`StepStats`] and [`FrameStats`].
pub struct GpuWorld {
    ctx: GpuContext,
    pipelines: Pipelines,
    buffers: Buffers,
    sizes: Sizes,
    settings: SimulationSettings,
    guards: StepGuards,
    solver: GpuSolver,
    params: Params,
    n: u32,
    next_id: u32,
    emitters: Vec<EmitterState>,
    spawn: Vec<(Vec3, Vec3)>,
    time: f64,
    steps: u64,
    fixed_remainder: f64,
    last: StepStats,
    last_frame: FrameStats,
    max_speed: f32,
    previous_iterations: [u32; 2],
    syncs: u64,
    check_every: u32,
    predict: bool,
    boundaries: Boundaries,
    /// The world's boundary handles and the matching ones of `boundaries`.
    boundary_ids: Vec<(BoundaryId, BoundaryId)>,
    kernel: KernelChoice,
    /// Outcome of the last blocking buffer mapping ([`MAP_PENDING`], [`MAP_OK`],
    /// [`MAP_FAILED`]), set by the mapping's callback: shared once, so a mapping allocates
    /// nothing of this crate's.
    mapped: Arc<AtomicU8>,
}

const MAP_PENDING: u8 = 0;
const MAP_OK: u8 = 1;
const MAP_FAILED: u8 = 2;

/// The kernel the boundary volumes are computed with (the core's types).
#[derive(Debug, Clone, Copy)]
enum KernelChoice {
    Cubic(CubicSpline),
    Wendland(WendlandC2),
}

impl KernelChoice {
    fn new(kind: KernelKind, h: f32) -> Self {
        match kind {
            KernelKind::WendlandC2 => KernelChoice::Wendland(WendlandC2::new(h)),
            _ => KernelChoice::Cubic(CubicSpline::new(h)),
        }
    }

    fn w_zero(&self) -> f32 {
        match self {
            KernelChoice::Cubic(k) => k.w_zero(),
            KernelChoice::Wendland(k) => k.w_zero(),
        }
    }

    /// Places the boundary sets (`Boundaries::prepare` with every set placed); true if the
    /// arrays were rebuilt.
    fn prepare(&self, b: &mut Boundaries) -> bool {
        match self {
            KernelChoice::Cubic(k) => b.prepare(k, 0),
            KernelChoice::Wendland(k) => b.prepare(k, 1),
        }
    }
}

impl std::fmt::Debug for GpuWorld {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GpuWorld")
            .field("adapter", &self.ctx.describe())
            .field("particles", &self.n)
            .field("capacity", &self.sizes.capacity)
            .field("boundary_particles", &self.sizes.boundary)
            .field("time", &self.time)
            .finish()
    }
}

/// Checks that the GPU implements everything `world` asks for; the error names what it does
/// not.
pub fn check_supported(world: &FluidWorld) -> Result<(), GpuError> {
    let s = world.settings();
    // a standard explicit viscosity effect is the settings' viscosity with its own ν; an
    // effect that is switched off does nothing on the CPU either
    if let Some(e) = world
        .effects()
        .iter()
        .find(|e| e.is_active() && !runs_on_gpu(e))
    {
        return Err(GpuError::UnsupportedEffect(e.kind().name().to_string()));
    }
    if let Some(name) = world.custom_force_names().next() {
        return Err(GpuError::UnsupportedEffect(format!(
            "custom force `{name}` (custom forces run on the CPU)"
        )));
    }
    match s.solver {
        SolverSettings::Muller2003 { .. } => return Err(GpuError::UnsupportedSolver("Muller2003")),
        SolverSettings::Dfsph { .. } | SolverSettings::Wcsph { .. } => {}
    }
    if s.kernel == KernelKind::Muller2003 {
        return Err(GpuError::Unsupported(
            "the Müller 2003 kernel set (kernel: Muller2003)".into(),
        ));
    }
    if s.viscosity == ViscosityModel::MullerLaplacian && s.kinematic_viscosity > 0.0 {
        return Err(GpuError::Unsupported(
            "the MullerLaplacian viscosity model".into(),
        ));
    }
    if !world.colliders.is_empty() {
        return Err(GpuError::Unsupported(format!(
            "analytic colliders ({} in the scene; use boundary particles)",
            world.colliders.len()
        )));
    }
    if world.kill_volumes.len() > MAX_KILL_VOLUMES {
        return Err(GpuError::Unsupported(format!(
            "more than {MAX_KILL_VOLUMES} kill volumes ({} in the scene)",
            world.kill_volumes.len()
        )));
    }
    Ok(())
}

/// Checks that `world` fits the device's limits (storage binding and buffer sizes, storage
/// buffers per stage, workgroup counts) without uploading anything; the error
/// ([`GpuError::LimitExceeded`]) names the limit and the particle count.
pub fn check_limits(ctx: &GpuContext, world: &FluidWorld) -> Result<(), GpuError> {
    let boundary: usize = world.boundaries.iter().map(|(_, set)| set.len()).sum();
    let (sizes, capacity) = sizes_for(world, boundary, &ctx.limits())?;
    sizes.check(&ctx.limits(), capacity)
}

/// The buffer sizes of `world` with `boundary` boundary particles, and its capacity.
fn sizes_for(
    world: &FluidWorld,
    boundary: usize,
    limits: &wgpu::Limits,
) -> Result<(Sizes, usize), GpuError> {
    let n = world.len();
    let capacity = if world.emitters.is_empty() {
        n
    } else {
        n.max(world.settings().max_particles)
    };
    let too_many = |limit| GpuError::LimitExceeded {
        limit,
        needed: capacity as u64,
        allowed: u32::MAX as u64 / 2,
        particles: capacity,
    };
    let capacity_u32 = u32::try_from(capacity)
        .ok()
        .filter(|c| *c < u32::MAX / 4)
        .ok_or_else(|| too_many("particle capacity (u32 indices)"))?;
    let table = u32::try_from(table_size(capacity))
        .ok()
        .filter(|t| *t < u32::MAX / 2)
        .ok_or_else(|| too_many("bucket table (u32 indices)"))?;
    let boundary = u32::try_from(boundary)
        .ok()
        .filter(|b| *b < u32::MAX / 4)
        .ok_or_else(|| too_many("boundary particles (u32 indices)"))?;
    let sizes = Sizes {
        capacity: capacity_u32,
        table,
        boundary,
        list_entries: Sizes::lists_for(capacity_u32, limits),
        normals: EffectParams::of(world).surface_tension > 0.0,
    };
    Ok((sizes, capacity))
}

impl GpuWorld {
    /// Uploads `world`: its particles (positions, velocities, warm-start pressures, ids), its
    /// settings and step guards, its emitters and kill volumes, and its boundary particles
    /// with their Akinci volumes (computed by the core, as the CPU step would). What the GPU
    /// does not implement is refused by name ([`check_supported`]); a scene beyond the
    /// device's limits is refused naming the limit.
    pub fn from_world(ctx: &GpuContext, world: &FluidWorld) -> Result<Self, GpuError> {
        check_supported(world)?;
        ctx.check()?;
        let settings = *world.settings();
        let n = world.len();
        // boundary particles and their volumes, as the CPU places them
        let h = settings.support_radius();
        // the sets again, in a collection of their own (the world's handles map to them)
        let mut boundaries = Boundaries::default();
        let boundary_ids: Vec<(BoundaryId, BoundaryId)> = world
            .boundaries
            .iter()
            .map(|(id, set)| (id, boundaries.add(set.clone())))
            .collect();
        let kernel = KernelChoice::new(settings.kernel, h);
        kernel.prepare(&mut boundaries);
        let w0 = kernel.w_zero();
        let inv_h = 1.0 / h;
        let limits = ctx.limits();
        let (sizes, capacity) = sizes_for(world, boundaries.position.len(), &limits)?;
        sizes.check(&limits, capacity)?;
        let sorted = sort_boundary(
            &boundaries.position,
            &boundaries.velocity,
            &boundaries.volume,
            inv_h,
            sizes.table,
        );

        let device = ctx.device();
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let pipelines = Pipelines::new(device);
        let buffers = Buffers::new(device, &pipelines.layout, sizes);
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(GpuError::Validation(e.to_string()));
        }

        let q = ctx.queue();
        let p = &world.particles;
        let pos: Vec<[f32; 4]> = p.position.iter().map(|x| [x.x, x.y, x.z, 0.0]).collect();
        let vel: Vec<[f32; 4]> = p.velocity.iter().map(|v| [v.x, v.y, v.z, 0.0]).collect();
        // the CPU DFSPH's warm start, if the world ran it (zeros otherwise)
        let carried = |name| p.carried().get(name).filter(|k| k.len() == n);
        let (density_kappa, divergence_kappa) = (
            carried(sph::solver::DENSITY_KAPPA),
            carried(sph::solver::DIVERGENCE_KAPPA),
        );
        let kappa: Vec<[f32; 2]> = (0..n)
            .map(|i| {
                [
                    density_kappa.map_or(0.0, |k| k[i]),
                    divergence_kappa.map_or(0.0, |k| k[i]),
                ]
            })
            .collect();
        q.write_buffer(&buffers.pos, 0, bytemuck::cast_slice(&pos));
        q.write_buffer(&buffers.vel, 0, bytemuck::cast_slice(&vel));
        q.write_buffer(&buffers.kappa, 0, bytemuck::cast_slice(&kappa));
        q.write_buffer(&buffers.ids, 0, bytemuck::cast_slice(&p.id));
        let ones = vec![[1.0f32, 0.0, 0.0, 0.0]; n.max(1)];
        q.write_buffer(&buffers.fields, 0, bytemuck::cast_slice(&ones));
        if !sorted.position.is_empty() {
            q.write_buffer(&buffers.bpos, 0, bytemuck::cast_slice(&sorted.position));
            q.write_buffer(&buffers.bvel, 0, bytemuck::cast_slice(&sorted.velocity));
        }
        q.write_buffer(&buffers.bstart, 0, bytemuck::cast_slice(&sorted.start));

        let solver = match settings.solver {
            SolverSettings::Dfsph {
                divergence_solve,
                warm_start,
                ..
            } => GpuSolver::Dfsph {
                divergence_solve,
                warm_start,
            },
            SolverSettings::Wcsph {
                stiffness,
                exponent,
            } => GpuSolver::Wcsph {
                stiffness,
                exponent,
            },
            SolverSettings::Muller2003 { .. } => unreachable!("refused by check_supported"),
        };
        let params = base_params(&settings, &world.guards, world, sizes, w0);
        let max_speed = p
            .velocity
            .iter()
            .map(|v| v.length_squared())
            .filter(|v2| v2.is_finite())
            .fold(0.0f32, f32::max)
            .sqrt();
        Ok(Self {
            ctx: ctx.clone(),
            pipelines,
            buffers,
            sizes,
            settings,
            guards: world.guards,
            solver,
            params,
            n: n as u32,
            next_id: p.id.iter().max().map_or(0, |m| m.wrapping_add(1)),
            emitters: world.emitters.clone(),
            spawn: Vec::new(),
            time: world.time(),
            steps: world.step_count(),
            fixed_remainder: 0.0,
            last: *world.last_stats(),
            last_frame: FrameStats::default(),
            max_speed,
            previous_iterations: [0; 2],
            syncs: 0,
            check_every: CHECK_EVERY,
            predict: true,
            boundaries,
            boundary_ids,
            kernel,
            mapped: Arc::new(AtomicU8::new(MAP_PENDING)),
        })
    }

    /// Builds the scene's [`FluidWorld`] (the core's builder: sampling, volumes, fills) and
    /// uploads it ([`GpuWorld::from_world`]).
    pub fn from_scene(ctx: &GpuContext, scene: &Scene) -> Result<Self, GpuError> {
        let world = scene.build().map_err(|e| GpuError::Scene(e.to_string()))?;
        Self::from_world(ctx, &world)
    }

    /// The device it runs on.
    pub fn context(&self) -> &GpuContext {
        &self.ctx
    }

    /// The settings in force.
    pub fn settings(&self) -> &SimulationSettings {
        &self.settings
    }

    /// Fluid particles now.
    pub fn len(&self) -> usize {
        self.n as usize
    }

    /// True if there is no fluid.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Most fluid particles the buffers hold (the budget when there are emitters).
    pub fn capacity(&self) -> usize {
        self.sizes.capacity as usize
    }

    /// Boundary particles on the device.
    pub fn boundary_particles(&self) -> usize {
        self.sizes.boundary as usize
    }

    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Steps taken (including those of the world it was built from).
    pub fn step_count(&self) -> u64 {
        self.steps
    }

    /// Statistics of the last step.
    pub fn last_stats(&self) -> &StepStats {
        &self.last
    }

    /// Statistics of the last call of [`GpuWorld::advance`].
    pub fn last_frame(&self) -> &FrameStats {
        &self.last_frame
    }

    /// Times the host has waited for the device so far (convergence checks and the end of
    /// each step).
    pub fn synchronisations(&self) -> u64 {
        self.syncs
    }

    /// Sets how the solves check convergence: after `predicted` (true: as many iterations as
    /// the previous step needed; false: the minimum), then every `every` iterations (at least
    /// 1). `(false, 1)` reads the error back after every iteration, as a CPU loop would. The
    /// results are the same whatever the choice (a converged solve skips the iterations
    /// encoded after it); only the number of waits and skipped dispatches changes.
    pub fn set_check_every(&mut self, predicted: bool, every: u32) {
        self.predict = predicted;
        self.check_every = every.max(1);
    }

    /// The boundary set that has handle `id` in the [`FluidWorld`] this world was built from,
    /// to move a kinematic one (its pose and velocities; the device's copy is placed anew at
    /// the next step). Sets cannot be added or removed after the upload.
    pub fn boundary_mut(&mut self, id: BoundaryId) -> Option<&mut BoundarySet> {
        let own = self.own_boundary_id(id)?;
        self.boundaries.get_mut(own)
    }

    /// The boundary set that has handle `id` in the [`FluidWorld`] this world was built from.
    pub fn boundary(&self, id: BoundaryId) -> Option<&BoundarySet> {
        self.boundaries.get(self.own_boundary_id(id)?)
    }

    /// The emitters (the [`FluidWorld`]'s at the upload, in its order), to move or retune
    /// one: their nozzles apply from the next step. Emitters cannot be added or removed after
    /// the upload (the buffers hold the particle budget only when there were emitters).
    pub fn emitters_mut(&mut self) -> &mut [EmitterState] {
        &mut self.emitters
    }

    /// Replaces the kill volumes (from the next step); more than [`MAX_KILL_VOLUMES`] are
    /// refused by name, keeping the old ones.
    pub fn set_kill_volumes(&mut self, volumes: &[KillVolume]) -> Result<(), GpuError> {
        if volumes.len() > MAX_KILL_VOLUMES {
            return Err(GpuError::Unsupported(format!(
                "more than {MAX_KILL_VOLUMES} kill volumes ({} in the scene)",
                volumes.len()
            )));
        }
        let mut kill = [[0.0f32; 4]; 2 * MAX_KILL_VOLUMES];
        for (i, kv) in volumes.iter().enumerate() {
            let (lo, hi) = (kv.region.min, kv.region.max);
            kill[2 * i] = [lo.x, lo.y, lo.z, 0.0];
            kill[2 * i + 1] = [hi.x, hi.y, hi.z, 0.0];
        }
        self.params.kill = kill;
        self.params.iters[3] = volumes.len() as u32;
        Ok(())
    }

    fn own_boundary_id(&self, id: BoundaryId) -> Option<BoundaryId> {
        self.boundary_ids
            .iter()
            .find(|(world, _)| *world == id)
            .map(|(_, own)| *own)
    }

    /// Places the boundary sets again if one moved or was changed, and uploads them; returns
    /// how many particles were placed (0 if the device's copy was current).
    fn place_boundaries(&mut self) -> Result<usize, GpuError> {
        if !self.kernel.prepare(&mut self.boundaries) {
            return Ok(0);
        }
        let b = &self.boundaries;
        if b.position.len() != self.sizes.boundary as usize {
            return Err(GpuError::Unsupported(
                "adding or removing boundary particles after the upload".into(),
            ));
        }
        let sorted = sort_boundary(
            &b.position,
            &b.velocity,
            &b.volume,
            self.params.kern[1],
            self.sizes.table,
        );
        let (q, buf) = (self.ctx.queue(), &self.buffers);
        if !sorted.position.is_empty() {
            q.write_buffer(&buf.bpos, 0, bytemuck::cast_slice(&sorted.position));
            q.write_buffer(&buf.bvel, 0, bytemuck::cast_slice(&sorted.velocity));
        }
        q.write_buffer(&buf.bstart, 0, bytemuck::cast_slice(&sorted.start));
        Ok(sorted.position.len())
    }

    /// Fastest thing in the scene (m/s): the fluid at the end of the last step, the enabled
    /// emitters and the kinematic boundary sets.
    pub fn max_speed(&self) -> f32 {
        let emit = self
            .emitters
            .iter()
            .filter(|e| e.emitter.enabled)
            .map(|e| e.emitter.speed)
            .fold(0.0, f32::max);
        self.max_speed.max(emit).max(self.boundaries.max_speed())
    }

    /// The step-size bounds with Courant number `cfl`, as [`FluidWorld::step_limits`].
    pub fn step_limits(&self, cfl: f32) -> StepLimits {
        let d = self.settings.spacing();
        let v = self.max_speed() + self.settings.gravity.length() * 1.0e-3;
        let acoustic = self
            .sound_speed()
            .map_or(f32::INFINITY, |c| cfl * d / c.max(1.0e-6));
        // ν of the viscosity in force (the settings' or a standard viscosity effect's) and
        // the boundary friction's ν_b, both explicit
        let nu = self.params.step[2] / (10.0 * self.params.kern[2]);
        let nu_b = self.params.effects[3] / 10.0;
        let bound = |nu: f32| {
            if nu > 0.0 {
                VISCOUS_NUMBER * d * d / nu
            } else {
                f32::INFINITY
            }
        };
        let viscous = bound(nu).min(bound(nu_b));
        StepLimits {
            advective: cfl * d / v.max(1.0e-6),
            acoustic,
            viscous,
        }
    }

    /// The bounds that split a fixed step, as [`FluidWorld::fixed_split_limits`].
    pub fn fixed_split_limits(&self) -> StepLimits {
        StepLimits {
            advective: self.step_limits(FIXED_SPLIT_CFL).advective,
            ..self.step_limits(1.0)
        }
    }

    fn sound_speed(&self) -> Option<f32> {
        match self.solver {
            GpuSolver::Wcsph {
                stiffness,
                exponent,
            } => Some((stiffness * exponent / self.settings.rest_density).sqrt()),
            GpuSolver::Dfsph { .. } => None,
        }
    }

    /// Advances by `frame_time` seconds in substeps chosen by the time-step mode, exactly as
    /// [`FluidWorld::advance`]: fixed steps split by the advective and viscous bounds, or
    /// CFL steps clamped to [dt_min, dt_max], at most `max_substeps`.
    pub fn advance(&mut self, frame_time: f32) -> Result<FrameStats, GpuError> {
        let mut frame = FrameStats {
            dt_min: f32::INFINITY,
            ..Default::default()
        };
        if !(frame_time.is_finite() && frame_time > 0.0) {
            self.last_frame = frame;
            return Ok(frame);
        }
        let max_substeps = self.settings.max_substeps;
        let soft_speed = self.sound_speed().map_or(f32::INFINITY, |c| SOFT_MACH * c);
        match self.settings.time_step {
            TimeStepMode::Fixed { dt } => {
                self.fixed_remainder += frame_time as f64;
                while self.fixed_remainder >= dt as f64 * (1.0 - 1.0e-6) {
                    if frame.substeps >= max_substeps {
                        frame.dropped = self.fixed_remainder;
                        self.fixed_remainder = 0.0;
                        break;
                    }
                    let limits = self.fixed_split_limits();
                    let limit = limits.min();
                    let parts = if dt > limit {
                        frame.fixed_step_splits += 1;
                        if limits.viscous <= limit {
                            frame.viscosity_limited += 1;
                        }
                        let wanted = (dt / limit).ceil();
                        if wanted > MAX_FIXED_SPLIT as f32 {
                            frame.cfl_clamped += 1;
                        }
                        wanted.min(MAX_FIXED_SPLIT as f32) as u32
                    } else {
                        1
                    };
                    for _ in 0..parts {
                        let s = self.step(dt / parts as f32)?;
                        record(&mut frame, &s, soft_speed);
                    }
                    self.fixed_remainder -= dt as f64;
                }
            }
            TimeStepMode::Cfl {
                cfl,
                dt_min,
                dt_max,
            } => {
                let mut remaining = frame_time as f64;
                while remaining > 1.0e-9 {
                    if frame.substeps >= max_substeps {
                        frame.dropped = remaining;
                        break;
                    }
                    let limits = self.step_limits(cfl);
                    let want = limits.min();
                    if want < dt_min {
                        frame.cfl_clamped += 1;
                    }
                    if limits.viscous <= want && want < dt_max {
                        frame.viscosity_limited += 1;
                    }
                    let dt = want.clamp(dt_min, dt_max) as f64;
                    let n = (remaining / dt).ceil().max(1.0);
                    let dt = (remaining / n) as f32;
                    let s = self.step(dt)?;
                    record(&mut frame, &s, soft_speed);
                    remaining -= dt as f64;
                }
            }
        }
        if frame.substeps == 0 {
            frame.dt_min = 0.0;
        }
        frame.last = self.last;
        self.last_frame = frame;
        Ok(frame)
    }

    /// Takes one step of size `dt` (s) on the device and waits for its statistics.
    /// Non-finite or non-positive `dt` does nothing.
    ///
    /// The phase times are host wall times between the points where the host waits for the
    /// device: `neighbors_ms` covers the grid build, the densities and the divergence solve,
    /// `pressure_ms` the non-pressure forces and the density solve (or the WCSPH pressure),
    /// `integrate_ms` the position update and the statistics; `emit_ms` is the host's
    /// emission. `boundary_active` is not measured on the GPU (0).
    pub fn step(&mut self, dt: f32) -> Result<StepStats, GpuError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Ok(self.last);
        }
        self.ctx.check()?;
        let t_start = Instant::now();
        let mut stats = StepStats {
            dt,
            boundary_particles: self.sizes.boundary as usize,
            ..Default::default()
        };
        stats.emitted = self.emit(dt);
        stats.boundary_placed = self.place_boundaries()?;
        let t_emit = Instant::now();
        let n = self.n;
        if n == 0 {
            self.boundaries.advance_kinematic(dt);
            self.time += dt as f64;
            self.steps += 1;
            stats.time = self.time;
            self.last = stats;
            self.max_speed = 0.0;
            return Ok(stats);
        }
        self.params.counts[0] = n;
        self.params.step[0] = dt;
        self.ctx
            .queue()
            .write_buffer(&self.buffers.params, 0, bytemuck::bytes_of(&self.params));
        let g = groups(n);
        let cells = self.sizes.table + 1;
        let b = &self.buffers;
        let mut enc = self.encoder();
        self.dispatch(
            &mut enc,
            &[
                (Pass::ClearGrid, groups(cells)),
                (Pass::CountCells, g),
                (Pass::ScanBlocks, cells.div_ceil(SCAN_BLOCK)),
                (Pass::ScanBlockSums, 1),
                (Pass::ScanAdd, groups(cells)),
                (Pass::Scatter, g),
            ],
        );
        let n64 = n as u64;
        enc.copy_buffer_to_buffer(&b.spos, 0, &b.pos, 0, 16 * n64);
        enc.copy_buffer_to_buffer(&b.svel, 0, &b.vel, 0, 16 * n64);
        enc.copy_buffer_to_buffer(&b.skappa, 0, &b.kappa, 0, 8 * n64);
        enc.copy_buffer_to_buffer(&b.sids, 0, &b.ids, 0, 4 * n64);
        self.dispatch(&mut enc, &[(Pass::Density, g), (Pass::FinishDensity, 1)]);
        let guard = self.guards.limits_separation();
        let t_neighbors;
        match self.solver {
            GpuSolver::Dfsph {
                divergence_solve,
                warm_start,
            } => {
                if divergence_solve {
                    if guard {
                        enc.copy_buffer_to_buffer(&b.vel, 0, &b.vtmp, 0, 16 * n64);
                    }
                    if warm_start {
                        self.dispatch(
                            &mut enc,
                            &[(Pass::WarmDivergence, g), (Pass::ApplyStart, g)],
                        );
                    }
                    enc = self.solve(enc, Solve::Divergence, g)?;
                    if guard {
                        self.dispatch(&mut enc, &[(Pass::LimitSeparation, g)]);
                    }
                }
                t_neighbors = Instant::now();
                self.non_pressure(&mut enc, g);
                let b = &self.buffers;
                enc.copy_buffer_to_buffer(&b.vtmp, 0, &b.vel, 0, 16 * n64);
                if warm_start {
                    self.dispatch(&mut enc, &[(Pass::WarmDensity, g), (Pass::ApplyStart, g)]);
                }
                enc = self.solve(enc, Solve::Density, g)?;
            }
            GpuSolver::Wcsph { .. } => {
                t_neighbors = Instant::now();
                self.non_pressure(&mut enc, g);
                let b = &self.buffers;
                enc.copy_buffer_to_buffer(&b.vtmp, 0, &b.vel, 0, 16 * n64);
                self.dispatch(&mut enc, &[(Pass::WcsphPressure, g), (Pass::ApplyStart, g)]);
            }
        }
        if guard {
            self.dispatch(&mut enc, &[(Pass::LimitSeparation, g)]);
        }
        let t_pressure = Instant::now();
        self.dispatch(&mut enc, &[(Pass::Integrate, g), (Pass::FinishSpeed, 1)]);
        let c = self.finish(enc)?;
        let t_end = Instant::now();

        let f = |k: usize| f32::from_bits(c[k]);
        let live = c[slot::LIVE];
        stats.non_finite = c[slot::NON_FINITE] as usize;
        stats.removed = c[slot::REMOVED] as usize;
        stats.pressure_clamped = c[slot::CLAMPED] as usize;
        stats.fluid_particles = live as usize;
        if live > 0 {
            stats.density_error_avg = f(slot::ERR_AVG);
            stats.density_error_max = f(slot::ERR_MAX);
            stats.mean_neighbors = f(slot::NEIGHBORS);
        }
        if let GpuSolver::Dfsph {
            divergence_solve, ..
        } = self.solver
        {
            stats.pressure_iterations = c[slot::DEN_ITER];
            stats.solver_density_error = f(slot::DEN_ERR);
            stats.pressure_hit_max_iterations = c[slot::DEN_CAPPED] != 0;
            if divergence_solve {
                stats.divergence_iterations = c[slot::DIV_ITER];
                stats.divergence_hit_max_iterations = c[slot::DIV_CAPPED] != 0;
            }
            self.previous_iterations = [c[slot::DEN_ITER], c[slot::DIV_ITER]];
        }
        stats.max_speed = f(slot::VMAX2).max(0.0).sqrt();
        stats.kinetic_energy = 0.5 * self.settings.particle_mass() as f64 * f(slot::V2_SUM) as f64;
        let ms = |a: Instant, b: Instant| (b - a).as_secs_f64() * 1e3;
        stats.times.emit_ms = ms(t_start, t_emit);
        stats.times.neighbors_ms = ms(t_emit, t_neighbors);
        stats.times.pressure_ms = ms(t_neighbors, t_pressure);
        stats.times.integrate_ms = ms(t_pressure, t_end);
        self.n = live;
        self.max_speed = stats.max_speed;
        // kinematic sets move last, as on the CPU: the solves saw them where they were
        self.boundaries.advance_kinematic(dt);
        self.time += dt as f64;
        self.steps += 1;
        stats.time = self.time;
        self.last = stats;
        Ok(stats)
    }

    /// Runs the emitters on the host and appends their particles to the device buffers.
    fn emit(&mut self, dt: f32) -> usize {
        if self.emitters.is_empty() {
            return 0;
        }
        let spacing = self.settings.spacing();
        let budget = self.settings.max_particles.min(self.capacity());
        self.spawn.clear();
        for e in &mut self.emitters {
            let room = budget.saturating_sub(self.n as usize + self.spawn.len());
            let spawn = &mut self.spawn;
            e.emit(dt, spacing, room, |p, v| spawn.push((p, v)));
        }
        let k = self.spawn.len();
        if k == 0 {
            return 0;
        }
        let pos: Vec<[f32; 4]> = self
            .spawn
            .iter()
            .map(|(p, _)| [p.x, p.y, p.z, 0.0])
            .collect();
        let vel: Vec<[f32; 4]> = self
            .spawn
            .iter()
            .map(|(_, v)| [v.x, v.y, v.z, 0.0])
            .collect();
        let ids: Vec<u32> = (0..k as u32)
            .map(|i| self.next_id.wrapping_add(i))
            .collect();
        self.next_id = self.next_id.wrapping_add(k as u32);
        let zero = vec![[0.0f32; 2]; k];
        let (q, b, n) = (self.ctx.queue(), &self.buffers, self.n as u64);
        q.write_buffer(&b.pos, 16 * n, bytemuck::cast_slice(&pos));
        q.write_buffer(&b.vel, 16 * n, bytemuck::cast_slice(&vel));
        q.write_buffer(&b.kappa, 8 * n, bytemuck::cast_slice(&zero));
        q.write_buffer(&b.ids, 4 * n, bytemuck::cast_slice(&ids));
        self.n += k as u32;
        let fastest = self
            .spawn
            .iter()
            .map(|(_, v)| v.length())
            .fold(0.0f32, f32::max);
        self.max_speed = self.max_speed.max(fastest);
        k
    }

    /// Encodes iterations of a solve in batches, checking convergence between batches: the
    /// first check after as many iterations as the previous step needed (at least the
    /// minimum), then every [`GpuWorld::set_check_every`] iterations. Returns a fresh encoder.
    fn solve(
        &mut self,
        mut enc: wgpu::CommandEncoder,
        which: Solve,
        g: u32,
    ) -> Result<wgpu::CommandEncoder, GpuError> {
        let (residual, reduce, apply, done, min_iter, max_iter, previous) = match which {
            Solve::Density => (
                Pass::ResidualDensity,
                Pass::ReduceDensity,
                Pass::ApplyDensity,
                slot::DEN_DONE,
                self.params.iters[0],
                self.params.iters[1],
                self.previous_iterations[0],
            ),
            Solve::Divergence => (
                Pass::ResidualDivergence,
                Pass::ReduceDivergence,
                Pass::ApplyDivergence,
                slot::DIV_DONE,
                1,
                self.params.iters[2],
                self.previous_iterations[1],
            ),
        };
        // a solve evaluates its residual at most max + 1 times
        let total = max_iter + 1;
        let predicted = if self.predict { previous + 1 } else { 0 };
        let mut batch = predicted.clamp(min_iter + 1, total);
        let mut encoded = 0;
        loop {
            {
                let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: None,
                    timestamp_writes: None,
                });
                pass.set_bind_group(0, &self.buffers.bind_group, &[]);
                for _ in 0..batch {
                    pass.set_pipeline(self.pipelines.get(residual));
                    pass.dispatch_workgroups(g, 1, 1);
                    pass.set_pipeline(self.pipelines.get(reduce));
                    pass.dispatch_workgroups(1, 1, 1);
                    pass.set_pipeline(self.pipelines.get(apply));
                    pass.dispatch_workgroups(g, 1, 1);
                }
            }
            encoded += batch;
            let c = self.finish(enc)?;
            enc = self.encoder();
            if c[done] != 0 || encoded >= total {
                return Ok(enc);
            }
            batch = self.check_every.min(total - encoded);
        }
    }

    /// Encodes the non-pressure forces into `vtmp`: the surface normals first if surface
    /// tension is on (the CPU's effect computes them before its forces), then gravity, the
    /// viscosity and the effects in one pass.
    fn non_pressure(&self, enc: &mut wgpu::CommandEncoder, g: u32) {
        if self.params.effects[0] > 0.0 {
            self.dispatch(enc, &[(Pass::SurfaceNormals, g), (Pass::NonPressure, g)]);
        } else {
            self.dispatch(enc, &[(Pass::NonPressure, g)]);
        }
    }

    fn encoder(&self) -> wgpu::CommandEncoder {
        self.ctx
            .device()
            .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: None })
    }

    /// Records the passes in one compute pass.
    fn dispatch(&self, enc: &mut wgpu::CommandEncoder, passes: &[(Pass, u32)]) {
        let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: None,
            timestamp_writes: None,
        });
        pass.set_bind_group(0, &self.buffers.bind_group, &[]);
        for &(p, groups) in passes {
            if groups > 0 {
                pass.set_pipeline(self.pipelines.get(p));
                pass.dispatch_workgroups(groups, 1, 1);
            }
        }
    }

    /// Submits `enc` with a copy of the control buffer and waits for it.
    fn finish(&mut self, mut enc: wgpu::CommandEncoder) -> Result<[u32; slot::COUNT], GpuError> {
        let b = &self.buffers;
        enc.copy_buffer_to_buffer(&b.control, 0, &b.control_staging, 0, 4 * slot::COUNT as u64);
        self.ctx.queue().submit([enc.finish()]);
        self.syncs += 1;
        let mut out = [0u32; slot::COUNT];
        self.map_with(
            &self.buffers.control_staging,
            4 * slot::COUNT as u64,
            |raw| {
                for (o, c) in out.iter_mut().zip(raw.chunks_exact(4)) {
                    *o = bytemuck::pod_read_unaligned(c);
                }
            },
        )?;
        Ok(out)
    }

    /// Maps `buffer` (MAP_READ), hands its first `bytes` to `read` and unmaps it; waits for
    /// the device. Allocates nothing of its own (the per-step convergence read-back).
    fn map_with<R>(
        &self,
        buffer: &wgpu::Buffer,
        bytes: u64,
        read: impl FnOnce(&[u8]) -> R,
    ) -> Result<R, GpuError> {
        let slice = buffer.slice(..bytes);
        self.mapped.store(MAP_PENDING, Ordering::Relaxed);
        let status = Arc::clone(&self.mapped);
        slice.map_async(wgpu::MapMode::Read, move |r| {
            status.store(
                if r.is_ok() { MAP_OK } else { MAP_FAILED },
                Ordering::Release,
            );
        });
        self.ctx
            .device()
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| GpuError::DeviceLost(e.to_string()))?;
        match self.mapped.load(Ordering::Acquire) {
            MAP_OK => {}
            MAP_FAILED => {
                return Err(GpuError::DeviceLost(
                    "mapping a read-back buffer failed".into(),
                ));
            }
            _ => {
                return Err(GpuError::DeviceLost(
                    "the device went idle without mapping the read-back buffer".into(),
                ));
            }
        }
        let out = read(&slice.get_mapped_range());
        buffer.unmap();
        self.ctx.check()?;
        Ok(out)
    }

    /// Maps `buffer` (MAP_READ), copies `bytes` out and unmaps it.
    fn map_read(&self, buffer: &wgpu::Buffer, bytes: u64) -> Result<Vec<u8>, GpuError> {
        self.map_with(buffer, bytes, <[u8]>::to_vec)
    }

    /// Copies the first `bytes` of `src` to the host.
    fn read(&self, src: &wgpu::Buffer, bytes: u64) -> Result<Vec<u8>, GpuError> {
        if bytes == 0 {
            return Ok(Vec::new());
        }
        let staging = self.ctx.device().create_buffer(&wgpu::BufferDescriptor {
            label: Some("sph_gpu read-back"),
            size: bytes,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut enc = self.encoder();
        enc.copy_buffer_to_buffer(src, 0, &staging, 0, bytes);
        self.ctx.queue().submit([enc.finish()]);
        self.map_read(&staging, bytes)
    }

    /// Starts an asynchronous read-back of the positions as they are now (the copy is queued
    /// behind the work already submitted) and returns at once; [`GpuWorld::take_positions`]
    /// collects it. The latency is one step: the next [`GpuWorld::step`] waits for the device
    /// anyway, after which the read-back is ready; without a step it is ready when the device
    /// has caught up.
    pub fn request_positions(&self) -> PendingPositions {
        let bytes = 16 * self.n as u64;
        PendingPositions {
            readback: self
                .start_readback("sph_gpu positions read-back", &[(&self.buffers.pos, bytes)]),
            step: self.steps,
        }
    }

    /// The positions of a [`GpuWorld::request_positions`] if the device has delivered them,
    /// else the pending read-back back (`Ok(Err(pending))`: ask again later). Checks the
    /// device without blocking.
    pub fn take_positions(
        &self,
        pending: PendingPositions,
    ) -> Result<Result<Vec<Vec3>, PendingPositions>, GpuError> {
        if !pending.readback.ready(&self.ctx)? {
            return Ok(Err(pending));
        }
        Ok(Ok(pending.readback.take(vec3s)))
    }

    /// Starts an asynchronous read-back of the positions, velocities and ids as they are now
    /// (36 bytes per particle, queued behind the submitted work) and returns at once;
    /// [`GpuWorld::take_snapshot`] collects it, with the same latency as
    /// [`GpuWorld::request_positions`]: ready after the next step's wait.
    pub fn request_snapshot(&self) -> PendingSnapshot {
        let n = self.n as u64;
        let b = &self.buffers;
        PendingSnapshot {
            readback: self.start_readback(
                "sph_gpu snapshot read-back",
                &[(&b.pos, 16 * n), (&b.vel, 16 * n), (&b.ids, 4 * n)],
            ),
            n,
            step: self.steps,
        }
    }

    /// The state of a [`GpuWorld::request_snapshot`] if the device has delivered it, else
    /// the pending read-back back (`Ok(Err(pending))`: ask again later). Checks the device
    /// without blocking; a failed mapping is [`GpuError::DeviceLost`].
    pub fn take_snapshot(
        &self,
        pending: PendingSnapshot,
    ) -> Result<Result<GpuSnapshot, PendingSnapshot>, GpuError> {
        if !pending.readback.ready(&self.ctx)? {
            return Ok(Err(pending));
        }
        let (n, step) = (pending.n as usize, pending.step);
        Ok(Ok(pending.readback.take(|raw| GpuSnapshot {
            positions: vec3s(&raw[..16 * n]),
            velocities: vec3s(&raw[16 * n..32 * n]),
            ids: pod_vec::<u32>(&raw[32 * n..36 * n]),
            step,
        })))
    }

    /// Starts an asynchronous read-back: the first `bytes` of each source buffer, copied one
    /// after the other into one staging buffer, queued behind the work already submitted.
    fn start_readback(&self, label: &str, sources: &[(&wgpu::Buffer, u64)]) -> Readback {
        let bytes: u64 = sources.iter().map(|(_, size)| size).sum();
        let staging = self.ctx.device().create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: bytes.max(16),
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut enc = self.encoder();
        let mut offset = 0;
        for &(src, size) in sources {
            if size > 0 {
                enc.copy_buffer_to_buffer(src, 0, &staging, offset, size);
            }
            offset += size;
        }
        self.ctx.queue().submit([enc.finish()]);
        let state: ReadbackState = std::sync::Arc::default();
        let done = state.clone();
        staging
            .slice(..bytes.max(16))
            .map_async(wgpu::MapMode::Read, move |r| {
                if let Ok(mut d) = done.lock() {
                    *d = Some(r.map_err(|e| e.to_string()));
                }
            });
        Readback {
            staging,
            bytes,
            state,
        }
    }

    /// The device buffer of the positions: `vec4<f32>` per particle (xyz in m, w unused),
    /// the first [`GpuWorld::len`] entries live, in the device's cell-sorted order, final at
    /// the end of each step. Usage `STORAGE | COPY_SRC | COPY_DST`: a renderer on the same
    /// device binds or copies it (a clone of a wgpu buffer is a handle to the same memory).
    pub fn position_buffer(&self) -> &wgpu::Buffer {
        &self.buffers.pos
    }

    /// The device buffer of the velocities (m/s), laid out as [`GpuWorld::position_buffer`].
    pub fn velocity_buffer(&self) -> &wgpu::Buffer {
        &self.buffers.vel
    }

    /// Positions, read back from the device (waits for it).
    pub fn positions(&self) -> Result<Vec<Vec3>, GpuError> {
        Ok(vec3s(&self.read(&self.buffers.pos, 16 * self.n as u64)?))
    }

    /// Velocities, read back from the device (waits for it).
    pub fn velocities(&self) -> Result<Vec<Vec3>, GpuError> {
        Ok(vec3s(&self.read(&self.buffers.vel, 16 * self.n as u64)?))
    }

    /// Normalised densities ρ/ρ0 of the last step, read back from the device.
    pub fn densities(&self) -> Result<Vec<f32>, GpuError> {
        let raw = self.read(&self.buffers.fields, 16 * self.n as u64)?;
        Ok(pod_vec::<[f32; 4]>(&raw).iter().map(|f| f[0]).collect())
    }

    /// Replaces the fluid of `world` with this world's particles (positions, velocities,
    /// warm-start pressures and ids), read back from the device: how a host falls back to the
    /// CPU without losing a particle. Its clock (time and step count) becomes this world's;
    /// it keeps its own boundaries, settings and id counter (ids it hands out later may
    /// repeat ids the GPU's emitters gave).
    pub fn write_to(&self, world: &mut FluidWorld) -> Result<(), GpuError> {
        let n = self.n as u64;
        let kappa = self.read(&self.buffers.kappa, 8 * n)?;
        let ids = self.read(&self.buffers.ids, 4 * n)?;
        let (x, v) = (self.positions()?, self.velocities()?);
        let p = &mut world.particles;
        p.clear();
        for (x, v) in x.into_iter().zip(v) {
            p.push(x, v);
        }
        let kappa = pod_vec::<[f32; 2]>(&kappa);
        for (k, id) in pod_vec::<u32>(&ids).iter().enumerate() {
            p.id[k] = *id;
        }
        // the GPU's warm start becomes the CPU DFSPH's carried κ
        for (slot, name) in [sph::solver::DENSITY_KAPPA, sph::solver::DIVERGENCE_KAPPA]
            .into_iter()
            .enumerate()
        {
            p.carry(name);
            for (dst, src) in p.carried_mut().expect_mut(name).iter_mut().zip(&kappa) {
                *dst = src[slot];
            }
        }
        world.set_clock(self.time, self.steps);
        Ok(())
    }

    /// Everything per particle at once ([`GpuState`]), read back from the device.
    pub fn read_state(&self) -> Result<GpuState, GpuError> {
        let n = self.n as u64;
        let fields = self.read(&self.buffers.fields, 16 * n)?;
        let kappa = self.read(&self.buffers.kappa, 8 * n)?;
        let ids = self.read(&self.buffers.ids, 4 * n)?;
        let densities: Vec<f32> = pod_vec::<[f32; 4]>(&fields).iter().map(|f| f[0]).collect();
        let with_divergence = matches!(
            self.solver,
            GpuSolver::Dfsph {
                divergence_solve: true,
                ..
            }
        );
        let rho0 = self.settings.rest_density;
        let pressures = pod_vec::<[f32; 2]>(&kappa)
            .iter()
            .zip(&densities)
            .map(|(k, rho)| {
                let k = k[0] + if with_divergence { k[1] } else { 0.0 };
                k * rho0 * rho * rho
            })
            .collect();
        Ok(GpuState {
            positions: self.positions()?,
            velocities: self.velocities()?,
            densities,
            pressures,
            ids: pod_vec::<u32>(&ids),
        })
    }
}

/// True if the GPU implements effect `e`: a `Viscosity` effect of the standard model,
/// `SurfaceTension` (with its adhesion), `BoundaryFriction` or `Xsph`.
fn runs_on_gpu(e: &EffectSpec) -> bool {
    standard_viscosity(e).is_some()
        || matches!(
            e,
            EffectSpec::SurfaceTension { .. }
                | EffectSpec::BoundaryFriction { .. }
                | EffectSpec::Xsph { .. }
        )
}

/// The parameters of the effects the GPU runs besides the viscosity (zero: off).
#[derive(Debug, Clone, Copy, Default)]
struct EffectParams {
    /// Surface tension σ (N/m).
    surface_tension: f32,
    /// Adhesion, as the surface tension of the same strength (N/m).
    adhesion: f32,
    /// Boundary friction ν_b (m²/s).
    friction: f32,
    /// XSPH factor ε.
    xsph: f32,
}

impl EffectParams {
    fn of(world: &FluidWorld) -> Self {
        let mut p = EffectParams::default();
        for e in world.effects() {
            match *e {
                EffectSpec::SurfaceTension {
                    surface_tension,
                    adhesion,
                } => {
                    p.surface_tension = surface_tension.max(0.0);
                    p.adhesion = adhesion.max(0.0);
                }
                EffectSpec::BoundaryFriction {
                    kinematic_viscosity,
                } => p.friction = kinematic_viscosity.max(0.0),
                EffectSpec::Xsph { factor } => p.xsph = factor.max(0.0),
                _ => {}
            }
        }
        p
    }

    /// The `effects` and `effect_kernels` rows of the uniform block for support radius `h`,
    /// rest density ρ0 and fluid volume V (the constants of the core's `CohesionKernel` and
    /// `AdhesionKernel`).
    fn uniforms(&self, h: f32, rest_density: f32, volume: f32) -> ([f32; 4], [f32; 4]) {
        let gamma = surface_tension::coefficient(self.surface_tension, rest_density, h);
        let beta = surface_tension::coefficient(self.adhesion, rest_density, h);
        let lambda = surface_tension::COHESION_WEIGHT;
        let h3 = h * h * h;
        (
            [gamma, beta, lambda * volume, 10.0 * self.friction],
            [
                32.0 / (std::f32::consts::PI * h3 * h3 * h3),
                h3 * h3 / 64.0,
                0.007 / h.powf(3.25),
                lambda,
            ],
        )
    }
}

/// ν of a `Viscosity` effect of the standard model (the GPU's explicit viscosity), if `e` is
/// one.
fn standard_viscosity(e: &EffectSpec) -> Option<f32> {
    match e {
        EffectSpec::Viscosity {
            model: ViscosityModel::Standard,
            kinematic_viscosity,
        } => Some(*kinematic_viscosity),
        _ => None,
    }
}

/// The uniform block of a world, without the per-step values (n, dt).
fn base_params(
    s: &SimulationSettings,
    guards: &StepGuards,
    world: &FluidWorld,
    sizes: Sizes,
    w0: f32,
) -> Params {
    let h = s.support_radius();
    let volume = s.particle_volume();
    let pi = std::f32::consts::PI;
    let h3 = h * h * h;
    let (kind, k, l) = match s.kernel {
        KernelKind::WendlandC2 => (1, 21.0 / (2.0 * pi * h3), 0.0),
        _ => (0, 8.0 / (pi * h3), 48.0 / (pi * h3)),
    };
    let nu = world
        .base_viscosity()
        .filter(|v| v.model == ViscosityModel::Standard)
        .map(|v| v.kinematic_viscosity)
        .or_else(|| world.effects().iter().find_map(standard_viscosity))
        .unwrap_or(0.0);
    let viscosity = 10.0 * nu * volume;
    let separation = if guards.limits_separation() {
        guards.max_separation_speed
    } else {
        0.0
    };
    let (tol_d, tol_v, min_i, max_i, max_v) = match s.solver {
        SolverSettings::Dfsph {
            max_density_error_pct,
            min_iterations,
            max_iterations,
            max_divergence_error_pct,
            max_divergence_iterations,
            ..
        } => (
            max_density_error_pct * 0.01,
            max_divergence_error_pct * 0.01,
            min_iterations,
            max_iterations,
            max_divergence_iterations,
        ),
        _ => (0.0, 0.0, 0, 0, 0),
    };
    let (stiffness, exponent) = match s.solver {
        SolverSettings::Wcsph {
            stiffness,
            exponent,
        } => (stiffness, exponent),
        _ => (0.0, 1.0),
    };
    let mut kill = [[0.0f32; 4]; 2 * MAX_KILL_VOLUMES];
    let volumes: &[KillVolume] = &world.kill_volumes;
    for (i, kv) in volumes.iter().enumerate().take(MAX_KILL_VOLUMES) {
        let (lo, hi) = (kv.region.min, kv.region.max);
        kill[2 * i] = [lo.x, lo.y, lo.z, 0.0];
        kill[2 * i + 1] = [hi.x, hi.y, hi.z, 0.0];
    }
    let (dmin, dmax) = (s.domain.min, s.domain.max);
    let effect_params = EffectParams::of(world);
    let (effects, effect_kernels) = effect_params.uniforms(h, s.rest_density, volume);
    Params {
        counts: [0, sizes.table, sizes.boundary, kind],
        kern: [h, 1.0 / h, volume, w0],
        kern2: [k, l, 1.0e-6 / (h * h), sph::neighbors::COINCIDENT * h],
        step: [0.0, s.rest_density, viscosity, 0.01 * h * h],
        gravity: [s.gravity.x, s.gravity.y, s.gravity.z, separation],
        domain_min: [dmin.x, dmin.y, dmin.z, 0.0],
        domain_max: [dmax.x, dmax.y, dmax.z, 0.0],
        solve: [tol_d, tol_v, stiffness, exponent],
        iters: [
            min_i,
            max_i,
            max_v,
            volumes.len().min(MAX_KILL_VOLUMES) as u32,
        ],
        kill,
        lists: [sizes.list_entries, 0, 0, 0],
        effects,
        effect_kernels,
        xsph: [effect_params.xsph * volume, 0.0, 0.0, 0.0],
    }
}

/// Adds a substep to a frame's statistics, as the CPU's `advance` does.
fn record(frame: &mut FrameStats, s: &StepStats, soft_speed: f32) {
    frame.substeps += 1;
    frame.too_soft += u32::from(s.max_speed > soft_speed);
    frame.density_error_avg_peak = frame.density_error_avg_peak.max(s.density_error_avg);
    frame.density_error_max_peak = frame.density_error_max_peak.max(s.density_error_max);
    frame.max_speed = frame.max_speed.max(s.max_speed);
    frame.solver_capped +=
        u32::from(s.pressure_hit_max_iterations || s.divergence_hit_max_iterations);
    frame.emitted += s.emitted;
    frame.boundary_active = frame.boundary_active.max(s.boundary_active);
    frame.boundary_placed += s.boundary_placed;
    frame.simulated += s.dt as f64;
    frame.dt_min = frame.dt_min.min(s.dt);
    frame.dt_max = frame.dt_max.max(s.dt);
    frame.pressure_iterations += s.pressure_iterations;
    frame.non_finite += s.non_finite;
    frame.pressure_clamped += s.pressure_clamped;
    frame.removed += s.removed;
    frame.times.accumulate(&s.times);
}
