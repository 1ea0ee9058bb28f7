//! `sph bench boundary`: what boundary particles far from the fluid cost, with boundary
//! culling off (every set placed, everything re-sorted when anything moves: the engine before
//! culling) and on (see [`sph::boundary::Boundaries`]).
//!
//! The scene is the app's teapot scene without the teapot: a table top (a 1.2 m × 0.8 m ×
//! 3 cm slab sampled on its surface, as the app samples the table's glTF mesh), a cup on it
//! and 8000 particles of r = 2.5 mm in the cup (DFSPH at 0.05 %, ν = 10⁻³ m²/s, fixed 1 ms
//! steps). Variants: everything static (the app's scene), the cup kinematic and moving at
//! 1 cm/s (a host moving the cup), and a kinematic paddle turning 0.4 m away from the water
//! (a moving collider elsewhere in the level), and the cup alone without the table (what the
//! fluid costs on its own). Every configuration starts from a copy of the same state; they
//! run interleaved, round after round, and the table reports medians over the rounds.

use crate::system::{cpu_model, loadavg};
use sph::boundary::{BoundaryMotion, BoundarySet, Pose};
use sph::prelude::*;
use sph::sampling;
use sph::solver::DfsphMethod;
use std::fmt::Write as _;
use std::time::Instant;

/// Options of the benchmark.
#[derive(Debug, Clone)]
pub struct BoundaryBenchOptions {
    /// Rounds (each configuration once per round).
    pub repeats: usize,
    /// Timed steps per run.
    pub steps: usize,
    /// Steps from the initial fill to the state every run starts from.
    pub warmup_steps: usize,
    /// Print each run on stderr.
    pub progress: bool,
    /// Simulated seconds of the resting-water table ([`resting_water`]); 0 leaves it out.
    pub rest_seconds: f32,
}

impl Default for BoundaryBenchOptions {
    fn default() -> Self {
        Self {
            repeats: 5,
            steps: 30,
            warmup_steps: 40,
            progress: true,
            rest_seconds: 4.0,
        }
    }
}

/// What else is in the teapot-like scene.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variant {
    /// Table and cup, both static (the app's teapot scene).
    Static,
    /// The cup is kinematic and moves at 1 cm/s.
    MovingCup,
    /// A kinematic paddle turns 0.4 m away from the water.
    FarPaddle,
    /// The cup alone, without the table.
    NoTable,
}

impl Variant {
    /// All variants, in table order.
    pub const ALL: [Variant; 4] = [
        Variant::Static,
        Variant::MovingCup,
        Variant::FarPaddle,
        Variant::NoTable,
    ];

    /// Row label.
    pub fn label(self) -> &'static str {
        match self {
            Variant::Static => "table + cup, static (the app's teapot scene)",
            Variant::MovingCup => "table + cup moving at 1 cm/s",
            Variant::FarPaddle => "table + cup + paddle turning 0.4 m away",
            Variant::NoTable => "cup alone (no table)",
        }
    }
}

/// Particle radius of the scene (m): the app's teapot scene.
pub const RADIUS: f32 = 0.0025;
/// Fixed step (s).
pub const DT: f32 = 1.0e-3;

