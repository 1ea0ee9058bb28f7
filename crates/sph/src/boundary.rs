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
#[cfg_attr(feature = "bevy_reflect", derive(bevy_reflect::Reflect))]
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
///
/// Generational and owned: a handle names its collection (each [`Boundaries`], and so each
/// [`FluidWorld`](crate::world::FluidWorld), has its own identity), its slot and the slot's
/// generation. A handle whose set was removed, or that belongs to another collection (a world
/// that was replaced, say by loading a scene), finds nothing: [`Boundaries::get`] returns
/// `None` and [`Boundaries::remove`] removes nothing, even where a new set took its slot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct BoundaryId {
    owner: u32,
    slot: u32,
    generation: u32,
}

impl BoundaryId {
    /// The slot the set occupies in its collection (reused after a removal, under a new
    /// generation).
    pub fn slot(self) -> u32 {
        self.slot
    }

    /// How many sets held this slot before this one.
    pub fn generation(self) -> u32 {
        self.generation
    }
}

/// Identities of [`Boundaries`] collections: each new collection takes the next one.
static NEXT_OWNER: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(1);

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
    /// Largest distance of a particle from the local origin (m).
    reach: f32,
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
            reach: local.iter().map(|p| p.length()).fold(0.0f32, f32::max),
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
        self.linear_velocity.length() + self.angular_velocity.length() * self.reach
    }

    /// True if no particle of the set is within `h` of the box `[lo, hi]` (conservatively:
    /// the ball around the pose's origin that holds every particle is `h` away from the box
    /// or farther). An empty box (`lo > hi`) is far from everything.
    pub fn is_far_from(&self, lo: Vec3, hi: Vec3, h: f32) -> bool {
        let t = self.pose.translation;
        let gap = (lo - t).max(t - hi).max(Vec3::ZERO).length();
        // 1e-4 h: the rounding of the pose, the box and the distance, with room to spare
        gap > self.reach + h * (1.0 + 1.0e-4)
    }
}

/// All boundary sets, and their particles merged into cell-sorted arrays for the solvers.
///
/// The merged arrays hold the static particles first (`..static_len()`, sorted by cell, with
/// [`Boundaries::grid`] over them), then the particles of the kinematic sets that are placed
/// this step (`static_len()..`, sorted by cell, with [`Boundaries::kinematic_grid`] over
/// them). Work on boundary particles is done only where the fluid needs it:
///
/// - the static part is built once, and again only when a set is added or removed, a static
///   set is changed through [`Boundaries::get_mut`], or the kernel changes: a moving kinematic
///   set does not re-sort the static ones;
/// - a kinematic set that is farther than the support radius from the fluid's bounding box is
///   left out of the arrays ([`Boundaries::prepare_near`]): no fluid particle can see it, so
///   leaving it out changes no sum. Its pose still moves; it is placed again in the step in
///   which it comes near;
/// - the neighbour search reads only the boundary cells next to cells that hold fluid, so a
///   static particle far from the fluid costs no time per step at all
///   ([`crate::stats::StepStats::boundary_active`] counts those that are read).
///
/// Its handles ([`BoundaryId`]) are generational and carry the collection's identity. A clone
/// is another collection with the same sets: it takes a new identity, so a handle of the
/// original finds nothing in the copy (ask the copy's [`Boundaries::iter`] for its handles).
///
/// [`Boundaries::set_culling`] turns the first two off (every set placed, everything re-sorted
/// whenever anything moved, as before culling): the results are the same, bit for bit.
#[derive(Debug)]
pub struct Boundaries {
    /// Identity of this collection, carried by its handles.
    owner: u32,
    sets: Vec<Option<BoundarySet>>,
    /// Generation of each slot (bumped when its set is removed).
    generations: Vec<u32>,
    /// World positions of the placed boundary particles: static ones, then kinematic ones,
    /// each part sorted by grid cell.
    pub position: Vec<Vec3>,
    /// World velocities, same order.
    pub velocity: Vec<Vec3>,
    /// Akinci volumes Ψ_b (m³), same order.
    pub volume: Vec<f32>,
    /// Grid over the static particles `position[..static_len()]`.
    pub grid: CellGrid,
    /// Grid over the placed kinematic particles `position[static_len()..]` (its indices count
    /// from `static_len()`).
    pub kinematic_grid: CellGrid,
    static_len: usize,
    /// The grids' cells are this many support radii wide (1, or 1 + `LIST_SKIN` while the
    /// neighbour lists keep a skin; `crate::neighbors::ListPlan`).
    cell_factor: f32,
    /// Per set slot: the motion it had and whether it was placed at the last prepare.
    placed: Vec<Option<(BoundaryMotion, bool)>>,
    volumes_for: Option<(u32, f32)>,
    static_dirty: bool,
    kinematic_dirty: bool,
    culling: bool,
    scratch_order: Vec<u32>,
    scratch_pos: Vec<Vec3>,
    scratch_vol: Vec<f32>,
    scratch_placed: Vec<Option<(BoundaryMotion, bool)>>,
}

