//! [`FluidParticles`]: the resource that owns the core's fluid world. Particles are data in
//! it, never entities.

use bevy::platform::collections::HashMap;
use bevy::prelude::*;
use sph::emitter::KillVolume;
use sph::error::ValidationError;
use sph::prelude::*;
use sph::stats::FrameStats;

/// The fluid: a core [`FluidWorld`] held as a Bevy resource, stepped on the CPU or on the
/// GPU ([`crate::gpu`], [`FluidParticles::backend`]).
///
/// Read particles with [`FluidParticles::positions`], [`FluidParticles::velocities`] and
/// [`FluidParticles::len`] on either backend (on the GPU an asynchronous read-back, one fixed
/// step old), or on the CPU backend with [`FluidParticles::world`] (`densities()`,
/// `pressures()`…); add fluid with [`FluidParticles::world_mut`] (`fill_block`,
/// `add_particles`). Colliders and emitters are better added as components
/// ([`crate::SphCollider`], [`crate::FluidEmitter`]), which keep themselves in sync.
#[derive(Resource)]
pub struct FluidParticles {
    world: FluidWorld,
    settings_error: Option<ValidationError>,
    effects_error: Option<ValidationError>,
    scene_error: Option<ValidationError>,
    last_frame: FrameStats,
    pub(crate) emitter_slots: HashMap<Entity, usize>,
    /// The boundary set of each collider entity, so that a despawned entity's set is removed
    /// (a handle of a replaced world finds nothing, so stale entries are harmless).
    pub(crate) collider_sets: HashMap<Entity, sph::boundary::BoundaryId>,
    /// Analytic colliders and kill volumes of the applied scene file; the entity ones are
    /// added to them at every fixed step.
    pub(crate) scene_colliders: Vec<Collider>,
    pub(crate) scene_kill_volumes: Vec<KillVolume>,
    /// The backend: the selection, the GPU world while it runs, its error.
    pub(crate) backend: crate::gpu::BackendState,
}

impl FluidParticles {
    /// A fluid with these core settings.
    pub fn new(settings: SimulationSettings) -> Result<Self, ValidationError> {
        Ok(Self {
            world: FluidWorld::new(settings)?,
            settings_error: None,
            effects_error: None,
            scene_error: None,
            last_frame: FrameStats::default(),
            emitter_slots: HashMap::default(),
            collider_sets: HashMap::default(),
            scene_colliders: Vec::new(),
            scene_kill_volumes: Vec::new(),
            backend: Default::default(),
        })
    }

    /// Replaces the world by a scene's: its colliders and kill volumes are kept as the scene's
    /// (the entity ones are added to them at every step), the entity emitters are added again.
    pub(crate) fn replace_world(&mut self, world: FluidWorld) {
        self.scene_colliders = world.colliders.clone();
        self.scene_kill_volumes = world.kill_volumes.clone();
        self.world = world;
        self.emitter_slots.clear();
        self.settings_error = None;
        self.effects_error = None;
        self.scene_error = None;
        self.last_frame = FrameStats::default();
        self.backend.discard();
        self.backend.error = None;
    }

    /// The core world. On the GPU backend its particles are those of the last upload (its
    /// settings, boundaries, emitters and kill volumes are current): read the particles with
    /// [`FluidParticles::positions`] and [`FluidParticles::velocities`].
    pub fn world(&self) -> &FluidWorld {
        &self.world
    }

    /// The core world, mutable. On the GPU backend the particles are first brought back from
    /// the device (a synchronous read-back), and the world is uploaded again at the next step
    /// with what was changed: call it to add or edit fluid, not every frame.
    pub fn world_mut(&mut self) -> &mut FluidWorld {
        self.bring_back();
        &mut self.world
    }

    /// The core world, mutable, without a read-back: for the plugin's systems, which change
    /// what the GPU world follows (poses, nozzles, kill volumes) or rebuilds it from.
    pub(crate) fn core_mut(&mut self) -> &mut FluidWorld {
        &mut self.world
    }

    pub(crate) fn world_and_backend(&mut self) -> (&mut FluidWorld, &mut crate::gpu::BackendState) {
        (&mut self.world, &mut self.backend)
    }

    /// What the fluid runs on: the switch's request, and the backend, adapter and reason it
    /// chose (selected at the first fixed step and again when the switch or the scene
    /// changes).
    pub fn backend(&self) -> &crate::gpu::SphBackendStatus {
        &self.backend.status
    }

