//! Smoothing kernels.
//!
//! Every kernel here has compact support `h` (the *support radius*: W = 0 for r ≥ h) and is
//! normalised so that ∫W dV = 1 in 3D. The solvers are generic over [`Kernel`], so the kernel
//! is chosen at run time by [`KernelKind`] and then dispatched statically (no virtual call in
//! the inner loops).
//!
//! | kind | W | ∇W | ∇²W | source |
//! | --- | --- | --- | --- | --- |
//! | [`KernelKind::CubicSpline`] | cubic B-spline | its gradient | its Laplacian | Monaghan 1992, normalised as in SPlisHSPlasH |
//! | [`KernelKind::WendlandC2`] | Wendland C2 | its gradient | its Laplacian | Wendland 1995; Dehnen & Aly 2012 |
//! | [`KernelKind::Muller2003`] | poly6 | spiky | viscosity kernel | Müller, Charypar & Gross 2003 (the report's set) |

use glam::Vec3;
use serde::{Deserialize, Serialize};
use std::f32::consts::PI;

/// A smoothing kernel with compact support.
pub trait Kernel: Copy + Send + Sync {
    /// Support radius `h`: the kernel is zero at and beyond it.
    fn support_radius(&self) -> f32;
    /// Kernel value at distance `r`.
    fn w(&self, r: f32) -> f32;
    /// Value at r = 0 (the self contribution to sums).
    fn w_zero(&self) -> f32 {
        self.w(0.0)
    }
    /// Gradient with respect to x_i of W(x_i − x_j), given `x_ij = x_i − x_j` and `r = |x_ij|`.
    /// Zero for r = 0 and r ≥ h.
    fn grad_w(&self, x_ij: Vec3, r: f32) -> Vec3;
    /// `(w(r), grad_w(x_ij, r))` in one evaluation (what a density and gradient pass needs
    /// per pair); kernels override it where the two share their work.
    #[inline]
    fn w_and_grad(&self, x_ij: Vec3, r: f32) -> (f32, Vec3) {
        (self.w(r), self.grad_w(x_ij, r))
    }
    /// Laplacian ∇²W at distance `r` (for the Müller set: the viscosity kernel's Laplacian).
    fn laplacian(&self, r: f32) -> f32;
}

/// Which kernel a simulation uses.
#[cfg_attr(feature = "bevy_reflect", derive(bevy_reflect::Reflect))]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum KernelKind {
    /// Cubic B-spline (the default of SPlisHSPlasH and salva).
    #[default]
    CubicSpline,
    /// Wendland C2: no pairing instability, smoother.
    WendlandC2,
    /// Müller 2003: poly6 for density, spiky gradient for pressure, viscosity-kernel Laplacian.
    Muller2003,
}

impl KernelKind {
    /// All kinds, in display order.
    pub const ALL: [KernelKind; 3] = [
        KernelKind::CubicSpline,
        KernelKind::WendlandC2,
        KernelKind::Muller2003,
    ];

    /// Short human name.
    pub fn name(self) -> &'static str {
        match self {
            KernelKind::CubicSpline => "cubic spline",
            KernelKind::WendlandC2 => "Wendland C2",
            KernelKind::Muller2003 => "poly6 / spiky / viscosity (Müller 2003)",
        }
    }
}

/// Cubic B-spline kernel, support radius h (q = r/h ∈ [0, 1]).
#[derive(Debug, Clone, Copy)]
pub struct CubicSpline {
    h: f32,
    inv_h: f32,
    k: f32,
    l: f32,
}

impl CubicSpline {
    /// Kernel with support radius `h`.
    pub fn new(h: f32) -> Self {
        let h3 = h * h * h;
        Self {
            h,
            inv_h: 1.0 / h,
            k: 8.0 / (PI * h3),
            l: 48.0 / (PI * h3),
        }
    }

    /// dW/dr at distance r.
    #[inline]
    fn dw_dr(&self, r: f32) -> f32 {
        let q = r * self.inv_h;
        if q <= 0.5 {
            self.l * q * (3.0 * q - 2.0) * self.inv_h
        } else if q < 1.0 {
            let f = 1.0 - q;
            -self.l * f * f * self.inv_h
        } else {
            0.0
        }
    }
}

