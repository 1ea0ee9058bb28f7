//! Per-step statistics: what the step did, what it cost, and what it had to guard against.

use serde::{Deserialize, Serialize};

/// Wall time of each phase of a step, in milliseconds.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct PhaseTimes {
    /// Emitters, kill volumes, domain and quarantine checks.
    pub emit_ms: f64,
    /// Sorting, grid, neighbour lists, densities and DFSPH factors.
    pub neighbors_ms: f64,
    /// DFSPH divergence solve.
    pub divergence_ms: f64,
    /// Gravity and viscosity.
    pub non_pressure_ms: f64,
    /// Pressure solve or pressure forces.
    pub pressure_ms: f64,
    /// Position update and analytic colliders.
    pub integrate_ms: f64,
}

impl PhaseTimes {
    /// Sum of all phases.
    pub fn total_ms(&self) -> f64 {
        self.emit_ms
            + self.neighbors_ms
            + self.divergence_ms
            + self.non_pressure_ms
            + self.pressure_ms
            + self.integrate_ms
    }

    /// Adds another step's times.
    pub fn accumulate(&mut self, o: &PhaseTimes) {
        self.emit_ms += o.emit_ms;
        self.neighbors_ms += o.neighbors_ms;
        self.divergence_ms += o.divergence_ms;
        self.non_pressure_ms += o.non_pressure_ms;
        self.pressure_ms += o.pressure_ms;
        self.integrate_ms += o.integrate_ms;
    }
}

/// Statistics of one substep.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct StepStats {
    /// Simulated time at the end of the step (s).
    pub time: f64,
    /// Step size used (s).
    pub dt: f32,
    /// Fluid particles during the step.
    pub fluid_particles: usize,
    /// Boundary particles.
    pub boundary_particles: usize,
    /// Mean compression max(ρ/ρ0 − 1, 0) over the fluid at the start of the step (fraction).
    pub density_error_avg: f32,
    /// Largest ρ/ρ0 − 1 of any particle at the start of the step (fraction).
    pub density_error_max: f32,
    /// Density (or pressure) iterations; 0 for the non-iterative solvers.
    pub pressure_iterations: u32,
    /// Divergence iterations.
    pub divergence_iterations: u32,
    /// Mean compression the density solve predicted when it stopped (fraction).
    pub solver_density_error: f32,
    /// True if the density solve stopped at its iteration cap before its tolerance.
    pub pressure_hit_max_iterations: bool,
    /// True if the divergence solve stopped at its cap.
    pub divergence_hit_max_iterations: bool,
    /// Largest particle speed after the step (m/s).
    pub max_speed: f32,
    /// Kinetic energy of the fluid after the step (J).
    pub kinetic_energy: f64,
    /// Particles emitted during the step.
    pub emitted: usize,
    /// Particles removed by kill volumes or for leaving the domain.
    pub removed: usize,
    /// Particles removed because a position or velocity was not finite (quarantine).
    pub non_finite: usize,
    /// Particles that touched an analytic collider.
    pub collider_contacts: usize,
    /// Mean number of neighbours per particle.
    pub mean_neighbors: f32,
    /// Phase times.
    pub times: PhaseTimes,
}

/// Statistics of one call of `advance` (a frame made of substeps).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct FrameStats {
    /// Substeps taken.
    pub substeps: u32,
    /// Simulated time advanced (s).
    pub simulated: f64,
    /// Simulated time that was requested but dropped because `max_substeps` was reached (s).
    pub dropped: f64,
    /// Substeps whose size the CFL condition wanted below dt_min (clamped to dt_min).
    pub cfl_clamped: u32,
    /// Fixed steps that were split because a particle would have moved more than its diameter.
    pub fixed_step_splits: u32,
    /// Substeps made smaller than `dt_max` (CFL mode) or split (fixed mode) because of the
    /// explicit-viscosity bound (see [`crate::world::StepLimits`]).
    pub viscosity_limited: u32,
    /// Smallest and largest substep (s).
    pub dt_min: f32,
    /// Largest substep (s).
    pub dt_max: f32,
    /// Particles quarantined for non-finite values, over all substeps.
    pub non_finite: usize,
    /// Particles removed by kill volumes or the domain, over all substeps.
    pub removed: usize,
    /// Sum of pressure iterations over the substeps.
    pub pressure_iterations: u32,
    /// Sum of phase times.
    pub times: PhaseTimes,
    /// Statistics of the last substep.
    pub last: StepStats,
}
