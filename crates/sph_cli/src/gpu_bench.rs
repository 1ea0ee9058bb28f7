//! `sph bench gpu`: the dam-break family on the GPU backend ([`sph_gpu`]) and, where it fits
//! the time budget, on the CPU backend beside it; writes `docs/gpu.md` and prints one JSON
//! line.
//!
//! The scene: a column of water W × 2W × W particles (r = 1 cm) at the walls' rest gap in the
//! corner of a closed single-layer tank 4W × 2.5W × W spacings, DFSPH at 0.1 % mean density
//! error, collapsing from rest under gravity; `--steps` fixed steps of 1 ms are timed after
//! `WARMUP` untimed ones. The sizes are 8k, 64k, 256k and 1M particles; a size whose
//! estimated run (from the last size's time per particle-step) exceeds `--budget` seconds is
//! left out and listed as such. The 8k scene runs once more on both backends with the
//! plugin's default effects, `EffectSpec::GAME_WATER` (viscosity, surface tension with
//! adhesion, wall friction), in the same run.

use serde_json::{Value, json};
use sph::boundary::{BoundaryMotion, BoundarySet, Pose};
use sph::emitter::lattice;
use sph::prelude::*;
use sph_gpu::{GpuContext, GpuWorld};
use std::time::Instant;

/// Target particle counts of the family.
const SIZES: [u64; 4] = [8_000, 64_000, 256_000, 1_000_000];
/// Untimed steps before the timed ones (pipeline compilation, first uploads).
const WARMUP: u32 = 2;
/// Particle radius (m).
const RADIUS: f32 = 0.01;
/// Step (s).
const DT: f32 = 1.0e-3;

/// One measured run.
#[derive(Debug, Clone)]
struct Row {
    backend: &'static str,
    /// The declared effects: "none" or "game water".
    effects: &'static str,
    particles: usize,
    boundary: usize,
    steps: u32,
    ms_per_step: f64,
    iterations: f64,
    divergence_iterations: f64,
    density_error_pct: f64,
    syncs_per_step: f64,
}

impl Row {
    fn particle_steps_per_s(&self) -> f64 {
        self.particles as f64 * 1e3 / self.ms_per_step
    }

    fn json(&self) -> Value {
        json!({
            "backend": self.backend,
            "effects": self.effects,
            "particles": self.particles,
            "boundary_particles": self.boundary,
            "steps": self.steps,
            "ms_per_step": self.ms_per_step,
            "particle_steps_per_s": self.particle_steps_per_s(),
            "density_iterations": self.iterations,
            "divergence_iterations": self.divergence_iterations,
            "mean_density_error_pct": self.density_error_pct,
            "syncs_per_step": self.syncs_per_step,
        })
    }
}

/// The dam-break column of about `target` particles in its tank.
fn scene(target: u64) -> FluidWorld {
    let w = ((target as f64 / 2.0).cbrt().round() as u32).max(2);
    let settings = SimulationSettings {
        particle_radius: RADIUS,
        solver: SolverSettings::dfsph(0.1),
        time_step: TimeStepMode::Fixed { dt: DT },
        max_particles: sph::settings::MAX_PARTICLE_BUDGET,
        ..Default::default()
    };
    let d = settings.spacing();
    let gap = sph::sampling::WALL_REST_GAP * d;
    let size =
        Vec3::new(4.0 * w as f32, 2.5 * w as f32, (w - 1) as f32) * d + Vec3::splat(2.0 * gap);
    let mut world = FluidWorld::new(settings).expect("valid settings");
    let walls = sph::sampling::box_container(Vec3::ZERO, size, d, 1).expect("tank sampling");
    world.add_boundary(BoundarySet::new(
        "tank",
        BoundaryMotion::Static,
        walls,
        Pose::default(),
    ));
    let column = lattice(Vec3::splat(gap), [w, 2 * w, w], d);
    world.add_particles(column.into_iter().map(|p| (p, Vec3::ZERO)));
    world
}

fn run_gpu(ctx: &GpuContext, world: &FluidWorld, steps: u32) -> Result<Row, String> {
    let mut gpu = GpuWorld::from_world(ctx, world).map_err(|e| e.to_string())?;
    for _ in 0..WARMUP {
        gpu.step(DT).map_err(|e| e.to_string())?;
    }
    let syncs = gpu.synchronisations();
    let (mut it, mut div, mut err) = (0u64, 0u64, 0.0f64);
    let t = Instant::now();
    for _ in 0..steps {
        let s = gpu.step(DT).map_err(|e| e.to_string())?;
        it += s.pressure_iterations as u64;
        div += s.divergence_iterations as u64;
        err += s.density_error_avg as f64;
    }
    let ms = t.elapsed().as_secs_f64() * 1e3 / steps as f64;
    let n = steps as f64;
    Ok(Row {
        backend: "gpu",
        effects: effects_name(world),
        particles: gpu.len(),
        boundary: gpu.boundary_particles(),
        steps,
        ms_per_step: ms,
        iterations: it as f64 / n,
        divergence_iterations: div as f64 / n,
        density_error_pct: err * 100.0 / n,
        syncs_per_step: (gpu.synchronisations() - syncs) as f64 / n,
    })
}

