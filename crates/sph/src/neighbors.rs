//! Neighbour lists, built once per step together with the densities.
//!
//! The lists are stored per *chunk* of [`CHUNK`] consecutive (cell-sorted) particles, each chunk
//! a compressed row list of its own. Chunks are built in parallel without any prefix sum over
//! the whole set, and each entry keeps the kernel gradient ∇W_ij, so the pressure solvers'
//! iterations never evaluate the kernel again. Buffers are reused from step to step: once the
//! particle count has settled the build allocates nothing.

use crate::boundary::Boundaries;
use crate::grid::{CellGrid, cell_of, neighbor_keys};
use crate::kernel::Kernel;
use glam::{Vec3, Vec3A, Vec4};
use rayon::prelude::*;
use std::sync::atomic::{AtomicU32, Ordering};

/// Particles per chunk of the neighbour lists, the unit of work every per-particle pass hands
/// to a thread: small enough that the report's 2,000 particles make 16 chunks for two threads
/// to share (with 256, two threads waited on each other; `docs/performance.md`).
pub const CHUNK: usize = 128;

/// Width of the skin of the neighbour lists, as a fraction of the support radius h. A build
/// in skin mode keeps, per particle, the candidates within h (1 + `LIST_SKIN`) (the grids'
/// cells are that wide); while no fluid particle has moved half the skin since, every pair
/// within h is among them, and a step rebuilds its lists from those candidates instead of
/// scanning the 27 cells (Verlet lists). [`NeighborLists::plan`] turns the skin on while the
/// water is calm and off where it keeps moving far (a pour, a dam break), where the wider
/// cells and the kept candidates would only cost (`docs/performance.md`, "Neighbour lists
/// reused while the water rests").
pub const LIST_SKIN: f32 = 0.05;

/// Cell size of the fluid and boundary grids for support radius `h` in skin mode:
/// h (1 + [`LIST_SKIN`]).
pub fn list_cell_size(h: f32) -> f32 {
    h * (1.0 + LIST_SKIN)
}

/// Consecutive skin builds not followed by a single reuse after which the lists go back to
/// plain builds (cells of h, no candidates kept).
pub const SKIN_MISSES: u32 = 2;

/// A plain build switches the skin on when one step moved no particle more than this
/// fraction of the reuse limit (half the skin): moving on as it did, the water would reuse
/// its lists at least once, and one reuse saves more than the skin costs a build.
pub const SKIN_CALM: f32 = 0.5;

/// How a step gets its neighbour lists ([`NeighborLists::plan`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ListPlan {
    /// Rebuilt from the last build's candidates ([`NeighborLists::rebuild_from_skin`]), with
    /// no sort and no grid, unless the boundary turns out to have changed.
    Reuse,
    /// Sorted, gridded and built in full; `skin`: with cells h (1 + [`LIST_SKIN`]) wide,
    /// keeping the candidates for later reuse, else with cells of h.
    Build {
        /// Keep a skin.
        skin: bool,
    },
}

impl ListPlan {
    /// Width of the grids' cells for this plan, in support radii (a reuse keeps the last
    /// build's, which had a skin).
    pub fn cell_factor(self) -> f32 {
        match self {
            ListPlan::Reuse | ListPlan::Build { skin: true } => 1.0 + LIST_SKIN,
            ListPlan::Build { skin: false } => 1.0,
        }
    }
}

/// Particles closer than this fraction of h count as coincident: their kernel gradient is
/// replaced by one along a direction picked from the pair, so pressure can separate them.
pub const COINCIDENT: f32 = 1.0e-3;

/// The gradient used between two (nearly) coincident fluid particles i and j: the kernel
/// gradient at distance `distance` along a direction picked from the pair, antisymmetric in
/// (i, j). Without it the gradient vanishes, pressure cannot separate the particles and they
/// stay stuck together at any density.
#[inline]
fn coincident_gradient<K: Kernel>(kernel: &K, i: usize, j: usize, distance: f32) -> Vec3 {
    let (lo, hi, sign) = if i < j { (i, j, 1.0) } else { (j, i, -1.0) };
    let mut x = (lo as u64) << 32 | hi as u64;
    x ^= x >> 33;
    x = x.wrapping_mul(0xff51_afd7_ed55_8ccd);
    x ^= x >> 33;
    let a = (x & 0xffff) as f32 / 65536.0 * std::f32::consts::TAU;
    let z = ((x >> 16) & 0xffff) as f32 / 32768.0 - 1.0;
    let s = (1.0 - z * z).max(0.0).sqrt();
    let dir = Vec3::new(s * a.cos(), s * a.sin(), z) * sign;
    kernel.grad_w(dir * distance, distance)
}

/// Grows `lists` to a quarter more than they hold when they are fuller than that: a chunk's
/// lists swell and shrink a little from step to step, and with the room they stop growing
/// (allocating) once the water has settled, whichever way rounding has led it.
#[inline]
fn keep_headroom<T>(lists: &mut Vec<T>) {
    let want = lists.len() + lists.len() / 4;
    if lists.capacity() < want {
        lists.reserve(want - lists.len());
    }
}

/// What a build sums over one particle's neighbours: its density and the kernel-gradient sums
/// of [`DensityFields`], in the order the pairs are added (a full build and a rebuild from the
/// skin add them the same way).
struct ParticleSums {
    rho: f32,
    grad_sum: Vec3,
    grad_sq: f32,
    b_grad: Vec3,
    b_rate: f32,
    neighbors: u32,
}

impl ParticleSums {
    /// The sums of a particle with no neighbour: its own kernel value (volume `volume`).
    #[inline]
    fn new(w0: f32, volume: f32) -> Self {
        Self {
            rho: w0 * volume,
            grad_sum: Vec3::ZERO,
            grad_sq: 0.0,
            b_grad: Vec3::ZERO,
            b_rate: 0.0,
            neighbors: 0,
        }
    }

    /// Adds fluid neighbour `j` of particle `i` at x_ij, |x_ij|² = `r2` < h², and pushes it
    /// to `list`; pairs closer than `coincident` get [`coincident_gradient`].
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn fluid_pair<K: Kernel>(
        &mut self,
        kernel: &K,
        (i, j): (usize, usize),
        x_ij: Vec3,
        r2: f32,
        volume: f32,
        (coincident, coincident2): (f32, f32),
        list: &mut Vec<Neighbor>,
    ) {
        self.neighbors += 1;
        let r = r2.sqrt();
        let (w, grad) = kernel.w_and_grad(x_ij, r);
        self.rho += volume * w;
        let grad = if r2 > coincident2 {
            grad
        } else {
            coincident_gradient(kernel, i, j, coincident)
        };
        self.grad_sum += grad * volume;
        self.grad_sq += grad.length_squared();
        list.push(Neighbor::new(j, grad));
    }

