//! Bad input: scene files that are malformed or hold absurd values are refused with an error
//! that names the field, and neither the scene parser nor the mesh sampler panics on any
//! input (seeded property tests, a modest number of cases so that they run in seconds).

use sph::boundary::{BoundaryMotion, Pose};
use sph::prelude::*;
use sph::sampling::{self, MAX_SAMPLES, SamplingError};
use sph::scene::BoundarySpec;
use sph_test_support::rng::{self, Rng};

/// A small valid scene with one of everything that has numbers in it.
fn base_scene() -> Scene {
    Scene {
        settings: SimulationSettings {
            particle_radius: 0.02,
            ..Default::default()
        },
        fluid_blocks: vec![FluidBlock {
            min: Vec3::ZERO,
            max: Vec3::splat(0.2),
            velocity: Vec3::ZERO,
        }],
        boundaries: vec![BoundarySpec {
            name: "ball".into(),
            shape: Shape::Sphere { radius: 0.1 },
            motion: BoundaryMotion::Static,
            pose: Pose {
                translation: Vec3::new(0.5, 0.5, 0.5),
                ..Pose::default()
            },
            linear_velocity: Vec3::ZERO,
            angular_velocity: Vec3::ZERO,
            spacing: None,
        }],
        colliders: vec![Collider::sphere(Vec3::new(-0.5, 0.2, 0.0), 0.1)],
        emitters: vec![NozzleEmitter::default()],
        kill_volumes: vec![KillVolume {
            region: Aabb::new(Vec3::splat(-2.0), Vec3::splat(-1.0)),
        }],
        ..Default::default()
    }
}

/// Every number of [`base_scene`]: the path an error must name, and how to set it.
type Setter = fn(&mut Scene, f32);

fn numeric_fields() -> Vec<(&'static str, Setter)> {
    vec![
        ("settings.particle_radius", |s, v| {
            s.settings.particle_radius = v
        }),
        ("settings.support_factor", |s, v| {
            s.settings.support_factor = v
        }),
        ("settings.rest_density", |s, v| s.settings.rest_density = v),
        ("settings.kinematic_viscosity", |s, v| {
            s.settings.kinematic_viscosity = v
        }),
        ("settings.gravity", |s, v| s.settings.gravity.y = v),
        ("settings.domain", |s, v| s.settings.domain.min.x = v),
        ("settings.solver.max_density_error_pct", |s, v| {
            if let SolverSettings::Dfsph {
                max_density_error_pct,
                ..
            } = &mut s.settings.solver
            {
                *max_density_error_pct = v;
            }
        }),
        ("settings.time_step.cfl", |s, v| {
            if let TimeStepMode::Cfl { cfl, .. } = &mut s.settings.time_step {
                *cfl = v;
            }
        }),
        ("settings.time_step.dt_min", |s, v| {
            if let TimeStepMode::Cfl { dt_min, .. } = &mut s.settings.time_step {
                *dt_min = v;
            }
        }),
        ("duration", |s, v| s.duration = v),
        ("fluid_blocks[0]", |s, v| s.fluid_blocks[0].max.y = v),
        ("fluid_blocks[0].velocity", |s, v| {
            s.fluid_blocks[0].velocity.x = v
        }),
        ("boundaries[0].pose", |s, v| {
            s.boundaries[0].pose.translation.z = v
        }),
        ("boundaries[0].linear_velocity", |s, v| {
            s.boundaries[0].linear_velocity.x = v
        }),
        ("boundaries[0].angular_velocity", |s, v| {
            s.boundaries[0].angular_velocity.y = v
        }),
        ("boundaries[0].spacing", |s, v| {
            s.boundaries[0].spacing = Some(v)
        }),
        ("boundaries[0].shape.radius", |s, v| {
            if let Shape::Sphere { radius } = &mut s.boundaries[0].shape {
                *radius = v;
            }
        }),
        ("colliders[0].position", |s, v| {
            s.colliders[0].position.y = v
        }),
        ("colliders[0].shape.radius", |s, v| {
            s.colliders[0].shape = ColliderShape::Sphere { radius: v };
        }),
        ("colliders[0].restitution", |s, v| {
            s.colliders[0].restitution = v
        }),
        ("emitters[0].position", |s, v| s.emitters[0].position.z = v),
        ("emitters[0].direction", |s, v| {
            s.emitters[0].direction.x = v
        }),
        ("emitters[0].radius", |s, v| s.emitters[0].radius = v),
        ("emitters[0].speed", |s, v| s.emitters[0].speed = v),
        ("emitters[0].rate", |s, v| s.emitters[0].rate = Some(v)),
        ("kill_volumes[0].region", |s, v| {
            s.kill_volumes[0].region.max.x = v
        }),
    ]
}

