//! `sph bench accuracy`: what accuracy costs in time.
//!
//! A sweep over the pressure solver and its parameter (Müller 2003's gas constant k, WCSPH's
//! stiffness B, DFSPH's density tolerance), the time stepping (CFL-adaptive or fixed dt) and
//! the particle radius, each point run on two scenes (see [`scenes`]): a 2D-like dam break
//! whose surge front is compared with the experiments of Koshizuka & Oka 1996 and Martin &
//! Moyce 1952, and a resting tank compared with hydrostatics. Every point records its cost
//! (wall seconds per simulated second and milliseconds per step, medians over repeats) and its
//! errors, and the sweep writes a CSV, a Markdown report with PNG plots (see [`plot`] and
//! [`report`]) and the presets an app can load ([`presets_from`]).
//!
//! Not the full cartesian product: every solver setting with CFL stepping at the reference
//! radius, every solver family at its middle setting at every radius, and fixed steps for
//! each family's middle setting at the reference radius.

pub mod plot;
pub mod progress;
pub mod report;
pub mod scenes;

use scenes::{DamResult, Replay, Sample, TankResult};
use serde::{Deserialize, Serialize};
use sph::prelude::*;
pub use sph::presets::{Preset, PresetsFile};
pub use sph::settings::SolverKind;
use std::fmt::Write as _;
use std::path::Path;

/// Müller 2003 with gas constant `k` (m²/s²), negative pressures kept as in the paper.
pub fn muller(k: f32) -> SolverSettings {
    SolverSettings::Muller2003 {
        gas_constant: k,
        negative_pressure: true,
    }
}

/// WCSPH with stiffness `b` (Pa) and γ = 7.
pub fn wcsph(b: f32) -> SolverSettings {
    SolverSettings::Wcsph {
        stiffness: b,
        exponent: 7.0,
    }
}

/// DFSPH with density tolerance `pct` (per cent), the default divergence tolerance (0.1 %)
/// and at most 100 iterations of each solve.
pub fn dfsph(pct: f32) -> SolverSettings {
    SolverSettings::dfsph(pct)
}

/// CFL-adaptive stepping of the sweep: Courant number 0.4, steps in [1 µs, 2 ms].
pub const CFL: TimeStepMode = TimeStepMode::Cfl {
    cfl: 0.4,
    dt_min: 1.0e-6,
    dt_max: 2.0e-3,
};

/// `x` to three decimals (so that 1e-4 s in f32 prints as 0.1 ms).
pub(crate) fn round3(x: f64) -> f64 {
    (x * 1e3).round() / 1e3
}

/// One point of the sweep.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Point {
    /// Pressure solver and its parameters.
    pub solver: SolverSettings,
    /// Step size control.
    pub time_step: TimeStepMode,
    /// Particle radius (m).
    pub particle_radius: f32,
}

impl Point {
    /// The solver family.
    pub fn family(&self) -> SolverKind {
        self.solver.kind()
    }

    /// The solver's swept parameter, e.g. "k = 1000", "B = 50 kPa", "tol 0.1 %".
    pub fn solver_parameter(&self) -> String {
        match self.solver {
            SolverSettings::Muller2003 { gas_constant, .. } => format!("k = {gas_constant}"),
            SolverSettings::Wcsph { stiffness, .. } => format!("B = {} kPa", stiffness / 1e3),
            SolverSettings::Dfsph {
                max_density_error_pct,
                ..
            } => format!("tol {} %", round3(max_density_error_pct as f64)),
        }
    }

    /// The swept parameter's value (k in m²/s², B in Pa, tolerance in per cent).
    pub fn parameter_value(&self) -> f64 {
        match self.solver {
            SolverSettings::Muller2003 { gas_constant, .. } => gas_constant as f64,
            SolverSettings::Wcsph { stiffness, .. } => stiffness as f64,
            SolverSettings::Dfsph {
                max_density_error_pct,
                ..
            } => max_density_error_pct as f64,
        }
    }

    /// "CFL 0.4" or "dt 0.5 ms".
    pub fn step_label(&self) -> String {
        match self.time_step {
            TimeStepMode::Cfl { cfl, .. } => format!("CFL {cfl}"),
            TimeStepMode::Fixed { dt } => format!("dt {} ms", round3(dt as f64 * 1e3)),
        }
    }