    /// Adds boundary neighbour `j` at x_ij (within h) with volume `psi` and, if it moves,
    /// velocity `velocity`, and pushes it to `list`.
    #[inline(always)]
    fn boundary_pair<K: Kernel>(
        &mut self,
        kernel: &K,
        j: usize,
        x_ij: Vec3,
        psi: f32,
        velocity: Option<Vec3>,
        list: &mut Vec<Neighbor>,
    ) {
        self.neighbors += 1;
        let r = x_ij.length();
        let (w, grad) = kernel.w_and_grad(x_ij, r);
        self.rho += psi * w;
        let psi_grad = grad * psi;
        self.b_grad += psi_grad;
        if let Some(v) = velocity {
            self.b_rate += v.dot(psi_grad);
        }
        list.push(Neighbor::new(j, grad));
    }
}

/// One neighbour: its index (fluid or boundary) and ∇W(x_i − x_j), packed in one aligned
/// 16-byte SIMD word (the gradient in x, y, z; the index in w) so that the solves' pair loops
/// load a neighbour with one instruction and sum in SIMD lanes ([`Neighbor::grad_simd`]).
///
/// The index is kept as the bits of a normal float (`INDEX_BITS | index`, never a denormal,
/// an infinity or a NaN), so the w lane those loops compute alongside costs no slow path.
#[derive(Clone, Copy, Default, PartialEq)]
#[repr(transparent)]
pub struct Neighbor(Vec4);

/// The float exponent bits set in a [`Neighbor`]'s w lane: the lane holds 2.0 or more.
const INDEX_BITS: u32 = 0x4000_0000;

impl Neighbor {
    /// The largest index a neighbour can hold (about 10⁹: more than any particle budget,
    /// [`crate::settings::MAX_PARTICLE_BUDGET`]); the w lane stays a finite float below it.
    pub const MAX_INDEX: usize = 0x3F7F_FFFF;

    /// Neighbour `index` (at most [`Neighbor::MAX_INDEX`]) with kernel gradient `grad`.
    #[inline(always)]
    pub fn new(index: usize, grad: Vec3) -> Self {
        debug_assert!(
            index <= Self::MAX_INDEX,
            "neighbour index {index} out of range"
        );
        Self(grad.extend(f32::from_bits(INDEX_BITS | index as u32)))
    }

    /// Index of the neighbour in the fluid or boundary arrays.
    #[inline(always)]
    pub fn index(self) -> usize {
        (self.0.w.to_bits() & !INDEX_BITS) as usize
    }

    /// Kernel gradient with respect to x_i.
    #[inline(always)]
    pub fn grad(self) -> Vec3 {
        self.0.truncate()
    }

    /// The kernel gradient in SIMD lanes x, y, z; lane w holds a finite float that means
    /// nothing (sums over it must drop it, as [`Vec3A`]'s do).
    #[inline(always)]
    pub fn grad_simd(self) -> Vec3A {
        Vec3A::from_vec4(self.0)
    }
}

// every fluid particle a world may hold has an index a neighbour can keep
const _: () = assert!(Neighbor::MAX_INDEX >= crate::settings::MAX_PARTICLE_BUDGET);

impl std::fmt::Debug for Neighbor {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Neighbor")
            .field("index", &self.index())
            .field("grad", &self.grad())
            .finish()
    }
}

/// The neighbour lists of [`CHUNK`] consecutive particles.
#[derive(Debug, Default, Clone)]
pub struct NeighborChunk {
    fluid_start: Vec<u32>,
    fluid: Vec<Neighbor>,
    boundary_start: Vec<u32>,
    boundary: Vec<Neighbor>,
    candidates: Vec<u32>,
    skin_fluid_start: Vec<u32>,
    skin_fluid: Vec<u32>,
    skin_boundary_start: Vec<u32>,
    skin_boundary: Vec<u32>,
    /// Boundary particles in the cells this chunk read first in the current build.
    boundary_read: usize,
}

impl NeighborChunk {
    /// Fluid neighbours of the chunk's `local`-th particle.
    #[inline]
    pub fn fluid(&self, local: usize) -> &[Neighbor] {
        &self.fluid[self.fluid_start[local] as usize..self.fluid_start[local + 1] as usize]
    }

    /// Boundary neighbours of the chunk's `local`-th particle.
    #[inline]
    pub fn boundary(&self, local: usize) -> &[Neighbor] {
        &self.boundary[self.boundary_start[local] as usize..self.boundary_start[local + 1] as usize]
    }
}

/// Neighbour lists of all fluid particles.
#[derive(Debug, Default, Clone)]
pub struct NeighborLists {
    chunks: Vec<NeighborChunk>,
    active: usize,
    particles: usize,
    read: ReadStamps,
    boundary_active: usize,
    /// Positions at the last full build, and the skin it kept (m; 0 for a plain build).
    skin_origin: Vec<Vec3>,
    skin_width: f32,
    /// Support radius of the last full build.
    skin_h: f32,
    /// Boundary particles at the last full build.
    skin_boundary_len: usize,
    /// Rebuilds from the skin since the last full build.
    reuses_since_build: u32,
    /// Consecutive skin builds that were followed by no reuse.
    skin_misses: u32,
    /// Full builds and rebuilds from the skin since the lists were made.
    counts: (u64, u64),
}

/// For each boundary cell, indexed by its first particle: the build that last read it.
/// A clone starts afresh (every cell unread).
#[derive(Debug, Default)]
struct ReadStamps {
    stamps: Vec<AtomicU32>,
    build: u32,
}

impl Clone for ReadStamps {
    fn clone(&self) -> Self {
        Self::default()
    }
}

impl ReadStamps {
    /// Starts a build over `len` boundary particles; returns the stamps and this build's mark.
    fn begin(&mut self, len: usize) -> (&[AtomicU32], u32) {
        self.build = self.build.wrapping_add(1);
        if self.build == 0 {
            self.stamps.iter_mut().for_each(|s| *s.get_mut() = 0);
            self.build = 1;
        }
        if self.stamps.len() < len {
            self.stamps.resize_with(len, AtomicU32::default);
        }
        (&self.stamps[..len], self.build)
    }
}

/// What the build computes per particle besides the lists.
pub struct DensityFields<'a> {
    /// Normalised density ρ/ρ0 (fluid and boundary contributions, self term included).
    pub density: &'a mut [f32],
    /// Σ_j V∇W_ij + Σ_b Ψ_b∇W_ib, the gradient of the density with respect to the particle's
    /// own position (what DFSPH's factor and similar diagonals are built from).
    pub gradient_sum: &'a mut [Vec3],
    /// Σ_j |V∇W_ij|² over the fluid neighbours.
    pub gradient_square_sum: &'a mut [f32],
    /// Σ_b Ψ_b∇W_ib, the boundary's part of `gradient_sum`.
    pub boundary_gradient_sum: &'a mut [Vec3],
    /// Σ_b Ψ_b v_b·∇W_ib: what the boundary's motion takes off the particle's density rate
    /// v_i·Σ_b Ψ_b∇W_ib (zero where the boundary rests).
    pub boundary_motion_rate: &'a mut [f32],
    /// Number of neighbours (fluid + boundary).
    pub neighbor_count: &'a mut [u32],
}

