//! The two scenes of the accuracy bench and what is measured on them.
//!
//! * **Dam break**: a 2D-like water column (thin in z: four particle layers between free-slip
//!   side walls) of width L ≈ 0.2 m and height 2L settles behind a gate; the gate goes and the
//!   surge front Z = x_front / L is compared, over T = t √(2g/L) in [0.5, 2.5], with the
//!   experiments of Koshizuka & Oka 1996 and Martin & Moyce 1952 (`crates/sph_test_support/data/dam_break_front.csv`),
//!   as `tests/tests/dam_break.rs` does.
//! * **Resting tank**: a slab of water 0.2 m wide and deep and twelve particle layers thick
//!   settles in a closed tank; afterwards the pressure profile is compared with hydrostatics
//!   (dp/dy = −ρ0 g and the bottom pressure ρ0 g h, as in `tests/tests/hydrostatic.rs`) and
//!   the kinetic energy left at rest is measured.
//!
//! Both scenes scale with the particle radius at fixed width and height and a fixed number of
//! layers in z, so the particle count grows as r⁻².

use sph::emitter::lattice;
use sph::prelude::*;
use std::time::Instant;

/// Gravity (m/s²).
pub const G: f32 = 9.81;
/// Width of the dam-break column (m).
pub const DAM_WIDTH: f32 = 0.2;
/// Width and depth of the water in the resting tank (m).
pub const TANK_WATER: f32 = 0.2;
/// Frame length the scenes are advanced and sampled by (s).
pub const FRAME: f32 = 0.002;
/// Frames the dam-break column settles behind its gate (0.3 s, as in the integration test).
pub const DAM_SETTLE_FRAMES: usize = 150;
/// Nondimensional time range of the front comparison.
pub const T_RANGE: (f64, f64) = (0.5, 2.5);
/// Simulated time the tank settles before it is measured (s).
pub const TANK_SETTLE_S: f64 = 0.6;
/// Simulated time over which the settled tank is measured (s).
pub const TANK_MEASURE_S: f64 = 0.2;
/// Particle layers across the thin z direction of the dam break.
pub const LAYERS_Z: u32 = 4;
/// Particle layers in z of the resting tank. With four, as in the dam break, every particle
/// is within a support radius of a side wall, and the fitted pressure gradient is far from
/// hydrostatics (measured at r = 7 mm with CFL steps: DFSPH at 0.01 % +12.8 %, WCSPH at
/// B = 200 kPa +18.2 %); with twelve, fitted three spacings away from every side wall, it is
/// −0.6 % and +3.4 %.
pub const TANK_LAYERS_Z: u32 = 12;
/// Distance of the outer fluid layers from the walls, in spacings: the walls' rest gap, so
/// the fluid starts at rest density instead of being pushed off the walls in the first steps.
pub const WALL_GAP: f32 = sph::sampling::WALL_REST_GAP;

pub use sph_test_support::reference::{Curve, interpolate};
pub use sph_test_support::tank::{extent, gate};

/// The reference surge-front series, Koshizuka & Oka 1996 and Martin & Moyce 1952.
pub fn reference() -> (Curve, Curve) {
    sph_test_support::reference::dam_break_front()
}

/// The reference points with T in [`T_RANGE`], both series.
pub fn reference_points() -> Vec<(f64, f64)> {
    let (ko, mm) = reference();
    ko.into_iter()
        .chain(mm)
        .filter(|(t, _)| (T_RANGE.0..=T_RANGE.1).contains(t))
        .collect()
}

/// RMS and mean of the relative error (Z_sim − Z_ref)/Z_ref over the reference points in
/// range (fractions); None if the simulated curve does not cover them.
pub fn front_error(sim: &[(f64, f64)]) -> Option<(f64, f64)> {
    let pts = reference_points();
    let mut errs = Vec::with_capacity(pts.len());
    for (t, z) in pts {
        errs.push((interpolate(sim, t)? - z) / z);
    }
    let n = errs.len().max(1) as f64;
    let rms = (errs.iter().map(|e| e * e).sum::<f64>() / n).sqrt();
    let mean = errs.iter().sum::<f64>() / n;
    Some((rms, mean))
}

