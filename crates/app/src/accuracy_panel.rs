//! What accuracy costs, in the inspector: the measured presets and a live tally per setting.
//!
//! The presets (*game*, *balanced*, *accurate*) are the ones `sph bench accuracy` picked from
//! its measured cost–error front (`docs/accuracy.md`); the file it writes,
//! `crates/sph/data/accuracy_presets.json`, ships in the core (`sph::presets::MEASURED_JSON`). A preset sets the pressure solver
//! and the step control and keeps everything else (radius, viscosity, effects).
//!
//! The live tally keeps, for every solver and step setting run in the current scene, what it
//! cost here (wall seconds per simulated second, milliseconds per fixed step) and how
//! compressed the water was (mean and largest density error), so switching presets shows the
//! trade-off on the scene in front of you. A scene load or reset starts a new tally: the cost
//! depends on what the water is doing (a pour costs more than water at rest), so rows compare
//! fairly only when measured in the same phase.

use crate::history::StepSample;
use crate::scenes::ActiveScene;
use bevy::prelude::*;
use bevy_egui::egui;
use bevy_sph::core::error::ValidationError;
use bevy_sph::core::presets::{Preset, PresetsFile};
use bevy_sph::core::settings::{SimulationSettings, SolverSettings, TimeStepMode};
use bevy_sph::prelude::*;

/// The presets the core ships (written by `sph bench accuracy`).
pub const PRESETS_JSON: &str = bevy_sph::core::presets::MEASURED_JSON;

/// Rows kept in the tally (the oldest setting is dropped beyond it).
pub const MAX_ROWS: usize = 8;

/// The measured presets, or why they could not be read.
#[derive(Resource, Debug, Clone)]
pub struct MeasuredPresets(pub Result<PresetsFile, ValidationError>);

impl Default for MeasuredPresets {
    fn default() -> Self {
        Self(parse_presets(PRESETS_JSON))
    }
}

/// Reads and checks a presets file; the error says what is wrong (the app then shows it
/// instead of the preset buttons).
pub fn parse_presets(json: &str) -> Result<PresetsFile, ValidationError> {
    PresetsFile::from_json(json).map_err(|e| e.in_file("accuracy_presets.json"))
}

/// The settings an accuracy measurement is kept under: the pressure solver and the step
/// control.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Numerics {
    /// Pressure solver and its parameters.
    pub solver: SolverSettings,
    /// Step size control.
    pub time_step: TimeStepMode,
}

impl Numerics {
    /// The numerics of core settings.
    pub fn of(s: &SimulationSettings) -> Self {
        Self {
            solver: s.solver,
            time_step: s.time_step,
        }
    }

    /// The numerics of a preset.
    pub fn of_preset(p: &Preset) -> Self {
        Self {
            solver: p.solver,
            time_step: p.time_step,
        }
    }

    /// A short label, e.g. "DFSPH 0.1 %, dt 1 ms" or "WCSPH B 50k, CFL 0.4".
    pub fn label(&self) -> String {
        let solver = match self.solver {
            SolverSettings::Muller2003 { gas_constant, .. } => {
                format!("Müller k {gas_constant}")
            }
            SolverSettings::Wcsph { stiffness, .. } => format!("WCSPH B {}k", stiffness / 1e3),
            SolverSettings::Dfsph {
                max_density_error_pct,
                ..
            } => format!("DFSPH {max_density_error_pct} %"),
        };
        let step = match self.time_step {
            TimeStepMode::Fixed { dt } => format!("dt {} ms", dt * 1e3),
            TimeStepMode::Cfl { cfl, .. } => format!("CFL {cfl}"),
        };
        format!("{solver}, {step}")
    }
}