impl DensityFields<'_> {
    /// Runs `f(chunk index, chunk, the fields of its particles)` for every chunk of `chunks`
    /// in parallel: the fields split into [`CHUNK`]-long pieces, one per chunk.
    fn par_chunks(
        self,
        chunks: &mut [NeighborChunk],
        f: impl Fn(usize, &mut NeighborChunk, DensityFields<'_>) + Sync + Send,
    ) {
        chunks
            .par_iter_mut()
            .zip(self.density.par_chunks_mut(CHUNK))
            .zip(self.gradient_sum.par_chunks_mut(CHUNK))
            .zip(self.gradient_square_sum.par_chunks_mut(CHUNK))
            .zip(self.neighbor_count.par_chunks_mut(CHUNK))
            .zip(self.boundary_gradient_sum.par_chunks_mut(CHUNK))
            .zip(self.boundary_motion_rate.par_chunks_mut(CHUNK))
            .enumerate()
            .for_each(
                |(
                    ci,
                    (
                        (((((chunk, density), gradient_sum), gradient_square_sum), count), b_grad),
                        b_rate,
                    ),
                )| {
                    let fields = DensityFields {
                        density,
                        gradient_sum,
                        gradient_square_sum,
                        boundary_gradient_sum: b_grad,
                        boundary_motion_rate: b_rate,
                        neighbor_count: count,
                    };
                    f(ci, chunk, fields);
                },
            );
    }
}

impl NeighborLists {
    /// Number of particles the lists were built for.
    pub fn len(&self) -> usize {
        self.particles
    }

    /// True if built for no particles.
    pub fn is_empty(&self) -> bool {
        self.particles == 0
    }

    /// Fluid neighbours of particle `i`.
    pub fn fluid(&self, i: usize) -> &[Neighbor] {
        self.chunks[i / CHUNK].fluid(i % CHUNK)
    }

    /// Boundary neighbours of particle `i`.
    pub fn boundary(&self, i: usize) -> &[Neighbor] {
        self.chunks[i / CHUNK].boundary(i % CHUNK)
    }

    /// Boundary particles the last build read: those in the grid cells in or next to a cell
    /// that holds fluid (the other boundary particles cost it nothing).
    pub fn boundary_active(&self) -> usize {
        self.boundary_active
    }

    /// Total number of fluid–fluid entries (each pair counted twice).
    pub fn fluid_pairs(&self) -> usize {
        self.chunks[..self.active]
            .iter()
            .map(|c| c.fluid.len())
            .sum()
    }

