//! Divergence-free SPH (Bender & Koschier 2015, "Divergence-free smoothed particle
//! hydrodynamics"; 2017, "Divergence-free SPH for incompressible and viscous fluids").
//!
//! With the pressure variable κ = ρ0 p / ρ² the pressure acceleration is
//! a_i = −Σ_j V (κ_i + κ_j) ∇W_ij − Σ_b Ψ_b κ_i ∇W_ib, i.e. a = −Jᵀκ with J the Jacobian of the
//! particles' densities (normalised by ρ0) with respect to their positions. A velocity change
//! Δv = −dt Jᵀκ changes the predicted compression e_i = ρ_i/ρ0 + dt ρ̇_i − 1 (density solve) or
//! e_i = dt ρ̇_i (divergence solve) by −dt² (JJᵀκ)_i, so each solve is the linear system
//! A κ = e / dt² with the symmetric positive semi-definite A = JJᵀ, restricted to the
//! particles that carry pressure (κ ≥ 0: water pushes, never pulls). The diagonal of A is
//! 1/α_i = |Σ_j V∇W_ij + Σ_b Ψ_b∇W_ib|² + Σ_j V²|∇W_ij|², the DFSPH factor, which the solver
//! derives in [`PressureSolver::prepare`] from the two gradient sums of the neighbour build.
//!
//! Both solves' κ live from one step to the next (the warm start) as the carried particle
//! fields [`DENSITY_KAPPA`] and [`DIVERGENCE_KAPPA`] (see [`crate::carried`]): they follow their
//! particles through every reorder, removal and addition; the factors and the solves' work
//! buffers belong to the solver and are rebuilt every step.
//!
//! Three methods solve it (see [`DfsphMethod`] and `docs/deep_water.md` for the comparison):
//!
//! * [`DfsphMethod::ConjugateGradient`] (opt in, through
//!   [`crate::world::FluidWorld::dfsph_mut`]): a Jacobi-preconditioned conjugate gradient solve
//!   on the active set (particles compressed or already under pressure, and the water's
//!   interior), warm started from the whole of last step's κ; particles whose κ would turn
//!   negative leave the set and particles that become compressed join it between restarts.
//!   CG reaches the deep, long-wavelength (hydrostatic) pressure modes in a number of
//!   iterations that grows with the depth in particles, where Jacobi needs its square. Its
//!   walls push with the symmetric mirrored term ([`BOUNDARY_MIRROR`]), its divergence solve
//!   leaves out particles below rest density, and its density solve also bounds the largest
//!   predicted compression ([`PEAK_TOLERANCE`]). It stops on the complementarity residual
//!   (compression, plus predicted expansion where a particle carries pressure): stopped on the compression alone, it left pressure on 130–300
//!   particles it predicted to expand by more than 0.05 % (Jacobi: 8–16), and a settled tank
//!   kept bouncing and circulating at 0.1–0.25 m/s. With the mirrored wall term the operator
//!   it inverts is not the Jacobian of the densities it predicts at the walls (the predicted
//!   density of a wall-adjacent particle is off by 0.06–0.18 % rms against 0.003 % with the
//!   single term), and the tank does not come to rest either; with `boundary_mirror = 1` it
//!   does (0.08 m/s at the last step), and its pressure averaged over 100 steps is
//!   hydrostatic within 5 %; its one-step read-out is 8–29 % high, outside
//!   `tests/tests/hydrostatic.rs`'s bounds, so it is not the default (`docs/deep_water.md`).
//!
//!   With [`Dfsph::drift_correction`] its density solve is split into a pressure part (warm
//!   started, blind to small over-densities) and a drift part whose correction moves the
//!   particles instead of staying in their velocities: 4.9 instead of 8.4 density iterations
//!   per step on a resting 20-layer column.
//!
//! κ is a pressure per density (a = −Jᵀκ does not contain the step), so reusing it after a
//! change of step needs no (dt_old/dt_new)² rescaling.
//! * [`DfsphMethod::ProjectedJacobi`]: the same warm start, Jacobi increments ω e_i α_i / dt² of
//!   either sign, projected so that κ stays ≥ 0.
//! * [`DfsphMethod::Jacobi`] (the default): the original scheme of Bender & Koschier's
//!   implementation: increments are never negative and only half of last step's κ is reused,
//!   and only where a particle is compressed (or compressing) at the start.
//!
//! Every iteration of every method costs the same two passes over the neighbour lists (Jᵀ of a
//! vector, J of a velocity-like vector) and a few element-wise passes.

use super::{Fields, PressureSolver, StepContext};
use crate::kernel::Kernel;
use crate::neighbors::{Neighbor, NeighborLists};
use glam::{Vec3, Vec3A};
use rayon::prelude::*;

/// Carried particle field of the density solve's pressure variable κ = ρ0 p / ρ² (m²/s²),
/// kept for the warm start.
pub const DENSITY_KAPPA: &str = "dfsph.density_kappa";

/// Carried particle field of the divergence solve's pressure variable (m²/s²), kept for the
/// warm start.
pub const DIVERGENCE_KAPPA: &str = "dfsph.divergence_kappa";

/// Fewer neighbours than this and a particle is treated as free surface in the divergence
/// solve (its divergence is not corrected), as in Bender & Koschier's implementation.
const SURFACE_NEIGHBORS: u32 = 20;

/// Share of last step's κ that [`DfsphMethod::Jacobi`] reuses.
const WARM_START_SHARE: f32 = 0.5;

