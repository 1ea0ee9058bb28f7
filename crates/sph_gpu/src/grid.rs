//! The hashed cell grid, host side: the same bucket function as `shaders/common.wgsl`, used
//! to sort the boundary particles by bucket once when they are uploaded (the fluid is sorted
//! on the GPU every step).
//!
//! Cells have the size of the support radius h; cell c = ⌊x / h⌋ goes to bucket
//! hash(c) mod T with T a power of two of at least twice the particle capacity. Buckets may
//! hold several cells (hash collisions); the neighbour loops check each candidate's cell, so
//! a collision costs a few distance tests and never counts a neighbour twice.

use glam::{IVec3, Vec3};

/// Smallest bucket table.
const MIN_TABLE: u32 = 1024;

/// Bucket table size for `capacity` fluid particles: a power of two ≥ 2 × capacity.
pub(crate) fn table_size(capacity: usize) -> u64 {
    (2 * capacity as u64)
        .max(MIN_TABLE as u64)
        .next_power_of_two()
}

/// The cell of `x` (as `cell_of` in the shaders: ⌊x · (1/h)⌋, the product rounded once).
pub(crate) fn cell_of(x: Vec3, inv_h: f32) -> IVec3 {
    (x * inv_h).floor().as_ivec3()
}

/// The bucket of cell `c` in a table of `table` (power of two) buckets.
pub(crate) fn bucket_of(c: IVec3, table: u32) -> u32 {
    let (x, y, z) = (c.x as u32, c.y as u32, c.z as u32);
    (x.wrapping_mul(73_856_093) ^ y.wrapping_mul(19_349_663) ^ z.wrapping_mul(83_492_791))
        & (table - 1)
}

/// Boundary particles sorted by bucket: positions with Ψ in w, velocities, and the start of
/// every bucket (`table + 1` entries, the last one the particle count).
pub(crate) struct SortedBoundary {
    pub position: Vec<[f32; 4]>,
    pub velocity: Vec<[f32; 4]>,
    pub start: Vec<u32>,
}

/// Counting sort of the boundary particles into the buckets.
pub(crate) fn sort_boundary(
    position: &[Vec3],
    velocity: &[Vec3],
    volume: &[f32],
    inv_h: f32,
    table: u32,
) -> SortedBoundary {
    let buckets: Vec<u32> = position
        .iter()
        .map(|&x| bucket_of(cell_of(x, inv_h), table))
        .collect();
    let mut start = vec![0u32; table as usize + 1];
    for &b in &buckets {
        start[b as usize + 1] += 1;
    }
    for k in 0..table as usize {
        start[k + 1] += start[k];
    }
    let mut fill = start.clone();
    let n = position.len();
    let mut out_pos = vec![[0.0f32; 4]; n];
    let mut out_vel = vec![[0.0f32; 4]; n];
    for (i, &b) in buckets.iter().enumerate() {
        let slot = fill[b as usize] as usize;
        fill[b as usize] += 1;
        let (x, v) = (position[i], velocity[i]);
        out_pos[slot] = [x.x, x.y, x.z, volume[i]];
        out_vel[slot] = [v.x, v.y, v.z, 0.0];
    }
    SortedBoundary {
        position: out_pos,
        velocity: out_vel,
        start,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn buckets_hold_every_particle_once_in_order() {
        let pts: Vec<Vec3> = (0..500)
            .map(|i| {
                Vec3::new(
                    i as f32 * 0.013,
                    (i % 7) as f32 * -0.1,
                    (i % 13) as f32 * 0.05,
                )
            })
            .collect();
        let vel = vec![Vec3::ZERO; pts.len()];
        let vol = vec![1.0; pts.len()];
        let s = sort_boundary(&pts, &vel, &vol, 10.0, 1024);
        assert_eq!(*s.start.last().unwrap() as usize, pts.len());
        for b in 0..1024u32 {
            for k in s.start[b as usize]..s.start[b as usize + 1] {
                let p = s.position[k as usize];
                let x = Vec3::new(p[0], p[1], p[2]);
                assert_eq!(bucket_of(cell_of(x, 10.0), 1024), b);
            }
        }
        assert_eq!(table_size(3000), 8192);
        assert_eq!(table_size(10), 1024);
    }
}
