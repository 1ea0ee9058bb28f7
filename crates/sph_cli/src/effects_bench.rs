//! `sph bench effects`: what each opt-in effect costs.
//!
//! One dam break (DFSPH, cubic spline, fixed 1 ms steps) is run to a moving state once; every
//! configuration then starts from a copy of that state, takes a few untimed steps (its effect
//! buffers are sized) and is timed over the same number of steps. The configurations run
//! interleaved, round after round, and the table reports medians over the rounds: each effect
//! alone, all of them, the bare solver (no viscosity, no effect) and "all declared, all off"
//! (every kind declared with zero coefficients), which must cost what the bare solver costs,
//! and the bare solver with the separation-speed guard off (what the guard costs).

use crate::system::{busy_cpu_seconds, cpu_model, cpu_seconds, loadavg};
use sph::effects::{EffectKind, EffectSpec};
use sph::emitter::lattice;
use sph::guards::DEFAULT_MAX_SEPARATION_SPEED;
use sph::prelude::*;
use std::fmt::Write as _;
use std::time::Instant;

/// Options of the benchmark.
#[derive(Debug, Clone)]
pub struct EffectsBenchOptions {
    /// Particle radius (m); 0.01 gives 7,500 fluid particles.
    pub particle_radius: f32,
    /// Rounds (each configuration once per round).
    pub repeats: usize,
    /// Timed steps per run.
    pub steps: usize,
    /// Steps from rest to the state every run starts from.
    pub warmup_steps: usize,
    /// Print each run on stderr.
    pub progress: bool,
}

impl Default for EffectsBenchOptions {
    fn default() -> Self {
        Self {
            particle_radius: 0.01,
            // 7 rounds left ±10 % noise between equal configurations on this 2-core machine
            repeats: 21,
            steps: 50,
            warmup_steps: 250,
            progress: true,
        }
    }
}

/// One row of the table.
#[derive(Debug, Clone)]
pub struct EffectsBenchRow {
    /// What ran.
    pub name: String,
    /// The parameters, as a scene would declare them.
    pub declared: String,
    /// Wall time per step (ms), one per round.
    pub ms_per_step: Vec<f64>,
    /// Wall time per step of the effect itself (ms, from `PhaseTimes::effect_ms`), one per
    /// round.
    pub effect_ms_per_step: Vec<f64>,
    /// Density iterations per step, one per round.
    pub pressure_iterations: Vec<f64>,
    /// Implicit viscosity iterations per step, one per round.
    pub viscosity_iterations: Vec<f64>,
    /// Bytes held in effect buffers.
    pub effect_bytes: usize,
}

/// The benchmark's result.
#[derive(Debug, Clone)]
pub struct EffectsBenchReport {
    /// Rows, in table order (the bare solver first).
    pub rows: Vec<EffectsBenchRow>,
    /// Fluid particles.
    pub fluid_particles: usize,
    /// Boundary particles.
    pub boundary_particles: usize,
    /// Rayon threads.
    pub threads: usize,
    /// The options it ran with.
    pub options: EffectsBenchOptions,
    /// One-minute load average before the run.
    pub load_before: Option<f64>,
    /// CPU seconds other processes used per wall second during the run.
    pub other_cpu_per_s: Option<f64>,
}

/// A configuration: the settings' viscosity and the declared effects.
struct Config {
    name: &'static str,
    viscosity: ViscosityModel,
    effects: Vec<EffectSpec>,
    /// The separation-speed guard (`sph::guards`); the engine's default but in one row.
    max_separation_speed: f32,
}

