//! Effects through the plugin, headless: a game that declares nothing gets game water; what is
//! not declared in `SphEffects` costs nothing (no time, no buffer, no diagnostic value); adding
//! one makes it run, removing it takes its cost away again; a refused list keeps the effects in
//! force and says why.

use bevy::diagnostic::DiagnosticsStore;
use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use bevy_sph::ViscosityModel;
use bevy_sph::core::effects::{EFFECT_KINDS, EffectKind, EffectSpec};
use bevy_sph::core::emitter::FluidBlock;
use bevy_sph::diagnostics;
use bevy_sph::prelude::*;
use std::time::Duration;

/// A water block in a tank of boundary particles (the settings' own viscosity off, so nothing
/// but pressure and gravity runs unless declared).
fn app(plugin: SphPlugin, viscosity: ViscosityModel) -> App {
    let mut app = App::new();
    app.add_plugins((MinimalPlugins, TransformPlugin))
        .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f64(
            1.0 / 60.0,
        )))
        .insert_resource(Time::<Fixed>::from_hz(60.0))
        .insert_resource(SphSettings {
            particle_radius: 0.02,
            viscosity,
            ..default()
        })
        .add_plugins((bevy_sph::SphDiagnosticsPlugin::default(), plugin));
    app.world_mut().spawn((
        SphCollider::tank(Vec3::new(0.3, 0.3, 0.2), 0.04),
        Transform::from_xyz(0.0, 0.3, 0.0),
    ));
    app.world_mut()
        .resource_mut::<FluidParticles>()
        .world_mut()
        .fill_block(&FluidBlock {
            min: Vec3::new(-0.28, 0.02, -0.18),
            max: Vec3::new(0.0, 0.3, 0.18),
            velocity: Vec3::ZERO,
        });
    app.update();
    app
}

/// Runs `n` updates (one fixed step each); returns the summed time of each effect kind (ms).
fn run(app: &mut App, n: usize) -> [f64; EFFECT_KINDS] {
    let mut sum = [0.0; EFFECT_KINDS];
    for _ in 0..n {
        app.update();
        let times = app.world().resource::<FluidParticles>().last_frame().times;
        for (s, t) in sum.iter_mut().zip(times.effect_ms) {
            *s += t;
        }
    }
    sum
}

fn diagnostic(app: &App, kind: EffectKind) -> Option<f64> {
    app.world()
        .resource::<DiagnosticsStore>()
        .get(diagnostics::effect_ms(kind))
        .and_then(|d| d.value())
}

fn memory(app: &App) -> usize {
    app.world()
        .resource::<FluidParticles>()
        .world()
        .effect_memory_bytes()
}

#[test]
fn a_game_that_declares_nothing_gets_game_water_and_can_trim_it() {
    let mut app = app(SphPlugin::default(), ViscosityModel::Standard);
    let world = app.world().resource::<FluidParticles>().world();
    assert_eq!(world.effects(), &EffectSpec::GAME_WATER[..]);
    assert_eq!(
        world.base_viscosity(),
        None,
        "its viscosity replaces the settings'"
    );
    let times = run(&mut app, 5);
    for kind in EffectKind::ALL {
        let declared = EffectSpec::GAME_WATER.iter().any(|e| e.kind() == kind);
        assert_eq!(times[kind.index()] > 0.0, declared, "{kind:?}");
    }
    // a scene trims it: only what it keeps runs
    app.world_mut()
        .resource_mut::<SphEffects>()
        .remove(EffectKind::SurfaceTension);
    let times = run(&mut app, 3);
    assert_eq!(times[EffectKind::SurfaceTension.index()], 0.0);
    assert!(times[EffectKind::BoundaryFriction.index()] > 0.0);
    assert_eq!(
        app.world()
            .resource::<FluidParticles>()
            .world()
            .effects()
            .len(),
        2
    );
}

