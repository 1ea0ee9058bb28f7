//! Forces a program adds to the fluid: [`CustomForce`].
//!
//! The built-in effects are a closed list ([`super::EffectSpec`], declared in scene files). A
//! game that wants wind over a lake, a whirlpool, buoyancy of a gas, or a magnet for a magic
//! liquid implements [`CustomForce`] and adds it with
//! [`FluidWorld::add_custom_force`](crate::world::FluidWorld::add_custom_force). It runs in
//! every step with the built-in acceleration effects (after the divergence solve, before the
//! pressure solve, so the pressure solve keeps the water incompressible under it), sees the
//! same state they see ([`ForceState`]), and is timed like them: its wall time of the last
//! step is in [`FluidWorld::custom_forces`](crate::world::FluidWorld::custom_forces), and the
//! sum of all custom forces in [`PhaseTimes::custom_ms`](crate::stats::PhaseTimes::custom_ms)
//! (the Bevy plugin shows both as diagnostics).
//!
//! ```
//! use sph::effects::custom::{CustomForce, ForceState};
//! use sph::prelude::*;
//!
//! /// A steady wind that pushes the water above `height` along +x.
//! struct Wind { height: f32, strength: f32 }
//!
//! impl CustomForce for Wind {
//!     fn name(&self) -> &str { "wind" }
//!     fn accelerate(&mut self, state: &ForceState<'_>, acceleration: &mut [Vec3]) {
//!         for (a, p) in acceleration.iter_mut().zip(state.position) {
//!             if p.y > self.height { a.x += self.strength; }
//!         }
//!     }
//! }
//!
//! let mut world = FluidWorld::new(SimulationSettings::default()).unwrap();
//! world.add_custom_force(Wind { height: 0.2, strength: 3.0 }).unwrap();
//! assert_eq!(world.custom_forces()[0].0, "wind");
//! ```

use crate::boundary::Boundaries;
use crate::error::ValidationError;
use crate::neighbors::NeighborLists;
use glam::Vec3;
use std::fmt;
use std::sync::{Arc, Mutex};

/// What a custom force sees in a step: the state after the neighbour search and the divergence
/// solve (cell-sorted: index `i` of every slice is the same particle, but the order changes
/// from step to step).
pub struct ForceState<'a> {
    /// Step size (s).
    pub dt: f32,
    /// Rest density ρ0 (kg/m³).
    pub rest_density: f32,
    /// Rest volume of a fluid particle (m³); its mass is ρ0 times it.
    pub volume: f32,
    /// Positions (m).
    pub position: &'a [Vec3],
    /// Velocities at the start of the non-pressure phase (m/s).
    pub velocity: &'a [Vec3],
    /// Normalised densities ρ/ρ0.
    pub density: &'a [f32],
    /// Neighbour lists (fluid and boundary neighbours, with kernel gradients).
    pub neighbors: &'a NeighborLists,
    /// Boundary particles.
    pub boundary: &'a Boundaries,
}

/// A force a program adds to the fluid (see the [module docs](self)).
pub trait CustomForce: Send + 'static {
    /// The name its cost and refusals are shown under (unique within a world).
    fn name(&self) -> &str;

    /// Adds this force's accelerations (m/s²) to `acceleration`, one per particle (it already
    /// holds gravity and the built-in effects' accelerations).
    fn accelerate(&mut self, state: &ForceState<'_>, acceleration: &mut [Vec3]);

    /// Largest stable step (s) at lattice spacing `spacing` (m), for an explicit force that
    /// bounds it (a stiff spring, a strong drag); the step control keeps the steps below it.
    /// Infinite by default.
    fn step_limit(&self, _spacing: f32) -> f32 {
        f32::INFINITY
    }
}

/// A custom force in a world, and its wall time in the last step. Cloning a world shares its
/// custom forces (they are one object behind a lock).
#[derive(Clone)]
pub(crate) struct CustomSlot {
    pub(crate) name: String,
    pub(crate) force: Arc<Mutex<dyn CustomForce>>,
    pub(crate) last_ms: f64,
}

impl fmt::Debug for CustomSlot {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("CustomForce")
            .field("name", &self.name)
            .field("last_ms", &self.last_ms)
            .finish()
    }
}

impl CustomSlot {
    pub(crate) fn new(
        force: impl CustomForce,
        taken: &[CustomSlot],
    ) -> Result<Self, ValidationError> {
        let name = force.name().to_string();
        if name.trim().is_empty() {
            return Err(ValidationError::new(
                "custom_forces",
                "a custom force needs a name (its cost is shown under it)",
            ));
        }
        if taken.iter().any(|s| s.name == name) {
            return Err(ValidationError::new(
                format!("custom_forces.{name}"),
                "a custom force of this name is already added",
            ));
        }
        Ok(Self {
            name,
            force: Arc::new(Mutex::new(force)),
            last_ms: 0.0,
        })
    }

    /// Runs the force; a force that panicked before leaves its lock poisoned and is skipped
    /// (the step goes on without it).
    pub(crate) fn accelerate(&mut self, state: &ForceState<'_>, acceleration: &mut [Vec3]) {
        if let Ok(mut force) = self.force.lock() {
            force.accelerate(state, acceleration);
        }
    }

    pub(crate) fn step_limit(&self, spacing: f32) -> f32 {
        self.force
            .lock()
            .map_or(f32::INFINITY, |f| f.step_limit(spacing))
    }
}