fn configs() -> Vec<Config> {
    let standard = EffectSpec::Viscosity {
        model: ViscosityModel::Standard,
        kinematic_viscosity: 0.01,
    };
    let implicit = |nu| EffectSpec::ImplicitViscosity {
        kinematic_viscosity: nu,
        boundary_viscosity: 0.0,
        tolerance: 1.0e-3,
        max_iterations: 100,
    };
    let typical = EffectSpec::typical;
    let xsph = typical(EffectKind::Xsph);
    let tension = typical(EffectKind::SurfaceTension);
    let vorticity = typical(EffectKind::VorticityConfinement);
    let friction = typical(EffectKind::BoundaryFriction);
    let off = std::iter::once(standard)
        .chain([xsph, tension, vorticity, friction])
        .map(EffectSpec::switched_off)
        .collect();
    let none = ViscosityModel::None;
    let guard = DEFAULT_MAX_SEPARATION_SPEED;
    let one = |name, e| Config {
        name,
        viscosity: none,
        effects: vec![e],
        max_separation_speed: guard,
    };
    vec![
        Config {
            name: "bare solver (nothing declared)",
            viscosity: none,
            effects: vec![],
            max_separation_speed: guard,
        },
        Config {
            name: "all declared, all off",
            viscosity: none,
            effects: off,
            max_separation_speed: guard,
        },
        Config {
            name: "bare solver, separation guard off",
            viscosity: none,
            effects: vec![],
            max_separation_speed: f32::INFINITY,
        },
        Config {
            name: "settings' viscosity (Standard)",
            viscosity: ViscosityModel::Standard,
            effects: vec![],
            max_separation_speed: guard,
        },
        one("Viscosity (Standard)", standard),
        one(
            "Viscosity (MullerLaplacian)",
            typical(EffectKind::Viscosity),
        ),
        one("ImplicitViscosity, ν dt/(2r)² = 0.025", implicit(0.01)),
        one("ImplicitViscosity, ν dt/(2r)² = 2.5", implicit(1.0)),
        one("Xsph", xsph),
        one("SurfaceTension (with adhesion)", tension),
        one("VorticityConfinement", vorticity),
        one("BoundaryFriction", friction),
        Config {
            name: "game water (the plugin's default)",
            viscosity: none,
            effects: EffectSpec::GAME_WATER.to_vec(),
            max_separation_speed: guard,
        },
        Config {
            name: "all on (implicit viscosity)",
            viscosity: none,
            effects: vec![implicit(0.01), xsph, tension, vorticity, friction],
            max_separation_speed: guard,
        },
    ]
}

/// A compact RON rendering of the declared effects.
fn declared(c: &Config) -> String {
    let mut parts: Vec<String> = Vec::new();
    if c.viscosity != ViscosityModel::None {
        parts.push(format!("settings.viscosity: {:?}, ν = 0.01", c.viscosity));
    }
    for e in &c.effects {
        let s = ron::to_string(e).unwrap_or_else(|_| format!("{e:?}"));
        parts.push(s);
    }
    if c.max_separation_speed != DEFAULT_MAX_SEPARATION_SPEED {
        parts.push(format!(
            "guards.max_separation_speed: {}",
            c.max_separation_speed
        ));
    }
    if parts.is_empty() {
        "—".into()
    } else {
        parts.join(", ")
    }
}

/// The dam break every run starts from: a block 25 × 25 × 12 spacings in a tank
/// 80 × 40 × 15 spacings (7,500 fluid particles at r = 1 cm).
fn dam_break(r: f32) -> FluidWorld {
    let d = 2.0 * r;
    let settings = SimulationSettings {
        particle_radius: r,
        viscosity: ViscosityModel::None,
        solver: SolverSettings::dfsph(0.05),
        time_step: TimeStepMode::Fixed { dt: 0.001 },
        ..Default::default()
    };
    let mut world = sph_test_support::tank::tank_world(settings, Vec3::new(80.0, 40.0, 15.0) * d);
    let block = lattice(Vec3::splat(2.0 * d), [25, 25, 12], d);
    world.add_particles(block.into_iter().map(|p| (p, Vec3::ZERO)));
    world
}

fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(|a, b| a.total_cmp(b));
    let n = s.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        s[n / 2]
    } else {
        0.5 * (s[n / 2 - 1] + s[n / 2])
    }
}

