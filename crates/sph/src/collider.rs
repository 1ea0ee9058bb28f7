//! Analytic colliders: rigid obstacles and containers described by signed distance functions.
//!
//! This is the cheap alternative to sampling walls with boundary particles, as done in a graphics
//! course report: fluid particles are tested against a simple analytic shape (there a cylinder),
//! and after a collision their position and velocity are corrected. Nothing here takes part in
//! the SPH density or force sums; the colliders only constrain particles after the position
//! update.
//!
//! Each [`Collider`] holds a [`ColliderShape`] in its local frame, a pose (position and rotation),
//! a linear and angular velocity (so it can be moved kinematically) and contact coefficients. The
//! shape's signed distance function (SDF) is negative inside the solid. In
//! [`ColliderMode::Container`] mode the solid is instead a shell around the shape, so the fluid
//! is kept inside it (a tank, a glass).
//!
//! [`Collider::resolve`] handles one particle: a particle of radius `r` whose centre is closer
//! than `r` to the surface (`sdf < r`) is pushed along the SDF normal to `sdf = r`. Its velocity
//! relative to the collider's material loses the normal component if that points into the solid
//! (the removed part is bounced back scaled by the restitution), and the tangential component is
//! scaled by `1 - friction`. [`resolve_particles`] does this for every particle in parallel.
//!
//! The world's up direction is +y.

use crate::error::ValidationError;

use glam::{Mat3, Quat, Vec2, Vec3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Maximum number of push-out steps [`Collider::resolve`] takes for one particle.
///
/// One step is exact for a single flat or curved face; more are needed where faces meet (the
/// inner corners of a tank need up to three) and where the SDF of a combined shape is not exact.
const MAX_PUSH_STEPS: usize = 4;

/// Number of particles one rayon task handles in [`resolve_particles`].
const CHUNK_SIZE: usize = 1024;

/// Relative tolerance below `r` at which a particle counts as already pushed out.
const PUSH_TOLERANCE: f32 = 1e-6;

/// Relative tolerance for the second pass of [`resolve_particles`]: a particle that the first
/// pass left this close to `sdf = r` is not touched again, so friction is not applied twice.
const SECOND_PASS_TOLERANCE: f32 = 1e-4;

/// Shape in the collider's local frame (centred at the local origin unless said otherwise).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum ColliderShape {
    /// Half-space below the plane through the origin with this normal; solid where
    /// `dot(p, n) < 0`.
    Plane {
        /// Outward normal of the plane (normalised on use; must be non-zero).
        normal: Vec3,
    },
    /// Box centred at the origin.
    Cuboid {
        /// Half the box size along each local axis.
        half_extents: Vec3,
    },
    /// Sphere centred at the origin.
    Sphere {
        /// Radius of the sphere.
        radius: f32,
    },
    /// Capped cylinder with axis local y, from `-half_height` to `+half_height`.
    Cylinder {
        /// Radius of the cylinder.
        radius: f32,
        /// Half the length of the cylinder along local y.
        half_height: f32,
    },
    /// Open-top cup with axis local y.
    ///
    /// The inner floor is at local `y = 0`, the rim at `y = inner_height`. The wall has the same
    /// thickness radially and under the floor, so the outer bottom is at `y = -wall_thickness`
    /// and the outer radius is `inner_radius + wall_thickness`. Only the wall and the bottom are
    /// solid; the cavity is open at the top.
    Cup {
        /// Radius of the cavity.
        inner_radius: f32,
        /// Height of the cavity, from the inner floor to the rim.
        inner_height: f32,
        /// Thickness of the side wall and of the bottom.
        wall_thickness: f32,
    },
}

/// Whether the fluid is kept outside the shape or inside it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub enum ColliderMode {
    /// The shape is solid; fluid stays outside.
    #[default]
    Solid,
    /// The shape is a hollow container: the solid is a shell of this thickness just outside the
    /// shape's surface, and fluid stays inside (and also outside the shell, if it is there).
    /// The SDF is `max(-sdf(p), sdf(p) - thickness)`.
    ///
    /// A particle that has tunnelled more than half the thickness into the shell is pushed out
    /// on the far side, so the thickness should exceed twice the largest per-step penetration.
    Container {
        /// Thickness of the shell.
        thickness: f32,
    },
}

/// An analytic collider with a pose, a velocity and contact coefficients.
///
/// Every field has a default when deserialising, so a scene file only needs `shape` (the default
/// shape, used by [`Default`], is a ground plane through the origin with normal +y).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Collider {
    /// Shape in the local frame.
    pub shape: ColliderShape,
    /// Whether fluid is kept outside ([`ColliderMode::Solid`]) or inside the shape.
    pub mode: ColliderMode,
    /// World position of the local origin.
    pub position: Vec3,
    /// Rotation from the local frame to the world frame (normalised on use).
    pub rotation: Quat,
    /// World velocity of the local origin.
    pub linear_velocity: Vec3,
    /// Angular velocity in world space (radians per second, about `position`).
    pub angular_velocity: Vec3,
    /// 0 = inelastic (default), 1 = perfectly elastic bounce.
    pub restitution: f32,
    /// 0 = free slip (default), 1 = the tangential relative velocity is removed.
    pub friction: f32,
}

impl Default for Collider {
    fn default() -> Self {
        Self::new(ColliderShape::Plane { normal: Vec3::Y }, Vec3::ZERO)
    }
}

impl Collider {
    /// A solid collider of the given shape with its local origin at `position`, no rotation, at
    /// rest, inelastic and frictionless.
    pub fn new(shape: ColliderShape, position: Vec3) -> Self {
        Self {
            shape,
            mode: ColliderMode::Solid,
            position,
            rotation: Quat::IDENTITY,
            linear_velocity: Vec3::ZERO,
            angular_velocity: Vec3::ZERO,
            restitution: 0.0,
            friction: 0.0,
        }
    }

    /// Half-space through `point`; the solid is on the side opposite to `normal`.
    pub fn plane(point: Vec3, normal: Vec3) -> Self {
        Self::new(ColliderShape::Plane { normal }, point)
    }

    /// Axis-aligned (until rotated) box centred at `center`.
    pub fn cuboid(center: Vec3, half_extents: Vec3) -> Self {
        Self::new(ColliderShape::Cuboid { half_extents }, center)
    }

    /// Sphere centred at `center`.
    pub fn sphere(center: Vec3, radius: f32) -> Self {
        Self::new(ColliderShape::Sphere { radius }, center)
    }

    /// Capped cylinder centred at `center` with its axis along y (until rotated).
    pub fn cylinder(center: Vec3, radius: f32, half_height: f32) -> Self {
        Self::new(
            ColliderShape::Cylinder {
                radius,
                half_height,
            },
            center,
        )
    }

    /// Open-top cup whose inner floor is centred at `base` (the local origin of
    /// [`ColliderShape::Cup`]); the outer bottom is `wall` below it.
    pub fn cup(base: Vec3, inner_radius: f32, inner_height: f32, wall: f32) -> Self {
        Self::new(
            ColliderShape::Cup {
                inner_radius,
                inner_height,
                wall_thickness: wall,
            },
            base,
        )
    }

    /// Closed box container whose inner faces are at `min` and `max`, with walls of the given
    /// thickness outside them (a [`ColliderShape::Cuboid`] in [`ColliderMode::Container`] mode).
    pub fn tank(min: Vec3, max: Vec3, thickness: f32) -> Self {
        let (lo, hi) = (min.min(max), min.max(max));
        Self::cuboid((lo + hi) * 0.5, (hi - lo) * 0.5).container(thickness)
    }

    /// Sets the rotation from the local frame to the world frame.
    #[must_use]
    pub fn with_rotation(mut self, rotation: Quat) -> Self {
        self.rotation = rotation;
        self
    }

    /// Sets the linear velocity and the world-space angular velocity.
    #[must_use]
    pub fn with_velocity(mut self, linear: Vec3, angular: Vec3) -> Self {
        self.linear_velocity = linear;
        self.angular_velocity = angular;
        self
    }

