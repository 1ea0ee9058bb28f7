//! Boundary particles (Akinci et al. 2012, "Versatile rigid-fluid coupling for incompressible
//! SPH").
//!
//! A solid is represented by particles sampled on its surface (see [`crate::sampling`]). They
//! take part in the fluid's SPH sums but are never integrated: "a wall made of atoms", as the
//! report that started this project put it. Each boundary particle carries the volume
//! Ψ_b = 1 / Σ_b' W(x_b − x_b') so that unevenly sampled walls contribute the right density.
//!
//! Boundary particles come in sets. A **static** set never moves. A **kinematic** set has a
//! pose (translation and rotation) and a velocity that the host (a game, the Bevy plugin)
//! drives; its particles move rigidly with it and their velocity enters the solvers so that
//! moving walls push the fluid. Volumes of static sets are computed jointly (touching static
//! parts do not double-count); a kinematic set's volumes are computed on the set alone, since
//! they do not change under rigid motion.

use crate::grid::CellGrid;
use crate::kernel::Kernel;
use glam::{Quat, Vec3};
use rayon::prelude::*;

/// How a boundary set moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum BoundaryMotion {
    /// Never moves.
    #[default]
    Static,
    /// Moves rigidly with a pose and velocity set by the host.
    Kinematic,
}

/// Rigid pose of a boundary set: world = rotation · local + translation.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Pose {
    /// Translation (m).
    pub translation: Vec3,
    /// Rotation.
    pub rotation: Quat,
}

impl Default for Pose {
    fn default() -> Self {
        Self {
            translation: Vec3::ZERO,
            rotation: Quat::IDENTITY,
        }
    }
}

impl Pose {
    /// Maps a local point to world space.
    #[inline]
    pub fn apply(&self, p: Vec3) -> Vec3 {
        self.rotation * p + self.translation
    }
}

/// Handle of a boundary set in a [`Boundaries`] collection.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct BoundaryId(pub u32);

/// One rigid set of boundary particles.
#[derive(Debug, Clone)]
pub struct BoundarySet {
    /// Name (for diagnostics).
    pub name: String,
    /// Static or kinematic.
    pub motion: BoundaryMotion,
    /// Current pose.
    pub pose: Pose,
    /// Linear velocity of the pose's origin (m/s).
    pub linear_velocity: Vec3,
    /// Angular velocity (rad/s, world axes).
    pub angular_velocity: Vec3,
    local: Vec<Vec3>,
    volume: Vec<f32>,
}

impl BoundarySet {
    /// A set from points given in its local frame.
    pub fn new(
        name: impl Into<String>,
        motion: BoundaryMotion,
        local: Vec<Vec3>,
        pose: Pose,
    ) -> Self {
        Self {
            name: name.into(),
            motion,
            pose,
            linear_velocity: Vec3::ZERO,
            angular_velocity: Vec3::ZERO,
            volume: vec![0.0; local.len()],
            local,
        }
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.local.len()
    }

    /// True if the set has no particles.
    pub fn is_empty(&self) -> bool {
        self.local.is_empty()
    }

    /// The particles in the set's local frame.
    pub fn local_points(&self) -> &[Vec3] {
        &self.local
    }

    /// World-space velocity of the set's material at world point `p`.
    #[inline]
    pub fn velocity_at(&self, p: Vec3) -> Vec3 {
        self.linear_velocity + self.angular_velocity.cross(p - self.pose.translation)
    }

    /// Moves the pose by its velocity over `dt`.
    pub fn advance(&mut self, dt: f32) {
        self.pose.translation += self.linear_velocity * dt;
        let w = self.angular_velocity * dt;
        if w.length_squared() > 0.0 {
            self.pose.rotation = (Quat::from_scaled_axis(w) * self.pose.rotation).normalize();
        }
    }

    /// Fastest speed of any of its particles (for the CFL condition).
    pub fn max_speed(&self) -> f32 {
        if self.motion == BoundaryMotion::Static {
            return 0.0;
        }
        let reach = self.local.iter().map(|p| p.length()).fold(0.0f32, f32::max);
        self.linear_velocity.length() + self.angular_velocity.length() * reach
    }
}

/// All boundary sets, and their particles merged into cell-sorted arrays for the solvers.
#[derive(Debug, Default, Clone)]
pub struct Boundaries {
    sets: Vec<Option<BoundarySet>>,
    /// World positions of all boundary particles, sorted by grid cell.
    pub position: Vec<Vec3>,
    /// World velocities, same order.
    pub velocity: Vec<Vec3>,
    /// Akinci volumes Ψ_b (m³), same order.
    pub volume: Vec<f32>,
    /// Grid over `position`.
    pub grid: CellGrid,
    volumes_for: Option<(u32, f32)>,
    layout_dirty: bool,
    scratch_order: Vec<u32>,
    scratch_pos: Vec<Vec3>,
}