/// Runs the benchmark.
pub fn run(opts: &EffectsBenchOptions) -> Result<EffectsBenchReport, String> {
    let load_before = loadavg();
    let (busy0, own0, wall0) = (busy_cpu_seconds(), cpu_seconds(), Instant::now());
    let mut start = dam_break(opts.particle_radius);
    for _ in 0..opts.warmup_steps {
        start.step(0.001);
    }
    if start.last_stats().non_finite > 0 {
        return Err("the dam break went non-finite during warm-up".into());
    }
    let configs = configs();
    let mut rows: Vec<EffectsBenchRow> = configs
        .iter()
        .map(|c| EffectsBenchRow {
            name: c.name.to_string(),
            declared: declared(c),
            ms_per_step: Vec::new(),
            effect_ms_per_step: Vec::new(),
            pressure_iterations: Vec::new(),
            viscosity_iterations: Vec::new(),
            effect_bytes: 0,
        })
        .collect();
    for round in 0..opts.repeats {
        for (c, row) in configs.iter().zip(rows.iter_mut()) {
            let mut world = start.clone();
            let mut settings = *world.settings();
            settings.viscosity = c.viscosity;
            settings.kinematic_viscosity = 0.01;
            world.set_settings(settings).map_err(|e| e.to_string())?;
            world.guards.max_separation_speed = c.max_separation_speed;
            world
                .set_effects(c.effects.clone())
                .map_err(|e| format!("{}: {e}", c.name))?;
            for _ in 0..5 {
                world.step(0.001);
            }
            let mut times = sph::stats::PhaseTimes::default();
            let (mut iterations, mut viscosity_iterations) = (0u64, 0u64);
            let t0 = Instant::now();
            for _ in 0..opts.steps {
                let s = world.step(0.001);
                times.accumulate(&s.times);
                iterations += s.pressure_iterations as u64;
                viscosity_iterations += s.viscosity_iterations as u64;
            }
            let wall = t0.elapsed().as_secs_f64() * 1e3 / opts.steps as f64;
            if world.last_stats().non_finite > 0 {
                return Err(format!("{}: non-finite values", c.name));
            }
            let own: f64 = EffectKind::ALL.iter().map(|k| times.effect(*k)).sum();
            row.ms_per_step.push(wall);
            row.effect_ms_per_step.push(own / opts.steps as f64);
            row.pressure_iterations
                .push(iterations as f64 / opts.steps as f64);
            row.viscosity_iterations
                .push(viscosity_iterations as f64 / opts.steps as f64);
            row.effect_bytes = world.effect_memory_bytes();
            if opts.progress {
                eprintln!(
                    "round {}/{} {:<40} {wall:7.2} ms/step, effects {:6.2} ms/step",
                    round + 1,
                    opts.repeats,
                    c.name,
                    own / opts.steps as f64
                );
            }
        }
    }
    let wall = wall0.elapsed().as_secs_f64();
    let other_cpu_per_s = match (busy0, busy_cpu_seconds(), own0, cpu_seconds()) {
        (Some(b0), Some(b1), Some(o0), Some(o1)) => Some(((b1 - b0) - (o1 - o0)).max(0.0) / wall),
        _ => None,
    };
    Ok(EffectsBenchReport {
        load_before,
        other_cpu_per_s,
        rows,
        fluid_particles: start.len(),
        boundary_particles: start.boundaries.particle_count(),
        threads: sph::rayon_threads(),
        options: opts.clone(),
    })
}