impl Default for Boundaries {
    fn default() -> Self {
        Self {
            owner: NEXT_OWNER.fetch_add(1, std::sync::atomic::Ordering::Relaxed),
            sets: Vec::new(),
            generations: Vec::new(),
            position: Vec::new(),
            velocity: Vec::new(),
            volume: Vec::new(),
            grid: CellGrid::default(),
            kinematic_grid: CellGrid::default(),
            static_len: 0,
            cell_factor: 1.0,
            placed: Vec::new(),
            volumes_for: None,
            static_dirty: true,
            kinematic_dirty: true,
            culling: true,
            scratch_order: Vec::new(),
            scratch_pos: Vec::new(),
            scratch_vol: Vec::new(),
            scratch_placed: Vec::new(),
        }
    }
}

impl Clone for Boundaries {
    fn clone(&self) -> Self {
        Self {
            owner: NEXT_OWNER.fetch_add(1, std::sync::atomic::Ordering::Relaxed),
            sets: self.sets.clone(),
            generations: self.generations.clone(),
            position: self.position.clone(),
            velocity: self.velocity.clone(),
            volume: self.volume.clone(),
            grid: self.grid.clone(),
            kinematic_grid: self.kinematic_grid.clone(),
            static_len: self.static_len,
            cell_factor: self.cell_factor,
            placed: self.placed.clone(),
            volumes_for: self.volumes_for,
            static_dirty: self.static_dirty,
            kinematic_dirty: self.kinematic_dirty,
            culling: self.culling,
            scratch_order: Vec::new(),
            scratch_pos: Vec::new(),
            scratch_vol: Vec::new(),
            scratch_placed: Vec::new(),
        }
    }
}

impl Boundaries {
    /// Makes the grids' cells `factor` support radii wide from the next prepare on (the
    /// fluid grid's cells must be as wide: the neighbour build reads the three grids with the
    /// same cell keys). A change re-sorts the particles at that prepare.
    pub fn set_cell_factor(&mut self, factor: f32) {
        self.cell_factor = factor;
    }

    /// Adds a set; returns its handle.
    pub fn add(&mut self, set: BoundarySet) -> BoundaryId {
        self.volumes_for = None;
        self.static_dirty = true;
        let slot = match self.sets.iter().position(Option::is_none) {
            Some(slot) => {
                self.sets[slot] = Some(set);
                slot
            }
            None => {
                self.sets.push(Some(set));
                self.generations.push(0);
                self.sets.len() - 1
            }
        };
        self.handle(slot)
    }

    /// The handle of the set in `slot` now.
    fn handle(&self, slot: usize) -> BoundaryId {
        BoundaryId {
            owner: self.owner,
            slot: slot as u32,
            generation: self.generations[slot],
        }
    }

    /// The slot of a handle that is live in this collection.
    fn live_slot(&self, id: BoundaryId) -> Option<usize> {
        let slot = id.slot as usize;
        let live = id.owner == self.owner
            && self.generations.get(slot) == Some(&id.generation)
            && self.sets.get(slot).is_some_and(Option::is_some);
        live.then_some(slot)
    }

    /// True if `id` names a set of this collection that has not been removed.
    pub fn contains(&self, id: BoundaryId) -> bool {
        self.live_slot(id).is_some()
    }

