//! The stability suite: named hard cases, each run for every solver it applies to and measured
//! the same way.
//!
//! Every case asserts the same four things, plus its own:
//!
//! * **no NaN/Inf**: no non-finite position, velocity, density or pressure is ever seen, and
//!   the engine quarantined nothing (except where the case injects a non-finite value, which
//!   must be quarantined exactly);
//! * **no leak**: every particle is classified after every check interval as inside the
//!   containment, outside it, or neither (e.g. above a cup's rim); a particle that goes from
//!   inside straight to outside went through a wall. Leaks are counted exactly, once per
//!   particle (by its stable id);
//! * **density error and speed within the stated bounds**: the largest mean compression of any
//!   substep (from a case's `measure_from` time on, so that a deliberately over-compressed start
//!   is not counted) and the largest particle speed of any substep (from the start, but in
//!   case 11, which watches a settled state);
//! * **no panic**: a case runs under `catch_unwind`, and a panic is a failed result.
//!
//! Solvers are set up for each case's reference speed `v_ref` (the fastest flow the case's
//! physics allows, e.g. 2√(gH) for a dam-break front): the compressible solvers get a speed of
//! sound c = 10 v_ref, the usual rule that keeps density variations near 1 % (Monaghan 1994,
//! "Simulating free surface flows with SPH"; Becker & Teschner 2007): Müller 2003's gas
//! constant is k = c², WCSPH's stiffness B = ρ0 c²/γ. DFSPH runs at 0.05 % mean density error
//! and 0.1 % divergence error, at most 100 iterations each. The speed bound of every case is
//! [`SPEED_BOUND_FACTOR`] v_ref; the density bounds are [`DFSPH_DENSITY_BOUND_PCT`] and
//! [`COMPRESSIBLE_DENSITY_BOUND_PCT`].
//!
//! Every case runs with the engine's step guards at their defaults (see `sph::guards`; the
//! separation speed is 10 m/s by default), except the three that start overlapped (3b, 5, 6):
//! a scene that spawns fluid into a collider sets the separation speed to its own flow speed,
//! as a game sets a rigid body's depenetration velocity, and these set it to their v_ref. What
//! each guard did is in the notes. Fluid starts at the walls' rest gap
//! (`sph::sampling::WALL_REST_GAP`) or further, not compressed against them.

use sph::boundary::{BoundaryId, BoundaryMotion, BoundarySet, Pose};
use sph::emitter::lattice;
use sph::prelude::*;
use sph::sampling;
use sph_test_support::tank::tank_world;
use std::fmt::Write as _;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::time::Instant;

/// Gravity (m/s²).
const G: f32 = 9.81;

/// Bound on the largest mean compression of any substep for DFSPH (per cent): 20 times its
/// tolerance of 0.05 %, room for the slams, where the solve may stop at its iteration cap.
pub const DFSPH_DENSITY_BOUND_PCT: f32 = 1.0;

/// Bound on the largest mean compression of any substep for Müller 2003 and WCSPH (per cent):
/// three times the ≈ 1 % that c = 10 v_ref is chosen for.
pub const COMPRESSIBLE_DENSITY_BOUND_PCT: f32 = 3.0;

/// Speed bound of every case as a multiple of its reference speed.
pub const SPEED_BOUND_FACTOR: f32 = 2.0;

pub use sph::settings::SolverKind;

/// What the suite asks of each solver: its parameters for a flow speed, and its density
/// bound.
pub trait SuiteSolver {
    /// The solver set up for flows up to `v_ref` (m/s): speed of sound 10 v_ref for the
    /// compressible solvers, 0.05 % / 0.1 % tolerances for DFSPH.
    fn settings(self, v_ref: f32) -> SolverSettings;
    /// The density bound of this solver (per cent).
    fn density_bound_pct(self) -> f32;
}

impl SuiteSolver for SolverKind {
    fn settings(self, v_ref: f32) -> SolverSettings {
        let c = 10.0 * v_ref;
        match self {
            SolverKind::Muller2003 => SolverSettings::Muller2003 {
                gas_constant: c * c,
                negative_pressure: false,
            },
            SolverKind::Wcsph => SolverSettings::Wcsph {
                stiffness: 1000.0 * c * c / 7.0,
                exponent: 7.0,
            },
            SolverKind::Dfsph => SolverSettings::dfsph(0.05),
        }
    }

    fn density_bound_pct(self) -> f32 {
        match self {
            SolverKind::Dfsph => DFSPH_DENSITY_BOUND_PCT,
            _ => COMPRESSIBLE_DENSITY_BOUND_PCT,
        }
    }
}

/// The bounds a case is held to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    /// Largest mean compression of any substep (per cent).
    pub density_error_pct: f32,
    /// Largest particle speed (m/s).
    pub speed: f32,
}

/// What one case measured for one solver.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseResult {
    /// Case name, e.g. "1 tall dam break".
    pub case: &'static str,
    /// Solver name.
    pub solver: &'static str,
    /// True if every check held.
    pub passed: bool,
    /// Particles that went through a wall (each counted once).
    pub leaks: usize,
    /// Non-finite values seen in the state, plus particles the engine quarantined beyond those
    /// the case injected.
    pub non_finite: usize,
    /// Particles the engine quarantined (non-finite position or velocity).
    pub quarantined: usize,
    /// Largest mean compression of any measured substep (per cent).
    pub max_density_error_pct: f32,
    /// Largest single-particle compression of any measured substep (per cent).
    pub peak_density_error_pct: f32,
    /// Largest particle speed of any measured substep (m/s).
    pub max_speed: f32,
    /// The bounds.
    pub bounds: Bounds,
    /// Substeps taken.
    pub steps: u64,
    /// Simulated time (s).
    pub simulated_s: f64,
    /// Wall time (s).
    pub wall_s: f64,
    /// What failed (empty if passed).
    pub failures: Vec<String>,
    /// Case-specific measurements and the guards that acted.
    pub notes: String,
}

/// A named hard case.
pub struct Case {
    /// Name, e.g. "1 tall dam break".
    pub name: &'static str,
    /// What it does.
    pub description: &'static str,
    /// The solvers it applies to.
    pub solvers: &'static [SolverKind],
    run: fn(SolverKind) -> Outcome,
}

impl Case {
    /// Runs the case for `solver` on a thread pool of its own with one thread (the cases are
    /// small: one thread is faster than two that synchronise, and cases run side by side, see
    /// [`run_all`]); a panic becomes a failed result.
    pub fn run(&self, solver: SolverKind) -> CaseResult {
        let t0 = Instant::now();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .expect("a thread pool");
        let outcome = pool.install(|| catch_unwind(AssertUnwindSafe(|| (self.run)(solver))));
        let wall_s = t0.elapsed().as_secs_f64();
        match outcome {
            Ok(o) => o.finish(self.name, solver, wall_s),
            Err(panic) => {
                let message = panic
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_else(|| "unknown panic".into());
                CaseResult {
                    case: self.name,
                    solver: solver.name(),
                    passed: false,
                    leaks: 0,
                    non_finite: 0,
                    quarantined: 0,
                    max_density_error_pct: f32::NAN,
                    peak_density_error_pct: f32::NAN,
                    max_speed: f32::NAN,
                    bounds: Bounds {
                        density_error_pct: solver.density_bound_pct(),
                        speed: f32::NAN,
                    },
                    steps: 0,
                    simulated_s: 0.0,
                    wall_s,
                    failures: vec![format!("panicked: {message}")],
                    notes: String::new(),
                }
            }
        }
    }

    /// Runs the case for every solver it applies to.
    pub fn run_all(&self) -> Vec<CaseResult> {
        self.solvers.iter().map(|&s| self.run(s)).collect()
    }
}

/// Where a particle is relative to a case's containment.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Region {
    /// Contained.
    Inside,
    /// On the far side of a wall.
    Outside,
    /// Neither (above a cup's rim, say): crossing through here is not a leak.
    Neutral,
}