/// Most restarts of the conjugate gradient solve after the active set changed.
const MAX_RESTARTS: u32 = 20;

/// A particle joins the conjugate gradient solve's active set at the start if it is under
/// pressure or its predicted compression is above −ACTIVE_BELOW: the interior of the water
/// (compression ≈ 0) is held at its density, not only the particles already compressed, so
/// that an impact stops the whole column in one solve. Free-surface particles (compression
/// well below zero) stay out unless they become compressed.
const ACTIVE_BELOW: f32 = 0.01;

/// Factor on the boundary terms of the conjugate gradient and projected Jacobi solves: the
/// wall pushes with the symmetric pair term Ψ_b (κ_i + κ_b) ∇W_ib, its pressure mirrored from
/// the fluid particle (κ_b = κ_i), and the solves' Jacobian uses the same factor, so the
/// system stays symmetric. With the single mirrored term Ψ_b κ_i ∇W_ib of the old scheme, a
/// particle next to a wall of one boundary layer is decompressed by being pushed into the wall
/// (its fluid neighbours outweigh the layer in ∇ρ_i): under the impact of a 20-layer column
/// the solve drives the bottom layer into the floor at several m/s and particles get through
/// (`docs/deep_water.md`). The factor also doubles the wall's share of the predicted density
/// rate, which the real density does not have: at rest the mirrored solve does not settle
/// (measured on the hydrostatic tank), so water meant to rest should use 1.
pub const BOUNDARY_MIRROR: f32 = 2.0;

/// The boundary factor a new solver starts with.
pub const DEFAULT_BOUNDARY_MIRROR: f32 = BOUNDARY_MIRROR;

/// The conjugate gradient density solve also iterates until no particle is predicted more
/// compressed than this (fraction; or the tolerance, if larger): the mean tolerance alone lets
/// a particle in a corner of the tank reach 12 % while the mean is at 0.02 %.
const PEAK_TOLERANCE: f32 = 0.02;

/// Most over-density (fraction of ρ0) the drift part of a split density solve corrects by
/// moving particles ([`Dfsph::drift_correction`]); the pressure part sees the rest, so an
/// impact is stopped through the velocities as in the single solve. Without the bound the
/// settling column's landing (1.8r gaps) was corrected through the positions and lost 1,209
/// of its 8,000 particles; at 0.2 % the resting column took 5.6 iterations per step, at 0.1 %
/// 4.5 (`docs/deep_water.md`, section 3.8).
pub const DRIFT_CAP: f32 = 1.0e-3;

/// Element-wise passes are split into pieces of at least this many particles.
const MIN_LEN: usize = 2048;

/// How a DFSPH solve iterates (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DfsphMethod {
    /// Original Jacobi scheme: non-negative increments, half of last step's κ reused.
    Jacobi,
    /// Jacobi with the whole of last step's κ reused and increments of either sign, κ ≥ 0,
    /// relaxed by `omega` (1 = plain Jacobi).
    ProjectedJacobi {
        /// Relaxation factor ω of the increments.
        omega: f32,
    },
    /// Jacobi-preconditioned conjugate gradient on the active set, whole κ reused, κ ≥ 0.
    ConjugateGradient,
}

impl DfsphMethod {
    /// The methods compared in `docs/deep_water.md`, with a short name each.
    pub const COMPARED: [(&'static str, DfsphMethod); 4] = [
        ("jacobi (old)", DfsphMethod::Jacobi),
        (
            "projected jacobi",
            DfsphMethod::ProjectedJacobi { omega: 1.0 },
        ),
        (
            "projected jacobi w=0.5",
            DfsphMethod::ProjectedJacobi { omega: 0.5 },
        ),
        ("conjugate gradient", DfsphMethod::ConjugateGradient),
    ];
}

/// DFSPH parameters (tolerances as fractions) and the solver's work buffers.
#[derive(Debug, Clone)]
pub struct Dfsph {
    /// Tolerance of the density solve (mean compression, fraction).
    pub max_density_error: f32,
    /// Fewest density iterations.
    pub min_iterations: u32,
    /// Most density iterations.
    pub max_iterations: u32,
    /// Run the divergence solve.
    pub divergence_solve: bool,
    /// Tolerance of the divergence solve (fraction, per step).
    pub max_divergence_error: f32,
    /// Most divergence iterations.
    pub max_divergence_iterations: u32,
    /// Fewest divergence iterations (1, the default, as in Bender & Koschier's implementation;
    /// 0: the divergence solve leaves a velocity field that is already within its tolerance
    /// alone instead of taking back the density rate the last density solve set on purpose).
    pub min_divergence_iterations: u32,
    /// Warm-start the conjugate gradient and projected Jacobi density solves from the step's
    /// whole pressure: last step's density κ plus this step's divergence κ (default false:
    /// the density κ alone). The old Jacobi scheme ignores it.
    pub warm_start_total: bool,
    /// Warm-start from the previous step's κ.
    pub warm_start: bool,
    /// How the solves iterate.
    pub method: DfsphMethod,
    /// Factor on the boundary terms of the conjugate gradient and projected Jacobi solves
    /// (1: the wall term Ψ_b κ_i ∇W_ib; 2: the symmetric mirrored term, see
    /// [`BOUNDARY_MIRROR`]); the old Jacobi scheme always uses 1.
    pub boundary_mirror: f32,
    /// Conjugate gradient only: split the density solve in two (default false). (a) The
    /// pressure: the solve as usual, warm-started from the whole of last step's κ, but blind
    /// to the particles' present over-density up to [`DRIFT_CAP`] (it sees
    /// ρ/ρ0 − min(max(ρ/ρ0 − 1, 0), DRIFT_CAP) + dt ρ̇ − 1), so that in water at rest it only
    /// stops compression and the pressure it finds is the stationary one; (b) the drift: the
    /// compression left (the over-density included) is solved from κ = 0 by the same
    /// iteration on a copy of the velocities, and the change it makes moves the particles
    /// without staying in their velocities ([`crate::solver::Fields::position_shift`]), like
    /// the density-invariance correction of two-step incompressible SPH (Hu & Adams 2007, "An
    /// incompressible multi-phase SPH method"). Neither part has a minimum of iterations.
    /// In a single solve the correction of a density error stays in the velocities, and the
    /// next step's solve first has to stop it again: on the resting 20-layer column that costs
    /// the single solve 8.4 density iterations per step and the split one 4.9, and the
    /// hydrostatic tank passes at 0.05 % and 0.005 % (`docs/deep_water.md`, section 3.8). With
    /// the single wall term it loses particles in hard impacts as the single solve does, and
    /// the separation-speed guard ([`crate::guards`]) watches velocities, not this shift.
    pub drift_correction: bool,
    /// DFSPH factors α_i of this step (see [`PressureSolver::prepare`]).
    factor: Vec<f32>,
    work: Box<Work>,
}

/// The walls' terms of a solve: per fluid particle, G_i = Σ_b Ψ_b ∇W_ib and
/// R_i = Σ_b Ψ_b v_b·∇W_ib from the neighbour build ([`crate::solver::Fields`]'s
/// `boundary_gradient_sum` and `boundary_motion_rate`; the boundary particles do not move during
/// a step's solves), scaled by the solve's boundary factor (see [`Dfsph::boundary_mirror`]).
/// With them every iteration's passes read the fluid neighbours only: the walls add
/// v_i·G_i − R_i to the density rate, w_i·G_i to (J w)_i and κ_i G_i to (Jᵀκ)_i. In the
/// teapot's cup a wall-adjacent particle has about as many boundary neighbours as fluid ones.
#[derive(Clone, Copy)]
struct WallTerms<'a> {
    grad: &'a [Vec3],
    rate: &'a [f32],
    factor: f32,
}