/// The teapot-like scene: 8000 particles resting in a cup of inner radius 5.5 cm standing
/// on a table top, with the extras of `variant`.
pub fn teapot_like_world(variant: Variant) -> FluidWorld {
    let mut solver = SolverSettings::DFSPH_DEFAULT;
    if let SolverSettings::Dfsph {
        max_density_error_pct,
        ..
    } = &mut solver
    {
        *max_density_error_pct = 0.05;
    }
    let settings = SimulationSettings {
        particle_radius: RADIUS,
        kinematic_viscosity: 1.0e-3,
        solver,
        time_step: TimeStepMode::Fixed { dt: DT },
        max_particles: 8000,
        ..Default::default()
    };
    let mut world = FluidWorld::new(settings).expect("valid settings");
    let d = settings.spacing();
    if variant != Variant::NoTable {
        let table =
            sampling::box_surface(Vec3::new(-0.6, -0.03, -0.4), Vec3::new(0.6, 0.0, 0.4), d)
                .expect("table");
        world.add_boundary(BoundarySet::new(
            "table",
            BoundaryMotion::Static,
            table,
            Pose::default(),
        ));
    }
    let floor = 0.006;
    let cup = sampling::cup(Vec3::ZERO, 0.055, 0.14, 0.006, d).expect("cup");
    let cup_motion = if variant == Variant::MovingCup {
        BoundaryMotion::Kinematic
    } else {
        BoundaryMotion::Static
    };
    let cup_pose = Pose {
        translation: Vec3::new(0.0, floor, 0.0),
        ..Default::default()
    };
    let cup = world.add_boundary(BoundarySet::new("cup", cup_motion, cup, cup_pose));
    if variant == Variant::MovingCup
        && let Some(set) = world.boundaries.get_mut(cup)
    {
        set.linear_velocity = Vec3::new(0.01, 0.0, 0.0);
    }
    if variant == Variant::FarPaddle {
        let paddle =
            sampling::box_surface(Vec3::new(-0.1, 0.0, -0.01), Vec3::new(0.1, 0.1, 0.01), d)
                .expect("paddle");
        let id = world.add_boundary(BoundarySet::new(
            "paddle",
            BoundaryMotion::Kinematic,
            paddle,
            Pose {
                translation: Vec3::new(0.4, 0.0, 0.0),
                ..Default::default()
            },
        ));
        if let Some(set) = world.boundaries.get_mut(id) {
            set.angular_velocity = Vec3::new(0.0, 1.0, 0.0);
        }
    }
    // a column of water in the cup, one spacing from its wall
    let mut points = Vec::new();
    let n = (0.05 / d) as i32;
    for layer in 0.. {
        for i in -n..=n {
            for k in -n..=n {
                let p = Vec3::new(i as f32, 0.0, k as f32) * d
                    + Vec3::Y * (floor + d * (0.5 + layer as f32));
                if p.x * p.x + p.z * p.z < 0.049 * 0.049 {
                    points.push((p, Vec3::ZERO));
                }
            }
        }
        if points.len() >= 8000 {
            break;
        }
    }
    world.add_particles(points);
    world
}

/// One row: a variant with culling off and on.
#[derive(Debug, Clone)]
pub struct BoundaryBenchRow {
    /// The scene.
    pub variant: Variant,
    /// Fluid particles.
    pub fluid_particles: usize,
    /// Boundary particles over all sets.
    pub boundary_particles: usize,
    /// Wall time per step (ms) with culling off, one per round.
    pub ms_off: Vec<f64>,
    /// Wall time per step (ms) with culling on, one per round.
    pub ms_on: Vec<f64>,
    /// Boundary particles placed per step, culling off / on (mean over the timed steps).
    pub placed_per_step: (f64, f64),
    /// Boundary particles the neighbour search read per step (mean; culling on).
    pub active_per_step: f64,
    /// Largest position difference between the two runs after the timed steps (m): zero,
    /// or float round-off.
    pub max_position_difference: f32,
}

/// The benchmark's result.
#[derive(Debug, Clone)]
pub struct BoundaryBenchReport {
    /// One row per variant.
    pub rows: Vec<BoundaryBenchRow>,
    /// Rayon threads.
    pub threads: usize,
    /// The options it ran with.
    pub options: BoundaryBenchOptions,
    /// One-minute load average before the run.
    pub load_before: Option<f64>,
    /// The resting-water table ([`resting_water`]), if it was asked for.
    pub resting: Option<String>,
}

struct Run {
    ms_per_step: f64,
    placed: f64,
    active: f64,
    world: FluidWorld,
}

fn timed(start: &FluidWorld, culling: bool, steps: usize) -> Run {
    let mut world = start.clone();
    world.boundaries.set_culling(culling);
    for _ in 0..3 {
        world.step(DT);
    }
    let (mut placed, mut active) = (0usize, 0usize);
    let t = Instant::now();
    for _ in 0..steps {
        let s = world.step(DT);
        placed += s.boundary_placed;
        active += s.boundary_active;
    }
    let k = steps.max(1) as f64;
    Run {
        ms_per_step: t.elapsed().as_secs_f64() * 1e3 / k,
        placed: placed as f64 / k,
        active: active as f64 / k,
        world,
    }
}

fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    match s.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => s[n / 2],
        n => 0.5 * (s[n / 2 - 1] + s[n / 2]),
    }
}

fn fastest(v: &[f64]) -> f64 {
    v.iter().copied().fold(f64::INFINITY, f64::min)
}

