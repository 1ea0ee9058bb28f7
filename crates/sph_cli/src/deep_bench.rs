//! `sph bench deep`: deep water at large steps. A resting column of 20 × 20 × 20 particles
//! (and its Froude-scaled family, a dropped column and a block thrown against a wall) run with
//! each DFSPH method ([`DfsphMethod`]), WCSPH and Müller 2003, measured side by side:
//! iterations per step, ms per step (interleaved rounds, so that the ratios see the same
//! machine load), mean and peak compression, largest speed and lost particles. The scenes are
//! engine-neutral peers-format specs ([`DamBreakSpec`]), so the same column runs on
//! SPlisHSPlasH through the peers harness (`--write-specs DIR`).

use crate::dambreak::DamBreakSpec;
use serde_json::{Value, json};
use sph::boundary::{BoundaryMotion, BoundarySet, Pose};
use sph::prelude::*;
use sph::solver::DfsphMethod;
use std::fmt::Write as _;
use std::time::Instant;

/// Gravity (m/s²).
const G: f32 = 9.81;

/// Radius of the reference scale (m): the app's cup.
pub const R_REF: f32 = 0.0025;

/// Step of the reference scale (s): the app's substep, at the viscous bound of ν = 10⁻³ m²/s.
pub const DT_REF: f32 = 0.0025;

/// Kinematic viscosity at the reference scale (m²/s); the family scales it by (r/R_REF)^1.5
/// (Froude similarity keeps ν / (L √(gL)) fixed).
pub const NU_REF: f32 = 1.0e-3;

/// The boundary factor of the conjugate gradient and projected Jacobi solves for this process
/// (`--mirror F`; unset: [`sph::solver::DEFAULT_BOUNDARY_MIRROR`]).
pub static WALL_FACTOR: std::sync::OnceLock<f32> = std::sync::OnceLock::new();

/// `--div-min N` and `--warm-total` of `sph bench deep`: the DFSPH solve's fewest divergence
/// iterations and whether its density solve warm-starts from the step's whole pressure
/// ([`sph::solver::Dfsph::min_divergence_iterations`], [`sph::solver::Dfsph::warm_start_total`]).
pub static SOLVE_OPTIONS: std::sync::OnceLock<(u32, bool)> = std::sync::OnceLock::new();

/// `--drift` of `sph bench deep`: the conjugate gradient density solve split into pressure
/// and drift ([`sph::solver::Dfsph::drift_correction`]).
pub static DRIFT_CORRECTION: std::sync::OnceLock<bool> = std::sync::OnceLock::new();

/// Applies `--mirror`, `--div-min`, `--warm-total` and `--drift` to a DFSPH solve.
fn apply_options(d: &mut sph::solver::Dfsph) {
    if let Some(&drift) = DRIFT_CORRECTION.get() {
        d.drift_correction = drift;
    }
    if let Some(&f) = WALL_FACTOR.get() {
        d.boundary_mirror = f;
    }
    if let Some(&(min, total)) = SOLVE_OPTIONS.get() {
        d.min_divergence_iterations = min;
        d.warm_start_total = total;
    }
}

/// A solver as the bench runs it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    /// DFSPH with this method.
    Dfsph(DfsphMethod),
    /// WCSPH with the spec's stiffness.
    Wcsph,
    /// Müller 2003 (the stability suite's set-up: k = c², c = 10 v_ref, clamped).
    Muller2003,
}

impl Method {
    /// Short name for the tables.
    pub fn name(&self) -> String {
        match self {
            Method::Dfsph(m) => DfsphMethod::COMPARED
                .iter()
                .find(|(_, x)| x == m)
                .map_or_else(|| format!("DFSPH {m:?}"), |(n, _)| format!("DFSPH {n}")),
            Method::Wcsph => "WCSPH".into(),
            Method::Muller2003 => "Muller2003".into(),
        }
    }
}

/// The deep-water scenes: 20 × 20 × 20 particles (20 layers deep) in a closed tank of single
/// boundary layers at spacing 2r.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Scene {
    /// Column filled at the walls' rest gap (`sph::sampling::WALL_REST_GAP`): water at rest.
    Resting,
    /// Column filled 4r from the walls, the peers' convention: it drops 1.8r onto the floor
    /// and spreads 1.8r into the side gaps while it settles.
    Settling,
    /// The column released with its bottom one column height (40r) above the rest gap.
    Dropped,
    /// A block at the rest gap of one wall, gravity turned towards the opposite wall 40 spacings
    /// further, which it hits at √(2g · 40 · 2r) (`axis` picks the wall: 0 a side wall, 1 the
    /// ceiling).
    Slam {
        /// Axis of the throw: 0 (side wall) or 1 (ceiling).
        axis: usize,
    },
}

