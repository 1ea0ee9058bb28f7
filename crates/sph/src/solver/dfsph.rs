//! Divergence-free SPH (Bender & Koschier 2015, "Divergence-free smoothed particle
//! hydrodynamics"; 2017, "Divergence-free SPH for incompressible and viscous fluids").
//!
//! With the pressure variable κ = ρ0 p / ρ² the pressure acceleration is
//! a_i = −Σ_j V (κ_i + κ_j) ∇W_ij − Σ_b Ψ_b κ_i ∇W_ib. Both solves are Jacobi iterations in
//! which each particle takes the κ increment that would cancel its own error if its neighbours
//! did not move: Δκ_i = e_i α_i / dt² (density) or d_i α_i / dt (divergence), with the factor
//! α_i = 1 / (|Σ_j V∇W_ij + Σ_b Ψ_b∇W_ib|² + Σ_j V²|∇W_ij|²) from the neighbour build.
//! Increments are never negative (only compression is corrected, as in Bender & Koschier's
//! implementation): a monotone iteration that cannot oscillate. That makes the warm start
//! delicate, since pressure that is too high cannot be taken back within the step: only
//! particles that are compressed (or compressing) at the start reuse a share of last step's κ.

use super::{PressureSolver, StepContext};
use crate::kernel::Kernel;
use glam::Vec3;

/// Fewer neighbours than this and a particle is treated as free surface in the divergence
/// solve (its divergence is not corrected), as in Bender & Koschier's implementation.
const SURFACE_NEIGHBORS: u32 = 20;

/// Share of last step's κ that a warm start reuses.
const WARM_START_SHARE: f32 = 0.5;

/// DFSPH parameters (tolerances as fractions).
#[derive(Debug, Clone, Copy)]
pub struct Dfsph {
    /// Tolerance of the density solve (mean compression, fraction).
    pub max_density_error: f32,
    /// Fewest density iterations.
    pub min_iterations: u32,
    /// Most density iterations.
    pub max_iterations: u32,
    /// Run the divergence solve.
    pub divergence_solve: bool,
    /// Tolerance of the divergence solve (fraction, per step).
    pub max_divergence_error: f32,
    /// Most divergence iterations.
    pub max_divergence_iterations: u32,
    /// Warm-start from the previous step's κ.
    pub warm_start: bool,
}

/// Which of the two solves an iteration belongs to.
#[derive(Clone, Copy, PartialEq)]
enum Solve {
    Density,
    Divergence,
}

/// Rate of density change Σ_j V (v_i − v_j)·∇W_ij + Σ_b Ψ_b (v_i − v_b)·∇W_ib.
#[inline]
fn density_rate(
    i: usize,
    fluid: &[crate::neighbors::Neighbor],
    boundary: &[crate::neighbors::Neighbor],
    velocity: &[Vec3],
    volume: f32,
    b_vel: &[Vec3],
    b_vol: &[f32],
) -> f32 {
    let vi = velocity[i];
    let mut rate = 0.0;
    for n in fluid {
        rate += (vi - velocity[n.index as usize]).dot(n.grad);
    }
    rate *= volume;
    for n in boundary {
        let b = n.index as usize;
        rate += b_vol[b] * (vi - b_vel[b]).dot(n.grad);
    }
    rate
}

