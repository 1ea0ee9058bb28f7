//! Structure-of-arrays storage of the fluid particles.
//!
//! Only the state that lives from one step to the next is stored here (positions, velocities,
//! the pressure solvers' warm-start values and a stable id). Everything a step derives
//! (densities, kernel gradients, factors) lives in scratch buffers of the solver so that
//! reordering the particles by grid cell moves as little memory as possible.

use glam::Vec3;

/// Fluid particles, one index per particle across all arrays.
#[derive(Debug, Default, Clone)]
pub struct Particles {
    /// Positions (m).
    pub position: Vec<Vec3>,
    /// Velocities (m/s).
    pub velocity: Vec<Vec3>,
    /// Pressure variable of the density solve, p/ρ² · ρ0 (m²/s²), kept for warm starts.
    pub pressure_kappa: Vec<f32>,
    /// Pressure variable of the divergence solve (m²/s²), kept for warm starts.
    pub divergence_kappa: Vec<f32>,
    /// Stable identifier: survives reordering; new particles get fresh ids.
    pub id: Vec<u32>,
    next_id: u32,
    scratch_vec3: Vec<Vec3>,
    scratch_f32: Vec<f32>,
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
        self.pressure_kappa.reserve(additional);
        self.divergence_kappa.reserve(additional);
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
        self.pressure_kappa.push(0.0);
        self.divergence_kappa.push(0.0);
        self.id.push(id);
        id
    }

    /// Removes particle `i` by moving the last one into its place (O(1); order changes).
    pub fn swap_remove(&mut self, i: usize) {
        self.position.swap_remove(i);
        self.velocity.swap_remove(i);
        self.pressure_kappa.swap_remove(i);
        self.divergence_kappa.swap_remove(i);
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
                self.pressure_kappa[write] = self.pressure_kappa[read];
                self.divergence_kappa[write] = self.divergence_kappa[read];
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
        self.pressure_kappa.truncate(len);
        self.divergence_kappa.truncate(len);
        self.id.truncate(len);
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
        gather(&mut self.pressure_kappa, order, &mut self.scratch_f32);
        gather(&mut self.divergence_kappa, order, &mut self.scratch_f32);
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
            p.pressure_kappa[i] = i as f32 * 10.0;
        }
        p.permute(&[4, 3, 2, 1, 0]);
        assert_eq!(p.id, vec![4, 3, 2, 1, 0]);
        for k in 0..5 {
            let id = p.id[k] as f32;
            assert_eq!(p.position[k], Vec3::splat(id));
            assert_eq!(p.velocity[k], Vec3::X * id);
            assert_eq!(p.pressure_kappa[k], id * 10.0);
        }
        let gone = p.remove_where(|i| i % 2 == 0);
        assert_eq!(gone, 3);
        assert_eq!(p.id, vec![3, 1]);
        assert_eq!(p.position[1], Vec3::splat(1.0));
        assert_eq!(p.push(Vec3::ZERO, Vec3::ZERO), 5, "ids are never reused");
    }
}