/// The RMS relative error that a curve through the mean of the two series would have
/// (fraction): how far apart the experiments themselves are, a floor of the front error.
pub fn reference_floor() -> f64 {
    let (ko, mm) = reference();
    let pts = reference_points();
    let errs: Vec<f64> = pts
        .iter()
        .filter_map(|&(t, z)| {
            let v: Vec<f64> = [interpolate(&ko, t), interpolate(&mm, t)]
                .into_iter()
                .flatten()
                .collect();
            (!v.is_empty()).then(|| (v.iter().sum::<f64>() / v.len() as f64 - z) / z)
        })
        .collect();
    (errs.iter().map(|e| e * e).sum::<f64>() / errs.len().max(1) as f64).sqrt()
}

/// Why a scene was judged unstable, or `None`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Health {
    /// Particles quarantined for non-finite values.
    pub non_finite: usize,
    /// Particles removed by the domain or found outside the tank at the end.
    pub leaks: usize,
    /// Largest particle speed of any substep (m/s).
    pub max_speed: f32,
    /// Speed bound (m/s).
    pub speed_bound: f32,
    /// The run was stopped early (blow-up or wall-time cap), with the reason.
    pub aborted: Option<String>,
}

impl Health {
    /// No non-finite value, no leak, speed within its bound, not aborted.
    pub fn stable(&self) -> bool {
        self.non_finite == 0
            && self.leaks == 0
            && self.max_speed.is_finite()
            && self.max_speed <= self.speed_bound
            && self.aborted.is_none()
    }

    /// What went wrong, in words ("" if stable).
    pub fn reason(&self) -> String {
        let mut out = Vec::new();
        if let Some(a) = &self.aborted {
            out.push(a.clone());
        }
        if self.non_finite > 0 {
            out.push(format!("{} non-finite", self.non_finite));
        }
        if self.leaks > 0 {
            out.push(format!("{} leaked", self.leaks));
        }
        if !(self.max_speed.is_finite() && self.max_speed <= self.speed_bound) {
            out.push(format!(
                "speed {:.3} > {:.2} m/s",
                self.max_speed, self.speed_bound
            ));
        }
        out.join(", ")
    }
}

/// Cost of a timed phase.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Cost {
    /// Wall seconds spent in `advance` (s).
    pub wall_s: f64,
    /// CPU seconds (user + system, all threads) the process spent meanwhile (s), if known.
    pub cpu_s: Option<f64>,
    /// Simulated seconds advanced (s).
    pub sim_s: f64,
    /// Substeps taken.
    pub steps: u64,
}

impl Cost {
    /// Wall seconds per simulated second.
    pub fn wall_per_sim(&self) -> f64 {
        self.wall_s / self.sim_s.max(1e-12)
    }

    /// CPU seconds per simulated second.
    pub fn cpu_per_sim(&self) -> Option<f64> {
        self.cpu_s.map(|c| c / self.sim_s.max(1e-12))
    }

    /// Milliseconds per substep.
    pub fn ms_per_step(&self) -> f64 {
        self.wall_s * 1e3 / self.steps.max(1) as f64
    }
}

/// Result of one dam-break run.
#[derive(Debug, Clone, Default)]
pub struct DamResult {
    /// Fluid particles.
    pub particles: usize,
    /// Cost of the collapse (after the gate goes; the settling is not timed): of this run, or
    /// the median of the replays' timings (see [`Replay`]).
    pub cost: Cost,
    /// Mean over the collapse of the frames' mean compression (fraction).
    pub density_err_mean: f64,
    /// Largest single-particle compression of any substep of the collapse (fraction).
    pub density_err_max: f64,
    /// RMS relative front error against the reference points (fraction), if it got that far.
    pub front_rms: Option<f64>,
    /// Mean signed relative front error (fraction; > 0: ahead of the experiments).
    pub front_bias: Option<f64>,
    /// Settled column height over width (2 for the reference).
    pub aspect: f64,
    /// Substeps whose DFSPH solve stopped at its iteration cap.
    pub solver_capped: u64,
    /// Fixed steps split by the engine's guards.
    pub fixed_splits: u64,
    /// Stability.
    pub health: Health,
}

