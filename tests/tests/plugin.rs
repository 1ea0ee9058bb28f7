//! The Bevy plugin, headless: `MinimalPlugins`, manual time, one fixed step per update.

use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use bevy_sph::prelude::*;
use std::time::Duration;

const HZ: f64 = 60.0;

/// A headless app with the simulation plugin and a 60 Hz fixed step that runs once per update.
fn app(settings: SphSettings) -> App {
    let mut app = App::new();
    app.add_plugins((MinimalPlugins, TransformPlugin))
        .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f64(
            1.0 / HZ,
        )))
        .insert_resource(Time::<Fixed>::from_hz(HZ))
        .insert_resource(settings)
        .add_plugins(SphPlugins::default().build().disable::<SphRenderPlugin>());
    // the first update only starts the clocks
    app.update();
    app
}

fn settings(radius: f32) -> SphSettings {
    SphSettings {
        particle_radius: radius,
        max_particles: 20_000,
        ..default()
    }
}

fn fluid(app: &App) -> &FluidParticles {
    app.world().resource::<FluidParticles>()
}

#[test]
fn water_falls_and_comes_to_rest_in_a_collider_box() {
    let r = 0.02;
    let mut app = app(settings(r));
    app.world_mut().spawn((
        SphCollider::tank(Vec3::new(0.3, 0.4, 0.2), 0.04),
        Transform::from_xyz(0.0, 0.4, 0.0),
    ));
    app.world_mut()
        .resource_mut::<FluidParticles>()
        .world_mut()
        .fill_block(&bevy_sph::core::emitter::FluidBlock {
            min: Vec3::new(-0.2, 0.3, -0.12),
            max: Vec3::new(0.1, 0.7, 0.12),
            velocity: Vec3::ZERO,
        });
    let n = fluid(&app).len();
    assert_eq!(n, 7 * 10 * 6);
    let y0 = fluid(&app)
        .world()
        .positions()
        .iter()
        .map(|p| p.y)
        .sum::<f32>()
        / n as f32;
    // 200 fixed steps (3.3 s): the sloshing decays by about half every 25 steps; at 150 its
    // kinetic energy was still at the bound below (just under it, and 1.03 times it once the
    // neighbour build summed the walls' terms in another order); at 200 it is a quarter of it
    for _ in 0..200 {
        app.update();
    }
    let f = fluid(&app);
    assert_eq!(f.len(), n, "no particle lost");
    let y1 = f.world().positions().iter().map(|p| p.y).sum::<f32>() / n as f32;
    assert!(y1 < y0 - 0.05, "the water fell: centroid {y0} -> {y1}");
    // at rest in the tank (inner walls at y = 0 and x, z = ±0.3, ±0.2 around the entity)
    let inside = f
        .world()
        .positions()
        .iter()
        .all(|p| p.y > 0.0 && p.x.abs() < 0.3 && p.z.abs() < 0.2);
    assert!(inside, "every particle inside the tank");
    let ke_per_particle = f.last_frame().last.kinetic_energy / n as f64;
    let m = f.world().settings().particle_mass() as f64;
    // mean speed below 5 cm/s: 1/2 m v² with v = 0.05
    assert!(
        ke_per_particle < 0.5 * m * 0.05 * 0.05,
        "at rest: {ke_per_particle} J per particle"
    );
    // diagnostics were recorded
    let store = app.world().resource::<bevy::diagnostic::DiagnosticsStore>();
    let particles = store
        .get(&bevy_sph::diagnostics::PARTICLES)
        .and_then(|d| d.value());
    assert_eq!(particles, Some(n as f64));
}

#[test]
fn pause_stops_stepping_and_single_step_advances_one_fixed_step() {
    let mut app = app(settings(0.02));
    app.world_mut()
        .resource_mut::<FluidParticles>()
        .world_mut()
        .add_particle(Vec3::Y, Vec3::ZERO);
    app.update();
    let t1 = fluid(&app).world().time();
    assert!(t1 > 0.0);
    app.world_mut().resource_mut::<Time<Sph>>().pause();
    for _ in 0..5 {
        app.update();
    }
    let t2 = fluid(&app).world().time();
    assert_eq!(t2, t1, "paused: no time passes");
    app.world_mut().resource_mut::<Time<Sph>>().step_once();
    for _ in 0..5 {
        app.update();
    }
    let t3 = fluid(&app).world().time();
    assert!(
        (t3 - t2 - 1.0 / HZ).abs() < 1e-6,
        "one fixed step: {t2} -> {t3}"
    );
    let y = fluid(&app).world().positions()[0].y;
    app.world_mut().resource_mut::<Time<Sph>>().unpause();
    app.update();
    assert!(
        fluid(&app).world().positions()[0].y < y,
        "resumed: it falls again"
    );
}

