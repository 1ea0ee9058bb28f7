//! Pressure solvers and the per-step data they share.
//!
//! A step is: neighbour search and densities → [`PressureSolver::prepare`] →
//! [`PressureSolver::divergence`] (DFSPH only) →
//! non-pressure accelerations (gravity, viscosity) applied to the velocities →
//! [`PressureSolver::pressure`] → position update. For the explicit solvers (Müller 2003,
//! WCSPH) this ordering is exactly symplectic Euler, because their pressure accelerations
//! depend on positions only.

mod dfsph;
mod muller2003;
mod wcsph;

pub use dfsph::{
    BOUNDARY_MIRROR, DEFAULT_BOUNDARY_MIRROR, DENSITY_KAPPA, DIVERGENCE_KAPPA, DRIFT_CAP, Dfsph,
    DfsphMethod,
};
pub use muller2003::Muller2003;
pub use wcsph::Wcsph;

use crate::boundary::Boundaries;
use crate::carried::CarriedFields;
use crate::kernel::Kernel;
use crate::neighbors::NeighborLists;
use crate::settings::SolverSettings;
use crate::stats::StepStats;
use glam::Vec3;

/// Per-particle values derived during a step (not carried across steps).
#[derive(Debug, Default, Clone)]
pub struct Fields {
    /// Normalised density ρ/ρ0.
    pub density: Vec<f32>,
    /// Σ_j V∇W_ij + Σ_b Ψ_b∇W_ib (1/m), from the neighbour build: with
    /// [`Fields::gradient_square_sum`] what pressure solvers build their diagonals from.
    pub gradient_sum: Vec<Vec3>,
    /// Σ_j |V∇W_ij|² over the fluid neighbours (1/m²), from the neighbour build.
    pub gradient_square_sum: Vec<f32>,
    /// Σ_b Ψ_b∇W_ib (1/m), the boundary's part of [`Fields::gradient_sum`], from the neighbour
    /// build.
    pub boundary_gradient_sum: Vec<Vec3>,
    /// Σ_b Ψ_b v_b·∇W_ib (1/s), from the neighbour build: the boundary's share of the
    /// particle's density rate is v_i·[`Fields::boundary_gradient_sum`] minus this (zero where
    /// the boundary rests).
    pub boundary_motion_rate: Vec<f32>,
    /// Neighbour count (fluid + boundary).
    pub neighbor_count: Vec<u32>,
    /// Pressure (Pa), for display and analysis.
    pub pressure: Vec<f32>,
    /// Accelerations.
    pub acceleration: Vec<Vec3>,
    /// Scratch values for the solvers.
    pub scratch: Vec<f32>,
    /// More scratch values for the solvers.
    pub scratch2: Vec<f32>,
    /// Velocities before the pressure solve, for the separation-speed guard (see
    /// [`crate::guards`]).
    pub velocity_before: Vec<Vec3>,
    /// Displacement a solver adds to the positions at the end of the step without changing
    /// the velocities (m): DFSPH's drift correction ([`crate::solver::Dfsph::drift_correction`]).
    /// Empty when the solver leaves none; the world applies it once and empties it.
    pub position_shift: Vec<Vec3>,
}

impl Fields {
    /// Sizes every array for `n` particles (allocation-free once capacity suffices).
    pub fn resize(&mut self, n: usize) {
        self.density.resize(n, 1.0);
        self.gradient_sum.resize(n, Vec3::ZERO);
        self.gradient_square_sum.resize(n, 0.0);
        self.boundary_gradient_sum.resize(n, Vec3::ZERO);
        self.boundary_motion_rate.resize(n, 0.0);
        self.neighbor_count.resize(n, 0);
        self.pressure.resize(n, 0.0);
        self.acceleration.resize(n, Vec3::ZERO);
        self.scratch.resize(n, 0.0);
        self.scratch2.resize(n, 0.0);
    }
}

/// Everything a solver sees during one step.
pub struct StepContext<'a, K: Kernel> {
    /// The kernel.
    pub kernel: K,
    /// Step size (s).
    pub dt: f32,
    /// Rest density ρ0.
    pub rest_density: f32,
    /// Rest volume of a fluid particle (m³).
    pub volume: f32,
    /// Positions (cell-sorted, matching the neighbour lists).
    pub position: &'a [Vec3],
    /// Velocities, updated in place.
    pub velocity: &'a mut [Vec3],
    /// The scalars solvers carry from step to step, with every field the solver declared in
    /// [`PressureSolver::carried_fields`] registered and sized.
    pub carried: &'a mut CarriedFields,
    /// Neighbour lists with kernel gradients.
    pub neighbors: &'a NeighborLists,
    /// Boundary particles.
    pub boundary: &'a Boundaries,
    /// Derived per-particle values.
    pub fields: &'a mut Fields,
    /// Statistics to fill in.
    pub stats: &'a mut StepStats,
}