/// Validates and, if valid, builds the scene (sampling included).
fn check(scene: &Scene) -> Result<(), ValidationError> {
    scene.validate()?;
    scene.build().map(|_| ())
}

#[test]
fn the_base_scene_is_valid() {
    let world = base_scene().build().expect("valid");
    assert_eq!(
        world.len(),
        125,
        "5 × 5 × 5 particles of 4 cm in a 20 cm block"
    );
}

#[test]
fn a_non_finite_number_anywhere_is_refused_with_its_field() {
    for (path, set) in numeric_fields() {
        for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
            let mut scene = base_scene();
            set(&mut scene, bad);
            let e = check(&scene).expect_err(path);
            assert_eq!(e.path, path, "{bad} in {path}: {e}");
        }
    }
}

#[test]
fn absurd_values_are_refused_with_their_field() {
    let cases: Vec<(&str, Setter, f32)> = vec![
        (
            "settings.particle_radius",
            |s, v| s.settings.particle_radius = v,
            -0.1,
        ),
        (
            "settings.particle_radius",
            |s, v| s.settings.particle_radius = v,
            0.0,
        ),
        (
            "settings.rest_density",
            |s, v| s.settings.rest_density = v,
            0.0,
        ),
        (
            "settings.rest_density",
            |s, v| s.settings.rest_density = v,
            -1000.0,
        ),
        (
            "settings.kinematic_viscosity",
            |s, v| s.settings.kinematic_viscosity = v,
            -1.0,
        ),
        ("settings.gravity", |s, v| s.settings.gravity.y = v, -1.0e9),
        (
            "settings.support_factor",
            |s, v| s.settings.support_factor = v,
            100.0,
        ),
        ("duration", |s, v| s.duration = v, -1.0),
        (
            "boundaries[0].shape.radius",
            |s, v| {
                if let Shape::Sphere { radius } = &mut s.boundaries[0].shape {
                    *radius = v;
                }
            },
            -0.1,
        ),
        // a sphere of 1 km at 4 cm: billions of boundary particles
        (
            "boundaries[0].shape",
            |s, v| {
                if let Shape::Sphere { radius } = &mut s.boundaries[0].shape {
                    *radius = v;
                }
            },
            1000.0,
        ),
        (
            "colliders[0].shape.radius",
            |s, v| {
                s.colliders[0].shape = ColliderShape::Sphere { radius: v };
            },
            0.0,
        ),
        ("emitters[0].speed", |s, v| s.emitters[0].speed = v, -3.0),
        ("emitters[0].speed", |s, v| s.emitters[0].speed = v, 1.0e6),
        (
            "emitters[0].rate",
            |s, v| s.emitters[0].rate = Some(v),
            -5.0,
        ),
    ];
    for (path, set, value) in cases {
        let mut scene = base_scene();
        set(&mut scene, value);
        let e = check(&scene).expect_err(path);
        assert_eq!(e.path, path, "{value} in {path}: {e}");
    }
    // a billion fluid particles
    let mut scene = base_scene();
    scene.fluid_blocks[0].max = Vec3::splat(40.0);
    assert_eq!(check(&scene).unwrap_err().path, "fluid_blocks");
    // a particle budget of a billion
    let mut scene = base_scene();
    scene.settings.max_particles = 1_000_000_000;
    assert_eq!(check(&scene).unwrap_err().path, "settings.max_particles");
}

