//! Scene descriptions: everything needed to build a [`FluidWorld`], as plain serde data.
//!
//! The core only defines the types and their validation; reading RON or JSON text is left to
//! the host (the `sph` runner, the Bevy plugin's asset loader), which keeps this crate free of
//! format dependencies. Every field has a default, unknown fields are refused (a typo is an
//! error, not a silent default), and [`Scene::validate`] names the first bad field by its path,
//! e.g. `fluid_blocks[1].max`.
//!
//! Opt-in effects (viscosity models, XSPH, surface tension and adhesion, vorticity confinement,
//! boundary friction) are declared in [`Scene::effects`]; see [`EffectSpec`].
//!
//! ```
//! use sph::prelude::*;
//! let scene = Scene {
//!     name: "small box".into(),
//!     fluid_blocks: vec![FluidBlock { min: Vec3::ZERO, max: Vec3::splat(0.2), velocity: Vec3::ZERO }],
//!     colliders: vec![Collider::tank(Vec3::ZERO, Vec3::splat(0.5), 0.1)],
//!     ..Default::default()
//! };
//! let world = scene.build().unwrap();
//! assert_eq!(world.len(), 64);
//! ```

use crate::boundary::{BoundaryMotion, BoundarySet, Pose};
use crate::collider::Collider;
use crate::effects::EffectSpec;
use crate::emitter::{FluidBlock, KillVolume, NozzleEmitter};
use crate::guards::StepGuards;
use crate::sampling::{self, SamplingError};
use crate::settings::{SettingsError, SimulationSettings};
use crate::world::FluidWorld;
use glam::Vec3;
use serde::{Deserialize, Serialize};
use std::fmt;

/// A scene that was refused: the path of the bad field and why.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneError {
    /// Path of the field, e.g. `boundaries[0].shape.radius`.
    pub field: String,
    /// What is wrong.
    pub message: String,
}

impl SceneError {
    /// An error for `field`.
    pub fn new(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            message: message.into(),
        }
    }

    fn from_settings(prefix: &str, e: SettingsError) -> Self {
        Self::new(format!("{prefix}{}", e.field), e.reason)
    }
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "`{}`: {}", self.field, self.message)
    }
}

impl std::error::Error for SceneError {}

/// Geometry that is turned into boundary particles.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum BoundaryShape {
    /// A closed tank: particles on the inner walls of [min, max], `layers` thick.
    BoxContainer {
        /// Inner lower corner.
        min: Vec3,
        /// Inner upper corner.
        max: Vec3,
        /// Wall layers (1 or more).
        #[serde(default = "one")]
        layers: u32,
    },
    /// The surface of a solid box.
    Box {
        /// Lower corner.
        min: Vec3,
        /// Upper corner.
        max: Vec3,
    },
    /// A sphere's surface.
    Sphere {
        /// Centre.
        center: Vec3,
        /// Radius.
        radius: f32,
    },
    /// A closed cylinder, axis y.
    Cylinder {
        /// Centre.
        center: Vec3,
        /// Radius.
        radius: f32,
        /// Height.
        height: f32,
    },
    /// An open cup, axis y; `base` is the centre of the inner floor.
    Cup {
        /// Centre of the inner floor.
        base: Vec3,
        /// Inner radius.
        inner_radius: f32,
        /// Inner height (floor to rim).
        inner_height: f32,
        /// Wall and bottom thickness.
        wall_thickness: f32,
    },
    /// A triangle mesh in the set's local frame.
    Mesh {
        /// Vertex positions.
        vertices: Vec<Vec3>,
        /// Triangles as vertex indices.
        triangles: Vec<[u32; 3]>,
    },
}

fn one() -> u32 {
    1
}

impl BoundaryShape {
    /// Samples the shape at `spacing` (points in the set's local frame).
    pub fn sample(&self, spacing: f32) -> Result<Vec<Vec3>, SamplingError> {
        match self {
            BoundaryShape::BoxContainer { min, max, layers } => {
                sampling::box_container(*min, *max, spacing, *layers)
            }
            BoundaryShape::Box { min, max } => sampling::box_surface(*min, *max, spacing),
            BoundaryShape::Sphere { center, radius } => {
                sampling::sphere_surface(*center, *radius, spacing)
            }
            BoundaryShape::Cylinder {
                center,
                radius,
                height,
            } => sampling::cylinder_surface(*center, *radius, *height, spacing),
            BoundaryShape::Cup {
                base,
                inner_radius,
                inner_height,
                wall_thickness,
            } => sampling::cup(
                *base,
                *inner_radius,
                *inner_height,
                *wall_thickness,
                spacing,
            ),
            BoundaryShape::Mesh {
                vertices,
                triangles,
            } => {
                let tris: Vec<[Vec3; 3]> = triangles
                    .iter()
                    .map(|t| t.map(|i| vertices.get(i as usize).copied().unwrap_or(Vec3::NAN)))
                    .collect();
                sampling::triangle_mesh(&tris, spacing)
            }
        }
    }
}