/// A pressure solver.
pub trait PressureSolver {
    /// Names of the per-particle scalars the solver keeps from one step to the next (e.g. a
    /// warm-start pressure): the world stores them with the particles, where they follow
    /// every reorder, removal and addition (see [`crate::carried`]).
    fn carried_fields(&self) -> &'static [&'static str] {
        &[]
    }
    /// Whether [`PressureSolver::divergence`] changes the velocities (the separation-speed
    /// guard then watches it too).
    fn has_divergence_solve(&self) -> bool {
        false
    }
    /// Derives what the solves of this step need from the neighbour build (e.g. DFSPH's
    /// factors); called once per step before [`PressureSolver::divergence`].
    fn prepare<K: Kernel>(&mut self, _ctx: &mut StepContext<'_, K>) {}
    /// Makes the velocity field divergence-free (DFSPH); no-op for the others.
    fn divergence<K: Kernel>(&mut self, _ctx: &mut StepContext<'_, K>) {}
    /// Applies pressure to the velocities and writes the pressure field.
    fn pressure<K: Kernel>(&mut self, ctx: &mut StepContext<'_, K>);
    /// Speed of sound for the acoustic CFL condition (None for incompressible solvers).
    fn sound_speed(&self, _rest_density: f32) -> Option<f32> {
        None
    }
}

/// The solver chosen at run time.
#[derive(Debug, Clone)]
pub enum Solver {
    /// Müller 2003.
    Muller2003(Muller2003),
    /// WCSPH.
    Wcsph(Wcsph),
    /// DFSPH.
    Dfsph(Dfsph),
}

impl Solver {
    /// The solver for these settings.
    pub fn from_settings(s: &SolverSettings) -> Self {
        match *s {
            SolverSettings::Muller2003 {
                gas_constant,
                negative_pressure,
            } => Solver::Muller2003(Muller2003 {
                gas_constant,
                negative_pressure,
            }),
            SolverSettings::Wcsph {
                stiffness,
                exponent,
            } => Solver::Wcsph(Wcsph {
                stiffness,
                exponent,
            }),
            SolverSettings::Dfsph {
                max_density_error_pct,
                min_iterations,
                max_iterations,
                divergence_solve,
                max_divergence_error_pct,
                max_divergence_iterations,
                warm_start,
            } => Solver::Dfsph(Dfsph::new(
                max_density_error_pct * 0.01,
                min_iterations,
                max_iterations,
                divergence_solve,
                max_divergence_error_pct * 0.01,
                max_divergence_iterations,
                warm_start,
                DfsphMethod::Jacobi,
            )),
        }
    }
}

impl PressureSolver for Solver {
    fn carried_fields(&self) -> &'static [&'static str] {
        match self {
            Solver::Muller2003(s) => s.carried_fields(),
            Solver::Wcsph(s) => s.carried_fields(),
            Solver::Dfsph(s) => s.carried_fields(),
        }
    }
    fn has_divergence_solve(&self) -> bool {
        match self {
            Solver::Muller2003(s) => s.has_divergence_solve(),
            Solver::Wcsph(s) => s.has_divergence_solve(),
            Solver::Dfsph(s) => s.has_divergence_solve(),
        }
    }
    fn prepare<K: Kernel>(&mut self, ctx: &mut StepContext<'_, K>) {
        if let Solver::Dfsph(s) = self {
            s.prepare(ctx)
        }
    }
    fn divergence<K: Kernel>(&mut self, ctx: &mut StepContext<'_, K>) {
        if let Solver::Dfsph(s) = self {
            s.divergence(ctx)
        }
    }
    fn pressure<K: Kernel>(&mut self, ctx: &mut StepContext<'_, K>) {
        match self {
            Solver::Muller2003(s) => s.pressure(ctx),
            Solver::Wcsph(s) => s.pressure(ctx),
            Solver::Dfsph(s) => s.pressure(ctx),
        }
    }
    fn sound_speed(&self, rest_density: f32) -> Option<f32> {
        match self {
            Solver::Muller2003(s) => s.sound_speed(rest_density),
            Solver::Wcsph(s) => s.sound_speed(rest_density),
            Solver::Dfsph(s) => s.sound_speed(rest_density),
        }
    }
}

/// Adds a pressure acceleration −Σ_j V (k_i + k_j) ∇W_ij − Σ_b Ψ_b k_i ∇W_ib to the
/// velocities (times dt), for a pressure variable k = ρ0 p / ρ². Shared by WCSPH and DFSPH.
pub(crate) fn apply_symmetric_pressure<K: Kernel>(ctx: &mut StepContext<'_, K>, kappa: &[f32]) {
    let (dt, volume) = (ctx.dt, ctx.volume);
    let b_vol = &ctx.boundary.volume;
    ctx.neighbors
        .par_update(ctx.velocity, |i, fluid, boundary, v| {
            let ki = kappa[i];
            let mut a = Vec3::ZERO;
            for n in fluid {
                a -= n.grad() * (volume * (ki + kappa[n.index()]));
            }
            if ki != 0.0 {
                for n in boundary {
                    a -= n.grad() * (b_vol[n.index()] * ki);
                }
            }
            *v += a * dt;
            0.0
        });
}