/// Result of one resting-tank run.
#[derive(Debug, Clone, Default)]
pub struct TankResult {
    /// Fluid particles.
    pub particles: usize,
    /// Cost of the measuring window (the settled tank at rest): of this run, or the median of
    /// the replays' timings (see [`Replay`]).
    pub cost: Cost,
    /// Mean compression over the measuring window (fraction).
    pub density_err_mean: f64,
    /// Largest single-particle compression in the measuring window (fraction).
    pub density_err_max: f64,
    /// Fitted dp/dy over −ρ0 g, minus 1 (fraction).
    pub slope_err: Option<f64>,
    /// Fitted bottom pressure over ρ0 g h, minus 1 (fraction).
    pub bottom_err: Option<f64>,
    /// Mean kinetic energy per particle over the measuring window (J).
    pub ke_per_particle: f64,
    /// Kinetic energy per particle at the end minus at the start of the window (J).
    pub ke_drift: f64,
    /// RMS speed over the measuring window (m/s).
    pub rms_speed: f64,
    /// Stability.
    pub health: Health,
}

/// Settings of a run at particle radius `r`.
pub fn settings(
    solver: SolverSettings,
    time_step: TimeStepMode,
    r: f32,
    tank: Vec3,
) -> SimulationSettings {
    SimulationSettings {
        particle_radius: r,
        solver,
        time_step,
        domain: Aabb::new(Vec3::splat(-0.25), tank + Vec3::splat(0.25)),
        max_substeps: 100_000,
        ..Default::default()
    }
}

/// A closed single-layer tank. The separation-speed guard is off: the sweep measures the
/// solvers themselves, and a setting that throws particles is to show as unstable, not be
/// clamped.
fn tank_world(settings: SimulationSettings, size: Vec3) -> FluidWorld {
    let mut world = sph_test_support::tank::tank_world(settings, size);
    world.guards.max_separation_speed = f32::INFINITY;
    world
}

/// Particles outside the box [0, size] by more than `margin`, or not finite.
fn outside(world: &FluidWorld, size: Vec3, margin: f32) -> usize {
    world
        .positions()
        .iter()
        .filter(|p| {
            !(p.is_finite()
                && p.cmpge(Vec3::splat(-margin)).all()
                && p.cmple(size + Vec3::splat(margin)).all())
        })
        .count()
}

/// The speed bound of a scene whose water is `height` deep: 1.5 v_ref with v_ref = 2√(g H),
/// the dam-break front speed, as the stability suite (`crate::stability`) sets it.
pub fn speed_bound(height: f32) -> f32 {
    1.5 * 2.0 * (G * height).sqrt()
}

/// Watches frames for blow-ups and keeps the health counters.
struct Watch {
    health: Health,
    abort_speed: f32,
    deadline: Instant,
}

impl Watch {
    fn new(speed_bound: f32, wall_cap_s: f64) -> Self {
        Self {
            health: Health {
                speed_bound,
                ..Default::default()
            },
            abort_speed: 10.0 * speed_bound,
            deadline: Instant::now() + std::time::Duration::from_secs_f64(wall_cap_s),
        }
    }

    /// Records a frame; false if the run must stop.
    fn frame(&mut self, fs: &FrameStats) -> bool {
        let h = &mut self.health;
        h.non_finite += fs.non_finite;
        h.leaks += fs.removed;
        let v = if fs.max_speed.is_finite() {
            fs.max_speed
        } else {
            f32::INFINITY
        };
        h.max_speed = h.max_speed.max(v);
        if h.non_finite > 0 || h.max_speed.is_nan() || h.max_speed >= self.abort_speed {
            h.aborted = Some("blew up".into());
            return false;
        }
        if h.leaks > 0 {
            h.aborted = Some("leaked".into());
            return false;
        }
        if Instant::now() > self.deadline {
            h.aborted = Some("wall-time cap".into());
            return false;
        }
        true
    }
}

/// A timed phase that can be replayed: a copy of the world at its start and its length.
#[derive(Debug, Clone)]
pub struct Replay {
    world: FluidWorld,
    frames: usize,
}