impl Dfsph {
    /// Runs one solve; returns (iterations, final mean error, hit the cap).
    fn solve<K: Kernel>(&self, ctx: &mut StepContext<'_, K>, which: Solve) -> (u32, f32, bool) {
        let n = ctx.position.len();
        if n == 0 {
            return (0, 0.0, false);
        }
        let (dt, volume) = (ctx.dt, ctx.volume);
        let (tolerance, min_iter, max_iter) = match which {
            Solve::Density => (
                self.max_density_error,
                self.min_iterations,
                self.max_iterations,
            ),
            Solve::Divergence => (self.max_divergence_error, 1, self.max_divergence_iterations),
        };
        let kappa: &mut [f32] = match which {
            Solve::Density => &mut *ctx.pressure_kappa,
            Solve::Divergence => &mut *ctx.divergence_kappa,
        };
        let fields = &mut *ctx.fields;
        let delta = &mut fields.scratch;
        let density = &fields.density;
        let factor = &fields.factor;
        let count = &fields.neighbor_count;
        let b_vel = &ctx.boundary.velocity;
        let b_vol = &ctx.boundary.volume;
        let neighbors = ctx.neighbors;

        let inv_dt = 1.0 / dt;
        // Warm start: particles that are compressed (or compressing) right now start from a
        // share of last step's κ; the others from zero. Increments are never negative, so the
        // start must not overshoot: only WARM_START_SHARE of the old value is reused.
        if self.warm_start {
            let velocity: &[Vec3] = ctx.velocity;
            neighbors.par_update2(delta, kappa, |i, fluid, boundary, d, k| {
                let rate = density_rate(i, fluid, boundary, velocity, volume, b_vel, b_vol);
                let compressing = match which {
                    Solve::Density => density[i] + dt * rate > 1.0,
                    Solve::Divergence => rate > 0.0 && count[i] >= SURFACE_NEIGHBORS,
                };
                *k = if compressing {
                    WARM_START_SHARE * k.max(0.0)
                } else {
                    0.0
                };
                *d = *k;
                0.0
            });
            apply_increment(ctx.velocity, delta, neighbors, volume, b_vol, dt);
        } else {
            kappa.iter_mut().for_each(|k| *k = 0.0);
        }

        let mut iterations = 0;
        let mut error;
        loop {
            // residual and κ increment of every particle
            let velocity: &[Vec3] = ctx.velocity;
            let error_sum = neighbors.par_update(delta, |i, fluid, boundary, d| {
                let rate = density_rate(i, fluid, boundary, velocity, volume, b_vel, b_vol);
                let (residual, increment) = match which {
                    Solve::Density => {
                        let predicted = density[i] + dt * rate - 1.0;
                        (predicted, predicted.max(0.0) * factor[i] * inv_dt * inv_dt)
                    }
                    Solve::Divergence => {
                        if count[i] < SURFACE_NEIGHBORS {
                            (0.0, 0.0)
                        } else {
                            (rate * dt, rate.max(0.0) * factor[i] * inv_dt)
                        }
                    }
                };
                *d = increment.max(0.0);
                residual.max(0.0) as f64
            });
            error = (error_sum / n as f64) as f32;
            if (error <= tolerance && iterations >= min_iter) || iterations >= max_iter {
                break;
            }
            apply_increment(ctx.velocity, delta, neighbors, volume, b_vol, dt);
            for (k, d) in kappa.iter_mut().zip(delta.iter()) {
                *k += d;
            }
            iterations += 1;
        }
        (iterations, error, error > tolerance)
    }
}

/// v_i −= dt (Σ_j V (Δκ_i + Δκ_j) ∇W_ij + Σ_b Ψ_b Δκ_i ∇W_ib).
fn apply_increment(
    velocity: &mut [Vec3],
    delta: &[f32],
    neighbors: &crate::neighbors::NeighborLists,
    volume: f32,
    b_vol: &[f32],
    dt: f32,
) {
    neighbors.par_update(velocity, |i, fluid, boundary, v| {
        let di = delta[i];
        let mut a = Vec3::ZERO;
        for n in fluid {
            a += n.grad * (di + delta[n.index as usize]);
        }
        a *= volume;
        if di != 0.0 {
            for n in boundary {
                a += n.grad * (b_vol[n.index as usize] * di);
            }
        }
        *v -= a * dt;
        0.0
    });
}

impl PressureSolver for Dfsph {
    fn needs_factor(&self) -> bool {
        true
    }

    fn divergence<K: Kernel>(&mut self, ctx: &mut StepContext<'_, K>) {
        if !self.divergence_solve {
            return;
        }
        let (iterations, _error, capped) = self.solve(ctx, Solve::Divergence);
        ctx.stats.divergence_iterations = iterations;
        ctx.stats.divergence_hit_max_iterations = capped;
    }

    fn pressure<K: Kernel>(&mut self, ctx: &mut StepContext<'_, K>) {
        let (iterations, error, capped) = self.solve(ctx, Solve::Density);
        ctx.stats.pressure_iterations = iterations;
        ctx.stats.solver_density_error = error;
        ctx.stats.pressure_hit_max_iterations = capped;
        // The step's pressure is what both solves applied: each adds −dt Σ V (κ_i + κ_j) ∇W to
        // the velocities, so the acceleration of the step is that of κ_density + κ_divergence,
        // and p = ρ0 ρ̂² κ. (The density solve's κ alone falls short of hydrostatics wherever
        // the divergence solve carries part of the load: by about 30 % at 0.05 %.)
        let rho0 = ctx.rest_density;
        let divergence: &[f32] = if self.divergence_solve {
            &*ctx.divergence_kappa
        } else {
            &[]
        };
        for (i, (p, &rho)) in ctx
            .fields
            .pressure
            .iter_mut()
            .zip(&ctx.fields.density)
            .enumerate()
        {
            let k = ctx.pressure_kappa[i] + divergence.get(i).copied().unwrap_or(0.0);
            *p = k * rho0 * rho * rho;
        }
    }
}