/// What one setting cost and how accurate it was, summed over the fixed steps it ran.
#[derive(Debug, Clone, PartialEq)]
pub struct Tally {
    /// The setting.
    pub numerics: Numerics,
    /// Fixed steps that advanced the fluid.
    pub steps: usize,
    /// Simulated seconds.
    pub simulated: f64,
    /// Wall milliseconds of the substeps.
    pub wall_ms: f64,
    /// Sum over the steps of the mean density error (%), for the mean.
    density_error_sum: f64,
    /// Largest single-particle density error seen (%).
    pub max_density_error_pct: f32,
    /// Sum over the steps of the fluid particle count, for the mean.
    particle_sum: f64,
}

impl Tally {
    fn new(numerics: Numerics) -> Self {
        Self {
            numerics,
            steps: 0,
            simulated: 0.0,
            wall_ms: 0.0,
            density_error_sum: 0.0,
            max_density_error_pct: 0.0,
            particle_sum: 0.0,
        }
    }

    /// Wall seconds per simulated second (`None` before anything was simulated).
    pub fn cost(&self) -> Option<f64> {
        (self.simulated > 0.0).then(|| self.wall_ms * 1e-3 / self.simulated)
    }

    /// Wall milliseconds per fixed step.
    pub fn ms_per_step(&self) -> Option<f64> {
        (self.steps > 0).then(|| self.wall_ms / self.steps as f64)
    }

    /// Mean over the steps of the mean density error (%).
    pub fn density_error_pct(&self) -> Option<f64> {
        (self.steps > 0).then(|| self.density_error_sum / self.steps as f64)
    }

    /// Mean fluid particle count.
    pub fn particles(&self) -> Option<f64> {
        (self.steps > 0).then(|| self.particle_sum / self.steps as f64)
    }
}

/// The tally of the current scene, one row per setting, in the order they were first run.
#[derive(Resource, Debug, Clone, Default)]
pub struct AccuracyLog {
    /// The rows, oldest first, at most [`MAX_ROWS`].
    pub rows: Vec<Tally>,
    /// The scene load the rows belong to.
    loads: Option<u32>,
}

impl AccuracyLog {
    /// Adds one fixed step run with `numerics`. Steps with no fluid are not counted (an empty
    /// scene costs nothing and says nothing about accuracy).
    pub fn record(&mut self, numerics: Numerics, s: &StepSample) {
        if s.particles == 0 || s.simulated <= 0.0 {
            return;
        }
        let row = match self.rows.iter().position(|r| r.numerics == numerics) {
            Some(i) => &mut self.rows[i],
            None => {
                if self.rows.len() == MAX_ROWS {
                    self.rows.remove(0);
                }
                self.rows.push(Tally::new(numerics));
                self.rows.last_mut().expect("just pushed")
            }
        };
        row.steps += 1;
        row.simulated += s.simulated;
        row.wall_ms += s.step_ms;
        row.density_error_sum += f64::from(s.density_error_pct);
        row.max_density_error_pct = row.max_density_error_pct.max(s.max_density_error_pct);
        row.particle_sum += s.particles as f64;
    }

    /// Starts over if `loads` (the scene's load count) is not the one the rows belong to.
    pub fn follow_scene(&mut self, loads: u32) {
        if self.loads != Some(loads) {
            self.rows.clear();
            self.loads = Some(loads);
        }
    }

    /// The row of `numerics`, if it ran.
    pub fn row(&self, numerics: &Numerics) -> Option<&Tally> {
        self.rows.iter().find(|r| r.numerics == *numerics)
    }
}

/// Keeps the measured presets and the live tally.
pub struct AccuracyPanelPlugin;

impl Plugin for AccuracyPanelPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<MeasuredPresets>()
            .init_resource::<AccuracyLog>()
            .add_systems(
                FixedUpdate,
                tally
                    .after(crate::history::record)
                    .after(SphSystems::Writeback),
            );
        if let Err(e) = &app.world().resource::<MeasuredPresets>().0 {
            warn!("presets not available: {e}");
        }
    }
}