/// Runs the benchmark.
pub fn run(opts: &BoundaryBenchOptions) -> Result<BoundaryBenchReport, String> {
    let load_before = loadavg();
    let starts: Vec<FluidWorld> = Variant::ALL
        .iter()
        .map(|&v| {
            let mut w = teapot_like_world(v);
            for _ in 0..opts.warmup_steps {
                w.step(DT);
            }
            w
        })
        .collect();
    let mut rows: Vec<BoundaryBenchRow> = Variant::ALL
        .iter()
        .zip(&starts)
        .map(|(&variant, w)| BoundaryBenchRow {
            variant,
            fluid_particles: w.len(),
            boundary_particles: w.boundaries.particle_count(),
            ms_off: Vec::new(),
            ms_on: Vec::new(),
            placed_per_step: (0.0, 0.0),
            active_per_step: 0.0,
            max_position_difference: 0.0,
        })
        .collect();
    for round in 0..opts.repeats.max(1) {
        for (row, start) in rows.iter_mut().zip(&starts) {
            let off = timed(start, false, opts.steps);
            let on = timed(start, true, opts.steps);
            if off.world.len() != on.world.len() {
                return Err(format!(
                    "{}: the runs lost different particles",
                    row.variant.label()
                ));
            }
            let diff = off
                .world
                .positions()
                .iter()
                .zip(on.world.positions())
                .map(|(a, b)| (*a - *b).length())
                .fold(0.0f32, f32::max);
            if opts.progress {
                eprintln!(
                    "round {round}: {}: off {:.2} ms/step, on {:.2} ms/step, placed {:.0} / {:.0}, \
                     active {:.0} of {}, max |Δx| {diff:.1e} m",
                    row.variant.label(),
                    off.ms_per_step,
                    on.ms_per_step,
                    off.placed,
                    on.placed,
                    on.active,
                    row.boundary_particles,
                );
            }
            row.ms_off.push(off.ms_per_step);
            row.ms_on.push(on.ms_per_step);
            row.placed_per_step = (off.placed, on.placed);
            row.active_per_step = on.active;
            row.max_position_difference = row.max_position_difference.max(diff);
        }
    }
    let resting = (opts.rest_seconds > 0.0).then(|| {
        if opts.progress {
            eprintln!("resting water, {} s", opts.rest_seconds);
        }
        resting_water(opts.rest_seconds, DfsphMethod::Jacobi)
    });
    Ok(BoundaryBenchReport {
        rows,
        threads: sph::rayon_threads(),
        options: opts.clone(),
        load_before,
        resting,
    })
}

