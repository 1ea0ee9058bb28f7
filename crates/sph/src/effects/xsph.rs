//! XSPH velocity smoothing (Monaghan 1989, "On the problem of penetration in particle
//! methods", J. Comput. Phys. 82; Monaghan 1992, Annu. Rev. Astron. Astrophys. 30, eq. 4.3).
//!
//! Each velocity moves towards the kernel-weighted mean of its neighbours':
//! v_i ← v_i + ε Σ_j V/ρ̄_ij (v_j − v_i) W_ij, ρ̄_ij = (ρ̂_i + ρ̂_j)/2. The weights are symmetric,
//! so momentum is conserved; with ε ≤ 1 and Σ_j V W_ij < 1 (the self term is left out) each
//! new velocity is a convex combination of old ones, so it cannot blow up at any step size.
//! It is applied as the acceleration (ε/dt) Σ_j …, like SPlisHSPlasH's XSPH viscosity, so it
//! runs with the other forces and needs no buffer.

use super::{Effect, EffectContext, EffectKind};
use crate::kernel::Kernel;
use glam::Vec3;

/// XSPH with factor ε.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Xsph {
    /// Smoothing factor ε in [0, 1].
    pub factor: f32,
}

impl Effect for Xsph {
    fn kind(&self) -> EffectKind {
        EffectKind::Xsph
    }

    fn accelerates(&self) -> bool {
        self.factor > 0.0
    }

    fn accelerate<K: Kernel>(
        &mut self,
        ctx: &EffectContext<'_, K>,
        velocity: &[Vec3],
        acceleration: &mut [Vec3],
    ) {
        let scale = self.factor * ctx.volume / ctx.dt;
        let (position, density, kernel) = (ctx.position, ctx.density, ctx.kernel);
        ctx.neighbors.par_update(acceleration, |i, fluid, _b, a| {
            let (xi, vi, rho_i) = (position[i], velocity[i], density[i]);
            let mut sum = Vec3::ZERO;
            for n in fluid {
                let j = n.index();
                let w = kernel.w((xi - position[j]).length());
                sum += (velocity[j] - vi) * (2.0 * w / (rho_i + density[j]));
            }
            *a += sum * scale;
            0.0
        });
    }
}
