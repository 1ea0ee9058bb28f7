//! Boundary culling changes no result: a dam break whose wave reaches new parts of the tank and
//! a kinematic gate that comes near the water while it runs, and a kinematic paddle that turns
//! far away, give the same particles, bit for bit, with culling on and off.

use integration_tests::{dfsph, tank_with_block};
use sph::prelude::*;
use sph::sampling;

/// The dam break: a block in the corner of a 2.4 m long tank, a gate that moves towards it
/// and turns, and a paddle turning outside the tank.
fn scene() -> FluidWorld {
    let settings = SimulationSettings {
        particle_radius: 0.02,
        solver: dfsph(0.05, 0.1),
        kinematic_viscosity: 1.0e-3,
        ..Default::default()
    };
    let d = settings.spacing();
    let mut world = tank_with_block(settings, Vec3::new(2.4, 0.8, 0.5), [12, 12, 10]);
    let gate = sampling::box_surface(Vec3::new(-0.04, 0.0, -0.2), Vec3::new(0.04, 0.3, 0.2), d)
        .expect("gate");
    let gate = world.add_boundary(BoundarySet::new(
        "gate",
        BoundaryMotion::Kinematic,
        gate,
        Pose {
            translation: Vec3::new(1.9, 0.02, 0.25),
            ..Default::default()
        },
    ));
    let set = world.boundaries.get_mut(gate).expect("gate");
    set.linear_velocity = Vec3::new(-0.5, 0.0, 0.0);
    set.angular_velocity = Vec3::new(0.0, 0.5, 0.0);
    let paddle = sampling::box_surface(Vec3::splat(-0.1), Vec3::splat(0.1), d).expect("paddle");
    let paddle = world.add_boundary(BoundarySet::new(
        "paddle",
        BoundaryMotion::Kinematic,
        paddle,
        Pose {
            translation: Vec3::new(4.0, 0.3, 0.25),
            ..Default::default()
        },
    ));
    world
        .boundaries
        .get_mut(paddle)
        .expect("paddle")
        .angular_velocity = Vec3::new(1.0, 2.0, 0.0);
    world
}

#[test]
fn culling_changes_no_result_and_leaves_out_what_is_far() {
    let mut culled = scene();
    let mut full = scene();
    full.boundaries.set_culling(false);
    let total = culled.boundaries.particle_count();
    let tank = culled
        .boundaries
        .iter()
        .find(|(_, s)| s.name == "tank")
        .map(|(_, s)| s.len())
        .unwrap();
    let gate = culled
        .boundaries
        .iter()
        .find(|(_, s)| s.name == "gate")
        .map(|(_, s)| s.len())
        .unwrap();
    let (mut placed_min, mut placed_max) = (usize::MAX, 0);
    let (mut active_min, mut active_max) = (usize::MAX, 0);
    let (mut gate_from, mut gate_touched) = (None, None);
    for step in 0..300 {
        let a = culled.step(0.002);
        let b = full.step(0.002);
        assert_eq!(
            culled.positions(),
            full.positions(),
            "positions differ after step {step}"
        );
        assert_eq!(culled.velocities(), full.velocities(), "step {step}");
        assert_eq!(a.pressure_iterations, b.pressure_iterations, "step {step}");
        assert_eq!(a.density_error_max, b.density_error_max, "step {step}");
        assert_eq!(a.boundary_active, b.boundary_active, "step {step}");
        assert_eq!(a.boundary_particles, total);
        assert_eq!(
            full.boundaries.position.len(),
            total,
            "off: everything placed"
        );
        let placed = culled.boundaries.position.len();
        if placed > tank && gate_from.is_none() {
            gate_from = Some(step);
        }
        // the gate's particles sit after the tank's in the merged arrays
        let h2 = culled.settings().support_radius().powi(2);
        if gate_from.is_some()
            && gate_touched.is_none()
            && culled.boundaries.position[tank..].iter().any(|b| {
                culled
                    .positions()
                    .iter()
                    .any(|x| (*x - *b).length_squared() < h2)
            })
        {
            gate_touched = Some(step);
        }
        placed_min = placed_min.min(placed);
        placed_max = placed_max.max(placed);
        active_min = active_min.min(a.boundary_active);
        active_max = active_max.max(a.boundary_active);
        // after the first step only the gate is placed again: the tank is not re-sorted
        if step > 0 {
            assert!(
                a.boundary_placed <= gate,
                "step {step}: {} placed",
                a.boundary_placed
            );
            assert_eq!(b.boundary_placed, total, "off: everything re-sorted");
        }
    }
    eprintln!(
        "placed {placed_min}..{placed_max} of {total} (tank {tank}, gate {gate}), read \
         {active_min}..{active_max}, gate placed from step {gate_from:?}, reached at {gate_touched:?}"
    );
    assert_eq!(
        placed_min, tank,
        "the gate starts out of reach, the paddle always is"
    );
    assert_eq!(placed_max, tank + gate, "the gate comes near the water");
    assert!(
        gate_from < gate_touched,
        "the water reaches the gate after it is placed"
    );
    assert!(
        active_max > active_min + active_min / 4,
        "the wave reaches new parts of the boundary: {active_min} → {active_max} read"
    );
    assert!(
        active_max < total,
        "never all of them: {active_max} of {total}"
    );
    let err = culled.last_stats().density_error_avg;
    assert!(err < 0.01, "a sane run: mean compression {err}");
}