/// Watches a run: leaks, non-finite values, density error, speeds, and what the step guards did.
struct Monitor {
    v_ref: f32,
    measure_from: f64,
    /// Speed is measured from this time on (0 but in case 11, which watches a settled state).
    speed_from: f64,
    /// The containment is closed: a particle the domain or a kill volume removed got out.
    closed: bool,
    epoch: u32,
    last_seen: Vec<u32>,
    last_region: Vec<Region>,
    leaked: Vec<bool>,
    leaks: usize,
    non_finite_seen: usize,
    quarantined: usize,
    expected_quarantine: usize,
    /// A case's own density bound (per cent), where the solver's does not apply.
    density_bound_pct: Option<f32>,
    /// The particles the density is measured over, where not all of them (a case's own
    /// choice; measured from the particles' densities once per frame instead of every
    /// substep).
    density_over: Option<Box<dyn Fn(Vec3) -> bool + Send>>,
    density_avg: f32,
    density_peak: f32,
    max_speed: f32,
    window_speed: f32,
    substeps: u64,
    cfl_clamped: u64,
    splits: u64,
    viscosity_limited: u64,
    too_soft: u64,
    solver_capped: u64,
    pressure_clamped: u64,
    pressure_iterations: u64,
    removed: u64,
    emitted: u64,
    dropped: f64,
    failures: Vec<String>,
    notes: Vec<String>,
}

impl Monitor {
    fn closed(v_ref: f32) -> Self {
        Self {
            closed: true,
            ..Self::new(v_ref)
        }
    }

    fn new(v_ref: f32) -> Self {
        Self {
            v_ref,
            measure_from: 0.0,
            speed_from: 0.0,
            closed: false,
            epoch: 0,
            last_seen: Vec::new(),
            last_region: Vec::new(),
            leaked: Vec::new(),
            leaks: 0,
            non_finite_seen: 0,
            quarantined: 0,
            expected_quarantine: 0,
            density_bound_pct: None,
            density_over: None,
            density_avg: 0.0,
            density_peak: 0.0,
            max_speed: 0.0,
            window_speed: 0.0,
            substeps: 0,
            cfl_clamped: 0,
            splits: 0,
            viscosity_limited: 0,
            too_soft: 0,
            solver_capped: 0,
            pressure_clamped: 0,
            pressure_iterations: 0,
            removed: 0,
            emitted: 0,
            dropped: 0.0,
            failures: Vec::new(),
            notes: Vec::new(),
        }
    }

    /// Records a frame and classifies every particle with `region`.
    fn observe(&mut self, world: &FluidWorld, frame: &FrameStats, region: impl Fn(Vec3) -> Region) {
        self.substeps += frame.substeps as u64;
        self.cfl_clamped += frame.cfl_clamped as u64;
        self.splits += frame.fixed_step_splits as u64;
        self.viscosity_limited += frame.viscosity_limited as u64;
        self.too_soft += frame.too_soft as u64;
        self.solver_capped += frame.solver_capped as u64;
        self.pressure_clamped += frame.pressure_clamped as u64;
        self.pressure_iterations += frame.pressure_iterations as u64;
        self.removed += frame.removed as u64;
        self.emitted += frame.emitted as u64;
        self.dropped += frame.dropped;
        self.quarantined += frame.non_finite;
        self.window_speed = self.window_speed.max(frame.max_speed);
        if world.time() >= self.measure_from {
            let (avg, peak) = match &self.density_over {
                None => (frame.density_error_avg_peak, frame.density_error_max_peak),
                Some(over) => {
                    let (mut sum, mut peak, mut n) = (0.0f64, 0.0f32, 0usize);
                    for (x, rho) in world.positions().iter().zip(world.densities()) {
                        if over(*x) {
                            sum += f64::from((rho - 1.0).max(0.0));
                            peak = peak.max(rho - 1.0);
                            n += 1;
                        }
                    }
                    ((sum / n.max(1) as f64) as f32, peak)
                }
            };
            self.density_avg = self.density_avg.max(avg);
            self.density_peak = self.density_peak.max(peak);
        }
        if world.time() >= self.speed_from {
            self.max_speed = self.max_speed.max(frame.max_speed);
        }
        let p = &world.particles;
        self.non_finite_seen += p
            .position
            .iter()
            .zip(&p.velocity)
            .filter(|(x, v)| !(x.is_finite() && v.is_finite()))
            .count();
        self.non_finite_seen += world.densities().iter().filter(|d| !d.is_finite()).count();
        self.non_finite_seen += world.pressures().iter().filter(|d| !d.is_finite()).count();
        self.epoch += 1;
        for (x, &id) in p.position.iter().zip(&p.id) {
            let id = id as usize;
            if id >= self.last_region.len() {
                self.last_region.resize(id + 1, Region::Neutral);
                self.leaked.resize(id + 1, false);
                self.last_seen.resize(id + 1, 0);
            }
            self.last_seen[id] = self.epoch;
            let now = region(*x);
            if now == Region::Neutral {
                self.last_region[id] = now;
                continue;
            }
            if now == Region::Outside && self.last_region[id] == Region::Inside && !self.leaked[id]
            {
                self.leaked[id] = true;
                self.leaks += 1;
            }
            self.last_region[id] = now;
        }
        // particles gone since the last frame: in a closed container only a particle that got
        // out can meet the domain's edge (or a kill volume outside); quarantined ones are not
        // leaks
        let mut vanished = 0;
        for (id, seen) in self.last_seen.iter().enumerate() {
            if *seen + 1 == self.epoch && !self.leaked[id] {
                vanished += 1;
            }
        }
        if self.closed && vanished > frame.non_finite {
            for (id, seen) in self.last_seen.iter().enumerate() {
                if *seen + 1 == self.epoch {
                    self.leaked[id] = true;
                }
            }
            self.leaks += vanished - frame.non_finite;
        }
    }

    /// Registers the particles present before the first frame (so that a particle lost in the
    /// first frame is counted) without recording a frame.
    fn begin(&mut self, world: &FluidWorld, region: impl Fn(Vec3) -> Region) {
        self.observe(world, &FrameStats::default(), region);
    }

    /// The host removed particles on purpose: they are not leaks.
    fn host_removed(&mut self) {
        self.epoch += 1;
    }

    /// Largest speed since the last call.
    fn take_window_speed(&mut self) -> f32 {
        std::mem::take(&mut self.window_speed)
    }

    /// Stops watching these particles (stable ids) for leaks: their side of a wall is
    /// ambiguous (the wall landed on them).
    fn exempt_from_leaks(&mut self, ids: impl IntoIterator<Item = u32>) {
        for id in ids {
            if let Some(l) = self.leaked.get_mut(id as usize) {
                *l = true;
            }
        }
    }

    /// Forgets where the particles were (after the containment itself jumped).
    fn reset_regions(&mut self) {
        self.last_region
            .iter_mut()
            .for_each(|r| *r = Region::Neutral);
    }

    fn check(&mut self, ok: bool, what: impl Into<String>) {
        if !ok {
            self.failures.push(what.into());
        }
    }

    fn note(&mut self, what: impl Into<String>) {
        self.notes.push(what.into());
    }
}

/// A finished run: the monitor and the world's final counters.
struct Outcome {
    monitor: Monitor,
    steps: u64,
    simulated: f64,
}

impl Outcome {
    fn new(monitor: Monitor, world: &FluidWorld) -> Self {
        Self {
            monitor,
            steps: world.step_count(),
            simulated: world.time(),
        }
    }