    /// Builds the lists for cell-sorted `position` (with `grid` built over it) and boundary
    /// particles `boundary`, and computes densities (fluid particle rest volume `volume`) and
    /// the kernel-gradient sums of [`DensityFields`].
    pub fn build<K: Kernel>(
        &mut self,
        kernel: &K,
        position: &[Vec3],
        grid: &CellGrid,
        boundary: &Boundaries,
        volume: f32,
        out: DensityFields<'_>,
    ) {
        let n = position.len();
        self.particles = n;
        self.active = n.div_ceil(CHUNK);
        if self.chunks.len() < self.active {
            self.chunks.resize_with(self.active, Default::default);
        }
        let h = kernel.support_radius();
        let h2 = h * h;
        // the candidates are kept out to the cell size (at least h)
        let skin_radius = grid.cell_size().max(h);
        let skin = skin_radius > h;
        let hs2 = skin_radius * skin_radius;
        let inv_cell = grid.inv_cell_size();
        let w0 = kernel.w_zero();
        let coincident = COINCIDENT * h;
        let coincident2 = coincident * coincident;
        let b_pos = &boundary.position;
        let b_vol = &boundary.volume;
        let b_vel = &boundary.velocity;
        // the boundary particles before this index rest: their motion term is zero
        let moving_from = boundary.moving_start();
        let b_grid = &boundary.grid;
        let k_grid = &boundary.kinematic_grid;
        let k_offset = boundary.static_len() as u32;
        let has_boundary = !b_pos.is_empty();
        // the three grids share the keys of the 27 cells
        assert!(
            !has_boundary
                || (b_grid.cell_size() == grid.cell_size()
                    && k_grid.cell_size() == grid.cell_size()),
            "the boundary grids' cells ({}, {}) differ from the fluid grid's ({})",
            b_grid.cell_size(),
            k_grid.cell_size(),
            grid.cell_size()
        );
        let (read, build) = self.read.begin(b_pos.len());
        out.par_chunks(&mut self.chunks[..self.active], |ci, chunk, fields| {
            let DensityFields {
                density,
                gradient_sum,
                gradient_square_sum,
                boundary_gradient_sum,
                boundary_motion_rate,
                neighbor_count: count,
            } = fields;
            // the constants in locals, not read through the closure's references
            // (which the pushes below make the compiler reload per candidate)
            let (kernel, h2, volume, coincident2) = (*kernel, h2, volume, coincident2);
            let first = ci * CHUNK;
            chunk.boundary_read = 0;
            chunk.skin_fluid.clear();
            chunk.skin_fluid_start.clear();
            chunk.skin_boundary.clear();
            chunk.skin_boundary_start.clear();
            chunk.skin_fluid_start.push(0);
            chunk.skin_boundary_start.push(0);
            if skin {
                // skin builds are rare: their candidate lists get room for the
                // (1 + skin)³ ≈ 1.16 times as many candidates as the largest lists
                // within h this chunk has held, so that they do not grow (allocate)
                // build after build
                let room = |lists: usize| lists + lists / 4;
                chunk.skin_fluid.reserve(room(chunk.fluid.capacity()));
                chunk.skin_boundary.reserve(room(chunk.boundary.capacity()));
                chunk.skin_fluid_start.reserve(CHUNK + 1);
                chunk.skin_boundary_start.reserve(CHUNK + 1);
            }
            chunk.fluid.clear();
            chunk.fluid_start.clear();
            chunk.boundary.clear();
            chunk.boundary_start.clear();
            chunk.fluid_start.push(0);
            chunk.boundary_start.push(0);
            let mut fluid_cells = [(0u32, 0u32); 27];
            // static cells, then kinematic cells
            let mut boundary_cells = [(0u32, 0u32); 54];
            // the smallest box around each of those cells' particles
            let mut boundary_boxes = [(Vec3::ZERO, Vec3::ZERO); 54];
            let (mut nf, mut nb) = (0, 0);
            let mut last_key = u64::MAX;
            for local in 0..density.len() {
                let i = first + local;
                let xi = position[i];
                let key = grid.key_of(i);
                if key != last_key {
                    last_key = key;
                    let keys = neighbor_keys(cell_of(xi, inv_cell));
                    // the three grids share the keys of the 27 cells
                    nf = grid.neighborhood_of(&keys, &mut fluid_cells);
                    nb = 0;
                    if has_boundary {
                        nb = b_grid.neighborhood_bounded(
                            &keys,
                            &mut boundary_cells,
                            &mut boundary_boxes,
                        );
                        let nk = k_grid.neighborhood_bounded(
                            &keys,
                            &mut boundary_cells[nb..],
                            &mut boundary_boxes[nb..],
                        );
                        for to in &mut boundary_cells[nb..nb + nk] {
                            *to = (to.0 + k_offset, to.1 + k_offset);
                        }
                        nb += nk;
                        // a cell another cell of the build read is marked already:
                        // the plain load spares most cells the atomic swap
                        for &(a, b) in &boundary_cells[..nb] {
                            let stamp = &read[a as usize];
                            if stamp.load(Ordering::Relaxed) != build
                                && stamp.swap(build, Ordering::Relaxed) != build
                            {
                                chunk.boundary_read += (b - a) as usize;
                            }
                        }
                    }
                }
                let mut sums = ParticleSums::new(w0, volume);
                // Gather the candidates within h without branching on the distance
                // (a branch taken for about one candidate in seven mispredicts often),
                // then evaluate the kernel for those only.
                let total: usize = fluid_cells[..nf]
                    .iter()
                    .chain(&boundary_cells[..nb])
                    .map(|&(a, b)| (b - a) as usize)
                    .sum();
                if chunk.candidates.len() < total {
                    chunk.candidates.resize(total, 0);
                }
                let buf = &mut chunk.candidates[..total];
                let mut m = 0;
                for &(a, b) in &fluid_cells[..nf] {
                    let a = a as usize;
                    for (k, xj) in position[a..b as usize].iter().enumerate() {
                        let j = a + k;
                        let r2 = (xi - *xj).length_squared();
                        buf[m] = j as u32;
                        m += usize::from(r2 < hs2) & usize::from(j != i);
                    }
                }
                if skin {
                    chunk.skin_fluid.extend_from_slice(&buf[..m]);
                    chunk.skin_fluid_start.push(chunk.skin_fluid.len() as u32);
                }
                for &j in &buf[..m] {
                    let j = j as usize;
                    let x_ij = xi - position[j];
                    let r2 = x_ij.length_squared();
                    if skin && r2 >= h2 {
                        continue;
                    }
                    sums.fluid_pair(
                        &kernel,
                        (i, j),
                        x_ij,
                        r2,
                        volume,
                        (coincident, coincident2),
                        &mut chunk.fluid,
                    );
                }
                let mut m = 0;
                for (&(a, b), &(lo, hi)) in boundary_cells[..nb].iter().zip(&boundary_boxes[..nb]) {
                    // a cell whose particles all lie h or farther away (a wall's
                    // patch that passes by) holds no neighbour: skip its candidates
                    if (lo - xi).max(xi - hi).max(Vec3::ZERO).length_squared() >= hs2 {
                        continue;
                    }
                    let a = a as usize;
                    for (k, xb) in b_pos[a..b as usize].iter().enumerate() {
                        let r2 = (xi - *xb).length_squared();
                        buf[m] = (a + k) as u32;
                        m += usize::from(r2 < hs2);
                    }
                }
                if skin {
                    chunk.skin_boundary.extend_from_slice(&buf[..m]);
                    chunk
                        .skin_boundary_start
                        .push(chunk.skin_boundary.len() as u32);
                }
                for &j in &buf[..m] {
                    let j = j as usize;
                    let x_ij = xi - b_pos[j];
                    if skin && x_ij.length_squared() >= h2 {
                        continue;
                    }
                    let velocity = (j >= moving_from).then(|| b_vel[j]);
                    sums.boundary_pair(&kernel, j, x_ij, b_vol[j], velocity, &mut chunk.boundary);
                }
                chunk.fluid_start.push(chunk.fluid.len() as u32);
                chunk.boundary_start.push(chunk.boundary.len() as u32);
                density[local] = sums.rho;
                count[local] = sums.neighbors;
                gradient_sum[local] = sums.grad_sum + sums.b_grad;
                boundary_gradient_sum[local] = sums.b_grad;
                boundary_motion_rate[local] = sums.b_rate;
                gradient_square_sum[local] = volume * volume * sums.grad_sq;
            }
            keep_headroom(&mut chunk.fluid);
            keep_headroom(&mut chunk.boundary);
        });
        self.boundary_active = self.chunks[..self.active]
            .iter()
            .map(|c| c.boundary_read)
            .sum();
        // a plain build keeps the positions too: the next plan measures one step's motion
        self.skin_origin.clear();
        self.skin_origin.extend_from_slice(position);
        self.skin_width = if skin { skin_radius - h } else { 0.0 };
        self.skin_h = h;
        self.skin_boundary_len = b_pos.len();
        self.reuses_since_build = 0;
        self.counts.0 += 1;
    }

    /// Full builds and rebuilds from the skin ([`NeighborLists::rebuild_from_skin`]) since
    /// the lists were made.
    pub fn build_counts(&self) -> (u64, u64) {
        self.counts
    }

    /// Decides how this step gets its lists for `position`, support radius `h` and boundary
    /// `boundary`, and counts the decision into the skin's switching:
    ///
    /// * [`ListPlan::Reuse`] if the last build kept a skin ([`LIST_SKIN`]), no fluid
    ///   particle has moved half of it since, and the boundary has no kinematic set and as
    ///   many particles (the caller must still check that the boundary's arrays were current:
    ///   `Boundaries::prepare_near` placed nothing);
    /// * otherwise a full build, with a skin if the last build had one and fewer than
    ///   [`SKIN_MISSES`] skin builds in a row went without a reuse, or if the last build was
    ///   plain and this step moved no particle more than [`SKIN_CALM`] of the reuse limit.
    ///   A boundary with a kinematic set never reuses and builds plain.
    pub fn plan(&mut self, h: f32, position: &[Vec3], boundary: &Boundaries) -> ListPlan {
        if boundary.has_kinematic() {
            self.skin_misses = 0;
            return ListPlan::Build { skin: false };
        }
        let limit = 0.5 * LIST_SKIN * h;
        let comparable = self.skin_h == h
            && position.len() == self.particles
            && self.skin_origin.len() == position.len()
            && !position.is_empty();
        // the largest move since the last build; a non-finite position counts as infinitely
        // far (a build, which leaves it out of every list, not a reuse that would sum it in)
        let moved = comparable.then(|| {
            position
                .par_iter()
                .with_min_len(1024)
                .zip(self.skin_origin.par_iter())
                .map(|(x, o)| {
                    let d2 = (*x - *o).length_squared();
                    if d2.is_finite() { d2 } else { f32::INFINITY }
                })
                .reduce(|| 0.0, f32::max)
                .sqrt()
        });
        let had_skin = self.skin_width > 0.0;
        if had_skin
            && boundary.position.len() == self.skin_boundary_len
            && moved.is_some_and(|m| m < limit)
        {
            return ListPlan::Reuse;
        }
        let skin = if had_skin {
            if self.reuses_since_build == 0 {
                self.skin_misses += 1;
            } else {
                self.skin_misses = 0;
            }
            self.skin_misses < SKIN_MISSES
        } else {
            self.skin_misses = 0;
            moved.is_some_and(|m| m < SKIN_CALM * limit)
        };
        ListPlan::Build { skin }
    }

