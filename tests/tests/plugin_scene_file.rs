//! Scene files through the asset server, headless: a good file replaces the fluid (particles,
//! settings, boundaries, colliders, effects); a malformed or absurd one is refused with an
//! error naming the file and the field, and the running scene stays exactly as it was; a
//! hot-reloaded broken edit keeps the last good scene; a missing glTF beside it is reported
//! and the scene runs on.

mod common;

use bevy::gltf::GltfAssetLabel;
use bevy::prelude::*;
use bevy::world_serialization::{WorldAsset, WorldAssetRoot};
use bevy_sph::core::effects::EffectKind;
use bevy_sph::core::emitter::FluidBlock;
use bevy_sph::core::settings::SimulationSettings;
use bevy_sph::prelude::*;
use std::path::PathBuf;
use std::time::Duration;

/// A tank of boundary particles with a block of water, an analytic ball above it, and two
/// effects. `{block_top}` is the block's upper y.
const GOOD: &str = r#"(
    name: "tank",
    settings: (
        particle_radius: 0.02,
        viscosity: None,
        max_particles: 5000,
    ),
    boundaries: [
        (name: "tank", pose: (translation: (0.3, 0.25, 0.2)), shape: Tank(half_extents: (0.3, 0.25, 0.2))),
    ],
    colliders: [
        (shape: Sphere(radius: 0.05), position: (0.5, 0.4, 0.3)),
    ],
    fluid_blocks: [
        (min: (0.04, 0.04, 0.04), max: (0.28, {block_top}, 0.28)),
    ],
    effects: [
        SurfaceTension(surface_tension: 0.0728, adhesion: 0.5),
        Xsph(factor: 0.05),
    ],
    guards: (max_separation_speed: 3.0),
)"#;

fn good(block_top: f32) -> String {
    GOOD.replace("{block_top}", &block_top.to_string())
}

fn block_count(block_top: f32) -> usize {
    FluidBlock {
        min: Vec3::splat(0.04),
        max: Vec3::new(0.28, block_top, 0.28),
        velocity: Vec3::ZERO,
    }
    .count(0.02) as usize
}

#[derive(Resource, Default)]
struct Seen {
    loaded: Vec<SphSceneLoaded>,
    failed: Vec<SphSceneFailed>,
    hierarchy_failed: Vec<SphColliderHierarchyFailed>,
}

fn collect(
    mut seen: ResMut<Seen>,
    mut loaded: MessageReader<SphSceneLoaded>,
    mut failed: MessageReader<SphSceneFailed>,
    mut hierarchy: MessageReader<SphColliderHierarchyFailed>,
) {
    seen.loaded.extend(loaded.read().cloned());
    seen.failed.extend(failed.read().cloned());
    seen.hierarchy_failed.extend(hierarchy.read().cloned());
}

/// An asset folder of this test's own, with these files.
fn asset_dir(test: &str, files: &[(&str, String)]) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("bevy_sph_{test}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for (name, text) in files {
        std::fs::write(dir.join(name), text).unwrap();
    }
    dir
}

fn app(dir: &std::path::Path) -> App {
    let mut app = common::headless_asset_app(dir.to_string_lossy().into_owned());
    app.add_plugins(SphPlugin::default())
        .init_resource::<Seen>()
        .add_systems(Update, collect);
    // the scene loader is registered in `Plugin::finish`
    app.finish();
    app.cleanup();
    app
}

fn load(app: &mut App, path: &str) {
    let handle = app
        .world()
        .resource::<AssetServer>()
        .load::<SphSceneAsset>(path.to_string());
    app.world_mut().write_message(LoadSphScene(handle));
}