impl Scene {
    /// Name for the tables.
    pub fn name(&self) -> &'static str {
        match self {
            Scene::Resting => "resting column",
            Scene::Settling => "settling column (4r fill)",
            Scene::Dropped => "dropped column",
            Scene::Slam { axis: 1 } => "thrown at ceiling",
            Scene::Slam { .. } => "thrown at wall",
        }
    }

    fn short(&self) -> &'static str {
        match self {
            Scene::Resting => "resting",
            Scene::Settling => "settling",
            Scene::Dropped => "drop",
            Scene::Slam { axis: 1 } => "ceiling",
            Scene::Slam { .. } => "wall",
        }
    }

    /// Distance the water falls or is thrown, in spacings 2r.
    pub fn fall_spacings(&self) -> f32 {
        match self {
            Scene::Resting | Scene::Settling => 0.9,
            Scene::Dropped => 20.0,
            Scene::Slam { .. } => 40.0,
        }
    }

    /// Reference speed (m/s) at radius r: √(2 g H) of the fall or throw over H, at least
    /// √(2 g · column height) (the speed hydrostatic pressure drives water to).
    pub fn v_ref(&self, r: f32) -> f32 {
        self.v_ref_sized(r, 20)
    }

    /// [`Scene::v_ref`] of the scene with `n` particles per axis.
    pub fn v_ref_sized(&self, r: f32, n: u32) -> f32 {
        let d = 2.0 * r;
        (2.0 * G * d * self.fall_spacings().max(20.0) * n as f32 / 20.0).sqrt()
    }

    /// The spec at radius `r` with step `dt` and duration `t_end`; ν scales as r^1.5.
    pub fn spec(&self, r: f32, dt: f32, t_end: f32) -> DamBreakSpec {
        self.spec_sized(r, dt, t_end, 20)
    }

    /// [`Scene::spec`] with `n` particles per axis (falls and throws scaled by n/20, so the
    /// scene keeps its shape).
    pub fn spec_sized(&self, r: f32, dt: f32, t_end: f32, n: u32) -> DamBreakSpec {
        let d = 2.0 * r;
        let rest = sph::sampling::WALL_REST_GAP * d;
        let gap = match self {
            Scene::Settling => 4.0 * r,
            _ => rest,
        };
        let width = 2.0 * gap + (n - 1) as f32 * d;
        let fall = self.fall_spacings() * d * n as f32 / 20.0;
        let (tank_max, first, gravity) = match self {
            Scene::Resting | Scene::Settling => (
                [width, 2.0 * gap + 1.5 * n as f32 * d, width],
                [gap, gap, gap],
                [0.0, -G, 0.0],
            ),
            Scene::Dropped => (
                [
                    width,
                    2.0 * gap + (n - 1) as f32 * d + fall + 0.5 * n as f32 * d,
                    width,
                ],
                [gap, gap + fall, gap],
                [0.0, -G, 0.0],
            ),
            Scene::Slam { axis } => {
                let mut size = [width; 3];
                size[*axis] = 2.0 * gap + (n - 1) as f32 * d + fall;
                let mut g = [0.0; 3];
                g[*axis] = G;
                (size, [gap; 3], g)
            }
        };
        DamBreakSpec {
            name: format!("deep-{}-r{}mm", self.short(), r * 1000.0),
            particle_radius: r,
            support_radius_factor: 4.0,
            tank_min: [0.0; 3],
            tank_max,
            fluid_first: first,
            fluid_counts: [n, n, n],
            density0: 1000.0,
            gravity,
            kinematic_viscosity: NU_REF * (r / R_REF).powf(1.5),
            dt,
            t_end,
            pressure_max_error_percent: 0.05,
            pressure_min_iterations: 2,
            pressure_max_iterations: 100,
            divergence_max_error_percent: 0.1,
            divergence_max_iterations: 100,
            wcsph_stiffness: 1000.0 * (10.0 * self.v_ref(r)).powi(2) / 7.0,
            wcsph_exponent: 7.0,
        }
    }
}

