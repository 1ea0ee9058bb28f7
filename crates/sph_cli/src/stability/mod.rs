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

mod cases;
mod monitor;
mod report;
mod scenes;

use cases::*;
use monitor::*;
pub use report::markdown;
use scenes::*;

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
