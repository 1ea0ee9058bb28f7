//! A program's own force runs in the step, is timed under its name, and obeys Newton: a
//! uniform acceleration `a` on a free block (no gravity, no walls) changes the mean velocity
//! by `a t`, because the pressure forces between particles cancel in the sum.

use sph::effects::custom::{CustomForce, ForceState};
use sph::prelude::*;

/// A uniform acceleration, counting its calls.
struct Push {
    a: Vec3,
    calls: usize,
}

impl CustomForce for Push {
    fn name(&self) -> &str {
        "push"
    }
    fn accelerate(&mut self, _state: &ForceState<'_>, acceleration: &mut [Vec3]) {
        self.calls += 1;
        for a in acceleration {
            *a += self.a;
        }
    }
}

/// A named force that does nothing.
struct Named(&'static str);

impl CustomForce for Named {
    fn name(&self) -> &str {
        self.0
    }
    fn accelerate(&mut self, _: &ForceState<'_>, _: &mut [Vec3]) {}
}

fn free_block() -> FluidWorld {
    let mut world = FluidWorld::new(SimulationSettings {
        particle_radius: 0.01,
        gravity: Vec3::ZERO,
        time_step: TimeStepMode::Fixed { dt: 1.0e-3 },
        ..Default::default()
    })
    .unwrap();
    world.fill_block(&FluidBlock {
        min: Vec3::ZERO,
        max: Vec3::new(0.1, 0.1, 0.1),
        velocity: Vec3::ZERO,
    });
    world
}

fn mean_velocity(world: &FluidWorld) -> Vec3 {
    world.velocities().iter().sum::<Vec3>() / world.len() as f32
}

#[test]
fn a_uniform_custom_force_changes_the_mean_velocity_by_a_t() {
    let mut world = free_block();
    assert!(world.len() > 100);
    let a = Vec3::new(2.0, 0.0, -1.0);
    world.add_custom_force(Push { a, calls: 0 }).unwrap();
    let steps = 50;
    let mut custom_ms = 0.0;
    for _ in 0..steps {
        let st = world.step(1.0e-3);
        custom_ms += st.times.custom_ms;
    }
    let t = steps as f32 * 1.0e-3;
    let v = mean_velocity(&world);
    assert!(
        (v - a * t).length() < 0.01 * (a * t).length(),
        "mean velocity {v}, expected {}",
        a * t
    );
    // timed under its name, and in the phase times
    let forces = world.custom_forces();
    assert_eq!(forces.len(), 1);
    assert_eq!(forces[0].0, "push");
    assert!(
        forces[0].1 > 0.0 && custom_ms > 0.0,
        "{forces:?} {custom_ms}"
    );

    // removed: it no longer runs, and the mean velocity stays
    assert!(world.remove_custom_force("push"));
    assert!(!world.remove_custom_force("push"));
    let before = mean_velocity(&world);
    for _ in 0..20 {
        let st = world.step(1.0e-3);
        assert_eq!(st.times.custom_ms, 0.0);
    }
    let after = mean_velocity(&world);
    assert!(
        (after - before).length() < 1e-3 * before.length(),
        "{before} → {after}"
    );
}

#[test]
fn names_must_be_given_and_unique() {
    let mut world = free_block();
    world.add_custom_force(Named("wind")).unwrap();
    let e = world.add_custom_force(Named("wind")).unwrap_err();
    assert_eq!(e.path, "custom_forces.wind", "{e}");
    let e = world.add_custom_force(Named(" ")).unwrap_err();
    assert_eq!(e.path, "custom_forces", "{e}");
    assert_eq!(world.custom_forces().len(), 1);
}
