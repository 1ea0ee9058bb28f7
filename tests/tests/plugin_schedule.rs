//! The plugin's schedule, sets and clock, headless: a collider moved in the plugin's schedule
//! before `SphSystems` is where that step puts it (no lag) and carries its water; the group
//! runs every member in the schedule it is given; `Time<Sph>` pauses, single-steps and slows
//! the fluid; a collider never points into a world that replaced its own.

use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use bevy_sph::SphColliderBody;
use bevy_sph::core::emitter::FluidBlock;
use bevy_sph::prelude::*;
use std::time::Duration;

const HZ: f64 = 60.0;

/// A headless app with the group (no rendering) in `plugins`' schedule and one 60 Hz fixed
/// step per update.
fn app(settings: SphSettings, plugins: SphPlugins) -> App {
    let mut app = App::new();
    app.add_plugins((MinimalPlugins, TransformPlugin))
        .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f64(
            1.0 / HZ,
        )))
        .insert_resource(Time::<Fixed>::from_hz(HZ))
        .insert_resource(settings)
        .add_plugins(plugins.build().disable::<SphRenderPlugin>());
    // the first update only starts the clocks
    app.update();
    app
}

fn fluid(app: &App) -> &FluidParticles {
    app.world().resource::<FluidParticles>()
}

/// Marks the cup the test moves.
#[derive(Component)]
struct MovingCup;

/// Cup position along x at simulated time `t` (s): at rest until 0.2 s, a smooth start
/// (cosine ramp of the speed over 0.3 s) to 0.2 m/s, constant to 1.2 s, a smooth stop over
/// 0.3 s, at rest after.
fn cup_x(t: f64) -> f64 {
    const V: f64 = 0.2;
    const RAMP: f64 = 0.3;
    // distance covered by a cosine speed ramp from 0 to V over RAMP, after s seconds of it
    let ramp = |s: f64| {
        V * (s - RAMP / std::f64::consts::PI * (std::f64::consts::PI * s / RAMP).sin()) / 2.0
    };
    let (t0, t1, t2) = (0.2, 0.5, 1.2);
    if t < t0 {
        0.0
    } else if t < t1 {
        ramp(t - t0)
    } else if t < t2 {
        ramp(RAMP) + V * (t - t1)
    } else if t < t2 + RAMP {
        // the stop mirrors the start
        let total = 2.0 * ramp(RAMP) + V * (t2 - t1);
        total - ramp(t2 + RAMP - t)
    } else {
        2.0 * ramp(RAMP) + V * (t2 - t1)
    }
}

/// Moves the cup in the fixed schedule, before the fluid's sets, to where it is at the end of
/// this step.
fn move_cup(time: Res<Time>, mut cups: Query<&mut Transform, With<MovingCup>>) {
    for mut t in &mut cups {
        t.translation.x = cup_x(time.elapsed_secs_f64()) as f32;
    }
}

fn mean_x_and_vx(app: &App) -> (f32, f32) {
    let w = fluid(app).world();
    let n = w.len() as f32;
    let x = w.positions().iter().map(|p| p.x).sum::<f32>() / n;
    let vx = w.velocities().iter().map(|v| v.x).sum::<f32>() / n;
    (x, vx)
}

