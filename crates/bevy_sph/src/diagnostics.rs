//! Bevy diagnostics of the fluid: particle count, step time, substeps, density error, and the
//! time of each opt-in effect that runs.

use crate::SphSystems;
use crate::clock::sph_clock_advanced;
use crate::fluid::FluidParticles;
use bevy::diagnostic::{
    Diagnostic, DiagnosticMeasurement, DiagnosticPath, Diagnostics, DiagnosticsStore,
    RegisterDiagnostic,
};
use bevy::ecs::schedule::{InternedScheduleLabel, ScheduleLabel};
use bevy::platform::time::Instant;
use bevy::prelude::*;
use sph::effects::{EFFECT_KINDS, Effect, EffectKind};
use sph::world::FluidWorld;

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

/// Wall time of each opt-in effect in the last fixed step (ms), in the order of
/// [`EffectKind::ALL`]; see [`effect_ms`]. Only the effects that run are measured: the others
/// have no value.
pub static EFFECT_MS: [DiagnosticPath; EFFECT_KINDS] = [
    DiagnosticPath::const_new("sph/effects/viscosity_ms"),
    DiagnosticPath::const_new("sph/effects/implicit_viscosity_ms"),
    DiagnosticPath::const_new("sph/effects/xsph_ms"),
    DiagnosticPath::const_new("sph/effects/surface_tension_ms"),
    DiagnosticPath::const_new("sph/effects/vorticity_confinement_ms"),
    DiagnosticPath::const_new("sph/effects/boundary_friction_ms"),
];
/// Wall time of the program's custom forces together in the last fixed step (ms; no value
/// while none is added). Each one's time is in
/// [`FluidWorld::custom_forces`](sph::world::FluidWorld::custom_forces).
pub const CUSTOM_FORCES_MS: DiagnosticPath =
    DiagnosticPath::const_new("sph/effects/custom_forces_ms");
/// Bytes held in effect buffers (KiB).
pub const EFFECT_BUFFERS_KB: DiagnosticPath = DiagnosticPath::const_new("sph/effects/buffers_kb");

/// The diagnostic of effect `kind`'s time per fixed step (ms).
pub fn effect_ms(kind: EffectKind) -> &'static DiagnosticPath {
    &EFFECT_MS[kind.index()]
}

/// True if effect `kind` runs in `world`: declared with a non-zero coefficient, or, for
/// [`EffectKind::Viscosity`], the settings' viscosity in force.
pub fn effect_runs(world: &FluidWorld, kind: EffectKind) -> bool {
    world
        .effects()
        .iter()
        .any(|e| e.kind() == kind && e.is_active())
        || (kind == EffectKind::Viscosity
            && world.base_viscosity().is_some_and(|v| v.accelerates()))
}

/// Registers the fluid diagnostics and records them in [`SphSystems::Writeback`] after every
/// step of the fluid, in the schedule [`SphPlugins`](crate::SphPlugins) hands it (default
/// [`FixedUpdate`]). Nothing is recorded while `Time<Sph>` is paused.
#[derive(Debug, Clone)]
pub struct SphDiagnosticsPlugin {
    schedule: InternedScheduleLabel,
}

impl Default for SphDiagnosticsPlugin {
    fn default() -> Self {
        Self::new(FixedUpdate)
    }
}

impl SphDiagnosticsPlugin {
    /// Records the diagnostics in `schedule`, the schedule the fluid steps in.
    pub fn new(schedule: impl ScheduleLabel) -> Self {
        Self {
            schedule: schedule.intern(),
        }
    }
}

impl Plugin for SphDiagnosticsPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(
            self.schedule,
            (record_diagnostics, record_effect_diagnostics)
                .run_if(resource_exists::<DiagnosticsStore>)
                .run_if(resource_exists::<FluidParticles>)
                .run_if(sph_clock_advanced)
                .in_set(SphSystems::Writeback),
        );
        for path in [
            PARTICLES,
            STEP_MS,
            SUBSTEPS,
            DENSITY_ERROR_PCT,
            PRESSURE_ITERATIONS,
            EFFECT_BUFFERS_KB,
            CUSTOM_FORCES_MS,
        ]
        .into_iter()
        .chain(EFFECT_MS.iter().cloned())
        {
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

/// Writes the time of every effect that runs, and clears the history of those that do not
/// (so a removed effect shows no value).
pub(crate) fn record_effect_diagnostics(
    fluid: Res<FluidParticles>,
    mut store: ResMut<DiagnosticsStore>,
) {
    let world = fluid.world();
    let times = &fluid.last_frame().times;
    let now = Instant::now();
    for kind in EffectKind::ALL {
        let Some(d) = store.get_mut(effect_ms(kind)) else {
            continue;
        };
        if effect_runs(world, kind) {
            if d.is_enabled {
                d.add_measurement(DiagnosticMeasurement {
                    time: now,
                    value: times.effect(kind),
                });
            }
        } else if d.history_len() > 0 {
            d.clear_history();
        }
    }
    if let Some(d) = store.get_mut(&CUSTOM_FORCES_MS) {
        if world.effects_have_custom_forces() {
            if d.is_enabled {
                d.add_measurement(DiagnosticMeasurement {
                    time: now,
                    value: times.custom_ms,
                });
            }
        } else if d.history_len() > 0 {
            d.clear_history();
        }
    }
    if let Some(d) = store.get_mut(&EFFECT_BUFFERS_KB)
        && d.is_enabled
    {
        d.add_measurement(DiagnosticMeasurement {
            time: now,
            value: world.effect_memory_bytes() as f64 / 1024.0,
        });
    }
}
