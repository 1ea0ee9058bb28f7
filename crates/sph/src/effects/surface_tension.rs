//! Surface tension and adhesion (Akinci, Akinci & Teschner 2013, "Versatile surface tension
//! and adhesion for SPH fluids", ACM TOG 32(6)).
//!
//! Per unit mass, with K_ij = 2ρ0/(ρ_i + ρ_j) (which evens out the deficit of neighbours at
//! the surface):
//!
//! - cohesion: −γ Σ_j K_ij λ V_j C(r_ij) x̂_ij, with the cohesion kernel C (eq. 2), attractive
//!   for h/2 < r ≤ h and repulsive below;
//! - curvature: −γ Σ_j K_ij (n_i − n_j), with the scaled normals n_i = h Σ_j m_j/ρ_j ∇W_ij
//!   (eq. 5), which vanish inside the fluid: it acts at the surface only;
//! - adhesion to boundary particles: −β Σ_b λ Ψ_b A(r_ib) x̂_ib, with the adhesion kernel A
//!   (eq. 7), attractive for h/2 < r ≤ h.
//!
//! **Two changes to the paper**, both measured (`tests/tests/effects_surface_tension.rs`):
//!
//! 1. *Units.* The paper weights cohesion and adhesion by the neighbour's mass m_j (kg) and
//!    the curvature term by 1, so their balance depends on the unit of mass: in SI with water
//!    (ρ0 = 1000 kg/m³) cohesion outweighs curvature by λ = 1000. Here both are per volume
//!    (V C and Ψ A are dimensionless) and λ = [`COHESION_WEIGHT`] = 100 is fixed. At the
//!    paper's λ = 1000 the pairwise cohesion freezes a small drop into a lattice: a deformed
//!    drop (R = 8 spacings) relaxes to a permanently deformed shape without oscillating; at
//!    λ = 100 it oscillates about the sphere, as a liquid drop does.
//! 2. *Parameters in N/m.* The paper does not relate γ to a surface tension. Here the scene
//!    gives σ (N/m), and γ = σ / (κ ρ0 h²) with κ = [`SIGMA_PER_GAMMA`] = 2.8, measured from
//!    the l = 2 oscillation period of drops (Rayleigh 1879: ω² = 8σ/(ρR³)). The model's σ
//!    grows less than linearly with γ: the κ that matches each drop was 3.2 (R = 8 and 10
//!    spacings, σ = 0.5 and 1 N/m), 2.5 (R = 8, σ = 2) and 2.0 (R = 10, σ = 4); with 2.8 the
//!    periods are within −7 % … +18 % of Rayleigh's over that range.
//!    The adhesion is given the same way: β is the γ of a surface tension of `adhesion` N/m.
//!    The adhesion kernel is much weaker than the cohesion kernel (0.007/h³ against 32/(π h³)
//!    at their peaks): holding one layer of water under a ceiling against gravity takes about
//!    30 N/m at h = 2 cm (tested against the force balance).
//!
//! Thin films are weak: between two layers of particles the curvature term, whose normals
//! point into the film from both faces, pushes the layers apart about as hard as cohesion
//! pulls them together (measured: under a ceiling with adhesion, a two-layer film at
//! σ = 10 N/m keeps its top layer only).
//!
//! κ was measured with the cubic spline kernel and h = 4r; other kernels change the normals
//! and so the effective σ somewhat.

use super::{Effect, EffectContext, EffectKind, bytes_of, sized};
use crate::kernel::Kernel;
use glam::Vec3;
use rayon::prelude::*;
use std::f32::consts::PI;

/// λ: weight of the cohesion and adhesion terms against the curvature term (see the module
/// documentation).
pub const COHESION_WEIGHT: f32 = 100.0;

/// κ in σ = κ ρ0 γ h²: the surface tension (N/m) the model gives per unit coefficient γ
/// (m/s²), measured from drop oscillations (see the module documentation).
pub const SIGMA_PER_GAMMA: f32 = 2.8;

/// The model's coefficient γ (m/s²) for surface tension `sigma` (N/m), rest density ρ0 and
/// support radius h.
pub fn coefficient(sigma: f32, rest_density: f32, support_radius: f32) -> f32 {
    sigma / (SIGMA_PER_GAMMA * rest_density * support_radius * support_radius)
}

