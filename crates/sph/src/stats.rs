//! Per-step statistics: what the step did, what it cost, and what it had to guard against.

use crate::effects::{EFFECT_KINDS, EffectKind};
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
    /// Gravity, viscosity and the other opt-in effects (see `effect_ms`).
    pub non_pressure_ms: f64,
    /// Pressure solve or pressure forces.
    pub pressure_ms: f64,
    /// Position update and analytic colliders.
    pub integrate_ms: f64,
    /// Wall time of each opt-in effect, indexed by [`EffectKind::index`]: a breakdown of
    /// `non_pressure_ms` (not added again by [`PhaseTimes::total_ms`]). Zero for effects
    /// that did not run.
    #[serde(default)]
    pub effect_ms: [f64; EFFECT_KINDS],
    /// Wall time of the program's custom forces together (see
    /// [`crate::effects::custom`]), also a part of `non_pressure_ms`.
    #[serde(default)]
    pub custom_ms: f64,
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
        for (a, b) in self.effect_ms.iter_mut().zip(&o.effect_ms) {
            *a += b;
        }
        self.custom_ms += o.custom_ms;
    }

    /// Wall time of effect `kind` (ms).
    pub fn effect(&self, kind: EffectKind) -> f64 {
        self.effect_ms[kind.index()]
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
    /// Boundary particles, over all sets.
    pub boundary_particles: usize,
    /// Boundary particles the neighbour search read: those in the grid cells in or next to
    /// a cell that holds fluid. The others cost no time in the step (see
    /// [`crate::boundary::Boundaries`]); in a scene with a large collider and a little water
    /// this is a small part of `boundary_particles`.
    #[serde(default)]
    pub boundary_active: usize,
    /// Boundary particles placed and sorted by cell in the step: a kinematic set near the
    /// fluid that moved, or every set after one was added, removed or changed; 0 when the
    /// arrays were current (static scenes after their first step).
    #[serde(default)]
    pub boundary_placed: usize,
    /// The neighbour lists were rebuilt from the last build's candidates, without a sort or
    /// a scan of the grid (no particle had moved half the skin,
    /// [`crate::neighbors::LIST_SKIN`]).
    #[serde(default)]
    pub lists_reused: bool,
    /// Mean compression max(ρ/ρ0 − 1, 0) over the fluid at the start of the step (fraction).
    pub density_error_avg: f32,
    /// Largest ρ/ρ0 − 1 of any particle at the start of the step (fraction).
    pub density_error_max: f32,
    /// Density (or pressure) iterations; 0 for the non-iterative solvers.
    pub pressure_iterations: u32,
    /// Divergence iterations.
    pub divergence_iterations: u32,
    /// Iterations of the implicit viscosity solve (0 without it).
    #[serde(default)]
    pub viscosity_iterations: u32,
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
    /// Particles whose speed the pressure solve would have raised above the separation
    /// speed, scaled back to it (see [`crate::guards::StepGuards::max_separation_speed`]).
    #[serde(default)]
    pub pressure_clamped: usize,
    /// Mean number of neighbours per particle.
    pub mean_neighbors: f32,
    /// Phase times.
    pub times: PhaseTimes,
}

/// Mach number above which a compressible solver counts as too soft for the flow
/// ([`FrameStats::too_soft`]): density varies as the Mach number squared, and the usual rule
/// c ≥ 10 v keeps it near 1 % (Monaghan 1994, "Simulating free surface flows with SPH").
pub const SOFT_MACH: f32 = 0.1;

/// Statistics of one call of `advance` (a frame made of substeps).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct FrameStats {
    /// Substeps taken.
    pub substeps: u32,
    /// Simulated time advanced (s).
    pub simulated: f64,
    /// Simulated time that was requested but dropped because `max_substeps` was reached (s).
    pub dropped: f64,
    /// Substeps whose size the CFL condition wanted below dt_min (clamped to dt_min), and
    /// fixed steps that needed more than [`crate::world::MAX_FIXED_SPLIT`] parts (split into that many, each
    /// still beyond the bound): substeps taken larger than the stability bounds allow.
    pub cfl_clamped: u32,
    /// Fixed steps that were split because a particle would have moved more than half its
    /// diameter ([`crate::world::FIXED_SPLIT_CFL`]), the sound of a compressible solver more
    /// than one, or the step was beyond the explicit-viscosity bound.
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
    /// Velocities the separation-speed guard scaled back, over all substeps (see
    /// [`StepStats::pressure_clamped`]).
    #[serde(default)]
    pub pressure_clamped: usize,
    /// Substeps of a compressible solver (Müller 2003, WCSPH) whose fastest particle moved
    /// faster than [`SOFT_MACH`] times the solver's speed of sound: the stiffness is too low
    /// for the flow, compression grows beyond about 1 % and single-layer walls can leak
    /// (raise the stiffness until c ≥ v / [`SOFT_MACH`]). Always 0 for DFSPH.
    #[serde(default)]
    pub too_soft: u32,
    /// Particles removed by kill volumes or the domain, over all substeps.
    pub removed: usize,
    /// Sum of pressure iterations over the substeps.
    pub pressure_iterations: u32,
    /// Substeps whose density or divergence solve stopped at its iteration cap before its
    /// tolerance (DFSPH; see [`StepStats::pressure_hit_max_iterations`]).
    pub solver_capped: u32,
    /// Largest mean compression of any substep (fraction; see
    /// [`StepStats::density_error_avg`]).
    pub density_error_avg_peak: f32,
    /// Largest single-particle compression of any substep (fraction; see
    /// [`StepStats::density_error_max`]).
    pub density_error_max_peak: f32,
    /// Largest fluid speed at the end of any substep (m/s).
    pub max_speed: f32,
    /// Particles emitted, over all substeps.
    pub emitted: usize,
    /// Largest [`StepStats::boundary_active`] of any substep.
    #[serde(default)]
    pub boundary_active: usize,
    /// Boundary particles placed and sorted, over all substeps
    /// ([`StepStats::boundary_placed`]).
    #[serde(default)]
    pub boundary_placed: usize,
    /// Substeps whose neighbour lists were rebuilt from the last build's candidates
    /// ([`StepStats::lists_reused`]).
    #[serde(default)]
    pub lists_reused: u32,
    /// Sum of phase times.
    pub times: PhaseTimes,
    /// Statistics of the last substep.
    pub last: StepStats,
}
