//! Uniform grid for neighbour search.
//!
//! The cell size equals the support radius, so the neighbours of a particle lie in its own
//! cell and the 26 around it. Points are sorted by the Morton (z-order) key of their cell,
//! which makes the points of one cell contiguous and puts neighbouring cells near each other
//! in memory. Occupied cells are found through a small open-addressing hash table, so the grid
//! costs memory in proportion to the number of points, not to the size of the domain.
//!
//! Cell coordinates are offset by 2²⁰ and packed with 21 bits per axis: the grid spans about
//! ±10⁶ cells in every direction (±100 km at h = 0.1 m). The world's domain bounds keep
//! particles well inside that range.

use glam::{IVec3, Vec3};
use rayon::prelude::*;
use std::ops::Range;

/// Offset added to cell coordinates before packing them into a key.
const KEY_OFFSET: i32 = 1 << 20;
/// Largest coordinate (after offset) that a key can hold.
const KEY_MAX: i32 = (1 << 21) - 1;
/// Key that no cell has.
const EMPTY_KEY: u64 = u64::MAX;

/// Cell coordinates of a point.
#[inline]
pub fn cell_of(p: Vec3, inv_cell_size: f32) -> IVec3 {
    (p * inv_cell_size).floor().as_ivec3()
}

/// Spreads the lowest 21 bits of `v` so that there are two zero bits between each.
#[inline]
fn spread_bits(v: u64) -> u64 {
    let mut x = v & 0x1f_ffff;
    x = (x | (x << 32)) & 0x001f_0000_0000_ffff;
    x = (x | (x << 16)) & 0x001f_0000_ff00_00ff;
    x = (x | (x << 8)) & 0x100f_00f0_0f00_f00f;
    x = (x | (x << 4)) & 0x10c3_0c30_c30c_30c3;
    x = (x | (x << 2)) & 0x1249_2492_4924_9249;
    x
}

/// Morton key of a cell (coordinates are clamped to the representable range).
#[inline]
pub fn cell_key(c: IVec3) -> u64 {
    let f = |v: i32| (v.saturating_add(KEY_OFFSET)).clamp(0, KEY_MAX) as u64;
    spread_bits(f(c.x)) | (spread_bits(f(c.y)) << 1) | (spread_bits(f(c.z)) << 2)
}

/// Bits of the x coordinate in a cell key (y: shifted by one, z: by two).
const X_BITS: u64 = 0x1249_2492_4924_9249;

/// The keys of the 27 cells in and around cell `c`, in the order (dz, dy, dx) from −1 to 1
/// with dx fastest: `cell_key(c + (dx, dy, dz))` for each. Away from the edges of the key
/// range (every cell the world's domain allows) they are derived from the key of `c` by
/// adding and subtracting in the interleaved coordinates, without spreading the bits again.
#[inline]
pub fn neighbor_keys(c: IVec3) -> [u64; 27] {
    let inside = |v: i32| (1 - KEY_OFFSET..KEY_MAX - KEY_OFFSET).contains(&v);
    let mut keys = [0u64; 27];
    if inside(c.x) && inside(c.y) && inside(c.z) {
        let key = cell_key(c);
        // the three values of one interleaved coordinate (mask m, lowest bit l): v − 1, v, v + 1
        let around = |m: u64| {
            let l = m & m.wrapping_neg();
            let v = key & m;
            [v.wrapping_sub(l) & m, v, (v | !m).wrapping_add(l) & m]
        };
        let (xs, ys, zs) = (around(X_BITS), around(X_BITS << 1), around(X_BITS << 2));
        let mut n = 0;
        for z in zs {
            for y in ys {
                for x in xs {
                    keys[n] = x | y | z;
                    n += 1;
                }
            }
        }
    } else {
        let mut n = 0;
        for dz in -1..=1 {
            for dy in -1..=1 {
                for dx in -1..=1 {
                    keys[n] = cell_key(c + IVec3::new(dx, dy, dz));
                    n += 1;
                }
            }
        }
    }
    keys
}

/// Hash table from cell key to the index of the cell in a [`CellGrid`].
#[derive(Debug, Default, Clone)]
struct CellTable {
    keys: Vec<u64>,
    values: Vec<u32>,
    mask: usize,
}

impl CellTable {
    fn clear_for(&mut self, cells: usize) {
        let capacity = (cells * 2).next_power_of_two().max(16);
        self.keys.clear();
        self.keys.resize(capacity, EMPTY_KEY);
        self.values.clear();
        self.values.resize(capacity, 0);
        self.mask = capacity - 1;
    }