#[test]
fn malformed_files_name_the_field_or_the_position() {
    // a misspelt field is an error, not a silent default
    let e = ron::from_str::<Scene>("(settings: (particle_radus: 0.01))").unwrap_err();
    assert!(e.to_string().contains("particle_radus"), "{e}");
    let e =
        serde_json::from_str::<Scene>(r#"{"settings": {"rest_density": "heavy"}}"#).unwrap_err();
    assert!(e.line() == 1 && e.column() > 0, "{e}");
    // RON can spell NaN: parsing succeeds and validation names the field
    let scene: Scene = ron::from_str("(settings: (rest_density: NaN))").expect("parses");
    assert_eq!(scene.validate().unwrap_err().path, "settings.rest_density");
    let scene: Scene =
        ron::from_str("(fluid_blocks: [(min: (0, 0, 0), max: (1, inf, 1))])").expect("parses");
    assert_eq!(scene.validate().unwrap_err().path, "fluid_blocks[0]");
}

/// The text of the base scene in RON.
fn base_ron() -> String {
    ron::to_string(&base_scene()).expect("serialises")
}

/// Any number in any field: validation and building never panic; a refusal names a field
/// path that starts with the field that was changed (or, for a number that makes the scene
/// too large, the part it inflated).
#[test]
fn any_number_in_any_field_is_accepted_or_named() {
    let fields = numeric_fields();
    rng::cases(0x5eed_0001, 256, |rng| {
        let (path, set) = fields[rng.range_usize(0..fields.len())];
        let value = rng.any_number();
        let mut scene = base_scene();
        set(&mut scene, value);
        // keep accepted scenes cheap to build: at most 10⁵ fluid particles and a coarse
        // boundary (building is what is checked here, not big scenes)
        let r = scene.settings.particle_radius;
        let small =
            scene.validate().is_err() || scene.fluid_blocks[0].count(r) <= 100_000 && r >= 0.005;
        if small && let Err(e) = check(&scene) {
            // the top-level part: `fluid_blocks[0].max` may be refused as `fluid_blocks`
            // (too many particles in all blocks together)
            let root = path.split(['.', '[']).next().unwrap_or(path);
            assert!(
                e.path.starts_with(root),
                "{value} in {path} gave an error about {}: {e}",
                e.path
            );
        }
    });
}

/// The RON text of a valid scene with a stretch replaced by arbitrary text: the parser
/// never panics, and what parses is validated without panicking.
#[test]
fn mangled_scene_text_never_panics() {
    let text = base_ron();
    rng::cases(0x5eed_0002, 256, |rng| {
        let start = rng.range_usize(0..text.len());
        let end = (start + rng.range_usize(0..12)).min(text.len());
        let junk = rng.string_from("-(),:[]0123456789azAZeE_.+ \"xyinfNaN", 16);
        if text.is_char_boundary(start) && text.is_char_boundary(end) {
            let mangled = format!("{}{}{}", &text[..start], junk, &text[end..]);
            if let Ok(scene) = ron::from_str::<Scene>(&mangled) {
                let _ = scene.validate();
            }
            let _ = serde_json::from_str::<Scene>(&mangled);
        }
    });
}

/// A coordinate for the mesh sampler: mostly moderate, sometimes huge, NaN or zero.
fn sampler_coordinate(rng: &mut Rng) -> f32 {
    match rng.weighted(&[(8, 0), (1, 1), (1, 2), (1, 3)]) {
        0 => rng.range_f32(-2.0..2.0),
        1 => rng.range_f32(-1.0e3..1.0e3),
        2 => f32::NAN,
        _ => 0.0,
    }
}

/// The mesh sampler on arbitrary triangles (degenerate, huge, tiny, non-finite) and
/// spacings: never panics; refuses non-finite input and absurd sizes with the right error;
/// otherwise returns finite points within the triangles' bounding box (grown by a
/// spacing), at most MAX_SAMPLES of them, covering every vertex of a non-degenerate
/// triangle within half a spacing.
#[test]
fn mesh_sampler_is_total() {
    rng::cases(0x5eed_0003, 256, |rng| {
        let tris: Vec<[Vec3; 3]> = (0..rng.range_usize(0..6))
            .map(|_| {
                [(); 3].map(|_| {
                    Vec3::new(
                        sampler_coordinate(rng),
                        sampler_coordinate(rng),
                        sampler_coordinate(rng),
                    )
                })
            })
            .collect();
        let spacing = match rng.weighted(&[(8, 0), (1, 1), (1, 2), (1, 3), (1, 4)]) {
            0 => rng.range_f32(0.01..0.5),
            1 => 0.0,
            2 => -0.1,
            3 => f32::NAN,
            _ => rng.range_f32(1.0e-6..1.0e-4),
        };
        match sampling::triangle_mesh(&tris, spacing) {
            Err(SamplingError::InvalidParameter { name, .. }) => {
                assert_eq!(name, "spacing");
                assert!(!(spacing.is_finite() && spacing > 0.0));
            }
            Err(SamplingError::NonFiniteTriangle { index }) => {
                assert!(!tris[index].iter().all(|v| v.is_finite()));
            }
            Err(SamplingError::TooManyPoints { estimated, limit }) => {
                assert!(estimated > limit);
            }
            Ok(points) => {
                assert!(tris.iter().all(|t| t.iter().all(|v| v.is_finite())));
                assert!(points.len() as u64 <= MAX_SAMPLES);
                let lo = tris.iter().flatten().fold(Vec3::INFINITY, |a, v| a.min(*v));
                let hi = tris
                    .iter()
                    .flatten()
                    .fold(Vec3::NEG_INFINITY, |a, v| a.max(*v));
                for p in &points {
                    assert!(p.is_finite());
                    assert!(p.cmpge(lo - spacing).all() && p.cmple(hi + spacing).all());
                }
                for t in &tris {
                    let area = (t[1] - t[0]).cross(t[2] - t[0]).length();
                    if area > 1.0e-6 * spacing * spacing {
                        for v in t {
                            let near = points.iter().any(|p| p.distance(*v) <= 0.5 * spacing);
                            assert!(near, "vertex {v} has no sample");
                        }
                    }
                }
            }
        }
    });
}
