//! The deep-water family of the stability suite (issue 14): columns 20 particles deep at rest,
//! settling from the peers' 4r fill, dropped one column height, and blocks thrown across 40
//! spacings into a side wall and into the ceiling, at particle radii from 2.5 mm to 25 mm, for every solver.
//!
//! The scenes are those of [`crate::deep_bench`] (single-layer walls, fluid at the walls' rest
//! gap but in the settling column). They are Froude-scaled: the step bound, the duration and
//! ν scale so that a scene at radius r is the same dimensionless scene at every r (time with
//! √r, ν with r^1.5). Steps follow the CFL condition with Courant number [`COURANT`] (the
//! engine's default), at most [`crate::deep_bench::DT_REF`] √(r / 2.5 mm), the Froude-scaled
//! step of the app's cup.
//!
//! Every run checks: no particle lost (removed by the domain, non-finite, or ever found outside
//! the tank, counted once by stable id), the largest mean compression of any step within the
//! solver's bound (the suite's: 1 % for DFSPH, 3 % for the compressible solvers with
//! c = 10 v_ref), the largest particle speed within [`SPEED_FACTOR`] v_ref. Across the scales,
//! [`scale_invariance`] checks that the same dimensionless scene gives the same dimensionless
//! result: the final centre of mass (in spacings 2r from the tank corner) within
//! [`CENTRE_BAND`] spacings, and the largest speed over v_ref within [`SPEED_RATIO_BAND`].

use crate::deep_bench::{DT_REF, Method, R_REF, Scene, build_with, settings};
use sph::prelude::*;
use sph::solver::DfsphMethod;
use std::fmt::Write as _;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::time::Instant;

/// Courant number of the runs' CFL steps (the engine's default).
pub const COURANT: f32 = 0.4;

/// Bound on the largest mean compression of any step for DFSPH (per cent).
pub const DFSPH_BOUND_PCT: f32 = 1.0;

/// Bound on the largest mean compression of any step for WCSPH and Müller 2003 (per cent).
pub const COMPRESSIBLE_BOUND_PCT: f32 = 3.0;

/// Bound on the largest mean compression of any step for DFSPH in the impacts (dropped and
/// thrown water, per cent): the step in which 20 layers hit the wall at v_ref.
pub const DFSPH_IMPACT_BOUND_PCT: f32 = 10.0;

/// Bound on the largest mean compression in the impacts for the compressible solvers (per
/// cent): 1.5 times the water-hammer compression v_ref / c = 10 % of an impact at v_ref.
pub const COMPRESSIBLE_IMPACT_BOUND_PCT: f32 = 15.0;

/// Speed bound as a multiple of the scene's reference speed.
pub const SPEED_FACTOR: f32 = 2.0;

/// The separation guard's speed at the reference scale (m/s, the engine's default); the runs
/// scale it by √(r / 2.5 mm) with the rest of the scene.
pub const SEPARATION_SPEED_REF: f32 = 10.0;

/// Scale invariance: largest spread of the final centre of mass across scales (spacings 2r).
pub const CENTRE_BAND: f32 = 0.5;

/// Scale invariance: largest spread of max speed / v_ref across scales.
pub const SPEED_RATIO_BAND: f32 = 0.25;

/// Simulated time at the reference scale (s); √(r / R_REF) times this at radius r.
pub const T_REF: f32 = 0.5;

/// The particle radii of the family (m).
pub const RADII: [f32; 3] = [0.0025, 0.0075, 0.025];

/// The scenes of the family.
pub const SCENES: [Scene; 5] = [
    Scene::Resting,
    Scene::Settling,
    Scene::Dropped,
    Scene::Slam { axis: 0 },
    Scene::Slam { axis: 1 },
];

/// A solver of the family.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DeepSolver {
    /// Müller 2003, k = c², negative pressures clamped.
    Muller2003,
    /// WCSPH, B = ρ0 c² / 7.
    Wcsph,
    /// DFSPH with the conjugate gradient solve, 0.05 % / 0.1 %.
    Dfsph,
    /// DFSPH with the default (Jacobi) solve, 0.05 % / 0.1 %.
    DfsphJacobi,
}