/// Updates until `done` holds (loading runs on the IO task pool), at most ~5 s.
fn wait(app: &mut App, done: impl Fn(&Seen) -> bool) {
    for _ in 0..2500 {
        app.update();
        if done(app.world().resource::<Seen>()) {
            return;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    panic!("timed out");
}

fn fluid(app: &App) -> &FluidParticles {
    app.world().resource::<FluidParticles>()
}

/// What must not change when a file is refused.
#[derive(Debug, PartialEq)]
struct Snapshot {
    particles: usize,
    boundary_particles: usize,
    colliders: usize,
    settings: SimulationSettings,
    plugin_settings: SphSettings,
    effects: Vec<bevy_sph::core::effects::EffectSpec>,
    declared: SphEffects,
}

fn snapshot(app: &App) -> Snapshot {
    let world = fluid(app).world();
    Snapshot {
        particles: world.len(),
        boundary_particles: world.boundaries.particle_count(),
        colliders: world.colliders.len(),
        settings: *world.settings(),
        plugin_settings: app.world().resource::<SphSettings>().clone(),
        effects: world.effects().to_vec(),
        declared: app.world().resource::<SphEffects>().clone(),
    }
}

#[test]
fn a_good_scene_file_replaces_the_fluid_and_its_effects_run() {
    let dir = asset_dir("good", &[("tank.sph.ron", good(0.28))]);
    let mut app = app(&dir);
    load(&mut app, "tank.sph.ron");
    wait(&mut app, |s| !s.loaded.is_empty());
    let n = block_count(0.28);
    assert_eq!(n, 216);
    let seen = app.world().resource::<Seen>();
    assert_eq!(seen.loaded[0].path, "tank.sph.ron");
    assert_eq!(seen.loaded[0].particles, n);
    assert!(seen.failed.is_empty());
    // the settings, gravity and effects resources now describe the file
    assert_eq!(app.world().resource::<SphSettings>().particle_radius, 0.02);
    assert_eq!(app.world().resource::<SphSettings>().max_particles, 5000);
    assert_eq!(
        app.world().resource::<SphSettings>().max_separation_speed,
        3.0
    );
    let declared = app.world().resource::<SphEffects>();
    assert!(declared.contains(EffectKind::SurfaceTension) && declared.contains(EffectKind::Xsph));
    let mut effect_ms = [0.0; 6];
    for _ in 0..60 {
        app.update();
        let t = fluid(&app).last_frame().times;
        for (s, t) in effect_ms.iter_mut().zip(t.effect_ms) {
            *s += t;
        }
    }
    let f = fluid(&app);
    assert_eq!(f.len(), n, "no particle lost");
    assert_eq!(
        f.world().settings().particle_radius,
        0.02,
        "kept by the plugin"
    );
    assert_eq!(
        f.world().colliders.len(),
        1,
        "the file's analytic ball is kept"
    );
    assert_eq!(
        f.world().guards.max_separation_speed,
        3.0,
        "the file's guard"
    );
    let tank = f.world().boundaries.particle_count();
    assert!(tank > 800, "the tank: {tank} boundary particles");
    assert!(effect_ms[EffectKind::SurfaceTension.index()] > 0.0);
    assert!(effect_ms[EffectKind::Xsph.index()] > 0.0);
    assert_eq!(
        effect_ms[EffectKind::Viscosity.index()],
        0.0,
        "not declared"
    );
    assert!(f.world().effect_memory_bytes() > 0);
    // the tank holds the water
    let inside =
        f.world().positions().iter().all(|p| {
            p.cmpge(Vec3::splat(-0.01)).all() && p.cmple(Vec3::new(0.61, 0.51, 0.41)).all()
        });
    assert!(inside, "every particle in the tank");
    assert!(f.world().time() > 0.9, "simulated {} s", f.world().time());
}

#[test]
fn bad_scene_files_are_refused_naming_file_and_field_and_the_scene_stays() {
    let bad: &[(&str, &str, &str)] = &[
        (
            "negative_radius.sph.ron",
            "(settings: (particle_radius: -0.01))",
            "settings.particle_radius",
        ),
        (
            "zero_density.sph.ron",
            "(settings: (rest_density: 0.0))",
            "settings.rest_density",
        ),
        (
            "nan_tension.sph.ron",
            "(effects: [SurfaceTension(surface_tension: NaN)])",
            "effects[0].surface_tension",
        ),
        (
            "nan_velocity.sph.ron",
            "(fluid_blocks: [(min: (0.0, 0.0, 0.0), max: (0.1, 0.1, 0.1), velocity: (0.0, NaN, 0.0))])",
            "fluid_blocks[0].velocity",
        ),
        (
            "billion.sph.ron",
            "(fluid_blocks: [(min: (0.0, 0.0, 0.0), max: (1000.0, 1000.0, 1000.0))])",
            "fluid_blocks",
        ),
        (
            "negative_sphere.sph.ron",
            "(boundaries: [(shape: Sphere(radius: -1.0))])",
            "boundaries[0].shape.radius",
        ),
        (
            "typo.sph.ron",
            "(settings: (particle_radus: 0.01))",
            "particle_radus",
        ),
        ("truncated.sph.ron", "(settings: (", "line 1"),
    ];
    let mut files = vec![("tank.sph.ron", good(0.28))];
    files.extend(bad.iter().map(|(name, text, _)| (*name, text.to_string())));
    let dir = asset_dir("bad", &files);
    let mut app = app(&dir);
    load(&mut app, "tank.sph.ron");
    wait(&mut app, |s| !s.loaded.is_empty());
    for _ in 0..5 {
        app.update();
    }
    let before = snapshot(&app);
    for (k, (name, _, field)) in bad.iter().enumerate() {
        load(&mut app, name);
        wait(&mut app, |s| s.failed.len() > k);
        let error = &app.world().resource::<Seen>().failed[k].error;
        assert_eq!(error.file.as_deref(), Some(*name));
        // the loader's own error, with the field apart (a syntax error has only a position)
        let expected = if *field == "line 1" { "" } else { *field };
        assert_eq!(error.path, expected, "{error}");
        let text = error.to_string();
        assert!(
            text.contains(name) && text.contains(field),
            "{field}: {text}"
        );
        let shown = fluid(&app).scene_error().expect("kept for the UI");
        assert_eq!(shown, error, "the UI shows the loader's error");
        let t = fluid(&app).world().time();
        for _ in 0..3 {
            app.update();
        }
        assert_eq!(snapshot(&app), before, "{name}: the running scene stays");
        assert!(fluid(&app).world().time() > t, "{name}: and runs on");
    }
    // a file that is not there: named too, and nothing changes
    load(&mut app, "no_such_scene.sph.ron");
    wait(&mut app, |s| s.failed.len() > bad.len());
    let error = &app.world().resource::<Seen>().failed[bad.len()].error;
    assert!(error.to_string().contains("no_such_scene"), "{error}");
    app.update();
    assert_eq!(snapshot(&app), before);
    assert_eq!(app.world().resource::<Seen>().loaded.len(), 1);
}

#[test]
fn a_broken_hot_reload_keeps_the_last_good_scene() {
    let dir = asset_dir("reload", &[("live.sph.ron", good(0.28))]);
    let mut app = app(&dir);
    load(&mut app, "live.sph.ron");
    wait(&mut app, |s| !s.loaded.is_empty());
    for _ in 0..5 {
        app.update();
    }
    let before = snapshot(&app);
    assert_eq!(before.particles, block_count(0.28));
    // a broken edit, reloaded: refused, the last good scene stays
    std::fs::write(
        dir.join("live.sph.ron"),
        good(0.28).replace("particle_radius: 0.02", "particle_radius: -0.02"),
    )
    .unwrap();
    app.world().resource::<AssetServer>().reload("live.sph.ron");
    wait(&mut app, |s| !s.failed.is_empty());
    let error = app.world().resource::<Seen>().failed[0].error.to_string();
    assert!(
        error.contains("live.sph.ron") && error.contains("settings.particle_radius"),
        "{error}"
    );
    for _ in 0..3 {
        app.update();
    }
    assert_eq!(snapshot(&app), before);
    assert_eq!(app.world().resource::<Seen>().loaded.len(), 1);
    // a good edit (a taller block), reloaded: applied
    std::fs::write(dir.join("live.sph.ron"), good(0.36)).unwrap();
    app.world().resource::<AssetServer>().reload("live.sph.ron");
    wait(&mut app, |s| s.loaded.len() > 1);
    app.update();
    assert_eq!(fluid(&app).len(), block_count(0.36));
    assert!(block_count(0.36) > block_count(0.28));
    assert_eq!(fluid(&app).scene_error(), None);
}

#[test]
fn a_missing_glb_beside_a_scene_file_is_reported_and_the_scene_runs_on() {
    let dir = asset_dir("glb", &[("tank.sph.ron", good(0.28))]);
    let mut app = app(&dir);
    load(&mut app, "tank.sph.ron");
    wait(&mut app, |s| !s.loaded.is_empty());
    let handle: Handle<WorldAsset> = app
        .world()
        .resource::<AssetServer>()
        .load(GltfAssetLabel::Scene(0).from_asset("models/no_such_cup.glb"));
    let root = app
        .world_mut()
        .spawn((
            WorldAssetRoot(handle),
            SphColliderHierarchy::named(["cup_body"]),
        ))
        .id();
    wait(&mut app, |s| !s.hierarchy_failed.is_empty());
    let failed = &app.world().resource::<Seen>().hierarchy_failed[0];
    assert_eq!(failed.root, root);
    assert!(failed.error.contains("no_such_cup"), "{}", failed.error);
    let before = snapshot(&app);
    let t = fluid(&app).world().time();
    for _ in 0..10 {
        app.update();
    }
    assert_eq!(
        snapshot(&app),
        before,
        "the scene file's world is untouched"
    );
    assert!(fluid(&app).world().time() > t + 0.1, "and it runs");
}