#[test]
fn removing_an_effect_removes_its_cost() {
    let mut app = app(SphPlugin::default().without_effects(), ViscosityModel::None);
    let steps_before = app.world().resource::<Time<Sph>>().steps_taken();
    // nothing declared: no effect time, no buffer, no diagnostic value
    let times = run(&mut app, 10);
    assert!(app.world().resource::<Time<Sph>>().steps_taken() >= steps_before + 10);
    assert_eq!(times, [0.0; EFFECT_KINDS], "nothing declared, nothing runs");
    assert_eq!(memory(&app), 0);
    for kind in EffectKind::ALL {
        assert_eq!(diagnostic(&app, kind), None, "{kind:?}");
    }

    // surface tension declared: it runs, holds buffers, and only it shows a time
    app.world_mut()
        .resource_mut::<SphEffects>()
        .set(EffectSpec::SurfaceTension {
            surface_tension: 0.0728,
            adhesion: 0.5,
        });
    let times = run(&mut app, 10);
    for kind in EffectKind::ALL {
        let t = times[kind.index()];
        assert_eq!(
            t > 0.0,
            kind == EffectKind::SurfaceTension,
            "{kind:?}: {t} ms"
        );
        let d = diagnostic(&app, kind);
        assert_eq!(
            d.is_some(),
            kind == EffectKind::SurfaceTension,
            "{kind:?}: {d:?}"
        );
    }
    assert!(diagnostic(&app, EffectKind::SurfaceTension).unwrap() > 0.0);
    let bytes = memory(&app);
    let n = app.world().resource::<FluidParticles>().len();
    assert!(bytes >= n * 12, "buffers of {bytes} B for {n} particles");

    // removed: back to nothing
    let removed = app
        .world_mut()
        .resource_mut::<SphEffects>()
        .remove(EffectKind::SurfaceTension);
    assert!(removed.is_some());
    let times = run(&mut app, 10);
    assert_eq!(times, [0.0; EFFECT_KINDS], "removed, it no longer runs");
    assert_eq!(memory(&app), 0, "its buffers are freed");
    assert_eq!(diagnostic(&app, EffectKind::SurfaceTension), None);
    assert!(
        app.world()
            .resource::<FluidParticles>()
            .world()
            .effects()
            .is_empty()
    );
}

#[test]
fn the_builder_declares_effects_and_a_declared_viscosity_replaces_the_settings() {
    let plugin = SphPlugin::default()
        .without_effects()
        .with_effect(EffectSpec::typical(EffectKind::Xsph))
        .with_effect(EffectSpec::Viscosity {
            model: ViscosityModel::MullerLaplacian,
            kinematic_viscosity: 2.0e-3,
        });
    // the settings ask for the standard viscosity; the declared one replaces it
    let mut app = app(plugin, ViscosityModel::Standard);
    let world = app.world().resource::<FluidParticles>().world();
    assert_eq!(world.effects().len(), 2, "declared before the first step");
    assert_eq!(world.base_viscosity(), None);
    let times = run(&mut app, 5);
    assert!(times[EffectKind::Xsph.index()] > 0.0);
    assert!(times[EffectKind::Viscosity.index()] > 0.0);
    assert!(diagnostic(&app, EffectKind::Xsph).is_some());
    // without the declared viscosity, the settings' takes over again
    app.world_mut()
        .resource_mut::<SphEffects>()
        .remove(EffectKind::Viscosity);
    run(&mut app, 1);
    let base = app
        .world()
        .resource::<FluidParticles>()
        .world()
        .base_viscosity()
        .expect("the settings' viscosity is back");
    assert_eq!(
        base.kinematic_viscosity,
        SphSettings::default().kinematic_viscosity
    );
}