impl DeepSolver {
    /// Every solver and DFSPH method of the full family.
    pub const ALL: [DeepSolver; 4] = [
        DeepSolver::Muller2003,
        DeepSolver::Wcsph,
        DeepSolver::Dfsph,
        DeepSolver::DfsphJacobi,
    ];

    /// Name.
    pub fn name(self) -> &'static str {
        match self {
            DeepSolver::Muller2003 => "Muller2003",
            DeepSolver::Wcsph => "WCSPH",
            DeepSolver::Dfsph => "DFSPH",
            DeepSolver::DfsphJacobi => "DFSPH-Jacobi",
        }
    }

    fn method(self) -> Method {
        match self {
            DeepSolver::Muller2003 => Method::Muller2003,
            DeepSolver::Wcsph => Method::Wcsph,
            DeepSolver::Dfsph => Method::Dfsph(DfsphMethod::ConjugateGradient),
            DeepSolver::DfsphJacobi => Method::Dfsph(DfsphMethod::Jacobi),
        }
    }

    /// Bound on the largest mean compression (per cent) in `scene`: the suite's bounds for
    /// water at rest or settling, [`DFSPH_IMPACT_BOUND_PCT`] / [`COMPRESSIBLE_IMPACT_BOUND_PCT`]
    /// for the impacts.
    pub fn density_bound_pct(self, scene: Scene) -> f32 {
        let impact = matches!(scene, Scene::Dropped | Scene::Slam { .. });
        match (self, impact) {
            (DeepSolver::Dfsph | DeepSolver::DfsphJacobi, false) => DFSPH_BOUND_PCT,
            (DeepSolver::Dfsph | DeepSolver::DfsphJacobi, true) => DFSPH_IMPACT_BOUND_PCT,
            (_, false) => COMPRESSIBLE_BOUND_PCT,
            (_, true) => COMPRESSIBLE_IMPACT_BOUND_PCT,
        }
    }
}

/// One run of the family.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeepCase {
    /// The scene.
    pub scene: Scene,
    /// Particle radius (m).
    pub radius: f32,
    /// Particles per axis (20 in the suite).
    pub n: u32,
    /// The solver.
    pub solver: DeepSolver,
}

/// What a run measured.
#[derive(Debug, Clone, PartialEq)]
pub struct DeepResult {
    /// The run.
    pub case: DeepCase,
    /// Every check held.
    pub passed: bool,
    /// Particles lost.
    pub lost: usize,
    /// Largest mean compression of any step (per cent).
    pub max_mean_compression_pct: f32,
    /// Largest single-particle compression of any step (per cent).
    pub peak_compression_pct: f32,
    /// Largest particle speed (m/s).
    pub max_speed: f32,
    /// Reference speed (m/s).
    pub v_ref: f32,
    /// Final centre of mass, spacings 2r from the tank's lower corner.
    pub centre: Vec3,
    /// Steps taken.
    pub steps: u64,
    /// Simulated time, Froude-scaled to the reference radius: t √(2.5 mm / r) (s). The same at
    /// every radius of a scene.
    pub scaled_time_s: f64,
    /// Mean DFSPH density iterations per step (0 for the others).
    pub iterations: f64,
    /// Wall time (s).
    pub wall_s: f64,
    /// What failed.
    pub failures: Vec<String>,
}

impl DeepCase {
    /// Runs the case on a one-thread pool; a panic is a failed result.
    pub fn run(&self) -> DeepResult {
        let t0 = Instant::now();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .expect("a thread pool");
        let out = pool.install(|| catch_unwind(AssertUnwindSafe(|| self.run_here())));
        let mut r = match out {
            Ok(Ok(r)) => r,
            Ok(Err(e)) => self.failed(format!("set-up: {e}")),
            Err(_) => self.failed("panicked".into()),
        };
        r.wall_s = t0.elapsed().as_secs_f64();
        r
    }

    fn failed(&self, why: String) -> DeepResult {
        DeepResult {
            case: *self,
            passed: false,
            lost: 0,
            max_mean_compression_pct: f32::NAN,
            peak_compression_pct: f32::NAN,
            max_speed: f32::NAN,
            v_ref: self.scene.v_ref_sized(self.radius, self.n),
            centre: Vec3::NAN,
            steps: 0,
            iterations: 0.0,
            scaled_time_s: 0.0,
            wall_s: 0.0,
            failures: vec![why],
        }
    }

