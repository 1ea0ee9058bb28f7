//! Friction against boundary particles: viscosity between the fluid and the walls.
//!
//! Akinci, Ihmsen, Akinci, Solenthaler & Teschner 2012 ("Versatile rigid-fluid coupling for
//! incompressible SPH") couple fluid and boundary particles with a viscous term as well as
//! pressure; without it Akinci boundaries are perfectly slippery. The form here is the fluid's
//! standard viscosity with the boundary particle's mass ρ0 Ψ_b in place of a fluid neighbour's
//! (SPlisHSPlasH's boundary viscosity):
//! a_i = 2(d+2) ν_b Σ_b (Ψ_b/ρ̂_i) ((v_i − v_b)·x_ib)/(|x_ib|² + 0.01h²) ∇W_ib, d = 3, with the
//! boundary particles' velocities v_b (moving walls drag the fluid along). It is explicit:
//! steps are bounded by [`VISCOUS_NUMBER`] · (2r)² / ν_b like explicit viscosity.

use super::{Effect, EffectContext, EffectKind};
use crate::kernel::Kernel;
use crate::world::VISCOUS_NUMBER;
use glam::Vec3;

/// Boundary friction with kinematic viscosity ν_b against the walls.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoundaryFriction {
    /// Kinematic viscosity against the boundary ν_b (m²/s).
    pub kinematic_viscosity: f32,
}

impl Effect for BoundaryFriction {
    fn kind(&self) -> EffectKind {
        EffectKind::BoundaryFriction
    }

    fn accelerates(&self) -> bool {
        self.kinematic_viscosity > 0.0
    }

    fn accelerate<K: Kernel>(
        &mut self,
        ctx: &EffectContext<'_, K>,
        velocity: &[Vec3],
        acceleration: &mut [Vec3],
    ) {
        let b = ctx.boundary;
        if b.position.is_empty() {
            return;
        }
        let h = ctx.kernel.support_radius();
        let eps = 0.01 * h * h;
        let scale = 10.0 * self.kinematic_viscosity;
        let (position, density) = (ctx.position, ctx.density);
        let (b_pos, b_vel, b_vol) = (&b.position, &b.velocity, &b.volume);
        ctx.neighbors
            .par_update(acceleration, |i, _fluid, boundary, a| {
                if boundary.is_empty() {
                    return 0.0;
                }
                let (xi, vi) = (position[i], velocity[i]);
                let mut sum = Vec3::ZERO;
                for n in boundary {
                    let k = n.index();
                    let x_ib = xi - b_pos[k];
                    let v_ib = vi - b_vel[k];
                    sum += n.grad() * (b_vol[k] * v_ib.dot(x_ib) / (x_ib.length_squared() + eps));
                }
                *a += sum * (scale / density[i]);
                0.0
            });
    }

    fn step_limit(&self, spacing: f32) -> f32 {
        if self.accelerates() {
            VISCOUS_NUMBER * spacing * spacing / self.kinematic_viscosity
        } else {
            f32::INFINITY
        }
    }
}