    /// Everything in one line, e.g. "DFSPH tol 0.1 %, CFL 0.4, r 5 mm".
    pub fn label(&self) -> String {
        format!(
            "{} {}, {}, r {} mm",
            self.family().display_name(),
            self.solver_parameter(),
            self.step_label(),
            round3(self.particle_radius as f64 * 1e3)
        )
    }

    /// A rough guess of the point's work (particle-steps of both scenes), for the progress
    /// bar's time estimate.
    pub fn work_estimate(&self) -> f64 {
        let r = self.particle_radius as f64;
        let d = 2.0 * r;
        let dam_n = (scenes::DAM_WIDTH as f64 / d).powi(2) * 2.1 * scenes::LAYERS_Z as f64;
        let tank_n = (scenes::TANK_WATER as f64 / d).powi(2) * scenes::TANK_LAYERS_Z as f64;
        let viscous = 0.1 * d * d / 0.01;
        let dt = match (self.time_step, self.solver) {
            (TimeStepMode::Fixed { dt }, _) => (dt as f64).min(viscous),
            (TimeStepMode::Cfl { cfl, dt_max, .. }, s) => {
                let c = match s {
                    SolverSettings::Muller2003 { gas_constant, .. } => (gas_constant as f64).sqrt(),
                    SolverSettings::Wcsph {
                        stiffness,
                        exponent,
                    } => (stiffness as f64 * exponent as f64 / 1000.0).sqrt(),
                    SolverSettings::Dfsph { .. } => 3.0,
                };
                (cfl as f64 * d / c).min(viscous).min(dt_max as f64)
            }
        };
        let iterations = if self.family() == SolverKind::Dfsph {
            4.0
        } else {
            1.0
        };
        iterations * (dam_n * 0.6 + tank_n * (scenes::TANK_SETTLE_S + scenes::TANK_MEASURE_S)) / dt
    }
}

/// A sweep: its points and how they are run.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// "default" or "quick".
    pub name: &'static str,
    /// The points, in run order.
    pub points: Vec<Point>,
    /// Timing passes over the stable points; costs are their medians (see [`run_sweep`]).
    pub repeats: usize,
    /// The radius at which every solver setting and the fixed steps run (m).
    pub reference_radius: f32,
    /// Wall-time cap of one scene run (s): a point that needs more is stopped and reported.
    pub wall_cap_s: f64,
}

/// The solver settings of a family, low to high accuracy; the middle one is the family's
/// reference.
pub fn family_settings(family: SolverKind) -> [SolverSettings; 3] {
    match family {
        SolverKind::Muller2003 => [muller(250.0), muller(1000.0), muller(4000.0)],
        SolverKind::Wcsph => [wcsph(12_500.0), wcsph(50_000.0), wcsph(200_000.0)],
        SolverKind::Dfsph => [dfsph(1.0), dfsph(0.1), dfsph(0.01)],
    }
}

/// Builds a sweep from its radii (the reference one among them) and fixed steps.
fn build(radii: &[f32], reference: f32, fixed: &[f32]) -> Vec<Point> {
    let mut points = Vec::new();
    for family in SolverKind::ALL {
        let settings = family_settings(family);
        for solver in settings {
            points.push(Point {
                solver,
                time_step: CFL,
                particle_radius: reference,
            });
        }
        for &r in radii.iter().filter(|&&r| r != reference) {
            points.push(Point {
                solver: settings[1],
                time_step: CFL,
                particle_radius: r,
            });
        }
        for &dt in fixed {
            points.push(Point {
                solver: settings[1],
                time_step: TimeStepMode::Fixed { dt },
                particle_radius: reference,
            });
        }
    }
    points
}

/// The default sweep: radii 10, 7 (reference) and 5 mm, fixed steps 0.25, 0.5 and 1 ms,
/// five timing passes (the machine it runs on is shared: a median of five resists bursts of
/// other load better than one of three).
pub fn default_sweep() -> Sweep {
    Sweep {
        name: "default",
        points: build(&[0.01, 0.007, 0.005], 0.007, &[2.5e-4, 5.0e-4, 1.0e-3]),
        repeats: 5,
        reference_radius: 0.007,
        wall_cap_s: 300.0,
    }
}