/// The report as a Markdown page (`docs/boundary_culling.md`).
pub fn markdown(report: &BoundaryBenchReport) -> String {
    let mut out =
        String::from("# What boundary particles cost, and why resting water does not sleep\n\n");
    let _ = writeln!(
        out,
        "Generated by `cargo run --release -p sph_cli --bin sph -- bench boundary --markdown \
         docs/boundary_culling.md` on {} ({} rayon threads, no GPU); load average before the \
         run {}.\n",
        cpu_model().unwrap_or_else(|| "unknown CPU".into()),
        report.threads,
        report
            .load_before
            .map_or_else(|| "unknown".into(), |l| format!("{l:.2}")),
    );
    out.push_str(
        "The app's teapot scene without the teapot: a table top (1.2 m × 0.8 m × 3 cm, sampled \
         on its surface at 2r as the app samples the table's glTF mesh), a cup on it and 8000 \
         particles of r = 2.5 mm in the cup (DFSPH at 0.05 %, ν = 10⁻³ m²/s, fixed 1 ms steps). \
         *Culling off* is the engine before culling: every boundary set is placed in every \
         step, and any move re-sorts all of them, the table too. *Culling on* (the default, see \
         `sph::boundary::Boundaries`): the static sets are sorted once; a kinematic set is placed \
         and sorted alone, and only while it is within the support radius of the fluid's \
         bounding box. In both, the neighbour search reads only the boundary cells next to \
         cells with fluid (*read/step*, `StepStats::boundary_active`), so a static particle far \
         from the water costs nothing per step. *Placed/step* is `StepStats::boundary_placed`. \
         The two runs of a row start from the same state and end with the same particles, \
         bit for bit (*max |Δx|*; `tests/tests/boundary_culling.rs` checks it over a dam \
         break). Where everything is static (the app's scene) the two do the same work: the \
         table cost nothing per step before culling either; what culling saves is the \
         re-sorting of every set whenever one of them moves.\n\n",
    );
    let _ = writeln!(
        out,
        "{} fixed steps per run after {} from the fill, {} rounds run interleaved; medians over \
         the rounds, the fastest round in brackets (other load only ever slows a round down).\n",
        report.options.steps, report.options.warmup_steps, report.options.repeats,
    );
    let _ = writeln!(
        out,
        "| scene | fluid | boundary | ms/step, culling off (fastest) | ms/step, on (fastest) | \
         placed/step, off | placed/step, on | read/step | max \\|Δx\\| (m) |"
    );
    let _ = writeln!(
        out,
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"
    );
    for r in &report.rows {
        let _ = writeln!(
            out,
            "| {} | {} | {} | {:.2} ({:.2}) | {:.2} ({:.2}) | {:.0} | {:.0} | {:.0} ({:.1} %) | \
             {:.1e} |",
            r.variant.label(),
            r.fluid_particles,
            r.boundary_particles,
            median(&r.ms_off),
            fastest(&r.ms_off),
            median(&r.ms_on),
            fastest(&r.ms_on),
            r.placed_per_step.0,
            r.placed_per_step.1,
            r.active_per_step,
            100.0 * r.active_per_step / r.boundary_particles.max(1) as f64,
            r.max_position_difference,
        );
    }
    if let Some(rest) = &report.resting {
        out.push_str(
            "\n## Resting water\n\n\
             Issue 5 allows resting regions to sleep if that changes the result by less than \
             the solver's tolerance. The same scene with the app's stepping (frames of 1/60 s, \
             CFL 0.4, substeps ≤ 4 ms), from the fill (`sph bench boundary --rest 4` prints \
             this table alone):\n\n",
        );
        out.push_str(rest);
        out.push_str(
            "\nThe water in the cup never comes to a state that needs no update. Every substep \
             starts at the density solve's tolerance (mean compression 0.05 %), and the solve \
             takes tens of iterations to bring it back there: in SPH, water at rest is a balance that the pressure solve keeps \
             every substep against gravity, not a state without work. The particles keep a \
             residual motion of a few mm/s (median), which is the solver's noise floor: with \
             h = 1 cm and 2.4 ms substeps, a velocity divergence of v/h at 3 mm/s compresses \
             by about 0.07 % per substep, the size of the tolerance itself. A sleep threshold \
             below that motion puts nothing to sleep; one above it freezes particles that \
             still move by half a spacing per second, and what that changes is then bounded by \
             no tolerance of the solver. So nothing sleeps; the cost of the resting water is \
             the solver's, and the knob for it is the tolerance (`docs/accuracy.md`).\n",
        );
    }
    out
}

/// How still the water of the teapot-like scene gets at rest (the case for letting resting
/// regions sleep): from the fill, `seconds` of simulated time in frames of 1/60 s with the app's
/// CFL stepping (0.4, dt ≤ 4 ms); every half second a Markdown row with the particle speeds
/// (median, 90 %, 99 %, largest), the mean and largest compression, the density and
/// divergence iterations of the last substep and the mean ms per substep. `method` picks the
/// DFSPH solve (the default's is [`DfsphMethod::Jacobi`]).
pub fn resting_water(seconds: f32, method: DfsphMethod) -> String {
    let mut w = teapot_like_world(Variant::Static);
    let mut settings = *w.settings();
    settings.time_step = TimeStepMode::Cfl {
        cfl: 0.4,
        dt_min: 1.0e-5,
        dt_max: 4.0e-3,
    };
    w.set_settings(settings).expect("valid settings");
    set_method(&mut w, method);
    let mut out = String::from(
        "| t (s) | substep (ms) | \\|v\\| median (mm/s) | 90 % | 99 % | max | mean compression (%) \
         | largest (%) | density iterations | divergence iterations | ms/substep |\n\
         | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n",
    );
    let (mut ms, mut steps) = (0.0, 0);
    let frames = (seconds * 60.0).round() as usize;
    for f in 0..frames {
        let fs = w.advance(1.0 / 60.0);
        ms += fs.times.total_ms();
        steps += fs.substeps;
        if (f + 1) % 30 == 0 {
            let mut v: Vec<f32> = w.velocities().iter().map(|v| v.length() * 1e3).collect();
            v.sort_by(f32::total_cmp);
            let q = |p: f64| v.get(((v.len().max(1) - 1) as f64 * p) as usize).copied();
            let q = |p| q(p).unwrap_or(0.0);
            let _ = writeln!(
                out,
                "| {:.1} | {:.2} | {:.1} | {:.1} | {:.1} | {:.1} | {:.3} | {:.2} | {} | {} | {:.1} |",
                w.time(),
                fs.dt_max * 1e3,
                q(0.5),
                q(0.9),
                q(0.99),
                q(1.0),
                fs.last.density_error_avg * 100.0,
                fs.last.density_error_max * 100.0,
                fs.last.pressure_iterations,
                fs.last.divergence_iterations,
                ms / steps.max(1) as f64,
            );
            (ms, steps) = (0.0, 0);
        }
    }
    out
}