    #[inline]
    fn slot(&self, key: u64) -> usize {
        // Fibonacci hashing of the key
        (key.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 20) as usize & self.mask
    }

    fn insert(&mut self, key: u64, value: u32) {
        let mut s = self.slot(key);
        while self.keys[s] != EMPTY_KEY {
            s = (s + 1) & self.mask;
        }
        self.keys[s] = key;
        self.values[s] = value;
    }

    #[inline]
    fn get(&self, key: u64) -> Option<u32> {
        if self.keys.is_empty() {
            return None;
        }
        let mut s = self.slot(key);
        loop {
            let k = self.keys[s];
            if k == key {
                return Some(self.values[s]);
            }
            if k == EMPTY_KEY {
                return None;
            }
            s = (s + 1) & self.mask;
        }
    }
}

/// The occupied cells of a point set that has been sorted by cell key.
#[derive(Debug, Default, Clone)]
pub struct CellGrid {
    cell_size: f32,
    inv_cell_size: f32,
    /// Cell key of each point, in sorted order.
    keys: Vec<u64>,
    /// Start of each occupied cell in the sorted point order; one extra entry at the end.
    cell_start: Vec<u32>,
    table: CellTable,
    pairs: Vec<(u64, u32)>,
    /// Smallest box around each occupied cell's points, (min, max) corners: empty unless
    /// [`CellGrid::compute_bounds`] ran after the last build.
    bounds: Vec<(Vec3, Vec3)>,
}

impl CellGrid {
    /// An empty grid with cells of this size.
    pub fn new(cell_size: f32) -> Self {
        Self {
            cell_size,
            inv_cell_size: 1.0 / cell_size,
            ..Default::default()
        }
    }

    /// Edge length of a cell.
    pub fn cell_size(&self) -> f32 {
        self.cell_size
    }

    /// One over the cell size.
    #[inline]
    pub fn inv_cell_size(&self) -> f32 {
        self.inv_cell_size
    }

    /// Changes the cell size; the grid must be rebuilt afterwards.
    pub fn set_cell_size(&mut self, cell_size: f32) {
        self.cell_size = cell_size;
        self.inv_cell_size = 1.0 / cell_size;
        self.clear();
    }

    /// Forgets all points.
    pub fn clear(&mut self) {
        self.bounds.clear();
        self.keys.clear();
        self.cell_start.clear();
        self.cell_start.push(0);
        self.table.clear_for(0);
    }

    /// Computes the order that sorts `points` by cell and writes it to `order`
    /// (new index k holds old index `order[k]`). Call [`CellGrid::build_sorted`] after
    /// the points have been put in that order.
    pub fn sort_order(&mut self, points: &[Vec3], order: &mut Vec<u32>) {
        let inv = self.inv_cell_size;
        self.pairs.clear();
        self.pairs.resize(points.len(), (0, 0));
        self.pairs
            .par_iter_mut()
            .with_min_len(4096)
            .zip(points.par_iter())
            .enumerate()
            .for_each(|(i, (pair, p))| *pair = (cell_key(cell_of(*p, inv)), i as u32));
        if self.pairs.len() > 100_000 {
            self.pairs.par_sort_unstable();
        } else {
            self.pairs.sort_unstable();
        }
        order.clear();
        order.extend(self.pairs.iter().map(|&(_, i)| i));
    }

    /// Builds the cell table for points that are already sorted by cell key.
    pub fn build_sorted(&mut self, points: &[Vec3]) {
        let inv = self.inv_cell_size;
        self.bounds.clear();
        self.keys.clear();
        self.keys.resize(points.len(), 0);
        self.keys
            .par_iter_mut()
            .with_min_len(4096)
            .zip(points.par_iter())
            .for_each(|(k, p)| *k = cell_key(cell_of(*p, inv)));
        debug_assert!(self.keys.windows(2).all(|w| w[0] <= w[1]));
        self.cell_start.clear();
        for (i, w) in self.keys.windows(2).enumerate() {
            if w[0] != w[1] {
                self.cell_start.push(i as u32 + 1);
            }
        }
        if !self.keys.is_empty() {
            self.cell_start.insert(0, 0);
        }
        self.cell_start.push(self.keys.len() as u32);
        let cells = self.cell_start.len() - 1;
        self.table.clear_for(cells);
        for c in 0..cells {
            let key = self.keys[self.cell_start[c] as usize];
            self.table.insert(key, c as u32);
        }
    }