/// The spec as peers-format JSON (the keys of the peers' `scene.json`).
pub fn spec_json(s: &DamBreakSpec) -> Value {
    json!({
        "name": s.name,
        "comment": "bevy_sph deep-water bench scene (sph bench deep --write-specs); same keys as the peers' scene.json",
        "particle_radius": s.particle_radius,
        "support_radius_factor": s.support_radius_factor,
        "tank_min": s.tank_min, "tank_max": s.tank_max,
        "fluid_first": s.fluid_first, "fluid_counts": s.fluid_counts,
        "density0": s.density0, "gravity": s.gravity,
        "kinematic_viscosity": s.kinematic_viscosity,
        "dt": s.dt, "t_end": s.t_end,
        "pressure_max_error_percent": s.pressure_max_error_percent,
        "pressure_min_iterations": s.pressure_min_iterations,
        "pressure_max_iterations": s.pressure_max_iterations,
        "divergence_max_error_percent": s.divergence_max_error_percent,
        "divergence_max_iterations": s.divergence_max_iterations,
        "wcsph_stiffness": s.wcsph_stiffness, "wcsph_exponent": s.wcsph_exponent,
    })
}

/// What one run measured.
#[derive(Debug, Clone, Default)]
pub struct RunResult {
    /// Steps taken.
    pub steps: usize,
    /// Mean density iterations per step.
    pub iterations: f64,
    /// Mean divergence iterations per step.
    pub divergence_iterations: f64,
    /// Wall time per step (ms), mean over the steps after the first.
    pub ms_per_step: f64,
    /// Mean compression (per cent), averaged over the steps.
    pub mean_compression_pct: f64,
    /// Largest mean compression of any step (per cent).
    pub max_mean_compression_pct: f64,
    /// Largest single-particle compression of any step (per cent).
    pub peak_compression_pct: f64,
    /// Largest particle speed of any step (m/s).
    pub max_speed: f32,
    /// Particles lost: removed by the domain, or outside the tank at the end.
    pub lost: usize,
    /// Steps the separation-speed guard clamped in.
    pub clamped_steps: usize,
    /// Steps a DFSPH solve stopped at its iteration cap.
    pub capped_steps: usize,
    /// Mean density iterations over the last half of the run.
    pub late_iterations: f64,
    /// Centre of mass at the end, in units of 2r from the tank's lower corner.
    pub centre: Vec3,
}

/// The settings of `spec` for `method`: the spec's tolerances for DFSPH, its stiffness for
/// WCSPH, k = c² with c = 10 `v_ref` (clamped) for Müller 2003; fixed steps of the spec's dt.
pub fn settings(
    spec: &DamBreakSpec,
    method: Method,
    v_ref: f32,
) -> Result<SimulationSettings, String> {
    let solver = match method {
        Method::Dfsph(_) => SolverSettings::Dfsph {
            max_density_error_pct: spec.pressure_max_error_percent,
            min_iterations: spec.pressure_min_iterations,
            max_iterations: spec.pressure_max_iterations,
            divergence_solve: true,
            max_divergence_error_pct: spec.divergence_max_error_percent,
            max_divergence_iterations: spec.divergence_max_iterations,
            warm_start: true,
        },
        Method::Wcsph => SolverSettings::Wcsph {
            stiffness: spec.wcsph_stiffness,
            exponent: spec.wcsph_exponent,
        },
        Method::Muller2003 => SolverSettings::Muller2003 {
            gas_constant: (10.0 * v_ref).powi(2),
            negative_pressure: false,
        },
    };
    let mut s = spec.settings("DFSPH")?;
    s.solver = solver;
    s.max_substeps = 100_000;
    Ok(s)
}

/// The world of `spec` with `settings`: a closed tank of `wall_layers` boundary layers at
/// spacing 2r (extra layers outward; 1 is the peers' single layer) and the fluid lattice at
/// rest. For DFSPH, `method` picks the solve.
pub fn build_with(
    spec: &DamBreakSpec,
    settings: SimulationSettings,
    method: Method,
    wall_layers: u32,
) -> Result<FluidWorld, String> {
    let mut world = FluidWorld::new(settings).map_err(|e| e.to_string())?;
    let walls = sph::sampling::box_container(
        Vec3::from(spec.tank_min),
        Vec3::from(spec.tank_max),
        settings.spacing(),
        wall_layers.max(1),
    )
    .map_err(|e| format!("tank: {e:?}"))?;
    world.add_boundary(BoundarySet::new(
        "tank",
        BoundaryMotion::Static,
        walls,
        Pose::default(),
    ));
    let fluid = sph::emitter::lattice(
        Vec3::from(spec.fluid_first),
        spec.fluid_counts,
        settings.spacing(),
    );
    world.add_particles(fluid.into_iter().map(|p| (p, Vec3::ZERO)));
    if let (Method::Dfsph(m), Some(d)) = (method, world.dfsph_mut()) {
        d.method = m;
        apply_options(d);
    }
    Ok(world)
}

