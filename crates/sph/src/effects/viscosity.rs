//! Explicit viscosity: the standard SPH form and the report's Müller 2003 Laplacian form.
//!
//! - **Standard** (Monaghan 2005, "Smoothed particle hydrodynamics", eq. 6.31 with the
//!   Morris-type denominator; SPlisHSPlasH's `Standard`):
//!   a_i = 2(d+2) ν Σ_j V/ρ̂_j (v_ij·x_ij)/(|x_ij|² + 0.01h²) ∇W_ij, d = 3.
//! - **MullerLaplacian** (Müller, Charypar & Gross 2003, eq. 14, the report's eq. 9):
//!   a_i = (ν/ρ̂_i) Σ_j V (v_j − v_i)/ρ̂_j ∇²W(r_ij), divided by ρ_i to give an acceleration.
//!
//! Both are explicit: a step longer than [`VISCOUS_NUMBER`] · (2r)² / ν blows up, and
//! [`FluidWorld::step_limits`](crate::world::FluidWorld::step_limits) keeps steps below it.

use super::{Effect, EffectContext, EffectKind};
use crate::kernel::Kernel;
use crate::neighbors::NeighborLists;
use crate::settings::ViscosityModel;
use crate::world::VISCOUS_NUMBER;
use glam::Vec3;

/// Explicit viscosity with model `model` and kinematic viscosity ν.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExplicitViscosity {
    /// `Standard` or `MullerLaplacian` (`None` does nothing).
    pub model: ViscosityModel,
    /// Kinematic viscosity ν (m²/s).
    pub kinematic_viscosity: f32,
}

impl ExplicitViscosity {
    /// The viscosity of the settings' `viscosity` and `kinematic_viscosity`, if it does
    /// anything.
    pub fn from_settings(model: ViscosityModel, nu: f32) -> Option<Self> {
        (model != ViscosityModel::None && nu > 0.0).then_some(Self {
            model,
            kinematic_viscosity: nu,
        })
    }
}

impl Effect for ExplicitViscosity {
    fn kind(&self) -> EffectKind {
        EffectKind::Viscosity
    }

    fn accelerates(&self) -> bool {
        self.model != ViscosityModel::None && self.kinematic_viscosity > 0.0
    }

    fn accelerate<K: Kernel>(
        &mut self,
        ctx: &EffectContext<'_, K>,
        velocity: &[Vec3],
        acceleration: &mut [Vec3],
    ) {
        add_viscosity(
            &ctx.kernel,
            self.model,
            self.kinematic_viscosity,
            ctx.volume,
            ctx.position,
            velocity,
            ctx.density,
            ctx.neighbors,
            acceleration,
        );
    }

    fn step_limit(&self, spacing: f32) -> f32 {
        if self.accelerates() {
            VISCOUS_NUMBER * spacing * spacing / self.kinematic_viscosity
        } else {
            f32::INFINITY
        }
    }
}

/// Adds the viscous acceleration of `model` with kinematic viscosity `nu` to `acceleration`.
#[allow(clippy::too_many_arguments)]
pub fn add_viscosity<K: Kernel>(
    kernel: &K,
    model: ViscosityModel,
    nu: f32,
    volume: f32,
    position: &[Vec3],
    velocity: &[Vec3],
    density: &[f32],
    neighbors: &NeighborLists,
    acceleration: &mut [Vec3],
) {
    if nu == 0.0 {
        return;
    }
    let h = kernel.support_radius();
    match model {
        ViscosityModel::None => {}
        ViscosityModel::Standard => {
            // 2 (d + 2) ν Σ_j V/ρ̂_j (v_ij·x_ij)/(|x_ij|² + 0.01 h²) ∇W_ij, d = 3
            let scale = 10.0 * nu * volume;
            let eps = 0.01 * h * h;
            neighbors.par_update(acceleration, |i, fluid, _b, a| {
                let (xi, vi) = (position[i], velocity[i]);
                let mut sum = Vec3::ZERO;
                for n in fluid {
                    let j = n.index();
                    let x_ij = xi - position[j];
                    let v_ij = vi - velocity[j];
                    sum +=
                        n.grad() * (v_ij.dot(x_ij) / ((x_ij.length_squared() + eps) * density[j]));
                }
                *a += sum * scale;
                0.0
            });
        }
        ViscosityModel::MullerLaplacian => {
            // (ν/ρ̂_i) Σ_j V (v_j − v_i)/ρ̂_j ∇²W(r_ij): the report's eq. 9 divided by ρ_i
            neighbors.par_update(acceleration, |i, fluid, _b, a| {
                let (xi, vi) = (position[i], velocity[i]);
                let mut sum = Vec3::ZERO;
                for n in fluid {
                    let j = n.index();
                    let r = (xi - position[j]).length();
                    sum += (velocity[j] - vi) * (kernel.laplacian(r) / density[j]);
                }
                *a += sum * (nu * volume / density[i]);
                0.0
            });
        }
    }
}

/// The factor that makes the standard form's lattice sum exact for a smooth shear: on the rest
/// lattice of `spacing`, 2(d+2) Σ_j V (v_ij·x_ij)/(|x_ij|² + 0.01h²) ∇W_ij applied to
/// v = (y²/2, 0, 0) gives 1/factor instead of ∇²v_x = 1 (the continuum value). With the cubic
/// spline at h = 2 spacings the sum is 0.70: the standard form's effective viscosity is 0.70 ν.
pub fn lattice_normalisation<K: Kernel>(kernel: &K, spacing: f32) -> f32 {
    let h = kernel.support_radius();
    let eps = 0.01 * h * h;
    let volume = spacing * spacing * spacing;
    let n = (h / spacing).ceil() as i32;
    let mut sum = 0.0f64;
    for a in -n..=n {
        for b in -n..=n {
            for c in -n..=n {
                let x = Vec3::new(a as f32, b as f32, c as f32) * spacing;
                let r = x.length();
                if r <= 0.0 || r >= h {
                    continue;
                }
                // v_ij·x_ij = −y²/2 · (−x), ∇W_ij = ∇W(−x): the x-component of the term
                let g = kernel.grad_w(-x, r);
                let vij_dot_xij = (-0.5 * x.y * x.y) * (-x.x);
                sum += (g.x * vij_dot_xij / (r * r + eps)) as f64;
            }
        }
    }
    let laplacian = 10.0 * volume as f64 * sum;
    if laplacian > 0.0 {
        (1.0 / laplacian) as f32
    } else {
        1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::{CubicSpline, WendlandC2};

    #[test]
    fn the_standard_form_is_exact_on_fine_lattices_and_weak_on_coarse_ones() {
        // h = 2 spacings (the default support): 0.70 of the Laplacian
        let coarse = lattice_normalisation(&CubicSpline::new(2.0), 1.0);
        assert!((1.0 / coarse - 0.70).abs() < 0.02, "{}", 1.0 / coarse);
        // finer lattices approach the continuum (the 0.01 h² term keeps a few per cent off)
        let fine = lattice_normalisation(&CubicSpline::new(6.0), 1.0);
        assert!((1.0 / fine - 1.0).abs() < 0.05, "{}", 1.0 / fine);
        let wendland = lattice_normalisation(&WendlandC2::new(6.0), 1.0);
        assert!((1.0 / wendland - 1.0).abs() < 0.05, "{}", 1.0 / wendland);
    }
}