/// The quick sweep (for the test and a first look): coarse radii 12.5, 10 (reference) and
/// 8 mm, one fixed step of 1 ms, DFSPH at all tolerances but the compressible solvers at their
/// middle setting only, one run per point.
pub fn quick_sweep() -> Sweep {
    let r = 0.01;
    let mut points: Vec<Point> = family_settings(SolverKind::Dfsph)
        .into_iter()
        .map(|solver| Point {
            solver,
            time_step: CFL,
            particle_radius: r,
        })
        .collect();
    for family in [SolverKind::Muller2003, SolverKind::Wcsph] {
        points.push(Point {
            solver: family_settings(family)[1],
            time_step: CFL,
            particle_radius: r,
        });
    }
    for radius in [0.0125, 0.008] {
        points.push(Point {
            solver: dfsph(0.1),
            time_step: CFL,
            particle_radius: radius,
        });
    }
    points.push(Point {
        solver: dfsph(0.1),
        time_step: TimeStepMode::Fixed { dt: 1.0e-3 },
        particle_radius: r,
    });
    Sweep {
        name: "quick",
        points,
        repeats: 1,
        reference_radius: r,
        wall_cap_s: 60.0,
    }
}

/// The measurements of one point.
#[derive(Debug, Clone)]
pub struct Record {
    /// The point.
    pub point: Point,
    /// Timing runs the costs are medians of (1 for a point stopped early: the cost of its one
    /// measuring run, up to where it was stopped).
    pub repeats: usize,
    /// One-minute load average of the machine when the point started.
    pub load: Option<f64>,
    /// Dam break (cost: a median; the rest: from the measuring run).
    pub dam: DamResult,
    /// Resting tank (likewise).
    pub tank: TankResult,
}

impl Record {
    /// Stable on both scenes: nothing non-finite, nothing leaked, speeds within bounds.
    pub fn stable(&self) -> bool {
        self.dam.health.stable() && self.tank.health.stable()
    }

    /// Why not stable ("" if stable).
    pub fn failure(&self) -> String {
        let mut out = Vec::new();
        if !self.dam.health.stable() {
            out.push(format!("dam break: {}", self.dam.health.reason()));
        }
        if !self.tank.health.stable() {
            out.push(format!("tank: {}", self.tank.health.reason()));
        }
        out.join("; ")
    }

    /// The cost axis of the report: dam-break wall seconds per simulated second.
    pub fn cost(&self) -> f64 {
        self.dam.cost.wall_per_sim()
    }

    /// Dam-break RMS front error (per cent), if stable and measured.
    pub fn front_error_pct(&self) -> Option<f64> {
        self.dam.front_rms.map(|e| e * 100.0)
    }

    /// Dam-break mean density error (per cent).
    pub fn density_error_pct(&self) -> f64 {
        self.dam.density_err_mean * 100.0
    }
}

/// Runs one point's scenes once and measures them; returns the record (costs of this run,
/// `repeats` = 0) and the replays of its timed phases if neither run was stopped early.
pub fn run_point(point: &Point, wall_cap_s: f64) -> (Record, Option<(Replay, Replay)>) {
    let (s, ts, r) = (point.solver, point.time_step, point.particle_radius);
    let load = crate::system::loadavg();
    let (dam, dam_replay) = scenes::dam_break(s, ts, r, wall_cap_s);
    let (tank, tank_replay) = scenes::resting_tank(s, ts, r, wall_cap_s);
    let rec = Record {
        point: *point,
        repeats: 0,
        load,
        dam,
        tank,
    };
    (rec, dam_replay.zip(tank_replay))
}

