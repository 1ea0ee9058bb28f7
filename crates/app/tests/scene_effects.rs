//! The app's scenes declare their effects, headless: the box runs its explicit viscosity and
//! nothing else; effects edited at run time apply; a reset (R) or a scene load restores the
//! scene's declared effects; a scene file (`--scene-file`) replaces them, at a reset too.

use bevy::mesh::MeshPlugin;
use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use bevy_sph::core::effects::EffectKind;
use bevy_sph::prelude::*;
use bevy_sph_app::scenes::{LoadScene, SceneKind, SceneOverrides, ScenesPlugin, scene_effects};
use std::time::Duration;

fn app() -> App {
    app_with(SceneOverrides::default())
}

fn app_with(overrides: SceneOverrides) -> App {
    let mut app = App::new();
    app.add_plugins((
        MinimalPlugins,
        AssetPlugin {
            file_path: concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets").into(),
            ..default()
        },
        MeshPlugin,
        TransformPlugin,
    ))
    .init_asset::<StandardMaterial>()
    .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f64(
        1.0 / 60.0,
    )))
    .insert_resource(Time::<Fixed>::from_hz(60.0))
    .add_plugins(ScenesPlugin {
        initial: SceneKind::Box,
        overrides,
    })
    .add_plugins(SphPlugin::default());
    app.finish();
    app.cleanup();
    // startup loads the box; the next update takes the first fixed step
    app.update();
    app.update();
    app
}

/// Effect times summed over `n` updates (ms).
fn run(app: &mut App, n: usize) -> [f64; 6] {
    let mut sum = [0.0; 6];
    for _ in 0..n {
        app.update();
        let t = app.world().resource::<FluidParticles>().last_frame().times;
        for (s, t) in sum.iter_mut().zip(t.effect_ms) {
            *s += t;
        }
    }
    sum
}

fn declared_in_world(app: &App) -> Vec<EffectKind> {
    let world = app.world().resource::<FluidParticles>().world();
    world.effects().iter().map(|e| e.kind()).collect()
}

#[test]
fn a_reset_restores_the_scenes_declared_effects() {
    let mut app = app();
    assert!(
        app.world().resource::<FluidParticles>().len() > 1000,
        "the box block"
    );
    assert_eq!(declared_in_world(&app), vec![EffectKind::Viscosity]);
    let times = run(&mut app, 5);
    for kind in EffectKind::ALL {
        assert_eq!(
            times[kind.index()] > 0.0,
            kind == EffectKind::Viscosity,
            "{kind:?}"
        );
    }
    // edited at run time (as the inspector does): XSPH added, the viscosity removed
    {
        let mut effects = app.world_mut().resource_mut::<SphEffects>();
        effects.set(bevy_sph::EffectSpec::typical(EffectKind::Xsph));
        effects.remove(EffectKind::Viscosity);
    }
    let times = run(&mut app, 3);
    assert_eq!(declared_in_world(&app), vec![EffectKind::Xsph]);
    assert!(times[EffectKind::Xsph.index()] > 0.0);
    assert_eq!(
        times[EffectKind::Viscosity.index()],
        0.0,
        "the settings' is off too"
    );
    // R: the box again with the current settings, and its own effects
    app.world_mut().write_message(LoadScene {
        kind: SceneKind::Box,
        keep_settings: true,
    });
    app.update();
    let times = run(&mut app, 3);
    assert_eq!(
        *app.world().resource::<SphEffects>(),
        scene_effects(SceneKind::Box)
    );
    assert_eq!(declared_in_world(&app), vec![EffectKind::Viscosity]);
    assert_eq!(times[EffectKind::Xsph.index()], 0.0, "XSPH is gone");
    assert!(times[EffectKind::Viscosity.index()] > 0.0);
    assert_eq!(
        app.world().resource::<FluidParticles>().effects_error(),
        None
    );
}

/// Updates until `done` holds (the file loads on the IO task pool), at most ~5 s.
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
fn a_scene_file_replaces_the_scene_at_start_and_at_a_reset() {
    let honey = vec![
        EffectKind::ImplicitViscosity,
        EffectKind::SurfaceTension,
        EffectKind::Xsph,
    ];
    let mut app = app_with(SceneOverrides {
        scene_file: Some("scenes/honey.ron".into()),
        ..default()
    });
    wait(&mut app, |a| declared_in_world(a) == honey);
    let r = |a: &App| {
        a.world()
            .resource::<FluidParticles>()
            .world()
            .settings()
            .particle_radius
    };
    assert_eq!(r(&app), 0.01, "the file's settings");
    assert_eq!(app.world().resource::<SphSettings>().particle_radius, 0.01);
    let n = app.world().resource::<FluidParticles>().len();
    assert!(n > 1000, "{n} particles");
    // R: the box's entities again, and the file's fluid and effects over them
    app.world_mut().write_message(LoadScene {
        kind: SceneKind::Box,
        keep_settings: true,
    });
    wait(&mut app, |a| {
        a.world()
            .resource::<bevy_sph_app::scenes::ActiveScene>()
            .loads
            == 2
            && declared_in_world(a) == honey
    });
    run(&mut app, 2);
    assert_eq!(declared_in_world(&app), honey);
    assert_eq!(app.world().resource::<FluidParticles>().len(), n);
    // 2: the box scene itself, without the file
    app.world_mut().write_message(LoadScene {
        kind: SceneKind::Box,
        keep_settings: false,
    });
    run(&mut app, 3);
    assert_eq!(declared_in_world(&app), vec![EffectKind::Viscosity]);
    assert_eq!(r(&app), 0.008);
}