    fn run_here(&self) -> Result<DeepResult, String> {
        let (r, n) = (self.radius, self.n);
        let scale = (r / R_REF).sqrt();
        let dt_max = DT_REF * scale;
        let v_ref = self.scene.v_ref_sized(r, n);
        let spec = self.scene.spec_sized(r, dt_max, T_REF * scale, n);
        let method = self.solver.method();
        let mut s = settings(&spec, method, v_ref)?;
        let c = 10.0 * v_ref;
        s.solver = match self.solver {
            DeepSolver::Muller2003 => SolverSettings::Muller2003 {
                gas_constant: c * c,
                negative_pressure: false,
            },
            DeepSolver::Wcsph => SolverSettings::Wcsph {
                stiffness: spec.density0 * c * c / 7.0,
                exponent: 7.0,
            },
            DeepSolver::Dfsph | DeepSolver::DfsphJacobi => s.solver,
        };
        s.time_step = TimeStepMode::Cfl {
            cfl: COURANT,
            dt_min: 1.0e-6,
            dt_max,
        };
        let mut world = build_with(&spec, s, method, 1)?;
        // the separation guard's default speed belongs to the reference scale: Froude-scaled
        world.guards.max_separation_speed = SEPARATION_SPEED_REF * scale;
        let n0 = world.len();
        let lo = Vec3::from(spec.tank_min);
        let hi = Vec3::from(spec.tank_max);
        let d = s.spacing();
        let mut out = vec![false; n0];
        let (mut lost, mut avg, mut peak, mut vmax) = (0usize, 0.0f32, 0.0f32, 0.0f32);
        let mut iterations = 0u64;
        let frame = 4.0 * dt_max;
        // a whole number of frames, the same at every radius: comparing the clock with t_end
        // ran one frame more at the radii whose f32 frames summed to just under it, which
        // broke the scale check of the scenes still in motion at the end
        let frames = (spec.t_end / frame).round() as u32;
        for _ in 0..frames {
            let f = world.advance(frame);
            lost += f.removed + f.non_finite;
            avg = avg.max(f.density_error_avg_peak);
            peak = peak.max(f.density_error_max_peak);
            vmax = vmax.max(f.max_speed);
            iterations += f.pressure_iterations as u64;
            for (p, &id) in world.positions().iter().zip(&world.particles.id) {
                let id = id as usize;
                if (p.cmplt(lo).any() || p.cmpgt(hi).any()) && id < out.len() && !out[id] {
                    out[id] = true;
                    lost += 1;
                }
            }
        }
        lost = lost.max(n0 - world.len());
        let centre =
            world.positions().iter().fold(Vec3::ZERO, |a, p| a + *p) / world.len().max(1) as f32;
        let mut failures = Vec::new();
        let (avg_pct, peak_pct) = (100.0 * avg, 100.0 * peak);
        if lost > 0 {
            failures.push(format!("{lost} particles lost"));
        }
        if avg_pct.is_nan() || avg_pct > self.solver.density_bound_pct(self.scene) {
            failures.push(format!(
                "mean compression {avg_pct:.3} % > {} %",
                self.solver.density_bound_pct(self.scene)
            ));
        }
        if vmax.is_nan() || vmax > SPEED_FACTOR * v_ref {
            failures.push(format!(
                "max speed {vmax:.2} m/s > {:.2} m/s",
                SPEED_FACTOR * v_ref
            ));
        }
        let steps = world.step_count();
        Ok(DeepResult {
            case: *self,
            passed: failures.is_empty(),
            lost,
            max_mean_compression_pct: avg_pct,
            peak_compression_pct: peak_pct,
            max_speed: vmax,
            v_ref,
            centre: (centre - lo) / d,
            steps,
            scaled_time_s: world.time() / scale as f64,
            iterations: if matches!(self.solver, DeepSolver::Dfsph | DeepSolver::DfsphJacobi) {
                iterations as f64 / steps.max(1) as f64
            } else {
                0.0
            },
            wall_s: 0.0,
            failures,
        })
    }
}