/// A set of boundary particles in a scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoundarySpec {
    /// Name (diagnostics; the Bevy plugin matches it with entities).
    #[serde(default)]
    pub name: String,
    /// The geometry.
    pub shape: BoundaryShape,
    /// Static or kinematic.
    #[serde(default)]
    pub motion: BoundaryMotion,
    /// Pose of the set (the shape is given in this frame).
    #[serde(default)]
    pub pose: Pose,
    /// Initial linear velocity (kinematic sets).
    #[serde(default)]
    pub linear_velocity: Vec3,
    /// Initial angular velocity (kinematic sets).
    #[serde(default)]
    pub angular_velocity: Vec3,
    /// Sampling spacing (m); default: the fluid's lattice spacing 2r.
    #[serde(default)]
    pub spacing: Option<f32>,
}

/// Everything a fluid world is built from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Scene {
    /// Name.
    pub name: String,
    /// What the scene shows.
    pub description: String,
    /// Fluid and numerics.
    pub settings: SimulationSettings,
    /// How long the headless runner simulates (s).
    pub duration: f32,
    /// Blocks of fluid at the start.
    pub fluid_blocks: Vec<FluidBlock>,
    /// Boundary particle sets.
    pub boundaries: Vec<BoundarySpec>,
    /// Analytic colliders.
    pub colliders: Vec<Collider>,
    /// Emitters.
    pub emitters: Vec<NozzleEmitter>,
    /// Kill volumes.
    pub kill_volumes: Vec<KillVolume>,
    /// Opt-in effects (viscosity, XSPH, surface tension and adhesion, vorticity confinement,
    /// boundary friction); none by default. See [`EffectSpec`].
    pub effects: Vec<EffectSpec>,
    /// Guards on the state of a step (see [`crate::guards`]): e.g.
    /// `guards: (max_separation_speed: 2.0)` for a scene that spawns fluid into a collider.
    /// The defaults are [`StepGuards::default`] (separation speed 10 m/s).
    pub guards: StepGuards,
}

impl Default for Scene {
    fn default() -> Self {
        Self {
            name: "unnamed".into(),
            description: String::new(),
            settings: SimulationSettings::default(),
            duration: 1.0,
            fluid_blocks: Vec::new(),
            boundaries: Vec::new(),
            colliders: Vec::new(),
            emitters: Vec::new(),
            kill_volumes: Vec::new(),
            effects: Vec::new(),
            guards: StepGuards::default(),
        }
    }
}