#[test]
fn a_kinematic_cup_moved_in_fixed_update_carries_its_water_with_no_lag() {
    let r = 0.004;
    let mut app = app(
        SphSettings {
            particle_radius: r,
            kinematic_viscosity: 1.0e-3,
            max_particles: 20_000,
            ..default()
        },
        SphPlugins::default(),
    );
    app.add_systems(FixedUpdate, move_cup.before(SphSystems::First));
    let (inner_radius, inner_height) = (0.06, 0.1);
    let cup = app
        .world_mut()
        .spawn((
            MovingCup,
            SphCollider::cup(inner_radius, inner_height, 0.01).kinematic(),
            Transform::default(),
        ))
        .id();
    // water in the lower half of the cup, clear of the walls
    let gap = bevy_sph::core::sampling::WALL_REST_GAP * 2.0 * r;
    let half = (inner_radius - gap) / std::f32::consts::SQRT_2;
    let n = fluid_block(&mut app, half, gap, 0.05);
    assert!(n > 400, "{n} particles");
    let (x0, _) = mean_x_and_vx(&app);
    let mut worst_lag = 0.0f32;
    let mut carried = Vec::new();
    let mut checked = 0;
    for step in 0..120 {
        app.update();
        let t = app.world().resource::<Time<Sph>>().elapsed_secs_f64();
        let entity_x = app.world().get::<Transform>(cup).unwrap().translation.x;
        // the core's boundary set is where the entity is after this very step
        // (the body is added at the first step and sampled at the second, at rest)
        let w = fluid(&app).world();
        if let Some((_, set)) = w.boundaries.iter().next() {
            worst_lag = worst_lag.max((set.pose.translation.x - entity_x).abs());
            checked += 1;
        }
        assert!((entity_x as f64 - cup_x(t)).abs() < 1e-6, "step {step}");
        // mean water velocity during the constant-speed part, after the start has settled
        if (0.8..1.2).contains(&t) {
            carried.push(mean_x_and_vx(&app).1);
        }
    }
    assert!(
        checked >= 115,
        "the cup's set was there for {checked} of 120 steps"
    );
    assert!(
        worst_lag < 1e-5,
        "the boundary lags its entity by {worst_lag} m (one step at 0.2 m/s is 3.3 mm)"
    );
    let mean_vx = carried.iter().sum::<f32>() / carried.len() as f32;
    assert!(
        (mean_vx - 0.2).abs() < 0.02,
        "the water moves with the cup: {mean_vx} m/s against 0.2"
    );
    // at rest again: the water sits where the cup took it, none lost
    let travelled = cup_x(10.0) as f32;
    let (x1, _) = mean_x_and_vx(&app);
    assert_eq!(fluid(&app).len(), n, "no particle lost");
    assert!(
        ((x1 - x0) - travelled).abs() < 0.5 * r,
        "water moved {} m, the cup {travelled} m",
        x1 - x0
    );
}

/// Fills a square block of water of half width `half` from `bottom` to `bottom + height` in
/// the fluid (around the y axis); returns the particles added.
fn fluid_block(app: &mut App, half: f32, bottom: f32, height: f32) -> usize {
    app.world_mut()
        .resource_mut::<FluidParticles>()
        .world_mut()
        .fill_block(&FluidBlock {
            min: Vec3::new(-half, bottom, -half),
            max: Vec3::new(half, bottom + height, half),
            velocity: Vec3::ZERO,
        })
}

#[test]
fn the_group_runs_every_member_in_the_schedule_it_is_given() {
    let mut app = app(
        SphSettings {
            particle_radius: 0.02,
            ..default()
        },
        SphPlugins::new(Update),
    );
    // a fixed step of a whole second never comes in these updates
    app.insert_resource(Time::<Fixed>::from_hz(1.0));
    app.world_mut()
        .resource_mut::<FluidParticles>()
        .world_mut()
        .add_particle(Vec3::Y, Vec3::ZERO);
    for _ in 0..5 {
        app.update();
    }
    let steps = app.world().resource::<Time<Sph>>().steps_taken();
    assert_eq!(steps, 5, "one step per update, in Update");
    let t = fluid(&app).world().time();
    assert!(
        (t - 5.0 / HZ).abs() < 1e-6,
        "stepped by Update's delta: {t}"
    );
    let store = app.world().resource::<bevy::diagnostic::DiagnosticsStore>();
    let recorded = store
        .get(&bevy_sph::diagnostics::PARTICLES)
        .map(|d| d.history_len());
    assert_eq!(
        recorded,
        Some(5),
        "the diagnostics ran in the same schedule"
    );
}