    /// Sets the restitution (0 = inelastic, 1 = elastic).
    #[must_use]
    pub fn with_restitution(mut self, restitution: f32) -> Self {
        self.restitution = restitution;
        self
    }

    /// Sets the friction (0 = free slip, 1 = no tangential relative motion).
    #[must_use]
    pub fn with_friction(mut self, friction: f32) -> Self {
        self.friction = friction;
        self
    }

    /// Turns the shape into a hollow container with a shell of the given thickness
    /// ([`ColliderMode::Container`]).
    #[must_use]
    pub fn container(mut self, thickness: f32) -> Self {
        self.mode = ColliderMode::Container { thickness };
        self
    }

    /// Signed distance from `p` (world space) to the solid's surface, negative inside the solid.
    ///
    /// Exact for the plane, cuboid, sphere and capped cylinder. The cup is the outer capped
    /// cylinder minus the cavity (`max(outer, -cavity)`), which is exact inside the solid and
    /// in the cavity, and a lower bound near the outer rim edge.
    pub fn signed_distance(&self, p: Vec3) -> f32 {
        self.eval(p).0
    }

    /// Outward unit normal at `p` (world space): the gradient of the SDF, computed analytically.
    ///
    /// Where the gradient is undefined (for example at the centre of a sphere) this returns +y;
    /// it never returns NaN for finite input.
    pub fn normal(&self, p: Vec3) -> Vec3 {
        self.eval(p).1
    }

    /// World velocity of the collider's material at `p`: `v + ω × (p - position)`.
    pub fn velocity_at(&self, p: Vec3) -> Vec3 {
        self.linear_velocity + self.angular_velocity.cross(p - self.position)
    }

    /// Resolves one particle of radius `r` against this collider.
    ///
    /// If the particle is closer than `r` to the surface it is pushed along the normal to
    /// `sdf = r` (in up to a few steps where faces meet), and for each push its velocity relative
    /// to the collider loses its normal component if that points into the solid (bounced back
    /// times the restitution). The tangential relative velocity is scaled by `1 - friction` once.
    ///
    /// Returns `true` if the particle was in contact. Non-finite positions or velocities are
    /// skipped: nothing changes and `false` is returned.
    pub fn resolve(&self, position: &mut Vec3, velocity: &mut Vec3, r: f32) -> bool {
        self.resolve_with_tolerance(position, velocity, r, 0.0)
    }

    /// [`Self::resolve`], counting a contact only when `sdf < r - tolerance`.
    fn resolve_with_tolerance(
        &self,
        position: &mut Vec3,
        velocity: &mut Vec3,
        r: f32,
        tolerance: f32,
    ) -> bool {
        if !position.is_finite() || !velocity.is_finite() {
            return false;
        }
        let (distance, normal) = self.eval(*position);
        // A NaN distance (or radius) compares false: no contact.
        let in_contact = distance < r - tolerance;
        if !in_contact {
            return false;
        }
        let restitution = unit_coefficient(self.restitution);
        let slip = 1.0 - unit_coefficient(self.friction);
        let done = r - PUSH_TOLERANCE * r.abs().max(1e-3);

        let (mut distance, mut normal) = (distance, normal);
        for step in 0..MAX_PUSH_STEPS {
            *position += normal * (r - distance);

            let surface_velocity = self.velocity_at(*position);
            let relative = *velocity - surface_velocity;
            let normal_speed = relative.dot(normal);
            let mut tangential = relative - normal * normal_speed;
            if step == 0 {
                tangential *= slip;
            }
            let normal_speed = if normal_speed < 0.0 {
                -restitution * normal_speed
            } else {
                normal_speed
            };
            *velocity = surface_velocity + tangential + normal * normal_speed;

            (distance, normal) = self.eval(*position);
            let still_inside = distance < done;
            if !still_inside {
                break;
            }
        }
        true
    }

    /// Advances the pose by `dt` with the linear and angular velocity (for kinematic colliders).
    pub fn advance(&mut self, dt: f32) {
        self.position += self.linear_velocity * dt;
        let spin = Quat::from_scaled_axis(self.angular_velocity * dt);
        self.rotation = (spin * unit_rotation(self.rotation)).normalize();
    }

    /// Checks the parameters.
    ///
    /// Every size must be finite and positive, the container thickness positive, restitution
    /// and friction finite and in `[0, 1]`, a plane normal non-zero, and the position, rotation
    /// and velocities finite (the rotation also non-zero).
    ///
    /// # Errors
    ///
    /// A [`ValidationError`] at the path of the first offending field (`shape.radius`,
    /// `mode.thickness`, `friction`), as a scene file writes it.
    pub fn validate(&self) -> Result<(), ValidationError> {
        match self.shape {
            ColliderShape::Plane { normal } => {
                if !normal.is_finite() || normal.length_squared() <= f32::MIN_POSITIVE {
                    return Err(invalid(
                        "shape.normal",
                        format!("must be finite and non-zero, got {normal}"),
                    ));
                }
            }
            ColliderShape::Cuboid { half_extents } => {
                if !half_extents.is_finite() || half_extents.min_element() <= 0.0 {
                    return Err(invalid(
                        "shape.half_extents",
                        format!("must be finite and > 0, got {half_extents}"),
                    ));
                }
            }
            ColliderShape::Sphere { radius } => positive("shape.radius", radius)?,
            ColliderShape::Cylinder {
                radius,
                half_height,
            } => {
                positive("shape.radius", radius)?;
                positive("shape.half_height", half_height)?;
            }
            ColliderShape::Cup {
                inner_radius,
                inner_height,
                wall_thickness,
            } => {
                positive("shape.inner_radius", inner_radius)?;
                positive("shape.inner_height", inner_height)?;
                positive("shape.wall_thickness", wall_thickness)?;
            }
        }
        if let ColliderMode::Container { thickness } = self.mode {
            positive("mode.thickness", thickness)?;
        }
        finite_vec("position", self.position)?;
        if !self.rotation.is_finite() || self.rotation.length_squared() <= f32::MIN_POSITIVE {
            return Err(invalid(
                "rotation",
                format!("must be finite and non-zero, got {}", self.rotation),
            ));
        }
        finite_vec("linear_velocity", self.linear_velocity)?;
        finite_vec("angular_velocity", self.angular_velocity)?;
        unit_interval("restitution", self.restitution)?;
        unit_interval("friction", self.friction)?;
        Ok(())
    }

    /// World-space axis-aligned bounding box `(min, max)` of the solid, or `None` for a plane
    /// (unbounded). Particles farther than `r` from it cannot touch the collider.
    pub fn aabb(&self) -> Option<(Vec3, Vec3)> {
        let rotation = unit_rotation(self.rotation);
        let (center, half) = match self.shape {
            ColliderShape::Plane { .. } => return None,
            ColliderShape::Cuboid { half_extents } => {
                let m = Mat3::from_quat(rotation);
                let abs = Mat3::from_cols(m.x_axis.abs(), m.y_axis.abs(), m.z_axis.abs());
                (self.position, abs * half_extents.abs())
            }
            ColliderShape::Sphere { radius } => (self.position, Vec3::splat(radius.abs())),
            ColliderShape::Cylinder {
                radius,
                half_height,
            } => (
                self.position,
                cylinder_half_extents(rotation * Vec3::Y, radius.abs(), half_height.abs()),
            ),
            ColliderShape::Cup {
                inner_radius,
                inner_height,
                wall_thickness,
            } => {
                let (center_y, half_height, radius) =
                    cup_outer(inner_radius, inner_height, wall_thickness);
                let axis = rotation * Vec3::Y;
                (
                    self.position + axis * center_y,
                    cylinder_half_extents(axis, radius, half_height),
                )
            }
        };
        let half = match self.mode {
            ColliderMode::Solid => half,
            ColliderMode::Container { thickness } => half + Vec3::splat(thickness.abs()),
        };
        Some((center - half, center + half))
    }

