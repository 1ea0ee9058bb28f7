//! Implicit viscosity (Weiler, Koschier, Brand & Bender 2018, "A physically consistent
//! implicit viscosity solver for SPH fluids", Computer Graphics Forum 37(2)).
//!
//! The standard SPH viscosity operator
//! L(v)_i = 2(d+2) ν Σ_j V/ρ̄_ij ((v_i − v_j)·x_ij)/(|x_ij|² + 0.01h²) ∇W_ij
//!        + 2(d+2) ν_b Σ_b Ψ_b/ρ̂_i ((v_i − v_b)·x_ib)/(|x_ib|² + 0.01h²) ∇W_ib
//! is taken at the *new* velocities: (I − dt L) v' = v*, v* the velocities after the other
//! forces. The fluid term is scaled by [`lattice_normalisation`] so that ν is the fluid's
//! shear viscosity: at h = 2 spacings the standard form's constant 2(d+2) gives 0.70 ν (a
//! lattice-sum error of the form, which the explicit [`super::viscosity`] keeps, as
//! SPlisHSPlasH does). With the symmetric density ρ̄_ij = (ρ̂_i + ρ̂_j)/2 (the paper uses ρ_j) each pair
//! contributes c_ij ∇W_ij x_ijᵀ, a symmetric negative semi-definite 3×3 block, so I − dt L is
//! symmetric positive definite for every dt and ν: it is solved matrix-free by conjugate
//! gradients with a 3×3 block-Jacobi preconditioner, starting from v*. Explicit viscosity
//! needs ν dt/(2r)² ≲ 0.1; this is stable at any value (tested at 1.25 and beyond).
//!
//! Buffers (allocated at the first step, n particles): residual, search direction, its image,
//! preconditioned residual (4 × 12 B) and the inverse diagonal blocks (36 B).

use super::viscosity::lattice_normalisation;
use super::{Effect, EffectContext, EffectKind, bytes_of, sized};
use crate::kernel::Kernel;
use glam::{Mat3, Vec3};
use rayon::prelude::*;

/// Implicit viscosity ν (and ν_b against boundary particles), solved to a relative residual.
#[derive(Debug, Clone, Default)]
pub struct ImplicitViscosity {
    /// Kinematic viscosity ν (m²/s).
    pub kinematic_viscosity: f32,
    /// Kinematic viscosity against boundary particles ν_b (m²/s).
    pub boundary_viscosity: f32,
    /// Relative residual |b − A v| / |b| at which the solve stops.
    pub tolerance: f32,
    /// Most iterations per step.
    pub max_iterations: u32,
    residual: Vec<Vec3>,
    direction: Vec<Vec3>,
    image: Vec<Vec3>,
    preconditioned: Vec<Vec3>,
    inverse_diagonal: Vec<Mat3>,
    last_residual: f32,
    normalisation: f32,
    normalisation_for: (f32, f32),
}

impl ImplicitViscosity {
    /// The solver with these parameters (no buffer until the first step).
    pub fn new(nu: f32, boundary_nu: f32, tolerance: f32, max_iterations: u32) -> Self {
        Self {
            kinematic_viscosity: nu,
            boundary_viscosity: boundary_nu,
            tolerance,
            max_iterations,
            ..Default::default()
        }
    }

    /// Relative residual at which the last solve stopped.
    pub fn last_residual(&self) -> f32 {
        self.last_residual
    }
}

/// The operator's constants for one step.
#[derive(Clone, Copy)]
struct Operator {
    /// dt · 2(d+2) ν V
    fluid: f32,
    /// dt · 2(d+2) ν_b
    boundary: f32,
    eps: f32,
}

impl Operator {
    /// (A u)_i = u_i − dt L(u)_i with the boundary velocities taken as zero (they are on the
    /// right-hand side), for particle `i` with neighbours `fluid` and `boundary`.
    #[inline]
    #[allow(clippy::too_many_arguments)]
    fn apply<K: Kernel>(
        &self,
        ctx: &EffectContext<'_, K>,
        i: usize,
        fluid: &[crate::neighbors::Neighbor],
        boundary: &[crate::neighbors::Neighbor],
        u: &[Vec3],
    ) -> Vec3 {
        let (xi, ui, rho_i) = (ctx.position[i], u[i], ctx.density[i]);
        let mut lu = Vec3::ZERO;
        for n in fluid {
            let j = n.index();
            let x_ij = xi - ctx.position[j];
            let c = 2.0 / ((rho_i + ctx.density[j]) * (x_ij.length_squared() + self.eps));
            lu += n.grad() * (c * (ui - u[j]).dot(x_ij));
        }
        let mut au = ui - lu * self.fluid;
        if self.boundary > 0.0 {
            let (b_pos, b_vol) = (&ctx.boundary.position, &ctx.boundary.volume);
            let mut lb = Vec3::ZERO;
            for n in boundary {
                let k = n.index();
                let x_ib = xi - b_pos[k];
                lb += n.grad() * (b_vol[k] * ui.dot(x_ib) / (x_ib.length_squared() + self.eps));
            }
            au -= lb * (self.boundary / rho_i);
        }
        au
    }
}

fn dot(a: &[Vec3], b: &[Vec3]) -> f64 {
    a.par_iter()
        .with_min_len(1024)
        .zip(b.par_iter())
        .map(|(x, y)| x.dot(*y) as f64)
        .sum()
}

impl Effect for ImplicitViscosity {
    fn kind(&self) -> EffectKind {
        EffectKind::ImplicitViscosity
    }