    /// Removes a set; returns it if it existed (a stale handle, or one of another collection,
    /// removes nothing).
    pub fn remove(&mut self, id: BoundaryId) -> Option<BoundarySet> {
        let slot = self.live_slot(id)?;
        let out = self.sets[slot].take();
        self.generations[slot] = self.generations[slot].wrapping_add(1);
        self.volumes_for = None;
        self.static_dirty = true;
        out
    }

    /// The set with this handle.
    pub fn get(&self, id: BoundaryId) -> Option<&BoundarySet> {
        let slot = self.live_slot(id)?;
        self.sets[slot].as_ref()
    }

    /// Mutable access to a set (its pose and velocity may be changed; the merged arrays are
    /// refreshed at the next step: the kinematic part, and the static part too if the set is
    /// static or its motion is changed).
    pub fn get_mut(&mut self, id: BoundaryId) -> Option<&mut BoundarySet> {
        let slot = self.live_slot(id)?;
        let set = self.sets[slot].as_mut()?;
        self.kinematic_dirty = true;
        if set.motion == BoundaryMotion::Static {
            self.static_dirty = true;
        }
        Some(set)
    }

    /// Iterates over the sets and their handles.
    pub fn iter(&self) -> impl Iterator<Item = (BoundaryId, &BoundarySet)> {
        self.sets
            .iter()
            .enumerate()
            .filter_map(|(i, s)| s.as_ref().map(|s| (self.handle(i), s)))
    }

    /// Number of boundary particles over all sets (placed or not).
    pub fn particle_count(&self) -> usize {
        self.iter().map(|(_, s)| s.len()).sum()
    }

    /// Number of static particles at the start of the merged arrays.
    pub fn static_len(&self) -> usize {
        self.static_len
    }

    /// True if there are kinematic sets (their particles move every step).
    pub fn has_kinematic(&self) -> bool {
        self.iter()
            .any(|(_, s)| s.motion == BoundaryMotion::Kinematic)
    }

    /// Index of the first merged boundary particle that may move: [`Boundaries::static_len`]
    /// (the kinematic part) when every static set is at rest, else 0 (a static set given a
    /// velocity: a surface that moves along itself, such as a conveyor).
    pub fn moving_start(&self) -> usize {
        let static_moves = self.iter().any(|(_, s)| {
            s.motion == BoundaryMotion::Static
                && (s.linear_velocity != Vec3::ZERO || s.angular_velocity != Vec3::ZERO)
        });
        if static_moves { 0 } else { self.static_len }
    }

    /// Turns culling on (the default) or off. Off, every kinematic set is placed in every step
    /// and every change re-sorts all sets, static ones included (the cost before culling):
    /// for comparisons and benchmarks; the results are the same.
    pub fn set_culling(&mut self, on: bool) {
        if on != self.culling {
            self.culling = on;
            self.kinematic_dirty = true;
        }
    }