impl WallTerms<'_> {
    /// Σ_b Ψ_b ∇W_ib of particle i, times the factor.
    #[inline]
    fn grad(&self, i: usize) -> Vec3A {
        Vec3A::from(self.grad[i]) * self.factor
    }

    /// Σ_b Ψ_b v_b·∇W_ib of particle i, times the factor.
    #[inline]
    fn rate(&self, i: usize) -> f32 {
        self.rate[i] * self.factor
    }
}

/// Per-particle work buffers of a solve (sized each step, reused: no allocation once the
/// particle count has settled). Nothing in them lives from one step to the next.
#[derive(Debug, Clone, Default)]
struct Work {
    /// Predicted compression e_i of the current iterate.
    error: Vec<f32>,
    /// Search direction (CG) or increment (Jacobi) of κ.
    direction: Vec<f32>,
    /// Preconditioned residual α_i e_i / dt² (CG).
    precond: Vec<f32>,
    /// (A direction)_i.
    product: Vec<f32>,
    /// Jᵀ direction.
    push: Vec<Vec3A>,
    /// Takes part in the solve (active set).
    active: Vec<bool>,
    /// Velocities of the drift part of a split density solve.
    drift_velocity: Vec<Vec3A>,
    /// κ of the drift part of a split density solve.
    drift_kappa: Vec<f32>,
    /// The velocities in SIMD lanes while a solve runs (see `pair_dot`).
    velocity: Vec<Vec3A>,
}

impl Work {
    fn resize(&mut self, n: usize) {
        self.error.resize(n, 0.0);
        self.direction.resize(n, 0.0);
        self.precond.resize(n, 0.0);
        self.product.resize(n, 0.0);
        self.push.resize(n, Vec3A::ZERO);
        self.active.resize(n, false);
    }
}

impl Dfsph {
    /// DFSPH with these tolerances (fractions) and limits, solved by `method`.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        max_density_error: f32,
        min_iterations: u32,
        max_iterations: u32,
        divergence_solve: bool,
        max_divergence_error: f32,
        max_divergence_iterations: u32,
        warm_start: bool,
        method: DfsphMethod,
    ) -> Self {
        Self {
            max_density_error,
            min_iterations,
            max_iterations,
            divergence_solve,
            max_divergence_error,
            max_divergence_iterations,
            min_divergence_iterations: 1,
            warm_start_total: false,
            warm_start,
            method,
            boundary_mirror: DEFAULT_BOUNDARY_MIRROR,
            drift_correction: false,
            factor: Vec::new(),
            work: Box::default(),
        }
    }
}

/// Which of the two solves an iteration belongs to.
#[derive(Clone, Copy, PartialEq)]
enum Solve {
    Density,
    Divergence,
}

impl Solve {
    /// The carried field that holds this solve's κ.
    fn carried_field(self) -> &'static str {
        match self {
            Solve::Density => DENSITY_KAPPA,
            Solve::Divergence => DIVERGENCE_KAPPA,
        }
    }
}

