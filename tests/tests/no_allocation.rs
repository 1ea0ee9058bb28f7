//! Once warmed up, a step allocates nothing: every buffer is reused.
//!
//! The steps run inside the rayon pool, as a host that steps from a worker does. Called from
//! outside the pool, rayon's job injector allocates one 1.5 KB block per 63 jobs it is sent
//! (about one every four steps here); that allocation is rayon's, not the engine's.

use integration_tests::{dfsph, tank_with_block};
use sph::effects::{EffectKind, EffectSpec};
use sph::prelude::*;
use sph_test_support::counting_alloc::CountingAllocator;

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator::new();

fn allocations_per_step(solver: SolverSettings, effects: Vec<EffectSpec>) -> usize {
    allocations_per_step_in(solver, effects, false)
}

/// With `kinematic`, a boundary sphere turns through the water and a boundary box turns far
/// from it (left out by culling).
fn allocations_per_step_in(
    solver: SolverSettings,
    effects: Vec<EffectSpec>,
    kinematic: bool,
) -> usize {
    let settings = SimulationSettings {
        particle_radius: 0.02,
        solver,
        ..Default::default()
    };
    let mut world = tank_with_block(settings, Vec3::new(1.2, 0.8, 0.5), [12, 10, 8]);
    world.add_collider(Collider::sphere(Vec3::new(0.8, 0.1, 0.25), 0.1));
    world.set_effects(effects).unwrap();
    if kinematic {
        let d = settings.spacing();
        let sphere = sph::sampling::sphere_surface(Vec3::new(0.15, 0.0, 0.0), 0.06, d).unwrap();
        let id = world.add_boundary(BoundarySet::new(
            "stirrer",
            BoundaryMotion::Kinematic,
            sphere,
            Pose {
                translation: Vec3::new(0.3, 0.15, 0.25),
                ..Default::default()
            },
        ));
        world.boundaries.get_mut(id).unwrap().angular_velocity = Vec3::new(0.0, 3.0, 0.0);
        let far = sph::sampling::box_surface(Vec3::splat(-0.1), Vec3::splat(0.1), d).unwrap();
        let id = world.add_boundary(BoundarySet::new(
            "far",
            BoundaryMotion::Kinematic,
            far,
            Pose {
                translation: Vec3::new(5.0, 0.0, 0.0),
                ..Default::default()
            },
        ));
        world.boundaries.get_mut(id).unwrap().angular_velocity = Vec3::new(1.0, 0.0, 0.0);
    }
    // warm: 2.4 s, the block spread and the lists at their largest. After 1.2 s the viscous
    // runs' water still spreads over the floor and a chunk's wall lists can grow past their
    // room (four allocations in the counted steps with the implicit viscosity after the solves'
    // sums were reordered, each a chunk's list growing, none after 2.4 s)
    for _ in 0..1200 {
        world.step(0.002);
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    pool.install(|| {
        for _ in 0..20 {
            world.step(0.002);
        }
        let ((), counted) = GLOBAL.count(|| {
            for _ in 0..50 {
                world.step(0.002);
            }
        });
        counted.count
    })
}

#[test]
fn steps_allocate_nothing_once_warm() {
    // one test function: the counter is global, tests in parallel would disturb it
    for solver in [
        dfsph(0.05, 0.1),
        SolverSettings::WCSPH_DEFAULT,
        SolverSettings::MULLER_DEFAULT,
    ] {
        let n = allocations_per_step(solver, vec![]);
        assert_eq!(n, 0, "{}: {n} allocations in 50 warm steps", solver.name());
    }
    // kinematic boundaries: one placed and re-sorted every step, one left out
    let n = allocations_per_step_in(dfsph(0.05, 0.1), vec![], true);
    assert_eq!(
        n, 0,
        "kinematic boundaries: {n} allocations in 50 warm steps"
    );
    // every effect, with each of the two bulk viscosities (effect buffers are reused too)
    let others = [
        EffectKind::Xsph,
        EffectKind::SurfaceTension,
        EffectKind::VorticityConfinement,
        EffectKind::BoundaryFriction,
    ]
    .map(EffectSpec::typical);
    for viscosity in [
        EffectSpec::ImplicitViscosity {
            kinematic_viscosity: 0.05,
            boundary_viscosity: 0.01,
            tolerance: 1.0e-3,
            max_iterations: 100,
        },
        EffectSpec::typical(EffectKind::Viscosity),
    ] {
        let mut effects = vec![viscosity];
        effects.extend(others);
        let n = allocations_per_step(dfsph(0.05, 0.1), effects);
        assert_eq!(
            n, 0,
            "{viscosity:?} and all effects: {n} allocations in 50 warm steps"
        );
    }
}