/// The world for `spec` and `method` with fixed steps (see [`settings`] and [`build_with`]).
pub fn build(
    spec: &DamBreakSpec,
    method: Method,
    v_ref: f32,
    wall_layers: u32,
) -> Result<FluidWorld, String> {
    build_with(spec, settings(spec, method, v_ref)?, method, wall_layers)
}

/// Runs `spec` with `method`; with `trace`, prints every step to stderr.
pub fn run(
    spec: &DamBreakSpec,
    method: Method,
    v_ref: f32,
    wall_layers: u32,
    trace: bool,
) -> Result<RunResult, String> {
    let mut world = build(spec, method, v_ref, wall_layers)?;
    let n0 = world.len();
    let nsteps = ((spec.t_end / spec.dt) - 1e-4).ceil().max(1.0) as usize;
    let d = 2.0 * spec.particle_radius;
    let mut r = RunResult {
        steps: nsteps,
        ..Default::default()
    };
    let (mut ms, mut late, mut late_n) = (0.0f64, 0.0f64, 0usize);
    for s in 0..nsteps {
        let t0 = Instant::now();
        let st = world.step(spec.dt);
        if s > 0 {
            ms += t0.elapsed().as_secs_f64() * 1e3;
        }
        r.iterations += st.pressure_iterations as f64;
        r.divergence_iterations += st.divergence_iterations as f64;
        if s >= nsteps / 2 {
            late += st.pressure_iterations as f64;
            late_n += 1;
        }
        r.mean_compression_pct += 100.0 * st.density_error_avg as f64;
        r.max_mean_compression_pct = r
            .max_mean_compression_pct
            .max(100.0 * st.density_error_avg as f64);
        r.peak_compression_pct = r
            .peak_compression_pct
            .max(100.0 * st.density_error_max as f64);
        r.max_speed = r.max_speed.max(st.max_speed);
        r.lost += st.removed + st.non_finite;
        r.clamped_steps += usize::from(st.pressure_clamped > 0);
        r.capped_steps +=
            usize::from(st.pressure_hit_max_iterations || st.divergence_hit_max_iterations);
        if trace {
            trace_step(&world, s, &st, d);
        }
    }
    let k = nsteps as f64;
    r.iterations /= k;
    r.divergence_iterations /= k;
    r.mean_compression_pct /= k;
    r.ms_per_step = ms / (nsteps.saturating_sub(1)).max(1) as f64;
    r.late_iterations = late / late_n.max(1) as f64;
    let lo = Vec3::from(spec.tank_min);
    let hi = Vec3::from(spec.tank_max);
    let outside = world
        .positions()
        .iter()
        .filter(|p| p.cmplt(lo).any() || p.cmpgt(hi).any())
        .count();
    r.lost = r.lost.max(n0 - world.len()) + outside;
    let c = world.positions().iter().fold(Vec3::ZERO, |a, p| a + *p) / world.len().max(1) as f32;
    r.centre = (c - lo) / d;
    Ok(r)
}

/// One line per step: iterations, compression, where the most compressed and the fastest
/// particle are (in units of 2r).
fn trace_step(world: &FluidWorld, s: usize, st: &StepStats, d: f32) {
    let (mut kmax, mut vmax) = (0usize, 0usize);
    let rho = world.densities();
    let v = world.velocities();
    for i in 0..world.len().min(rho.len()) {
        if rho[i] > rho[kmax] {
            kmax = i;
        }
        if v[i].length_squared() > v[vmax].length_squared() {
            vmax = i;
        }
    }
    let p = world.positions();
    if p.is_empty() {
        return;
    }
    eprintln!(
        "step {s:4} it {:3}/{:3} mean {:.4}% peak {:.2}% at {:.1?} | vmax {:.3} at {:.1?} v {:.2?} | clamped {}",
        st.pressure_iterations,
        st.divergence_iterations,
        100.0 * st.density_error_avg,
        100.0 * st.density_error_max,
        (p[kmax] / d).to_array(),
        st.max_speed,
        (p[vmax] / d).to_array(),
        v[vmax].to_array(),
        st.pressure_clamped,
    );
}

