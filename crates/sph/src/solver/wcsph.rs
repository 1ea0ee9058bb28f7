//! Weakly compressible SPH (Becker & Teschner 2007, "Weakly compressible SPH for free surface
//! flows"): the Tait equation of state and the symmetric pressure force.

use super::{PressureSolver, StepContext, apply_symmetric_pressure};
use crate::kernel::Kernel;

/// WCSPH with p = B((ρ/ρ0)^γ − 1), clamped at zero.
#[derive(Debug, Clone, Copy)]
pub struct Wcsph {
    /// Stiffness B (Pa).
    pub stiffness: f32,
    /// Exponent γ.
    pub exponent: f32,
}

impl PressureSolver for Wcsph {
    fn pressure<K: Kernel>(&mut self, ctx: &mut StepContext<'_, K>) {
        let (b, gamma, rho0) = (self.stiffness, self.exponent, ctx.rest_density);
        let fields = &mut *ctx.fields;
        let mut kappa = std::mem::take(&mut fields.scratch);
        for ((k, p), &rho) in kappa
            .iter_mut()
            .zip(fields.pressure.iter_mut())
            .zip(&fields.density)
        {
            let pi = b * (rho.max(1.0).powf(gamma) - 1.0);
            *p = pi;
            *k = pi / (rho0 * rho * rho);
        }
        apply_symmetric_pressure(ctx, &kappa);
        ctx.fields.scratch = kappa;
    }

    fn sound_speed(&self, rest_density: f32) -> Option<f32> {
        Some((self.stiffness * self.exponent / rest_density).sqrt())
    }
}