/// The family: every scene × radius × solver, `n` particles per axis.
pub fn cases(n: u32, radii: &[f32], scenes: &[Scene], solvers: &[DeepSolver]) -> Vec<DeepCase> {
    let mut v = Vec::new();
    for &scene in scenes {
        for &solver in solvers {
            for &radius in radii {
                v.push(DeepCase {
                    scene,
                    radius,
                    n,
                    solver,
                });
            }
        }
    }
    v
}

/// Runs `cases`, `jobs` at a time (each on one thread); results in the order of `cases`.
pub fn run_all(
    cases: &[DeepCase],
    jobs: usize,
    progress: impl Fn(&DeepResult) + Sync,
) -> Vec<DeepResult> {
    let next = std::sync::atomic::AtomicUsize::new(0);
    let results = std::sync::Mutex::new(vec![None; cases.len()]);
    std::thread::scope(|scope| {
        for _ in 0..jobs.max(1) {
            scope.spawn(|| {
                loop {
                    let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    let Some(c) = cases.get(k) else { break };
                    let r = c.run();
                    progress(&r);
                    results.lock().expect("results")[k] = Some(r);
                }
            });
        }
    });
    results
        .into_inner()
        .expect("results")
        .into_iter()
        .flatten()
        .collect()
}

/// Scale invariance of the results: for each scene and solver run at several radii, the
/// spread (largest − smallest) of the final centre of mass in spacings (largest component)
/// and of max speed / v_ref. Returns (scene, solver, centre spread, speed-ratio spread, ok).
pub fn scale_invariance(results: &[DeepResult]) -> Vec<(Scene, DeepSolver, f32, f32, bool)> {
    let mut out: Vec<(Scene, DeepSolver, f32, f32, bool)> = Vec::new();
    for r in results {
        let key = (r.case.scene, r.case.solver);
        if out.iter().any(|(s, v, ..)| (*s, *v) == key) {
            continue;
        }
        let group: Vec<&DeepResult> = results
            .iter()
            .filter(|x| (x.case.scene, x.case.solver) == key)
            .collect();
        if group.len() < 2 {
            continue;
        }
        let spread = |f: &dyn Fn(&DeepResult) -> f32| {
            let v: Vec<f32> = group.iter().map(|x| f(x)).collect();
            v.iter().cloned().fold(f32::MIN, f32::max) - v.iter().cloned().fold(f32::MAX, f32::min)
        };
        let centre = (0..3)
            .map(|k| spread(&|x: &DeepResult| x.centre[k]))
            .fold(0.0, f32::max);
        let speed = spread(&|x: &DeepResult| x.max_speed / x.v_ref);
        let ok = centre <= CENTRE_BAND && speed <= SPEED_RATIO_BAND;
        out.push((key.0, key.1, centre, speed, ok));
    }
    out
}

/// The results as Markdown: one row per run, then the scale-invariance table.
pub fn markdown(results: &[DeepResult], machine: &str) -> String {
    let mut s = String::new();
    let passed = results.iter().filter(|r| r.passed).count();
    let _ = writeln!(
        s,
        "Deep-water family (`sph stability --deep`), {machine}: {passed} of {} runs pass. CFL \
         steps, Courant {COURANT}, at most {DT_REF} s √(r / 2.5 mm); single-layer walls; bounds: \
         no particle lost, mean compression ≤ {DFSPH_BOUND_PCT} % (DFSPH) / \
         {COMPRESSIBLE_BOUND_PCT} % (c = 10 v_ref) at rest and settling, ≤ \
         {DFSPH_IMPACT_BOUND_PCT} % / {COMPRESSIBLE_IMPACT_BOUND_PCT} % in the impacts, speed ≤ \
         {SPEED_FACTOR} v_ref; separation guard {SEPARATION_SPEED_REF} m/s √(r / 2.5 mm).\n",
        results.len()
    );
    let _ = writeln!(
        s,
        "| scene | r (mm) | solver | result | lost | max mean compr. | peak compr. | max speed / v_ref | centre (2r) | steps | DFSPH it/step | wall |"
    );
    let _ = writeln!(
        s,
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"
    );
    for r in results {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {:.3} % | {:.1} % | {:.2} | {:.2}, {:.2}, {:.2} | {} | {:.1} | {:.0} s |",
            r.case.scene.name(),
            r.case.radius * 1000.0,
            r.case.solver.name(),
            if r.passed {
                "pass".to_string()
            } else {
                format!("**FAIL**: {}", r.failures.join("; "))
            },
            r.lost,
            r.max_mean_compression_pct,
            r.peak_compression_pct,
            r.max_speed / r.v_ref,
            r.centre.x,
            r.centre.y,
            r.centre.z,
            r.steps,
            r.iterations,
            r.wall_s
        );
    }
    let _ = writeln!(
        s,
        "\nScale invariance (spread across radii; bands: centre ≤ {CENTRE_BAND} spacings, max speed / v_ref ≤ {SPEED_RATIO_BAND}):\n"
    );
    let _ = writeln!(
        s,
        "| scene | solver | centre spread (2r) | speed-ratio spread | result |"
    );
    let _ = writeln!(s, "| --- | --- | --- | --- | --- |");
    for (scene, solver, c, v, ok) in scale_invariance(results) {
        let _ = writeln!(
            s,
            "| {} | {} | {c:.2} | {v:.2} | {} |",
            scene.name(),
            solver.name(),
            if ok { "pass" } else { "**FAIL**" }
        );
    }
    s
}