    /// Signed distance and outward unit normal at the world point `p`.
    fn eval(&self, p: Vec3) -> (f32, Vec3) {
        let rotation = unit_rotation(self.rotation);
        let local = rotation.inverse() * (p - self.position);
        let (distance, gradient) = self.shape.eval(local);
        let (distance, gradient) = match self.mode {
            ColliderMode::Solid => (distance, gradient),
            ColliderMode::Container { thickness } => {
                // max(-d, d - t): the inner wall wins while d <= t / 2.
                if -distance >= distance - thickness {
                    (-distance, -gradient)
                } else {
                    (distance - thickness, gradient)
                }
            }
        };
        let normal = (rotation * gradient).normalize_or(Vec3::Y);
        (distance, normal)
    }
}

impl ColliderShape {
    /// Signed distance and gradient (unit, or zero where undefined) in the local frame.
    fn eval(&self, p: Vec3) -> (f32, Vec3) {
        match *self {
            ColliderShape::Plane { normal } => {
                let n = normal.normalize_or(Vec3::Y);
                (p.dot(n), n)
            }
            ColliderShape::Cuboid { half_extents } => cuboid_sdf(p, half_extents),
            ColliderShape::Sphere { radius } => {
                let length = p.length();
                (length - radius, p.normalize_or_zero())
            }
            ColliderShape::Cylinder {
                radius,
                half_height,
            } => {
                let (radial, rho) = radial_direction(p);
                let axial = if p.y < 0.0 { -Vec3::Y } else { Vec3::Y };
                capped_sdf(rho - radius, p.y.abs() - half_height, radial, axial)
            }
            ColliderShape::Cup {
                inner_radius,
                inner_height,
                wall_thickness,
            } => {
                let (center_y, half_height, outer_radius) =
                    cup_outer(inner_radius, inner_height, wall_thickness);
                let (radial, rho) = radial_direction(p);
                let y = p.y - center_y;
                let axial = if y < 0.0 { -Vec3::Y } else { Vec3::Y };
                let outer = capped_sdf(rho - outer_radius, y.abs() - half_height, radial, axial);
                // The cavity is a cylinder open upwards (y > 0), so the rim has no lid.
                let cavity = capped_sdf(rho - inner_radius, -p.y, radial, -Vec3::Y);
                if outer.0 >= -cavity.0 {
                    outer
                } else {
                    (-cavity.0, -cavity.1)
                }
            }
        }
    }
}

/// Exact SDF and gradient of a box centred at the origin.
fn cuboid_sdf(p: Vec3, half_extents: Vec3) -> (f32, Vec3) {
    let q = p.abs() - half_extents;
    let outside = q.max(Vec3::ZERO);
    let outside_length = outside.length();
    let sign = p.signum();
    if outside_length > 0.0 {
        (outside_length, outside / outside_length * sign)
    } else {
        // Inside (or on the surface): the nearest face is the one with the largest q.
        let distance = q.max_element();
        let axis = if q.x >= q.y && q.x >= q.z {
            Vec3::X
        } else if q.y >= q.z {
            Vec3::Y
        } else {
            Vec3::Z
        };
        (distance, axis * sign)
    }
}

/// SDF and gradient of a solid of revolution given its 2D distances: `dx` radially (along the
/// unit direction `radial`) and `dy` axially (along the unit direction `axial`).
fn capped_sdf(dx: f32, dy: f32, radial: Vec3, axial: Vec3) -> (f32, Vec3) {
    let outside = Vec2::new(dx, dy).max(Vec2::ZERO);
    let outside_length = outside.length();
    if outside_length > 0.0 {
        let w = outside / outside_length;
        (outside_length, radial * w.x + axial * w.y)
    } else if dx >= dy {
        (dx, radial)
    } else {
        (dy, axial)
    }
}

/// Unit horizontal direction from the local y axis to `p` (+x on the axis) and the distance.
fn radial_direction(p: Vec3) -> (Vec3, f32) {
    let horizontal = Vec3::new(p.x, 0.0, p.z);
    let rho = horizontal.length();
    let direction = if rho > 0.0 { horizontal / rho } else { Vec3::X };
    (direction, rho)
}

/// Outer cylinder of a cup: `(centre y, half height, radius)` in the cup's local frame.
fn cup_outer(inner_radius: f32, inner_height: f32, wall_thickness: f32) -> (f32, f32, f32) {
    (
        0.5 * (inner_height - wall_thickness),
        0.5 * (inner_height + wall_thickness),
        inner_radius + wall_thickness,
    )
}

/// Half extents of the world AABB of a capped cylinder with unit axis `axis`.
fn cylinder_half_extents(axis: Vec3, radius: f32, half_height: f32) -> Vec3 {
    let disc = (Vec3::ONE - axis * axis).max(Vec3::ZERO);
    axis.abs() * half_height + Vec3::new(disc.x.sqrt(), disc.y.sqrt(), disc.z.sqrt()) * radius
}

/// The rotation normalised, or the identity if it cannot be.
fn unit_rotation(rotation: Quat) -> Quat {
    let length_squared = rotation.length_squared();
    if length_squared.is_finite() && length_squared > f32::MIN_POSITIVE {
        rotation * length_squared.sqrt().recip()
    } else {
        Quat::IDENTITY
    }
}

/// A contact coefficient clamped to `[0, 1]` (0 if not finite).
fn unit_coefficient(value: f32) -> f32 {
    if value.is_finite() {
        value.clamp(0.0, 1.0)
    } else {
        0.0
    }
}

fn invalid(field: &'static str, reason: String) -> ValidationError {
    ValidationError::new(field, reason)
}

fn positive(field: &'static str, value: f32) -> Result<(), ValidationError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(invalid(
            field,
            format!("must be finite and > 0, got {value}"),
        ))
    }
}

fn finite_vec(field: &'static str, value: Vec3) -> Result<(), ValidationError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(invalid(field, format!("must be finite, got {value}")))
    }
}

fn unit_interval(field: &'static str, value: f32) -> Result<(), ValidationError> {
    if value.is_finite() && (0.0..=1.0).contains(&value) {
        Ok(())
    } else {
        Err(invalid(field, format!("must be in [0, 1], got {value}")))
    }
}