fn tally(
    fluid: Res<FluidParticles>,
    history: Res<crate::history::StepHistory>,
    scene: Res<ActiveScene>,
    mut log: ResMut<AccuracyLog>,
    mut last: Local<Option<StepSample>>,
) {
    log.follow_scene(scene.loads);
    let Some(sample) = history.last().copied() else {
        return;
    };
    if *last == Some(sample) {
        return; // no new step
    }
    *last = Some(sample);
    log.record(Numerics::of(fluid.world().settings()), &sample);
}

fn fmt(v: Option<f64>, digits: usize) -> String {
    v.map_or("–".into(), |x| format!("{x:.digits$}"))
}

/// The inspector's "Accuracy and cost" section. A preset button edits `draft` (the
/// inspector applies it like any other edit); `current` is the setting in force.
pub fn show(
    ui: &mut egui::Ui,
    draft: &mut SphSettings,
    current: &SimulationSettings,
    presets: &MeasuredPresets,
    log: &AccuracyLog,
) {
    egui::CollapsingHeader::new("Accuracy and cost")
        .default_open(true)
        .show(ui, |ui| {
            let now = Numerics::of(current);
            match &presets.0 {
                Ok(file) => {
                    ui.horizontal(|ui| {
                        ui.label("preset");
                        for p in &file.presets {
                            let on = Numerics::of_preset(p) == now;
                            let hover = format!(
                                "{}\nmeasured by `sph bench accuracy` on a dam break of {} \
                                 particles (r {} mm) on {}:\n{:.2} s per simulated s, \
                                 {:.2} ms per step, density error {:.3} % mean / {:.2} % max, \
                                 front error {:.1} % vs Martin & Moyce / Koshizuka & Oka",
                                p.label,
                                p.dam_particles,
                                p.particle_radius * 1e3,
                                file.machine,
                                p.wall_s_per_sim_s,
                                p.ms_per_step,
                                p.density_error_mean_pct,
                                p.density_error_max_pct,
                                p.front_error_pct,
                            );
                            if ui
                                .selectable_label(on, &p.name)
                                .on_hover_text(hover)
                                .clicked()
                            {
                                draft.set_numerics(p.solver, p.time_step);
                            }
                        }
                    });
                    if let Some(p) = file.presets.iter().find(|p| Numerics::of_preset(p) == now) {
                        ui.small(format!(
                            "bench ({} particles): {:.2} s/s, {:.3} % density error",
                            p.dam_particles, p.wall_s_per_sim_s, p.density_error_mean_pct
                        ));
                    }
                }
                Err(e) => {
                    ui.colored_label(egui::Color32::LIGHT_RED, e.to_string());
                }
            }
            ui.label("measured here, since the scene (re)started:");
            egui::Grid::new("accuracy_tally")
                .num_columns(4)
                .striped(true)
                .show(ui, |ui| {
                    ui.strong("setting");
                    ui.strong("s / sim s");
                    ui.strong("ms / step");
                    ui.strong("density err % (mean / max)");
                    ui.end_row();
                    for row in &log.rows {
                        let label = row.numerics.label();
                        if row.numerics == now {
                            ui.strong(format!("▶ {label}"));
                        } else {
                            ui.label(label);
                        }
                        ui.label(fmt(row.cost(), 2));
                        ui.label(fmt(row.ms_per_step(), 1));
                        ui.label(format!(
                            "{} / {:.2}",
                            fmt(row.density_error_pct(), 3),
                            row.max_density_error_pct
                        ))
                        .on_hover_text(format!(
                            "{} fixed steps, {:.1} simulated s, {} particles on average",
                            row.steps,
                            row.simulated,
                            fmt(row.particles(), 0)
                        ));
                        ui.end_row();
                    }
                });
        });
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(simulated: f64, step_ms: f64, err: f32, particles: usize) -> StepSample {
        StepSample {
            simulated,
            step_ms,
            density_error_pct: err,
            max_density_error_pct: 2.0 * err,
            particles,
            ..Default::default()
        }
    }

    #[test]
    fn the_committed_presets_are_valid_and_ordered_by_cost() {
        let file = parse_presets(PRESETS_JSON).expect("the core's presets");
        let names: Vec<&str> = file.presets.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(names, ["game", "balanced", "accurate"]);
        let cost: Vec<f64> = file.presets.iter().map(|p| p.wall_s_per_sim_s).collect();
        assert!(cost[0] <= cost[1] && cost[1] <= cost[2], "{cost:?}");
        // each one applied to the app's settings gives valid settings that run it
        for p in &file.presets {
            let mut s = SphSettings::default();
            s.set_numerics(p.solver, p.time_step);
            let core = s.to_core(Vec3::NEG_Y);
            core.validate().unwrap();
            assert_eq!(Numerics::of(&core), Numerics::of_preset(p), "{}", p.name);
        }
    }

    #[test]
    fn a_broken_presets_file_is_an_error_not_a_panic() {
        let e = parse_presets("{").unwrap_err();
        assert_eq!(e.file.as_deref(), Some("accuracy_presets.json"), "{e}");
        assert!(e.reason.contains("line 1"), "{e}");
        let bad = PRESETS_JSON.replacen("\"dt\": 0.001", "\"dt\": -1.0", 1);
        assert_ne!(bad, PRESETS_JSON, "the game preset has a fixed dt of 1 ms");
        let e = parse_presets(&bad).unwrap_err();
        assert_eq!(e.path, "presets[0].time_step.dt", "{e}");
        assert!(e.reason.contains("game"), "{e}");
    }

    #[test]
    fn the_tally_sums_cost_and_error_per_setting() {
        let a = Numerics::of(&SimulationSettings::default());
        let b = Numerics {
            time_step: TimeStepMode::Fixed { dt: 1e-3 },
            ..a
        };
        let mut log = AccuracyLog::default();
        log.follow_scene(1);
        // 0.02 s simulated in 10 + 30 ms: 2 s per simulated second
        log.record(a, &sample(0.01, 10.0, 0.1, 100));
        log.record(a, &sample(0.01, 30.0, 0.3, 300));
        log.record(b, &sample(0.01, 5.0, 0.5, 100));
        // an empty scene is not counted
        log.record(b, &sample(0.01, 1.0, 0.0, 0));
        assert_eq!(log.rows.len(), 2);
        let ra = log.row(&a).unwrap();
        assert!((ra.cost().unwrap() - 2.0).abs() < 1e-9);
        assert!((ra.ms_per_step().unwrap() - 20.0).abs() < 1e-9);
        assert!((ra.density_error_pct().unwrap() - 0.2).abs() < 1e-6);
        assert!((ra.max_density_error_pct - 0.6).abs() < 1e-6);
        assert_eq!(ra.particles(), Some(200.0));
        assert_eq!(log.row(&b).unwrap().steps, 1);
        // the same load keeps the rows, a new load starts over
        log.follow_scene(1);
        assert_eq!(log.rows.len(), 2);
        log.follow_scene(2);
        assert!(log.rows.is_empty());
    }

    #[test]
    fn the_tally_keeps_the_newest_settings() {
        let mut log = AccuracyLog::default();
        for i in 0..MAX_ROWS + 2 {
            let n = Numerics {
                solver: SolverSettings::DFSPH_DEFAULT,
                time_step: TimeStepMode::Fixed {
                    dt: 1e-4 * (i + 1) as f32,
                },
            };
            log.record(n, &sample(0.01, 1.0, 0.1, 10));
        }
        assert_eq!(log.rows.len(), MAX_ROWS);
        assert_eq!(
            log.rows[0].numerics.time_step,
            TimeStepMode::Fixed { dt: 1e-4 * 3.0 },
            "the two oldest were dropped"
        );
    }

    #[test]
    fn labels_name_solver_and_step() {
        let n = Numerics {
            solver: SolverSettings::WCSPH_DEFAULT,
            time_step: TimeStepMode::Fixed { dt: 1e-3 },
        };
        assert_eq!(n.label(), "WCSPH B 50k, dt 1 ms");
    }
}
