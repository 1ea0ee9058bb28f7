//! Measured solver presets: a solver, a step control and what they cost and how accurate they
//! were on the accuracy bench (`sph bench accuracy`, see `docs/accuracy.md`). The bench writes
//! them to `crates/sph/data/accuracy_presets.json`, which ships in the core as
//! [`MEASURED_JSON`] (a [`PresetsFile`] in JSON). An app offers them as *game*, *balanced* and
//! *accurate*.

use crate::error::ValidationError;
use crate::settings::{SolverSettings, TimeStepMode};
use serde::{Deserialize, Serialize};

/// The presets the accuracy bench measured, as it wrote them (JSON, [`PresetsFile`]).
pub const MEASURED_JSON: &str = include_str!("../data/accuracy_presets.json");

/// Where the accuracy bench writes the presets the core ships, relative to the workspace.
pub const MEASURED_PATH: &str = "crates/sph/data/accuracy_presets.json";

/// A solver configuration for an app, with what it measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Preset {
    /// "game", "balanced" or "accurate".
    pub name: String,
    /// Human-readable point, e.g. "DFSPH tol 1 %, CFL 0.4, r 5 mm".
    pub label: String,
    /// Pressure solver and its parameters (the engine's serde form).
    pub solver: SolverSettings,
    /// Step size control (the engine's serde form).
    pub time_step: TimeStepMode,
    /// Particle radius it was measured at (m); costs scale with the particle count.
    pub particle_radius: f32,
    /// Fluid particles of the dam break it was measured on.
    pub dam_particles: usize,
    /// Dam-break wall seconds per simulated second on the bench machine.
    pub wall_s_per_sim_s: f64,
    /// Dam-break milliseconds per step on the bench machine.
    pub ms_per_step: f64,
    /// Dam-break RMS front error against the experiments (per cent).
    pub front_error_pct: f64,
    /// Dam-break mean density error (per cent).
    pub density_error_mean_pct: f64,
    /// Dam-break largest single-particle compression (per cent).
    pub density_error_max_pct: f64,
    /// Resting tank: fitted bottom pressure over ρ0 g h, minus 1 (per cent).
    pub hydrostatic_bottom_error_pct: Option<f64>,
}

/// The presets file: what generated it and the three presets.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PresetsFile {
    /// How the file was made.
    pub generated_by: String,
    /// The machine the costs were measured on.
    pub machine: String,
    /// The presets: game, balanced, accurate.
    pub presets: Vec<Preset>,
}

impl PresetsFile {
    /// Reads and checks a presets file (JSON); a syntax error names its line and column, a
    /// bad value its path (`presets[0].time_step.dt`).
    pub fn from_json(json: &str) -> Result<Self, ValidationError> {
        let file: Self = serde_json::from_str(json).map_err(|e| {
            ValidationError::whole(format!("line {}, column {}: {e}", e.line(), e.column()))
        })?;
        file.validate()?;
        Ok(file)
    }

    /// Checks every preset's solver, step control and particle radius; the error's path
    /// names the preset by index and its reason by name.
    pub fn validate(&self) -> Result<(), ValidationError> {
        for (i, p) in self.presets.iter().enumerate() {
            let at = |e: ValidationError| {
                let mut e = e.within(&format!("presets[{i}]"));
                e.reason = format!("{} (preset `{}`)", e.reason, p.name);
                e
            };
            p.solver.validate().map_err(at)?;
            p.time_step.validate().map_err(at)?;
            if !(p.particle_radius.is_finite() && p.particle_radius > 0.0) {
                return Err(at(ValidationError::new(
                    "particle_radius",
                    format!("must be a positive number (got {})", p.particle_radius),
                )));
            }
        }
        Ok(())
    }

    /// The preset called `name`.
    pub fn get(&self, name: &str) -> Option<&Preset> {
        self.presets.iter().find(|p| p.name == name)
    }
}
