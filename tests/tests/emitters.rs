//! Emitters respect the budget; kill volumes and the domain recycle particles.

use sph::prelude::*;

fn stream_world(max_particles: usize) -> FluidWorld {
    let settings = SimulationSettings {
        particle_radius: 0.01,
        max_particles,
        domain: Aabb::new(Vec3::new(-1.0, -0.5, -1.0), Vec3::new(1.0, 2.0, 1.0)),
        ..Default::default()
    };
    let mut world = FluidWorld::new(settings).unwrap();
    world.add_emitter(NozzleEmitter {
        position: Vec3::new(0.0, 1.0, 0.0),
        direction: Vec3::NEG_Y,
        radius: 0.03,
        speed: 2.0,
        rate: None,
        enabled: true,
    });
    world
}

#[test]
fn emitter_emits_at_its_rate_and_stops_at_the_budget() {
    let mut world = stream_world(1000);
    // a floor and walls catch the water, so that nothing leaves the domain
    world.add_collider(Collider::tank(
        Vec3::new(-0.5, 0.0, -0.5),
        Vec3::new(0.5, 2.0, 0.5),
        0.1,
    ));
    let rate = world.emitters[0].emitter.full_rate(0.02);
    for _ in 0..6 {
        world.advance(1.0 / 60.0);
    }
    let after = world.len() as f32;
    let expected = rate * 0.1;
    assert!(
        (after - expected).abs() < 0.1 * expected + 20.0,
        "{after} particles after 0.1 s, expected {expected}"
    );
    let mut max_seen = 0;
    for _ in 0..120 {
        world.advance(1.0 / 60.0);
        max_seen = max_seen.max(world.len());
    }
    assert_eq!(max_seen, 1000, "the budget is reached and never exceeded");
    assert!(world.emitters[0].budget_limited);
}

#[test]
fn kill_volume_and_domain_recycle_particles_for_the_emitter() {
    let mut world = stream_world(600);
    // the stream falls through a kill volume below the nozzle
    world.kill_volumes.push(KillVolume {
        region: Aabb::new(Vec3::new(-0.2, 0.0, -0.2), Vec3::new(0.2, 0.2, 0.2)),
    });
    let mut removed = 0;
    for _ in 0..180 {
        let f = world.advance(1.0 / 60.0);
        removed += f.removed;
        assert!(world.len() <= 600);
        assert!(
            world
                .positions()
                .iter()
                .all(|p| p.y > 0.0 - 1e-3 || p.y < -0.5)
        );
    }
    assert!(removed > 600, "particles were recycled: {removed} removed");
    assert_eq!(world.emitters[0].emitted as usize, world.len() + removed);
}