/// The teapot scene as the app runs it, without the teapot: [`teapot_like_world`]'s table
/// and cup with `particles` particles, the app's settings (DFSPH at 0.05 %, CFL 0.4 with
/// substeps of at most 4 ms, no settings viscosity) and game water
/// ([`EffectSpec::GAME_WATER`]: standard viscosity ν = 10⁻³ m²/s, σ = 0.0728 N/m with
/// adhesion 0.5, wall friction ν_b = 10⁻³ m²/s). Three quarters of the particles start as a
/// column in the cup; a nozzle 19 cm above the cup's floor pours the rest in (the app's spout:
/// r = 6 mm, 0.5 m/s), so the substeps are those of a stream falling into a pool.
pub fn game_water_world(particles: usize) -> FluidWorld {
    let mut w = teapot_like_world(Variant::Static);
    let mut settings = *w.settings();
    settings.max_particles = particles;
    settings.viscosity = ViscosityModel::None;
    settings.time_step = TimeStepMode::Cfl {
        cfl: 0.4,
        dt_min: 1.0e-5,
        dt_max: 4.0e-3,
    };
    settings.max_substeps = 40;
    w.set_settings(settings).expect("valid settings");
    let column = particles * 3 / 4;
    if w.len() > column {
        w.particles.truncate(column);
    }
    w.set_effects(EffectSpec::GAME_WATER.to_vec())
        .expect("game water is valid");
    w.add_emitter(NozzleEmitter {
        position: Vec3::new(-0.03, 0.196, 0.0),
        direction: Vec3::new(0.3, -1.0, 0.0),
        radius: 0.006,
        speed: 0.5,
        rate: None,
        enabled: true,
    });
    w
}

/// Options of [`game_water`].
#[derive(Debug, Clone)]
pub struct GameWaterOptions {
    /// Particle counts, one row each.
    pub particles: Vec<usize>,
    /// Simulated seconds from the fill before the timing starts.
    pub warmup: f32,
    /// Simulated seconds timed per run.
    pub seconds: f32,
    /// Runs per row (each from the same state).
    pub repeats: usize,
    /// Print each run on stderr.
    pub progress: bool,
    /// The DFSPH solve (the app's is [`DfsphMethod::Jacobi`]).
    pub method: DfsphMethod,
}

impl Default for GameWaterOptions {
    fn default() -> Self {
        Self {
            particles: vec![2000, 8000],
            warmup: 0.3,
            seconds: 0.5,
            repeats: 3,
            progress: true,
            method: DfsphMethod::Jacobi,
        }
    }
}

/// `--mirror F` and `--drift` of the cup benches: the DFSPH solve's boundary factor and
/// whether its density solve is split into pressure and drift
/// ([`sph::solver::Dfsph::boundary_mirror`], [`sph::solver::Dfsph::drift_correction`]; unset:
/// the solver's defaults).
pub static CUP_SOLVE: std::sync::OnceLock<(Option<f32>, bool)> = std::sync::OnceLock::new();

/// Sets the DFSPH solve of `w`'s solver (a world of another solver is left as it is).
fn set_method(w: &mut FluidWorld, method: DfsphMethod) {
    if let Some(d) = w.dfsph_mut() {
        d.method = method;
        if let Some(&(mirror, drift)) = CUP_SOLVE.get() {
            if let Some(f) = mirror {
                d.boundary_mirror = f;
            }
            d.drift_correction = drift;
        }
    }
}

