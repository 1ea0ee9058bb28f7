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
use crate::error::ValidationError;
use crate::guards::StepGuards;
use crate::settings::SimulationSettings;
use crate::shape::Shape;
use crate::world::FluidWorld;
use glam::Vec3;
use serde::{Deserialize, Serialize};

/// A set of boundary particles in a scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoundarySpec {
    /// Name (diagnostics; the Bevy plugin matches it with entities).
    #[serde(default)]
    pub name: String,
    /// The geometry.
    pub shape: Shape,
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
    pub fn validate(&self) -> Result<(), ValidationError> {
        self.settings.validate().map_err(|e| e.within("settings"))?;
        self.guards.validate("guards.")?;
        if !(self.duration.is_finite() && self.duration >= 0.0 && self.duration <= 1.0e5) {
            return Err(ValidationError::new(
                "duration",
                format!("must be in [0, 100000] s (got {})", self.duration),
            ));
        }
        let r = self.settings.particle_radius;
        let mut total: u64 = 0;
        for (i, b) in self.fluid_blocks.iter().enumerate() {
            let field = format!("fluid_blocks[{i}]");
            crate::settings::Aabb::new(b.min, b.max).validate(&field)?;
            if !b.velocity.is_finite() {
                return Err(ValidationError::new(
                    format!("{field}.velocity"),
                    "must be finite",
                ));
            }
            total = total.saturating_add(b.count(r));
        }
        if total > self.settings.max_particles as u64 {
            return Err(ValidationError::new(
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
                return Err(ValidationError::new(
                    format!("{field}.pose"),
                    "must be finite",
                ));
            }
            if !b.linear_velocity.is_finite() {
                return Err(ValidationError::new(
                    format!("{field}.linear_velocity"),
                    "must be finite",
                ));
            }
            if !b.angular_velocity.is_finite() {
                return Err(ValidationError::new(
                    format!("{field}.angular_velocity"),
                    "must be finite",
                ));
            }
            if let Some(s) = b.spacing
                && !(s.is_finite() && s >= 0.25 * r && s <= 4.0 * r)
            {
                return Err(ValidationError::new(
                    format!("{field}.spacing"),
                    format!("must be between 0.5 r and 4 r (r = {r}; got {s})"),
                ));
            }
            b.shape
                .validate()
                .map_err(|e| e.within(&format!("{field}.shape")))?;
        }
        for (i, c) in self.colliders.iter().enumerate() {
            c.validate()
                .map_err(|e| e.within(&format!("colliders[{i}]")))?;
        }
        for (i, e) in self.emitters.iter().enumerate() {
            e.validate(&format!("emitters[{i}]"))?;
        }
        for (i, k) in self.kill_volumes.iter().enumerate() {
            k.region.validate(&format!("kill_volumes[{i}].region"))?;
        }
        crate::effects::validate_list(&self.effects, "effects")?;
        Ok(())
    }

    /// Validates the scene and builds the world: samples the boundaries, fills the blocks, adds
    /// colliders, emitters and kill volumes.
    pub fn build(&self) -> Result<FluidWorld, ValidationError> {
        self.validate()?;
        let mut world = FluidWorld::new(self.settings).map_err(|e| e.within("settings"))?;
        let default_spacing = self.settings.spacing();
        for (i, b) in self.boundaries.iter().enumerate() {
            let points = b
                .shape
                .sample(b.spacing.unwrap_or(default_spacing))
                .map_err(|e| sampling_error(i, e))?;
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
        world.set_effects(self.effects.clone())?;
        world.guards = self.guards;
        Ok(world)
    }
}

/// A sampling error of boundary `i` at the path of the scene's field it is about: the shape's
/// parameter, a triangle of a mesh, the boundary's spacing, or the shape as a whole (too many
/// points).
fn sampling_error(i: usize, e: ValidationError) -> ValidationError {
    if e.path == "spacing" {
        e.within(&format!("boundaries[{i}]"))
    } else {
        e.within(&format!("boundaries[{i}].shape"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::settings::Aabb;

    fn field_of(scene: &Scene) -> String {
        scene.validate().unwrap_err().path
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
            shape: Shape::Mesh {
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
            assert_eq!(e.path, "guards.max_separation_speed", "{bad}: {e}");
        }
    }

    #[test]
    fn sampling_errors_name_the_boundary() {
        let mut s = Scene::default();
        s.boundaries.push(BoundarySpec {
            name: String::new(),
            shape: Shape::Sphere { radius: -1.0 },
            motion: BoundaryMotion::Static,
            pose: Pose::default(),
            linear_velocity: Vec3::ZERO,
            angular_velocity: Vec3::ZERO,
            spacing: None,
        });
        let e = s.build().unwrap_err();
        assert_eq!(e.path, "boundaries[0].shape.radius");
        assert!(e.reason.contains("-1"), "{e}");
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
            shape: Shape::Cup {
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