/// The report as a Markdown page (`docs/effects.md`).
pub fn markdown(report: &EffectsBenchReport) -> String {
    let o = &report.options;
    let bare = median(&report.rows[0].ms_per_step);
    let mut s = String::new();
    let _ = writeln!(s, "# What the opt-in effects cost\n");
    let _ = writeln!(
        s,
        "Generated by `cargo run --release -p sph_cli --bin sph -- bench effects --markdown \
         docs/effects.md` on {} ({} rayon threads, no GPU).\n",
        cpu_model().unwrap_or_else(|| "an unknown CPU".into()),
        report.threads
    );
    if let (Some(load), Some(other)) = (report.load_before, report.other_cpu_per_s) {
        let _ = writeln!(
            s,
            "Load average before the run {load:.2}; other processes used {other:.2} CPU \
             seconds per wall second during it.\n"
        );
    }
    let _ = writeln!(
        s,
        "A dam break ({} fluid and {} boundary particles, r = {} m, DFSPH at 0.05 % / 0.1 %, \
         cubic spline, fixed 1 ms steps) is run {} steps from rest; every configuration \
         starts from a copy of that state, takes 5 untimed steps, then {} timed steps. The \
         configurations run interleaved, {} rounds; the figures are medians over the rounds, \
         and the fastest round is shown too (other load only ever slows a round down). *Effect ms* is the effects' own time \
         (`PhaseTimes::effect_ms`). The rest of a difference is the non-pressure phase's two \
         passes that only run when something accelerates (gravity into the accelerations, the \
         accelerations into the velocities; with nothing declared gravity goes straight into \
         the velocities), the memory traffic of the effect passes, any change in the solver's \
         iterations (shown), and run-to-run noise (compare the fastest rounds).\n",
        report.fluid_particles,
        report.boundary_particles,
        o.particle_radius,
        o.warmup_steps,
        o.steps,
        o.repeats
    );
    let _ = writeln!(
        s,
        "| configuration | ms/step | fastest round | vs bare | effect ms/step | density iterations | viscosity iterations | effect buffers | declared |"
    );
    let _ = writeln!(s, "| --- | --- | --- | --- | --- | --- | --- | --- | --- |");
    let fastest = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
    for row in &report.rows {
        let ms = median(&row.ms_per_step);
        let lo = fastest(&row.ms_per_step);
        let _ = writeln!(
            s,
            "| {} | {ms:.2} | {lo:.2} | {:+.1} % | {:.2} | {:.1} | {} | {} | `{}` |",
            row.name,
            100.0 * (ms / bare - 1.0),
            median(&row.effect_ms_per_step),
            median(&row.pressure_iterations),
            match median(&row.viscosity_iterations) {
                0.0 => "—".to_string(),
                v => format!("{v:.1}"),
            },
            if row.effect_bytes == 0 {
                "none".to_string()
            } else {
                format!("{:.0} KB", row.effect_bytes as f64 / 1024.0)
            },
            row.declared
        );
    }
    let off = median(&report.rows[1].ms_per_step);
    let (bare_min, off_min) = (
        fastest(&report.rows[0].ms_per_step),
        fastest(&report.rows[1].ms_per_step),
    );
    let _ = writeln!(
        s,
        "\n*All declared, all off* against the bare solver: {off:.2} against {bare:.2} ms/step \
         median ({:+.1} %), {off_min:.2} against {bare_min:.2} fastest ({:+.1} %); the effects' \
         own time is {:.3} ms/step and they hold no buffer.",
        100.0 * (off / bare - 1.0),
        100.0 * (off_min / bare_min - 1.0),
        median(&report.rows[1].effect_ms_per_step)
    );
    let unguarded = median(&report.rows[2].ms_per_step);
    let _ = writeln!(
        s,
        "\n*The separation-speed guard* (on by default, 10 m/s): the bare solver costs \
         {bare:.2} ms/step with it and {unguarded:.2} without ({:+.1} %; fastest rounds \
         {bare_min:.2} and {:.2}).",
        100.0 * (bare / unguarded - 1.0),
        fastest(&report.rows[2].ms_per_step)
    );
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_small_run_reports_every_configuration_and_zero_cost_when_off() {
        let report = run(&EffectsBenchOptions {
            particle_radius: 0.04,
            repeats: 1,
            steps: 3,
            warmup_steps: 10,
            progress: false,
        })
        .unwrap();
        assert_eq!(report.rows.len(), configs().len());
        // nothing declared, everything off, and the bare solver without the separation guard
        // run no effect code and hold nothing
        for row in &report.rows[..3] {
            assert_eq!(row.effect_ms_per_step, vec![0.0], "{}", row.name);
            assert_eq!(row.effect_bytes, 0, "{}", row.name);
        }
        assert!(
            report.rows[2]
                .declared
                .contains("max_separation_speed: inf")
        );
        for row in &report.rows[3..] {
            assert!(row.effect_ms_per_step[0] > 0.0, "{}", row.name);
        }
        let md = markdown(&report);
        assert!(md.contains("| bare solver (nothing declared) |"), "{md}");
        assert!(md.contains("bench effects --markdown docs/effects.md"));
    }
}