/// Parses a method name: `jacobi`, `pjacobi`, `pjacobi-0.5`, `cg`, `wcsph`, `muller`.
pub fn parse_method(name: &str) -> Result<Method, String> {
    Ok(match name.to_ascii_lowercase().as_str() {
        "jacobi" | "old" => Method::Dfsph(DfsphMethod::Jacobi),
        "pjacobi" => Method::Dfsph(DfsphMethod::ProjectedJacobi { omega: 1.0 }),
        "cg" => Method::Dfsph(DfsphMethod::ConjugateGradient),
        m if m.starts_with("pjacobi-") => {
            let omega: f32 = m["pjacobi-".len()..]
                .parse()
                .map_err(|_| format!("`{m}`: pjacobi-OMEGA, e.g. pjacobi-0.7"))?;
            if !(omega > 0.0 && omega <= 2.0) {
                return Err(format!(
                    "`{m}`: the relaxation OMEGA must lie in (0, 2], e.g. pjacobi-0.7"
                ));
            }
            Method::Dfsph(DfsphMethod::ProjectedJacobi { omega })
        }
        "wcsph" => Method::Wcsph,
        "muller" | "muller2003" => Method::Muller2003,
        m => {
            return Err(format!(
                "unknown method `{m}` (jacobi, pjacobi, pjacobi-0.5, cg, wcsph, muller)"
            ));
        }
    })
}

/// Parses a scene name: `resting`, `settling`, `drop`, `wall`, `ceiling`.
pub fn parse_scene(name: &str) -> Result<Scene, String> {
    Ok(match name {
        "resting" => Scene::Resting,
        "settling" | "column" => Scene::Settling,
        "drop" | "dropped" => Scene::Dropped,
        "wall" | "slam" => Scene::Slam { axis: 0 },
        "ceiling" => Scene::Slam { axis: 1 },
        s => {
            return Err(format!(
                "unknown scene `{s}` (resting, settling, drop, wall, ceiling)"
            ));
        }
    })
}

/// The command line of `sph bench deep` (`get` reads an option's value).
pub fn cli(get: &dyn Fn(&str) -> Option<String>) -> Result<(), String> {
    let num = |k: &str, default: f32| -> Result<f32, String> {
        get(k).map_or(Ok(default), |v| {
            v.parse()
                .map_err(|_| format!("--{k}: `{v}` is not a number"))
        })
    };
    if let Some(f) = get("mirror") {
        let f: f32 = f
            .parse()
            .map_err(|_| format!("--mirror: `{f}` is not a number"))?;
        let _ = WALL_FACTOR.set(f);
    }
    let div_min = num("div-min", 1.0)? as u32;
    let _ = SOLVE_OPTIONS.set((div_min, get("warm-total").is_some()));
    let _ = DRIFT_CORRECTION.set(get("drift").is_some());
    if let Some(scene) = get("trace").or_else(|| get("run")) {
        let scene = parse_scene(&scene)?;
        let method = parse_method(&get("method").unwrap_or_else(|| "cg".into()))?;
        let r = num("radius", R_REF)?;
        let dt = num("dt", DT_REF * (r / R_REF).sqrt())?;
        let spec = scene.spec(r, dt, num("t-end", 1.0)?);
        let layers = num("layers", 1.0)? as u32;
        let res = run(
            &spec,
            method,
            scene.v_ref(r),
            layers,
            get("trace").is_some(),
        )?;
        println!("{} {} r={r} dt={dt}: {res:?}", scene.name(), method.name());
        return Ok(());
    }
    if let Some(tol) = get("hydro") {
        let tol: f32 = tol
            .parse()
            .map_err(|_| format!("--hydro: `{tol}` is not a tolerance in per cent"))?;
        let method = parse_method(&get("method").unwrap_or_else(|| "cg".into()))?;
        let Method::Dfsph(m) = method else {
            return Err("--hydro needs a DFSPH method".into());
        };
        let seeds = num("seeds", 1.0)? as u64;
        if seeds == 0 {
            return Err("--seeds: at least one start".into());
        }
        let (mut slope, mut bottom) = (Vec::new(), Vec::new());
        for k in 0..seeds {
            // the first start is on the lattice, the others jittered off it
            let seed = (k > 0).then_some(k);
            let res = hydrostatic_probe(m, tol, seed)?;
            println!(
                "hydrostatic tank {} at {tol}% start {k}: {res:?}",
                method.name()
            );
            slope.push(res.averaged_slope_ratio);
            bottom.push(res.averaged_bottom_ratio);
        }
        if seeds > 1 {
            let spread = |v: &[f64]| {
                let mean = v.iter().sum::<f64>() / v.len() as f64;
                let lo = v.iter().copied().fold(f64::MAX, f64::min);
                let hi = v.iter().copied().fold(f64::MIN, f64::max);
                format!("mean {mean:.4} (min {lo:.4}, max {hi:.4})")
            };
            println!(
                "over {seeds} starts, 100-step averages: gradient {}, bottom {}",
                spread(&slope),
                spread(&bottom)
            );
        }
        return Ok(());
    }
    if let Some(dir) = get("write-specs") {
        std::fs::create_dir_all(&dir).map_err(|e| format!("{dir}: {e}"))?;
        for (scene, r, dt) in spec_list() {
            let spec = scene.spec(r, dt, 1.0);
            let path = format!("{dir}/{}.json", spec.name);
            let text = serde_json::to_string_pretty(&spec_json(&spec)).expect("json");
            std::fs::write(&path, text).map_err(|e| format!("{path}: {e}"))?;
            println!("{path}");
        }
        return Ok(());
    }
    let repeats = num("repeats", 1.0)?.max(1.0) as usize;
    let methods = match get("methods") {
        None => BENCH_METHODS.to_vec(),
        Some(list) => list
            .split(',')
            .map(parse_method)
            .collect::<Result<Vec<_>, _>>()?,
    };
    let mut scenes = bench_scenes(get("quick").is_some());
    if let Some(only) = get("only") {
        scenes.retain(|s| s.label.contains(only.as_str()));
    }
    let report = compare(&scenes, &methods, repeats, true)?;
    let md = markdown(&report, repeats);
    print!("{md}");
    if let Some(path) = get("markdown") {
        std::fs::write(&path, &md).map_err(|e| format!("{path}: {e}"))?;
    }
    Ok(())
}

