//! The GPU backend in the plugin: the switch [`SphSettings::backend`](crate::SphSettings)
//! (`cpu | gpu | auto`, the core's [`Backend`]), the GPU world ([`sph_gpu::GpuWorld`]) on
//! Bevy's own device, and the fall-back to the CPU.
//!
//! # Where it runs
//!
//! The step system of [`SphSystems::Step`](crate::SphSystems::Step) runs the fluid on the
//! backend the switch selects ([`sph_gpu::select_backend_on`]): `cpu` always on the CPU;
//! `auto` on the GPU only when the adapter is a real one (not a software driver such as
//! lavapipe) and every part of the scene is implemented there, else on the CPU; `gpu` on the
//! GPU whenever it can run the scene, and otherwise on the CPU with the reason kept as an
//! error ([`FluidParticles::backend_error`], logged once). What runs, on which adapter and
//! why is [`FluidParticles::backend`].
//!
//! The GPU world is built on the device Bevy renders with: `RenderDevice`, `RenderQueue` and
//! `RenderAdapterInfo` are resources of the main world in Bevy 0.19 (feature `render`), and
//! [`sph_gpu::GpuContext::from_device`] wraps their wgpu handles. An app without them (a
//! `MinimalPlugins` server, or bevy_sph built without `render`) has no device: `auto` runs on
//! the CPU, `gpu` reports that and runs on the CPU.
//!
//! The same systems feed both backends. At each fixed step the CPU world (which keeps the
//! boundary sets, emitters, kill volumes and settings that [`SphSystems`](crate::SphSystems)
//! sync from the components) is compared with the GPU world: kinematic collider poses and
//! velocities, emitter nozzles and kill volumes are copied across; a structural change (a
//! collider or emitter added or removed, a boundary resampled, the settings, guards or effects
//! changed) brings the particles back to the CPU world ([`sph_gpu::GpuWorld::write_to`]) and
//! uploads the world again, or, if the new scene cannot run on the GPU, leaves it on the CPU.
//!
//! # Reading the fluid on the GPU
//!
//! The particles live on the device. [`FluidParticles::positions`],
//! [`FluidParticles::velocities`] and [`FluidParticles::len`] answer gameplay queries on
//! either backend: on the GPU from an asynchronous read-back requested after every fixed
//! step (positions, velocities and ids, 36 bytes per particle) and collected after the next
//! one, so they are **one fixed step old** ([`FluidParticles::readback_latency`];
//! [`FluidParticles::readback_step`] is the step they belong to) and in the device's
//! cell-sorted order (ids in [`FluidParticles::ids`]). [`FluidParticles::world`] is the CPU
//! world: on the GPU its particles are those of the last upload. [`FluidParticles::world_mut`]
//! brings the particles back from the device first (a synchronous read-back) and the world is
//! uploaded again at the next step: use it to add or edit fluid, not every frame.
//!
//! The renderers do not use the read-back: they draw the current step straight from the GPU
//! world's buffers ([`GpuWorld::position_buffer`], [`GpuWorld::velocity_buffer`]), filled into
//! their instance buffer on the device (`crate::render`, feature `render`).
//!
//! # Faults
//!
//! No device, a device lost during a step, a scene over the device's limits, an effect or
//! solver the GPU does not implement: the step logs the error once, keeps it in
//! [`FluidParticles::backend_error`], and continues on the CPU with the same particles (read
//! back from the device if it still answers, else the last read-back, one fixed step old).
//! It is not retried until the switch or the scene's structure changes.

use crate::fluid::FluidParticles;
use bevy::prelude::*;
use sph::boundary::{BoundaryId, BoundaryMotion};
use sph::guards::StepGuards;
use sph::settings::{Backend, SimulationSettings};
use sph::stats::FrameStats;
use sph::world::FluidWorld;
pub use sph_gpu;
pub use sph_gpu::BackendChoice;
use sph_gpu::{GpuContext, GpuError, GpuSnapshot, GpuWorld, PendingSnapshot, select_backend_on};

/// What the fluid runs on: the switch's request and the choice it led to (backend, adapter,
/// reason).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SphBackendStatus {
    /// What [`crate::SphSettings::backend`] asked for.
    pub requested: Backend,
    /// What runs ([`Backend::Cpu`] or [`Backend::Gpu`]), on which adapter, and why.
    pub choice: BackendChoice,
}

impl Default for SphBackendStatus {
    fn default() -> Self {
        Self {
            requested: Backend::Auto,
            choice: BackendChoice::cpu(None, "not selected yet (before the first step)"),
        }
    }
}

/// What makes a GPU world stale: the parts of the CPU world it was built from that it cannot
/// follow in place.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Structure {
    settings: SimulationSettings,
    guards: StepGuards,
    boundaries: Vec<(BoundaryId, usize)>,
    emitters: usize,
    /// The declared effects themselves (a swapped or retuned effect is a change, not only a
    /// changed count), and the custom forces' names (they run on the CPU only).
    effects: Vec<sph::effects::EffectSpec>,
    custom_forces: Vec<String>,
    colliders: usize,
}

