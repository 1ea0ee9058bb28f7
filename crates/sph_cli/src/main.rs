//! `sph`: the headless runner of bevy_sph's core.
//!
//! ```text
//! sph run SCENE.ron|SCENE.json [--time SECONDS] [--progress N] [--backend cpu|gpu|auto]
//! sph dambreak [SPEC.json] [--method DFSPH|WCSPH|MULLER2003] [--dt S] [--t-end S] [--backend cpu|gpu|auto]
//! sph stability [--markdown PATH] [--case NAME]
//! sph bench accuracy [--out DIR] [--quick] [--repeats N] [--only TEXT] [--no-progress]
//! sph bench effects [--markdown PATH] [--repeats N] [--steps N] [--radius R] [--no-progress]
//! sph bench boundary [--markdown PATH] [--repeats N] [--steps N] [--no-progress]
//! sph bench boundary --rest [SECONDS] [--method M] [--mirror F] [--drift]
//! sph bench boundary --game-water [N,N...] [--warmup S] [--seconds S] [--repeats N] [--method M] [--mirror F] [--drift]
//! sph bench gpu [--markdown PATH] [--steps N] [--budget SECONDS] [--no-cpu]
//! sph            (no arguments: the bundled dam break, DFSPH)
//! ```
//! `stability` runs the hard cases of [`sph_cli::stability`] for every solver, prints a table
//! and, with `--markdown`, writes it as a Markdown page (`docs/stability.md`); it fails if a
//! case failed.
//! `bench accuracy` sweeps solvers, time steps and resolutions on a dam break and a resting
//! tank ([`sph_cli::accuracy`]) and writes `accuracy.md`, `accuracy.csv` and two PNG plots
//! into `--out` (default `docs`) and the
//! presets into `--presets` (default `crates/sph/data/accuracy_presets.json`, which the core
//! ships).
//! `bench effects` times a dam break with each opt-in effect on and off
//! ([`sph_cli::effects_bench`]), prints a Markdown table and, with `--markdown`, writes it
//! (`docs/effects.md`).
//! `bench boundary` times a teapot-like scene (a large table, a cup, 8000 particles) with
//! boundary culling off and on ([`sph_cli::boundary_bench`]) and prints a Markdown table;
//! with `--rest` it instead lets the scene's water rest for SECONDS (default 4) and tabulates
//! how still it gets; with `--game-water` it times the scene as the app runs it (game water,
//! CFL stepping, a stream poured into the cup) at the given particle counts
//! ([`sph_cli::boundary_bench::game_water`]); `--method` picks the DFSPH solve of either
//! (`jacobi`, the app's, `cg` or `pjacobi[-OMEGA]`, see `docs/deep_water.md`).
//! `run` prints progress on stderr and one JSON line of statistics on stdout. `dambreak` reads
//! the peer benchmark's engine-neutral spec (`scene.json`; a copy is bundled) and prints one
//! JSON line with the peers' keys. The environment variables `METHOD`, `DT` and `T_END` are
//! honoured as the peers' drivers do (and `BACKEND` as `--backend`).
//! `--backend cpu|gpu|auto` chooses the executor ([`sph_cli::executor`]; for `run` the default
//! is the scene's `settings.backend`, for `dambreak` `auto`): `auto` takes the GPU only on a
//! hardware adapter with every part of the scene implemented there, `gpu` fails with the
//! reason when it cannot run; both JSON lines name `backend`, `adapter` and `backend_reason`.

mod gpu_bench;

use serde_json::json;
use sph_cli::dambreak::{BUNDLED_SPEC, DamBreakSpec, RunOptions, run};
use sph_cli::executor::{Executor, parse_backend};
use sph_cli::scene_file::load_scene;
use sph_cli::{stability, system};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