    /// Rebuilds the lists, densities and [`DensityFields`] like [`NeighborLists::build`],
    /// from the candidates the last build kept instead of the grid's cells; only valid where
    /// [`NeighborLists::plan`] chose [`ListPlan::Reuse`]. The results are those of a build over the same
    /// cells: the same neighbours in the same order.
    pub fn rebuild_from_skin<K: Kernel>(
        &mut self,
        kernel: &K,
        position: &[Vec3],
        boundary: &Boundaries,
        volume: f32,
        out: DensityFields<'_>,
    ) {
        self.counts.1 += 1;
        self.reuses_since_build += 1;
        let h = kernel.support_radius();
        let h2 = h * h;
        let w0 = kernel.w_zero();
        let coincident = COINCIDENT * h;
        let coincident2 = coincident * coincident;
        let b_pos = &boundary.position;
        let b_vol = &boundary.volume;
        let b_vel = &boundary.velocity;
        let moving_from = boundary.moving_start();
        out.par_chunks(&mut self.chunks[..self.active], |ci, chunk, fields| {
            let DensityFields {
                density,
                gradient_sum,
                gradient_square_sum,
                boundary_gradient_sum,
                boundary_motion_rate,
                neighbor_count: count,
            } = fields;
            let (kernel, h2, volume, coincident2) = (*kernel, h2, volume, coincident2);
            let first = ci * CHUNK;
            chunk.fluid.clear();
            chunk.fluid_start.clear();
            chunk.boundary.clear();
            chunk.boundary_start.clear();
            chunk.fluid_start.push(0);
            chunk.boundary_start.push(0);
            for local in 0..density.len() {
                let i = first + local;
                let xi = position[i];
                let mut sums = ParticleSums::new(w0, volume);
                let (a, b) = (
                    chunk.skin_fluid_start[local] as usize,
                    chunk.skin_fluid_start[local + 1] as usize,
                );
                for &j in &chunk.skin_fluid[a..b] {
                    let j = j as usize;
                    let x_ij = xi - position[j];
                    let r2 = x_ij.length_squared();
                    if r2 >= h2 {
                        continue;
                    }
                    sums.fluid_pair(
                        &kernel,
                        (i, j),
                        x_ij,
                        r2,
                        volume,
                        (coincident, coincident2),
                        &mut chunk.fluid,
                    );
                }
                let (a, b) = (
                    chunk.skin_boundary_start[local] as usize,
                    chunk.skin_boundary_start[local + 1] as usize,
                );
                for &j in &chunk.skin_boundary[a..b] {
                    let j = j as usize;
                    let x_ij = xi - b_pos[j];
                    if x_ij.length_squared() >= h2 {
                        continue;
                    }
                    let velocity = (j >= moving_from).then(|| b_vel[j]);
                    sums.boundary_pair(&kernel, j, x_ij, b_vol[j], velocity, &mut chunk.boundary);
                }
                chunk.fluid_start.push(chunk.fluid.len() as u32);
                chunk.boundary_start.push(chunk.boundary.len() as u32);
                density[local] = sums.rho;
                count[local] = sums.neighbors;
                gradient_sum[local] = sums.grad_sum + sums.b_grad;
                boundary_gradient_sum[local] = sums.b_grad;
                boundary_motion_rate[local] = sums.b_rate;
                gradient_square_sum[local] = volume * volume * sums.grad_sq;
            }
            keep_headroom(&mut chunk.fluid);
            keep_headroom(&mut chunk.boundary);
        });
    }

    /// Runs `f(i, fluid_neighbors, boundary_neighbors, &mut out[i])` for every particle in
    /// parallel and returns the sum of what it returns.
    pub fn par_update<T: Send>(
        &self,
        out: &mut [T],
        f: impl Fn(usize, &[Neighbor], &[Neighbor], &mut T) -> f64 + Sync + Send,
    ) -> f64 {
        debug_assert_eq!(out.len(), self.particles);
        self.chunks[..self.active]
            .par_iter()
            .zip(out.par_chunks_mut(CHUNK))
            .enumerate()
            .map(|(ci, (chunk, out))| {
                let mut sum = 0.0;
                for (local, o) in out.iter_mut().enumerate() {
                    sum += f(
                        ci * CHUNK + local,
                        chunk.fluid(local),
                        chunk.boundary(local),
                        o,
                    );
                }
                sum
            })
            .sum()
    }