    fn finish(self, case: &'static str, solver: SolverKind, wall_s: f64) -> CaseResult {
        let mut m = self.monitor;
        let bounds = Bounds {
            density_error_pct: m.density_bound_pct.unwrap_or(solver.density_bound_pct()),
            speed: SPEED_BOUND_FACTOR * m.v_ref,
        };
        let density_pct = 100.0 * m.density_avg;
        let unexpected = m.quarantined.abs_diff(m.expected_quarantine);
        let non_finite = m.non_finite_seen + unexpected;
        let mut failures = Vec::new();
        if m.leaks > 0 {
            failures.push(format!("{} particles went through a wall", m.leaks));
        }
        if m.non_finite_seen > 0 {
            failures.push(format!("{} non-finite values seen", m.non_finite_seen));
        }
        if m.quarantined != m.expected_quarantine {
            failures.push(format!(
                "{} particles quarantined, expected {}",
                m.quarantined, m.expected_quarantine
            ));
        }
        if density_pct.is_nan() || density_pct > bounds.density_error_pct {
            failures.push(format!(
                "mean density error {density_pct:.3} % > {} %",
                bounds.density_error_pct
            ));
        }
        if m.max_speed.is_nan() || m.max_speed > bounds.speed {
            failures.push(format!(
                "max speed {:.2} m/s > {:.2} m/s",
                m.max_speed, bounds.speed
            ));
        }
        failures.append(&mut m.failures);
        let mut notes = m.notes.clone();
        let guards: Vec<String> = [
            ("CFL-clamped", m.cfl_clamped as f64),
            ("fixed-step splits", m.splits as f64),
            ("viscosity-limited", m.viscosity_limited as f64),
            ("solver at its cap", m.solver_capped as f64),
            ("separation-speed clamps", m.pressure_clamped as f64),
            ("too soft (v > c/10)", m.too_soft as f64),
        ]
        .iter()
        .filter(|(_, n)| *n > 0.0)
        .map(|(what, n)| format!("{what} {n}"))
        .collect();
        if !guards.is_empty() {
            notes.push(format!("guards: {}", guards.join(", ")));
        }
        if m.dropped > 0.0 {
            notes.push(format!("{:.3} s dropped at max_substeps", m.dropped));
        }
        if m.removed > 0 {
            notes.push(format!("{} removed (domain / kill volumes)", m.removed));
        }
        if m.quarantined > 0 {
            notes.push(format!("{} quarantined", m.quarantined));
        }
        CaseResult {
            case,
            solver: solver.name(),
            passed: failures.is_empty(),
            leaks: m.leaks,
            non_finite,
            quarantined: m.quarantined,
            max_density_error_pct: density_pct,
            peak_density_error_pct: 100.0 * m.density_peak,
            max_speed: m.max_speed,
            bounds,
            steps: self.steps,
            simulated_s: self.simulated,
            wall_s,
            failures,
            notes: notes.join("; "),
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Building blocks
// ---------------------------------------------------------------------------------------------

/// Settings for particle radius `r`, the solver set up for `v_ref`, CFL stepping.
fn settings(solver: SolverKind, r: f32, v_ref: f32) -> SimulationSettings {
    SimulationSettings {
        particle_radius: r,
        solver: solver.settings(v_ref),
        ..Default::default()
    }
}

/// Adds a lattice block (spacing 2r) starting at `first`; returns how many were added.
fn add_block(world: &mut FluidWorld, first: Vec3, counts: [u32; 3], velocity: Vec3) -> usize {
    let d = world.settings().spacing();
    world.add_particles(lattice(first, counts, d).into_iter().map(|p| (p, velocity)))
}

/// The closed 30 × 30 × 14 cm tank of cases 4, 7c and 12 (r = 1 cm).
const SMALL_TANK: Vec3 = Vec3::new(0.3, 0.3, 0.14);

/// Cases 4, 7c and 12: [`SMALL_TANK`] with a resting 10 × 5 × 4 block in it (see
/// [`add_resting_block`]), set up for free fall across the tank; returns the world, its
/// monitor and the block's particle count.
fn block_in_tank(solver: SolverKind) -> (FluidWorld, Monitor, usize) {
    let v_ref = (2.0 * G * SMALL_TANK.y).sqrt();
    let mut world = tank_world(settings(solver, 0.01, v_ref), SMALL_TANK);
    let n = add_resting_block(&mut world);
    (world, Monitor::closed(v_ref), n)
}

/// Adds the 10 × 5 × 4 block at rest two spacings from the corner of the tank.
fn add_resting_block(world: &mut FluidWorld) -> usize {
    let d = world.settings().spacing();
    add_block(world, Vec3::splat(2.0 * d), [10, 5, 4], Vec3::ZERO)
}

/// Inside / outside a closed box [0, size].
fn in_box(size: Vec3) -> impl Fn(Vec3) -> Region {
    move |p| {
        if p.cmpge(Vec3::ZERO).all() && p.cmple(size).all() {
            Region::Inside
        } else {
            Region::Outside
        }
    }
}

/// A cup of boundary particles: axis y, inner floor centred at the local origin.
#[derive(Debug, Clone, Copy)]
struct CupShape {
    radius: f32,
    height: f32,
}

impl CupShape {
    /// The cup of cases 2 and 3.
    const TEST: CupShape = CupShape {
        radius: 0.1,
        height: 0.14,
    };

    /// A single layer of boundary particles on the inner surface: a wall one particle diameter
    /// thick (the sampler makes a wall thinner than a spacing a single layer).
    fn sample(&self, spacing: f32) -> Vec<Vec3> {
        sampling::cup(Vec3::ZERO, self.radius, self.height, 0.5 * spacing, spacing).expect("cup")
    }

    /// Region of a point given in the cup's frame: inside the cavity, on the far side of its
    /// wall or floor, or neutral (at or above the rim, or the band a spacing below the rim
    /// outside the wall, which water spilling over the rim passes through).
    fn region(&self, local: Vec3, spacing: f32) -> Region {
        let radial = (local.x * local.x + local.z * local.z).sqrt();
        if local.y >= self.height {
            Region::Neutral
        } else if radial < self.radius && local.y > 0.0 {
            Region::Inside
        } else if local.y < self.height - spacing {
            Region::Outside
        } else {
            Region::Neutral
        }
    }

    /// Lattice points filling the cup from 2 spacings above the floor to `fill` of its height,
    /// at least 1.5 spacings from the wall (centre to wall).
    fn fill(&self, spacing: f32, fill: f32) -> Vec<Vec3> {
        let n = (self.radius / spacing).ceil() as i32;
        let mut out = Vec::new();
        let mut y = 2.0 * spacing;
        while y <= fill * self.height {
            for i in -n..=n {
                for k in -n..=n {
                    let x = (i as f32 + 0.5) * spacing;
                    let z = (k as f32 + 0.5) * spacing;
                    if (x * x + z * z).sqrt() <= self.radius - 1.5 * spacing {
                        out.push(Vec3::new(x, y, z));
                    }
                }
            }
            y += spacing;
        }
        out
    }
}

/// Advances until `until` in frames of `frame` seconds, observing each with `region`.
fn run_until(
    world: &mut FluidWorld,
    m: &mut Monitor,
    until: f64,
    frame: f32,
    region: &impl Fn(Vec3) -> Region,
) {
    if m.epoch == 0 {
        m.begin(world, region);
    }
    while world.time() < until - 1e-9 {
        let f = world.advance(frame);
        m.observe(world, &f, region);
        if f.substeps == 0
            && f.simulated == 0.0
            && !matches!(world.settings().time_step, TimeStepMode::Fixed { .. })
        {
            m.check(false, "a frame took no substep");
            break;
        }
    }
}

/// Kinetic energy per particle (J) and centre of mass.
fn energy_and_centre(world: &FluidWorld) -> (f64, Vec3) {
    let n = world.len().max(1) as f64;
    let m = world.settings().particle_mass() as f64;
    let ke: f64 = world
        .velocities()
        .iter()
        .map(|v| 0.5 * m * v.length_squared() as f64)
        .sum();
    let c = world
        .positions()
        .iter()
        .fold(sph::glam::DVec3::ZERO, |a, p| a + p.as_dvec3())
        / n;
    (ke / n, c.as_vec3())
}

// ---------------------------------------------------------------------------------------------
// The cases
// ---------------------------------------------------------------------------------------------

/// 1: a column 0.6 m tall collapses along a 1.2 m tank and slams into the far wall.
fn tall_dam_break(solver: SolverKind) -> Outcome {
    let r = 0.015;
    let d = 2.0 * r;
    let height = 0.6;
    // Ritter's front speed 2√(gH) bounds the flow
    let v_ref = 2.0 * (G * height).sqrt();
    let size = Vec3::new(1.2, 0.8, 0.18);
    let mut world = tank_world(settings(solver, r, v_ref), size);
    let n = add_block(&mut world, Vec3::splat(2.0 * d), [6, 20, 3], Vec3::ZERO);
    let mut m = Monitor::closed(v_ref);
    let region = in_box(size);
    let mut front_hit = false;
    m.begin(&world, &region);
    while world.time() < 1.2 {
        let f = world.advance(1.0 / 240.0);
        m.observe(&world, &f, &region);
        front_hit |= world.positions().iter().any(|p| p.x > size.x - 2.0 * d);
    }
    m.check(
        world.len() == n,
        format!("{} of {n} particles left", world.len()),
    );
    m.check(front_hit, "the front never reached the far wall");
    m.note(format!("{n} particles, H = {height} m"));
    Outcome::new(m, &world)
}

/// 2: a 3 m/s stream from 0.5 m above the floor into a cup with single-layer walls.
fn stream_into_cup(solver: SolverKind) -> Outcome {
    let r = 0.01;
    let d = 2.0 * r;
    let drop = 0.5;
    let speed = 3.0;
    let v_ref = (speed * speed + 2.0 * G * drop).sqrt();
    let cup = CupShape::TEST;
    let mut s = settings(solver, r, v_ref);
    s.max_particles = 1500;
    s.domain = Aabb::new(Vec3::new(-0.5, -0.3, -0.5), Vec3::new(0.5, 0.7, 0.5));
    let mut world = FluidWorld::new(s).expect("valid settings");
    world.add_boundary(BoundarySet::new(
        "cup",
        BoundaryMotion::Static,
        cup.sample(d),
        Pose::default(),
    ));
    world.add_emitter(NozzleEmitter {
        position: Vec3::new(0.0, drop, 0.0),
        direction: Vec3::NEG_Y,
        radius: 0.02,
        speed,
        rate: None,
        enabled: true,
    });
    let mut m = Monitor::new(v_ref);
    let region = move |p: Vec3| cup.region(p, d);
    run_until(&mut world, &mut m, 0.7, 1.0 / 480.0, &region);
    let held = world
        .positions()
        .iter()
        .filter(|p| region(**p) == Region::Inside)
        .count();
    m.check(held > 100, format!("only {held} particles in the cup"));
    m.note(format!(
        "{} emitted, {held} in the cup at the end",
        world.emitters[0].emitted
    ));
    Outcome::new(m, &world)
}

/// The cup of water of cases 3a and 3b: a kinematic cup, filled, settled for 0.4 s.
struct CupOfWater {
    world: FluidWorld,
    id: BoundaryId,
    cup: CupShape,
    d: f32,
    n: usize,
}

impl CupOfWater {
    fn new(solver: SolverKind, v_ref: f32) -> Self {
        let r = 0.01;
        let d = 2.0 * r;
        let cup = CupShape::TEST;
        let mut s = settings(solver, r, v_ref);
        s.domain = Aabb::new(Vec3::new(-0.5, -0.3, -0.5), Vec3::new(2.0, 0.7, 0.5));
        let mut world = FluidWorld::new(s).expect("valid settings");
        let id = world.add_boundary(BoundarySet::new(
            "cup",
            BoundaryMotion::Kinematic,
            cup.sample(d),
            Pose::default(),
        ));
        let n = world.add_particles(cup.fill(d, 0.8).into_iter().map(|p| (p, Vec3::ZERO)));
        Self {
            world,
            id,
            cup,
            d,
            n,
        }
    }

    /// Region of a world point relative to the cup where it is now.
    fn region(&self) -> impl Fn(Vec3) -> Region + use<> {
        let pose = self.world.boundaries.get(self.id).expect("cup").pose;
        let (cup, d) = (self.cup, self.d);
        move |p: Vec3| cup.region(pose.rotation.inverse() * (p - pose.translation), d)
    }

    fn in_cup(&self) -> usize {
        let region = self.region();
        self.world
            .positions()
            .iter()
            .filter(|p| region(**p) == Region::Inside)
            .count()
    }

    fn run(&mut self, m: &mut Monitor, until: f64) {
        if m.epoch == 0 {
            m.begin(&self.world, self.region());
        }
        while self.world.time() < until - 1e-9 {
            let f = self.world.advance(1.0 / 480.0);
            let region = self.region();
            m.observe(&self.world, &f, region);
        }
    }

    fn cup_mut(&mut self) -> &mut BoundarySet {
        self.world.boundaries.get_mut(self.id).expect("cup")
    }
}

/// 3a: water in the kinematic cup; the cup starts at 2 m/s, stops dead, is teleported with its
/// water, then teleported away alone (the water is left in the air and falls).
fn jerked_cup(solver: SolverKind) -> Outcome {
    let jerk = 2.0;
    // a wall at speed u reflects water at up to 2u
    let v_ref = 2.0 * jerk;
    let mut c = CupOfWater::new(solver, v_ref);
    let mut m = Monitor::new(v_ref);
    let n = c.n;
    let mut speeds = Vec::new();
    c.run(&mut m, 0.4);
    let settled = c.in_cup();
    speeds.push(("settle", m.take_window_speed()));
    // jerk: 0 → 2 m/s in one step
    c.cup_mut().linear_velocity = Vec3::X * jerk;
    c.run(&mut m, 0.5);
    speeds.push(("jerk", m.take_window_speed()));
    // stop dead
    c.cup_mut().linear_velocity = Vec3::ZERO;
    c.run(&mut m, 0.9);
    speeds.push(("stop", m.take_window_speed()));
    let before = c.in_cup();
    // teleport cup and water together 0.3 m sideways: it must inject no energy (one frame of
    // gravity and viscosity changes the energy by well under 5 %)
    let (ke_before, _) = energy_and_centre(&c.world);
    let offset = Vec3::X * 0.3;
    c.cup_mut().pose.translation += offset;
    for p in c.world.particles.position.iter_mut() {
        *p += offset;
    }
    let f = c.world.advance(1.0 / 480.0);
    m.observe(&c.world, &f, c.region());
    let (ke_after, _) = energy_and_centre(&c.world);
    m.check(
        ke_after <= 1.05 * ke_before + 1e-9,
        format!("teleport with the water: kinetic energy {ke_before:.2e} → {ke_after:.2e} J"),
    );
    c.run(&mut m, 1.0);
    speeds.push(("teleport with water", m.take_window_speed()));
    // teleport the cup alone 0.5 m away: the water it leaves behind is not a leak
    c.cup_mut().pose.translation += Vec3::X * 0.5;
    m.reset_regions();
    c.run(&mut m, 1.3);
    speeds.push(("teleport alone", m.take_window_speed()));
    m.check(
        settled == n,
        format!(
            "{} of {n} particles left the cup while it rested",
            n - settled
        ),
    );
    let speeds: Vec<String> = speeds
        .iter()
        .map(|(what, v)| format!("{what} {v:.2}"))
        .collect();
    m.note(format!(
        "{n} particles, {before} in the cup after the stop; kinetic energy per particle across \
         the teleport with the water {ke_before:.2e} → {ke_after:.2e} J; max speed by phase \
         (m/s): {}",
        speeds.join(", ")
    ));
    Outcome::new(m, &c.world)
}

/// 3b: the kinematic cup of water teleported alone by one particle diameter: its wall lands in
/// the water. Particles the wall jumps over are outside from then on (not leaks).
fn cup_teleported_into_water(solver: SolverKind) -> Outcome {
    // nothing moves before the jump; the overlap is resolved by pressure
    let v_ref = (2.0 * G * CupShape::TEST.height).sqrt();
    let mut c = CupOfWater::new(solver, v_ref);
    c.world.guards.max_separation_speed = v_ref;
    let mut m = Monitor::new(v_ref);
    // the host puts the wall into the water: density is measured once that is resolved
    m.measure_from = 0.5;
    c.run(&mut m, 0.4);
    let before = c.in_cup();
    let d = c.d;
    c.cup_mut().pose.translation += Vec3::X * d;
    m.reset_regions();
    let jumped = c.in_cup();
    // particles the wall landed on (within half a spacing of its layer) may be pushed to
    // either side: they are not watched for leaks
    let pose = c.world.boundaries.get(c.id).expect("cup").pose;
    let radius = c.cup.radius;
    let straddling: Vec<u32> = c
        .world
        .positions()
        .iter()
        .zip(&c.world.particles.id)
        .filter(|(x, _)| {
            let local = pose.rotation.inverse() * (**x - pose.translation);
            let radial = (local.x * local.x + local.z * local.z).sqrt();
            (radial - radius).abs() < 0.5 * d
        })
        .map(|(_, id)| *id)
        .collect();
    m.exempt_from_leaks(straddling.iter().copied());
    c.run(&mut m, 0.8);
    let after = c.in_cup();
    m.check(after > 0, "the cup lost all its water");
    m.note(format!(
        "{} particles; in the cup: {before} before, {jumped} right after the jump ({} in the \
         wall, not watched for leaks), {after} at the end; density measured from 0.5 s",
        c.n,
        straddling.len()
    ));
    Outcome::new(m, &c.world)
}

/// 4: a closed box whose gravity flips by 180° every 0.2 s for 5 s.
fn gravity_flips(solver: SolverKind) -> Outcome {
    let (mut world, mut m, n) = block_in_tank(solver);
    let region = in_box(SMALL_TANK);
    let mut flips = 0;
    while world.time() < 5.0 - 1e-9 {
        let next = (flips + 1) as f64 * 0.2;
        run_until(&mut world, &mut m, next.min(5.0), 1.0 / 240.0, &region);
        let mut s = *world.settings();
        s.gravity = -s.gravity;
        world.set_settings(s).expect("valid settings");
        flips += 1;
    }
    m.check(
        world.len() == n,
        format!("{} of {n} particles left", world.len()),
    );
    m.note(format!("{n} particles, {flips} flips"));
    Outcome::new(m, &world)
}

/// 5: a block of fluid spawned overlapping a sphere of boundary particles.
fn spawn_overlapping(solver: SolverKind) -> Outcome {
    let r = 0.01;
    let d = 2.0 * r;
    let size = Vec3::new(0.4, 0.36, 0.24);
    let v_ref = (2.0 * G * 0.2).sqrt();
    let mut world = tank_world(settings(solver, r, v_ref), size);
    world.guards.max_separation_speed = v_ref;
    let centre = Vec3::new(0.2, 0.12, 0.12);
    let radius = 0.07;
    let sphere = sampling::sphere_surface(centre, radius, d).expect("sphere");
    world.add_boundary(BoundarySet::new(
        "ball",
        BoundaryMotion::Static,
        sphere,
        Pose::default(),
    ));
    let n = add_block(&mut world, Vec3::splat(2.0 * d), [16, 10, 8], Vec3::ZERO);
    let overlapping = world
        .positions()
        .iter()
        .filter(|p| ((**p - centre).length() - radius).abs() < d)
        .count();
    let trapped = world
        .positions()
        .iter()
        .filter(|p| (**p - centre).length() < radius - d)
        .count();
    let mut m = Monitor::closed(v_ref);
    // the overlap is the set-up: density is measured once it has been resolved, and over the
    // fluid outside the ball: the ball is a closed shell, and the fluid spawned inside it
    // (the lattice put ~180 particles where ~115 fit at rest density, a spacing from the
    // shell) can only reach rest density by going through the shell
    m.measure_from = 0.3;
    m.density_over = Some(Box::new(move |p: Vec3| (p - centre).length() > radius));
    let region = in_box(size);
    run_until(&mut world, &mut m, 1.0, 1.0 / 240.0, &region);
    m.check(
        world.len() == n,
        format!("{} of {n} particles left", world.len()),
    );
    let inside_after = world
        .positions()
        .iter()
        .filter(|p| (**p - centre).length() < radius - d)
        .count();
    let (shut_in, shut_in_compression) = world
        .positions()
        .iter()
        .zip(world.densities())
        .filter(|(p, _)| (**p - centre).length() <= radius)
        .fold((0usize, 0.0f32), |(n, e), (_, rho)| {
            (n + 1, e + (rho - 1.0).max(0.0))
        });
    m.note(format!(
        "{n} particles, {overlapping} within a diameter of the ball's surface at the start, \
         {trapped} more than a diameter inside it ({inside_after} at the end); density \
         measured from 0.3 s over the fluid outside the ball; at the end {shut_in} particles \
         are shut in the ball at a mean compression of {:.1} %",
        100.0 * shut_in_compression / shut_in.max(1) as f32
    ));
    Outcome::new(m, &world)
}

/// 6: a thousand particles at one point in a closed box.
fn thousand_at_a_point(solver: SolverKind) -> Outcome {
    let r = 0.01;
    let size = Vec3::new(0.4, 0.4, 0.4);
    let v_ref = (2.0 * G * size.y).sqrt();
    let mut world = tank_world(settings(solver, r, v_ref), size);
    world.guards.max_separation_speed = v_ref;
    let p = Vec3::new(0.2, 0.2, 0.2);
    let n = world.add_particles((0..1000).map(|_| (p, Vec3::ZERO)));
    let mut m = Monitor::closed(v_ref);
    m.measure_from = 0.5;
    let region = in_box(size);
    run_until(&mut world, &mut m, 1.5, 1.0 / 240.0, &region);
    m.check(
        world.len() == n,
        format!("{} of {n} particles left", world.len()),
    );
    m.note("density measured from 0.5 s");
    Outcome::new(m, &world)
}

/// 7a: one particle falls into a box.
fn one_particle(solver: SolverKind) -> Outcome {
    let r = 0.01;
    let size = Vec3::splat(0.2);
    let v_ref = (2.0 * G * size.y).sqrt();
    let mut world = tank_world(settings(solver, r, v_ref), size);
    world.add_particle(Vec3::new(0.1, 0.15, 0.1), Vec3::ZERO);
    let mut m = Monitor::closed(v_ref);
    if solver != SolverKind::Dfsph {
        // a lone particle meeting a wall at v stores its kinetic energy as compression:
        // ½ v² = ½ c² e², so e = v/c = 1/10 at v_ref (c = 10 v_ref); the mean over one
        // particle is that particle's compression
        m.density_bound_pct = Some(100.0 * SPEED_BOUND_FACTOR * v_ref / (10.0 * v_ref));
    }
    run_until(&mut world, &mut m, 1.0, 1.0 / 240.0, &in_box(size));
    m.check(world.len() == 1, format!("{} particles left", world.len()));
    if let Some(p) = world.positions().first() {
        m.note(format!("rests at y = {:.4} m", p.y));
    }
    Outcome::new(m, &world)
}

/// 7b: a box and no particles.
fn no_particles(solver: SolverKind) -> Outcome {
    let size = Vec3::splat(0.2);
    let mut world = tank_world(settings(solver, 0.01, 1.0), size);
    let mut m = Monitor::closed(1.0);
    run_until(&mut world, &mut m, 0.5, 1.0 / 60.0, &in_box(size));
    m.check(world.is_empty(), "particles appeared");
    m.check(m.substeps > 0, "no substeps");
    let last = *world.last_stats();
    m.check(
        last.density_error_avg == 0.0 && last.max_speed == 0.0 && last.kinetic_energy == 0.0,
        format!("empty world reports {last:?}"),
    );
    Outcome::new(m, &world)
}

/// 7c: all particles removed mid-run, once by the host and once by a kill volume.
fn all_removed(solver: SolverKind) -> Outcome {
    let (mut world, mut m, n) = block_in_tank(solver);
    let region = in_box(SMALL_TANK);
    run_until(&mut world, &mut m, 0.3, 1.0 / 240.0, &region);
    world.clear_fluid();
    m.host_removed();
    run_until(&mut world, &mut m, 0.4, 1.0 / 240.0, &region);
    m.check(world.is_empty(), "clear_fluid left particles");
    let again = add_resting_block(&mut world);
    run_until(&mut world, &mut m, 0.7, 1.0 / 240.0, &region);
    world.kill_volumes.push(KillVolume {
        region: Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0)),
    });
    // the kill volume covers the box: its removals are not leaks
    m.closed = false;
    let removed_before = m.removed;
    run_until(&mut world, &mut m, 0.8, 1.0 / 240.0, &region);
    let killed = (m.removed - removed_before) as usize;
    m.check(world.is_empty(), "the kill volume left particles");
    m.check(
        killed == again,
        format!("the kill volume removed {killed} of {again}"),
    );
    m.check(m.removed as usize == again, "removed at other times");
    m.note(format!("{n} cleared by the host, {again} by a kill volume"));
    Outcome::new(m, &world)
}

/// 7d: particles added mid-run: a block at 5 m/s into a resting one. The first substep after
/// the addition must already respect the new speed (CFL).
fn added_mid_run(solver: SolverKind) -> Outcome {
    let r = 0.01;
    let d = 2.0 * r;
    let size = Vec3::new(0.3, 0.4, 0.14);
    let speed = 5.0;
    let v_ref = (speed * speed + 2.0 * G * size.y).sqrt();
    let mut world = tank_world(settings(solver, r, v_ref), size);
    let region = in_box(size);
    let mut m = Monitor::closed(v_ref);
    let n = add_block(&mut world, Vec3::splat(2.0 * d), [10, 4, 4], Vec3::ZERO);
    run_until(&mut world, &mut m, 0.4, 1.0 / 240.0, &region);
    let added = add_block(
        &mut world,
        Vec3::new(2.0 * d, 0.25, 2.0 * d),
        [10, 3, 4],
        Vec3::NEG_Y * speed,
    );
    // one frame of exactly one CFL step's worth of the old state
    let f = world.advance(1.0 / 240.0);
    m.observe(&world, &f, &region);
    let cfl = match world.settings().time_step {
        TimeStepMode::Cfl { cfl, .. } => cfl,
        TimeStepMode::Fixed { .. } => 1.0,
    };
    let allowed = cfl * d / speed;
    m.check(
        f.dt_max <= allowed * 1.0001,
        format!(
            "first substep after adding {speed} m/s particles was {:.2e} s > CFL {allowed:.2e} s",
            f.dt_max
        ),
    );
    run_until(&mut world, &mut m, 1.0, 1.0 / 240.0, &region);
    m.check(
        world.len() == n + added,
        format!("{} of {} particles left", world.len(), n + added),
    );
    m.note(format!(
        "{n} resting + {added} added at {speed} m/s; first substep {:.2e} s (CFL bound {allowed:.2e} s)",
        f.dt_max
    ));
    Outcome::new(m, &world)
}

/// A resting block in a box for the step-guard cases.
fn guard_world(solver: SolverSettings, time_step: TimeStepMode) -> (FluidWorld, Vec3, usize) {
    let r = 0.01;
    let d = 2.0 * r;
    let size = SMALL_TANK;
    let s = SimulationSettings {
        particle_radius: r,
        solver,
        time_step,
        ..Default::default()
    };
    let mut world = tank_world(s, size);
    let n = add_block(
        &mut world,
        Vec3::splat(2.0 * d),
        [6, 6, 4],
        Vec3::new(1.0, 0.0, 0.0),
    );
    (world, size, n)
}

/// 8a: fixed steps of 0.1 s, far beyond every bound: each is split, and the splits are reported.
fn dt_far_beyond(solver: SolverKind) -> Outcome {
    let size_y = 0.3;
    let v_ref = (1.0 + 2.0 * G * size_y).sqrt();
    let (mut world, size, n) = guard_world(solver.settings(v_ref), TimeStepMode::Fixed { dt: 0.1 });
    let mut m = Monitor::closed(v_ref);
    let region = in_box(size);
    let mut fixed_steps = 0u64;
    m.begin(&world, &region);
    while world.time() < 1.0 - 1e-9 {
        let before = world.time();
        let f = world.advance(0.1);
        m.observe(&world, &f, &region);
        if world.time() > before {
            fixed_steps += 1;
        }
    }
    m.check(
        m.splits == fixed_steps,
        format!("{} of {fixed_steps} fixed steps split", m.splits),
    );
    m.check(
        world.len() == n,
        format!("{} of {n} particles left", world.len()),
    );
    m.note(format!(
        "{fixed_steps} fixed steps of 0.1 s in {} substeps",
        m.substeps
    ));
    Outcome::new(m, &world)
}

/// 8b: the solver's stiffness far beyond the stable range for the CFL bounds: a speed of sound
/// 100 times the rule (10⁴ × the stiffness) for Müller 2003 and WCSPH, so that the CFL wants
/// steps below dt_min (clamped, reported); DFSPH, which has no stiffness, with a tolerance it
/// cannot reach (10⁻⁶ %) in 5 iterations (capped, reported).
fn stiffness_far_beyond(solver: SolverKind) -> Outcome {
    let size_y = 0.3;
    let v_ref = (1.0 + 2.0 * G * size_y).sqrt();
    let solver_settings = match solver.settings(v_ref) {
        SolverSettings::Muller2003 {
            gas_constant,
            negative_pressure,
        } => SolverSettings::Muller2003 {
            gas_constant: gas_constant * 1.0e4,
            negative_pressure,
        },
        SolverSettings::Wcsph {
            stiffness,
            exponent,
        } => SolverSettings::Wcsph {
            stiffness: stiffness * 1.0e4,
            exponent,
        },
        SolverSettings::Dfsph { .. } => SolverSettings::Dfsph {
            max_density_error_pct: 1.0e-6,
            min_iterations: 2,
            max_iterations: 5,
            divergence_solve: true,
            max_divergence_error_pct: 1.0e-6,
            max_divergence_iterations: 5,
            warm_start: true,
        },
    };
    let (mut world, size, n) = guard_world(
        solver_settings,
        TimeStepMode::Cfl {
            cfl: 0.4,
            dt_min: 1.0e-5,
            dt_max: 5.0e-3,
        },
    );
    let mut m = Monitor::closed(v_ref);
    let region = in_box(size);
    run_until(&mut world, &mut m, 0.25, 1.0 / 240.0, &region);
    match solver {
        SolverKind::Dfsph => {
            m.check(
                m.solver_capped > 0,
                "no substep reported at the iteration cap",
            );
            m.check(
                m.pressure_iterations <= 5 * m.substeps,
                format!(
                    "{} density iterations in {} substeps: more than the cap of 5",
                    m.pressure_iterations, m.substeps
                ),
            );
            m.note(format!(
                "{} of {} substeps at the cap of 5 iterations",
                m.solver_capped, m.substeps
            ));
        }
        _ => m.check(
            m.cfl_clamped == m.substeps,
            format!(
                "{} of {} substeps reported clamped",
                m.cfl_clamped, m.substeps
            ),
        ),
    }
    m.check(
        world.len() == n,
        format!("{} of {n} particles left", world.len()),
    );
    Outcome::new(m, &world)
}

/// 9: an emitter into a closed box at its budget for two minutes of simulated time.
fn emitter_at_budget(solver: SolverKind) -> Outcome {
    let r = 0.03;
    let budget = 60;
    let size = Vec3::new(0.36, 0.36, 0.36);
    let speed = 0.5;
    let v_ref = (speed * speed + 2.0 * G * size.y).sqrt();
    let mut s = settings(solver, r, v_ref);
    s.max_particles = budget;
    let mut world = tank_world(s, size);
    world.add_emitter(NozzleEmitter {
        position: Vec3::new(0.18, 0.25, 0.18),
        direction: Vec3::NEG_Y,
        radius: 0.06,
        speed,
        rate: None,
        enabled: true,
    });
    let mut m = Monitor::closed(v_ref);
    let region = in_box(size);
    let mut most = 0;
    let mut full_at = None;
    m.begin(&world, &region);
    while world.time() < 120.0 - 1e-9 {
        let f = world.advance(1.0 / 60.0);
        m.observe(&world, &f, &region);
        most = most.max(world.len());
        if full_at.is_none() && world.len() == budget {
            full_at = Some(world.time());
        }
    }
    m.check(
        most <= budget,
        format!("{most} particles > budget {budget}"),
    );
    m.check(
        world.len() == budget,
        format!("{} particles at the end", world.len()),
    );
    m.check(
        world.emitters[0].emitted as usize == budget,
        format!("emitted {}", world.emitters[0].emitted),
    );
    m.check(world.budget_left() == 0, "budget left at the end");
    m.note(format!(
        "budget {budget} reached at {:.2} s, held to 120 s; most seen {most}",
        full_at.unwrap_or(f64::NAN)
    ));
    Outcome::new(m, &world)
}

/// 10: a stream onto a plate in an open scene; the water runs off and is recycled by a kill
/// volume (one side) and the domain (the other). The particle arrays stop growing.
fn open_scene_recycles(solver: SolverKind) -> Outcome {
    let r = 0.02;
    let d = 2.0 * r;
    let budget = 300;
    let drop = 0.3;
    let speed = 1.0;
    let v_ref = (speed * speed + 2.0 * G * (drop + 0.5)).sqrt();
    let mut s = settings(solver, r, v_ref);
    s.max_particles = budget;
    s.domain = Aabb::new(Vec3::new(-1.0, -0.5, -1.0), Vec3::new(1.0, 1.0, 1.0));
    let mut world = FluidWorld::new(s).expect("valid settings");
    let plate = sampling::box_surface(
        Vec3::new(-0.15, -0.04, -0.15),
        Vec3::new(0.15, 0.0, 0.15),
        d,
    )
    .expect("plate");
    world.add_boundary(BoundarySet::new(
        "plate",
        BoundaryMotion::Static,
        plate,
        Pose::default(),
    ));
    world.kill_volumes.push(KillVolume {
        region: Aabb::new(Vec3::new(-1.0, -0.4, -1.0), Vec3::new(0.0, -0.3, 1.0)),
    });
    world.add_emitter(NozzleEmitter {
        position: Vec3::new(0.05, drop, 0.0),
        direction: Vec3::NEG_Y,
        radius: 0.04,
        speed,
        rate: None,
        enabled: true,
    });
    let mut m = Monitor::new(v_ref);
    // the plate is a solid: a particle inside it went through its surface
    let region = |p: Vec3| {
        if p.x.abs() < 0.15 - 1e-4 && p.z.abs() < 0.15 - 1e-4 && p.y < -1e-4 && p.y > -0.04 + 1e-4 {
            Region::Outside
        } else if p.y > 0.0 {
            Region::Inside
        } else {
            Region::Neutral
        }
    };
    run_until(&mut world, &mut m, 1.0, 1.0 / 120.0, &region);
    let capacity = |w: &FluidWorld| {
        let p = &w.particles;
        [
            p.position.capacity(),
            p.velocity.capacity(),
            p.pressure_kappa.capacity(),
            p.divergence_kappa.capacity(),
            p.id.capacity(),
        ]
    };
    // arrays swap buffers with their scratch when sorted, so the capacity of one array may
    // alternate between two buffers: bounded means the largest seen does not grow
    let largest = |w: &FluidWorld| capacity(w).into_iter().max().unwrap_or(0);
    let mut warm = 0;
    while world.time() < 4.0 - 1e-9 {
        let f = world.advance(1.0 / 120.0);
        m.observe(&world, &f, region);
        warm = warm.max(largest(&world));
    }
    let removed_warm = m.removed;
    let mut most = 0;
    let mut later = 0;
    while world.time() < 10.0 - 1e-9 {
        let f = world.advance(1.0 / 120.0);
        m.observe(&world, &f, region);
        most = most.max(world.len());
        later = later.max(largest(&world));
    }
    m.check(
        later <= warm,
        format!("array capacity grew from {warm} (warm-up) to {later}"),
    );
    m.check(
        most <= budget,
        format!("{most} particles > budget {budget}"),
    );
    let emitted = world.emitters[0].emitted;
    m.check(
        emitted == world.len() as u64 + m.removed,
        format!(
            "emitted {emitted} ≠ {} present + {} removed",
            world.len(),
            m.removed
        ),
    );
    m.check(
        m.removed >= 2 * budget as u64,
        format!("only {} removed: not recycled", m.removed),
    );
    m.check(
        m.removed > removed_warm,
        "nothing was recycled after the warm-up",
    );
    m.note(format!(
        "{emitted} emitted through a budget of {budget}, {} recycled; largest array capacity \
         {warm} in 1–4 s, {later} in 4–10 s",
        m.removed
    ));
    Outcome::new(m, &world)
}

/// 11: resting water for 100 000 fixed steps: kinetic energy near zero, no drift, no creep.
fn resting_100k_steps(solver: SolverKind) -> Outcome {
    let r = 0.01;
    let d = 2.0 * r;
    // 4 × 4 columns, 4 layers deep (8 cm), the outer ones at the walls' rest gap
    let gap = sampling::WALL_REST_GAP * d;
    let width = 3.0 * d + 2.0 * gap;
    let size = Vec3::new(width, 8.0 * d, width);
    let depth = 4.0 * d;
    let v_ref = (2.0 * G * depth).sqrt();
    let dt = 1.0e-3;
    let s = SimulationSettings {
        time_step: TimeStepMode::Fixed { dt },
        ..settings(solver, r, v_ref)
    };
    let mut world = tank_world(s, size);
    let n = add_block(&mut world, Vec3::splat(gap), [4, 4, 4], Vec3::ZERO);
    let mut m = Monitor::closed(v_ref);
    let region = in_box(size);
    // settle 10 s, then watch the remaining 90 000 steps
    let steps = 100_000u64;
    let settle = 10_000u64;
    m.measure_from = settle as f64 * dt as f64 - 1e-6;
    m.speed_from = m.measure_from;
    m.begin(&world, &region);
    while world.step_count() < settle {
        let f = world.advance(dt);
        m.observe(&world, &f, &region);
    }
    let (_, c0) = energy_and_centre(&world);
    let (mut ke_max, mut drift_max) = (0.0f64, 0.0f32);
    let mut checked = 0u64;
    while world.step_count() < steps {
        let f = world.advance(dt);
        checked += 1;
        if checked.is_multiple_of(50) {
            m.observe(&world, &f, &region);
            let (ke, c) = energy_and_centre(&world);
            ke_max = ke_max.max(ke);
            drift_max = drift_max.max((c - c0).length());
        } else {
            m.observe(&world, &f, |_| Region::Neutral);
        }
    }
    // bounds: a particle of mass m at speed 1 cm/s has ½ m (0.01)² J; the centre of mass may
    // move by at most 1 % of a spacing over the last 90 s
    let mass = world.settings().particle_mass() as f64;
    let ke_bound = 0.5 * mass * 0.01f64.powi(2);
    let drift_bound = 0.01 * d;
    m.check(
        ke_max <= ke_bound,
        format!("kinetic energy per particle {ke_max:.2e} J > {ke_bound:.2e} J"),
    );
    m.check(
        drift_max <= drift_bound,
        format!("centre of mass drifted {drift_max:.2e} m > {drift_bound:.2e} m"),
    );
    m.check(
        world.len() == n,
        format!("{} of {n} particles left", world.len()),
    );
    m.check(world.step_count() == steps, "step count");
    m.note(format!(
        "{n} particles, {steps} steps of {dt} s; after 10 s: KE/particle ≤ {ke_max:.2e} J \
         (bound {ke_bound:.1e}), centre-of-mass drift ≤ {drift_max:.2e} m (bound {drift_bound:.0e})"
    ));
    Outcome::new(m, &world)
}

/// 12: a NaN velocity, then an infinite position, injected into single particles: each is
/// quarantined and reported, the rest go on.
fn non_finite_injected(solver: SolverKind) -> Outcome {
    let (mut world, mut m, n) = block_in_tank(solver);
    let region = in_box(SMALL_TANK);
    run_until(&mut world, &mut m, 0.3, 1.0 / 240.0, &region);
    world.particles.velocity[17] = Vec3::new(f32::NAN, 0.0, 0.0);
    let f = world.advance(1.0 / 240.0);
    m.observe(&world, &f, &region);
    m.check(
        f.non_finite == 1 && world.len() == n - 1,
        format!(
            "NaN velocity: {} quarantined, {} of {n} left",
            f.non_finite,
            world.len()
        ),
    );
    run_until(&mut world, &mut m, 0.5, 1.0 / 240.0, &region);
    world.particles.position[3].y = f32::INFINITY;
    let f = world.advance(1.0 / 240.0);
    m.observe(&world, &f, &region);
    m.check(
        f.non_finite == 1 && world.len() == n - 2,
        format!(
            "infinite position: {} quarantined, {} of {n} left",
            f.non_finite,
            world.len()
        ),
    );
    m.expected_quarantine = 2;
    run_until(&mut world, &mut m, 1.0, 1.0 / 240.0, &region);
    m.check(world.len() == n - 2, format!("{} of {n} left", world.len()));
    m.note(format!("{n} particles, 2 injected"));
    Outcome::new(m, &world)
}

/// Every case, in order.
pub fn cases() -> Vec<Case> {
    use SolverKind::*;
    const ALL: &[SolverKind] = &[Muller2003, Wcsph, Dfsph];
    vec![
        Case {
            name: "1 tall dam break",
            description: "a 0.6 m column collapses along a 1.2 m tank into the far wall",
            solvers: ALL,
            run: tall_dam_break,
        },
        Case {
            name: "2 stream into cup",
            description: "3 m/s from 0.5 m into a cup whose wall is one particle thick",
            solvers: ALL,
            run: stream_into_cup,
        },
        Case {
            name: "3a jerked cup",
            description: "kinematic cup of water: 0 → 2 m/s in one step, dead stop, teleported \
                          with its water, teleported away alone",
            solvers: ALL,
            run: jerked_cup,
        },
        Case {
            name: "3b cup teleported into water",
            description: "the cup of water teleported alone by one particle diameter: its wall \
                          lands in the water",
            solvers: ALL,
            run: cup_teleported_into_water,
        },
        Case {
            name: "4 gravity flips",
            description: "closed box, gravity turned 180° every 0.2 s for 5 s",
            solvers: ALL,
            run: gravity_flips,
        },
        Case {
            name: "5 spawned overlapping",
            description: "a block spawned through a sphere of boundary particles",
            solvers: ALL,
            run: spawn_overlapping,
        },
        Case {
            name: "6 thousand at a point",
            description: "1000 particles at one point in a closed box",
            solvers: ALL,
            run: thousand_at_a_point,
        },
        Case {
            name: "7a one particle",
            description: "a single particle falls into a box",
            solvers: ALL,
            run: one_particle,
        },
        Case {
            name: "7b no particles",
            description: "a box and no fluid",
            solvers: ALL,
            run: no_particles,
        },
        Case {
            name: "7c all removed",
            description: "all particles removed mid-run (by the host, then by a kill volume)",
            solvers: ALL,
            run: all_removed,
        },
        Case {
            name: "7d added mid-run",
            description: "a block at 5 m/s added to a resting one; CFL on the first substep",
            solvers: ALL,
            run: added_mid_run,
        },
        Case {
            name: "8a dt far beyond",
            description: "fixed steps of 0.1 s: split and reported",
            solvers: ALL,
            run: dt_far_beyond,
        },
        Case {
            name: "8b stiffness far beyond",
            description: "10⁴ × stiffness (CFL clamped at dt_min, reported); DFSPH: \
                          unreachable tolerance (iterations capped, reported)",
            solvers: ALL,
            run: stiffness_far_beyond,
        },
        Case {
            name: "9 emitter at budget",
            description: "an emitter into a box at its budget for 120 s simulated",
            solvers: ALL,
            run: emitter_at_budget,
        },
        Case {
            name: "10 open scene recycles",
            description: "a stream runs off a plate; kill volume and domain recycle; arrays \
                          stop growing",
            solvers: ALL,
            run: open_scene_recycles,
        },
        Case {
            name: "11 resting 100k steps",
            description: "64 particles at rest for 100 000 steps of 1 ms; from 10 s on: kinetic energy, centre-of-mass drift",
            solvers: ALL,
            run: resting_100k_steps,
        },
        Case {
            name: "12 non-finite injected",
            description: "a NaN velocity and an infinite position injected: quarantined, \
                          reported",
            solvers: ALL,
            run: non_finite_injected,
        },
    ]
}

/// The case named `name` (its full name, or the number before the first space).
pub fn case(name: &str) -> Option<Case> {
    cases()
        .into_iter()
        .find(|c| c.name == name || c.name.split(' ').next() == Some(name))
}

/// Runs `cases` for every solver they apply to, `jobs` runs at a time (each on one thread);
/// `progress` sees each result as it comes. Results are in case and solver order.
pub fn run_all(
    cases: &[Case],
    jobs: usize,
    progress: impl Fn(&CaseResult) + Sync,
) -> Vec<CaseResult> {
    let runs: Vec<(&Case, SolverKind)> = cases
        .iter()
        .flat_map(|c| c.solvers.iter().map(move |&s| (c, s)))
        .collect();
    let next = std::sync::atomic::AtomicUsize::new(0);
    let results = std::sync::Mutex::new(vec![None; runs.len()]);
    std::thread::scope(|scope| {
        for _ in 0..jobs.max(1) {
            scope.spawn(|| {
                loop {
                    let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    let Some((case, solver)) = runs.get(k) else {
                        break;
                    };
                    let r = case.run(*solver);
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

/// The results as a Markdown document (the content of `docs/stability.md`).
pub fn markdown(results: &[CaseResult], machine: &str, total_wall_s: f64) -> String {
    let mut s = String::new();
    let passed = results.iter().filter(|r| r.passed).count();
    let _ = writeln!(s, "# Stability suite\n");
    let _ = writeln!(
        s,
        "Generated by `cargo run --release -p sph_cli --bin sph -- stability --markdown \
         docs/stability.md` on {machine}; {passed} of {} runs passed, {total_wall_s:.0} s wall \
         time. The same cases run as `cargo test --release -p integration_tests --test \
         stability`. The cases and how they are measured are described in \
         `crates/sph_cli/src/stability.rs`.\n",
        results.len()
    );
    let _ = writeln!(
        s,
        "Every run checks: no NaN/Inf (nothing non-finite in the state, nothing quarantined \
         but what a case injects), no particle through a wall (counted once per particle), the \
         largest mean compression of any substep within the solver's bound \
         ({DFSPH_DENSITY_BOUND_PCT} % for DFSPH at a 0.05 % tolerance, \
         {COMPRESSIBLE_DENSITY_BOUND_PCT} % for Müller 2003 and WCSPH with c = 10 v_ref), the \
         largest speed within {SPEED_BOUND_FACTOR} v_ref, no panic, and the case's own checks. \
         The compressible solvers' speed of sound is c = 10 v_ref (Monaghan 1994). The \
         engine's separation-speed guard (`sph::guards`: the pressure solve may not make a \
         particle faster than `max_separation_speed`) is at its default, 10 m/s, and set to \
         v_ref in the cases that start overlapped (3b, 5, 6).\n"
    );
    let _ = writeln!(
        s,
        "| case | solver | result | leaks | non-finite | max mean density error | peak particle \
         compression | max speed (bound) | steps | wall | notes |"
    );
    let _ = writeln!(
        s,
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"
    );
    for r in results {
        let result = if r.passed {
            "pass".to_string()
        } else {
            format!("**FAIL**: {}", r.failures.join("; "))
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {:.3} % (≤ {} %) | {:.1} % | {:.2} m/s (≤ {:.2}) | {} | \
             {:.1} s | {} |",
            r.case,
            r.solver,
            result,
            r.leaks,
            r.non_finite,
            r.max_density_error_pct,
            r.bounds.density_error_pct,
            r.peak_density_error_pct,
            r.max_speed,
            r.bounds.speed,
            r.steps,
            r.wall_s,
            r.notes.replace('|', "/"),
        );
    }
    let failed: Vec<&CaseResult> = results.iter().filter(|r| !r.passed).collect();
    if !failed.is_empty() {
        let _ = writeln!(s, "\n## Runs that do not pass\n");
        let _ = writeln!(
            s,
            "These are listed as known failures in `tests/tests/stability.rs`: there the test \
             asserts that they do not panic and stay finite, and that they still fail (a fix \
             makes the test ask for the entry to be removed). The bounds were not widened for \
             them.\n"
        );
        for r in &failed {
            let _ = writeln!(
                s,
                "- **{} / {}**: {}.",
                r.case,
                r.solver,
                r.failures.join("; ")
            );
        }
        if failed
            .iter()
            .any(|r| r.case.starts_with("11 ") && r.solver == SolverKind::Muller2003.name())
        {
            let _ = writeln!(
                s,
                "\nWhy Müller 2003 does not rest (case 11): its pressure force between fluid \
                 particles, V (p_i + p_j) / (2 ρ0 ρ̂_i ρ̂_j) ∇W (eq. 10 of the paper), is not the \
                 variational form V (p_i/ρ̂_i² + p_j/ρ̂_j²) / ρ0 ∇W and does not conserve energy. \
                 Where neighbours' densities differ, as at a free surface, the pair force carries \
                 the particle's own 1/ρ̂_i (a surface particle with p_i = 0 is pushed by \
                 p_j / (2 ρ̂_i ρ̂_j), in the symmetric form by p_j / ρ̂_j²): the forces are not the \
                 gradient of an energy, so they can do net work over an oscillation, and here \
                 they do. \
                 `tests/tests/muller_force_form.rs` isolates it: WCSPH with the same linear \
                 equation of state, clamp, walls, time step and viscosity (0.001 m²/s) settles \
                 the same block to 1e-9 J per particle, Müller 2003 keeps it at up to 2e-3 J \
                 (0.8 m/s rms). The report's solver is kept as the report wrote it; use WCSPH or DFSPH \
                 for water that must come to rest."
            );
        }
    }
    let _ = writeln!(
        s,
        "\nMüller 2003 runs with negative pressures clamped to zero \
         (`negative_pressure: false`); with the paper's negative pressures the particles clump \
         (tensile instability) and the first cases already exceed both bounds.\n"
    );
    let _ = writeln!(
        s,
        "The step guards the runs exercise (in the notes): `cfl_clamped` (the CFL bound wanted \
         less than dt_min, or a fixed step needed more than 1000 parts), `fixed_step_splits`, \
         `viscosity_limited`, `solver_capped` (DFSPH stopped at its iteration cap), `too_soft` \
         (a compressible solver's fastest particle above a tenth of its speed of sound), \
         `pressure_clamped` (separation-speed clamps: velocities the pressure solve would have \
         raised beyond the separation speed), `dropped` (time beyond max_substeps), \
         `non_finite` (quarantined particles); all are fields of `FrameStats`."
    );
    let _ = writeln!(s, "\n## The cases\n");
    for c in cases() {
        let _ = writeln!(s, "- **{}**: {}.", c.name, c.description);
    }
    s
}