    /// True if culling is on (see [`Boundaries::set_culling`]).
    pub fn culling(&self) -> bool {
        self.culling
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
                self.kinematic_dirty = true;
            }
        }
    }

    /// Makes the merged arrays current for kernel `kernel_tag` with support radius `h`, with
    /// every set placed (see [`Boundaries::prepare_near`]). Returns true if the arrays were
    /// rebuilt.
    pub fn prepare<K: Kernel>(&mut self, kernel: &K, kernel_tag: u32) -> bool {
        self.prepare_near(kernel, kernel_tag, None) > 0
    }

    /// Makes the merged arrays current for kernel `kernel_tag` with support radius `h`:
    /// recomputes the volumes if the sets or the kernel changed, re-sorts the static particles
    /// if a static set or the cell factor ([`Boundaries::set_cell_factor`]) changed, and re-places the kinematic sets if one moved. With
    /// `fluid = Some((lo, hi))` (the fluid's bounding box; empty if there is no fluid) and
    /// culling on, kinematic sets farther than `h` from the box are left out: no fluid
    /// particle in the box can see them. Returns how many particles were placed and sorted
    /// (0 if the arrays were current).
    pub fn prepare_near<K: Kernel>(
        &mut self,
        kernel: &K,
        kernel_tag: u32,
        fluid: Option<(Vec3, Vec3)>,
    ) -> usize {
        let h = kernel.support_radius();
        // a set's motion changed through get_mut: its volumes are grouped anew
        let motion_changed = self.placed.len() != self.sets.len()
            || self
                .sets
                .iter()
                .zip(&self.placed)
                .any(|(s, p)| s.as_ref().map(|s| s.motion) != p.map(|p| p.0));
        if motion_changed {
            self.volumes_for = None;
        }
        if self.volumes_for != Some((kernel_tag, h)) {
            self.compute_volumes(kernel);
            self.volumes_for = Some((kernel_tag, h));
            self.static_dirty = true;
        }
        let cell = h * self.cell_factor;
        if self.grid.cell_size() != cell || self.kinematic_grid.cell_size() != cell {
            self.grid.set_cell_size(cell);
            self.kinematic_grid.set_cell_size(cell);
            self.static_dirty = true;
        }
        if !self.culling && self.kinematic_dirty {
            // the cost before culling: any change re-sorted every set
            self.static_dirty = true;
        }
        // which sets are placed this step
        let mut wanted = std::mem::take(&mut self.scratch_placed);
        wanted.clear();
        wanted.extend(self.sets.iter().map(|s| {
            s.as_ref().map(|s| {
                let far = match (s.motion, fluid) {
                    (BoundaryMotion::Kinematic, Some((lo, hi))) if self.culling => {
                        s.is_far_from(lo, hi, h)
                    }
                    _ => false,
                };
                (s.motion, !far)
            })
        }));
        let placement_changed = wanted != self.placed;
        std::mem::swap(&mut wanted, &mut self.placed);
        self.scratch_placed = wanted;
        let mut placed = 0;
        if self.static_dirty {
            self.static_dirty = false;
            self.kinematic_dirty = true;
            self.position.clear();
            self.velocity.clear();
            self.volume.clear();
            for s in self.sets.iter().flatten() {
                if s.motion == BoundaryMotion::Static {
                    push_set(s, &mut self.position, &mut self.velocity, &mut self.volume);
                }
            }
            self.static_len = self.position.len();
            placed += self.sort_section(false);
        }
        if self.kinematic_dirty || placement_changed {
            self.kinematic_dirty = false;
            self.position.truncate(self.static_len);
            self.velocity.truncate(self.static_len);
            self.volume.truncate(self.static_len);
            for (s, p) in self.sets.iter().zip(&self.placed) {
                if let (Some(s), Some((BoundaryMotion::Kinematic, true))) = (s, p) {
                    push_set(s, &mut self.position, &mut self.velocity, &mut self.volume);
                }
            }
            placed += self.sort_section(true);
        }
        placed
    }

    /// Sorts the static part (`kinematic = false`) or the kinematic part of the merged arrays
    /// by cell and builds its grid; returns its length.
    fn sort_section(&mut self, kinematic: bool) -> usize {
        let range = if kinematic {
            self.static_len..self.position.len()
        } else {
            0..self.static_len
        };
        let grid = if kinematic {
            &mut self.kinematic_grid
        } else {
            &mut self.grid
        };
        let mut order = std::mem::take(&mut self.scratch_order);
        grid.sort_order(&self.position[range.clone()], &mut order);
        permute(
            &mut self.position[range.clone()],
            &order,
            &mut self.scratch_pos,
        );
        permute(
            &mut self.velocity[range.clone()],
            &order,
            &mut self.scratch_pos,
        );
        permute(
            &mut self.volume[range.clone()],
            &order,
            &mut self.scratch_vol,
        );
        grid.build_sorted(&self.position[range.clone()]);
        grid.compute_bounds(&self.position[range.clone()]);
        self.scratch_order = order;
        range.len()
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

/// Appends the world positions, velocities and volumes of a set's particles.
fn push_set(
    s: &BoundarySet,
    position: &mut Vec<Vec3>,
    velocity: &mut Vec<Vec3>,
    volume: &mut Vec<f32>,
) {
    for (p, v) in s.local.iter().zip(&s.volume) {
        let x = s.pose.apply(*p);
        position.push(x);
        velocity.push(s.velocity_at(x));
        volume.push(*v);
    }
}

/// Puts `data` in `order` (new index k holds old index `order[k]`) through `scratch`.
fn permute<T: Copy>(data: &mut [T], order: &[u32], scratch: &mut Vec<T>) {
    scratch.clear();
    scratch.extend(order.iter().map(|&i| data[i as usize]));
    data.copy_from_slice(scratch);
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
    fn stale_and_foreign_handles_find_nothing() {
        let set =
            |name| BoundarySet::new(name, BoundaryMotion::Static, vec![Vec3::X], Pose::default());
        let mut a = Boundaries::default();
        let first = a.add(set("first"));
        assert!(a.contains(first));
        assert_eq!(a.remove(first).map(|s| s.name), Some("first".to_string()));
        // the slot is reused under a new generation: the old handle stays dead
        let second = a.add(set("second"));
        assert_eq!(second.slot(), first.slot());
        assert_ne!(second, first);
        assert!(!a.contains(first) && a.get(first).is_none() && a.get_mut(first).is_none());
        assert!(a.remove(first).is_none(), "a stale handle removes nothing");
        assert_eq!(a.get(second).map(|s| s.name.as_str()), Some("second"));
        // another collection (a replaced world) with a set in the same slot
        let mut b = Boundaries::default();
        let other = b.add(set("other"));
        assert_eq!(other.slot(), second.slot());
        assert!(!b.contains(second) && b.remove(second).is_none());
        assert_eq!(b.iter().count(), 1, "the foreign handle removed nothing");
        assert!(!a.contains(other));
        assert_eq!(a.iter().map(|(id, _)| id).collect::<Vec<_>>(), vec![second]);
        // a copy is another world: the original's handles find nothing in it
        let copy = a.clone();
        assert!(!copy.contains(second) && copy.iter().count() == 1);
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

    #[test]
    fn far_kinematic_sets_are_left_out_and_static_ones_are_not_resorted() {
        let h = 0.1;
        let k = CubicSpline::new(h);
        let mut b = Boundaries::default();
        let floor: Vec<Vec3> = (0..100)
            .map(|i| Vec3::new((i % 10) as f32 * 0.05, 0.0, (i / 10) as f32 * 0.05))
            .collect();
        b.add(BoundarySet::new(
            "floor",
            BoundaryMotion::Static,
            floor,
            Pose::default(),
        ));
        // a cube of half size 0.1 (reach √3 · 0.1) 1 m to the right of the fluid box
        let cube: Vec<Vec3> = (0..27)
            .map(|i| Vec3::new((i % 3) as f32, (i / 3 % 3) as f32, (i / 9) as f32) * 0.1 - 0.1)
            .collect();
        let id = b.add(BoundarySet::new(
            "cube",
            BoundaryMotion::Kinematic,
            cube,
            Pose {
                translation: Vec3::new(1.5, 0.1, 0.0),
                ..Default::default()
            },
        ));
        let fluid = Some((Vec3::ZERO, Vec3::new(0.5, 0.3, 0.5)));
        assert_eq!(b.prepare_near(&k, 0, fluid), 100, "the floor only");
        assert_eq!(b.position.len(), 100);
        assert_eq!(b.particle_count(), 127);
        // moving, still far: nothing to do
        b.get_mut(id).unwrap().linear_velocity = Vec3::new(-1.0, 0.0, 0.0);
        b.advance_kinematic(0.5);
        assert_eq!(b.prepare_near(&k, 0, fluid), 0);
        // reach + h = 0.273: 0.3 from the box it is still left out; inside it, it is placed,
        // and only the cube is (the floor is not re-sorted)
        b.advance_kinematic(0.2);
        assert_eq!(b.prepare_near(&k, 0, fluid), 0);
        b.advance_kinematic(0.5);
        assert_eq!(b.prepare_near(&k, 0, fluid), 27);
        assert_eq!(b.static_len(), 100);
        assert_eq!(b.position.len(), 127);
        assert!(b.position[100..].iter().all(|p| (p.x - 0.3).abs() < 0.11));
        // with no fluid it is left out again
        let none = Some((Vec3::INFINITY, Vec3::NEG_INFINITY));
        assert_eq!(b.prepare_near(&k, 0, none), 0);
        assert_eq!(b.position.len(), 100);
        // culling off: every set placed, and a move re-sorts them all
        b.set_culling(false);
        assert_eq!(b.prepare_near(&k, 0, none), 127);
        b.advance_kinematic(0.1);
        assert_eq!(b.prepare_near(&k, 0, none), 127);
        assert_eq!(b.prepare_near(&k, 0, none), 0, "nothing moved");
    }
}