/// A scene of the comparison: spec, its reference speed and a label.
#[derive(Debug, Clone)]
pub struct BenchScene {
    /// Label of the table row group.
    pub label: String,
    /// The scene.
    pub spec: DamBreakSpec,
    /// Reference speed (m/s).
    pub v_ref: f32,
}

/// The methods compared: the three DFSPH solves.
pub const BENCH_METHODS: [Method; 3] = [
    Method::Dfsph(DfsphMethod::Jacobi),
    Method::Dfsph(DfsphMethod::ProjectedJacobi { omega: 0.5 }),
    Method::Dfsph(DfsphMethod::ConjugateGradient),
];

/// The comparison's scenes, fixed steps: the resting and the settling column at the app's
/// 2.5 ms, the Froude family of the settling column, the dropped column and the block thrown
/// at a wall at the CFL bound of their impact speed (Courant 0.4 → 1.25 ms at r = 2.5 mm),
/// and the peers' dam break (13,248 particles, r = 25 mm) with gravity turned into the far
/// wall at fixed 4 ms. `quick`: shorter runs, no family, no peers' block.
pub fn bench_scenes(quick: bool) -> Vec<BenchScene> {
    let t = if quick { 0.25 } else { 1.0 };
    let mut v = Vec::new();
    let mut add = |scene: Scene, r: f32, dt: f32, t_end: f32| {
        v.push(BenchScene {
            label: format!(
                "{}, r = {} mm, dt = {:.2} ms",
                scene.name(),
                r * 1000.0,
                dt * 1000.0
            ),
            spec: scene.spec(r, dt, t_end),
            v_ref: scene.v_ref(r),
        });
    };
    add(Scene::Resting, R_REF, DT_REF, t);
    add(Scene::Settling, R_REF, DT_REF, t);
    if !quick {
        for r in [0.005, 0.01, 0.025] {
            add(
                Scene::Settling,
                r,
                DT_REF * (r / R_REF).sqrt(),
                t * (r / R_REF).sqrt(),
            );
        }
    }
    add(Scene::Dropped, R_REF, DT_REF / 2.0, t.min(0.5));
    add(Scene::Slam { axis: 0 }, R_REF, DT_REF / 2.0, t.min(0.5));
    if !quick && let Ok(mut spec) = DamBreakSpec::from_json(crate::dambreak::BUNDLED_SPEC) {
        spec.name = "dambreak-13k thrown at the far wall".into();
        spec.gravity = [G, 0.0, 0.0];
        spec.dt = 0.004;
        spec.t_end = 1.0;
        v.push(BenchScene {
            label: "peers' dam break, gravity +x into the far wall, r = 25 mm, dt = 4 ms".into(),
            v_ref: (2.0 * G * 2.0).sqrt(),
            spec,
        });
    }
    v
}