/// The cohesion kernel C(r) of Akinci et al. 2013 (eq. 2), support radius h.
#[derive(Debug, Clone, Copy)]
pub struct CohesionKernel {
    h: f32,
    k: f32,
    tail: f32,
}

impl CohesionKernel {
    /// The kernel for support radius `h`.
    pub fn new(h: f32) -> Self {
        let h3 = h * h * h;
        Self {
            h,
            k: 32.0 / (PI * h3 * h3 * h3),
            tail: h3 * h3 / 64.0,
        }
    }

    /// C(r): 32/(π h⁹) · {(h−r)³r³ for h/2 < r ≤ h; 2(h−r)³r³ − h⁶/64 for 0 < r ≤ h/2}.
    #[inline]
    pub fn c(&self, r: f32) -> f32 {
        if r > self.h || r <= 0.0 {
            return 0.0;
        }
        let a = (self.h - r) * r;
        let a3 = a * a * a;
        if 2.0 * r > self.h {
            self.k * a3
        } else {
            self.k * (2.0 * a3 - self.tail)
        }
    }

    /// C(r)/r, what the force multiplies x_ij by: without a division for h/2 < r ≤ h (most
    /// neighbours), where it is 32/(π h⁹) (h−r)³r².
    #[inline]
    pub fn c_over_r(&self, r: f32) -> f32 {
        if r > self.h || r <= 0.0 {
            return 0.0;
        }
        let d = self.h - r;
        let b = d * d * d * r * r;
        if 2.0 * r > self.h {
            self.k * b
        } else {
            self.k * (2.0 * b - self.tail / r)
        }
    }
}

/// The adhesion kernel A(r) of Akinci et al. 2013 (eq. 7), support radius h.
#[derive(Debug, Clone, Copy)]
pub struct AdhesionKernel {
    h: f32,
    inv_h: f32,
    k: f32,
}

impl AdhesionKernel {
    /// The kernel for support radius `h`.
    pub fn new(h: f32) -> Self {
        Self {
            h,
            inv_h: 1.0 / h,
            k: 0.007 / h.powf(3.25),
        }
    }

    /// A(r): 0.007/h^3.25 · (−4r²/h + 6r − 2h)^¼ for h/2 < r ≤ h, else 0.
    #[inline]
    pub fn a(&self, r: f32) -> f32 {
        if r > self.h || 2.0 * r <= self.h {
            return 0.0;
        }
        let s = -4.0 * r * r * self.inv_h + 6.0 * r - 2.0 * self.h;
        self.k * s.max(0.0).sqrt().sqrt()
    }
}

/// Surface tension σ and adhesion after Akinci et al. 2013.
#[derive(Debug, Clone, Default)]
pub struct SurfaceTension {
    /// Surface tension σ (N/m).
    pub surface_tension: f32,
    /// Adhesion to boundary particles, as the surface tension (N/m) of the same strength.
    pub adhesion: f32,
    normals: Vec<Vec3>,
    /// 1/ρ̂ of every particle: the normals' sum multiplies instead of dividing per pair.
    inv_density: Vec<f32>,
}

impl SurfaceTension {
    /// Surface tension σ and adhesion (N/m); no buffer until the first step.
    pub fn new(surface_tension: f32, adhesion: f32) -> Self {
        Self {
            surface_tension,
            adhesion,
            normals: Vec::new(),
            inv_density: Vec::new(),
        }
    }

    /// The scaled normals n_i of the last step (zero inside the fluid).
    pub fn normals(&self) -> &[Vec3] {
        &self.normals
    }
}

impl Effect for SurfaceTension {
    fn kind(&self) -> EffectKind {
        EffectKind::SurfaceTension
    }

    fn accelerates(&self) -> bool {
        self.surface_tension > 0.0 || self.adhesion > 0.0
    }

