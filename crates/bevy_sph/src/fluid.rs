//! [`FluidParticles`]: the resource that owns the core's fluid world. Particles are data in
//! it, never entities.

use bevy::platform::collections::HashMap;
use bevy::prelude::*;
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
    last_frame: FrameStats,
    pub(crate) emitter_slots: HashMap<Entity, usize>,
}

impl FluidParticles {
    /// A fluid with these core settings.
    pub fn new(settings: SimulationSettings) -> Result<Self, sph::settings::SettingsError> {
        Ok(Self {
            world: FluidWorld::new(settings)?,
            settings_error: None,
            last_frame: FrameStats::default(),
            emitter_slots: HashMap::default(),
        })
    }

    /// The core world.
    pub fn world(&self) -> &FluidWorld {
        &self.world
    }

    /// The core world, mutable.
    pub fn world_mut(&mut self) -> &mut FluidWorld {
        &mut self.world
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