/// One row of the comparison.
#[derive(Debug, Clone)]
pub struct BenchRow {
    /// Scene label.
    pub scene: String,
    /// Method name.
    pub method: String,
    /// Step (s).
    pub dt: f32,
    /// Particles.
    pub particles: usize,
    /// The measurements (ms/step: median over the repeats).
    pub result: RunResult,
}

/// Runs every scene with every method of `methods` (e.g. [`BENCH_METHODS`]), `repeats` interleaved rounds
/// (method A, B, C, A, B, C, …: the ratios see the same machine load); ms/step is the median
/// over the rounds, everything else comes from the first (the runs are deterministic).
pub fn compare(
    scenes: &[BenchScene],
    methods: &[Method],
    repeats: usize,
    progress: bool,
) -> Result<Vec<BenchRow>, String> {
    let mut rows = Vec::new();
    for sc in scenes {
        let mut runs: Vec<Vec<RunResult>> = vec![Vec::new(); methods.len()];
        for _ in 0..repeats {
            for (k, m) in methods.iter().enumerate() {
                let r = run(&sc.spec, *m, sc.v_ref, 1, false)?;
                if progress {
                    eprintln!(
                        "{} / {}: {:.1} it, {:.2} ms/step, {} lost",
                        sc.label,
                        m.name(),
                        r.iterations,
                        r.ms_per_step,
                        r.lost
                    );
                }
                runs[k].push(r);
            }
        }
        for (k, m) in methods.iter().enumerate() {
            let mut ms: Vec<f64> = runs[k].iter().map(|r| r.ms_per_step).collect();
            ms.sort_by(f64::total_cmp);
            let mut result = runs[k][0].clone();
            result.ms_per_step = ms[ms.len() / 2];
            rows.push(BenchRow {
                scene: sc.label.clone(),
                method: m.name(),
                dt: sc.spec.dt,
                particles: sc.spec.fluid_counts.iter().map(|&c| c as usize).product(),
                result,
            });
        }
    }
    Ok(rows)
}

/// The comparison as a Markdown table; ms ratios are to the old Jacobi scheme in the same
/// scene.
pub fn markdown(rows: &[BenchRow], repeats: usize) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Generated by `sph bench deep` ({repeats} interleaved round(s); {} threads, {}).\n",
        sph::rayon_threads(),
        crate::system::cpu_model().unwrap_or_else(|| "unknown CPU".into())
    );
    let _ = writeln!(
        s,
        "| scene | method | density it/step | late it/step | divergence it/step | ms/step | × old | wall s / sim s | mean compr. | max mean compr. | peak compr. | max speed | lost |"
    );
    let _ = writeln!(
        s,
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"
    );
    for row in rows {
        let r = &row.result;
        let old = rows
            .iter()
            .find(|x| x.scene == row.scene && x.method == Method::Dfsph(DfsphMethod::Jacobi).name())
            .map_or(f64::NAN, |x| x.result.ms_per_step);
        let _ = writeln!(
            s,
            "| {} | {} | {:.2} | {:.2} | {:.2} | {:.1} | {:.2} | {:.2} | {:.4} % | {:.3} % | {:.1} % | {:.2} m/s | {} |",
            row.scene,
            row.method,
            r.iterations,
            r.late_iterations,
            r.divergence_iterations,
            r.ms_per_step,
            r.ms_per_step / old,
            r.ms_per_step * 1e-3 / row.dt as f64,
            r.mean_compression_pct,
            r.max_mean_compression_pct,
            r.peak_compression_pct,
            r.max_speed,
            r.lost
        );
    }
    s
}

/// The scenes written by `--write-specs`: the resting column at the reference scale and the
/// Froude family.
pub fn spec_list() -> Vec<(Scene, f32, f32)> {
    let mut v = Vec::new();
    for scene in [Scene::Resting, Scene::Settling, Scene::Dropped] {
        for r in [0.0025, 0.005, 0.01, 0.025] {
            v.push((scene, r, DT_REF * (r / R_REF).sqrt()));
        }
    }
    v.push((Scene::Slam { axis: 0 }, 0.025, 0.004));
    v
}

