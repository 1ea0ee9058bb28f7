//! The engine-neutral dam-break spec of the peer benchmark (`scene.json`, "dambreak-13k"),
//! and a runner that prints the same JSON keys as the peers' drivers.

use crate::system::{busy_cpu_seconds, cpu_model, cpu_seconds, loadavg};
use serde::Deserialize;
use serde_json::{Value, json};
use sph::boundary::{BoundaryMotion, BoundarySet, Pose};
use sph::emitter::lattice;
use sph::prelude::*;
use sph::settings::MAX_PARTICLE_BUDGET;
use std::time::Instant;

/// The dam-break spec shipped with the repository (a copy of the peers' `scene.json`).
pub const BUNDLED_SPEC: &str = include_str!("../../../assets/scenes/dambreak-13k.json");

/// The fields of the spec that the runner reads.
#[derive(Debug, Clone, Deserialize)]
pub struct DamBreakSpec {
    /// Scene name.
    pub name: String,
    /// Particle radius r (m).
    pub particle_radius: f32,
    /// h / r.
    pub support_radius_factor: f32,
    /// Inner walls of the tank, lower corner.
    pub tank_min: [f32; 3],
    /// Inner walls of the tank, upper corner.
    pub tank_max: [f32; 3],
    /// First lattice particle.
    pub fluid_first: [f32; 3],
    /// Particles per axis.
    pub fluid_counts: [u32; 3],
    /// ρ0 (kg/m³).
    pub density0: f32,
    /// Gravity (m/s²).
    pub gravity: [f32; 3],
    /// ν (m²/s).
    pub kinematic_viscosity: f32,
    /// Step size (s).
    pub dt: f32,
    /// Simulated duration (s).
    pub t_end: f32,
    /// Density tolerance (%).
    pub pressure_max_error_percent: f32,
    /// Fewest density iterations.
    pub pressure_min_iterations: u32,
    /// Most density iterations.
    pub pressure_max_iterations: u32,
    /// Divergence tolerance (%).
    pub divergence_max_error_percent: f32,
    /// Most divergence iterations.
    pub divergence_max_iterations: u32,
    /// WCSPH stiffness (Pa).
    pub wcsph_stiffness: f32,
    /// WCSPH exponent.
    pub wcsph_exponent: f32,
}

impl DamBreakSpec {
    /// Parses a spec from JSON text.
    pub fn from_json(text: &str) -> Result<Self, String> {
        serde_json::from_str(text).map_err(|e| format!("dam-break spec: {e}"))
    }