fn run_cpu(mut world: FluidWorld, steps: u32) -> Row {
    for _ in 0..WARMUP {
        world.step(DT);
    }
    let (mut it, mut div, mut err) = (0u64, 0u64, 0.0f64);
    let t = Instant::now();
    for _ in 0..steps {
        let s = world.step(DT);
        it += s.pressure_iterations as u64;
        div += s.divergence_iterations as u64;
        err += s.density_error_avg as f64;
    }
    let ms = t.elapsed().as_secs_f64() * 1e3 / steps as f64;
    let n = steps as f64;
    let effects = effects_name(&world);
    Row {
        backend: "cpu",
        effects,
        particles: world.len(),
        boundary: world.boundaries.particle_count(),
        steps,
        ms_per_step: ms,
        iterations: it as f64 / n,
        divergence_iterations: div as f64 / n,
        density_error_pct: err * 100.0 / n,
        syncs_per_step: 0.0,
    }
}

/// "game water" if `world` declares the plugin's default effects, "none" if it declares none.
fn effects_name(world: &FluidWorld) -> &'static str {
    if world.effects().is_empty() {
        "none"
    } else if world.effects() == EffectSpec::GAME_WATER.as_slice() {
        "game water"
    } else {
        "other"
    }
}

/// Estimated seconds of a run of `steps` (plus warm-up) at `particles`, from the last run's
/// time per particle-step.
fn estimate(last: Option<&Row>, particles: usize, steps: u32) -> f64 {
    last.map_or(0.0, |r| {
        r.ms_per_step / r.particles as f64 * particles as f64 * (steps + WARMUP) as f64 / 1e3
    })
}

/// The 1-minute load average and the cores of the host (Linux `/proc/loadavg`), if known.
fn host_load() -> Option<(f32, usize)> {
    let text = std::fs::read_to_string("/proc/loadavg").ok()?;
    let load = text.split_whitespace().next()?.parse().ok()?;
    let cores = std::thread::available_parallelism().ok()?.get();
    Some((load, cores))
}

fn markdown(
    adapter: &str,
    software: bool,
    rows: &[Row],
    skipped: &[String],
    steps: u32,
    load: Option<(f32, usize)>,
) -> String {
    let mut md = String::from("# The GPU backend: dam-break family\n\n");
    md.push_str(&format!(
        "Written by `sph bench gpu` (`crates/sph_cli/src/gpu_bench.rs`). Adapter: **{adapter}**; \
         CPU backend: {} rayon threads.",
        sph::rayon_threads()
    ));
    if let Some((load, cores)) = load {
        md.push_str(&format!(
            " Host load average when the run started and ended (the larger): {load:.1} on \
             {cores} cores; a load above the core count means other work shared the cores and \
             the wall times are inflated and noisy."
        ));
    }
    md.push_str("\n\n");
    if software {
        md.push_str(
            "**These GPU figures are not GPU figures.** The adapter is a software driver that \
             runs the compute shaders on the CPU (Mesa's lavapipe, or another CPU device): the \
             table shows that the backend runs and what it computes, not how fast a GPU runs \
             it. Figures from a real GPU are pending: run `sph bench gpu` on a machine with \
             one and commit this page with its adapter's name.\n\n",
        );
    }
    md.push_str(&format!(
        "Scene: a water column W × 2W × W particles (r = {} cm) in the corner of a closed tank \
         4W × 2.5W × W spacings, DFSPH (Jacobi) at 0.1 % mean density error, {steps} fixed \
         steps of {} ms from rest after {WARMUP} untimed ones. ms/step is the host's wall \
         time per step, including the waits for the convergence checks; syncs/step counts \
         those waits. From rest the solves converge at their minimum iteration counts, so the \
         rows compare the cost of a step at equal work, not the iteration counts of a \
         developed flow. The rows with effects \"game water\" step the 8k scene with the \
         plugin's default effects (`EffectSpec::GAME_WATER`: standard viscosity ν = 10⁻³ m²/s, \
         surface tension 0.0728 N/m with adhesion 0.5 N/m, wall friction ν_b = 10⁻³ m²/s), \
         which the GPU runs with the CPU's formulation.\n\n\
         Effects the GPU runs: `Viscosity` (standard model), `SurfaceTension` (with adhesion), \
         `BoundaryFriction`, `Xsph`. Refused by name (the scene stays on the CPU): \
         `ImplicitViscosity`, `VorticityConfinement`, `Viscosity` of the `MullerLaplacian` \
         model, custom forces.\n\n",
        RADIUS * 100.0,
        DT * 1e3
    ));
    md.push_str("| backend | effects | particles | boundary | ms/step | particle-steps/s | density iterations | divergence iterations | mean density error | syncs/step |\n");
    md.push_str("| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n");
    for r in rows {
        md.push_str(&format!(
            "| {} | {} | {} | {} | {:.1} | {:.3e} | {:.1} | {:.1} | {:.3} % | {:.1} |\n",
            r.backend,
            r.effects,
            r.particles,
            r.boundary,
            r.ms_per_step,
            r.particle_steps_per_s(),
            r.iterations,
            r.divergence_iterations,
            r.density_error_pct,
            r.syncs_per_step
        ));
    }
    if !skipped.is_empty() {
        md.push_str("\nLeft out (beyond the time budget or the device):\n\n");
        for s in skipped {
            md.push_str(&format!("- {s}\n"));
        }
    }
    md.push_str(SWITCH);
    md
}