/// Runs a sweep, drawing a progress bar on stderr: every point once to measure it, then
/// `repeats` timing passes over the points whose runs completed (interleaved, so that a burst
/// of other load on the machine spreads over many points rather than falling on one), and the
/// costs are the medians of the timing passes. A point stopped early (blow-up, leak, wall-time
/// cap) keeps the cost of its one run.
pub fn run_sweep(sweep: &Sweep, show_progress: bool) -> Vec<Record> {
    let work: Vec<f64> = sweep.points.iter().map(Point::work_estimate).collect();
    // a timing pass replays the timed phases only: about 40 % of a measuring run
    let replay_share = 0.4;
    let total: f64 = work.iter().sum::<f64>() * (1.0 + replay_share * sweep.repeats as f64);
    let mut bar = progress::Bar::new(total, show_progress);
    let n = sweep.points.len();
    let mut out = Vec::with_capacity(n);
    let mut replays = Vec::with_capacity(n);
    for (i, (p, w)) in sweep.points.iter().zip(&work).enumerate() {
        let label = p.label();
        bar.draw(&format!("measuring {}/{n}: {label}", i + 1));
        let (rec, replay) = run_point(p, sweep.wall_cap_s);
        bar.advance(*w);
        if !rec.stable() {
            bar.note(&format!("{label}: unstable ({})", rec.failure()));
        }
        if replay.is_none() {
            bar.advance(w * replay_share * sweep.repeats as f64);
        }
        out.push(rec);
        replays.push(replay);
    }
    let mut samples: Vec<(Vec<Sample>, Vec<Sample>)> = vec![Default::default(); n];
    for pass in 0..sweep.repeats {
        for i in 0..n {
            let Some((dam, tank)) = &replays[i] else {
                continue;
            };
            bar.draw(&format!(
                "timing pass {}/{}, {}/{n}: {}",
                pass + 1,
                sweep.repeats,
                i + 1,
                sweep.points[i].label()
            ));
            samples[i].0.push(dam.time());
            samples[i].1.push(tank.time());
            bar.advance(work[i] * replay_share);
        }
    }
    for (rec, (d, t)) in out.iter_mut().zip(&samples) {
        if !d.is_empty() {
            rec.dam.cost = scenes::median_cost(rec.dam.cost, d);
            rec.tank.cost = scenes::median_cost(rec.tank.cost, t);
        }
        rec.repeats = d.len().max(1);
    }
    bar.finish();
    out
}

/// The CSV columns, in order.
pub const CSV_COLUMNS: [&str; 40] = [
    "solver",
    "parameter",
    "parameter_value",
    "time_step",
    "dt_s",
    "cfl",
    "particle_radius_m",
    "repeats",
    "load_1min",
    "stable",
    "failure",
    "dam_particles",
    "dam_wall_s_per_sim_s",
    "dam_ms_per_step",
    "dam_cpu_s_per_sim_s",
    "dam_steps",
    "dam_density_err_mean_pct",
    "dam_density_err_max_pct",
    "front_rms_err_pct",
    "front_bias_pct",
    "dam_column_aspect",
    "dam_solver_capped_steps",
    "dam_fixed_splits",
    "dam_max_speed",
    "dam_leaks",
    "dam_non_finite",
    "tank_particles",
    "tank_wall_s_per_sim_s",
    "tank_ms_per_step",
    "tank_cpu_s_per_sim_s",
    "tank_steps",
    "tank_density_err_mean_pct",
    "tank_density_err_max_pct",
    "hydro_slope_err_pct",
    "hydro_bottom_err_pct",
    "rest_ke_per_particle_j",
    "rest_ke_drift_per_particle_j",
    "rest_rms_speed_m_s",
    "tank_max_speed",
    "tank_leaks",
];

fn opt(v: Option<f64>) -> String {
    v.map_or(String::new(), |x| format!("{x:.4}"))
}

/// The columns every run (dam break, tank) has: particles, cost, density errors (%).
fn run_columns(particles: usize, cost: &scenes::Cost, err_mean: f64, err_max: f64) -> [String; 7] {
    [
        particles.to_string(),
        format!("{:.5}", cost.wall_per_sim()),
        format!("{:.5}", cost.ms_per_step()),
        opt(cost.cpu_per_sim()),
        cost.steps.to_string(),
        format!("{:.5}", err_mean * 100.0),
        format!("{:.5}", err_max * 100.0),
    ]
}