const USAGE: &str = "usage:
  sph run SCENE.ron|SCENE.json [--time SECONDS] [--progress N] [--backend cpu|gpu|auto]
  sph dambreak [SPEC.json] [--method DFSPH|WCSPH|MULLER2003] [--dt S] [--t-end S] [--progress N] [--backend cpu|gpu|auto]
  sph stability [--markdown PATH] [--case NAME]
  sph stability --deep [--quick] [--markdown PATH]
  sph bench accuracy [--out DIR] [--presets PATH] [--quick] [--repeats N] [--only TEXT] [--no-progress]
  sph bench effects [--markdown PATH] [--repeats N] [--steps N] [--radius R] [--no-progress]
  sph bench boundary [--markdown PATH] [--repeats N] [--steps N] [--no-progress]
  sph bench boundary --rest [SECONDS] [--method M]
  sph bench boundary --game-water [N,N...] [--warmup S] [--seconds S] [--repeats N] [--no-progress] [--method M]
      (M: the DFSPH solve, jacobi (default), cg or pjacobi[-OMEGA]; --mirror F: cg's boundary factor;
       --drift: cg's density solve split into pressure and drift, both options also on the --rest line)
  sph bench deep [--markdown PATH] [--quick] [--repeats N] [--methods jacobi,pjacobi-0.5,cg] [--only TEXT]
  sph bench deep --write-specs DIR | --trace|--run SCENE [--method M] [--radius R] [--dt S] [--t-end S] [--layers N]
  sph bench deep --hydro TOL_PCT [--method jacobi|pjacobi-OMEGA|cg] [--seeds K]   (the hydrostatic tank: one-step and 100-step read-out; K starts, the first on the lattice, the others jittered)
  sph bench deep ... --mirror F   (boundary factor of the cg / pjacobi solves: 1 single wall term, 2 mirrored)
  sph bench deep ... --div-min N --warm-total   (fewest divergence iterations; cg / pjacobi density solve warm-started from both solves' kappa)
  sph bench deep ... --drift                    (cg: density solve split into pressure and a drift correction that moves positions only)
  sph bench gpu [--markdown PATH] [--steps N] [--budget SECONDS] [--no-cpu]
  sph          (the bundled dam break with DFSPH)";

/// Command-line arguments after the subcommand: positional values and `--key value` pairs
/// (a `--flag` followed by nothing or by another option has the value `true`).
struct Args {
    positional: Vec<String>,
    options: Vec<(String, String)>,
}

impl Args {
    fn parse(raw: &[String]) -> Result<Self, String> {
        let (mut positional, mut options) = (Vec::new(), Vec::new());
        let mut it = raw.iter();
        while let Some(a) = it.next() {
            if let Some(key) = a.strip_prefix("--") {
                let value = match it.as_slice().first() {
                    Some(v) if !v.starts_with("--") => it.next().cloned().unwrap_or_default(),
                    _ => "true".to_string(),
                };
                options.push((key.to_string(), value));
            } else {
                positional.push(a.clone());
            }
        }
        Ok(Self {
            positional,
            options,
        })
    }

    fn get(&self, key: &str) -> Option<&str> {
        self.options
            .iter()
            .rev()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }

    fn number<T: std::str::FromStr>(
        &self,
        key: &str,
        env: Option<&str>,
    ) -> Result<Option<T>, String> {
        let text = self.get(key).map(str::to_string).or_else(|| {
            env.and_then(|e| std::env::var(e).ok())
                .filter(|s| !s.is_empty())
        });
        match text {
            None => Ok(None),
            Some(t) => t
                .parse()
                .map(Some)
                .map_err(|_| format!("--{key}: `{t}` is not a valid number")),
        }
    }

    fn check_known(&self, known: &[&str]) -> Result<(), String> {
        for (k, _) in &self.options {
            if !known.contains(&k.as_str()) {
                return Err(format!("unknown option --{k}"));
            }
        }
        Ok(())
    }
}

/// The `--method` of the cup benches: a DFSPH solve (`jacobi`, the default, `cg`,
/// `pjacobi[-OMEGA]`); the other solvers are refused by name.
fn cup_method(args: &Args) -> Result<sph::solver::DfsphMethod, String> {
    let mirror = args.number::<f32>("mirror", None)?;
    let _ = sph_cli::boundary_bench::CUP_SOLVE.set((mirror, args.get("drift").is_some()));
    let Some(name) = args.get("method") else {
        return Ok(sph::solver::DfsphMethod::Jacobi);
    };
    const DFSPH: &str = "the cup benches run DFSPH (jacobi, cg, pjacobi[-OMEGA])";
    match sph_cli::deep_bench::parse_method(name) {
        Ok(sph_cli::deep_bench::Method::Dfsph(m)) => Ok(m),
        Ok(other) => Err(format!("--method: `{name}` is {}, {DFSPH}", other.name())),
        Err(e) => Err(format!("--method: {e}; {DFSPH}")),
    }
}

fn cmd_dambreak(args: &Args) -> Result<(), String> {
    args.check_known(&["method", "dt", "t-end", "progress", "backend"])?;
    let text = match args.positional.first() {
        Some(p) => std::fs::read_to_string(p).map_err(|e| format!("{p}: {e}"))?,
        None => BUNDLED_SPEC.to_string(),
    };
    let spec = DamBreakSpec::from_json(&text)?;
    let method = args
        .get("method")
        .map(str::to_string)
        .or_else(|| std::env::var("METHOD").ok().filter(|s| !s.is_empty()))
        .unwrap_or_else(|| "DFSPH".into());
    let opts = RunOptions {
        method,
        dt: args.number("dt", Some("DT"))?,
        t_end: args.number("t-end", Some("T_END"))?,
        progress_every: args.number("progress", None)?.unwrap_or(100),
        backend: parse_backend(
            args.get("backend")
                .map(str::to_string)
                .or_else(|| std::env::var("BACKEND").ok().filter(|s| !s.is_empty()))
                .as_deref(),
        )?,
    };
    let result = run(&spec, &opts)?;
    println!("{result}");
    Ok(())
}

fn cmd_run(args: &Args) -> Result<(), String> {
    args.check_known(&["time", "progress", "backend"])?;
    let path = PathBuf::from(args.positional.first().ok_or("run: which scene file?")?);
    let scene = load_scene(&path)?;
    let built = scene
        .build()
        .map_err(|e| format!("{}: {e}", path.display()))?;
    // the option, else the scene's `settings.backend`
    let backend = match args.get("backend") {
        Some(v) => parse_backend(Some(v))?,
        None => scene.settings.backend,
    };
    let (mut world, choice) = Executor::new(backend, built)?;
    eprintln!("backend: {choice}");
    let duration: f32 = args.number("time", None)?.unwrap_or(scene.duration);
    let progress: usize = args.number("progress", None)?.unwrap_or(10);
    let frame = 1.0 / 60.0;
    let frames = (duration / frame).ceil() as usize;
    let t0 = Instant::now();
    let (mut substeps, mut max_err, mut clamped, mut splits, mut non_finite) =
        (0u64, 0f32, 0u64, 0u64, 0usize);
    let mut times = sph::stats::PhaseTimes::default();
    for f in 0..frames {
        let fs = world.advance(frame)?;
        substeps += fs.substeps as u64;
        clamped += fs.cfl_clamped as u64;
        splits += fs.fixed_step_splits as u64;
        max_err = max_err.max(fs.last.density_error_max);
        non_finite += fs.non_finite;
        times.accumulate(&fs.times);
        if progress > 0 && (f + 1) % (progress * 6) == 0 {
            eprintln!(
                "t={:.2}s particles {} substeps {} density err avg {:.3}% max {:.2}% vmax {:.2} m/s",
                world.time(),
                world.len(),
                fs.substeps,
                fs.last.density_error_avg * 100.0,
                fs.last.density_error_max * 100.0,
                fs.last.max_speed
            );
        }
    }
    let wall = t0.elapsed().as_secs_f64();
    let last = world.last_stats();
    println!(
        "{}",
        json!({
            "scene": scene.name,
            "backend": choice.backend.name(),
            "adapter": choice.adapter,
            "backend_reason": choice.reason,
            "solver": world.world().settings().solver.name(),
            "sim_time_s": world.time(),
            "wall_s": wall,
            "wall_s_per_sim_s": wall / world.time().max(1e-9),
            "steps": world.step_count(),
            "substeps_per_frame": substeps as f64 / frames.max(1) as f64,
            "ms_per_step": times.total_ms() / world.step_count().max(1) as f64,
            "fluid_particles": world.len(),
            "boundary_particles": world.world().boundaries.particle_count(),
            "density_err_avg_pct": last.density_error_avg * 100.0,
            "density_err_max_pct_frames": max_err * 100.0,
            "max_speed": last.max_speed,
            "kinetic_energy": last.kinetic_energy,
            "cfl_clamped_steps": clamped,
            "fixed_step_splits": splits,
            "non_finite_quarantined": non_finite,
            "threads": sph::rayon_threads(),
            "effects": world.world().effects().iter().map(|e| e.kind().name()).collect::<Vec<_>>(),
            "effect_ms_per_step": sph::effects::EffectKind::ALL
                .iter()
                .filter(|k| times.effect(**k) > 0.0)
                .map(|k| (k.name().to_string(), json!(times.effect(*k) / world.step_count().max(1) as f64)))
                .collect::<serde_json::Map<_, _>>(),
        })
    );
    Ok(())
}

fn cmd_stability(args: &Args) -> Result<(), String> {
    if args.get("deep").is_some() {
        args.check_known(&["deep", "quick", "markdown"])?;
        return sph_cli::stability_deep::cli(&|k| args.get(k).map(str::to_string));
    }
    args.check_known(&["markdown", "case"])?;
    let cases = match args.get("case") {
        Some(name) => vec![stability::case(name).ok_or(format!("no case `{name}`"))?],
        None => stability::cases(),
    };
    let t0 = Instant::now();
    println!(
        "{:<30} {:<10} {:<6} {:>5} {:>8} {:>10} {:>10} {:>7}",
        "case", "solver", "result", "leaks", "non-fin", "density %", "speed m/s", "wall s"
    );
    let jobs = std::thread::available_parallelism().map_or(1, |n| n.get());
    let results = stability::run_all(&cases, jobs, |r| {
        println!(
            "{:<30} {:<10} {:<6} {:>5} {:>8} {:>10.3} {:>10.2} {:>7.1}  {}",
            r.case,
            r.solver,
            if r.passed { "pass" } else { "FAIL" },
            r.leaks,
            r.non_finite,
            r.max_density_error_pct,
            r.max_speed,
            r.wall_s,
            if r.passed {
                r.notes.clone()
            } else {
                format!("{} | {}", r.failures.join("; "), r.notes)
            }
        );
    });
    let wall = t0.elapsed().as_secs_f64();
    let failed = results.iter().filter(|r| !r.passed).count();
    println!("{} passed, {failed} failed", results.len() - failed);
    if let Some(path) = args.get("markdown") {
        let machine = format!(
            "{jobs} cores ({}), no GPU; each run on one thread, {jobs} runs at a time",
            system::cpu_model().unwrap_or_else(|| "unknown CPU".into())
        );
        std::fs::write(path, stability::markdown(&results, &machine, wall))
            .map_err(|e| format!("{path}: {e}"))?;
    }
    if failed > 0 {
        return Err(format!("{failed} stability runs failed"));
    }
    Ok(())
}

fn cmd_bench(args: &Args) -> Result<(), String> {
    match args.positional.first().map(String::as_str) {
        Some("accuracy") => {
            args.check_known(&["out", "presets", "quick", "repeats", "no-progress", "only"])?;
            let opts = sph_cli::accuracy::BenchOptions {
                quick: args.get("quick").is_some_and(|v| v != "false"),
                out: PathBuf::from(args.get("out").unwrap_or("docs")),
                presets: PathBuf::from(args.get("presets").unwrap_or(sph::presets::MEASURED_PATH)),
                repeats: args.number("repeats", None)?,
                progress: args.get("no-progress").is_none_or(|v| v == "false"),
                only: args.get("only").map(str::to_string),
            };
            sph_cli::accuracy::bench(&opts).map(|_| ())
        }
        Some("boundary") if args.get("rest").is_some() => {
            args.check_known(&["rest", "method", "mirror", "drift"])?;
            let seconds = match args.get("rest") {
                Some("true") => 4.0,
                _ => args.number("rest", None)?.unwrap_or(4.0),
            };
            let method = cup_method(args)?;
            print!(
                "{}",
                sph_cli::boundary_bench::resting_water(seconds, method)
            );
            Ok(())
        }
        Some("boundary") if args.get("game-water").is_some() => {
            args.check_known(&[
                "game-water",
                "warmup",
                "seconds",
                "repeats",
                "no-progress",
                "method",
                "mirror",
                "drift",
            ])?;
            let defaults = sph_cli::boundary_bench::GameWaterOptions::default();
            let particles = match args.get("game-water") {
                Some("true") | None => defaults.particles.clone(),
                Some(list) => list
                    .split(',')
                    .map(|n| {
                        n.trim()
                            .parse()
                            .map_err(|_| format!("--game-water: `{n}` is not a count"))
                    })
                    .collect::<Result<_, _>>()?,
            };
            let opts = sph_cli::boundary_bench::GameWaterOptions {
                particles,
                warmup: args.number("warmup", None)?.unwrap_or(defaults.warmup),
                seconds: args.number("seconds", None)?.unwrap_or(defaults.seconds),
                repeats: args.number("repeats", None)?.unwrap_or(defaults.repeats),
                progress: args.get("no-progress").is_none_or(|v| v == "false"),
                method: cup_method(args)?,
            };
            print!("{}", sph_cli::boundary_bench::game_water(&opts));
            Ok(())
        }
        Some("boundary") => {
            args.check_known(&["markdown", "repeats", "steps", "no-progress"])?;
            let defaults = sph_cli::boundary_bench::BoundaryBenchOptions::default();
            let opts = sph_cli::boundary_bench::BoundaryBenchOptions {
                rest_seconds: if args.get("markdown").is_some() {
                    defaults.rest_seconds
                } else {
                    0.0
                },
                repeats: args.number("repeats", None)?.unwrap_or(defaults.repeats),
                steps: args.number("steps", None)?.unwrap_or(defaults.steps),
                progress: args.get("no-progress").is_none_or(|v| v == "false"),
                ..defaults
            };
            let report = sph_cli::boundary_bench::run(&opts)?;
            let md = sph_cli::boundary_bench::markdown(&report);
            print!("{md}");
            if let Some(path) = args.get("markdown") {
                std::fs::write(path, &md).map_err(|e| format!("{path}: {e}"))?;
            }
            Ok(())
        }
        Some("gpu") => gpu_bench::cli(&|k| args.get(k).map(str::to_string)),
        Some("deep") => sph_cli::deep_bench::cli(&|k| args.get(k).map(str::to_string)),
        Some("effects") => {
            args.check_known(&["markdown", "repeats", "steps", "radius", "no-progress"])?;
            let defaults = sph_cli::effects_bench::EffectsBenchOptions::default();
            let opts = sph_cli::effects_bench::EffectsBenchOptions {
                particle_radius: args
                    .number("radius", None)?
                    .unwrap_or(defaults.particle_radius),
                repeats: args.number("repeats", None)?.unwrap_or(defaults.repeats),
                steps: args.number("steps", None)?.unwrap_or(defaults.steps),
                progress: args.get("no-progress").is_none_or(|v| v == "false"),
                ..defaults
            };
            let report = sph_cli::effects_bench::run(&opts)?;
            let md = sph_cli::effects_bench::markdown(&report);
            println!("{md}");
            if let Some(path) = args.get("markdown") {
                std::fs::write(path, &md).map_err(|e| format!("{path}: {e}"))?;
            }
            Ok(())
        }
        other => Err(format!(
            "bench: unknown benchmark `{}` (accuracy, effects, boundary)\n{USAGE}",
            other.unwrap_or("")
        )),
    }
}

fn main() -> ExitCode {
    let raw: Vec<String> = std::env::args().skip(1).collect();
    let (cmd, rest) = match raw.split_first() {
        Some((c, rest)) => (c.as_str(), rest),
        None => ("dambreak", &raw[..]),
    };
    let result = Args::parse(rest).and_then(|args| match cmd {
        "run" => cmd_run(&args),
        "dambreak" => cmd_dambreak(&args),
        "stability" => cmd_stability(&args),
        "bench" => cmd_bench(&args),
        "help" | "--help" | "-h" => {
            println!("{USAGE}");
            Ok(())
        }
        other => Err(format!("unknown command `{other}`\n{USAGE}")),
    });
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("sph: {e}");
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sph::solver::DfsphMethod;

    fn args(raw: &[&str]) -> Args {
        Args::parse(&raw.iter().map(|s| s.to_string()).collect::<Vec<_>>()).unwrap()
    }

    #[test]
    fn the_cup_benches_take_a_dfsph_solve_and_refuse_other_solvers_by_name() {
        assert_eq!(
            cup_method(&args(&["--rest", "1"])).unwrap(),
            DfsphMethod::Jacobi
        );
        assert_eq!(
            cup_method(&args(&["--method", "cg"])).unwrap(),
            DfsphMethod::ConjugateGradient
        );
        assert_eq!(
            cup_method(&args(&["--method", "pjacobi-0.5"])).unwrap(),
            DfsphMethod::ProjectedJacobi { omega: 0.5 }
        );
        let e = cup_method(&args(&["--method", "wcsph"])).unwrap_err();
        assert!(e.contains("`wcsph`") && e.contains("DFSPH"), "{e}");
        let e = cup_method(&args(&["--method", "sor"])).unwrap_err();
        assert!(e.contains("`sor`"), "{e}");
        for omega in ["0", "-1", "2.5", "nan"] {
            let name = format!("pjacobi-{omega}");
            let e = cup_method(&args(&["--method", &name])).unwrap_err();
            assert!(e.contains(&name) && e.contains("OMEGA"), "{e}");
        }
    }
}