    fn corrects_velocities(&self) -> bool {
        self.kinematic_viscosity > 0.0 || self.boundary_viscosity > 0.0
    }

    fn correct_velocities<K: Kernel>(
        &mut self,
        ctx: &EffectContext<'_, K>,
        velocity: &mut [Vec3],
    ) -> u32 {
        let n = ctx.len();
        if n == 0 {
            return 0;
        }
        let h = ctx.kernel.support_radius();
        let spacing = ctx.volume.cbrt();
        if self.normalisation_for != (h, spacing) {
            self.normalisation = lattice_normalisation(&ctx.kernel, spacing);
            self.normalisation_for = (h, spacing);
        }
        let op = Operator {
            fluid: ctx.dt * 10.0 * self.kinematic_viscosity * ctx.volume * self.normalisation,
            boundary: ctx.dt * 10.0 * self.boundary_viscosity,
            eps: 0.01 * h * h,
        };
        let residual = sized(&mut self.residual, n);
        let inverse = sized(&mut self.inverse_diagonal, n);
        let (b_pos, b_vel, b_vol) = (
            &ctx.boundary.position,
            &ctx.boundary.velocity,
            &ctx.boundary.volume,
        );

        // residual r = b − A v* (b = v* + dt ν_b-terms of the wall velocities), and the
        // inverse diagonal blocks of A
        let x: &[Vec3] = velocity;
        let b_norm2 = ctx
            .neighbors
            .par_update2(residual, inverse, |i, fluid, boundary, r, inv| {
                let (xi, rho_i) = (ctx.position[i], ctx.density[i]);
                let mut diag = Mat3::ZERO;
                for nb in fluid {
                    let x_ij = xi - ctx.position[nb.index()];
                    let c = 2.0
                        / ((rho_i + ctx.density[nb.index()]) * (x_ij.length_squared() + op.eps));
                    diag += outer(nb.grad() * c, x_ij);
                }
                let mut diag = Mat3::IDENTITY - diag * op.fluid;
                let mut rhs = x[i];
                if op.boundary > 0.0 {
                    let mut wall = Vec3::ZERO;
                    let mut block = Mat3::ZERO;
                    for nb in boundary {
                        let k = nb.index();
                        let x_ib = xi - b_pos[k];
                        let c = b_vol[k] / (x_ib.length_squared() + op.eps);
                        block += outer(nb.grad() * c, x_ib);
                        wall += nb.grad() * (c * b_vel[k].dot(x_ib));
                    }
                    let s = op.boundary / rho_i;
                    diag -= block * s;
                    rhs -= wall * s;
                }
                *inv = if diag.determinant().abs() > 1.0e-12 {
                    diag.inverse()
                } else {
                    Mat3::IDENTITY
                };
                *r = rhs - op.apply(ctx, i, fluid, boundary, x);
                rhs.length_squared() as f64
            });
        let residual: &mut [Vec3] = residual;
        let inverse: &[Mat3] = inverse;
        // |b| below 1 µm/s per particle: nothing moves, stop at the absolute floor
        let floor2 = (n as f64) * 1.0e-12;
        let target2 = (self.tolerance as f64).powi(2) * b_norm2.max(floor2);

        let z = sized(&mut self.preconditioned, n);
        z.par_iter_mut()
            .with_min_len(1024)
            .zip(residual.par_iter())
            .zip(inverse.par_iter())
            .for_each(|((z, r), m)| *z = *m * *r);
        let p = sized(&mut self.direction, n);
        p.copy_from_slice(z);
        let ap = sized(&mut self.image, n);
        let mut rz = dot(residual, z);
        let mut r2 = dot(residual, residual);
        let mut iterations = 0;
        while r2 > target2 && iterations < self.max_iterations {
            let pv: &[Vec3] = p;
            let p_ap = ctx.neighbors.par_update(ap, |i, fluid, boundary, out| {
                *out = op.apply(ctx, i, fluid, boundary, pv);
                out.dot(pv[i]) as f64
            });
            if p_ap <= 0.0 {
                break;
            }
            let alpha = (rz / p_ap) as f32;
            let ap: &[Vec3] = ap;
            r2 = velocity
                .par_iter_mut()
                .with_min_len(1024)
                .zip(residual.par_iter_mut())
                .zip(pv.par_iter().zip(ap.par_iter()))
                .map(|((v, r), (p, ap))| {
                    *v += *p * alpha;
                    *r -= *ap * alpha;
                    r.length_squared() as f64
                })
                .sum();
            iterations += 1;
            if r2 <= target2 {
                break;
            }
            let rz_new: f64 = z
                .par_iter_mut()
                .with_min_len(1024)
                .zip(residual.par_iter())
                .zip(inverse.par_iter())
                .map(|((z, r), m)| {
                    *z = *m * *r;
                    z.dot(*r) as f64
                })
                .sum();
            let beta = (rz_new / rz) as f32;
            rz = rz_new;
            p.par_iter_mut()
                .with_min_len(1024)
                .zip(z.par_iter())
                .for_each(|(p, z)| *p = *z + *p * beta);
        }
        self.last_residual = (r2 / b_norm2.max(floor2)).sqrt() as f32;
        iterations
    }

    fn memory_bytes(&self) -> usize {
        bytes_of(&self.residual)
            + bytes_of(&self.direction)
            + bytes_of(&self.image)
            + bytes_of(&self.preconditioned)
            + bytes_of(&self.inverse_diagonal)
    }
}

/// a bᵀ.
#[inline]
fn outer(a: Vec3, b: Vec3) -> Mat3 {
    Mat3::from_cols(a * b.x, a * b.y, a * b.z)
}