/// The small version of the family (the integration test's): 10 particles per axis, the
/// smallest and largest radius, every scene and solver.
pub fn quick_cases() -> Vec<DeepCase> {
    cases(10, &[RADII[0], RADII[2]], &SCENES, &DeepSolver::ALL)
}

/// `sph stability --deep [--quick] [--markdown PATH]`: runs the family, prints one line per
/// run and the scale-invariance table; fails if a run or a scale check failed.
pub fn cli(get: &dyn Fn(&str) -> Option<String>) -> Result<(), String> {
    let list = if get("quick").is_some() {
        quick_cases()
    } else {
        cases(20, &RADII, &SCENES, &DeepSolver::ALL)
    };
    let jobs = std::thread::available_parallelism().map_or(1, |n| n.get());
    let results = run_all(&list, jobs, |r| {
        println!(
            "{:<26} r={:<5} {:<10} {:<4} lost {:>4} mean {:>7.3}% peak {:>6.1}% v/v_ref {:.2} it {:.1} {:.0}s {}",
            r.case.scene.name(),
            r.case.radius * 1000.0,
            r.case.solver.name(),
            if r.passed { "pass" } else { "FAIL" },
            r.lost,
            r.max_mean_compression_pct,
            r.peak_compression_pct,
            r.max_speed / r.v_ref,
            r.iterations,
            r.wall_s,
            r.failures.join("; ")
        );
    });
    let machine = format!(
        "{jobs} cores ({}), one thread per run",
        crate::system::cpu_model().unwrap_or_else(|| "unknown CPU".into())
    );
    let md = markdown(&results, &machine);
    println!("{md}");
    if let Some(path) = get("markdown") {
        std::fs::write(&path, &md).map_err(|e| format!("{path}: {e}"))?;
    }
    let failed = results.iter().filter(|r| !r.passed).count();
    let scale_failed = scale_invariance(&results).iter().filter(|x| !x.4).count();
    if failed + scale_failed > 0 {
        return Err(format!(
            "{failed} deep-water runs and {scale_failed} scale checks failed"
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every radius runs the same Froude-scaled time (the scale check compares the end states).
    #[test]
    fn every_radius_simulates_the_same_scaled_time() {
        let scene = Scene::Resting;
        for &solver in &[DeepSolver::Dfsph, DeepSolver::Wcsph] {
            let times: Vec<f64> = cases(3, &RADII, &[scene], &[solver])
                .iter()
                .map(|c| {
                    let r = c.run();
                    assert!(
                        r.failures.iter().all(|f| !f.contains("set-up")),
                        "{:?}",
                        r.failures
                    );
                    r.scaled_time_s
                })
                .collect();
            for t in &times {
                assert!(
                    (t - T_REF as f64).abs() < 1e-3 * T_REF as f64,
                    "{}: scaled times {times:?}, not {T_REF} s",
                    solver.name()
                );
            }
        }
    }
}