/// One timing of a [`Replay`] (s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Wall seconds.
    pub wall_s: f64,
    /// CPU seconds of the process, if known.
    pub cpu_s: Option<f64>,
}

impl Replay {
    /// Runs the phase on a copy of the world and times it: nothing but `advance` runs in
    /// the timed loop.
    pub fn time(&self) -> Sample {
        let mut w = self.world.clone();
        let c0 = crate::system::cpu_seconds();
        let t = Instant::now();
        for _ in 0..self.frames {
            w.advance(FRAME);
        }
        let wall_s = t.elapsed().as_secs_f64();
        let cpu_s = crate::system::cpu_seconds().zip(c0).map(|(a, b)| a - b);
        Sample { wall_s, cpu_s }
    }
}

fn median(mut v: Vec<f64>) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    Some(if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    })
}

/// The cost with the medians of the samples' wall and CPU times (unchanged if there are
/// none).
pub fn median_cost(cost: Cost, samples: &[Sample]) -> Cost {
    let Some(wall_s) = median(samples.iter().map(|s| s.wall_s).collect()) else {
        return cost;
    };
    let cpu: Option<Vec<f64>> = samples.iter().map(|s| s.cpu_s).collect();
    Cost {
        wall_s,
        cpu_s: cpu.and_then(median),
        ..cost
    }
}

/// Runs the dam break at particle radius `r` and measures it; `wall_cap_s` bounds the wall
/// time. The cost in the result is this run's; if the run was not stopped early (it may still
/// be unstable), the collapse can be timed again, without measuring, from the returned copy
/// of the settled column.
pub fn dam_break(
    solver: SolverSettings,
    time_step: TimeStepMode,
    r: f32,
    wall_cap_s: f64,
) -> (DamResult, Option<Replay>) {
    let d = 2.0 * r;
    let nx = (DAM_WIDTH / d).round() as u32;
    let ny = (2.1 * nx as f32).round() as u32;
    let nz = LAYERS_Z;
    let size = Vec3::new(1.0, 0.6, ((nz - 1) as f32 + 2.0 * WALL_GAP) * d);
    let mut world = tank_world(settings(solver, time_step, r, size), size);
    let first = Vec3::splat(WALL_GAP * d);
    world.add_particles(
        lattice(first, [nx, ny, nz], d)
            .into_iter()
            .map(|p| (p, Vec3::ZERO)),
    );
    let n0 = world.len();
    let gate_x = first.x + ((nx - 1) as f32 + WALL_GAP) * d;
    let gate = world.add_boundary(gate(gate_x, size.y, size.z, nz + 1, d));
    let mut watch = Watch::new(speed_bound(ny as f32 * d), wall_cap_s);
    let mut out = DamResult {
        particles: n0,
        ..Default::default()
    };
    for _ in 0..DAM_SETTLE_FRAMES {
        let fs = world.advance(FRAME);
        if !watch.frame(&fs) {
            out.health = watch.health;
            return (out, None);
        }
    }
    world.boundaries.remove(gate);
    world
        .particles
        .velocity
        .iter_mut()
        .for_each(|v| *v = Vec3::ZERO);
    // the settled column, measured from the back wall's water edge as the test does
    let l = extent(&world, 0);
    let h = extent(&world, 1);
    out.aspect = (h / l.max(1e-6)) as f64;
    let settled = world.clone();
    let t0 = world.time();
    let steps0 = world.step_count();
    let scale = (2.0 * G as f64 / l.max(1e-6) as f64).sqrt();
    let mut curve = vec![(0.0, 1.0)];
    let (mut err_sum, mut frames) = (0.0f64, 0usize);
    let mut wall = 0.0;
    let c0 = crate::system::cpu_seconds();
    while (world.time() - t0) * scale < T_RANGE.1 + 0.1 {
        let t = Instant::now();
        let fs = world.advance(FRAME);
        wall += t.elapsed().as_secs_f64();
        out.solver_capped += fs.solver_capped as u64;
        out.fixed_splits += fs.fixed_step_splits as u64;
        err_sum += fs.last.density_error_avg as f64;
        frames += 1;
        out.density_err_max = out.density_err_max.max(fs.density_error_max_peak as f64);
        if !watch.frame(&fs) {
            break;
        }
        curve.push(((world.time() - t0) * scale, (extent(&world, 0) / l) as f64));
    }
    out.cost = Cost {
        wall_s: wall,
        // includes the front measurement between the frames: replays are timed without it
        cpu_s: crate::system::cpu_seconds().zip(c0).map(|(a, b)| a - b),
        sim_s: world.time() - t0,
        steps: world.step_count() - steps0,
    };
    out.density_err_mean = err_sum / frames.max(1) as f64;
    watch.health.leaks += outside(&world, size, r);
    out.health = watch.health;
    if out.health.stable()
        && let Some((rms, bias)) = front_error(&curve)
    {
        out.front_rms = Some(rms);
        out.front_bias = Some(bias);
    }
    let replay = out.health.aborted.is_none().then_some(Replay {
        world: settled,
        frames,
    });
    (out, replay)
}

