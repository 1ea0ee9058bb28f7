//! The one vocabulary of solid geometry: [`Shape`], in its local frame, in metres, with half
//! extents, placed by a pose.
//!
//! The same enum describes a boundary in a scene file (`boundaries[i].shape`, placed by
//! `boundaries[i].pose`), and a collider component in the Bevy plugin (placed by the entity's
//! transform). It becomes boundary particles ([`Shape::sample`]) or, for the shapes with a
//! closed-form distance, an analytic collider ([`Shape::analytic`], the
//! [`crate::collider::ColliderShape`] subset with the same names and units).
//!
//! ```
//! use sph::shape::Shape;
//! use glam::Vec3;
//! let tank = Shape::Tank { half_extents: Vec3::new(0.5, 0.3, 0.2), thickness: 0.0 };
//! let walls = tank.sample(0.02).unwrap(); // one layer of particles on the inner walls
//! assert!(walls.iter().all(|p| p.abs().cmple(Vec3::new(0.5, 0.3, 0.2) + 1e-4).all()));
//! ```

use crate::collider::{ColliderMode, ColliderShape};
use crate::error::ValidationError;
use crate::sampling;
use glam::Vec3;
use serde::{Deserialize, Serialize};

/// Solid geometry in its local frame (metres): a box and a tank by their half extents, a
/// cylinder and a cup along local y.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "bevy_reflect", derive(bevy_reflect::Reflect))]
pub enum Shape {
    /// A solid box centred at the origin.
    Cuboid {
        /// Half extents (m).
        half_extents: Vec3,
    },
    /// A closed container whose inner walls are at ±`half_extents`.
    Tank {
        /// Half extents of the inside (m).
        half_extents: Vec3,
        /// Wall thickness (m). As boundary particles: `thickness / spacing` layers, at least
        /// one (0 gives one layer); analytic: must be > 0.
        #[serde(default)]
        thickness: f32,
    },
    /// A sphere centred at the origin.
    Sphere {
        /// Radius (m).
        radius: f32,
    },
    /// A capped cylinder along local y, centred at the origin.
    Cylinder {
        /// Radius (m).
        radius: f32,
        /// Half height (m).
        half_height: f32,
    },
    /// An open cup along local y, the origin at the centre of its inner floor.
    Cup {
        /// Inner radius (m).
        inner_radius: f32,
        /// Inner height, floor to rim (m).
        inner_height: f32,
        /// Wall and bottom thickness (m).
        wall_thickness: f32,
    },
    /// The half-space below the plane through the origin with this normal (analytic only: a
    /// plane has no boundary particles).
    Plane {
        /// Normal (local; need not be unit length).
        normal: Vec3,
    },
    /// A triangle mesh. In the Bevy plugin a mesh with no vertices stands for the entity's
    /// own `Mesh3d`.
    Mesh {
        /// Vertex positions (m).
        vertices: Vec<Vec3>,
        /// Triangles as indices into `vertices`.
        triangles: Vec<[u32; 3]>,
    },
}

impl Default for Shape {
    /// A 10 cm cube.
    fn default() -> Self {
        Shape::Cuboid {
            half_extents: Vec3::splat(0.05),
        }
    }
}

fn positive(path: &str, value: f32) -> Result<(), ValidationError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(ValidationError::new(
            path,
            format!("must be finite and > 0 (got {value})"),
        ))
    }
}

fn positive_vec(path: &str, value: Vec3) -> Result<(), ValidationError> {
    if value.is_finite() && value.min_element() > 0.0 {
        Ok(())
    } else {
        Err(ValidationError::new(
            path,
            format!("must be finite and > 0 on every axis (got {value})"),
        ))
    }
}

