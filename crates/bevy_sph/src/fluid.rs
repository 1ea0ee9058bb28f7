//! [`FluidParticles`]: the resource that owns the core's fluid world. Particles are data in
//! it, never entities.

use bevy::platform::collections::HashMap;
use bevy::prelude::*;
use sph::emitter::KillVolume;
use sph::prelude::*;
use sph::stats::FrameStats;

/// The fluid: a core [`FluidWorld`] held as a Bevy resource.
///
/// Read particles with [`FluidParticles::world`] (`positions()`, `velocities()`,
/// `densities()`…); add fluid with [`FluidParticles::world_mut`] (`fill_block`,
/// `add_particles`). Colliders and emitters are better added as components
/// ([`crate::SphCollider`], [`crate::FluidEmitter`]), which keep themselves in sync.
#[derive(Resource)]
pub struct FluidParticles {
    world: FluidWorld,
    settings_error: Option<String>,
    effects_error: Option<String>,
    scene_error: Option<String>,
    last_frame: FrameStats,
    pub(crate) emitter_slots: HashMap<Entity, usize>,
    /// The boundary set of each collider entity, so that a despawned entity's set is removed
    /// (a handle of a replaced world finds nothing, so stale entries are harmless).
    pub(crate) collider_sets: HashMap<Entity, sph::boundary::BoundaryId>,
    /// Analytic colliders and kill volumes of the applied scene file; the entity ones are
    /// added to them at every fixed step.
    pub(crate) scene_colliders: Vec<Collider>,
    pub(crate) scene_kill_volumes: Vec<KillVolume>,
}

impl FluidParticles {
    /// A fluid with these core settings.
    pub fn new(settings: SimulationSettings) -> Result<Self, sph::settings::SettingsError> {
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
    }

    /// The core world.
    pub fn world(&self) -> &FluidWorld {
        &self.world
    }

    /// The core world, mutable.
    pub fn world_mut(&mut self) -> &mut FluidWorld {
        &mut self.world
    }

    /// The world with the scene file's analytic colliders and kill volumes.
    pub(crate) fn world_and_scene(&mut self) -> (&mut FluidWorld, &[Collider], &[KillVolume]) {
        (
            &mut self.world,
            &self.scene_colliders,
            &self.scene_kill_volumes,
        )
    }

    /// Number of fluid particles.
    pub fn len(&self) -> usize {
        self.world.len()
    }

    /// True if there is no fluid.
    pub fn is_empty(&self) -> bool {
        self.world.is_empty()
    }

    /// Why the last change of [`crate::SphSettings`] was refused, if it was.
    pub fn settings_error(&self) -> Option<&str> {
        self.settings_error.as_deref()
    }

    pub(crate) fn set_settings_error(&mut self, e: Option<String>) {
        self.settings_error = e;
    }

    /// Why the last change of [`crate::SphEffects`] was refused, if it was (the effects in
    /// force are then the previous ones).
    pub fn effects_error(&self) -> Option<&str> {
        self.effects_error.as_deref()
    }

    pub(crate) fn set_effects_error(&mut self, e: Option<String>) {
        self.effects_error = e;
    }

    /// Why the last scene file asked for ([`crate::LoadSphScene`]) was not applied, naming the
    /// file and the field; the scene running before stays.
    pub fn scene_error(&self) -> Option<&str> {
        self.scene_error.as_deref()
    }

    pub(crate) fn set_scene_error(&mut self, e: Option<String>) {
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
        self.world.clear_fluid();
    }
}
