//! The step-size guards: explicit viscosity has a stability bound ν dt / (2r)² ≲ 0.14
//! (measured, see `sph::world::VISCOUS_NUMBER`). Steps beyond it are split (fixed mode) or
//! shortened (CFL mode), and the frame statistics say so. Without the guard this resting block
//! (r = 4 mm, ν = 0.01 m²/s, 4 ms steps: ν dt / (2r)² = 0.63) blows up within 0.1 s.

use glam::Vec3;
use sph::boundary::{BoundaryMotion, BoundarySet, Pose};
use sph::emitter::lattice;
use sph::settings::{SimulationSettings, SolverSettings, TimeStepMode};
use sph::world::{FluidWorld, VISCOUS_NUMBER};

fn resting_block(time_step: TimeStepMode) -> FluidWorld {
    let r = 0.004;
    let d = 2.0 * r;
    let settings = SimulationSettings {
        particle_radius: r,
        kinematic_viscosity: 0.01,
        solver: SolverSettings::DFSPH_DEFAULT,
        time_step,
        ..Default::default()
    };
    let mut world = FluidWorld::new(settings).expect("valid settings");
    let walls = sph::sampling::box_container(
        Vec3::new(-0.06, 0.0, -0.06),
        Vec3::new(0.06, 0.12, 0.06),
        d,
        1,
    )
    .expect("tank");
    world.add_boundary(BoundarySet::new(
        "tank",
        BoundaryMotion::Static,
        walls,
        Pose::default(),
    ));
    let block = lattice(Vec3::new(-0.036, d, -0.036), [10, 6, 10], d);
    world.add_particles(block.into_iter().map(|p| (p, Vec3::ZERO)));
    world
}

/// Runs 1 s in 60 Hz frames; returns (viscosity-limited substeps, substeps, final max speed).
fn run(world: &mut FluidWorld) -> (u32, u32, f32) {
    let (mut limited, mut substeps) = (0, 0);
    for _ in 0..60 {
        let frame = world.advance(1.0 / 60.0);
        limited += frame.viscosity_limited;
        substeps += frame.substeps;
        assert_eq!(frame.non_finite, 0);
    }
    (limited, substeps, world.max_speed())
}

fn assert_at_rest(world: &FluidWorld, max_speed: f32) {
    // the block settles from its lattice start (≈ 0.4 m/s transient); at rest after 1 s
    assert!(max_speed < 0.05, "max speed {max_speed} m/s: not at rest");
    let inside = world
        .positions()
        .iter()
        .all(|p| p.abs().x < 0.06 && p.abs().z < 0.06 && p.y > 0.0 && p.y < 0.12);
    assert!(inside, "a particle left the tank");
    assert_eq!(world.len(), 600);
}

#[test]
fn the_viscous_bound_is_the_documented_number() {
    let world = resting_block(TimeStepMode::Fixed { dt: 0.004 });
    let limits = world.step_limits(0.4);
    let expected = VISCOUS_NUMBER * 0.008 * 0.008 / 0.01;
    assert!((limits.viscous - expected).abs() < 1e-9 * expected.max(1.0));
    assert_eq!(limits.min(), limits.viscous, "viscosity binds here");
    assert!(limits.acoustic.is_infinite(), "DFSPH has no speed of sound");
}

#[test]
fn fixed_steps_beyond_the_viscous_bound_are_split_and_reported() {
    let mut world = resting_block(TimeStepMode::Fixed { dt: 0.004 });
    let (limited, substeps, max_speed) = run(&mut world);
    assert_at_rest(&world, max_speed);
    // each 4 ms step becomes ceil(4 / 0.64) = 7 substeps
    assert_eq!(limited, 250, "every fixed step was split for viscosity");
    assert_eq!(substeps, 250 * 7);
}

#[test]
fn cfl_steps_respect_the_viscous_bound_and_report_it() {
    let mut world = resting_block(TimeStepMode::Cfl {
        cfl: 0.4,
        dt_min: 1.0e-5,
        dt_max: 0.004,
    });
    let (limited, substeps, max_speed) = run(&mut world);
    assert_at_rest(&world, max_speed);
    assert_eq!(limited, substeps, "viscosity bound every substep");
    assert!(
        substeps as f32 >= 1.0 / (VISCOUS_NUMBER * 0.008 * 0.008 / 0.01),
        "{substeps} substeps in 1 s"
    );
}

/// Fixed steps of 0.1 s on a block thrown across a tank with no explicit viscosity, so that
/// no viscous bound splits them: the guard alone keeps the parts short enough that DFSPH loses
/// no particle through the single-layer walls (`docs/deep_water.md`, section 3.5).
#[test]
fn fixed_steps_far_beyond_the_cfl_bound_keep_every_particle_without_viscosity() {
    let r = 0.01;
    let d = 2.0 * r;
    let size = Vec3::new(0.3, 0.3, 0.14);
    let settings = SimulationSettings {
        particle_radius: r,
        viscosity: sph::settings::ViscosityModel::None,
        solver: SolverSettings::dfsph(0.05),
        time_step: TimeStepMode::Fixed { dt: 0.1 },
        ..Default::default()
    };
    let mut world = sph_test_support::tank::tank_with_moving_block(
        settings,
        size,
        Vec3::splat(2.0 * d),
        [6, 6, 4],
        |_| Vec3::new(1.0, 0.0, 0.0),
    );
    let n = world.len();
    assert!(world.step_limits(1.0).viscous.is_infinite());
    let (mut splits, mut substeps, mut largest) = (0, 0, 0.0f32);
    for _ in 0..10 {
        let f = world.advance(0.1);
        splits += f.fixed_step_splits;
        substeps += f.substeps;
        largest = largest.max(f.dt_max);
        assert_eq!(f.non_finite, 0);
    }
    eprintln!("{splits} splits, {substeps} substeps, largest {largest:.2e} s");
    assert_eq!(splits, 10, "every fixed step was split");
    assert_eq!(world.len(), n, "no particle left the domain");
    let outside = world
        .positions()
        .iter()
        .filter(|p| p.cmplt(Vec3::ZERO).any() || p.cmpgt(size).any())
        .count();
    assert_eq!(outside, 0, "{outside} particles went through a wall");
}