impl Shape {
    /// Short name of the variant (`"tank"`, `"mesh"`), for messages.
    pub fn name(&self) -> &'static str {
        match self {
            Shape::Cuboid { .. } => "cuboid",
            Shape::Tank { .. } => "tank",
            Shape::Sphere { .. } => "sphere",
            Shape::Cylinder { .. } => "cylinder",
            Shape::Cup { .. } => "cup",
            Shape::Plane { .. } => "plane",
            Shape::Mesh { .. } => "mesh",
        }
    }

    /// Checks the parameters; the error's path is the parameter (`radius`, `half_extents`,
    /// `triangles[3]`).
    pub fn validate(&self) -> Result<(), ValidationError> {
        match self {
            Shape::Cuboid { half_extents } => positive_vec("half_extents", *half_extents),
            Shape::Tank {
                half_extents,
                thickness,
            } => {
                positive_vec("half_extents", *half_extents)?;
                if thickness.is_finite() && *thickness >= 0.0 {
                    Ok(())
                } else {
                    Err(ValidationError::new(
                        "thickness",
                        format!("must be finite and ≥ 0 (got {thickness})"),
                    ))
                }
            }
            Shape::Sphere { radius } => positive("radius", *radius),
            Shape::Cylinder {
                radius,
                half_height,
            } => {
                positive("radius", *radius)?;
                positive("half_height", *half_height)
            }
            Shape::Cup {
                inner_radius,
                inner_height,
                wall_thickness,
            } => {
                positive("inner_radius", *inner_radius)?;
                positive("inner_height", *inner_height)?;
                positive("wall_thickness", *wall_thickness)
            }
            Shape::Plane { normal } => {
                if normal.is_finite() && normal.length_squared() > f32::MIN_POSITIVE {
                    Ok(())
                } else {
                    Err(ValidationError::new(
                        "normal",
                        format!("must be finite and non-zero (got {normal})"),
                    ))
                }
            }
            Shape::Mesh {
                vertices,
                triangles,
            } => {
                if let Some(i) = vertices.iter().position(|v| !v.is_finite()) {
                    return Err(ValidationError::new(
                        format!("vertices[{i}]"),
                        "must be finite",
                    ));
                }
                if let Some(t) = triangles
                    .iter()
                    .position(|t| t.iter().any(|&k| k as usize >= vertices.len()))
                {
                    return Err(ValidationError::new(
                        format!("triangles[{t}]"),
                        format!("refers to a vertex beyond the {} given", vertices.len()),
                    ));
                }
                Ok(())
            }
        }
    }

    /// The shape under a transform's `scale` (absolute values): boxes and meshes per axis,
    /// a sphere by the largest factor, cylinders and cups radially by the larger of x and z
    /// and axially by y; a tank's wall thickness and a plane's normal are kept.
    pub fn scaled(&self, scale: Vec3) -> Shape {
        let s = scale.abs();
        let radial = s.x.max(s.z);
        match self {
            Shape::Cuboid { half_extents } => Shape::Cuboid {
                half_extents: *half_extents * s,
            },
            Shape::Tank {
                half_extents,
                thickness,
            } => Shape::Tank {
                half_extents: *half_extents * s,
                thickness: *thickness,
            },
            Shape::Sphere { radius } => Shape::Sphere {
                radius: radius * s.max_element(),
            },
            Shape::Cylinder {
                radius,
                half_height,
            } => Shape::Cylinder {
                radius: radius * radial,
                half_height: half_height * s.y,
            },
            Shape::Cup {
                inner_radius,
                inner_height,
                wall_thickness,
            } => Shape::Cup {
                inner_radius: inner_radius * radial,
                inner_height: inner_height * s.y,
                wall_thickness: wall_thickness * radial,
            },
            Shape::Plane { normal } => Shape::Plane { normal: *normal },
            Shape::Mesh {
                vertices,
                triangles,
            } => Shape::Mesh {
                vertices: vertices.iter().map(|v| *v * scale).collect(),
                triangles: triangles.clone(),
            },
        }
    }

    /// Boundary particles on the surface at `spacing` (m), in the local frame; a tank's walls
    /// are `thickness / spacing` layers (at least one). A plane is refused (it is infinite).
    pub fn sample(&self, spacing: f32) -> Result<Vec<Vec3>, ValidationError> {
        self.validate()?;
        let points = match self {
            Shape::Cuboid { half_extents } => {
                sampling::box_surface(-*half_extents, *half_extents, spacing)
            }
            Shape::Tank {
                half_extents,
                thickness,
            } => {
                let layers = if spacing.is_finite() && spacing > 0.0 {
                    (thickness / spacing).round().clamp(1.0, 64.0) as u32
                } else {
                    1
                };
                sampling::box_container(-*half_extents, *half_extents, spacing, layers)
            }
            Shape::Sphere { radius } => sampling::sphere_surface(Vec3::ZERO, *radius, spacing),
            Shape::Cylinder {
                radius,
                half_height,
            } => sampling::cylinder_surface(Vec3::ZERO, *radius, 2.0 * half_height, spacing),
            Shape::Cup {
                inner_radius,
                inner_height,
                wall_thickness,
            } => sampling::cup(
                Vec3::ZERO,
                *inner_radius,
                *inner_height,
                *wall_thickness,
                spacing,
            ),
            Shape::Plane { .. } => {
                return Err(ValidationError::whole(
                    "a plane is infinite and has no boundary particles: use it as an analytic \
                     collider",
                ));
            }
            Shape::Mesh {
                vertices,
                triangles,
            } => {
                if triangles.is_empty() {
                    return Err(ValidationError::new(
                        "triangles",
                        "the mesh has no triangles",
                    ));
                }
                let tris: Vec<[Vec3; 3]> = triangles
                    .iter()
                    .map(|t| t.map(|i| vertices[i as usize]))
                    .collect();
                sampling::triangle_mesh(&tris, spacing)
            }
        };
        points.map_err(ValidationError::from)
    }

    /// The analytic collider's shape and mode (a tank is a cuboid container), or `None` for a
    /// mesh (it has no closed-form distance).
    pub fn analytic(&self) -> Option<(ColliderShape, ColliderMode)> {
        let solid = ColliderMode::Solid;
        Some(match *self {
            Shape::Cuboid { half_extents } => (ColliderShape::Cuboid { half_extents }, solid),
            Shape::Tank {
                half_extents,
                thickness,
            } => (
                ColliderShape::Cuboid { half_extents },
                ColliderMode::Container { thickness },
            ),
            Shape::Sphere { radius } => (ColliderShape::Sphere { radius }, solid),
            Shape::Cylinder {
                radius,
                half_height,
            } => (
                ColliderShape::Cylinder {
                    radius,
                    half_height,
                },
                solid,
            ),
            Shape::Cup {
                inner_radius,
                inner_height,
                wall_thickness,
            } => (
                ColliderShape::Cup {
                    inner_radius,
                    inner_height,
                    wall_thickness,
                },
                solid,
            ),
            Shape::Plane { normal } => (ColliderShape::Plane { normal }, solid),
            Shape::Mesh { .. } => return None,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_tank_in_half_extents_matches_its_inner_walls() {
        let h = Vec3::new(0.2, 0.1, 0.15);
        let spacing = 0.01;
        let one = Shape::Tank {
            half_extents: h,
            thickness: 0.0,
        }
        .sample(spacing)
        .unwrap();
        let lo = one.iter().fold(Vec3::INFINITY, |a, p| a.min(*p));
        let hi = one.iter().fold(Vec3::NEG_INFINITY, |a, p| a.max(*p));
        // the first layer lies on the inner walls at ±h
        assert!((lo + h).abs().max_element() < 1e-5, "{lo}");
        assert!((hi - h).abs().max_element() < 1e-5, "{hi}");
        let three = Shape::Tank {
            half_extents: h,
            thickness: 3.0 * spacing,
        }
        .sample(spacing)
        .unwrap();
        assert!(
            three.len() > 2 * one.len(),
            "3 layers: {} vs {}",
            three.len(),
            one.len()
        );
    }

    #[test]
    fn a_cylinder_is_as_tall_as_twice_its_half_height() {
        let points = Shape::Cylinder {
            radius: 0.05,
            half_height: 0.1,
        }
        .sample(0.01)
        .unwrap();
        let (lo, hi) = points
            .iter()
            .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), p| {
                (a.min(p.y), b.max(p.y))
            });
        assert!((hi - lo - 0.2).abs() < 1e-4, "height {}", hi - lo);
    }

    #[test]
    fn bad_parameters_are_named() {
        let path = |s: Shape| s.validate().unwrap_err().path;
        assert_eq!(path(Shape::Sphere { radius: -1.0 }), "radius");
        assert_eq!(
            path(Shape::Tank {
                half_extents: Vec3::ONE,
                thickness: f32::NAN
            }),
            "thickness"
        );
        assert_eq!(
            path(Shape::Mesh {
                vertices: vec![Vec3::ZERO; 2],
                triangles: vec![[0, 1, 2]]
            }),
            "triangles[0]"
        );
        assert_eq!(
            Shape::Plane { normal: Vec3::Y }
                .sample(0.01)
                .unwrap_err()
                .path,
            ""
        );
        assert_eq!(
            Shape::Cuboid {
                half_extents: Vec3::ONE
            }
            .sample(-1.0)
            .unwrap_err()
            .path,
            "spacing"
        );
    }

    #[test]
    fn scaling_follows_the_axes() {
        let s = Shape::Cup {
            inner_radius: 1.0,
            inner_height: 2.0,
            wall_thickness: 0.1,
        }
        .scaled(Vec3::new(2.0, 3.0, -1.0));
        assert_eq!(
            s,
            Shape::Cup {
                inner_radius: 2.0,
                inner_height: 6.0,
                wall_thickness: 0.2
            }
        );
        let (shape, mode) = Shape::Tank {
            half_extents: Vec3::ONE,
            thickness: 0.1,
        }
        .analytic()
        .unwrap();
        assert_eq!(
            shape,
            ColliderShape::Cuboid {
                half_extents: Vec3::ONE
            }
        );
        assert_eq!(mode, ColliderMode::Container { thickness: 0.1 });
    }
}