    /// Checks what the spec says in its own terms (the tank, the lattice, the duration); the
    /// error names the spec's field. The settings it makes are checked by the core in
    /// [`DamBreakSpec::settings`], which names the spec's field too.
    pub fn validate(&self) -> Result<(), ValidationError> {
        let finite = |name: &str, v: [f32; 3]| {
            if v.iter().all(|c| c.is_finite()) {
                Ok(())
            } else {
                Err(ValidationError::new(
                    name,
                    format!("must be three finite numbers (got {v:?})"),
                ))
            }
        };
        finite("tank_min", self.tank_min)?;
        finite("tank_max", self.tank_max)?;
        finite("fluid_first", self.fluid_first)?;
        finite("gravity", self.gravity)?;
        if (0..3).any(|k| self.tank_max[k] <= self.tank_min[k]) {
            return Err(ValidationError::new(
                "tank_max",
                format!(
                    "must be above tank_min {:?} on every axis (got {:?})",
                    self.tank_min, self.tank_max
                ),
            ));
        }
        if self.fluid_counts.contains(&0) {
            return Err(ValidationError::new(
                "fluid_counts",
                format!(
                    "needs at least one particle per axis (got {:?})",
                    self.fluid_counts
                ),
            ));
        }
        let total = self.particle_count();
        if total > MAX_PARTICLE_BUDGET as u64 {
            return Err(ValidationError::new(
                "fluid_counts",
                format!(
                    "{:?} makes {total} particles, more than the {MAX_PARTICLE_BUDGET} one world \
                     holds",
                    self.fluid_counts
                ),
            ));
        }
        if !(self.t_end.is_finite() && self.t_end > 0.0 && self.t_end <= 1.0e4) {
            return Err(ValidationError::new(
                "t_end",
                format!("must be in (0, 10000] s (got {})", self.t_end),
            ));
        }
        let spacing = 2.0 * self.particle_radius;
        if spacing.is_finite() && spacing > 0.0 {
            for k in 0..3 {
                let last = self.fluid_first[k] + (self.fluid_counts[k] - 1) as f32 * spacing;
                if self.fluid_first[k] < self.tank_min[k] || last > self.tank_max[k] {
                    let axis = ["x", "y", "z"][k];
                    return Err(ValidationError::new(
                        "fluid_first",
                        format!(
                            "the lattice spans {axis} = {} … {last} m, outside the tank's {} … {} \
                             (fluid_counts {:?} at spacing 2 particle_radius = {spacing} m)",
                            self.fluid_first[k],
                            self.tank_min[k],
                            self.tank_max[k],
                            self.fluid_counts
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// Particles of the lattice (`fluid_counts` multiplied, without overflow).
    pub fn particle_count(&self) -> u64 {
        self.fluid_counts
            .iter()
            .fold(1u64, |n, &c| n.saturating_mul(c as u64))
    }

    /// Settings for `method` ("DFSPH", "WCSPH" or "MULLER2003").
    pub fn settings(&self, method: &str) -> Result<SimulationSettings, String> {
        let kind = SolverKind::parse(method)
            .ok_or_else(|| format!("unknown method `{method}` (DFSPH, WCSPH, MULLER2003)"))?;
        let solver = match kind {
            SolverKind::Dfsph => SolverSettings::Dfsph {
                max_density_error_pct: self.pressure_max_error_percent,
                min_iterations: self.pressure_min_iterations,
                max_iterations: self.pressure_max_iterations,
                divergence_solve: true,
                max_divergence_error_pct: self.divergence_max_error_percent,
                max_divergence_iterations: self.divergence_max_iterations,
                warm_start: true,
            },
            SolverKind::Wcsph => SolverSettings::Wcsph {
                stiffness: self.wcsph_stiffness,
                exponent: self.wcsph_exponent,
            },
            SolverKind::Muller2003 => SolverSettings::MULLER_DEFAULT,
        };
        let tank_min = Vec3::from(self.tank_min);
        let tank_max = Vec3::from(self.tank_max);
        let s = SimulationSettings {
            particle_radius: self.particle_radius,
            support_factor: self.support_radius_factor,
            rest_density: self.density0,
            kinematic_viscosity: self.kinematic_viscosity,
            viscosity: ViscosityModel::Standard,
            gravity: Vec3::from(self.gravity),
            kernel: KernelKind::CubicSpline,
            solver,
            time_step: TimeStepMode::Fixed { dt: self.dt },
            max_particles: self.particle_count().min(MAX_PARTICLE_BUDGET as u64) as usize,
            domain: Aabb::new(tank_min - Vec3::splat(1.0), tank_max + Vec3::splat(1.0)),
            max_substeps: 1000,
            // the runner's `--backend` chooses the executor
            backend: sph::settings::Backend::Auto,
        };
        self.validate()
            .and_then(|()| s.validate().map_err(|e| e.renamed(spec_field)))
            .map_err(|e| format!("dam-break spec: {e}"))?;
        Ok(s)
    }

    /// The world: one static layer of boundary particles on the tank's inner walls at spacing
    /// 2r, and the fluid lattice.
    pub fn build(&self, method: &str) -> Result<FluidWorld, String> {
        let s = self.settings(method)?;
        let mut world = FluidWorld::new(s).map_err(|e| e.to_string())?;
        let walls = sph::sampling::box_container(
            Vec3::from(self.tank_min),
            Vec3::from(self.tank_max),
            s.spacing(),
            1,
        )
        .map_err(|e| format!("tank: {e:?}"))?;
        world.add_boundary(BoundarySet::new(
            "tank",
            BoundaryMotion::Static,
            walls,
            Pose::default(),
        ));
        let fluid = lattice(Vec3::from(self.fluid_first), self.fluid_counts, s.spacing());
        world.add_particles(fluid.into_iter().map(|p| (p, Vec3::ZERO)));
        Ok(world)
    }
}

/// The spec's field that sets a core setting (by the setting's path), so that a refused
/// setting is named as the spec writes it.
fn spec_field(core_path: &str) -> Option<&'static str> {
    Some(match core_path {
        "support_factor" => "support_radius_factor",
        "rest_density" => "density0",
        "time_step.dt" | "time_step" => "dt",
        "max_particles" => "fluid_counts",
        "domain" => "tank_min",
        "solver.max_density_error_pct" => "pressure_max_error_percent",
        "solver.min_iterations" => "pressure_min_iterations",
        "solver.max_iterations" => "pressure_max_iterations",
        "solver.max_divergence_error_pct" => "divergence_max_error_percent",
        "solver.max_divergence_iterations" => "divergence_max_iterations",
        "solver.stiffness" => "wcsph_stiffness",
        "solver.exponent" => "wcsph_exponent",
        _ => return None,
    })
}

/// 99th-percentile x of the fluid (the front) and its centroid, as the peers report them.
pub fn probe(positions: &[Vec3]) -> Value {
    let mut xs: Vec<f32> = positions.iter().map(|p| p.x).collect();
    if xs.is_empty() {
        return json!({"front_x": null, "centroid": null});
    }
    xs.sort_by(f32::total_cmp);
    let idx = ((xs.len() - 1) as f64 * 0.99).round() as usize;
    let n = positions.len() as f64;
    let c: Vec<f64> = (0..3)
        .map(|k| {
            let s: f64 = positions.iter().map(|p| p[k] as f64).sum();
            (s / n * 1000.0).round() / 1000.0
        })
        .collect();
    json!({"front_x": (xs[idx] as f64 * 1000.0).round() / 1000.0, "centroid": c})
}

/// Options of a dam-break run.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// "DFSPH", "WCSPH" or "MULLER2003".
    pub method: String,
    /// Override of the spec's dt.
    pub dt: Option<f32>,
    /// Override of the spec's t_end.
    pub t_end: Option<f32>,
    /// Print progress to stderr every this many steps (0 = never).
    pub progress_every: usize,
    /// Where the run steps (`--backend`; the JSON line names the backend and the adapter).
    pub backend: sph::settings::Backend,
}

/// Runs the dam break and returns the peers' JSON line.
pub fn run(spec: &DamBreakSpec, opts: &RunOptions) -> Result<Value, String> {
    if let Some(dt) = opts.dt
        && !(dt.is_finite() && dt > 0.0 && dt <= 0.1)
    {
        return Err(format!("--dt: must be in (0, 0.1] s (got {dt})"));
    }
    if let Some(t) = opts.t_end
        && !(t.is_finite() && t > 0.0 && t <= 1.0e4)
    {
        return Err(format!("--t-end: must be in (0, 10000] s (got {t})"));
    }
    let (mut world, choice) =
        crate::executor::Executor::new(opts.backend, spec.build(&opts.method)?)?;
    if opts.progress_every > 0 {
        eprintln!("backend: {choice}");
    }
    let dt = opts.dt.unwrap_or(spec.dt);
    let t_end = opts.t_end.unwrap_or(spec.t_end) as f64;
    let nsteps = ((t_end / dt as f64) - 1e-6).ceil().max(1.0) as usize;
    let tank_lo = Vec3::from(spec.tank_min) - Vec3::splat(0.1);
    let tank_hi = Vec3::from(spec.tank_max) + Vec3::splat(0.1);
    let mut probes = serde_json::Map::new();
    let (mut step_ms, mut avgs, mut maxs) = (Vec::new(), Vec::new(), Vec::new());
    let mut iters = Vec::new();
    let mut iters_v = Vec::new();
    let load0 = loadavg();
    let cpu0 = cpu_seconds();
    let busy0 = busy_cpu_seconds();
    let t_all = Instant::now();
    let mut phases = sph::stats::PhaseTimes::default();
    for s in 0..nsteps {
        let t0 = Instant::now();
        let st = world.step(dt)?;
        step_ms.push(t0.elapsed().as_secs_f64() * 1e3);
        if s > 0 {
            phases.accumulate(&st.times);
        }
        avgs.push(st.density_error_avg as f64);
        maxs.push(st.density_error_max as f64);
        iters.push(st.pressure_iterations as f64);
        iters_v.push(st.divergence_iterations as f64);
        let t_now = (s + 1) as f64 * dt as f64;
        for tp in [0.25f64, 0.5] {
            let key = format!("t={tp}");
            if !probes.contains_key(&key) && t_now >= tp - 1e-6 {
                probes.insert(key, probe(&world.positions()?));
            }
        }
        if opts.progress_every > 0 && (s + 1) % opts.progress_every == 0 {
            eprintln!(
                "step {} t={:.3} {:.2} ms/step, density err avg {:.4}% max {:.3}%, iters {} / {} pred {:.4}% vmax {:.2} n {}",
                s + 1,
                t_now,
                step_ms[s],
                100.0 * st.density_error_avg,
                100.0 * st.density_error_max,
                st.pressure_iterations,
                st.divergence_iterations,
                100.0 * st.solver_density_error,
                st.max_speed,
                st.fluid_particles
            );
        }
    }
    let total_wall = t_all.elapsed().as_secs_f64();
    let cpu = match (cpu0, cpu_seconds()) {
        (Some(a), Some(b)) => Some(b - a),
        _ => None,
    };
    let others = match (busy0, busy_cpu_seconds(), cpu) {
        (Some(a), Some(b), Some(c)) => {
            Some(((b - a - c).max(0.0) / total_wall * 100.0).round() / 100.0)
        }
        _ => None,
    };
    let positions = world.positions()?;
    probes.insert("final".into(), probe(&positions));
    let escaped = positions
        .iter()
        .filter(|p| p.cmplt(tank_lo).any() || p.cmpgt(tank_hi).any())
        .count();
    let lost = spec
        .fluid_counts
        .iter()
        .map(|&c| c as usize)
        .product::<usize>()
        - world.len();
    let max_speed = world
        .velocities()?
        .iter()
        .map(|v| v.length())
        .fold(0.0f32, f32::max);
    // drop the first step, as the peers do
    let timed = &step_ms[1.min(step_ms.len() - 1)..];
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    let r4 = |x: f64| (x * 1e4).round() / 1e4;
    let timed_n = timed.len().max(1) as f64;
    let per = |x: f64| r4(x / timed_n);
    Ok(json!({
        "engine": "bevy_sph",
        "backend": choice.backend.name(),
        "adapter": choice.adapter,
        "backend_reason": choice.reason,
        "version": env!("CARGO_PKG_VERSION"),
        "scene": spec.name,
        "method": opts.method.to_ascii_uppercase(),
        "boundary_handling": "Akinci2012 boundary particles, 1 layer at spacing 2r",
        "viscosity": format!("Standard nu={}", spec.kinematic_viscosity),
        "fluid_particles": world.len() + lost,
        "boundary_particles": world.world().boundaries.particle_count(),
        "particle_mass": world.world().settings().particle_mass(),
        "dt": (dt as f64 * 1e9).round() / 1e9,
        "steps": nsteps,
        "sim_time_s": (nsteps as f64 * dt as f64 * 1e6).round() / 1e6,
        "timed_steps": timed.len(),
        "ms_per_step": r4(mean(timed)),
        "first_step_ms": r4(step_ms[0]),
        "wall_s_per_sim_s": r4(mean(timed) * 1e-3 / dt as f64),
        "total_wall_s": (total_wall * 100.0).round() / 100.0,
        "cpu_s_per_wall_s": cpu.map(|c| (c / total_wall * 100.0).round() / 100.0),
        "other_procs_cpu_s_per_wall_s": others,
        "density_err_avg_pct": r4(100.0 * mean(&avgs)),
        "density_err_max_pct": r4(100.0 * maxs.iter().cloned().fold(f64::MIN, f64::max)),
        "density_err_stepmax_mean_pct": r4(100.0 * mean(&maxs)),
        "density_note": "engine field at the start of each step; compression max(rho/rho0-1,0), averaged over fluid then over steps",
        "pressure_iters_avg": r4(mean(&iters)),
        "divergence_iters_avg": r4(mean(&iters_v)),
        "phase_ms": {
            "emit": per(phases.emit_ms), "neighbors": per(phases.neighbors_ms),
            "divergence": per(phases.divergence_ms), "non_pressure": per(phases.non_pressure_ms),
            "pressure": per(phases.pressure_ms), "integrate": per(phases.integrate_ms),
        },
        "probes": probes,
        "final_max_speed": (max_speed as f64 * 1000.0).round() / 1000.0,
        "escaped_particles": escaped + lost,
        "threads": rayon_threads(),
        "threading": "rayon",
        "cpu": cpu_model(),
        "cpus": std::thread::available_parallelism().map(|n| n.get()).unwrap_or(0),
        "loadavg_start": load0,
        "loadavg_end": loadavg(),
    }))
}

fn rayon_threads() -> usize {
    sph::rayon_threads()
}