/// Resolves every particle (radius `r`) against every collider, in parallel.
///
/// Each particle goes through the collider list up to twice, so one that a collider pushed into
/// another (a corner between two colliders) ends up outside both. The second pass ignores
/// contacts within a small tolerance of `sdf = r`, so a particle that only touched one collider
/// is not corrected (and its friction not applied) twice. Colliders whose bounding box is
/// farther than `r` from a particle are skipped. Returns the number of particles that had a
/// contact.
///
/// # Panics
///
/// If `positions` and `velocities` have different lengths.
pub fn resolve_particles(
    colliders: &[Collider],
    positions: &mut [Vec3],
    velocities: &mut [Vec3],
    r: f32,
) -> usize {
    assert_eq!(
        positions.len(),
        velocities.len(),
        "positions and velocities must have the same length"
    );
    if colliders.is_empty() || positions.is_empty() {
        return 0;
    }
    // Bounding boxes grown by r plus a little slack for rounding; None means "always test".
    let margin = r.abs() * 1.001 + 1e-6;
    // on the stack for the usual handful of colliders, so a step allocates nothing
    let grown = |c: &Collider| c.aabb().map(|(lo, hi)| (lo - margin, hi + margin));
    let mut inline = [None; 16];
    let heap: Vec<Option<(Vec3, Vec3)>>;
    let bounds: &[Option<(Vec3, Vec3)>] = if colliders.len() <= inline.len() {
        for (b, c) in inline.iter_mut().zip(colliders) {
            *b = grown(c);
        }
        &inline[..colliders.len()]
    } else {
        heap = colliders.iter().map(grown).collect();
        &heap
    };
    let second_pass_tolerance = SECOND_PASS_TOLERANCE * r.abs();

    positions
        .par_chunks_mut(CHUNK_SIZE)
        .zip(velocities.par_chunks_mut(CHUNK_SIZE))
        .map(|(positions, velocities)| {
            let mut contacts = 0;
            for (position, velocity) in positions.iter_mut().zip(velocities.iter_mut()) {
                let mut touched = false;
                for pass in 0..2 {
                    let tolerance = if pass == 0 {
                        0.0
                    } else {
                        second_pass_tolerance
                    };
                    let mut touched_this_pass = false;
                    for (collider, bound) in colliders.iter().zip(bounds) {
                        if let Some((lo, hi)) = bound
                            && !(position.cmpge(*lo).all() && position.cmple(*hi).all())
                        {
                            continue;
                        }
                        touched_this_pass |=
                            collider.resolve_with_tolerance(position, velocity, r, tolerance);
                    }
                    touched |= touched_this_pass;
                    if !touched_this_pass {
                        break;
                    }
                }
                contacts += usize::from(touched);
            }
            contacts
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f32::consts::{FRAC_PI_2, PI};

    /// Tiny deterministic xorshift64* generator.
    struct XorShift(u64);

    impl XorShift {
        fn new(seed: u64) -> Self {
            Self(seed.max(1))
        }

        fn next_u64(&mut self) -> u64 {
            let mut x = self.0;
            x ^= x >> 12;
            x ^= x << 25;
            x ^= x >> 27;
            self.0 = x;
            x.wrapping_mul(0x2545_F491_4F6C_DD1D)
        }

        /// Uniform in [0, 1).
        fn unit(&mut self) -> f32 {
            (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
        }

        fn range(&mut self, lo: f32, hi: f32) -> f32 {
            lo + (hi - lo) * self.unit()
        }

        fn vec_in(&mut self, lo: Vec3, hi: Vec3) -> Vec3 {
            Vec3::new(
                self.range(lo.x, hi.x),
                self.range(lo.y, hi.y),
                self.range(lo.z, hi.z),
            )
        }
    }

    fn assert_close(actual: f32, expected: f32, tolerance: f32) {
        assert!(
            (actual - expected).abs() <= tolerance,
            "expected {expected}, got {actual}"
        );
    }

    fn assert_vec_close(actual: Vec3, expected: Vec3, tolerance: f32) {
        assert!(
            (actual - expected).abs().max_element() <= tolerance,
            "expected {expected}, got {actual}"
        );
    }

    /// A selection of colliders covering every shape and mode, some rotated.
    fn zoo() -> Vec<Collider> {
        let tilt = Quat::from_euler(glam::EulerRot::XYZ, 0.3, -0.7, 1.1);
        vec![
            Collider::plane(Vec3::new(0.0, 0.2, 0.0), Vec3::new(0.3, 1.0, -0.2)),
            Collider::cuboid(Vec3::new(0.1, 0.0, -0.2), Vec3::new(0.5, 0.8, 0.3))
                .with_rotation(tilt),
            Collider::sphere(Vec3::new(0.2, -0.1, 0.3), 0.7),
            Collider::cylinder(Vec3::ZERO, 0.4, 0.9).with_rotation(tilt),
            Collider::cup(Vec3::new(0.0, -0.3, 0.0), 0.5, 0.8, 0.1).with_rotation(tilt),
            Collider::tank(Vec3::splat(-0.8), Vec3::new(0.9, 1.0, 0.7), 0.2),
            Collider::cylinder(Vec3::ZERO, 0.6, 0.5).container(0.1),
            Collider::cup(Vec3::ZERO, 0.5, 0.8, 0.1).container(0.05),
        ]
    }

    #[test]
    fn plane_sdf() {
        let c = Collider::plane(Vec3::new(0.0, 1.0, 0.0), Vec3::new(0.0, 2.0, 0.0));
        assert_close(c.signed_distance(Vec3::new(3.0, 1.5, -2.0)), 0.5, 1e-6);
        assert_close(c.signed_distance(Vec3::new(3.0, 0.25, -2.0)), -0.75, 1e-6);
        assert_close(c.signed_distance(Vec3::new(7.0, 1.0, 1.0)), 0.0, 1e-6);
        let tilted = Collider::plane(Vec3::ZERO, Vec3::new(1.0, 1.0, 0.0));
        assert_close(
            tilted.signed_distance(Vec3::new(1.0, 1.0, 5.0)),
            2f32.sqrt(),
            1e-6,
        );
    }

    #[test]
    fn cuboid_sdf_values() {
        let c = Collider::cuboid(Vec3::new(1.0, 0.0, 0.0), Vec3::new(1.0, 2.0, 3.0));
        assert_close(c.signed_distance(Vec3::new(1.0, 0.0, 0.0)), -1.0, 1e-6);
        assert_close(c.signed_distance(Vec3::new(1.0, 1.5, 0.0)), -0.5, 1e-6);
        assert_close(c.signed_distance(Vec3::new(2.5, 0.0, 0.0)), 0.5, 1e-6);
        assert_close(c.signed_distance(Vec3::new(2.0, 0.3, 1.0)), 0.0, 1e-6);
        // Outside a corner: Euclidean distance to the corner.
        assert_close(
            c.signed_distance(Vec3::new(3.0, 3.0, 5.0)),
            6f32.sqrt(),
            1e-5,
        );
    }

    #[test]
    fn rotated_cuboid_sdf() {
        // Rotating 90 degrees about z maps local x to world y, so the box is 4 wide in x and
        // 2 tall in y.
        let c = Collider::cuboid(Vec3::ZERO, Vec3::new(1.0, 2.0, 3.0))
            .with_rotation(Quat::from_rotation_z(FRAC_PI_2));
        assert_close(c.signed_distance(Vec3::new(0.0, 1.5, 0.0)), 0.5, 1e-5);
        assert_close(c.signed_distance(Vec3::new(1.5, 0.0, 0.0)), -0.5, 1e-5);
        assert_close(c.signed_distance(Vec3::new(2.0, 0.0, 0.0)), 0.0, 1e-5);
        assert_vec_close(c.normal(Vec3::new(0.3, 1.5, 0.2)), Vec3::Y, 1e-5);
    }

    #[test]
    fn sphere_sdf() {
        let c = Collider::sphere(Vec3::new(0.0, 1.0, 0.0), 0.5);
        assert_close(c.signed_distance(Vec3::new(0.0, 1.0, 0.0)), -0.5, 1e-6);
        assert_close(c.signed_distance(Vec3::new(0.0, 1.0, 0.25)), -0.25, 1e-6);
        assert_close(c.signed_distance(Vec3::new(0.0, 1.5, 0.0)), 0.0, 1e-6);
        assert_close(c.signed_distance(Vec3::new(2.0, 1.0, 0.0)), 1.5, 1e-6);
    }

    #[test]
    fn cylinder_sdf() {
        let c = Collider::cylinder(Vec3::ZERO, 1.0, 2.0);
        assert_close(c.signed_distance(Vec3::ZERO), -1.0, 1e-6);
        assert_close(c.signed_distance(Vec3::new(0.0, 1.8, 0.0)), -0.2, 1e-6);
        assert_close(c.signed_distance(Vec3::new(0.0, 0.0, 3.0)), 2.0, 1e-6);
        assert_close(c.signed_distance(Vec3::new(0.0, -2.5, 0.0)), 0.5, 1e-6);
        assert_close(c.signed_distance(Vec3::new(0.6, 2.0, 0.8)), 0.0, 1e-6);
        // Beyond the rim edge: distance to the circle edge.
        assert_close(c.signed_distance(Vec3::new(4.0, 6.0, 0.0)), 5.0, 1e-5);
        // Lying on its side, the axis is world x.
        let lying = c.with_rotation(Quat::from_rotation_z(FRAC_PI_2));
        assert_close(lying.signed_distance(Vec3::new(2.5, 0.0, 0.0)), 0.5, 1e-5);
        assert_close(lying.signed_distance(Vec3::new(0.0, 1.5, 0.0)), 0.5, 1e-5);
    }

    #[test]
    fn cup_sdf() {
        // Cavity radius 1, height 2, wall 0.2; outer radius 1.2, outer bottom at y = -0.2.
        let base = Vec3::new(0.5, 1.0, 0.0);
        let c = Collider::cup(base, 1.0, 2.0, 0.2);
        let at = |x: f32, y: f32| c.signed_distance(base + Vec3::new(x, y, 0.0));
        // In the cavity: outside the solid, 0.5 from the floor.
        assert_close(at(0.0, 0.5), 0.5, 1e-5);
        assert!(at(0.7, 1.5) > 0.0);
        // In the side wall, 0.1 from both wall faces.
        assert_close(at(1.1, 1.0), -0.1, 1e-5);
        // In the bottom slab, 0.1 from the floor and the bottom.
        assert_close(at(0.0, -0.1), -0.1, 1e-5);
        assert!(at(0.5, -0.05) < 0.0);
        // Above the rim in the cavity's column: open top.
        assert!(at(0.0, 2.5) > 0.0);
        assert!(at(0.0, 2.0) > 0.0);
        // Just above the rim of the wall.
        assert_close(at(1.1, 2.3), 0.3, 1e-5);
        // Below the cup and outside it.
        assert_close(at(0.0, -0.5), 0.3, 1e-5);
        assert_close(at(2.0, 1.0), 0.8, 1e-5);
        // On the surfaces.
        assert_close(at(1.0, 1.0), 0.0, 1e-5);
        assert_close(at(1.2, 1.0), 0.0, 1e-5);
        assert_close(at(0.3, 0.0), 0.0, 1e-5);
    }

    #[test]
    fn container_sdf() {
        let c = Collider::tank(Vec3::ZERO, Vec3::new(2.0, 1.0, 1.0), 0.2);
        assert_close(c.signed_distance(Vec3::new(1.0, 0.5, 0.5)), 0.5, 1e-6);
        assert_close(c.signed_distance(Vec3::new(0.3, 0.5, 0.5)), 0.3, 1e-6);
        assert_close(c.signed_distance(Vec3::new(-0.05, 0.5, 0.5)), -0.05, 1e-6);
        assert_close(c.signed_distance(Vec3::new(-0.15, 0.5, 0.5)), -0.05, 1e-6);
        assert_close(c.signed_distance(Vec3::new(-0.5, 0.5, 0.5)), 0.3, 1e-6);
        // The normal points out of the solid: into the fluid inside, away from the tank outside.
        assert_vec_close(c.normal(Vec3::new(0.1, 0.5, 0.5)), Vec3::X, 1e-6);
        assert_vec_close(c.normal(Vec3::new(-0.15, 0.5, 0.5)), -Vec3::X, 1e-6);
        assert_vec_close(c.normal(Vec3::new(-0.05, 0.5, 0.5)), Vec3::X, 1e-6);
    }

    #[test]
    fn normals_on_faces() {
        let cuboid = Collider::cuboid(Vec3::new(1.0, 0.0, 0.0), Vec3::new(1.0, 2.0, 3.0));
        assert_vec_close(cuboid.normal(Vec3::new(2.0, 0.3, 0.2)), Vec3::X, 1e-6);
        assert_vec_close(cuboid.normal(Vec3::new(0.0, -0.3, 0.2)), -Vec3::X, 1e-6);
        assert_vec_close(cuboid.normal(Vec3::new(1.5, 2.0, -1.0)), Vec3::Y, 1e-6);
        assert_vec_close(cuboid.normal(Vec3::new(0.5, 1.0, -3.0)), -Vec3::Z, 1e-6);
        assert_vec_close(cuboid.normal(Vec3::new(1.5, 1.0, -3.1)), -Vec3::Z, 1e-6);

        let center = Vec3::new(0.0, 1.0, 0.0);
        let sphere = Collider::sphere(center, 0.5);
        let mut rng = XorShift::new(7);
        for _ in 0..100 {
            let dir = rng
                .vec_in(Vec3::splat(-1.0), Vec3::splat(1.0))
                .normalize_or(Vec3::X);
            let p = center + dir * 0.5;
            assert_vec_close(sphere.normal(p), dir, 1e-5);
        }

        let cylinder = Collider::cylinder(Vec3::ZERO, 1.0, 2.0);
        let angle = 0.8f32;
        let side = Vec3::new(angle.cos(), 0.0, angle.sin());
        assert_vec_close(cylinder.normal(side + Vec3::Y * 0.7), side, 1e-6);
        assert_vec_close(cylinder.normal(side * 1.3 - Vec3::Y), side, 1e-6);
        assert_vec_close(cylinder.normal(Vec3::new(0.2, 2.0, 0.3)), Vec3::Y, 1e-6);
        assert_vec_close(cylinder.normal(Vec3::new(0.2, -2.0, 0.3)), -Vec3::Y, 1e-6);
        // Rotated: the caps face world x.
        let lying = cylinder.with_rotation(Quat::from_rotation_z(-FRAC_PI_2));
        assert_vec_close(lying.normal(Vec3::new(2.0, 0.1, 0.1)), Vec3::X, 1e-5);
        assert_vec_close(lying.normal(Vec3::new(0.0, 1.0, 0.0)), Vec3::Y, 1e-5);

        let cup = Collider::cup(Vec3::ZERO, 1.0, 2.0, 0.2);
        assert_vec_close(cup.normal(Vec3::new(0.3, 0.0, 0.2)), Vec3::Y, 1e-6);
        assert_vec_close(cup.normal(Vec3::new(0.0, 1.0, 0.95)), -Vec3::Z, 1e-6);
        assert_vec_close(cup.normal(Vec3::new(0.0, 1.0, 1.25)), Vec3::Z, 1e-6);
        assert_vec_close(cup.normal(Vec3::new(0.0, -0.3, 0.0)), -Vec3::Y, 1e-6);
    }

    #[test]
    fn normals_unit_and_match_finite_differences() {
        let mut rng = XorShift::new(12345);
        for collider in zoo() {
            let mut compared = 0;
            for _ in 0..2000 {
                let p = rng.vec_in(Vec3::splat(-1.5), Vec3::splat(1.5));
                let n = collider.normal(p);
                assert!(n.is_finite(), "{collider:?} at {p}: {n}");
                assert_close(n.length(), 1.0, 1e-5);

                // Away from kinks the finite-difference gradient is unit and matches.
                let h = 1e-3;
                let g = Vec3::new(
                    collider.signed_distance(p + Vec3::X * h)
                        - collider.signed_distance(p - Vec3::X * h),
                    collider.signed_distance(p + Vec3::Y * h)
                        - collider.signed_distance(p - Vec3::Y * h),
                    collider.signed_distance(p + Vec3::Z * h)
                        - collider.signed_distance(p - Vec3::Z * h),
                ) / (2.0 * h);
                if (g.length() - 1.0).abs() < 1e-2 {
                    compared += 1;
                    assert!(
                        n.dot(g.normalize()) > 0.99,
                        "{collider:?} at {p}: analytic {n}, numeric {g}"
                    );
                }
            }
            assert!(compared > 1000, "{collider:?}: only {compared} compared");
        }
        // Degenerate points still give a unit normal.
        let sphere = Collider::sphere(Vec3::ONE, 1.0);
        assert_eq!(sphere.normal(Vec3::ONE), Vec3::Y);
        let cylinder = Collider::cylinder(Vec3::ZERO, 1.0, 1.0);
        assert!(cylinder.normal(Vec3::ZERO).is_normalized());
    }

    #[test]
    fn particle_falling_onto_plane() {
        let r = 0.05;
        let plane = Collider::plane(Vec3::ZERO, Vec3::Y);
        let mut p = Vec3::new(0.3, 0.01, -0.2);
        let mut v = Vec3::new(1.0, -2.0, 0.5);
        assert!(plane.resolve(&mut p, &mut v, r));
        assert!(plane.signed_distance(p) >= r - 1e-5);
        assert!(v.dot(plane.normal(p)) >= 0.0);
        assert_vec_close(p, Vec3::new(0.3, r, -0.2), 1e-6);
        assert_vec_close(v, Vec3::new(1.0, 0.0, 0.5), 1e-6);

        // Penetrated deep below the plane.
        let mut p = Vec3::new(0.0, -0.3, 0.0);
        let mut v = Vec3::new(0.0, -1.0, 0.0);
        assert!(plane.resolve(&mut p, &mut v, r));
        assert!(plane.signed_distance(p) >= r - 1e-5);
        assert!(v.y >= 0.0);

        // Far away: untouched.
        let mut p = Vec3::new(0.0, 0.3, 0.0);
        let mut v = Vec3::new(0.0, -1.0, 0.0);
        assert!(!plane.resolve(&mut p, &mut v, r));
        assert_eq!(
            (p, v),
            (Vec3::new(0.0, 0.3, 0.0), Vec3::new(0.0, -1.0, 0.0))
        );
    }

    #[test]
    fn particle_leaving_plane_keeps_normal_velocity() {
        let plane = Collider::plane(Vec3::ZERO, Vec3::Y);
        let mut p = Vec3::new(0.0, 0.01, 0.0);
        let mut v = Vec3::new(0.5, 2.0, 0.0);
        assert!(plane.resolve(&mut p, &mut v, 0.05));
        assert_vec_close(v, Vec3::new(0.5, 2.0, 0.0), 1e-6);
    }

    #[test]
    fn restitution_reflects_normal_velocity() {
        let plane = Collider::plane(Vec3::ZERO, Vec3::Y).with_restitution(1.0);
        let mut p = Vec3::new(0.0, 0.02, 0.0);
        let mut v = Vec3::new(0.7, -2.0, 0.0);
        assert!(plane.resolve(&mut p, &mut v, 0.05));
        assert_vec_close(v, Vec3::new(0.7, 2.0, 0.0), 1e-6);

        let half = plane.with_restitution(0.5);
        let mut p = Vec3::new(0.0, 0.02, 0.0);
        let mut v = Vec3::new(0.7, -2.0, 0.0);
        assert!(half.resolve(&mut p, &mut v, 0.05));
        assert_vec_close(v, Vec3::new(0.7, 1.0, 0.0), 1e-6);

        // On a tilted plane the reflection is about the plane's normal.
        let n = Vec3::new(1.0, 1.0, 0.0).normalize();
        let tilted = Collider::plane(Vec3::ZERO, n).with_restitution(1.0);
        let mut p = Vec3::ZERO;
        let mut v = Vec3::new(0.0, -1.0, 0.0);
        assert!(tilted.resolve(&mut p, &mut v, 0.05));
        assert_vec_close(v, Vec3::new(1.0, 0.0, 0.0), 1e-6);
        assert_close(tilted.signed_distance(p), 0.05, 1e-6);
    }

    #[test]
    fn friction_removes_tangential_velocity() {
        let plane = Collider::plane(Vec3::ZERO, Vec3::Y).with_friction(1.0);
        let mut p = Vec3::new(0.0, 0.02, 0.0);
        let mut v = Vec3::new(0.7, -2.0, -0.4);
        assert!(plane.resolve(&mut p, &mut v, 0.05));
        assert_vec_close(v, Vec3::ZERO, 1e-6);

        let half = Collider::plane(Vec3::ZERO, Vec3::Y).with_friction(0.5);
        let mut p = Vec3::new(0.0, 0.02, 0.0);
        let mut v = Vec3::new(0.8, -2.0, -0.4);
        assert!(half.resolve(&mut p, &mut v, 0.05));
        assert_vec_close(v, Vec3::new(0.4, 0.0, -0.2), 1e-6);
    }

    #[test]
    fn moving_collider_drags_particles() {
        let lin = Vec3::new(2.0, 0.0, 0.0);
        let r = 0.05;
        let floor = Collider::cuboid(Vec3::new(0.0, -0.5, 0.0), Vec3::new(5.0, 0.5, 5.0))
            .with_velocity(lin, Vec3::ZERO)
            .with_friction(1.0);
        let mut rng = XorShift::new(99);
        for _ in 0..200 {
            let mut p = rng.vec_in(Vec3::new(-2.0, -0.02, -2.0), Vec3::new(2.0, 0.04, 2.0));
            let mut v = rng.vec_in(Vec3::splat(-1.0), Vec3::new(1.0, 0.0, 1.0));
            assert!(floor.resolve(&mut p, &mut v, r));
            assert_vec_close(v, lin, 1e-5);
            assert_close(p.y, r, 1e-5);
        }

        // A floor moving up pushes a resting particle up with it.
        let lift = Collider::plane(Vec3::ZERO, Vec3::Y).with_velocity(Vec3::Y, Vec3::ZERO);
        let mut p = Vec3::new(0.0, 0.04, 0.0);
        let mut v = Vec3::ZERO;
        assert!(lift.resolve(&mut p, &mut v, r));
        assert_vec_close(v, Vec3::Y, 1e-6);
    }

    #[test]
    fn rotating_collider_surface_velocity() {
        let spinner = Collider::cylinder(Vec3::new(1.0, 0.0, 0.0), 1.0, 1.0)
            .with_velocity(Vec3::ZERO, Vec3::Y);
        // omega = +y, r = +x offset: omega x r = -z.
        assert_vec_close(
            spinner.velocity_at(Vec3::new(2.0, 0.0, 0.0)),
            -Vec3::Z,
            1e-6,
        );
        assert_vec_close(
            spinner.velocity_at(Vec3::new(1.0, 5.0, 0.0)),
            Vec3::ZERO,
            1e-6,
        );

        let sticky = spinner.with_friction(1.0);
        let mut p = Vec3::new(2.02, 0.0, 0.0);
        let mut v = Vec3::ZERO;
        assert!(sticky.resolve(&mut p, &mut v, 0.05));
        assert_vec_close(p, Vec3::new(2.05, 0.0, 0.0), 1e-6);
        assert_vec_close(v, sticky.velocity_at(p), 1e-6);
        assert_close(v.z, -1.05, 1e-5);
    }

    #[test]
    fn advance_moves_pose() {
        let mut c = Collider::cuboid(Vec3::ZERO, Vec3::new(1.0, 0.1, 0.1))
            .with_velocity(Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, PI, 0.0));
        for _ in 0..10 {
            c.advance(0.05);
        }
        assert_vec_close(c.position, Vec3::new(0.5, 0.0, 0.0), 1e-5);
        // Half a turn of pi rad/s is a quarter turn about y: the long axis now lies along z.
        assert_vec_close(c.rotation * Vec3::X, -Vec3::Z, 1e-5);
        assert_close(c.signed_distance(Vec3::new(0.5, 0.0, 0.9)), -0.1, 1e-5);
        assert!(c.signed_distance(Vec3::new(1.4, 0.0, 0.0)) > 0.0);
    }

    #[test]
    fn non_finite_particles_are_skipped() {
        let plane = Collider::plane(Vec3::ZERO, Vec3::Y);
        let mut p = Vec3::new(f32::NAN, -1.0, 0.0);
        let mut v = Vec3::ZERO;
        assert!(!plane.resolve(&mut p, &mut v, 0.05));
        assert!(p.x.is_nan() && p.y == -1.0 && v == Vec3::ZERO);

        let mut p = Vec3::new(0.0, -1.0, 0.0);
        let mut v = Vec3::new(0.0, f32::INFINITY, 0.0);
        assert!(!plane.resolve(&mut p, &mut v, 0.05));
        assert_eq!(p, Vec3::new(0.0, -1.0, 0.0));
        assert_eq!(v.x, 0.0);
        assert!(v.y.is_infinite());
    }

    #[test]
    fn tank_keeps_random_particles_inside() {
        let (min, max) = (Vec3::new(-1.0, 0.0, -0.5), Vec3::new(1.0, 1.5, 0.5));
        let thickness = 0.2;
        let r = 0.05;
        let tank = Collider::tank(min, max, thickness);
        let mut rng = XorShift::new(2024);
        let mut positions: Vec<Vec3> = (0..10_000).map(|_| rng.vec_in(min, max)).collect();
        let mut velocities: Vec<Vec3> = (0..10_000)
            .map(|_| rng.vec_in(Vec3::splat(-3.0), Vec3::splat(3.0)))
            .collect();
        for (p, v) in positions.iter_mut().zip(&mut velocities) {
            tank.resolve(p, v, r);
        }
        for (p, v) in positions.iter().zip(&velocities) {
            assert!(
                p.cmpge(min + r - 1e-5).all() && p.cmple(max - r + 1e-5).all(),
                "{p} escaped"
            );
            assert!(v.is_finite());
        }

        // Overshoot through the walls (and edges and corners) by less than half the thickness,
        // measured as the distance to the inner box.
        let overshoot = 0.45 * thickness;
        let inner = Collider::cuboid((min + max) * 0.5, (max - min) * 0.5);
        let mut positions: Vec<Vec3> = (0..20_000)
            .map(|_| rng.vec_in(min - overshoot, max + overshoot))
            .filter(|p| inner.signed_distance(*p) < overshoot)
            .collect();
        let outside = positions
            .iter()
            .filter(|p| !(p.cmpge(min).all() && p.cmple(max).all()))
            .count();
        assert!(outside > 1000, "only {outside} outside");
        let start = positions.clone();
        let mut velocities: Vec<Vec3> = positions.iter().map(|p| *p * 2.0).collect();
        let contacts = resolve_particles(&[tank], &mut positions, &mut velocities, r);
        assert!(contacts >= outside);
        let center = (min + max) * 0.5;
        let reach = (max - min) * 0.5 - r;
        for ((p, v), p0) in positions.iter().zip(&velocities).zip(&start) {
            assert!(
                p.cmpge(min + r - 1e-5).all() && p.cmple(max - r + 1e-5).all(),
                "{p} not brought back"
            );
            assert!(tank.signed_distance(*p) >= r - 1e-5);
            // A particle that hit a wall and rests against it no longer moves into it.
            for axis in 0..3 {
                let hit = (p0[axis] - center[axis]).abs() > reach[axis];
                let resting = (p[axis] - center[axis]).abs() >= reach[axis] - 1e-6;
                if hit && resting {
                    assert!(
                        v[axis] * (p[axis] - center[axis]) <= 1e-5,
                        "{p0} -> {p} {v}"
                    );
                }
            }
        }
    }

    #[test]
    fn cup_catches_particles_through_the_floor() {
        let (inner_radius, inner_height, wall) = (0.5, 0.6, 0.1);
        let base = Vec3::new(0.2, 1.0, -0.3);
        let cup = Collider::cup(base, inner_radius, inner_height, wall);
        let r = 0.03;
        let mut rng = XorShift::new(31);
        for _ in 0..2000 {
            // Anywhere over the floor, including next to the inner wall, up to 0.4 wall below.
            let angle = rng.range(0.0, 2.0 * PI);
            let rho = inner_radius * rng.unit().sqrt();
            let y = rng.range(-0.4 * wall, r);
            let start = base + Vec3::new(rho * angle.cos(), y, rho * angle.sin());
            let (mut p, mut v) = (start, Vec3::new(0.1, -2.0, 0.0));
            assert!(cup.resolve(&mut p, &mut v, r));
            let local = p - base;
            assert!(local.y >= r - 1e-5, "{start} -> {p}: below the floor");
            assert!(local.y < inner_height);
            assert!(Vec2::new(local.x, local.z).length() <= inner_radius - r + 1e-5);
            assert!(cup.signed_distance(p) >= r - 1e-5);
            assert!(v.y >= -1e-6);
        }
    }

    #[test]
    fn cup_pushes_outside_particles_outward() {
        let (inner_radius, inner_height, wall) = (0.5, 0.6, 0.1);
        let cup = Collider::cup(Vec3::ZERO, inner_radius, inner_height, wall);
        let outer = inner_radius + wall;
        let r = 0.03;
        let mut rng = XorShift::new(5);
        for _ in 0..2000 {
            let angle = rng.range(0.0, 2.0 * PI);
            let rho = rng.range(outer - 0.4 * wall, outer + r);
            let y = rng.range(0.1, 0.9) * inner_height;
            let dir = Vec3::new(angle.cos(), 0.0, angle.sin());
            let (mut p, mut v) = (dir * rho + Vec3::Y * y, -dir);
            assert!(cup.resolve(&mut p, &mut v, r));
            let rho_after = Vec2::new(p.x, p.z).length();
            assert!(rho_after >= outer + r - 1e-5, "pushed to {rho_after}");
            assert_close(p.y, y, 1e-5);
            assert!(v.dot(dir) >= -1e-6);
        }
    }

    #[test]
    fn resolve_particles_matches_single_resolve() {
        let r = 0.04;
        let mut rng = XorShift::new(77);
        for collider in zoo() {
            let collider = collider.with_friction(0.3).with_restitution(0.2);
            let positions: Vec<Vec3> = (0..5000)
                .map(|_| rng.vec_in(Vec3::splat(-1.5), Vec3::splat(1.5)))
                .collect();
            let velocities: Vec<Vec3> = (0..5000)
                .map(|_| rng.vec_in(Vec3::splat(-1.0), Vec3::splat(1.0)))
                .collect();

            let (mut p_loop, mut v_loop) = (positions.clone(), velocities.clone());
            let mut expected = 0;
            for (p, v) in p_loop.iter_mut().zip(&mut v_loop) {
                expected += usize::from(collider.resolve(p, v, r));
            }
            let (mut p_par, mut v_par) = (positions, velocities);
            let count = resolve_particles(&[collider], &mut p_par, &mut v_par, r);
            assert!(expected > 0, "{collider:?}");
            assert_eq!(count, expected, "{collider:?}");
            assert_eq!(p_par, p_loop, "{collider:?}");
            assert_eq!(v_par, v_loop, "{collider:?}");
        }
    }

    #[test]
    fn resolve_particles_handles_corners() {
        let r = 0.05;
        let floor = Collider::plane(Vec3::ZERO, Vec3::Y);
        let wall = Collider::plane(Vec3::ZERO, Vec3::X);
        // A wall leaning back, away from the fluid (an obtuse corner).
        let slanted = Collider::plane(Vec3::ZERO, Vec3::new(1.0, 0.3, 0.0));
        let mut rng = XorShift::new(3);
        for colliders in [
            [floor, wall],
            [wall, floor],
            [floor, slanted],
            [slanted, floor],
        ] {
            let mut positions: Vec<Vec3> = (0..3000)
                .map(|_| rng.vec_in(Vec3::new(-0.1, -0.1, -1.0), Vec3::new(0.2, 0.2, 1.0)))
                .collect();
            let start = positions.clone();
            let mut velocities = vec![Vec3::new(-1.0, -1.0, 0.3); positions.len()];
            let count = resolve_particles(&colliders, &mut positions, &mut velocities, r);
            assert!(count > 1000);
            for ((p, v), p0) in positions.iter().zip(&velocities).zip(&start) {
                for c in &colliders {
                    assert!(c.signed_distance(*p) >= r - 1e-5, "{p0} -> {p} in {c:?}");
                    // No velocity into a collider the particle hit and rests against.
                    if c.signed_distance(*p0) < r && c.signed_distance(*p) < r + 1e-6 {
                        assert!(v.dot(c.normal(*p)) >= -1e-5, "{p} {v} into {c:?}");
                    }
                }
            }
        }
        // The orthogonal corner is resolved exactly.
        let mut positions = vec![Vec3::new(-0.01, -0.02, 0.0)];
        let mut velocities = vec![Vec3::new(-1.0, -1.0, 0.5)];
        assert_eq!(
            resolve_particles(&[floor, wall], &mut positions, &mut velocities, r),
            1
        );
        assert_vec_close(positions[0], Vec3::new(r, r, 0.0), 1e-6);
        assert_vec_close(velocities[0], Vec3::new(0.0, 0.0, 0.5), 1e-6);

        // An overhanging wall (an acute corner): pushing out of one plane pushes into the other,
        // and the second pass removes most of what the first pass left.
        let overhang = Collider::plane(Vec3::ZERO, Vec3::new(1.0, -0.3, 0.0));
        let colliders = [floor, overhang];
        let start: Vec<Vec3> = (0..3000)
            .map(|_| rng.vec_in(Vec3::new(-0.1, -0.1, -1.0), Vec3::new(0.2, 0.2, 1.0)))
            .collect();
        let worst = |positions: &[Vec3]| {
            positions
                .iter()
                .flat_map(|p| colliders.iter().map(|c| r - c.signed_distance(*p)))
                .fold(0.0f32, f32::max)
        };
        let (mut one_pass, mut v_one) = (start.clone(), vec![Vec3::NEG_ONE; start.len()]);
        for (p, v) in one_pass.iter_mut().zip(&mut v_one) {
            for c in &colliders {
                c.resolve(p, v, r);
            }
        }
        let (mut two_pass, mut v_two) = (start.clone(), vec![Vec3::NEG_ONE; start.len()]);
        resolve_particles(&colliders, &mut two_pass, &mut v_two, r);
        let (worst_one, worst_two) = (worst(&one_pass), worst(&two_pass));
        assert!(worst_one > 0.01, "{worst_one}");
        assert!(worst_two < 0.2 * worst_one, "{worst_two} vs {worst_one}");
    }

    #[test]
    fn resolve_particles_skips_far_colliders() {
        let colliders = [
            Collider::sphere(Vec3::new(10.0, 0.0, 0.0), 1.0),
            Collider::plane(Vec3::new(0.0, -5.0, 0.0), Vec3::Y),
        ];
        let mut positions = vec![Vec3::ZERO, Vec3::new(10.0, 1.01, 0.0)];
        let mut velocities = vec![Vec3::X, Vec3::ZERO];
        assert_eq!(
            resolve_particles(&colliders, &mut positions, &mut velocities, 0.05),
            1
        );
        assert_eq!(positions[0], Vec3::ZERO);
        assert_eq!(velocities[0], Vec3::X);
        assert_vec_close(positions[1], Vec3::new(10.0, 1.05, 0.0), 1e-5);
        assert_eq!(
            resolve_particles(&[], &mut positions, &mut velocities, 0.05),
            0
        );
    }

    #[test]
    fn aabb_bounds_the_solid() {
        assert_eq!(Collider::plane(Vec3::ZERO, Vec3::Y).aabb(), None);
        assert_eq!(
            Collider::sphere(Vec3::ONE, 0.5).aabb(),
            Some((Vec3::splat(0.5), Vec3::splat(1.5)))
        );
        let (lo, hi) = Collider::tank(Vec3::ZERO, Vec3::new(2.0, 1.0, 1.0), 0.1)
            .aabb()
            .unwrap();
        assert_vec_close(lo, Vec3::splat(-0.1), 1e-6);
        assert_vec_close(hi, Vec3::new(2.1, 1.1, 1.1), 1e-6);
        let (lo, hi) = Collider::cup(Vec3::ZERO, 1.0, 2.0, 0.2).aabb().unwrap();
        assert_vec_close(lo, Vec3::new(-1.2, -0.2, -1.2), 1e-6);
        assert_vec_close(hi, Vec3::new(1.2, 2.0, 1.2), 1e-6);

        // Every point of the solid lies in the box, and the box is reasonably tight.
        let mut rng = XorShift::new(11);
        for collider in zoo().into_iter().filter(|c| c.aabb().is_some()) {
            let (lo, hi) = collider.aabb().unwrap();
            let (mut seen_lo, mut seen_hi) = (Vec3::MAX, Vec3::MIN);
            for _ in 0..50_000 {
                let p = rng.vec_in(lo - 0.5, hi + 0.5);
                if collider.signed_distance(p) < 0.0 {
                    assert!(
                        p.cmpge(lo).all() && p.cmple(hi).all(),
                        "{p} outside {collider:?}"
                    );
                    seen_lo = seen_lo.min(p);
                    seen_hi = seen_hi.max(p);
                }
            }
            assert!((seen_lo - lo).max_element() < 0.1, "{collider:?}");
            assert!((hi - seen_hi).max_element() < 0.1, "{collider:?}");
        }
    }

    #[test]
    fn validate_reports_the_field() {
        assert_eq!(Collider::default().validate(), Ok(()));
        for collider in zoo() {
            assert_eq!(collider.validate(), Ok(()), "{collider:?}");
        }
        let field = |c: Collider| match c.validate() {
            Err(e) => e.path,
            Ok(()) => "ok".to_string(),
        };
        assert_eq!(field(Collider::sphere(Vec3::ZERO, -1.0)), "shape.radius");
        assert_eq!(
            field(Collider::cylinder(Vec3::ZERO, 1.0, 0.0)),
            "shape.half_height"
        );
        assert_eq!(
            field(Collider::cup(Vec3::ZERO, 1.0, 1.0, f32::NAN)),
            "shape.wall_thickness"
        );
        assert_eq!(
            field(Collider::cuboid(Vec3::ZERO, Vec3::new(1.0, -1.0, 1.0))),
            "shape.half_extents"
        );
        assert_eq!(
            field(Collider::plane(Vec3::ZERO, Vec3::ZERO)),
            "shape.normal"
        );
        assert_eq!(
            field(Collider::sphere(Vec3::new(0.0, f32::NAN, 0.0), 1.0)),
            "position"
        );
        assert_eq!(
            field(Collider::default().with_restitution(2.0)),
            "restitution"
        );
        assert_eq!(field(Collider::default().with_friction(-0.1)), "friction");
        assert_eq!(field(Collider::default().container(0.0)), "mode.thickness");
        assert_eq!(
            field(Collider::default().with_rotation(Quat::from_xyzw(0.0, 0.0, 0.0, f32::NAN))),
            "rotation"
        );
        assert_eq!(
            field(Collider::default().with_velocity(Vec3::ZERO, Vec3::splat(f32::INFINITY))),
            "angular_velocity"
        );
        let message = Collider::default()
            .with_restitution(2.0)
            .validate()
            .unwrap_err()
            .to_string();
        assert!(
            message.contains("restitution") && message.contains('2'),
            "{message}"
        );
    }

    #[test]
    fn serde_round_trip() {
        let collider = Collider::cup(Vec3::new(1.0, 2.0, 3.0), 0.5, 0.7, 0.05)
            .with_rotation(Quat::from_rotation_x(0.3))
            .with_velocity(Vec3::X, Vec3::new(0.0, 0.5, 0.0))
            .with_restitution(0.25)
            .with_friction(0.75)
            .container(0.02);
        let json = serde_json::to_string(&collider).unwrap();
        let back: Collider = serde_json::from_str(&json).unwrap();
        assert_eq!(back, collider);
        for collider in zoo() {
            let json = serde_json::to_string(&collider).unwrap();
            assert_eq!(serde_json::from_str::<Collider>(&json).unwrap(), collider);
        }
    }

    #[test]
    fn serde_defaults() {
        let sphere: Collider =
            serde_json::from_str(r#"{ "shape": { "Sphere": { "radius": 0.5 } } }"#).unwrap();
        assert_eq!(sphere, Collider::sphere(Vec3::ZERO, 0.5));
        assert_eq!(sphere.mode, ColliderMode::Solid);
        assert_eq!(sphere.rotation, Quat::IDENTITY);
        assert_eq!((sphere.restitution, sphere.friction), (0.0, 0.0));

        let tank: Collider = serde_json::from_str(
            r#"{
                "shape": { "Cuboid": { "half_extents": [1.0, 2.0, 3.0] } },
                "mode": { "Container": { "thickness": 0.1 } },
                "position": [0.0, 2.0, 0.0],
                "friction": 0.5
            }"#,
        )
        .unwrap();
        assert_eq!(
            tank,
            Collider::cuboid(Vec3::new(0.0, 2.0, 0.0), Vec3::new(1.0, 2.0, 3.0))
                .container(0.1)
                .with_friction(0.5)
        );

        let empty: Collider = serde_json::from_str("{}").unwrap();
        assert_eq!(empty, Collider::default());
        assert_eq!(empty.shape, ColliderShape::Plane { normal: Vec3::Y });
    }
}
