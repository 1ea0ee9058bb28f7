//! Bevy diagnostics of the fluid: particle count, step time, substeps, density error.

use crate::fluid::FluidParticles;
use bevy::diagnostic::{Diagnostic, DiagnosticPath, Diagnostics, RegisterDiagnostic};
use bevy::prelude::*;

/// Fluid particles.
pub const PARTICLES: DiagnosticPath = DiagnosticPath::const_new("sph/particles");
/// Wall time of the last fixed step, all substeps (ms).
pub const STEP_MS: DiagnosticPath = DiagnosticPath::const_new("sph/step_ms");
/// Substeps in the last fixed step.
pub const SUBSTEPS: DiagnosticPath = DiagnosticPath::const_new("sph/substeps");
/// Mean compression at the last substep (%).
pub const DENSITY_ERROR_PCT: DiagnosticPath = DiagnosticPath::const_new("sph/density_error_pct");
/// Pressure iterations in the last fixed step.
pub const PRESSURE_ITERATIONS: DiagnosticPath =
    DiagnosticPath::const_new("sph/pressure_iterations");

/// Registers the fluid diagnostics and records them after every fixed step.
pub struct SphDiagnosticsPlugin;

impl Plugin for SphDiagnosticsPlugin {
    fn build(&self, app: &mut App) {
        for path in [
            PARTICLES,
            STEP_MS,
            SUBSTEPS,
            DENSITY_ERROR_PCT,
            PRESSURE_ITERATIONS,
        ] {
            app.register_diagnostic(Diagnostic::new(path));
        }
    }
}

/// Writes the last fixed step's figures into the diagnostics store.
pub(crate) fn record_diagnostics(fluid: Res<FluidParticles>, mut diagnostics: Diagnostics) {
    let f = fluid.last_frame();
    diagnostics.add_measurement(&PARTICLES, || fluid.len() as f64);
    diagnostics.add_measurement(&STEP_MS, || f.times.total_ms());
    diagnostics.add_measurement(&SUBSTEPS, || f.substeps as f64);
    diagnostics.add_measurement(&DENSITY_ERROR_PCT, || {
        f.last.density_error_avg as f64 * 100.0
    });
    diagnostics.add_measurement(&PRESSURE_ITERATIONS, || f.pressure_iterations as f64);
}