/// The records as CSV (a header line with [`CSV_COLUMNS`], one line per record).
pub fn csv(records: &[Record]) -> String {
    let mut s = CSV_COLUMNS.join(",");
    s.push('\n');
    for r in records {
        let p = &r.point;
        let (dt, cfl) = match p.time_step {
            TimeStepMode::Fixed { dt } => (format!("{dt}"), String::new()),
            TimeStepMode::Cfl { cfl, .. } => (String::new(), format!("{cfl}")),
        };
        let kind = match p.time_step {
            TimeStepMode::Fixed { .. } => "fixed",
            TimeStepMode::Cfl { .. } => "cfl",
        };
        let (d, t) = (&r.dam, &r.tank);
        let fields = [
            p.family().display_name().to_string(),
            p.solver_parameter(),
            format!("{}", p.parameter_value()),
            kind.to_string(),
            dt,
            cfl,
            format!("{}", p.particle_radius),
            r.repeats.to_string(),
            opt(r.load),
            r.stable().to_string(),
            format!("\"{}\"", r.failure().replace('"', "'").replace(',', ";")),
        ]
        .into_iter()
        .chain(run_columns(
            d.particles,
            &d.cost,
            d.density_err_mean,
            d.density_err_max,
        ))
        .chain([
            opt(d.front_rms.map(|x| x * 100.0)),
            opt(d.front_bias.map(|x| x * 100.0)),
            format!("{:.4}", d.aspect),
            d.solver_capped.to_string(),
            d.fixed_splits.to_string(),
            format!("{:.4}", d.health.max_speed),
            d.health.leaks.to_string(),
            d.health.non_finite.to_string(),
        ])
        .chain(run_columns(
            t.particles,
            &t.cost,
            t.density_err_mean,
            t.density_err_max,
        ))
        .chain([
            opt(t.slope_err.map(|x| x * 100.0)),
            opt(t.bottom_err.map(|x| x * 100.0)),
            format!("{:.4e}", t.ke_per_particle),
            format!("{:.4e}", t.ke_drift),
            format!("{:.5}", t.rms_speed),
            format!("{:.4}", t.health.max_speed),
            t.health.leaks.to_string(),
        ])
        .collect::<Vec<_>>();
        let _ = writeln!(s, "{}", fields.join(","));
    }
    s
}

/// Indices of the records on the Pareto front of (cost, front error): stable records with a
/// front error that no other such record beats on both (or ties on one and beats on the
/// other), sorted by cost.
pub fn pareto_front(records: &[Record]) -> Vec<usize> {
    pareto_by(records, |r| r.front_error_pct())
}

/// Like [`pareto_front`] with another error measure.
pub fn pareto_by(records: &[Record], error: impl Fn(&Record) -> Option<f64>) -> Vec<usize> {
    let cands: Vec<(usize, f64, f64)> = records
        .iter()
        .enumerate()
        .filter(|(_, r)| r.stable())
        .filter_map(|(i, r)| Some((i, r.cost(), error(r)?)))
        .filter(|(_, c, e)| c.is_finite() && e.is_finite())
        .collect();
    let mut front: Vec<(usize, f64, f64)> = cands
        .iter()
        .filter(|&&(i, c, e)| {
            !cands
                .iter()
                .any(|&(j, c2, e2)| j != i && c2 <= c && e2 <= e && (c2 < c || e2 < e))
        })
        .copied()
        .collect();
    front.sort_by(|a, b| a.1.total_cmp(&b.1));
    front.into_iter().map(|(i, _, _)| i).collect()
}

/// Front error a preset may have at most (per cent): the ±15 % band of the integration test
/// `tests/tests/dam_break.rs`.
pub const PRESET_FRONT_ERROR_PCT: f64 = 15.0;

/// Mean density error (dam break) a preset may have at most (per cent): the 1 % density
/// variation that the usual choice of a speed of sound of ten times the fastest flow aims at
/// (Monaghan 1994, "Simulating free surface flows with SPH").
pub const PRESET_DENSITY_ERROR_PCT: f64 = 1.0;

/// Error of the fitted hydrostatic pressure gradient a preset may have at most (per cent):
/// a loose bound that only refuses a pressure field off by a large factor.
pub const PRESET_HYDRO_SLOPE_ERROR_PCT: f64 = 50.0;