impl Structure {
    /// True if `world` still has this structure: the comparison of [`Structure::of`] without
    /// building one (it runs at every fixed step).
    fn matches(&self, world: &FluidWorld) -> bool {
        self.settings == *world.settings()
            && self.guards == world.guards
            && self.boundaries.len() == world.boundaries.iter().count()
            && self
                .boundaries
                .iter()
                .zip(world.boundaries.iter())
                .all(|(&(id, n), (wid, set))| id == wid && n == set.len())
            && self.emitters == world.emitters.len()
            && self.effects == world.effects()
            && self.custom_forces.len() == world.custom_force_names().count()
            && self
                .custom_forces
                .iter()
                .zip(world.custom_force_names())
                .all(|(a, b)| a == b)
            && self.colliders == world.colliders.len()
    }

    fn of(world: &FluidWorld) -> Self {
        Self {
            settings: *world.settings(),
            guards: world.guards,
            boundaries: world
                .boundaries
                .iter()
                .map(|(id, set)| (id, set.len()))
                .collect(),
            emitters: world.emitters.len(),
            effects: world.effects().to_vec(),
            custom_forces: world.custom_force_names().map(str::to_string).collect(),
            colliders: world.colliders.len(),
        }
    }
}

/// The GPU world while it runs, with its read-back.
pub(crate) struct GpuRun {
    pub(crate) world: GpuWorld,
    pending: Option<PendingSnapshot>,
    pub(crate) snapshot: GpuSnapshot,
    structure: Structure,
}

/// The backend's state inside [`FluidParticles`].
#[derive(Default)]
pub(crate) struct BackendState {
    pub(crate) status: SphBackendStatus,
    pub(crate) error: Option<String>,
    pub(crate) run: Option<GpuRun>,
    /// The request and structure the last selection was made for (none: select at the next
    /// step).
    decided_for: Option<(Backend, Structure)>,
    context: Option<GpuContext>,
}

impl BackendState {
    /// Forgets the GPU world without reading it back (the CPU world is replaced or cleared)
    /// and selects again at the next step.
    pub(crate) fn discard(&mut self) {
        self.run = None;
        self.decided_for = None;
    }
}

/// The device a step may use: Bevy's render device in the main world, or why there is none.
pub(crate) type DeviceResult = Result<GpuContext, GpuError>;

/// The error of an app without a render device.
pub(crate) fn no_render_device() -> GpuError {
    GpuError::NoAdapter(if cfg!(feature = "render") {
        "no Bevy RenderDevice in the app (MinimalPlugins, or the render plugin left out)".into()
    } else {
        "bevy_sph was built without its `render` feature: no Bevy RenderDevice".into()
    })
}

impl FluidParticles {
    /// Brings the particles of a running GPU world back into the CPU world (a synchronous
    /// read-back) and drops the GPU world; it is uploaded again at the next step.
    pub(crate) fn bring_back(&mut self) {
        let Some(run) = self.backend.run.take() else {
            return;
        };
        let (world, backend) = self.world_and_backend();
        restore(&run, world, backend);
        backend.decided_for = None;
    }

    /// Advances the fluid by `dt` on the selected backend (the plugin's step system).
    pub(crate) fn advance_on_backend(&mut self, device: impl FnOnce() -> DeviceResult, dt: f32) {
        let frame = step(self, device, dt);
        self.set_last_frame(frame);
    }
}

/// The particles of `run` into `world`: read back from the device, or (if it no longer
/// answers) from the last read-back; the error, if any, is recorded.
fn restore(run: &GpuRun, world: &mut FluidWorld, backend: &mut BackendState) {
    if let Err(e) = run.world.write_to(world) {
        let s = &run.snapshot;
        let p = &mut world.particles;
        p.clear();
        for (x, v) in s.positions.iter().zip(&s.velocities) {
            p.push(*x, *v);
        }
        for (k, id) in s.ids.iter().enumerate() {
            p.id[k] = *id;
        }
        world.set_clock(run.world.time(), run.world.step_count());
        fault(
            backend,
            format!(
                "{e}; continuing on the CPU with the {} particles of the last read-back (step {})",
                s.positions.len(),
                s.step
            ),
        );
    }
}

/// Records a fault: logged once, kept as the backend error, the CPU from now on.
fn fault(backend: &mut BackendState, message: String) {
    if backend.error.as_deref() != Some(message.as_str()) {
        error!("bevy_sph: GPU backend: {message}; the fluid continues on the CPU");
    }
    backend.status.choice = BackendChoice::cpu(
        backend.status.choice.adapter.clone(),
        format!("fell back to the CPU: {message}"),
    );
    backend.error = Some(message);
}

