//! Step guards that act on the state, as opposed to the step-size guards of
//! [`crate::world::StepLimits`]: what keeps a bad start (fluid spawned into a collider, a wall
//! teleported into the water, many particles at one point) from exploding. Each guard counts
//! what it did in [`crate::stats::StepStats`].
//!
//! **Separation speed.** Fluid that overlaps a wall or other fluid is compressed far beyond
//! anything a flow produces (ρ/ρ0 of 1.5 to several hundred), and every pressure solver answers
//! with a velocity in proportion: explicit solvers with p ∝ ρ − ρ0 (or its seventh power),
//! DFSPH by removing the whole overlap in one step, Δv ≈ overlap / dt. Those particles leave at
//! tens of metres per second and go through walls. Like the maximum depenetration velocity of
//! rigid-body engines (PhysX, Unity: 10 m/s by default), the pressure step may not raise a
//! particle's speed above [`StepGuards::max_separation_speed`]: if the pressure solve leaves
//! a particle faster than both that speed and the speed it had before the solve, its velocity
//! is scaled back to the larger of the two. Pressure can still slow down, stop or turn any
//! particle; it only may not *create* speed beyond the limit. Overlaps are then resolved at
//! that speed at most. DFSPH's divergence solve is held to the same limit as its density
//! solve. Counted in [`crate::stats::StepStats::pressure_clamped`].
//!
//! **Coincident particles** (closer than [`crate::neighbors::COINCIDENT`] h) have no kernel
//! gradient between them; the neighbour build gives them one along a direction picked from the
//! pair, deterministically (see [`crate::neighbors`]); pressure then separates them, at the
//! separation speed at most.

use glam::Vec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Default [`StepGuards::max_separation_speed`]: 10 m/s, the default maximum depenetration
/// velocity of PhysX and Unity. Pressure-driven speeds of flows a game meets stay below it (a
/// 5 m/s impact splashes at 9.9 m/s in `sph stability` case 7d; a dam-break front from a fluid
/// started at the walls' rest gap, [`crate::sampling::WALL_REST_GAP`], is unchanged by it). A
/// scene that spawns fluid into a collider sets it lower, to its own flow speed; `inf` turns
/// the guard off.
pub const DEFAULT_MAX_SEPARATION_SPEED: f32 = 10.0;

/// Guards on the state of a step (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StepGuards {
    /// Largest speed the pressure solve may give a particle (m/s); a particle that was
    /// faster before the solve keeps at most its speed. `f32::INFINITY` turns the guard off.
    pub max_separation_speed: f32,
}

impl Default for StepGuards {
    fn default() -> Self {
        Self {
            max_separation_speed: DEFAULT_MAX_SEPARATION_SPEED,
        }
    }
}

impl StepGuards {
    /// Checks the limits: `max_separation_speed` must be positive (infinity: off); the error
    /// names the field under `prefix` (e.g. `guards.`).
    pub fn validate(&self, prefix: &str) -> Result<(), crate::error::ValidationError> {
        crate::settings::check(
            self.max_separation_speed > 0.0,
            &format!("{prefix}max_separation_speed"),
            format!(
                "must be a positive speed in m/s, or inf for no limit (got {})",
                self.max_separation_speed
            ),
        )
    }

    /// True if the separation-speed guard acts (a positive, finite limit).
    pub fn limits_separation(&self) -> bool {
        self.max_separation_speed.is_finite() && self.max_separation_speed > 0.0
    }
}

/// Copies `velocity` into `before` (reusing its buffer).
pub fn snapshot(before: &mut Vec<Vec3>, velocity: &[Vec3]) {
    before.clear();
    before.extend_from_slice(velocity);
}

/// Scales back every velocity that the pressure solve made faster than both `limit` and the
/// particle's speed `before` it; returns how many were scaled.
pub fn limit_separation(before: &[Vec3], velocity: &mut [Vec3], limit: f32) -> usize {
    debug_assert_eq!(before.len(), velocity.len());
    velocity
        .par_iter_mut()
        .with_min_len(1024)
        .zip(before.par_iter())
        .map(|(v, v0)| {
            let cap2 = v0.length_squared().max(limit * limit);
            let v2 = v.length_squared();
            if v2 > cap2 && v2.is_finite() {
                *v *= (cap2 / v2).sqrt();
                1
            } else {
                0
            }
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pressure_may_slow_down_but_not_create_speed_beyond_the_limit() {
        let before = [Vec3::ZERO, Vec3::X * 5.0, Vec3::X * 5.0, Vec3::ZERO];
        let mut v = [
            Vec3::Y * 30.0, // resting particle thrown out: limited to 2
            Vec3::X * -4.0, // turned around, slower: kept
            Vec3::X * 8.0,  // sped up beyond 5: back to 5
            Vec3::Y * 1.5,  // within the limit: kept
        ];
        assert_eq!(limit_separation(&before, &mut v, 2.0), 2);
        assert!((v[0] - Vec3::Y * 2.0).length() < 1e-5);
        assert_eq!(v[1], Vec3::X * -4.0);
        assert!((v[2] - Vec3::X * 5.0).length() < 1e-5);
        assert_eq!(v[3], Vec3::Y * 1.5);
    }
}