/// Sums of a least-squares line fit.
#[derive(Default)]
struct Fit {
    n: f64,
    sx: f64,
    sy: f64,
    sxx: f64,
    sxy: f64,
}

impl Fit {
    fn add(&mut self, x: f64, y: f64) {
        self.n += 1.0;
        self.sx += x;
        self.sy += y;
        self.sxx += x * x;
        self.sxy += x * y;
    }

    /// (slope, intercept)
    fn line(&self) -> Option<(f64, f64)> {
        let den = self.n * self.sxx - self.sx * self.sx;
        (self.n >= 3.0 && den.abs() > 1e-30).then(|| {
            let slope = (self.n * self.sxy - self.sx * self.sy) / den;
            (slope, (self.sy - slope * self.sx) / self.n)
        })
    }
}

/// Runs the resting tank at particle radius `r` and measures it; `wall_cap_s` bounds the wall
/// time. The cost in the result is this run's measuring window (the tank at rest); if the run
/// was not stopped early, the window can be timed again from the returned copy of the settled
/// tank.
pub fn resting_tank(
    solver: SolverSettings,
    time_step: TimeStepMode,
    r: f32,
    wall_cap_s: f64,
) -> (TankResult, Option<Replay>) {
    resting_tank_with_layers(solver, time_step, r, wall_cap_s, TANK_LAYERS_Z)
}

/// [`resting_tank`] with `layers` particle layers in z instead of [`TANK_LAYERS_Z`].
pub fn resting_tank_with_layers(
    solver: SolverSettings,
    time_step: TimeStepMode,
    r: f32,
    wall_cap_s: f64,
    layers: u32,
) -> (TankResult, Option<Replay>) {
    let d = 2.0 * r;
    let n = (TANK_WATER / d).round() as u32;
    let nz = layers.max(1);
    // the water fills the tank's width and half its height
    let wide = ((n - 1) as f32 + 2.0 * WALL_GAP) * d;
    let size = Vec3::new(
        wide,
        2.0 * TANK_WATER,
        ((nz - 1) as f32 + 2.0 * WALL_GAP) * d,
    );
    let s = settings(solver, time_step, r, size);
    let mass = s.particle_mass() as f64;
    let mut world = tank_world(s, size);
    world.add_particles(
        lattice(Vec3::splat(WALL_GAP * d), [n, n, nz], d)
            .into_iter()
            .map(|p| (p, Vec3::ZERO)),
    );
    let np = world.len();
    let mut watch = Watch::new(speed_bound(TANK_WATER), wall_cap_s);
    let mut out = TankResult {
        particles: np,
        ..Default::default()
    };
    let settle_frames = (TANK_SETTLE_S / FRAME as f64).round() as usize;
    let measure_frames = (TANK_MEASURE_S / FRAME as f64).round() as usize;
    let (mut wall, mut steps0, mut settled, mut c0) = (0.0, 0, None, None);
    let (mut err_sum, mut ke_sum, mut ke_first, mut ke_last) = (0.0f64, 0.0f64, None, 0.0);
    let mut profile = Profile::default();
    let mut ok = true;
    for f in 0..settle_frames + measure_frames {
        if f == settle_frames {
            settled = Some(world.clone());
            steps0 = world.step_count();
            c0 = crate::system::cpu_seconds();
        }
        let t = Instant::now();
        let fs = world.advance(FRAME);
        if f >= settle_frames {
            wall += t.elapsed().as_secs_f64();
        }
        if !watch.frame(&fs) {
            ok = false;
            break;
        }
        if f < settle_frames {
            continue;
        }
        err_sum += fs.last.density_error_avg as f64;
        out.density_err_max = out.density_err_max.max(fs.density_error_max_peak as f64);
        let ke = fs.last.kinetic_energy / np as f64;
        ke_sum += ke;
        ke_first.get_or_insert(ke);
        ke_last = ke;
        profile.add(&world, size, d);
    }
    out.cost = Cost {
        wall_s: wall,
        cpu_s: crate::system::cpu_seconds().zip(c0).map(|(a, b)| a - b),
        sim_s: (world.time() - TANK_SETTLE_S).max(0.0),
        steps: world.step_count() - steps0,
    };
    watch.health.leaks += outside(&world, size, r);
    out.health = watch.health;
    if ok {
        let mf = measure_frames.max(1) as f64;
        out.density_err_mean = err_sum / mf;
        out.ke_per_particle = ke_sum / mf;
        out.ke_drift = ke_last - ke_first.unwrap_or(0.0);
        out.rms_speed = (2.0 * out.ke_per_particle / mass).sqrt();
        if let Some((slope, bottom)) = profile.ratios(s.rest_density) {
            out.slope_err = Some(slope - 1.0);
            out.bottom_err = Some(bottom - 1.0);
        }
    }
    let replay = ok.then_some(settled).flatten().map(|world| Replay {
        world,
        frames: measure_frames,
    });
    (out, replay)
}