/// Σ_j (a_i − a_j)·∇W_ij over particle i's fluid neighbours, in SIMD lanes with two sums in
/// flight: the pair loop of every solve (one aligned load per neighbour, no shuffle per pair;
/// about a fifth less time than three-float vectors, `docs/performance.md`).
#[inline(always)]
fn pair_dot(ai: Vec3A, fluid: &[Neighbor], a: &[Vec3A]) -> f32 {
    let (mut s0, mut s1) = (Vec3A::ZERO, Vec3A::ZERO);
    let mut pairs = fluid.chunks_exact(2);
    for p in &mut pairs {
        s0 += (ai - a[p[0].index()]) * p[0].grad_simd();
        s1 += (ai - a[p[1].index()]) * p[1].grad_simd();
    }
    if let [p] = pairs.remainder() {
        s0 += (ai - a[p.index()]) * p.grad_simd();
    }
    (s0 + s1).element_sum()
}

/// Σ_j (k_i + k_j) ∇W_ij over particle i's fluid neighbours, in SIMD lanes (see [`pair_dot`]).
#[inline(always)]
fn pair_push(ki: f32, fluid: &[Neighbor], k: &[f32]) -> Vec3A {
    let (mut s0, mut s1) = (Vec3A::ZERO, Vec3A::ZERO);
    let mut pairs = fluid.chunks_exact(2);
    for p in &mut pairs {
        s0 += p[0].grad_simd() * (ki + k[p[0].index()]);
        s1 += p[1].grad_simd() * (ki + k[p[1].index()]);
    }
    if let [p] = pairs.remainder() {
        s0 += p.grad_simd() * (ki + k[p.index()]);
    }
    s0 + s1
}

/// Rate of density change Σ_j V (v_i − v_j)·∇W_ij + Σ_b Ψ_b (v_i − v_b)·∇W_ib.
#[inline]
fn density_rate(
    i: usize,
    fluid: &[Neighbor],
    velocity: &[Vec3A],
    volume: f32,
    walls: WallTerms<'_>,
) -> f32 {
    let vi = velocity[i];
    pair_dot(vi, fluid, velocity) * volume + vi.dot(walls.grad(i)) - walls.rate(i)
}

/// (J w)_i = Σ_j V (w_i − w_j)·∇W_ij + Σ_b Ψ_b w_i·∇W_ib: the density rate a velocity field w
/// causes with the walls at rest.
#[inline]
fn jacobian(i: usize, fluid: &[Neighbor], w: &[Vec3A], volume: f32, walls: WallTerms<'_>) -> f32 {
    let wi = w[i];
    pair_dot(wi, fluid, w) * volume + wi.dot(walls.grad(i))
}

/// (Jᵀk)_i = Σ_j V (k_i + k_j) ∇W_ij + Σ_b Ψ_b k_i ∇W_ib of particle i.
#[inline]
fn transpose_at(
    i: usize,
    fluid: &[Neighbor],
    k: &[f32],
    volume: f32,
    walls: WallTerms<'_>,
) -> Vec3A {
    let ki = k[i];
    pair_push(ki, fluid, k) * volume + walls.grad(i) * ki
}

/// (Jᵀk)_i of every particle into `out`.
fn transpose(
    out: &mut [Vec3A],
    k: &[f32],
    neighbors: &NeighborLists,
    volume: f32,
    walls: WallTerms<'_>,
) {
    neighbors.par_update(out, |i, fluid, _, o| {
        *o = transpose_at(i, fluid, k, volume, walls);
        0.0
    });
}

/// v_i −= dt (Jᵀ Δκ)_i = dt (Σ_j V (Δκ_i + Δκ_j) ∇W_ij + Σ_b Ψ_b Δκ_i ∇W_ib).
fn apply_increment(
    velocity: &mut [Vec3A],
    delta: &[f32],
    neighbors: &NeighborLists,
    volume: f32,
    walls: WallTerms<'_>,
    dt: f32,
) {
    neighbors.par_update(velocity, |i, fluid, _, v| {
        *v -= transpose_at(i, fluid, delta, volume, walls) * dt;
        0.0
    });
}

/// What a solve reads besides the buffers it writes.
#[derive(Clone, Copy)]
struct SolveInput<'a> {
    which: Solve,
    dt: f32,
    volume: f32,
    density: &'a [f32],
    factor: &'a [f32],
    count: &'a [u32],
    walls: WallTerms<'a>,
    neighbors: &'a NeighborLists,
    tolerance: f32,
    min_iter: u32,
    max_iter: u32,
    /// The divergence solve leaves out particles below rest density (see [`ACTIVE_BELOW`]).
    dense_only: bool,
    /// The density solve sees ρ/ρ0 less its over-density up to [`DRIFT_CAP`],
    /// ρ/ρ0 − min(max(ρ/ρ0 − 1, 0), DRIFT_CAP): the pressure part of a split solve (see
    /// [`Dfsph::drift_correction`]).
    without_overdensity: bool,
}

impl SolveInput<'_> {
    /// Whether particle i's error is corrected by this solve at all.
    #[inline]
    fn eligible(&self, i: usize) -> bool {
        self.which == Solve::Density
            || (self.count[i] >= SURFACE_NEIGHBORS
                && (!self.dense_only || self.density[i] >= 1.0 - ACTIVE_BELOW))
    }

    /// Predicted compression of particle i from the velocities.
    #[inline]
    fn predicted(&self, i: usize, fluid: &[Neighbor], v: &[Vec3A]) -> f32 {
        let rate = density_rate(i, fluid, v, self.volume, self.walls);
        match self.which {
            Solve::Density => {
                let density = match self.without_overdensity {
                    true => {
                        let excess = (self.density[i] - 1.0).max(0.0);
                        self.density[i] - excess.min(DRIFT_CAP)
                    }
                    false => self.density[i],
                };
                density + self.dt * rate - 1.0
            }
            Solve::Divergence => {
                if self.eligible(i) {
                    self.dt * rate
                } else {
                    0.0
                }
            }
        }
    }

    /// error ← predicted compression of every particle; returns the mean compression.
    fn predict_all(&self, error: &mut [f32], velocity: &[Vec3A]) -> f32 {
        let n = error.len().max(1) as f64;
        let sum = self.neighbors.par_update(error, |i, fluid, _, e| {
            *e = self.predicted(i, fluid, velocity);
            e.max(0.0) as f64
        });
        (sum / n) as f32
    }
}