    fn accelerate<K: Kernel>(
        &mut self,
        ctx: &EffectContext<'_, K>,
        _velocity: &[Vec3],
        acceleration: &mut [Vec3],
    ) {
        let h = ctx.kernel.support_radius();
        let (position, density, volume) = (ctx.position, ctx.density, ctx.volume);
        let gamma = coefficient(self.surface_tension, ctx.rest_density, h);
        let beta = coefficient(self.adhesion, ctx.rest_density, h);
        let cohesion = CohesionKernel::new(h);
        let adhesion = AdhesionKernel::new(h);
        let weight = COHESION_WEIGHT * volume;
        let b = ctx.boundary;
        let (b_pos, b_vol) = (&b.position, &b.volume);
        let normals: &[Vec3] = if gamma > 0.0 {
            let inv_density = sized(&mut self.inv_density, ctx.len());
            inv_density
                .par_iter_mut()
                .with_min_len(1024)
                .zip(density.par_iter())
                .for_each(|(inv, &rho)| *inv = 1.0 / rho);
            let inv_density: &[f32] = inv_density;
            let normals = sized(&mut self.normals, ctx.len());
            ctx.neighbors.par_update(normals, |_i, fluid, _b, n_i| {
                let mut sum = Vec3::ZERO;
                for n in fluid {
                    sum += n.grad() * inv_density[n.index()];
                }
                *n_i = sum * (h * volume);
                0.0
            });
            normals
        } else {
            &[]
        };
        ctx.neighbors
            .par_update(acceleration, |i, fluid, boundary, a| {
                let xi = position[i];
                let mut sum = Vec3::ZERO;
                if gamma > 0.0 {
                    let (rho_i, n_i) = (density[i], normals[i]);
                    let mut st = Vec3::ZERO;
                    for n in fluid {
                        let j = n.index();
                        let k_ij = 2.0 / (rho_i + density[j]);
                        let x_ij = xi - position[j];
                        let r = x_ij.length();
                        let mut f = n_i - normals[j];
                        if r > 1.0e-9 {
                            f += x_ij * (weight * cohesion.c_over_r(r));
                        }
                        st += f * k_ij;
                    }
                    sum -= st * gamma;
                }
                if beta > 0.0 && !boundary.is_empty() {
                    let mut ad = Vec3::ZERO;
                    for n in boundary {
                        let k = n.index();
                        let x_ib = xi - b_pos[k];
                        let r = x_ib.length();
                        if r > 1.0e-9 {
                            ad += x_ib * (COHESION_WEIGHT * b_vol[k] * adhesion.a(r) / r);
                        }
                    }
                    sum -= ad * beta;
                }
                *a += sum;
                0.0
            });
    }

    fn memory_bytes(&self) -> usize {
        bytes_of(&self.normals) + bytes_of(&self.inv_density)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kernels_have_the_papers_shape() {
        let h = 0.1;
        let c = CohesionKernel::new(h);
        // repulsive near zero, attractive beyond, zero at and beyond h, continuous at h/2
        assert!(c.c(0.05 * h) < 0.0);
        assert!(c.c(0.75 * h) > 0.0);
        assert_eq!(c.c(h * 1.01), 0.0);
        assert!(c.c(h).abs() < 1e-6 * c.c(0.75 * h));
        let below = c.c(0.5 * h - 1e-6);
        let above = c.c(0.5 * h + 1e-6);
        assert!(
            (below - above).abs() < 1e-3 * above.abs(),
            "{below} {above}"
        );
        let a = AdhesionKernel::new(h);
        assert_eq!(a.a(0.4 * h), 0.0);
        assert!(a.a(0.75 * h) > 0.0);
        assert!(a.a(0.75 * h) > a.a(0.55 * h) && a.a(0.75 * h) > a.a(0.95 * h));
        assert_eq!(a.a(1.01 * h), 0.0);
    }

    #[test]
    fn cohesion_over_r_is_the_kernel_divided_by_r() {
        let h = 0.01;
        let c = CohesionKernel::new(h);
        for k in 1..=120 {
            let r = h * k as f32 / 100.0;
            let want = c.c(r) / r;
            let got = c.c_over_r(r);
            let scale = (c.c(0.75 * h) / (0.75 * h)).abs();
            assert!(
                (got - want).abs() <= 1e-5 * scale,
                "r = {r}: {got} against {want}"
            );
        }
        assert_eq!(c.c_over_r(0.0), 0.0);
    }
}