#[test]
fn the_clock_pauses_single_steps_and_slows_the_fluid() {
    let mut app = app(
        SphSettings {
            particle_radius: 0.02,
            ..default()
        },
        SphPlugins::default(),
    );
    app.world_mut()
        .resource_mut::<FluidParticles>()
        .world_mut()
        .add_particle(Vec3::Y, Vec3::ZERO);
    app.update();
    let clock = || Time::<Sph>::default();
    assert!(!clock().is_paused());
    let t1 = fluid(&app).world().time();
    app.world_mut().resource_mut::<Time<Sph>>().pause();
    for _ in 0..4 {
        app.update();
    }
    assert_eq!(fluid(&app).world().time(), t1, "paused");
    let steps = app.world().resource::<Time<Sph>>().steps_taken();
    app.world_mut().resource_mut::<Time<Sph>>().step_once();
    for _ in 0..4 {
        app.update();
    }
    let sph_time = app.world().resource::<Time<Sph>>();
    assert_eq!(sph_time.steps_taken(), steps + 1, "exactly one step");
    assert_eq!(sph_time.pending_steps(), 0);
    let t2 = fluid(&app).world().time();
    assert!((t2 - t1 - 1.0 / HZ).abs() < 1e-9, "{t1} -> {t2}");
    // half speed: each fixed step advances the fluid by half of it
    let mut sph_time = app.world_mut().resource_mut::<Time<Sph>>();
    sph_time.unpause();
    sph_time.set_relative_speed(0.5);
    sph_time.set_relative_speed(f64::NAN); // refused: stays at 0.5
    assert_eq!(sph_time.relative_speed(), 0.5);
    for _ in 0..4 {
        app.update();
    }
    let t3 = fluid(&app).world().time();
    assert!((t3 - t2 - 2.0 / HZ).abs() < 1e-6, "{t2} -> {t3}");
    let elapsed = app.world().resource::<Time<Sph>>().elapsed_secs_f64();
    assert!(
        (elapsed - t3).abs() < 1e-6,
        "Time<Sph> is the simulated time"
    );
}

#[test]
fn a_collider_never_points_into_a_world_that_replaced_its_own() {
    let mut app = app(
        SphSettings {
            particle_radius: 0.02,
            ..default()
        },
        SphPlugins::default(),
    );
    let tank = app
        .world_mut()
        .spawn((
            SphCollider::tank(Vec3::splat(0.3), 0.04),
            Transform::default(),
        ))
        .id();
    app.update();
    app.update();
    let tank_particles = app.world().get::<SphColliderBody>(tank).unwrap().particles;
    assert!(tank_particles > 0);
    // a new world whose first slot holds a set of its own, as a replaced scene would
    let settings = *fluid(&app).world().settings();
    let mut replacement = FluidParticles::new(settings).expect("valid settings");
    let ball = bevy_sph::core::sampling::sphere_surface(Vec3::new(2.0, 0.0, 0.0), 0.1, 0.04)
        .expect("a sphere");
    let ball_len = ball.len();
    let ball_id = replacement
        .world_mut()
        .add_boundary(bevy_sph::core::boundary::BoundarySet::new(
            "ball",
            bevy_sph::core::boundary::BoundaryMotion::Static,
            ball,
            bevy_sph::core::boundary::Pose::default(),
        ));
    let old_id = app.world().get::<SphColliderBody>(tank).unwrap().boundary;
    assert_eq!(
        old_id.map(|id| id.slot()),
        Some(ball_id.slot()),
        "the same slot"
    );
    app.insert_resource(replacement);
    app.update();
    // the tank was sampled into the new world beside the ball
    let w = fluid(&app).world();
    assert_eq!(w.boundaries.iter().count(), 2);
    assert_eq!(w.boundaries.particle_count(), ball_len + tank_particles);
    let new_id = app.world().get::<SphColliderBody>(tank).unwrap().boundary;
    assert!(new_id.is_some_and(|id| w.boundaries.contains(id)) && new_id != old_id);
    // despawning the tank removes its own set, not the ball in the old slot
    app.world_mut().entity_mut(tank).despawn();
    app.update();
    let w = fluid(&app).world();
    assert_eq!(w.boundaries.iter().count(), 1);
    assert_eq!(
        w.boundaries.get(ball_id).map(|s| s.name.as_str()),
        Some("ball")
    );
}