/// Residual of particle i's linear complementarity conditions (κ ≥ 0, e ≤ 0, κ e = 0) in
/// compression units: its compression, or, where it carries pressure (κ ≠ 0), its predicted
/// expansion too. A solve that stops on the compression alone may leave pressure on particles
/// it predicts to expand; no later solve takes that expansion back (κ ≥ 0 cannot pull), and a
/// settled tank then never comes to rest (`docs/deep_water.md`, section 3).
#[inline]
fn complementarity(e: f32, kappa: f32) -> f64 {
    if kappa != 0.0 {
        e.abs() as f64
    } else {
        e.max(0.0) as f64
    }
}

/// Mean complementarity residual ([`complementarity`]) and largest compression of `error`.
fn compression(error: &[f32], kappa: &[f32]) -> (f32, f32) {
    let (sum, peak) = error
        .par_iter()
        .zip(kappa.par_iter())
        .with_min_len(MIN_LEN)
        .map(|(e, k)| (complementarity(*e, *k), *e))
        .reduce(|| (0.0, 0.0), |a, b| (a.0 + b.0, a.1.max(b.1)));
    ((sum / error.len().max(1) as f64) as f32, peak)
}

/// Reuses the whole of last step's κ (clamped to ≥ 0) and applies it to the velocities.
fn warm_start_full(
    input: &SolveInput<'_>,
    kappa: &mut [f32],
    velocity: &mut [Vec3A],
    warm_start: bool,
) {
    let eligible_only = input.which == Solve::Divergence;
    kappa
        .par_iter_mut()
        .with_min_len(MIN_LEN)
        .enumerate()
        .for_each(|(i, k)| {
            *k = if warm_start && (!eligible_only || input.eligible(i)) {
                k.max(0.0)
            } else {
                0.0
            };
        });
    if warm_start {
        apply_increment(
            velocity,
            kappa,
            input.neighbors,
            input.volume,
            input.walls,
            input.dt,
        );
    }
}

/// Jacobi with increments of either sign, κ ≥ 0 (see [`DfsphMethod::ProjectedJacobi`]).
fn solve_projected_jacobi(
    input: &SolveInput<'_>,
    kappa: &mut [f32],
    velocity: &mut [Vec3A],
    work: &mut Work,
    warm_start: bool,
    omega: f32,
) -> (u32, f32) {
    let (dt, volume, walls, neighbors) = (input.dt, input.volume, input.walls, input.neighbors);
    let inv_dt2 = 1.0 / (dt * dt);
    warm_start_full(input, kappa, velocity, warm_start);
    let delta = &mut work.direction;
    let mut iterations = 0;
    loop {
        let v: &[Vec3A] = velocity;
        let n = delta.len().max(1) as f64;
        let k: &[f32] = kappa;
        let sum = neighbors.par_update(delta, |i, fluid, _, d| {
            let e = input.predicted(i, fluid, v);
            *d = if input.eligible(i) {
                (omega * e * input.factor[i] * inv_dt2).max(-k[i])
            } else {
                0.0
            };
            complementarity(e, k[i])
        });
        let error = (sum / n) as f32;
        if (error <= input.tolerance && iterations >= input.min_iter)
            || iterations >= input.max_iter
        {
            return (iterations, error);
        }
        apply_increment(velocity, delta, neighbors, volume, walls, dt);
        for (k, d) in kappa.iter_mut().zip(delta.iter()) {
            *k = (*k + d).max(0.0);
        }
        iterations += 1;
    }
}