/// Times [`game_water_world`] in frames of 1/60 s, as the app steps it; returns a Markdown
/// table with wall and CPU (user + system) time per substep and per simulated second, the
/// substeps per simulated second, density iterations per substep and the phase breakdown
/// (medians over the runs for the times, the fastest run for the phases).
pub fn game_water(opts: &GameWaterOptions) -> String {
    let mut out = String::from(
        "| particles | substeps / s | iterations / substep | ms / substep (wall) | CPU ms / substep \
         | wall s / simulated s | neighbours | divergence | viscosity | surface tension \
         | friction | other non-pressure | pressure | integrate | emit |\n\
         | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: \
         | ---: | ---: | ---: |\n",
    );
    let frame = 1.0 / 60.0;
    for &n in &opts.particles {
        let mut start = game_water_world(n);
        set_method(&mut start, opts.method);
        for _ in 0..(opts.warmup / frame).round() as usize {
            start.advance(frame);
        }
        let (mut wall, mut cpu, mut best) = (Vec::new(), Vec::new(), None::<(f64, FrameStats)>);
        let mut sub_per_s = 0.0;
        let mut iters = 0.0;
        for run in 0..opts.repeats.max(1) {
            let mut w = start.clone();
            let mut total = FrameStats::default();
            let frames = (opts.seconds / frame).round().max(1.0) as usize;
            let c0 = crate::system::cpu_seconds();
            let t = Instant::now();
            for _ in 0..frames {
                let f = w.advance(frame);
                total.substeps += f.substeps;
                total.simulated += f.simulated;
                total.pressure_iterations += f.pressure_iterations;
                total.times.accumulate(&f.times);
            }
            let elapsed = t.elapsed().as_secs_f64();
            let c = crate::system::cpu_seconds()
                .zip(c0)
                .map_or(f64::NAN, |(a, b)| a - b);
            let k = total.substeps.max(1) as f64;
            let ms = elapsed * 1e3 / k;
            wall.push(ms);
            cpu.push(c * 1e3 / k);
            sub_per_s = k / total.simulated;
            iters = total.pressure_iterations as f64 / k;
            if opts.progress {
                // a fingerprint of the end state: equal between builds that change no sum
                let print = w
                    .positions()
                    .iter()
                    .zip(w.velocities())
                    .fold(0.0f64, |s, (x, v)| {
                        s + (x.x + 2.0 * x.y + 3.0 * x.z) as f64 + (v.x - v.y + 0.5 * v.z) as f64
                    });
                eprintln!(
                    "game water {n}: run {run}: {} substeps, {ms:.3} ms/substep, CPU {:.3} ms/substep, \
                     {iters:.1} iterations/substep, {} particles, state {print:.9e}",
                    total.substeps,
                    c * 1e3 / k,
                    w.len(),
                );
            }
            if best.as_ref().is_none_or(|(b, _)| ms < *b) {
                best = Some((ms, total));
            }
        }
        let (_, b) = best.expect("one run");
        let k = b.substeps.max(1) as f64;
        let t = &b.times;
        let eff = |kind: EffectKind| t.effect(kind) / k;
        let effects: f64 = t.effect_ms.iter().sum::<f64>() / k;
        let _ = writeln!(
            out,
            "| {n} | {sub_per_s:.0} | {iters:.1} | {:.3} | {:.3} | {:.2} | {:.3} | {:.3} | {:.3} \
             | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} |",
            median(&wall),
            median(&cpu),
            median(&wall) * sub_per_s / 1e3,
            t.neighbors_ms / k,
            t.divergence_ms / k,
            eff(EffectKind::Viscosity),
            eff(EffectKind::SurfaceTension),
            eff(EffectKind::BoundaryFriction),
            t.non_pressure_ms / k - effects,
            t.pressure_ms / k,
            t.integrate_ms / k,
            t.emit_ms / k,
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fluid_reads_a_small_part_of_the_table_and_a_moving_cup_moves_alone() {
        let mut w = teapot_like_world(Variant::Static);
        assert_eq!(w.len(), 8000);
        let total = w.boundaries.particle_count();
        assert!(total > 80_000, "{total}");
        assert_eq!(
            w.step(DT).boundary_placed,
            total,
            "the first step sorts them all"
        );
        let s = w.step(DT);
        assert_eq!(s.boundary_placed, 0, "a static scene places nothing again");
        assert_eq!(s.boundary_particles, total);
        assert!(
            s.boundary_active < total / 8,
            "the water reads {} of {total}",
            s.boundary_active
        );
        let mut w = teapot_like_world(Variant::MovingCup);
        w.step(DT);
        let cup = w
            .boundaries
            .iter()
            .find(|(_, s)| s.name == "cup")
            .map(|(_, s)| s.len())
            .unwrap();
        assert_eq!(
            w.step(DT).boundary_placed,
            cup,
            "only the cup is placed again"
        );
        let mut w = teapot_like_world(Variant::FarPaddle);
        w.step(DT);
        assert_eq!(w.step(DT).boundary_placed, 0, "the paddle is out of reach");
    }
}