impl Boundaries {
    /// Adds a set; returns its handle.
    pub fn add(&mut self, set: BoundarySet) -> BoundaryId {
        self.volumes_for = None;
        self.layout_dirty = true;
        if let Some(slot) = self.sets.iter().position(Option::is_none) {
            self.sets[slot] = Some(set);
            BoundaryId(slot as u32)
        } else {
            self.sets.push(Some(set));
            BoundaryId(self.sets.len() as u32 - 1)
        }
    }

    /// Removes a set; returns it if it existed.
    pub fn remove(&mut self, id: BoundaryId) -> Option<BoundarySet> {
        let out = self.sets.get_mut(id.0 as usize).and_then(Option::take);
        if out.is_some() {
            self.volumes_for = None;
            self.layout_dirty = true;
        }
        out
    }

    /// The set with this handle.
    pub fn get(&self, id: BoundaryId) -> Option<&BoundarySet> {
        self.sets.get(id.0 as usize).and_then(Option::as_ref)
    }

    /// Mutable access to a set (its pose and velocity may be changed; the merged arrays are
    /// refreshed at the next step).
    pub fn get_mut(&mut self, id: BoundaryId) -> Option<&mut BoundarySet> {
        self.layout_dirty = true;
        self.sets.get_mut(id.0 as usize).and_then(Option::as_mut)
    }

    /// Iterates over the sets and their handles.
    pub fn iter(&self) -> impl Iterator<Item = (BoundaryId, &BoundarySet)> {
        self.sets
            .iter()
            .enumerate()
            .filter_map(|(i, s)| s.as_ref().map(|s| (BoundaryId(i as u32), s)))
    }

    /// Number of boundary particles over all sets.
    pub fn particle_count(&self) -> usize {
        self.iter().map(|(_, s)| s.len()).sum()
    }

    /// True if there are kinematic sets (their particles move every step).
    pub fn has_kinematic(&self) -> bool {
        self.iter()
            .any(|(_, s)| s.motion == BoundaryMotion::Kinematic)
    }

    /// Fastest boundary particle speed.
    pub fn max_speed(&self) -> f32 {
        self.iter().map(|(_, s)| s.max_speed()).fold(0.0, f32::max)
    }

    /// Moves every kinematic set by its velocity over `dt`.
    pub fn advance_kinematic(&mut self, dt: f32) {
        for s in self.sets.iter_mut().flatten() {
            if s.motion == BoundaryMotion::Kinematic
                && (s.linear_velocity != Vec3::ZERO || s.angular_velocity != Vec3::ZERO)
            {
                s.advance(dt);
                self.layout_dirty = true;
            }
        }
    }

    /// Makes the merged arrays current for kernel `kernel_tag` with support radius `h`:
    /// recomputes the volumes if the sets or the kernel changed, and re-sorts the particles if
    /// anything moved. Returns true if the arrays were rebuilt.
    pub fn prepare<K: Kernel>(&mut self, kernel: &K, kernel_tag: u32) -> bool {
        let h = kernel.support_radius();
        if self.volumes_for != Some((kernel_tag, h)) {
            self.compute_volumes(kernel);
            self.volumes_for = Some((kernel_tag, h));
            self.layout_dirty = true;
        }
        if !self.layout_dirty {
            return false;
        }
        self.layout_dirty = false;
        if self.grid.cell_size() != h {
            self.grid.set_cell_size(h);
        }
        self.position.clear();
        self.velocity.clear();
        self.volume.clear();
        for s in self.sets.iter().flatten() {
            for (p, v) in s.local.iter().zip(&s.volume) {
                let x = s.pose.apply(*p);
                self.position.push(x);
                self.velocity.push(s.velocity_at(x));
                self.volume.push(*v);
            }
        }
        let mut order = std::mem::take(&mut self.scratch_order);
        self.grid.sort_order(&self.position, &mut order);
        permute(&mut self.position, &order, &mut self.scratch_pos);
        permute(&mut self.velocity, &order, &mut self.scratch_pos);
        let mut vol: Vec<f32> = order.iter().map(|&i| self.volume[i as usize]).collect();
        std::mem::swap(&mut vol, &mut self.volume);
        self.grid.build_sorted(&self.position);
        self.scratch_order = order;
        true
    }

