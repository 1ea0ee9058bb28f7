//! Vorticity confinement (Fedkiw, Stam & Jensen 2001, "Visual simulation of smoke"; for SPH
//! and position-based fluids: Macklin & Müller 2013, "Position based fluids", §6).
//!
//! Numerical dissipation (and explicit viscosity) smears vortices out. Confinement measures
//! the vorticity ω_i = (∇×v)_i = Σ_j V/ρ̂_j (v_i − v_j) × ∇W_ij, its location vector
//! N_i = η_i/|η_i| with η_i = ∇|ω|_i = Σ_j V/ρ̂_j (|ω_j| − |ω_i|) ∇W_ij (pointing to the
//! vortex core), and adds the acceleration a_i = ε (N_i × ω_i), which spins the fluid around
//! the core in the direction it already turns. ε (m/s) sets the strength. One buffer: ω.

use super::{Effect, EffectContext, EffectKind, bytes_of, sized};
use crate::kernel::Kernel;
use glam::Vec3;

/// Vorticity confinement with strength ε.
#[derive(Debug, Clone, Default)]
pub struct VorticityConfinement {
    /// Strength ε (m/s).
    pub strength: f32,
    omega: Vec<Vec3>,
}

impl VorticityConfinement {
    /// Confinement of strength ε (no buffer until its first step).
    pub fn new(strength: f32) -> Self {
        Self {
            strength,
            omega: Vec::new(),
        }
    }

    /// The vorticity of the last step, one per particle.
    pub fn vorticity(&self) -> &[Vec3] {
        &self.omega
    }
}

/// Writes the SPH curl of `velocity` into `omega`: ω_i = Σ_j V/ρ̂_j (v_i − v_j) × ∇W_ij.
pub fn curl<K: Kernel>(ctx: &EffectContext<'_, K>, velocity: &[Vec3], omega: &mut [Vec3]) {
    let (volume, density) = (ctx.volume, ctx.density);
    ctx.neighbors.par_update(omega, |i, fluid, _b, w| {
        let vi = velocity[i];
        let mut sum = Vec3::ZERO;
        for n in fluid {
            let j = n.index();
            sum += (vi - velocity[j]).cross(n.grad()) / density[j];
        }
        *w = sum * volume;
        0.0
    });
}

impl Effect for VorticityConfinement {
    fn kind(&self) -> EffectKind {
        EffectKind::VorticityConfinement
    }

    fn accelerates(&self) -> bool {
        self.strength > 0.0
    }

    fn accelerate<K: Kernel>(
        &mut self,
        ctx: &EffectContext<'_, K>,
        velocity: &[Vec3],
        acceleration: &mut [Vec3],
    ) {
        let omega = sized(&mut self.omega, ctx.len());
        curl(ctx, velocity, omega);
        let omega: &[Vec3] = omega;
        let (density, eps) = (ctx.density, self.strength);
        ctx.neighbors.par_update(acceleration, |i, fluid, _b, a| {
            let wi = omega[i];
            let mag_i = wi.length();
            let mut eta = Vec3::ZERO;
            for n in fluid {
                let j = n.index();
                eta += n.grad() * ((omega[j].length() - mag_i) / density[j]);
            }
            // N_i = η_i/|η_i| (the factor V of η cancels)
            let len = eta.length();
            if len > f32::MIN_POSITIVE {
                *a += (eta / len).cross(wi) * eps;
            }
            0.0
        });
    }

    fn memory_bytes(&self) -> usize {
        bytes_of(&self.omega)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::boundary::Boundaries;
    use crate::grid::CellGrid;
    use crate::kernel::CubicSpline;
    use crate::neighbors::{DensityFields, NeighborLists};

    #[test]
    fn the_curl_of_a_solid_rotation_is_twice_its_angular_velocity() {
        let d = 0.05;
        let h = 2.0 * d;
        let kernel = CubicSpline::new(h);
        let mut pts = crate::emitter::lattice(Vec3::ZERO, [12, 12, 12], d);
        let mut grid = CellGrid::new(h);
        grid.build(&mut pts);
        let n = pts.len();
        let (mut rho, mut c) = (vec![0.0; n], vec![0; n]);
        let (mut g, mut sq) = (vec![Vec3::ZERO; n], vec![0.0; n]);
        let mut lists = NeighborLists::default();
        let boundary = Boundaries::default();
        lists.build(
            &kernel,
            &pts,
            &grid,
            &boundary,
            d * d * d,
            DensityFields {
                density: &mut rho,
                gradient_sum: &mut g,
                gradient_square_sum: &mut sq,
                boundary_gradient_sum: &mut vec![Vec3::ZERO; n],
                boundary_motion_rate: &mut vec![0.0; n],
                neighbor_count: &mut c,
            },
        );
        let spin = Vec3::new(0.3, -1.0, 0.5);
        let velocity: Vec<Vec3> = pts.iter().map(|p| spin.cross(*p)).collect();
        let ctx = EffectContext {
            kernel,
            dt: 1.0e-3,
            rest_density: 1000.0,
            volume: d * d * d,
            position: &pts,
            density: &rho,
            neighbors: &lists,
            boundary: &boundary,
        };
        let mut omega = vec![Vec3::ZERO; n];
        curl(&ctx, &velocity, &mut omega);
        let inside = pts
            .iter()
            .position(|p| (*p - Vec3::splat(0.3)).length() < 1e-4)
            .unwrap();
        let w = omega[inside];
        // 2 % off on this coarse lattice (h = 2 spacings)
        assert!((w - 2.0 * spin).length() < 0.05 * spin.length(), "{w}");
    }
}