/// Conjugate gradient on the active set (see [`DfsphMethod::ConjugateGradient`]).
fn solve_cg(
    input: &SolveInput<'_>,
    kappa: &mut [f32],
    velocity: &mut [Vec3A],
    work: &mut Work,
    warm_start: bool,
) -> (u32, f32) {
    let (dt, volume, walls, neighbors) = (input.dt, input.volume, input.walls, input.neighbors);
    let dt2 = dt * dt;
    let inv_dt2 = 1.0 / dt2;
    warm_start_full(input, kappa, velocity, warm_start);
    let Work {
        error,
        direction,
        precond,
        product,
        push,
        active,
        ..
    } = work;
    input.predict_all(error, velocity);
    let (mut mean, mut peak) = compression(error, kappa);
    // the active set: particles under pressure or compressed
    active
        .par_iter_mut()
        .with_min_len(MIN_LEN)
        .zip(error.par_iter().zip(kappa.par_iter()))
        .enumerate()
        .for_each(|(i, (a, (e, k)))| *a = input.eligible(i) && (*e > -ACTIVE_BELOW || *k > 0.0));
    let mut iterations = 0u32;
    let peak_tolerance = match input.which {
        Solve::Density => PEAK_TOLERANCE.max(input.tolerance),
        Solve::Divergence => f32::INFINITY,
    };
    let converged = |mean: f32, peak: f32, it: u32| {
        mean <= input.tolerance && peak <= peak_tolerance && it >= input.min_iter
    };
    let mut restarts = 0;
    let mut outside = 0.0f64;
    loop {
        // (re)start: direction = preconditioned residual
        let mut rz: f64 = precond
            .par_iter_mut()
            .with_min_len(MIN_LEN)
            .zip(direction.par_iter_mut())
            .enumerate()
            .map(|(i, (z, p))| {
                if active[i] {
                    let r = error[i] * inv_dt2;
                    *z = input.factor[i] * r;
                    *p = *z;
                    (r * *z) as f64
                } else {
                    *z = 0.0;
                    *p = 0.0;
                    0.0
                }
            })
            .sum();
        while !converged(mean, peak, iterations) && iterations < input.max_iter && rz > 0.0 {
            if outside > 0.5 * mean as f64 && outside > 0.0 {
                // most of the error is outside the set: CG cannot reduce it, restart
                break;
            }
            transpose(push, direction, neighbors, volume, walls);
            let w: &[Vec3A] = push;
            let p: &[f32] = direction;
            let pq = neighbors.par_update(product, |i, fluid, _, q| {
                *q = jacobian(i, fluid, w, volume, walls);
                (p[i] * *q) as f64
            });
            if pq <= 0.0 {
                break;
            }
            let a = (rz / pq) as f32;
            // κ += a p, v −= dt a Jᵀp, e −= dt² a A p; then the new preconditioned residual
            let (err_sum, out_sum, rz_new, peak_new) = kappa
                .par_iter_mut()
                .with_min_len(MIN_LEN)
                .zip(velocity.par_iter_mut())
                .zip(error.par_iter_mut())
                .zip(precond.par_iter_mut())
                .enumerate()
                .map(|(i, (((k, v), e), z))| {
                    *k += a * p[i];
                    *v -= w[i] * (dt * a);
                    if input.eligible(i) {
                        *e -= dt2 * a * product[i];
                    }
                    let compression = complementarity(*e, *k);
                    if active[i] {
                        let r = *e * inv_dt2;
                        *z = input.factor[i] * r;
                        (compression, 0.0, (r * *z) as f64, *e)
                    } else {
                        (compression, compression, 0.0, *e)
                    }
                })
                .reduce(
                    || (0.0, 0.0, 0.0, 0.0),
                    |x, y| (x.0 + y.0, x.1 + y.1, x.2 + y.2, x.3.max(y.3)),
                );
            mean = (err_sum / error.len().max(1) as f64) as f32;
            peak = peak_new;
            outside = out_sum / error.len().max(1) as f64;
            iterations += 1;
            let beta = (rz_new / rz) as f32;
            rz = rz_new;
            direction
                .par_iter_mut()
                .with_min_len(MIN_LEN)
                .zip(precond.par_iter())
                .for_each(|(p, z)| *p = z + beta * *p);
        }
        // projection: κ < 0 (pulling) leaves the set, compressed particles outside join it
        let changed: usize = direction
            .par_iter_mut()
            .with_min_len(MIN_LEN)
            .zip(kappa.par_iter_mut())
            .zip(active.par_iter_mut())
            .enumerate()
            .map(|(i, ((d, k), a))| {
                *d = 0.0;
                if *k < 0.0 {
                    *d = -*k;
                    *k = 0.0;
                    *a = false;
                    1
                } else if !*a && input.eligible(i) && error[i] > 0.0 {
                    *a = true;
                    1
                } else {
                    0
                }
            })
            .sum();
        if changed == 0 {
            return (iterations, mean);
        }
        if direction.par_iter().any(|d| *d != 0.0) {
            // undo the negative pressures: v −= dt Jᵀd, e −= dt² A d
            transpose(push, direction, neighbors, volume, walls);
            for (v, w) in velocity.iter_mut().zip(push.iter()) {
                *v -= *w * dt;
            }
            let w: &[Vec3A] = push;
            neighbors.par_update(product, |i, fluid, _, q| {
                *q = jacobian(i, fluid, w, volume, walls);
                0.0
            });
            for (i, (e, q)) in error.iter_mut().zip(product.iter()).enumerate() {
                if input.eligible(i) {
                    *e -= dt2 * q;
                }
            }
            (mean, peak) = compression(error, kappa);
        }
        restarts += 1;
        outside = 0.0;
        if converged(mean, peak, iterations)
            || iterations >= input.max_iter
            || restarts > MAX_RESTARTS
        {
            return (iterations, mean);
        }
    }
}

/// The density solve in two parts, pressure and drift (see [`Dfsph::drift_correction`]);
/// writes the drift part's displacement, dt times its velocity change, to `shift`.
fn solve_cg_split(
    input: &SolveInput<'_>,
    kappa: &mut [f32],
    velocity: &mut [Vec3A],
    work: &mut Work,
    warm_start: bool,
    shift: &mut Vec<Vec3>,
) -> (u32, f32) {
    let pressure = SolveInput {
        without_overdensity: true,
        min_iter: 0,
        ..*input
    };
    let (pressure_iterations, _) = solve_cg(&pressure, kappa, velocity, work, warm_start);
    let mut drift_velocity = std::mem::take(&mut work.drift_velocity);
    let mut drift_kappa = std::mem::take(&mut work.drift_kappa);
    drift_velocity.clear();
    drift_velocity.extend_from_slice(velocity);
    drift_kappa.clear();
    drift_kappa.resize(velocity.len(), 0.0);
    let drift = SolveInput {
        min_iter: 0,
        ..*input
    };
    let (drift_iterations, error) =
        solve_cg(&drift, &mut drift_kappa, &mut drift_velocity, work, false);
    shift.clear();
    shift.resize(velocity.len(), Vec3::ZERO);
    shift
        .par_iter_mut()
        .with_min_len(MIN_LEN)
        .zip(drift_velocity.par_iter().zip(velocity.par_iter()))
        .for_each(|(x, (u, v))| *x = Vec3::from((*u - *v) * input.dt));
    work.drift_velocity = drift_velocity;
    work.drift_kappa = drift_kappa;
    (pressure_iterations + drift_iterations, error)
}

