//! The report's solver: Müller, Charypar & Gross 2003, "Particle-Based Fluid Simulation for
//! Interactive Applications" — eq. 7 p = k(ρ − ρ0) and eq. 8
//! f_i = −Σ_j m_j (p_i + p_j)/(2ρ_j) ∇W(x_i − x_j), divided by ρ_i to give an acceleration.
//!
//! Negative pressures are kept by default, as in the paper (they give the fluid some cohesion,
//! and clump it); they can be clamped to zero. Against boundary particles the pressure is
//! mirrored (p_b = p_i, ρ_b = ρ_i) and clamped at zero so that walls push but never pull.

use super::{PressureSolver, StepContext};
use crate::kernel::Kernel;
use glam::Vec3;

/// Müller 2003 with gas constant k.
#[derive(Debug, Clone, Copy)]
pub struct Muller2003 {
    /// Gas constant k (m²/s²).
    pub gas_constant: f32,
    /// Keep negative pressures.
    pub negative_pressure: bool,
}

impl PressureSolver for Muller2003 {
    fn pressure<K: Kernel>(&mut self, ctx: &mut StepContext<'_, K>) {
        let (k, rho0, dt, volume) = (self.gas_constant, ctx.rest_density, ctx.dt, ctx.volume);
        let floor = if self.negative_pressure {
            f32::MIN
        } else {
            0.0
        };
        let fields = &mut *ctx.fields;
        for (p, &rho) in fields.pressure.iter_mut().zip(&fields.density) {
            *p = (k * rho0 * (rho - 1.0)).max(floor);
        }
        let pressure = &fields.pressure;
        let density = &fields.density;
        let b_vol = &ctx.boundary.volume;
        ctx.neighbors
            .par_update(ctx.velocity, |i, fluid, boundary, v| {
                let (pi, rhoi) = (pressure[i], density[i]);
                // a_i = −Σ_j V (p_i + p_j) / (2 ρ0 ρ̂_i ρ̂_j) ∇W_ij
                let mut a = Vec3::ZERO;
                for n in fluid {
                    let j = n.index();
                    a -= n.grad() * (volume * (pi + pressure[j]) / (2.0 * density[j]));
                }
                let pb = pi.max(0.0);
                if pb > 0.0 {
                    for n in boundary {
                        a -= n.grad() * (b_vol[n.index()] * pb / rhoi);
                    }
                }
                *v += a * (dt / (rho0 * rhoi));
                0.0
            });
    }

    fn sound_speed(&self, _rest_density: f32) -> Option<f32> {
        Some(self.gas_constant.sqrt())
    }
}
