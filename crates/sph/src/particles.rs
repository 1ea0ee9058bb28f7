//! Structure-of-arrays storage of the fluid particles.
//!
//! Only the state that lives from one step to the next is stored here (positions, velocities,
//! a stable id, and the scalars a solver carries across steps, e.g. DFSPH's warm-start κ, as
//! named [`CarriedFields`] the storage moves without knowing their meaning). Everything a step
//! derives (densities, kernel gradients, factors) lives in scratch buffers of the world and
//! the solver, so that reordering the particles by grid cell moves as little memory as
//! possible.

use crate::carried::CarriedFields;
use glam::Vec3;

/// Fluid particles, one index per particle across all arrays.
#[derive(Debug, Default, Clone)]
pub struct Particles {
    /// Positions (m).
    pub position: Vec<Vec3>,
    /// Velocities (m/s).
    pub velocity: Vec<Vec3>,
    /// Stable identifier: survives reordering; new particles get fresh ids.
    pub id: Vec<u32>,
    carried: CarriedFields,
    next_id: u32,
    scratch_vec3: Vec<Vec3>,
    scratch_u32: Vec<u32>,
}

impl Particles {
    /// Empty storage with room for `capacity` particles.
    pub fn with_capacity(capacity: usize) -> Self {
        let mut p = Self::default();
        p.reserve(capacity);
        p
    }

    /// Makes room for `additional` more particles.
    pub fn reserve(&mut self, additional: usize) {
        self.position.reserve(additional);
        self.velocity.reserve(additional);
        self.carried.reserve(additional);
        self.id.reserve(additional);
    }

    /// Number of particles.
    #[inline]
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// True if there are no particles.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Adds a particle and returns its id.
    pub fn push(&mut self, position: Vec3, velocity: Vec3) -> u32 {
        let id = self.next_id;
        self.next_id = self.next_id.wrapping_add(1);
        self.position.push(position);
        self.velocity.push(velocity);
        self.carried.push_zero();
        self.id.push(id);
        id
    }

    /// Removes particle `i` by moving the last one into its place (O(1); order changes).
    pub fn swap_remove(&mut self, i: usize) {
        self.position.swap_remove(i);
        self.velocity.swap_remove(i);
        self.carried.swap_remove(i);
        self.id.swap_remove(i);
    }

    /// Removes every particle for which `remove(i)` is true; returns how many went.
    /// The predicate sees indices of the storage as it was before the call.
    pub fn remove_where(&mut self, mut remove: impl FnMut(usize) -> bool) -> usize {
        let n = self.len();
        let mut write = 0;
        for read in 0..n {
            if remove(read) {
                continue;
            }
            if write != read {
                self.position[write] = self.position[read];
                self.velocity[write] = self.velocity[read];
                self.carried.copy_row(read, write);
                self.id[write] = self.id[read];
            }
            write += 1;
        }
        self.truncate(write);
        n - write
    }

    /// Keeps the first `len` particles.
    pub fn truncate(&mut self, len: usize) {
        self.position.truncate(len);
        self.velocity.truncate(len);
        self.carried.truncate(len);
        self.id.truncate(len);
    }

    /// The scalars solvers carry from one step to the next (see [`CarriedFields`]).
    pub fn carried(&self) -> &CarriedFields {
        &self.carried
    }

    /// The carried scalars for writing (their rows cannot be added or removed here: they
    /// follow the particles).
    pub fn carried_mut(&mut self) -> &mut CarriedFields {
        &mut self.carried
    }

    /// Registers the carried field `name` (0 for every particle if new) and keeps its length
    /// equal to the particle count (allocation-free when nothing changed).
    pub fn carry(&mut self, name: &'static str) {
        let n = self.len();
        self.carried.register(name, n);
    }

    /// Keeps only the carried fields named in `names`, each registered and sized.
    pub fn carry_only(&mut self, names: &[&'static str]) {
        self.carried.retain(names);
        for name in names {
            self.carry(name);
        }
    }

    /// What a step reads and writes: positions, velocities and the carried scalars, borrowed
    /// apart.
    pub fn step_view(&mut self) -> (&[Vec3], &mut [Vec3], &mut CarriedFields) {
        (&self.position, &mut self.velocity, &mut self.carried)
    }

    /// Removes every particle (capacity is kept).
    pub fn clear(&mut self) {
        self.truncate(0);
    }

    /// Reorders all arrays so that new index `k` holds the particle that was at `order[k]`.
    /// `order` must be a permutation of `0..len`. Does not allocate once warmed up.
    pub fn permute(&mut self, order: &[u32]) {
        debug_assert_eq!(order.len(), self.len());
        gather(&mut self.position, order, &mut self.scratch_vec3);
        gather(&mut self.velocity, order, &mut self.scratch_vec3);
        self.carried.permute(order);
        gather(&mut self.id, order, &mut self.scratch_u32);
    }
}

/// `data = data[order]`, through a reusable scratch buffer.
fn gather<T: Copy>(data: &mut Vec<T>, order: &[u32], scratch: &mut Vec<T>) {
    scratch.clear();
    scratch.extend(order.iter().map(|&i| data[i as usize]));
    std::mem::swap(data, scratch);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn permute_and_remove_keep_rows_together() {
        let mut p = Particles::default();
        for i in 0..5 {
            p.push(Vec3::splat(i as f32), Vec3::X * i as f32);
        }
        p.carry("k");
        for i in 0..5 {
            p.carried_mut().expect_mut("k")[i] = i as f32 * 10.0;
        }
        p.permute(&[4, 3, 2, 1, 0]);
        assert_eq!(p.id, vec![4, 3, 2, 1, 0]);
        for k in 0..5 {
            let id = p.id[k] as f32;
            assert_eq!(p.position[k], Vec3::splat(id));
            assert_eq!(p.velocity[k], Vec3::X * id);
            assert_eq!(p.carried().get("k").unwrap()[k], id * 10.0);
        }
        let gone = p.remove_where(|i| i % 2 == 0);
        assert_eq!(gone, 3);
        assert_eq!(p.id, vec![3, 1]);
        assert_eq!(p.position[1], Vec3::splat(1.0));
        assert_eq!(p.carried().get("k"), Some(&[30.0, 10.0][..]));
        assert_eq!(p.push(Vec3::ZERO, Vec3::ZERO), 5, "ids are never reused");
    }
}