impl Kernel for CubicSpline {
    #[inline]
    fn support_radius(&self) -> f32 {
        self.h
    }
    #[inline]
    fn w(&self, r: f32) -> f32 {
        let q = r * self.inv_h;
        if q <= 0.5 {
            self.k * (6.0 * q * q * (q - 1.0) + 1.0)
        } else if q < 1.0 {
            let f = 1.0 - q;
            2.0 * self.k * f * f * f
        } else {
            0.0
        }
    }
    #[inline]
    fn grad_w(&self, x_ij: Vec3, r: f32) -> Vec3 {
        if r <= 1.0e-9 || r >= self.h {
            return Vec3::ZERO;
        }
        x_ij * (self.dw_dr(r) / r)
    }
    #[inline]
    fn w_and_grad(&self, x_ij: Vec3, r: f32) -> (f32, Vec3) {
        let q = r * self.inv_h;
        if q <= 0.5 {
            // dW/dr / r = l q (3q − 2) / (h r) = l (3q − 2) / h²: no division
            let w = self.k * (6.0 * q * q * (q - 1.0) + 1.0);
            let grad = if r > 1.0e-9 {
                x_ij * (self.l * (3.0 * q - 2.0) * self.inv_h * self.inv_h)
            } else {
                Vec3::ZERO
            };
            (w, grad)
        } else if q < 1.0 {
            let f = 1.0 - q;
            (
                2.0 * self.k * f * f * f,
                x_ij * (-self.l * f * f * self.inv_h / r),
            )
        } else {
            (0.0, Vec3::ZERO)
        }
    }
    fn laplacian(&self, r: f32) -> f32 {
        let q = r * self.inv_h;
        if q >= 1.0 {
            return 0.0;
        }
        // W'' + 2/r W'
        let d2 = if q <= 0.5 {
            self.l * (6.0 * q - 2.0) * self.inv_h * self.inv_h
        } else {
            2.0 * self.l * (1.0 - q) * self.inv_h * self.inv_h
        };
        let d1_over_r = if q <= 0.5 {
            self.l * (3.0 * q - 2.0) * self.inv_h * self.inv_h
        } else {
            let f = 1.0 - q;
            -self.l * f * f * self.inv_h / r
        };
        d2 + 2.0 * d1_over_r
    }
}

/// Wendland C2 kernel in 3D, support radius h.
#[derive(Debug, Clone, Copy)]
pub struct WendlandC2 {
    h: f32,
    inv_h: f32,
    k: f32,
}

impl WendlandC2 {
    /// Kernel with support radius `h`.
    pub fn new(h: f32) -> Self {
        Self {
            h,
            inv_h: 1.0 / h,
            k: 21.0 / (2.0 * PI * h * h * h),
        }
    }
}

impl Kernel for WendlandC2 {
    #[inline]
    fn support_radius(&self) -> f32 {
        self.h
    }
    #[inline]
    fn w(&self, r: f32) -> f32 {
        let q = r * self.inv_h;
        if q >= 1.0 {
            return 0.0;
        }
        let f = 1.0 - q;
        let f2 = f * f;
        self.k * f2 * f2 * (1.0 + 4.0 * q)
    }
    #[inline]
    fn grad_w(&self, x_ij: Vec3, r: f32) -> Vec3 {
        if r <= 1.0e-9 || r >= self.h {
            return Vec3::ZERO;
        }
        let q = r * self.inv_h;
        let f = 1.0 - q;
        // dW/dr = -20 k q (1-q)^3 / h ; divided by r gives -20 k (1-q)^3 / h^2
        x_ij * (-20.0 * self.k * f * f * f * self.inv_h * self.inv_h)
    }
    #[inline]
    fn w_and_grad(&self, x_ij: Vec3, r: f32) -> (f32, Vec3) {
        let q = r * self.inv_h;
        if q >= 1.0 {
            return (0.0, Vec3::ZERO);
        }
        let f = 1.0 - q;
        let f3 = f * f * f;
        let w = self.k * f3 * f * (1.0 + 4.0 * q);
        let grad = if r > 1.0e-9 {
            x_ij * (-20.0 * self.k * f3 * self.inv_h * self.inv_h)
        } else {
            Vec3::ZERO
        };
        (w, grad)
    }
    fn laplacian(&self, r: f32) -> f32 {
        let q = r * self.inv_h;
        if q >= 1.0 {
            return 0.0;
        }
        let f = 1.0 - q;
        let ih2 = self.inv_h * self.inv_h;
        // W'' = 20 k (1-q)^2 (4q - 1) / h^2 ; 2/r W' = -40 k (1-q)^3 / h^2
        20.0 * self.k * f * f * (4.0 * q - 1.0) * ih2 - 40.0 * self.k * f * f * f * ih2
    }
}