impl Scene {
    /// Checks every part; the error names the first bad field. Sampling is not done here
    /// (see [`Scene::build`]), but its size is estimated and absurd sizes are refused.
    pub fn validate(&self) -> Result<(), SceneError> {
        self.settings
            .validate()
            .map_err(|e| SceneError::from_settings("settings.", e))?;
        self.guards
            .validate("guards.")
            .map_err(|e| SceneError::from_settings("", e))?;
        if !(self.duration.is_finite() && self.duration >= 0.0 && self.duration <= 1.0e5) {
            return Err(SceneError::new(
                "duration",
                format!("must be in [0, 100000] s (got {})", self.duration),
            ));
        }
        let r = self.settings.particle_radius;
        let mut total: u64 = 0;
        for (i, b) in self.fluid_blocks.iter().enumerate() {
            let field = format!("fluid_blocks[{i}]");
            crate::settings::Aabb::new(b.min, b.max)
                .validate(&field)
                .map_err(|e| SceneError::from_settings("", e))?;
            if !b.velocity.is_finite() {
                return Err(SceneError::new(
                    format!("{field}.velocity"),
                    "must be finite",
                ));
            }
            total = total.saturating_add(b.count(r));
        }
        if total > self.settings.max_particles as u64 {
            return Err(SceneError::new(
                "fluid_blocks",
                format!(
                    "would create {total} particles, more than settings.max_particles = {}",
                    self.settings.max_particles
                ),
            ));
        }
        for (i, b) in self.boundaries.iter().enumerate() {
            let field = format!("boundaries[{i}]");
            if !(b.pose.translation.is_finite() && b.pose.rotation.is_finite()) {
                return Err(SceneError::new(format!("{field}.pose"), "must be finite"));
            }
            if !b.linear_velocity.is_finite() {
                return Err(SceneError::new(
                    format!("{field}.linear_velocity"),
                    "must be finite",
                ));
            }
            if !b.angular_velocity.is_finite() {
                return Err(SceneError::new(
                    format!("{field}.angular_velocity"),
                    "must be finite",
                ));
            }
            if let Some(s) = b.spacing
                && !(s.is_finite() && s >= 0.25 * r && s <= 4.0 * r)
            {
                return Err(SceneError::new(
                    format!("{field}.spacing"),
                    format!("must be between 0.5 r and 4 r (r = {r}; got {s})"),
                ));
            }
            if let BoundaryShape::Mesh {
                vertices,
                triangles,
            } = &b.shape
                && let Some(t) = triangles
                    .iter()
                    .position(|t| t.iter().any(|&k| k as usize >= vertices.len()))
            {
                return Err(SceneError::new(
                    format!("{field}.shape.triangles[{t}]"),
                    format!("refers to a vertex beyond the {} given", vertices.len()),
                ));
            }
        }
        for (i, c) in self.colliders.iter().enumerate() {
            c.validate().map_err(|e| {
                let crate::collider::ColliderError::Invalid { field, .. } = &e;
                SceneError::new(format!("colliders[{i}].{field}"), e.to_string())
            })?;
        }
        for (i, e) in self.emitters.iter().enumerate() {
            e.validate(&format!("emitters[{i}]"))
                .map_err(|e| SceneError::from_settings("", e))?;
        }
        for (i, k) in self.kill_volumes.iter().enumerate() {
            k.region
                .validate(&format!("kill_volumes[{i}].region"))
                .map_err(|e| SceneError::from_settings("", e))?;
        }
        crate::effects::validate_list(&self.effects, "effects")
            .map_err(|e| SceneError::from_settings("", e))?;
        Ok(())
    }

    /// Validates the scene and builds the world: samples the boundaries, fills the blocks, adds
    /// colliders, emitters and kill volumes.
    pub fn build(&self) -> Result<FluidWorld, SceneError> {
        self.validate()?;
        let mut world = FluidWorld::new(self.settings)
            .map_err(|e| SceneError::from_settings("settings.", e))?;
        let default_spacing = self.settings.spacing();
        for (i, b) in self.boundaries.iter().enumerate() {
            let points = b
                .shape
                .sample(b.spacing.unwrap_or(default_spacing))
                .map_err(|e| SceneError::new(sampling_field(i, &e), e.to_string()))?;
            let name = if b.name.is_empty() {
                format!("boundary {i}")
            } else {
                b.name.clone()
            };
            let mut set = BoundarySet::new(name, b.motion, points, b.pose);
            set.linear_velocity = b.linear_velocity;
            set.angular_velocity = b.angular_velocity;
            world.add_boundary(set);
        }
        for block in &self.fluid_blocks {
            world.fill_block(block);
        }
        for c in &self.colliders {
            world.add_collider(*c);
        }
        for e in &self.emitters {
            world.add_emitter(*e);
        }
        world.kill_volumes.extend(self.kill_volumes.iter().copied());
        world
            .set_effects(self.effects.clone())
            .map_err(|e| SceneError::from_settings("", e))?;
        world.guards = self.guards;
        Ok(world)
    }
}