impl Dfsph {
    /// The old Jacobi scheme ([`DfsphMethod::Jacobi`]), the iteration as it was before the
    /// other methods were added, on `velocity` (the solve's SIMD copy); returns (iterations,
    /// final mean error, hit the cap).
    fn solve_legacy<K: Kernel>(
        &self,
        ctx: &mut StepContext<'_, K>,
        velocity: &mut [Vec3A],
        which: Solve,
    ) -> (u32, f32, bool) {
        let n = ctx.position.len();
        if n == 0 {
            return (0, 0.0, false);
        }
        let (dt, volume) = (ctx.dt, ctx.volume);
        let (tolerance, min_iter, max_iter) = match which {
            Solve::Density => (
                self.max_density_error,
                self.min_iterations,
                self.max_iterations,
            ),
            Solve::Divergence => (
                self.max_divergence_error,
                self.min_divergence_iterations,
                self.max_divergence_iterations,
            ),
        };
        let kappa = ctx.carried.expect_mut(which.carried_field());
        let fields = &mut *ctx.fields;
        let delta = &mut fields.scratch;

        let density = &fields.density;
        let factor = &self.factor;
        let count = &fields.neighbor_count;
        // the old scheme keeps its single mirrored pressure (see BOUNDARY_MIRROR)
        let walls = WallTerms {
            grad: &fields.boundary_gradient_sum,
            rate: &fields.boundary_motion_rate,
            factor: 1.0,
        };
        let neighbors = ctx.neighbors;

        let inv_dt = 1.0 / dt;
        // Warm start: particles that are compressed (or compressing) right now start from a
        // share of last step's κ; the others from zero. Increments are never negative, so the
        // start must not overshoot: only WARM_START_SHARE of the old value is reused.
        if self.warm_start {
            let v: &[Vec3A] = velocity;
            neighbors.par_update2(delta, kappa, |i, fluid, _, d, k| {
                let rate = density_rate(i, fluid, v, volume, walls);
                let compressing = match which {
                    Solve::Density => density[i] + dt * rate > 1.0,
                    Solve::Divergence => rate > 0.0 && count[i] >= SURFACE_NEIGHBORS,
                };
                *k = if compressing {
                    WARM_START_SHARE * k.max(0.0)
                } else {
                    0.0
                };
                *d = *k;
                0.0
            });
            apply_increment(velocity, delta, neighbors, volume, walls, dt);
        } else {
            kappa.iter_mut().for_each(|k| *k = 0.0);
        }

        let mut iterations = 0;
        let mut error;
        loop {
            // residual and κ increment of every particle
            let v: &[Vec3A] = velocity;
            let error_sum = neighbors.par_update(delta, |i, fluid, _, d| {
                let rate = density_rate(i, fluid, v, volume, walls);
                let (residual, increment) = match which {
                    Solve::Density => {
                        let predicted = density[i] + dt * rate - 1.0;
                        (predicted, predicted.max(0.0) * factor[i] * inv_dt * inv_dt)
                    }
                    Solve::Divergence => {
                        if count[i] < SURFACE_NEIGHBORS {
                            (0.0, 0.0)
                        } else {
                            (rate * dt, rate.max(0.0) * factor[i] * inv_dt)
                        }
                    }
                };
                *d = increment.max(0.0);
                residual.max(0.0) as f64
            });
            error = (error_sum / n as f64) as f32;
            if (error <= tolerance && iterations >= min_iter) || iterations >= max_iter {
                break;
            }
            apply_increment(velocity, delta, neighbors, volume, walls, dt);
            for (k, d) in kappa.iter_mut().zip(delta.iter()) {
                *k += d;
            }
            iterations += 1;
        }
        (iterations, error, error > tolerance)
    }

    /// Runs one solve; returns (iterations, final mean error, hit the cap).
    fn solve<K: Kernel>(&mut self, ctx: &mut StepContext<'_, K>, which: Solve) -> (u32, f32, bool) {
        // the solves run on the velocities in SIMD lanes (see `pair_dot`)
        let mut velocity = std::mem::take(&mut self.work.velocity);
        velocity.clear();
        velocity.extend(ctx.velocity.iter().map(|&v| Vec3A::from(v)));
        let result = match self.method {
            DfsphMethod::Jacobi => self.solve_legacy(ctx, &mut velocity, which),
            _ => self.solve_methods(ctx, &mut velocity, which),
        };
        for (v, a) in ctx.velocity.iter_mut().zip(&velocity) {
            *v = Vec3::from(*a);
        }
        self.work.velocity = velocity;
        result
    }