/// The kernel set of Müller, Charypar & Gross 2003: poly6 values, spiky gradient and the
/// viscosity kernel's Laplacian.
#[derive(Debug, Clone, Copy)]
pub struct MullerKernels {
    h: f32,
    h2: f32,
    poly6: f32,
    spiky: f32,
    viscosity: f32,
}

impl MullerKernels {
    /// Kernels with support radius `h`.
    pub fn new(h: f32) -> Self {
        let h3 = h * h * h;
        let h6 = h3 * h3;
        Self {
            h,
            h2: h * h,
            poly6: 315.0 / (64.0 * PI * h6 * h3),
            spiky: 45.0 / (PI * h6),
            viscosity: 45.0 / (PI * h6),
        }
    }
}

impl Kernel for MullerKernels {
    #[inline]
    fn support_radius(&self) -> f32 {
        self.h
    }
    #[inline]
    fn w(&self, r: f32) -> f32 {
        if r >= self.h {
            return 0.0;
        }
        let d = self.h2 - r * r;
        self.poly6 * d * d * d
    }
    #[inline]
    fn grad_w(&self, x_ij: Vec3, r: f32) -> Vec3 {
        if r <= 1.0e-9 || r >= self.h {
            return Vec3::ZERO;
        }
        let d = self.h - r;
        x_ij * (-self.spiky * d * d / r)
    }
    #[inline]
    fn laplacian(&self, r: f32) -> f32 {
        if r >= self.h {
            return 0.0;
        }
        self.viscosity * (self.h - r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Σ_j V W(x − x_j) over a cubic lattice of spacing `d` around an offset point.
    fn lattice_sum<K: Kernel>(k: &K, d: f32, offset: Vec3) -> (f32, Vec3) {
        let n = (k.support_radius() / d).ceil() as i32 + 1;
        let v = d * d * d;
        let (mut s, mut g) = (0.0, Vec3::ZERO);
        for i in -n..=n {
            for j in -n..=n {
                for l in -n..=n {
                    let xj = Vec3::new(i as f32, j as f32, l as f32) * d;
                    let xij = offset - xj;
                    let r = xij.length();
                    s += v * k.w(r);
                    g += v * k.grad_w(xij, r);
                }
            }
        }
        (s, g)
    }

    fn check_kernel<K: Kernel>(k: K) {
        let h = k.support_radius();
        // partition of unity on fine lattices, at a lattice point and off it
        for offset in [Vec3::ZERO, Vec3::new(0.013, 0.021, 0.007) * h] {
            let (s, g) = lattice_sum(&k, h / 12.0, offset);
            assert!((s - 1.0).abs() < 0.01, "sum W V = {s}");
            assert!(g.length() * h < 0.02, "sum gradW V = {g}");
        }
        // antisymmetry and zero outside the support
        for x in [Vec3::new(0.3, 0.1, -0.2), Vec3::new(-0.05, 0.6, 0.4)] {
            let x = x * h;
            let a = k.grad_w(x, x.length());
            let b = k.grad_w(-x, x.length());
            assert!((a + b).length() <= 1e-6 * a.length().max(1.0));
            assert!(a.dot(x) < 0.0, "gradient points inwards");
        }
        assert_eq!(k.w(h), 0.0);
        assert_eq!(k.w(1.5 * h), 0.0);
        assert_eq!(k.grad_w(Vec3::X * h, h), Vec3::ZERO);
        assert_eq!(k.grad_w(Vec3::ZERO, 0.0), Vec3::ZERO);
        // the joint evaluation is the two separate ones, over the whole support and beyond
        // (both branches of the cubic spline, the branch point, h itself and r = 0)
        let dir = Vec3::new(0.48, -0.6, 0.64);
        for step in 0..=220 {
            let r = h * step as f32 / 200.0;
            let x = dir * r;
            let (w, g) = k.w_and_grad(x, r);
            let (w0, g0) = (k.w(r), k.grad_w(x, r));
            let scale = k.w(0.0);
            assert!(
                (w - w0).abs() <= 1e-6 * scale,
                "w at r = {r}: {w} against {w0}"
            );
            let gscale = g0.length().max(scale / h);
            assert!(
                (g - g0).length() <= 1e-5 * gscale,
                "grad at r = {r}: {g} against {g0}"
            );
        }
    }

    /// ∫ W dV by radial quadrature (Simpson on 4π r² W(r)).
    fn radial_integral<K: Kernel>(k: &K) -> f64 {
        let h = k.support_radius() as f64;
        let n = 2000;
        let dr = h / n as f64;
        let f = |r: f64| 4.0 * std::f64::consts::PI * r * r * k.w(r as f32) as f64;
        let mut s = f(0.0) + f(h);
        for i in 1..n {
            s += f(i as f64 * dr) * if i % 2 == 1 { 4.0 } else { 2.0 };
        }
        s * dr / 3.0
    }

    #[test]
    fn kernels_integrate_to_one_and_gradients_are_antisymmetric() {
        for h in [0.1, 1.0] {
            check_kernel(CubicSpline::new(h));
            check_kernel(WendlandC2::new(h));
            check_kernel(MullerKernels::new(h));
            assert!((radial_integral(&CubicSpline::new(h)) - 1.0).abs() < 1e-4);
            assert!((radial_integral(&WendlandC2::new(h)) - 1.0).abs() < 1e-4);
            assert!((radial_integral(&MullerKernels::new(h)) - 1.0).abs() < 1e-4);
        }
    }

    #[test]
    fn gradient_matches_finite_differences() {
        let h = 0.2;
        let c = CubicSpline::new(h);
        let w = WendlandC2::new(h);
        for r in [0.02f32, 0.07, 0.1, 0.15, 0.19] {
            let e = 1e-4;
            let fd_c = (c.w(r + e) - c.w(r - e)) / (2.0 * e);
            let fd_w = (w.w(r + e) - w.w(r - e)) / (2.0 * e);
            let gc = c.grad_w(Vec3::X * r, r).x;
            let gw = w.grad_w(Vec3::X * r, r).x;
            assert!((fd_c - gc).abs() < 1e-2 * gc.abs().max(1.0), "{fd_c} {gc}");
            assert!((fd_w - gw).abs() < 1e-2 * gw.abs().max(1.0), "{fd_w} {gw}");
        }
    }

    #[test]
    fn laplacian_matches_finite_differences() {
        let h = 0.2;
        let c = CubicSpline::new(h);
        let w = WendlandC2::new(h);
        // ∇²W(r) = W'' + 2 W'/r
        let lap = |k: &dyn Fn(f32) -> f32, r: f32| {
            let e = 2e-4;
            let d2 = (k(r + e) - 2.0 * k(r) + k(r - e)) / (e * e);
            let d1 = (k(r + e) - k(r - e)) / (2.0 * e);
            d2 + 2.0 * d1 / r
        };
        for r in [0.03f32, 0.08, 0.13, 0.18] {
            let fc = lap(&|x| c.w(x), r);
            let fw = lap(&|x| w.w(x), r);
            assert!((fc - c.laplacian(r)).abs() < 0.03 * fc.abs().max(10.0));
            assert!((fw - w.laplacian(r)).abs() < 0.03 * fw.abs().max(10.0));
        }
    }

    #[test]
    fn muller_viscosity_laplacian_is_positive_and_vanishes_at_h() {
        let k = MullerKernels::new(0.1);
        assert!(k.laplacian(0.05) > 0.0);
        assert_eq!(k.laplacian(0.1), 0.0);
    }
}