/// Whether a record may become a preset: stable, front error ≤ [`PRESET_FRONT_ERROR_PCT`],
/// mean density error ≤ [`PRESET_DENSITY_ERROR_PCT`], hydrostatic gradient error ≤
/// [`PRESET_HYDRO_SLOPE_ERROR_PCT`].
pub fn preset_eligible(r: &Record) -> bool {
    r.stable()
        && r.front_error_pct()
            .is_some_and(|e| e <= PRESET_FRONT_ERROR_PCT)
        && r.density_error_pct() <= PRESET_DENSITY_ERROR_PCT
        && r.tank
            .slope_err
            .is_some_and(|e| e.abs() * 100.0 <= PRESET_HYDRO_SLOPE_ERROR_PCT)
}

/// The preset `name` made of a record's point and measurements.
fn preset_from_record(name: &str, r: &Record) -> Preset {
    Preset {
        name: name.into(),
        label: r.point.label(),
        solver: r.point.solver,
        time_step: r.point.time_step,
        particle_radius: r.point.particle_radius,
        dam_particles: r.dam.particles,
        wall_s_per_sim_s: r.cost(),
        ms_per_step: r.dam.cost.ms_per_step(),
        front_error_pct: r.front_error_pct().unwrap_or(f64::NAN),
        density_error_mean_pct: r.density_error_pct(),
        density_error_max_pct: r.dam.density_err_max * 100.0,
        hydrostatic_bottom_error_pct: r.tank.bottom_err.map(|x| x * 100.0),
    }
}

/// Picks the *game*, *balanced* and *accurate* presets, in that order.
///
/// Candidates are the records at the radius most records were run at (the reference radius:
/// costs at other radii are for other particle counts) that are [`preset_eligible`]; the picks
/// come from the candidates' Pareto front of (cost, mean density error), the error the
/// solvers' parameters control (the front errors of the stable points mostly lie within the
/// scatter of the experiments, see [`scenes::reference_floor`], and cannot rank them):
/// * *game*: the cheapest candidate;
/// * *accurate*: the candidate with the lowest mean density error;
/// * *balanced*: the front point whose cost is nearest, on a log scale, to the geometric mean
///   of the other two's costs (it may coincide with one of them).
///
/// None if no record qualifies.
pub fn presets_from(records: &[Record]) -> Option<[Preset; 3]> {
    let radius = reference_radius(records)?;
    let cands: Vec<Record> = records
        .iter()
        .filter(|r| r.point.particle_radius == radius && preset_eligible(r))
        .cloned()
        .collect();
    let front = pareto_by(&cands, |r| Some(r.density_error_pct()));
    let (&game, &accurate) = (front.first()?, front.last()?);
    let cost = |i: usize| cands[i].cost();
    let target = (cost(game).ln() + cost(accurate).ln()) / 2.0;
    let balanced = front
        .iter()
        .copied()
        .min_by(|&a, &b| {
            (cost(a).ln() - target)
                .abs()
                .total_cmp(&(cost(b).ln() - target).abs())
        })
        .unwrap_or(game);
    Some([
        preset_from_record("game", &cands[game]),
        preset_from_record("balanced", &cands[balanced]),
        preset_from_record("accurate", &cands[accurate]),
    ])
}

/// The radius most records were run at (the sweep's reference radius).
pub fn reference_radius(records: &[Record]) -> Option<f32> {
    let mut radii: Vec<(f32, usize)> = Vec::new();
    for r in records {
        match radii
            .iter_mut()
            .find(|(x, _)| *x == r.point.particle_radius)
        {
            Some((_, n)) => *n += 1,
            None => radii.push((r.point.particle_radius, 1)),
        }
    }
    radii.iter().max_by_key(|(_, n)| *n).map(|(r, _)| *r)
}

/// A fitted growth exponent: cost ∝ N^exponent over the family's middle setting at ≥ 3 radii.
#[derive(Debug, Clone, PartialEq)]
pub struct Exponent {
    /// Solver family.
    pub family: SolverKind,
    /// The solver setting it was fitted for.
    pub setting: String,
    /// Particle counts (dam break) fitted over.
    pub particles: Vec<usize>,
    /// Exponent of wall seconds per simulated second.
    pub wall_per_sim: f64,
    /// Exponent of milliseconds per step.
    pub ms_per_step: f64,
}