/// What [`hydrostatic_probe`] measures on the settled tank.
#[derive(Debug, Clone, Copy, Default)]
pub struct HydroResult {
    /// Fitted pressure gradient over −ρ0 g (layers between the bottom layer and the surface),
    /// read at the last step as `tests/tests/hydrostatic.rs` does.
    pub slope_ratio: f64,
    /// Fitted pressure at the bottom layer over ρ0 g h.
    pub bottom_ratio: f64,
    /// Mean pressure of the bottom layer itself over ρ0 g h.
    pub raw_bottom_ratio: f64,
    /// [`Self::slope_ratio`] averaged over the last 100 steps.
    pub averaged_slope_ratio: f64,
    /// [`Self::bottom_ratio`] averaged over the last 100 steps.
    pub averaged_bottom_ratio: f64,
    /// Mean density error over the last 100 steps (fraction).
    pub mean_error: f64,
    /// Density iterations per step over the last 100 steps.
    pub iterations: f64,
    /// Divergence iterations per step over the last 100 steps.
    pub divergence_iterations: f64,
    /// Largest speed at the end (m/s).
    pub max_speed: f32,
    /// Largest speed of each of the last 100 steps, averaged (m/s).
    pub window_max_speed: f64,
    /// Particles lost.
    pub lost: usize,
}

/// The tank of `tests/tests/hydrostatic.rs` (10 × 15 × 10 particles, r = 2 cm, two spacings
/// from the walls of a tank 13 × 30 × 13 spacings, 1200 steps of 2 ms) solved by `method` at
/// `tolerance_pct` (0.1 % divergence), started on the lattice (`seed` `None`) or jittered off
/// it ([`sph_test_support::hydrostatic::jittered_tank`]): the pressure profile against
/// hydrostatics.
pub fn hydrostatic_probe(
    method: DfsphMethod,
    tolerance_pct: f32,
    seed: Option<u64>,
) -> Result<HydroResult, String> {
    let mut needs_dfsph = false;
    let settled = sph_test_support::hydrostatic::settled_profile(tolerance_pct, seed, 100, |w| {
        match w.dfsph_mut() {
            Some(d) => {
                d.method = method;
                apply_options(d);
            }
            None => needs_dfsph = true,
        }
    });
    if needs_dfsph {
        return Err("the hydrostatic probe needs DFSPH".into());
    }
    let last = settled.last.ok_or("the hydrostatic probe read no step")?;
    Ok(HydroResult {
        slope_ratio: last.slope_ratio,
        bottom_ratio: last.bottom_ratio,
        raw_bottom_ratio: last.raw_bottom_ratio,
        averaged_slope_ratio: settled.slope_ratio,
        averaged_bottom_ratio: settled.bottom_ratio,
        mean_error: settled.mean_error,
        iterations: settled.iterations,
        divergence_iterations: settled.divergence_iterations,
        max_speed: settled.max_speed,
        window_max_speed: settled.window_max_speed,
        lost: settled.lost,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The settled tank's pressure, averaged over 100 steps, is hydrostatic (gradient ρ0 g and
    /// bottom pressure ρ0 g h within 10 %) for the Jacobi and the conjugate gradient solve at
    /// a game's tolerance, although one step's read-out of either is off by up to a half
    /// (measured: Jacobi 0.85 / 0.78, CG 0.51 / 0.48; `docs/deep_water.md`).
    #[test]
    fn time_averaged_pressure_is_hydrostatic_for_jacobi_and_cg() {
        let jacobi = hydrostatic_probe(DfsphMethod::Jacobi, 0.05, None).unwrap();
        let cg = hydrostatic_probe(DfsphMethod::ConjugateGradient, 0.05, None).unwrap();
        for (name, r) in [("jacobi", jacobi), ("cg", cg)] {
            assert_eq!(r.lost, 0, "{name}: lost particles");
            assert!(
                (r.averaged_slope_ratio - 1.0).abs() < 0.1,
                "{name}: averaged gradient {:.3} of ρ0 g",
                r.averaged_slope_ratio
            );
            assert!(
                (r.averaged_bottom_ratio - 1.0).abs() < 0.1,
                "{name}: averaged bottom pressure {:.3} of ρ0 g h",
                r.averaged_bottom_ratio
            );
        }
    }
}