    /// Sorts `points` in place by cell and builds the table (for point sets without other
    /// attributes to carry along). Returns the permutation that was applied.
    pub fn build(&mut self, points: &mut Vec<Vec3>) -> Vec<u32> {
        let mut order = Vec::new();
        self.sort_order(points, &mut order);
        let sorted: Vec<Vec3> = order.iter().map(|&i| points[i as usize]).collect();
        *points = sorted;
        self.build_sorted(points);
        order
    }

    /// Number of occupied cells.
    pub fn cell_count(&self) -> usize {
        self.cell_start.len().saturating_sub(1)
    }

    /// Number of points in the grid.
    pub fn point_count(&self) -> usize {
        self.keys.len()
    }

    /// Cell key of sorted point `i`.
    #[inline]
    pub fn key_of(&self, i: usize) -> u64 {
        self.keys[i]
    }

    /// Range of sorted point indices in the cell with this key (empty if none).
    #[inline]
    pub fn cell_range(&self, key: u64) -> Range<usize> {
        match self.table.get(key) {
            Some(c) => {
                let c = c as usize;
                self.cell_start[c] as usize..self.cell_start[c + 1] as usize
            }
            None => 0..0,
        }
    }

    /// Writes the point ranges `(start, end)` of the occupied cells among the 27 around cell
    /// `c` to `out` and returns how many there are.
    #[inline]
    pub fn neighborhood(&self, c: IVec3, out: &mut [(u32, u32); 27]) -> usize {
        if self.keys.is_empty() {
            return 0;
        }
        let mut n = 0;
        for key in neighbor_keys(c) {
            if let Some(cell) = self.table.get(key) {
                let cell = cell as usize;
                out[n] = (self.cell_start[cell], self.cell_start[cell + 1]);
                n += 1;
            }
        }
        n
    }

    /// Like [`CellGrid::neighborhood`] for the cells of `keys` (see [`neighbor_keys`]): writes
    /// the point ranges of the occupied ones to `out` (at least 27 long) and returns how many
    /// there are. Grids with the same cell size share the keys.
    #[inline]
    pub fn neighborhood_of(&self, keys: &[u64; 27], out: &mut [(u32, u32)]) -> usize {
        if self.keys.is_empty() {
            return 0;
        }
        let mut n = 0;
        for &key in keys {
            if let Some(cell) = self.table.get(key) {
                let cell = cell as usize;
                out[n] = (self.cell_start[cell], self.cell_start[cell + 1]);
                n += 1;
            }
        }
        n
    }