fn step(fluid: &mut FluidParticles, device: impl FnOnce() -> DeviceResult, dt: f32) -> FrameStats {
    let (world, backend) = fluid.world_and_backend();
    let requested = world.settings().backend;
    // a running GPU world that no longer matches comes back to the CPU world
    if let Some(run) = &backend.run
        && (requested == Backend::Cpu || !run.structure.matches(world))
    {
        let run = backend.run.take().expect("checked above");
        restore(&run, world, backend);
        backend.decided_for = None;
    }
    let decided = backend
        .decided_for
        .as_ref()
        .is_some_and(|(r, s)| *r == requested && s.matches(world));
    if !decided {
        select(world, backend, requested, Structure::of(world), device);
    }
    let Some(run) = &mut backend.run else {
        return world.advance(dt);
    };
    // the entities' poses, nozzles and kill volumes of this step
    for (id, set) in world.boundaries.iter() {
        if set.motion == BoundaryMotion::Kinematic
            && let Some(g) = run.world.boundary_mut(id)
        {
            g.pose = set.pose;
            g.linear_velocity = set.linear_velocity;
            g.angular_velocity = set.angular_velocity;
        }
    }
    for (g, c) in run.world.emitters_mut().iter_mut().zip(&world.emitters) {
        g.emitter = c.emitter;
    }
    let result = run
        .world
        .set_kill_volumes(&world.kill_volumes)
        .and_then(|()| run.world.advance(dt))
        .and_then(|frame| {
            if let Some(pending) = run.pending.take() {
                match run.world.take_snapshot(pending)? {
                    Ok(snapshot) => run.snapshot = snapshot,
                    Err(pending) => run.pending = Some(pending),
                }
            }
            if run.pending.is_none() {
                run.pending = Some(run.world.request_snapshot());
            }
            Ok(frame)
        });
    match result {
        Ok(frame) => frame,
        Err(e) => {
            let run = backend.run.take().expect("running");
            restore(&run, world, backend);
            fault(backend, e.to_string());
            backend.decided_for = Some((requested, Structure::of(world)));
            // the step's time is not lost: the CPU takes it
            world.advance(dt)
        }
    }
}

/// Selects the backend for `world` and, for the GPU, uploads it.
fn select(
    world: &FluidWorld,
    backend: &mut BackendState,
    requested: Backend,
    structure: Structure,
    device: impl FnOnce() -> DeviceResult,
) {
    backend.decided_for = Some((requested, structure.clone()));
    let device = match (&backend.context, requested) {
        (_, Backend::Cpu) => Err(GpuError::NoAdapter("not asked for".into())),
        (Some(ctx), _) => Ok(ctx.clone()),
        (None, _) => device(),
    };
    if let Ok(ctx) = &device {
        backend.context = Some(ctx.clone());
    }
    let chosen = select_backend_on(requested, device.as_ref(), world).and_then(|choice| {
        if !choice.is_gpu() {
            return Ok((choice, None));
        }
        let ctx = device.as_ref().map_err(Clone::clone)?;
        let gpu = GpuWorld::from_world(ctx, world)?;
        Ok((choice, Some(gpu)))
    });
    let previous = backend.status.choice.clone();
    backend.status.requested = requested;
    match chosen {
        Ok((choice, gpu)) => {
            if choice != previous {
                info!("bevy_sph: backend {requested} → {choice}");
            }
            backend.error = None;
            backend.status.choice = choice;
            backend.run = gpu.map(|world_gpu| GpuRun {
                snapshot: GpuSnapshot {
                    positions: world.positions().to_vec(),
                    velocities: world.velocities().to_vec(),
                    ids: world.particles.id.clone(),
                    step: world_gpu.step_count(),
                },
                world: world_gpu,
                pending: None,
                structure,
            });
        }
        Err(e) => {
            let adapter = device.as_ref().ok().map(GpuContext::describe);
            backend.status.choice = BackendChoice::cpu(adapter, e.to_string());
            let message = e.to_string();
            if backend.error.as_deref() != Some(message.as_str()) {
                error!(
                    "bevy_sph: backend {requested} refused: {message}; the fluid runs on the CPU"
                );
            }
            backend.error = Some(message);
            backend.run = None;
        }
    }
}

/// Bevy's render device as a [`GpuContext`] (main world), or why there is none.
#[cfg(feature = "render")]
pub(crate) fn render_device(
    device: Option<&bevy::render::renderer::RenderDevice>,
    queue: Option<&bevy::render::renderer::RenderQueue>,
    info: Option<&bevy::render::renderer::RenderAdapterInfo>,
) -> DeviceResult {
    match (device, queue, info) {
        (Some(d), Some(q), Some(i)) => Ok(GpuContext::from_device(
            d.wgpu_device().clone(),
            (**q.0).clone(),
            (*i.0).clone(),
        )),
        _ => Err(no_render_device()),
    }
}