    /// Like [`NeighborLists::par_update`] with two output arrays.
    pub fn par_update2<A: Send, B: Send>(
        &self,
        out_a: &mut [A],
        out_b: &mut [B],
        f: impl Fn(usize, &[Neighbor], &[Neighbor], &mut A, &mut B) -> f64 + Sync + Send,
    ) -> f64 {
        debug_assert_eq!(out_a.len(), self.particles);
        debug_assert_eq!(out_b.len(), self.particles);
        self.chunks[..self.active]
            .par_iter()
            .zip(out_a.par_chunks_mut(CHUNK))
            .zip(out_b.par_chunks_mut(CHUNK))
            .enumerate()
            .map(|(ci, ((chunk, a), b))| {
                let mut sum = 0.0;
                for (local, (a, b)) in a.iter_mut().zip(b.iter_mut()).enumerate() {
                    sum += f(
                        ci * CHUNK + local,
                        chunk.fluid(local),
                        chunk.boundary(local),
                        a,
                        b,
                    );
                }
                sum
            })
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_neighbour_keeps_its_index_and_gradient_with_a_normal_float_in_w() {
        let grad = Vec3::new(-1.5e-3, 2.0e7, -0.0);
        for index in [0, 1, 12_345, 50_000_000, Neighbor::MAX_INDEX] {
            let n = Neighbor::new(index, grad);
            assert_eq!(n.index(), index);
            assert_eq!(n.grad(), grad);
            assert_eq!(Vec3::from(n.grad_simd()), grad);
            // what the pair loops compute alongside in lane w must not take a slow path
            let w = n.0.w;
            assert!(w.is_normal() && w >= 2.0, "index {index}: w lane {w}");
        }
        assert_eq!(std::mem::size_of::<Neighbor>(), 16);
        assert_eq!(std::mem::align_of::<Neighbor>(), 16);
    }
    use crate::boundary::{BoundaryMotion, BoundarySet, Pose};
    use crate::kernel::CubicSpline;
    use glam::Quat;

    /// Tiny deterministic generator (xorshift64*).
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> f32 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            ((self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 40) as f32) / (1u64 << 24) as f32
        }
        fn vec(&mut self, scale: f32) -> Vec3 {
            Vec3::new(self.next(), self.next(), self.next()) * scale
        }
    }

    /// Lists for `points` with a static set `boundary_pts` and kinematic sets `kinematic`
    /// (local points and pose), the grids' cells `cell_factor` h wide.
    fn lists_for(
        points: &mut Vec<Vec3>,
        boundary_pts: Vec<Vec3>,
        kinematic: Vec<(Vec<Vec3>, Pose)>,
        h: f32,
        cell_factor: f32,
    ) -> (NeighborLists, Boundaries, Vec<f32>) {
        let k = CubicSpline::new(h);
        let mut grid = CellGrid::new(h * cell_factor);
        grid.build(points);
        let mut b = Boundaries::default();
        b.set_cell_factor(cell_factor);
        if !boundary_pts.is_empty() {
            b.add(BoundarySet::new(
                "b",
                BoundaryMotion::Static,
                boundary_pts,
                Pose::default(),
            ));
        }
        for (local, pose) in kinematic {
            b.add(BoundarySet::new(
                "k",
                BoundaryMotion::Kinematic,
                local,
                pose,
            ));
        }
        let (lo, hi) = points
            .iter()
            .fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(*p), hi.max(*p))
            });
        b.prepare_near(&k, 0, Some((lo, hi)));
        let n = points.len();
        let (mut d, mut c) = (vec![0.0; n], vec![0; n]);
        let (mut g, mut sq) = (vec![Vec3::ZERO; n], vec![0.0; n]);
        let mut lists = NeighborLists::default();
        lists.build(
            &k,
            points,
            &grid,
            &b,
            1e-3,
            DensityFields {
                density: &mut d,
                gradient_sum: &mut g,
                gradient_square_sum: &mut sq,
                boundary_gradient_sum: &mut vec![Vec3::ZERO; n],
                boundary_motion_rate: &mut vec![0.0; n],
                neighbor_count: &mut c,
            },
        );
        (lists, b, d)
    }

    #[test]
    fn neighbours_equal_brute_force_on_random_clouds() {
        let h = 0.1;
        let mut rng = Rng(0x1234_5678_9abc_def1);
        // a dense cloud, points exactly on cell borders, and far-out points (negative cells too)
        let mut pts: Vec<Vec3> = (0..3000).map(|_| rng.vec(0.6) - Vec3::splat(0.1)).collect();
        for i in 0..200 {
            let c = (i % 10) as f32 * h;
            pts.push(Vec3::new(c, (i / 10 % 5) as f32 * h, 0.3));
            pts.push(Vec3::new(c + 1e-7, 0.2, (i / 50) as f32 * h - 1e-7));
        }
        pts.push(Vec3::new(5000.0, -3000.0, 12.0));
        pts.push(Vec3::new(5000.05, -3000.0, 12.0));
        pts.push(Vec3::new(-7.0, 1e4, -2.0));
        let bpts: Vec<Vec3> = (0..800).map(|_| rng.vec(0.8) - Vec3::splat(0.2)).collect();
        // kinematic sets: one turned and moved into the cloud, one far from every point (left
        // out), one next to the far-out points
        let turned = Pose {
            translation: Vec3::new(0.2, 0.1, 0.3),
            rotation: Quat::from_rotation_y(0.7) * Quat::from_rotation_x(-0.3),
        };
        let far = Pose {
            translation: Vec3::new(-50.0, 3.0, 8.0),
            ..Default::default()
        };
        let by_the_far_points = Pose {
            translation: Vec3::new(5000.0, -3000.05, 12.0),
            ..Default::default()
        };
        let kinematic = vec![
            (
                (0..400).map(|_| rng.vec(0.5) - Vec3::splat(0.25)).collect(),
                turned,
            ),
            ((0..300).map(|_| rng.vec(0.5)).collect(), far),
            ((0..50).map(|_| rng.vec(0.1)).collect(), by_the_far_points),
        ];
        // cells of h, and cells of h (1 + skin) as a build that keeps a skin has them
        for factor in [1.0, 1.0 + LIST_SKIN] {
            let (lists, b, _) = lists_for(&mut pts, bpts.clone(), kinematic.clone(), h, factor);
            assert_eq!(
                b.position.len(),
                800 + 400 + 50,
                "only the far kinematic set is left out"
            );
            assert_eq!(b.static_len(), 800);
            // the particles read: those in the cells in or next to a cell with fluid
            let cell = |p: Vec3| crate::grid::cell_of(p, 1.0 / (factor * h));
            let near = b
                .position
                .iter()
                .filter(|q| {
                    let c = cell(**q);
                    pts.iter().any(|p| (cell(*p) - c).abs().max_element() <= 1)
                })
                .count();
            assert_eq!(lists.boundary_active(), near);
            let mut total = 0;
            for i in 0..pts.len() {
                let mut got: Vec<u32> = lists.fluid(i).iter().map(|n| n.index() as u32).collect();
                got.sort_unstable();
                let want: Vec<u32> = (0..pts.len() as u32)
                    .filter(|&j| {
                        j as usize != i && (pts[i] - pts[j as usize]).length_squared() < h * h
                    })
                    .collect();
                assert_eq!(got, want, "fluid neighbours of {i} at {}", pts[i]);
                let mut got_b: Vec<u32> =
                    lists.boundary(i).iter().map(|n| n.index() as u32).collect();
                got_b.sort_unstable();
                let want_b: Vec<u32> = (0..b.position.len() as u32)
                    .filter(|&j| (pts[i] - b.position[j as usize]).length_squared() < h * h)
                    .collect();
                assert_eq!(got_b, want_b, "boundary neighbours of {i}");
                total += got.len();
            }
            assert!(
                total > 10 * pts.len(),
                "the cloud is dense enough to test something"
            );
            let far = pts.iter().position(|p| p.x == 5000.0).unwrap();
            assert_eq!(lists.fluid(far).len(), 1);
        }
    }

    #[test]
    fn boundary_sums_equal_brute_force_with_moving_walls() {
        let h = 0.1;
        let k = CubicSpline::new(h);
        let volume = 1e-3;
        // a static wall at rest or sliding along itself (a conveyor), and a kinematic set that
        // moves and spins
        for conveyor in [false, true] {
            let mut rng = Rng(0x0bad_cafe_f00d_1234);
            let mut pts: Vec<Vec3> = (0..1500).map(|_| rng.vec(0.5)).collect();
            let mut grid = CellGrid::new(h);
            grid.build(&mut pts);
            let mut b = Boundaries::default();
            let floor: Vec<Vec3> = (0..600)
                .map(|_| rng.vec(0.6) * Vec3::new(1.0, 0.1, 1.0))
                .collect();
            let id = b.add(BoundarySet::new(
                "floor",
                BoundaryMotion::Static,
                floor,
                Pose::default(),
            ));
            if conveyor {
                b.get_mut(id).unwrap().linear_velocity = Vec3::new(0.7, 0.0, -0.2);
            }
            let paddle: Vec<Vec3> = (0..300).map(|_| rng.vec(0.2)).collect();
            let id = b.add(BoundarySet::new(
                "paddle",
                BoundaryMotion::Kinematic,
                paddle,
                Pose {
                    translation: Vec3::new(0.2, 0.2, 0.2),
                    rotation: Quat::from_rotation_z(0.4),
                },
            ));
            let set = b.get_mut(id).unwrap();
            set.linear_velocity = Vec3::new(-0.5, 0.3, 0.1);
            set.angular_velocity = Vec3::new(0.0, 2.0, 1.0);
            b.prepare_near(&k, 0, None);
            assert_eq!(b.moving_start(), if conveyor { 0 } else { 600 });
            let n = pts.len();
            let (mut d, mut c) = (vec![0.0; n], vec![0; n]);
            let (mut g, mut sq) = (vec![Vec3::ZERO; n], vec![0.0; n]);
            let (mut bg, mut br) = (vec![Vec3::ZERO; n], vec![0.0; n]);
            NeighborLists::default().build(
                &k,
                &pts,
                &grid,
                &b,
                volume,
                DensityFields {
                    density: &mut d,
                    gradient_sum: &mut g,
                    gradient_square_sum: &mut sq,
                    boundary_gradient_sum: &mut bg,
                    boundary_motion_rate: &mut br,
                    neighbor_count: &mut c,
                },
            );
            let mut moving_rates = 0;
            for i in 0..n {
                let (mut want_g, mut want_r) = (Vec3::ZERO, 0.0);
                for (j, xb) in b.position.iter().enumerate() {
                    let x = pts[i] - *xb;
                    if x.length_squared() < h * h {
                        let psi_grad = k.grad_w(x, x.length()) * b.volume[j];
                        want_g += psi_grad;
                        want_r += b.velocity[j].dot(psi_grad);
                    }
                }
                let mut fluid = Vec3::ZERO;
                for (j, xj) in pts.iter().enumerate() {
                    let x = pts[i] - *xj;
                    if j != i && x.length_squared() < h * h {
                        fluid += k.grad_w(x, x.length()) * volume;
                    }
                }
                let scale = 1.0 + want_g.length() + fluid.length();
                assert!(
                    (bg[i] - want_g).length() < 1e-4 * scale,
                    "{i}: {} against {want_g}",
                    bg[i]
                );
                assert!(
                    (g[i] - fluid - want_g).length() < 1e-4 * scale,
                    "{i}: gradient sum"
                );
                assert!(
                    (br[i] - want_r).abs() < 1e-4 * (1.0 + want_r.abs()),
                    "{i}: {} against {want_r}",
                    br[i]
                );
                moving_rates += usize::from(want_r.abs() > 1.0);
            }
            assert!(
                moving_rates > 50,
                "the moving walls reach many particles: {moving_rates}"
            );
        }
    }

    #[test]
    fn lattice_density_is_rest_density_inside() {
        let d = 0.05;
        let mut pts = crate::emitter::lattice(Vec3::ZERO, [12, 12, 12], d);
        let k = CubicSpline::new(2.0 * d);
        let mut grid = CellGrid::new(2.0 * d);
        grid.build(&mut pts);
        let n = pts.len();
        let (mut rho, mut c) = (vec![0.0; n], vec![0; n]);
        let (mut g, mut sq) = (vec![Vec3::ZERO; n], vec![0.0; n]);
        let mut lists = NeighborLists::default();
        lists.build(
            &k,
            &pts,
            &grid,
            &Boundaries::default(),
            d * d * d,
            DensityFields {
                density: &mut rho,
                gradient_sum: &mut g,
                gradient_square_sum: &mut sq,
                boundary_gradient_sum: &mut vec![Vec3::ZERO; n],
                boundary_motion_rate: &mut vec![0.0; n],
                neighbor_count: &mut c,
            },
        );
        let centre = pts
            .iter()
            .position(|p| (*p - Vec3::splat(0.3)).length() < 1e-4)
            .unwrap();
        assert!((rho[centre] - 1.0).abs() < 0.01, "{}", rho[centre]);
        // inside a full lattice the density gradient vanishes by symmetry; its square sum
        // (the DFSPH diagonal) does not
        assert!(g[centre].length() * d < 1e-4, "{}", g[centre]);
        assert!(sq[centre] * d * d > 0.1, "{}", sq[centre] * d * d);
    }

    /// The fluid and boundary neighbours of particle `i` closer than `h`, by brute force,
    /// and its density ρ/ρ0 (fluid volume `volume`).
    fn brute_force(
        k: &CubicSpline,
        i: usize,
        pts: &[Vec3],
        b: &Boundaries,
        volume: f32,
    ) -> (Vec<u32>, Vec<u32>, f32) {
        let h2 = k.support_radius().powi(2);
        let mut rho = k.w_zero() * volume;
        let mut fluid = Vec::new();
        for (j, xj) in pts.iter().enumerate() {
            let r2 = (pts[i] - *xj).length_squared();
            if j != i && r2 < h2 {
                fluid.push(j as u32);
                rho += volume * k.w(r2.sqrt());
            }
        }
        let mut wall = Vec::new();
        for (j, xb) in b.position.iter().enumerate() {
            let r2 = (pts[i] - *xb).length_squared();
            if r2 < h2 {
                wall.push(j as u32);
                rho += b.volume[j] * k.w(r2.sqrt());
            }
        }
        (fluid, wall, rho)
    }

    #[test]
    fn lists_rebuilt_from_the_skin_hold_every_pair_within_h() {
        let h = 0.1;
        let volume = 1e-3;
        let mut rng = Rng(0x5eed_1157_0000_0001);
        let mut pts: Vec<Vec3> = (0..1200).map(|_| rng.vec(0.5)).collect();
        let floor: Vec<Vec3> = (0..500)
            .map(|_| rng.vec(0.6) * Vec3::new(1.0, 0.1, 1.0))
            .collect();
        let (mut lists, b, _) = lists_for(&mut pts, floor, vec![], h, 1.0 + LIST_SKIN);
        let k = CubicSpline::new(h);
        // every particle moves just under half the skin, in a random direction: pairs that
        // were up to a skin beyond h come within it
        let half = 0.5 * LIST_SKIN * h;
        let moved: Vec<Vec3> = pts
            .iter()
            .map(|x| *x + (rng.vec(2.0) - Vec3::ONE).normalize_or_zero() * 0.99 * half)
            .collect();
        assert_eq!(lists.plan(h, &moved, &b), ListPlan::Reuse);
        let n = moved.len();
        let (mut d, mut c) = (vec![0.0; n], vec![0; n]);
        let (mut g, mut sq) = (vec![Vec3::ZERO; n], vec![0.0; n]);
        lists.rebuild_from_skin(
            &k,
            &moved,
            &b,
            volume,
            DensityFields {
                density: &mut d,
                gradient_sum: &mut g,
                gradient_square_sum: &mut sq,
                boundary_gradient_sum: &mut vec![Vec3::ZERO; n],
                boundary_motion_rate: &mut vec![0.0; n],
                neighbor_count: &mut c,
            },
        );
        assert_eq!(lists.build_counts(), (1, 1));
        let mut gained = 0;
        for i in 0..n {
            let (want_fluid, want_wall, want_rho) = brute_force(&k, i, &moved, &b, volume);
            let mut fluid: Vec<u32> = lists.fluid(i).iter().map(|e| e.index() as u32).collect();
            let mut wall: Vec<u32> = lists.boundary(i).iter().map(|e| e.index() as u32).collect();
            fluid.sort_unstable();
            wall.sort_unstable();
            assert_eq!(fluid, want_fluid, "{i}: fluid neighbours");
            assert_eq!(wall, want_wall, "{i}: boundary neighbours");
            assert_eq!(c[i] as usize, fluid.len() + wall.len());
            assert!(
                (d[i] - want_rho).abs() < 1e-5 * want_rho.max(1.0),
                "{i}: density {} against {want_rho}",
                d[i]
            );
            for e in lists.fluid(i) {
                let x = moved[i] - moved[e.index()];
                assert!(
                    (e.grad() - k.grad_w(x, x.length())).length()
                        < 1e-3 * e.grad().length().max(1.0)
                );
            }
            gained += want_fluid
                .iter()
                .filter(|&&j| (pts[i] - pts[j as usize]).length_squared() >= h * h)
                .count();
        }
        assert!(
            gained > 20,
            "pairs that came within h from the skin: {gained}"
        );
        // a particle that moved half the skin or more asks for a full build, as do a
        // non-finite position and a change of the particle count or the support radius
        let mut far = moved.clone();
        far[7] = pts[7] + Vec3::X * 1.01 * half;
        let mut lost = moved.clone();
        lost[3] = Vec3::splat(f32::NAN);
        for (what, x, h) in [
            ("moved far", &far[..], h),
            ("a non-finite position", &lost[..], h),
            ("one particle fewer", &moved[1..], h),
            ("another support radius", &moved[..], 0.9 * h),
        ] {
            assert!(
                matches!(lists.plan(h, x, &b), ListPlan::Build { .. }),
                "{what}: a full build"
            );
        }
    }

    /// Builds `lists` for `points` (sorted here) with the cells `plan` asks for.
    fn build_as_planned(
        lists: &mut NeighborLists,
        plan: ListPlan,
        points: &mut Vec<Vec3>,
        b: &mut Boundaries,
        h: f32,
    ) {
        let k = CubicSpline::new(h);
        let mut grid = CellGrid::new(h * plan.cell_factor());
        grid.build(points);
        b.set_cell_factor(plan.cell_factor());
        b.prepare(&k, 0);
        let n = points.len();
        lists.build(
            &k,
            points,
            &grid,
            b,
            1e-3,
            DensityFields {
                density: &mut vec![0.0; n],
                gradient_sum: &mut vec![Vec3::ZERO; n],
                gradient_square_sum: &mut vec![0.0; n],
                boundary_gradient_sum: &mut vec![Vec3::ZERO; n],
                boundary_motion_rate: &mut vec![0.0; n],
                neighbor_count: &mut vec![0; n],
            },
        );
    }

    #[test]
    fn the_skin_turns_on_where_the_water_is_calm_and_off_where_it_moves_far() {
        let h = 0.1;
        let limit = 0.5 * LIST_SKIN * h;
        let mut rng = Rng(0x5eed_1157_0000_0002);
        let mut pts: Vec<Vec3> = (0..600).map(|_| rng.vec(0.4)).collect();
        let floor: Vec<Vec3> = (0..300)
            .map(|_| rng.vec(0.5) * Vec3::new(1.0, 0.05, 1.0))
            .collect();
        let (mut lists, mut b, _) = lists_for(&mut pts, floor, vec![], h, 1.0);
        let shifted = |pts: &[Vec3], by: f32| -> Vec<Vec3> {
            pts.iter().map(|x| *x + Vec3::X * by).collect()
        };
        // after a plain build: a step that moved a particle more than the calm share of the
        // limit builds plain again, a calmer one builds with a skin
        assert_eq!(
            lists.plan(h, &shifted(&pts, 1.1 * SKIN_CALM * limit), &b),
            ListPlan::Build { skin: false }
        );
        let mut calm = shifted(&pts, 0.9 * SKIN_CALM * limit);
        let plan = lists.plan(h, &calm, &b);
        assert_eq!(plan, ListPlan::Build { skin: true });
        build_as_planned(&mut lists, plan, &mut calm, &mut b, h);
        // within half the skin the lists are reused
        let near = shifted(&calm, 0.9 * limit);
        assert_eq!(lists.plan(h, &near, &b), ListPlan::Reuse);
        // water that moves far every step: the first skin build that no reuse followed
        // keeps the skin, the SKIN_MISSES-th goes back to plain builds
        let mut x = calm;
        for miss in 1..=SKIN_MISSES {
            x = shifted(&x, 2.0 * limit);
            let plan = lists.plan(h, &x, &b);
            assert_eq!(
                plan,
                ListPlan::Build {
                    skin: miss < SKIN_MISSES
                },
                "skin builds in a row without a reuse: {miss}"
            );
            build_as_planned(&mut lists, plan, &mut x, &mut b, h);
        }
        // a kinematic set is placed anew every step: never reused, built plain
        b.add(BoundarySet::new(
            "paddle",
            BoundaryMotion::Kinematic,
            vec![Vec3::ZERO],
            Pose::default(),
        ));
        let still = x.clone();
        assert_eq!(lists.plan(h, &still, &b), ListPlan::Build { skin: false });
    }
}