    /// Computes the smallest box around each cell's points (the grid must have been built
    /// over these `points`); [`CellGrid::neighborhood_bounded`] reads them. A cell that holds
    /// a patch of a wall has a thin box, so a particle can skip the cells of a wall that
    /// passes by at more than the support radius.
    pub fn compute_bounds(&mut self, points: &[Vec3]) {
        debug_assert_eq!(points.len(), self.keys.len());
        self.bounds.clear();
        self.bounds.extend(self.cell_start.windows(2).map(|w| {
            points[w[0] as usize..w[1] as usize]
                .iter()
                .fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), p| {
                    (lo.min(*p), hi.max(*p))
                })
        }));
    }

    /// Like [`CellGrid::neighborhood_of`], and writes each occupied cell's box (see
    /// [`CellGrid::compute_bounds`], which must have run after the last build) to `boxes`.
    #[inline]
    pub fn neighborhood_bounded(
        &self,
        keys: &[u64; 27],
        out: &mut [(u32, u32)],
        boxes: &mut [(Vec3, Vec3)],
    ) -> usize {
        if self.keys.is_empty() {
            return 0;
        }
        debug_assert_eq!(self.bounds.len(), self.cell_count(), "bounds not computed");
        let mut n = 0;
        for &key in keys {
            if let Some(cell) = self.table.get(key) {
                let cell = cell as usize;
                out[n] = (self.cell_start[cell], self.cell_start[cell + 1]);
                boxes[n] = self.bounds[cell];
                n += 1;
            }
        }
        n
    }

    /// Calls `f(j)` for every sorted point j within `radius` (≤ cell size) of `p`.
    pub fn for_each_within(&self, points: &[Vec3], p: Vec3, radius: f32, mut f: impl FnMut(usize)) {
        let mut ranges = [(0, 0); 27];
        let n = self.neighborhood(cell_of(p, self.inv_cell_size), &mut ranges);
        let r2 = radius * radius;
        for &(a, b) in &ranges[..n] {
            let (a, b) = (a as usize, b as usize);
            for (j, q) in points[a..b].iter().enumerate() {
                if (*q - p).length_squared() < r2 {
                    f(a + j);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn morton_keys_order_cells_and_are_unique() {
        let mut seen = std::collections::HashSet::new();
        for x in -3..3 {
            for y in -3..3 {
                for z in -3..3 {
                    assert!(seen.insert(cell_key(IVec3::new(x, y, z))));
                }
            }
        }
        assert!(cell_key(IVec3::new(0, 0, 0)) < cell_key(IVec3::new(1, 1, 1)));
        assert!(cell_key(IVec3::new(-1, 0, 0)) < cell_key(IVec3::new(0, 0, 0)));
    }

    #[test]
    fn neighbour_keys_are_the_keys_of_the_neighbours() {
        let edge = KEY_MAX - KEY_OFFSET;
        let mut cells = vec![
            IVec3::ZERO,
            IVec3::new(-1, 0, 1),
            IVec3::new(-KEY_OFFSET, 3, 5),
            IVec3::new(edge, -7, 2),
            IVec3::new(edge - 1, 1 - KEY_OFFSET, edge + 5),
            IVec3::new(i32::MIN / 2, i32::MAX / 2, 0),
        ];
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        for _ in 0..2000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let v = |s: u32| ((x >> s) & 0x1f_ffff) as i32 - KEY_OFFSET;
            cells.push(IVec3::new(v(0), v(21), v(42)));
        }
        for c in cells {
            let keys = neighbor_keys(c);
            let mut n = 0;
            for dz in -1..=1 {
                for dy in -1..=1 {
                    for dx in -1..=1 {
                        assert_eq!(keys[n], cell_key(c + IVec3::new(dx, dy, dz)), "{c}");
                        n += 1;
                    }
                }
            }
        }
    }

    #[test]
    fn cell_bounds_are_the_smallest_boxes_around_the_cells_points() {
        let mut x = 0x2545_f491_4f6c_dd1du64;
        let mut pts: Vec<Vec3> = (0..500)
            .map(|_| {
                let mut v = [0.0f32; 3];
                for c in &mut v {
                    x ^= x << 13;
                    x ^= x >> 7;
                    x ^= x << 17;
                    *c = (x >> 40) as f32 / (1u64 << 24) as f32 * 0.5 - 0.2;
                }
                Vec3::from(v)
            })
            .collect();
        let mut grid = CellGrid::new(0.1);
        grid.build(&mut pts);
        grid.compute_bounds(&pts);
        let (mut ranges, mut plain) = ([(0, 0); 27], [(0, 0); 27]);
        let mut boxes = [(Vec3::ZERO, Vec3::ZERO); 27];
        for c in [IVec3::ZERO, IVec3::new(2, -1, 1), IVec3::new(-3, 0, 0)] {
            let keys = neighbor_keys(c);
            let n = grid.neighborhood_bounded(&keys, &mut ranges, &mut boxes);
            // the same cells as the plain look-up
            assert_eq!(n, grid.neighborhood_of(&keys, &mut plain));
            assert_eq!(ranges[..n], plain[..n]);
            for (&(a, b), &(lo, hi)) in ranges[..n].iter().zip(&boxes[..n]) {
                let cell = &pts[a as usize..b as usize];
                // every point inside, and each face touched by one
                assert!(cell.iter().all(|p| p.cmpge(lo).all() && p.cmple(hi).all()));
                let min = cell.iter().fold(Vec3::INFINITY, |m, p| m.min(*p));
                let max = cell.iter().fold(Vec3::NEG_INFINITY, |m, p| m.max(*p));
                assert_eq!((min, max), (lo, hi));
            }
        }
        // a rebuild forgets the bounds (they must be computed again)
        grid.build_sorted(&pts);
        assert!(grid.bounds.is_empty());
    }

    #[test]
    fn cells_hold_their_points() {
        let mut pts = vec![
            Vec3::new(0.05, 0.05, 0.05),
            Vec3::new(0.25, 0.05, 0.05),
            Vec3::new(0.06, 0.02, 0.01),
            Vec3::new(-0.05, 0.0, 0.0),
        ];
        let mut grid = CellGrid::new(0.1);
        grid.build(&mut pts);
        assert_eq!(grid.cell_count(), 3);
        let r = grid.cell_range(cell_key(IVec3::ZERO));
        assert_eq!(r.len(), 2);
        for i in r {
            assert_eq!(cell_of(pts[i], 10.0), IVec3::ZERO);
        }
        assert!(grid.cell_range(cell_key(IVec3::new(5, 5, 5))).is_empty());
    }
}