/// Least-squares slope of log y against log x.
pub fn log_slope(pts: &[(f64, f64)]) -> Option<f64> {
    let pts: Vec<(f64, f64)> = pts
        .iter()
        .filter(|(x, y)| *x > 0.0 && *y > 0.0)
        .map(|(x, y)| (x.ln(), y.ln()))
        .collect();
    let n = pts.len() as f64;
    if pts.len() < 2 {
        return None;
    }
    let (sx, sy) = pts.iter().fold((0.0, 0.0), |(a, b), (x, y)| (a + x, b + y));
    let (mx, my) = (sx / n, sy / n);
    let sxx: f64 = pts.iter().map(|(x, _)| (x - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|(x, y)| (x - mx) * (y - my)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

/// The resolution series: for each family, the CFL records of one solver setting run at three
/// or more radii whose dam breaks ran to the end (stable or not: the cost of a run that was
/// not stopped early is a full run's), sorted by particle count.
pub fn resolution_series(records: &[Record]) -> Vec<(SolverKind, Vec<&Record>)> {
    let mut out = Vec::new();
    for family in SolverKind::ALL {
        let mut best: Vec<&Record> = Vec::new();
        for r in records.iter().filter(|r| r.point.family() == family) {
            let same: Vec<&Record> = records
                .iter()
                .filter(|o| {
                    o.point.solver == r.point.solver
                        && matches!(o.point.time_step, TimeStepMode::Cfl { .. })
                        && o.dam.health.aborted.is_none()
                })
                .collect();
            if same.len() > best.len() {
                best = same;
            }
        }
        best.sort_by_key(|r| r.dam.particles);
        if best.len() >= 3 {
            out.push((family, best));
        }
    }
    out
}

/// Growth exponents of every family with a resolution series (see [`resolution_series`]).
pub fn exponents(records: &[Record]) -> Vec<Exponent> {
    resolution_series(records)
        .into_iter()
        .filter_map(|(family, rs)| {
            let wall: Vec<(f64, f64)> = rs
                .iter()
                .map(|r| (r.dam.particles as f64, r.cost()))
                .collect();
            let ms: Vec<(f64, f64)> = rs
                .iter()
                .map(|r| (r.dam.particles as f64, r.dam.cost.ms_per_step()))
                .collect();
            Some(Exponent {
                family,
                setting: rs[0].point.solver_parameter(),
                particles: rs.iter().map(|r| r.dam.particles).collect(),
                wall_per_sim: log_slope(&wall)?,
                ms_per_step: log_slope(&ms)?,
            })
        })
        .collect()
}

/// What the command writes, relative to its output folder.
pub const CSV_FILE: &str = "accuracy.csv";
/// The Markdown report.
pub const REPORT_FILE: &str = "accuracy.md";
/// Plot: error against cost.
pub const ERROR_PLOT: &str = "accuracy_error_vs_cost.png";
/// Plot: cost against particle count.
pub const SCALING_PLOT: &str = "accuracy_cost_vs_particles.png";

/// Facts about the run, for the report.
#[derive(Debug, Clone, Default)]
pub struct RunInfo {
    /// Machine description.
    pub machine: String,
    /// The command that made the report.
    pub command: String,
    /// One-minute load average before and after the sweep.
    pub load: (Option<f64>, Option<f64>),
    /// Wall time of the sweep (s).
    pub wall_s: f64,
    /// Sweep name.
    pub sweep: String,
    /// Repeats per point.
    pub repeats: usize,
    /// Reference radius (m).
    pub reference_radius: f32,
}

/// The machine: CPU model and core count from /proc/cpuinfo, and the rayon thread count.
pub fn machine_description() -> String {
    let cores = std::fs::read_to_string("/proc/cpuinfo")
        .map(|s| s.lines().filter(|l| l.starts_with("processor")).count())
        .unwrap_or(0);
    format!(
        "{} × {} (from /proc/cpuinfo), {} rayon threads, no GPU used",
        cores,
        crate::system::cpu_model().unwrap_or_else(|| "unknown CPU".into()),
        sph::rayon_threads()
    )
}

/// Writes the CSV, the plots and the report into `dir`, the presets to `presets_path`. An
/// existing report's hand-written section (see [`report::KEEP_BEGIN`]) is kept.
pub fn write_outputs(
    dir: &Path,
    presets_path: &Path,
    records: &[Record],
    info: &RunInfo,
) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let write = |name: &str, text: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text).map_err(|e| format!("{}: {e}", p.display()))
    };
    write(CSV_FILE, &csv(records))?;
    plot::error_vs_cost(&dir.join(ERROR_PLOT), records)?;
    plot::cost_vs_particles(&dir.join(SCALING_PLOT), records)?;
    let presets = presets_from(records);
    let file = PresetsFile {
        generated_by: info.command.clone(),
        machine: info.machine.clone(),
        presets: presets.clone().map(|p| p.to_vec()).unwrap_or_default(),
    };
    let json = serde_json::to_string_pretty(&file).map_err(|e| e.to_string())?;
    if let Some(parent) = presets_path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).map_err(|e| format!("{}: {e}", parent.display()))?;
    }
    std::fs::write(presets_path, json + "\n")
        .map_err(|e| format!("{}: {e}", presets_path.display()))?;
    let old = std::fs::read_to_string(dir.join(REPORT_FILE)).ok();
    write(
        REPORT_FILE,
        &report::markdown(records, info, presets.as_ref(), old.as_deref()),
    )?;
    Ok(())
}