    /// The solves of the methods other than [`DfsphMethod::Jacobi`] on `velocity`.
    fn solve_methods<K: Kernel>(
        &mut self,
        ctx: &mut StepContext<'_, K>,
        velocity: &mut [Vec3A],
        which: Solve,
    ) -> (u32, f32, bool) {
        let n = ctx.position.len();
        if n == 0 {
            return (0, 0.0, false);
        }
        let (tolerance, min_iter, max_iter) = match which {
            Solve::Density => (
                self.max_density_error,
                self.min_iterations,
                self.max_iterations,
            ),
            Solve::Divergence => (
                self.max_divergence_error,
                self.min_divergence_iterations,
                self.max_divergence_iterations,
            ),
        };
        // the step's whole pressure as the density solve's start (see `warm_start_total`)
        let divergence_kappa =
            match which == Solve::Density && self.warm_start_total && self.divergence_solve {
                true => ctx.carried.get(DIVERGENCE_KAPPA).map(|d| d.to_vec()),
                false => None,
            };
        let kappa = ctx.carried.expect_mut(which.carried_field());
        if let Some(d) = divergence_kappa {
            for (k, d) in kappa.iter_mut().zip(d) {
                *k = k.max(0.0) + d.max(0.0);
            }
        }
        // the split solve writes the shift while the input reads the other fields
        let Fields {
            density,
            neighbor_count,
            boundary_gradient_sum,
            boundary_motion_rate,
            position_shift,
            ..
        } = &mut *ctx.fields;
        let input = SolveInput {
            which,
            dt: ctx.dt,
            volume: ctx.volume,
            density,
            factor: &self.factor,
            count: neighbor_count,
            walls: WallTerms {
                grad: boundary_gradient_sum,
                rate: boundary_motion_rate,
                factor: self.boundary_mirror,
            },
            neighbors: ctx.neighbors,
            tolerance,
            min_iter,
            max_iter,
            dense_only: self.method != DfsphMethod::Jacobi,
            without_overdensity: false,
        };
        self.work.resize(n);
        let (iterations, error) = match self.method {
            DfsphMethod::Jacobi => unreachable!("the old scheme runs in solve_legacy"),
            DfsphMethod::ProjectedJacobi { omega } => solve_projected_jacobi(
                &input,
                kappa,
                velocity,
                &mut self.work,
                self.warm_start,
                omega,
            ),
            DfsphMethod::ConjugateGradient if which == Solve::Density && self.drift_correction => {
                solve_cg_split(
                    &input,
                    kappa,
                    velocity,
                    &mut self.work,
                    self.warm_start,
                    position_shift,
                )
            }
            DfsphMethod::ConjugateGradient => {
                solve_cg(&input, kappa, velocity, &mut self.work, self.warm_start)
            }
        };
        (iterations, error, error > tolerance)
    }
}

impl PressureSolver for Dfsph {
    fn carried_fields(&self) -> &'static [&'static str] {
        &[DENSITY_KAPPA, DIVERGENCE_KAPPA]
    }

    fn has_divergence_solve(&self) -> bool {
        self.divergence_solve
    }

    /// α_i = 1 / (|Σ V∇W|² + Σ |V∇W|²) from the neighbour build's gradient sums; 0 where the
    /// denominator vanishes (an isolated particle carries no pressure).
    fn prepare<K: Kernel>(&mut self, ctx: &mut StepContext<'_, K>) {
        let h = ctx.kernel.support_radius();
        let eps = 1.0e-6 / (h * h);
        let fields = &*ctx.fields;
        self.factor.resize(fields.gradient_sum.len(), 0.0);
        self.factor
            .par_iter_mut()
            .with_min_len(MIN_LEN)
            .zip(fields.gradient_sum.par_iter())
            .zip(fields.gradient_square_sum.par_iter())
            .for_each(|((a, g), &sq)| {
                let denom = g.length_squared() + sq;
                *a = if denom > eps { 1.0 / denom } else { 0.0 };
            });
    }

    fn divergence<K: Kernel>(&mut self, ctx: &mut StepContext<'_, K>) {
        if !self.divergence_solve {
            return;
        }
        let (iterations, _error, capped) = self.solve(ctx, Solve::Divergence);
        ctx.stats.divergence_iterations = iterations;
        ctx.stats.divergence_hit_max_iterations = capped;
    }

    fn pressure<K: Kernel>(&mut self, ctx: &mut StepContext<'_, K>) {
        let (iterations, error, capped) = self.solve(ctx, Solve::Density);
        ctx.stats.pressure_iterations = iterations;
        ctx.stats.solver_density_error = error;
        ctx.stats.pressure_hit_max_iterations = capped;
        // The step's pressure is what both solves applied: each adds −dt Σ V (κ_i + κ_j) ∇W to
        // the velocities, so the acceleration of the step is that of κ_density + κ_divergence,
        // and p = ρ0 ρ̂² κ. (The density solve's κ alone falls short of hydrostatics wherever
        // the divergence solve carries part of the load: by about 30 % at 0.05 %.)
        let rho0 = ctx.rest_density;
        let carried = &*ctx.carried;
        let density_kappa = carried.get(DENSITY_KAPPA).unwrap_or(&[]);
        let divergence = match self.divergence_solve {
            true => carried.get(DIVERGENCE_KAPPA).unwrap_or(&[]),
            false => &[],
        };
        for (i, (p, &rho)) in ctx
            .fields
            .pressure
            .iter_mut()
            .zip(&ctx.fields.density)
            .enumerate()
        {
            let k = density_kappa.get(i).copied().unwrap_or(0.0)
                + divergence.get(i).copied().unwrap_or(0.0);
            *p = k * rho0 * rho * rho;
        }
    }
}