/// The page's description of the backend switch, the plugin's read-back and its faults.
const SWITCH: &str = include_str!("gpu_switch.md");

/// Runs the benchmark: options `--markdown PATH` (default `docs/gpu.md`), `--steps N`
/// (default 10), `--budget SECONDS` per run (default 120), `--no-cpu`.
pub fn cli(get: &dyn Fn(&str) -> Option<String>) -> Result<(), String> {
    let steps: u32 = match get("steps") {
        Some(v) => v
            .parse()
            .map_err(|_| format!("--steps: `{v}` is not a count"))?,
        None => 10,
    };
    let budget: f64 = match get("budget") {
        Some(v) => v
            .parse()
            .map_err(|_| format!("--budget: `{v}` is not a number"))?,
        None => 120.0,
    };
    let with_cpu = get("no-cpu").is_none_or(|v| v == "false");
    let path = get("markdown").unwrap_or_else(|| "docs/gpu.md".into());
    let load_at_start = host_load();
    let ctx = GpuContext::headless().map_err(|e| e.to_string())?;
    let adapter = ctx.describe();
    let software = ctx.is_software();
    eprintln!("adapter: {adapter}");
    let (mut rows, mut skipped) = (Vec::new(), Vec::new());
    let (mut last_gpu, mut last_cpu): (Option<Row>, Option<Row>) = (None, None);
    let mut gpu_stopped = false;
    for target in SIZES {
        let world = scene(target);
        let n = world.len();
        if gpu_stopped {
            skipped.push(format!(
                "GPU at {n} particles: a smaller size was already left out"
            ));
        } else {
            let est = estimate(last_gpu.as_ref(), n, steps);
            if est > budget {
                skipped.push(format!(
                    "GPU at {n} particles: estimated {est:.0} s > budget {budget:.0} s"
                ));
                gpu_stopped = true;
            } else {
                eprintln!("GPU, {n} particles ...");
                match run_gpu(&ctx, &world, steps) {
                    Ok(r) => {
                        eprintln!("  {:.1} ms/step", r.ms_per_step);
                        rows.push(r.clone());
                        last_gpu = Some(r);
                    }
                    Err(e) => {
                        skipped.push(format!("GPU at {n} particles: {e}"));
                        gpu_stopped = true;
                    }
                }
            }
        }
        if with_cpu {
            let est = estimate(last_cpu.as_ref(), n, steps);
            if est > budget {
                skipped.push(format!(
                    "CPU at {n} particles: estimated {est:.0} s > budget {budget:.0} s"
                ));
            } else {
                eprintln!("CPU, {n} particles ...");
                let r = run_cpu(world, steps);
                eprintln!("  {:.1} ms/step", r.ms_per_step);
                rows.push(r.clone());
                last_cpu = Some(r);
            }
        }
    }
    // the smallest size again with the plugin's default effects, both backends
    let mut water = scene(SIZES[0]);
    water
        .set_effects(EffectSpec::GAME_WATER.to_vec())
        .map_err(|e| e.to_string())?;
    let n = water.len();
    eprintln!("GPU, {n} particles, game water ...");
    match run_gpu(&ctx, &water, steps) {
        Ok(r) => {
            eprintln!("  {:.1} ms/step", r.ms_per_step);
            rows.push(r);
        }
        Err(e) => skipped.push(format!("GPU at {n} particles with game water: {e}")),
    }
    if with_cpu {
        eprintln!("CPU, {n} particles, game water ...");
        let r = run_cpu(water, steps);
        eprintln!("  {:.1} ms/step", r.ms_per_step);
        rows.push(r);
    }
    let load = match (load_at_start, host_load()) {
        (Some((a, cores)), Some((b, _))) => Some((a.max(b), cores)),
        (a, b) => a.or(b),
    };
    let md = markdown(&adapter, software, &rows, &skipped, steps, load);
    if let Some(dir) = std::path::Path::new(&path).parent() {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    std::fs::write(&path, &md).map_err(|e| format!("{path}: {e}"))?;
    eprint!("{md}");
    let info = ctx.adapter_info();
    let line = json!({
        "bench": "gpu",
        "adapter": info.name,
        "driver": info.driver,
        "driver_info": info.driver_info,
        "backend": format!("{:?}", info.backend),
        "device_type": format!("{:?}", info.device_type),
        "software_adapter": software,
        "gpu_figures": if software { "pending: a software adapter's figures are not GPU figures" } else { "measured" },
        "steps": steps,
        "host_load_average": load.map(|(l, _)| l),
        "rows": rows.iter().map(Row::json).collect::<Vec<_>>(),
        "skipped": skipped,
    });
    println!("{line}");
    Ok(())
}