/// Options of `sph bench accuracy`.
#[derive(Debug, Clone)]
pub struct BenchOptions {
    /// Run [`quick_sweep`] instead of [`default_sweep`].
    pub quick: bool,
    /// Output folder of the report, the CSV and the plots.
    pub out: std::path::PathBuf,
    /// Where the presets go (the core ships [`sph::presets::MEASURED_PATH`]).
    pub presets: std::path::PathBuf,
    /// Runs per point (default: the sweep's).
    pub repeats: Option<usize>,
    /// Draw the progress bar on stderr.
    pub progress: bool,
    /// Run only the points whose label contains this text (see [`Point::label`]).
    pub only: Option<String>,
}

/// Runs the sweep, writes the outputs into `opts.out` and prints a one-line summary per
/// point on stdout; returns the records.
pub fn bench(opts: &BenchOptions) -> Result<Vec<Record>, String> {
    let mut sweep = if opts.quick {
        quick_sweep()
    } else {
        default_sweep()
    };
    if let Some(n) = opts.repeats {
        sweep.repeats = n.max(1);
    }
    if let Some(only) = &opts.only {
        sweep.points.retain(|p| p.label().contains(only.as_str()));
    }
    let load_before = crate::system::loadavg();
    let t0 = std::time::Instant::now();
    let records = run_sweep(&sweep, opts.progress);
    let wall_s = t0.elapsed().as_secs_f64();
    let mut command = format!(
        "cargo run --release -p sph_cli --bin sph -- bench accuracy --out {}",
        opts.out.display()
    );
    if opts.quick {
        command.push_str(" --quick");
    }
    if let Some(n) = opts.repeats {
        let _ = write!(command, " --repeats {n}");
    }
    if let Some(only) = &opts.only {
        let _ = write!(command, " --only '{only}'");
    }
    let info = RunInfo {
        machine: machine_description(),
        command,
        load: (load_before, crate::system::loadavg()),
        wall_s,
        sweep: sweep.name.into(),
        repeats: sweep.repeats,
        reference_radius: sweep.reference_radius,
    };
    write_outputs(&opts.out, &opts.presets, &records, &info)?;
    println!(
        "{:<44} {:>6} {:>7} {:>9} {:>9} {:>9} {:>8} {:>8}",
        "point", "N", "stable", "wall s/s", "ms/step", "rho err%", "front %", "bottom %"
    );
    for r in &records {
        println!(
            "{:<44} {:>6} {:>7} {:>9.3} {:>9.3} {:>9.4} {:>8} {:>8}",
            r.point.label(),
            r.dam.particles,
            r.stable(),
            r.cost(),
            r.dam.cost.ms_per_step(),
            r.density_error_pct(),
            r.front_error_pct()
                .map_or("-".into(), |e| format!("{e:.1}")),
            r.tank
                .bottom_err
                .map_or("-".into(), |e| format!("{:.1}", e * 100.0))
        );
    }
    println!(
        "{} points in {:.0} s; wrote {} in {} and the presets to {}",
        records.len(),
        wall_s,
        [CSV_FILE, REPORT_FILE, ERROR_PLOT, SCALING_PLOT].join(", "),
        opts.out.display(),
        opts.presets.display()
    );
    Ok(records)
}