/// Path of the field a sampling error of boundary `i` is about: the shape's parameter, a
/// triangle of a mesh, the boundary's spacing, or the shape as a whole (too many points).
fn sampling_field(i: usize, e: &SamplingError) -> String {
    match e {
        SamplingError::InvalidParameter { name, .. } if *name == "spacing" => {
            format!("boundaries[{i}].spacing")
        }
        SamplingError::InvalidParameter { name, .. } => format!("boundaries[{i}].shape.{name}"),
        SamplingError::NonFiniteTriangle { index } => {
            format!("boundaries[{i}].shape.triangles[{index}]")
        }
        SamplingError::TooManyPoints { .. } => format!("boundaries[{i}].shape"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::settings::Aabb;

    fn field_of(scene: &Scene) -> String {
        scene.validate().unwrap_err().field
    }

    #[test]
    fn bad_fields_are_named_by_path() {
        assert!(Scene::default().validate().is_ok());
        let mut s = Scene::default();
        s.settings.particle_radius = -0.1;
        assert_eq!(field_of(&s), "settings.particle_radius");
        let mut s = Scene::default();
        s.settings.rest_density = 0.0;
        assert_eq!(field_of(&s), "settings.rest_density");
        let mut s = Scene::default();
        s.fluid_blocks.push(FluidBlock {
            min: Vec3::ZERO,
            max: Vec3::splat(1000.0),
            velocity: Vec3::ZERO,
        });
        assert_eq!(
            field_of(&s),
            "fluid_blocks",
            "a billion particles are refused"
        );
        let mut s = Scene::default();
        s.fluid_blocks.push(FluidBlock {
            min: Vec3::ONE,
            max: Vec3::ZERO,
            velocity: Vec3::ZERO,
        });
        assert_eq!(field_of(&s), "fluid_blocks[0]");
        let mut s = Scene::default();
        s.emitters.push(NozzleEmitter {
            speed: 0.0,
            ..Default::default()
        });
        assert_eq!(field_of(&s), "emitters[0].speed");
        let mut s = Scene::default();
        s.colliders.push(Collider::sphere(Vec3::NAN, 1.0));
        assert_eq!(field_of(&s), "colliders[0].position");
        let mut s = Scene::default();
        s.kill_volumes.push(KillVolume {
            region: Aabb::new(Vec3::ONE, Vec3::ONE),
        });
        assert_eq!(field_of(&s), "kill_volumes[0].region");
        let mut s = Scene::default();
        s.boundaries.push(BoundarySpec {
            name: "bad mesh".into(),
            shape: BoundaryShape::Mesh {
                vertices: vec![Vec3::ZERO, Vec3::X],
                triangles: vec![[0, 1, 2]],
            },
            motion: BoundaryMotion::Static,
            pose: Pose::default(),
            linear_velocity: Vec3::ZERO,
            angular_velocity: Vec3::ZERO,
            spacing: None,
        });
        assert_eq!(field_of(&s), "boundaries[0].shape.triangles[0]");
    }

    #[test]
    fn scenes_set_the_separation_guard() {
        let scene: Scene = ron::from_str("(guards: (max_separation_speed: 2.0))").unwrap();
        assert_eq!(scene.build().unwrap().guards.max_separation_speed, 2.0);
        let world = Scene::default().build().unwrap();
        assert_eq!(world.guards.max_separation_speed, 10.0, "10 m/s by default");
        assert!(world.guards.limits_separation());
        let scene: Scene = ron::from_str("(guards: (max_separation_speed: inf))").unwrap();
        assert!(
            !scene.build().unwrap().guards.limits_separation(),
            "inf: off"
        );
        for bad in ["-1.0", "0.0", "NaN"] {
            let scene: Scene =
                ron::from_str(&format!("(guards: (max_separation_speed: {bad}))")).unwrap();
            let e = scene.validate().unwrap_err();
            assert_eq!(e.field, "guards.max_separation_speed", "{bad}: {e}");
        }
    }

    #[test]
    fn sampling_errors_name_the_boundary() {
        let mut s = Scene::default();
        s.boundaries.push(BoundarySpec {
            name: String::new(),
            shape: BoundaryShape::Sphere {
                center: Vec3::ZERO,
                radius: -1.0,
            },
            motion: BoundaryMotion::Static,
            pose: Pose::default(),
            linear_velocity: Vec3::ZERO,
            angular_velocity: Vec3::ZERO,
            spacing: None,
        });
        let e = s.build().unwrap_err();
        assert_eq!(e.field, "boundaries[0].shape.radius");
        assert!(e.message.contains("radius"), "{e}");
    }

    #[test]
    fn a_cup_of_boundary_particles_holds_water() {
        let r = 0.01;
        let mut s = Scene {
            settings: SimulationSettings {
                particle_radius: r,
                ..Default::default()
            },
            ..Default::default()
        };
        s.boundaries.push(BoundarySpec {
            name: "cup".into(),
            shape: BoundaryShape::Cup {
                base: Vec3::ZERO,
                inner_radius: 0.08,
                inner_height: 0.15,
                wall_thickness: 0.02,
            },
            motion: BoundaryMotion::Static,
            pose: Pose::default(),
            linear_velocity: Vec3::ZERO,
            angular_velocity: Vec3::ZERO,
            spacing: None,
        });
        s.emitters.push(NozzleEmitter {
            position: Vec3::new(0.0, 0.2, 0.0),
            direction: Vec3::NEG_Y,
            radius: 0.02,
            speed: 1.0,
            rate: None,
            enabled: true,
        });
        let mut world = s.build().unwrap();
        for _ in 0..45 {
            world.advance(1.0 / 60.0);
        }
        assert!(world.len() > 200, "emitted {}", world.len());
        let outside = world
            .positions()
            .iter()
            .filter(|p| p.y < -0.005 || (p.x * p.x + p.z * p.z).sqrt() > 0.08 + 0.005)
            .count();
        assert_eq!(outside, 0, "water outside the cup");
    }
}