    fn compute_volumes<K: Kernel>(&mut self, kernel: &K) {
        // static sets together, in world space
        let mut world: Vec<Vec3> = Vec::new();
        let mut owner: Vec<(usize, usize)> = Vec::new();
        for (si, s) in self.sets.iter().enumerate() {
            if let Some(s) = s
                && s.motion == BoundaryMotion::Static
            {
                for (pi, p) in s.local.iter().enumerate() {
                    world.push(s.pose.apply(*p));
                    owner.push((si, pi));
                }
            }
        }
        let vols = akinci_volumes(kernel, &world);
        for ((si, pi), v) in owner.into_iter().zip(vols) {
            if let Some(s) = self.sets[si].as_mut() {
                s.volume[pi] = v;
            }
        }
        // kinematic sets each on their own, in their local frame
        for s in self.sets.iter_mut().flatten() {
            if s.motion == BoundaryMotion::Kinematic {
                s.volume = akinci_volumes(kernel, &s.local);
            }
        }
    }
}

fn permute(data: &mut Vec<Vec3>, order: &[u32], scratch: &mut Vec<Vec3>) {
    scratch.clear();
    scratch.extend(order.iter().map(|&i| data[i as usize]));
    std::mem::swap(data, scratch);
}

/// Akinci 2012 volumes Ψ_b = 1 / Σ_b' W(x_b − x_b') (self term included) of a point set.
pub fn akinci_volumes<K: Kernel>(kernel: &K, points: &[Vec3]) -> Vec<f32> {
    let h = kernel.support_radius();
    let mut sorted = points.to_vec();
    let mut grid = CellGrid::new(h);
    let order = grid.build(&mut sorted);
    let sorted_vol: Vec<f32> = sorted
        .par_iter()
        .map(|&p| {
            let mut sum = 0.0;
            grid.for_each_within(&sorted, p, h, |j| sum += kernel.w((sorted[j] - p).length()));
            if sum > 0.0 { 1.0 / sum } else { 0.0 }
        })
        .collect();
    let mut out = vec![0.0; points.len()];
    for (k, &i) in order.iter().enumerate() {
        out[i as usize] = sorted_vol[k];
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::CubicSpline;

    #[test]
    fn volume_of_a_dense_plane_is_about_spacing_squared_times_thickness() {
        // On an infinite plane lattice of spacing d, Σ W ≈ 1/(d² · something); the volume of an
        // interior point must not depend on where the plane is, and edges get larger volumes.
        let d = 0.05;
        let k = CubicSpline::new(0.1);
        let mut pts = Vec::new();
        for i in 0..30 {
            for j in 0..30 {
                pts.push(Vec3::new(i as f32 * d, 0.0, j as f32 * d));
            }
        }
        let v = akinci_volumes(&k, &pts);
        let centre = v[15 * 30 + 15];
        let corner = v[0];
        assert!(
            corner > 1.3 * centre,
            "sparser neighbourhood, bigger volume: {corner} vs {centre}"
        );
        let shifted: Vec<Vec3> = pts.iter().map(|p| *p + Vec3::new(3.0, -2.0, 0.7)).collect();
        let v2 = akinci_volumes(&k, &shifted);
        assert!((v2[15 * 30 + 15] - centre).abs() < 1e-3 * centre);
        // A denser sampling gives proportionally smaller volumes.
        let dense: Vec<Vec3> = (0..60)
            .flat_map(|i| {
                (0..60).map(move |j| Vec3::new(i as f32 * d / 2.0, 0.0, j as f32 * d / 2.0))
            })
            .collect();
        let vd = akinci_volumes(&k, &dense)[30 * 60 + 30];
        assert!((vd * 4.0 / centre - 1.0).abs() < 0.05, "{vd} vs {centre}");
    }

    #[test]
    fn kinematic_set_moves_with_its_pose() {
        let k = CubicSpline::new(0.1);
        let mut b = Boundaries::default();
        let id = b.add(BoundarySet::new(
            "cup",
            BoundaryMotion::Kinematic,
            vec![Vec3::X, Vec3::Z],
            Pose::default(),
        ));
        b.prepare(&k, 0);
        {
            let s = b.get_mut(id).unwrap();
            s.linear_velocity = Vec3::new(0.0, 1.0, 0.0);
        }
        b.advance_kinematic(0.5);
        assert!(b.prepare(&k, 0));
        assert!(b.position.iter().all(|p| (p.y - 0.5).abs() < 1e-6));
        assert!(b.velocity.iter().all(|v| (*v - Vec3::Y).length() < 1e-6));
        assert!(!b.prepare(&k, 0), "nothing moved: no rebuild");
    }
}