#[test]
fn a_refused_effect_list_keeps_the_effects_in_force() {
    let plugin = SphPlugin::default().with_effects([EffectSpec::Xsph { factor: 0.05 }]);
    let mut app = app(plugin, ViscosityModel::None);
    run(&mut app, 2);
    let in_force = app
        .world()
        .resource::<FluidParticles>()
        .world()
        .effects()
        .to_vec();
    // an XSPH factor beyond 1 and a second bulk viscosity: both refused, naming the field
    for (edit, field) in [
        (
            (|e: &mut SphEffects| e.set(EffectSpec::Xsph { factor: 1.5 })) as fn(&mut SphEffects),
            "effects[0].factor",
        ),
        (
            |e| {
                e.set(EffectSpec::typical(EffectKind::Viscosity));
                e.set(EffectSpec::typical(EffectKind::ImplicitViscosity));
            },
            "effects[2]",
        ),
    ] {
        let good = app.world().resource::<SphEffects>().clone();
        edit(&mut app.world_mut().resource_mut::<SphEffects>());
        let times = run(&mut app, 3);
        let fluid = app.world().resource::<FluidParticles>();
        let why = fluid.effects_error().expect("refused");
        assert_eq!(why.path, field, "{why}");
        assert_eq!(fluid.world().effects(), &in_force[..], "the old ones stay");
        assert!(times[EffectKind::Xsph.index()] > 0.0, "and keep running");
        assert_eq!(times[EffectKind::Viscosity.index()], 0.0);
        // fixed: the error goes
        *app.world_mut().resource_mut::<SphEffects>() = good;
        run(&mut app, 1);
        assert_eq!(
            app.world().resource::<FluidParticles>().effects_error(),
            None
        );
    }
}

/// A program's own force: a weak uniform push.
struct Breeze;

impl bevy_sph::core::effects::custom::CustomForce for Breeze {
    fn name(&self) -> &str {
        "breeze"
    }
    fn accelerate(
        &mut self,
        _state: &bevy_sph::core::effects::custom::ForceState<'_>,
        acceleration: &mut [Vec3],
    ) {
        for a in acceleration {
            a.x += 0.5;
        }
    }
}

#[test]
fn a_custom_force_runs_and_its_cost_is_a_diagnostic() {
    let custom = |app: &App| {
        app.world()
            .resource::<DiagnosticsStore>()
            .get(&diagnostics::CUSTOM_FORCES_MS)
            .and_then(|d| d.value())
    };
    let mean_vx = |app: &App| {
        let world = app.world().resource::<FluidParticles>().world();
        world.velocities().iter().map(|v| v.x).sum::<f32>() / world.len() as f32
    };
    let mut calm = app(SphPlugin::default().without_effects(), ViscosityModel::None);
    let mut windy = app(SphPlugin::default().without_effects(), ViscosityModel::None);
    run(&mut calm, 1);
    run(&mut windy, 1);
    assert_eq!(custom(&windy), None, "none added, no value");
    windy
        .world_mut()
        .resource_mut::<FluidParticles>()
        .world_mut()
        .add_custom_force(Breeze)
        .unwrap();
    let steps = 3;
    run(&mut calm, steps);
    run(&mut windy, steps);
    let ms = custom(&windy).expect("measured");
    assert!(ms > 0.0, "{ms}");
    assert_eq!(
        windy
            .world()
            .resource::<FluidParticles>()
            .world()
            .custom_forces()[0]
            .0,
        "breeze"
    );
    // 0.5 m/s² for 3 fixed steps of 1/60 s adds 0.025 m/s to the mean velocity of free water;
    // the walls take some of it back
    let dv = mean_vx(&windy) - mean_vx(&calm);
    let free = 0.5 * steps as f32 / 60.0;
    assert!(
        dv > 0.5 * free && dv < 1.05 * free,
        "Δv_x {dv}, free fall {free}"
    );
    assert!(
        windy
            .world_mut()
            .resource_mut::<FluidParticles>()
            .world_mut()
            .remove_custom_force("breeze")
    );
    run(&mut windy, 2);
    assert_eq!(custom(&windy), None, "removed, no value");
}
