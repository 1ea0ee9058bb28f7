//! glTF colliders, headless: a cup built from the mesh of a real `.glb` (assets/models/cup.glb,
//! written by `cargo run -p assetgen`) loaded by the `AssetServer` holds water; a missing file
//! gives a clear error and the app goes on.

mod common;

use bevy::gltf::GltfAssetLabel;
use bevy::prelude::*;
use bevy::world_serialization::{WorldAsset, WorldAssetRoot};
use bevy_sph::prelude::*;
use std::time::Duration;

#[derive(Resource, Default)]
struct Seen {
    ready: Vec<SphCollidersReady>,
    failed: Vec<SphColliderHierarchyFailed>,
}

fn collect(
    mut seen: ResMut<Seen>,
    mut ready: MessageReader<SphCollidersReady>,
    mut failed: MessageReader<SphColliderHierarchyFailed>,
) {
    seen.ready.extend(ready.read().cloned());
    seen.failed.extend(failed.read().cloned());
}

fn app(radius: f32, solver: SolverKind) -> App {
    let mut app = common::headless_asset_app(concat!(env!("CARGO_MANIFEST_DIR"), "/../assets"));
    app.insert_resource(SphSettings {
        particle_radius: radius,
        solver: solver.default_settings(),
        ..default()
    })
    .add_plugins(SphPlugin::default())
    .init_resource::<Seen>()
    .add_systems(Update, collect);
    // the glTF loader is registered in `Plugin::finish`
    app.finish();
    app.cleanup();
    app
}

fn spawn_scene(app: &mut App, path: &str) -> Entity {
    let handle: Handle<WorldAsset> = app
        .world()
        .resource::<AssetServer>()
        .load(GltfAssetLabel::Scene(0).from_asset(path.to_string()));
    app.world_mut()
        .spawn((
            WorldAssetRoot(handle),
            SphColliderHierarchy::named(["cup_body"]),
        ))
        .id()
}

/// Updates until `done` holds (loading runs on the IO task pool), at most ~5 s.
fn wait(app: &mut App, done: impl Fn(&App) -> bool) {
    for _ in 0..2500 {
        app.update();
        if done(app) {
            return;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    panic!("timed out");
}

#[test]
fn a_cup_collider_from_a_real_glb_holds_water_dfsph() {
    cup_from_glb_holds_water(SolverKind::Dfsph);
}

#[test]
fn a_cup_collider_from_a_real_glb_holds_water_wcsph() {
    cup_from_glb_holds_water(SolverKind::Wcsph);
}

fn cup_from_glb_holds_water(solver: SolverKind) {
    let r = 0.004;
    let mut app = app(r, solver);
    let root = spawn_scene(&mut app, "models/cup.glb");
    wait(&mut app, |a| !a.world().resource::<Seen>().ready.is_empty());
    let seen = app.world().resource::<Seen>();
    assert_eq!(seen.ready[0].root, root);
    assert_eq!(seen.ready[0].colliders, 1, "only the node named cup_body");
    assert!(
        app.world().get::<SphColliderHierarchy>(root).is_none(),
        "removes itself"
    );
    // the next fixed steps sample the mesh into boundary particles
    wait(&mut app, |a| {
        a.world()
            .resource::<FluidParticles>()
            .world()
            .boundaries
            .particle_count()
            > 0
    });
    let boundary = app
        .world()
        .resource::<FluidParticles>()
        .world()
        .boundaries
        .particle_count();
    assert!(boundary > 1000, "{boundary} boundary particles");
    app.world_mut()
        .resource_mut::<FluidParticles>()
        .world_mut()
        .fill_block(&bevy_sph::core::emitter::FluidBlock {
            min: Vec3::new(-0.04, 0.02, -0.04),
            max: Vec3::new(0.04, 0.08, 0.04),
            velocity: Vec3::ZERO,
        });
    let n = app.world().resource::<FluidParticles>().len();
    assert!(n > 500);
    for _ in 0..90 {
        app.update();
    }
    let fluid = app.world().resource::<FluidParticles>();
    assert_eq!(fluid.len(), n);
    // the cup's inner floor is at y = 0, its inner radius 6 cm
    let outside = fluid
        .world()
        .positions()
        .iter()
        .filter(|p| p.y < -0.002 || (p.x * p.x + p.z * p.z).sqrt() > 0.06 + 0.002)
        .count();
    assert_eq!(outside, 0, "water outside the glTF cup");
    assert!(
        fluid.last_frame().last.max_speed < 0.3,
        "settled in the cup"
    );
}

#[test]
fn a_missing_glb_gives_an_error_and_the_app_goes_on() {
    let mut app = app(0.01, SolverKind::Dfsph);
    let root = spawn_scene(&mut app, "models/no_such_cup.glb");
    wait(&mut app, |a| {
        !a.world().resource::<Seen>().failed.is_empty()
    });
    let seen = app.world().resource::<Seen>();
    assert_eq!(seen.failed[0].root, root);
    assert!(
        seen.failed[0].error.contains("no_such_cup"),
        "{}",
        seen.failed[0].error
    );
    assert!(app.world().get::<SphColliderHierarchy>(root).is_none());
    // the simulation still runs
    app.world_mut()
        .resource_mut::<FluidParticles>()
        .world_mut()
        .add_particle(Vec3::Y, Vec3::ZERO);
    let t = app.world().resource::<FluidParticles>().world().time();
    for _ in 0..5 {
        app.update();
    }
    assert!(app.world().resource::<FluidParticles>().world().time() > t);
}