/// The pressure profile of a settled tank against hydrostatics, as `tests/tests/hydrostatic.rs`
/// measures it, but pooled over every frame of the measuring window (a single snapshot of an
/// iterative or compressible solver's pressure is noisy): p(y) is fitted over the inner
/// columns (three spacings from the side walls; in z too if the tank is thick enough), on the layers above the wall-adjacent bottom
/// layer (which carries an artefact of the Akinci pressure mirroring) and two spacings below
/// the free surface. The fitted slope is compared with −ρ0 g and the fitted pressure at the
/// bottom layer with ρ0 g h, h from the bottom layer to the free surface (half a spacing above
/// the top layer's mean), both averaged over the frames.
#[derive(Default)]
struct Profile {
    fit: Fit,
    frames: usize,
    bottom: f64,
    surface: f64,
}

impl Profile {
    fn add(&mut self, world: &FluidWorld, size: Vec3, d: f32) {
        let pos = world.positions();
        let p = world.pressures();
        if pos.is_empty() {
            return;
        }
        let top = pos.iter().map(|x| x.y).fold(f32::MIN, f32::max);
        let bottom = pos.iter().map(|x| x.y).fold(f32::MAX, f32::min);
        let layer: Vec<f32> = pos
            .iter()
            .map(|x| x.y)
            .filter(|y| *y > top - 0.5 * d)
            .collect();
        let surface = layer.iter().sum::<f32>() / layer.len().max(1) as f32 + 0.5 * d;
        for (x, &pi) in pos.iter().zip(p) {
            let inner = x.x > 3.0 * d
                && x.x < size.x - 3.0 * d
                && (size.z < 8.0 * d || (x.z > 3.0 * d && x.z < size.z - 3.0 * d));
            if inner && x.y > bottom + 1.5 * d && x.y < surface - 2.0 * d {
                self.fit.add(x.y as f64, pi as f64);
            }
        }
        self.frames += 1;
        self.bottom += bottom as f64;
        self.surface += surface as f64;
    }

    /// (fitted slope / −ρ0 g, fitted bottom pressure / ρ0 g h)
    fn ratios(&self, rest_density: f32) -> Option<(f64, f64)> {
        let (slope, intercept) = self.fit.line()?;
        let n = self.frames.max(1) as f64;
        let (bottom, surface) = (self.bottom / n, self.surface / n);
        let rho_g = (rest_density * G) as f64;
        let fitted_bottom = intercept + slope * bottom;
        Some((-slope / rho_g, fitted_bottom / (rho_g * (surface - bottom))))
    }
}