    /// Why the GPU backend was refused or stopped (no device, a lost device, a device limit,
    /// an effect it does not implement), if it was; the fluid then runs on the CPU. Logged
    /// once.
    pub fn backend_error(&self) -> Option<&str> {
        self.backend.error.as_deref()
    }

    /// The GPU world while the fluid runs on the GPU.
    pub fn gpu_world(&self) -> Option<&sph_gpu::GpuWorld> {
        self.backend.run.as_ref().map(|r| &r.world)
    }

    /// Positions (m) of the fluid particles: the CPU world's, or on the GPU the last
    /// asynchronous read-back ([`FluidParticles::readback_latency`] fixed steps old, in the
    /// device's order).
    pub fn positions(&self) -> &[Vec3] {
        match &self.backend.run {
            Some(r) => &r.snapshot.positions,
            None => self.world.positions(),
        }
    }

    /// Velocities (m/s), as [`FluidParticles::positions`].
    pub fn velocities(&self) -> &[Vec3] {
        match &self.backend.run {
            Some(r) => &r.snapshot.velocities,
            None => self.world.velocities(),
        }
    }

    /// Stable particle ids, in the order of [`FluidParticles::positions`].
    pub fn ids(&self) -> &[u32] {
        match &self.backend.run {
            Some(r) => &r.snapshot.ids,
            None => &self.world.particles.id,
        }
    }

    /// How many fixed steps [`FluidParticles::positions`] lag behind the simulation: 0 on the
    /// CPU, 1 on the GPU (a read-back requested after a step is collected after the next).
    pub fn readback_latency(&self) -> u64 {
        u64::from(self.backend.run.is_some())
    }

    /// The simulation step whose end [`FluidParticles::positions`] show.
    pub fn readback_step(&self) -> u64 {
        match &self.backend.run {
            Some(r) => r.snapshot.step,
            None => self.world.step_count(),
        }
    }

    /// The world with the scene file's analytic colliders and kill volumes.
    pub(crate) fn world_and_scene(&mut self) -> (&mut FluidWorld, &[Collider], &[KillVolume]) {
        (
            &mut self.world,
            &self.scene_colliders,
            &self.scene_kill_volumes,
        )
    }

    /// Number of fluid particles now (on the GPU the device's count, without latency).
    pub fn len(&self) -> usize {
        match &self.backend.run {
            Some(r) => r.world.len(),
            None => self.world.len(),
        }
    }

    /// True if there is no fluid.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Simulated time (s) of the backend that runs.
    pub fn time(&self) -> f64 {
        match &self.backend.run {
            Some(r) => r.world.time(),
            None => self.world.time(),
        }
    }

    /// Why the last change of [`crate::SphSettings`] was refused, if it was.
    pub fn settings_error(&self) -> Option<&ValidationError> {
        self.settings_error.as_ref()
    }

    pub(crate) fn set_settings_error(&mut self, e: Option<ValidationError>) {
        self.settings_error = e;
    }

    /// Why the last change of [`crate::SphEffects`] was refused, if it was (the effects in
    /// force are then the previous ones).
    pub fn effects_error(&self) -> Option<&ValidationError> {
        self.effects_error.as_ref()
    }

    pub(crate) fn set_effects_error(&mut self, e: Option<ValidationError>) {
        self.effects_error = e;
    }

    /// Why the last scene file asked for ([`crate::LoadSphScene`]) was not applied, naming the
    /// file and the field; the scene running before stays.
    pub fn scene_error(&self) -> Option<&ValidationError> {
        self.scene_error.as_ref()
    }

    pub(crate) fn set_scene_error(&mut self, e: Option<ValidationError>) {
        self.scene_error = e;
    }

    /// Statistics of the last fixed step (its substeps, their cost, the last substep).
    pub fn last_frame(&self) -> &FrameStats {
        &self.last_frame
    }

    pub(crate) fn set_last_frame(&mut self, f: FrameStats) {
        self.last_frame = f;
    }

    /// Removes every fluid particle; boundaries, colliders and emitters stay. Settings that
    /// only apply on reset (the particle radius) take effect at the next fixed step.
    pub fn clear_fluid(&mut self) {
        self.backend.discard();
        self.world.clear_fluid();
    }
}