#[test]
fn emitter_emits_at_its_rate_and_stops_at_the_budget() {
    let mut s = settings(0.01);
    s.max_particles = 400;
    let mut app = app(s);
    app.world_mut().spawn((
        FluidEmitter {
            rate: Some(600.0),
            speed: 1.0,
            radius: 0.05,
            enabled: true,
        },
        Transform::from_xyz(0.0, 1.0, 0.0).looking_to(Vec3::NEG_Y, Vec3::X),
    ));
    app.world_mut()
        .spawn((SphCollider::plane(Vec3::Y), Transform::default()));
    for _ in 0..5 {
        app.update();
    }
    // the stream leaves along the emitter's forward axis (down), below the nozzle
    let f = fluid(&app).world();
    assert!(!f.is_empty());
    assert!(
        f.velocities()
            .iter()
            .all(|v| v.y < -0.9 && v.x.abs() < 0.1 && v.z.abs() < 0.1)
    );
    assert!(
        f.positions()
            .iter()
            .all(|p| p.y < 1.0 && (p.x * p.x + p.z * p.z).sqrt() <= 0.05 + 1e-4)
    );
    for _ in 5..30 {
        app.update();
    }
    let after_half_second = fluid(&app).len() as f32;
    assert!(
        (after_half_second - 300.0).abs() < 40.0,
        "{after_half_second} particles after 0.5 s at 600/s"
    );
    let mut most = 0;
    for _ in 0..60 {
        app.update();
        most = most.max(fluid(&app).len());
    }
    assert_eq!(most, 400, "stops at the budget");
}

#[test]
fn a_moving_kinematic_cup_carries_its_water_without_leaks() {
    let r = 0.01;
    let mut app = app(settings(r));
    let cup = app
        .world_mut()
        .spawn((
            SphCollider::cup(0.08, 0.1, 0.02).kinematic(),
            Transform::from_xyz(0.0, 0.1, 0.0),
        ))
        .id();
    app.world_mut()
        .resource_mut::<FluidParticles>()
        .world_mut()
        .fill_block(&bevy_sph::core::emitter::FluidBlock {
            min: Vec3::new(-0.05, 0.12, -0.05),
            max: Vec3::new(0.05, 0.18, 0.05),
            velocity: Vec3::ZERO,
        });
    let n = fluid(&app).len();
    for _ in 0..60 {
        app.update();
    }
    // slide the cup sideways at 0.3 m/s for a second
    for _ in 0..60 {
        app.world_mut()
            .get_mut::<Transform>(cup)
            .unwrap()
            .translation
            .x += 0.3 / HZ as f32;
        app.update();
    }
    for _ in 0..30 {
        app.update();
    }
    let centre = app.world().get::<Transform>(cup).unwrap().translation;
    let f = fluid(&app);
    assert_eq!(f.len(), n);
    let outside = f
        .world()
        .positions()
        .iter()
        .filter(|p| {
            let d = **p - centre;
            d.y < -0.005 || (d.x * d.x + d.z * d.z).sqrt() > 0.08 + 0.005
        })
        .count();
    assert_eq!(outside, 0, "particles outside the cup that carried them");
    let mean_x = f.world().positions().iter().map(|p| p.x).sum::<f32>() / n as f32;
    assert!(
        (mean_x - centre.x).abs() < 0.03,
        "the water moved with the cup: {mean_x} vs {}",
        centre.x
    );
}

#[test]
fn invalid_settings_are_refused_and_the_old_ones_stay() {
    let mut app = app(settings(0.02));
    app.world_mut().resource_mut::<SphSettings>().rest_density = -5.0;
    app.update();
    let f = fluid(&app);
    assert_eq!(f.world().settings().rest_density, 1000.0);
    let e = f.settings_error().expect("an error is reported");
    assert_eq!(e.path, "rest_density", "{e}");
    app.world_mut().resource_mut::<SphSettings>().rest_density = 998.0;
    app.update();
    assert!(fluid(&app).settings_error().is_none());
    assert_eq!(fluid(&app).world().settings().rest_density, 998.0);
}

#[test]
fn the_separation_guard_is_set_through_the_settings_and_bad_values_are_refused() {
    let mut app = app(settings(0.02));
    assert_eq!(fluid(&app).world().guards.max_separation_speed, 10.0);
    app.world_mut()
        .resource_mut::<SphSettings>()
        .max_separation_speed = 2.5;
    app.update();
    assert_eq!(fluid(&app).world().guards.max_separation_speed, 2.5);
    // refused together: neither the bad guard nor a good change made with it applies
    for bad in [-1.0, 0.0, f32::NAN] {
        let mut s = app.world_mut().resource_mut::<SphSettings>();
        s.max_separation_speed = bad;
        s.rest_density = 990.0;
        app.update();
        let f = fluid(&app);
        let e = f.settings_error().expect("an error is reported");
        assert_eq!(e.path, "max_separation_speed", "{bad}: {e}");
        assert_eq!(f.world().guards.max_separation_speed, 2.5);
        assert_eq!(f.world().settings().rest_density, 1000.0);
    }
    app.world_mut()
        .resource_mut::<SphSettings>()
        .max_separation_speed = f32::INFINITY;
    app.update();
    assert!(fluid(&app).settings_error().is_none());
    assert!(!fluid(&app).world().guards.limits_separation(), "inf: off");
    assert_eq!(fluid(&app).world().settings().rest_density, 990.0);
}
