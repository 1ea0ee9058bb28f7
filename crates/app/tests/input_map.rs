//! The key map, headless: every key of the report's table (and ours) triggers its action once
//! per press, whether the frame runs zero, one or several fixed steps.

use bevy::input::ButtonState;
use bevy::input::InputPlugin;
use bevy::input::keyboard::{Key, KeyboardInput};
use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use bevy_sph::prelude::*;
use bevy_sph_app::controls::{Action, ActionLog, ControlsPlugin, GRAVITY_STEP_DEGREES, UiState};
use bevy_sph_app::scenes::{ActiveScene, LoadScene, SceneKind};
use std::time::Duration;

#[derive(Resource, Default)]
struct Loads(Vec<LoadScene>);

fn collect(mut loads: ResMut<Loads>, mut r: MessageReader<LoadScene>) {
    loads.0.extend(r.read().copied());
}

/// An app whose every update advances `fixed_steps_per_update` fixed steps of 1/60 s.
fn app(fixed_steps_per_update: f64) -> App {
    let mut app = App::new();
    app.add_plugins((MinimalPlugins, InputPlugin, TransformPlugin))
        .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f64(
            fixed_steps_per_update / 60.0,
        )))
        .insert_resource(Time::<Fixed>::from_hz(60.0))
        .add_plugins((SphPlugin::default(), ControlsPlugin))
        .insert_resource(ActiveScene {
            kind: SceneKind::Teapot,
            loads: 1,
        })
        .init_resource::<Loads>()
        .add_systems(
            Update,
            collect.after(bevy_sph_app::controls::ControlsSystems),
        );
    app.world_mut()
        .spawn((FluidEmitter::default(), Transform::from_xyz(0.0, 1.0, 0.0)));
    // the first update has a zero delta
    app.update();
    app
}

fn key(app: &mut App, code: KeyCode, state: ButtonState) {
    app.world_mut().write_message(KeyboardInput {
        key_code: code,
        logical_key: Key::Unidentified(bevy::input::keyboard::NativeKey::Unidentified),
        state,
        text: None,
        repeat: false,
        window: Entity::PLACEHOLDER,
    });
}

/// Presses and releases `code`, with `hold` updates in between.
fn press(app: &mut App, code: KeyCode, hold: usize) {
    key(app, code, ButtonState::Pressed);
    for _ in 0..hold.max(1) {
        app.update();
    }
    key(app, code, ButtonState::Released);
    app.update();
}

fn applied(app: &App) -> Vec<Action> {
    app.world().resource::<ActionLog>().applied.clone()
}

#[test]
fn every_key_of_the_map_acts_once_per_press() {
    for steps in [0.25, 1.0, 3.0] {
        for binding in bevy_sph_app::controls::KEYMAP {
            let mut app = app(steps);
            // held for 5 frames: still one action
            press(&mut app, binding.key, 5);
            assert_eq!(
                applied(&app),
                vec![binding.action],
                "{} with {steps} fixed steps per frame",
                binding.label
            );
        }
    }
}

#[test]
fn space_pauses_and_resumes_the_simulation() {
    let mut app = app(1.0);
    press(&mut app, KeyCode::Space, 1);
    assert!(app.world().resource::<Time<Sph>>().is_paused());
    let taken = app.world().resource::<Time<Sph>>().steps_taken();
    for _ in 0..5 {
        app.update();
    }
    assert_eq!(
        app.world().resource::<Time<Sph>>().steps_taken(),
        taken,
        "paused"
    );
    press(&mut app, KeyCode::Space, 1);
    assert!(!app.world().resource::<Time<Sph>>().is_paused());
}

#[test]
fn n_takes_exactly_one_fixed_step_while_paused() {
    // three fixed steps per frame: the single step must still be one
    let mut app = app(3.0);
    press(&mut app, KeyCode::Space, 1);
    let taken = app.world().resource::<Time<Sph>>().steps_taken();
    press(&mut app, KeyCode::KeyN, 1);
    for _ in 0..3 {
        app.update();
    }
    assert_eq!(app.world().resource::<Time<Sph>>().steps_taken(), taken + 1);
}

#[test]
fn o_toggles_the_water_flow() {
    let mut app = app(1.0);
    let enabled = |app: &mut App| {
        app.world_mut()
            .query::<&FluidEmitter>()
            .single(app.world())
            .unwrap()
            .enabled
    };
    assert!(enabled(&mut app));
    press(&mut app, KeyCode::KeyO, 1);
    assert!(!enabled(&mut app));
    press(&mut app, KeyCode::KeyO, 1);
    assert!(enabled(&mut app));
}

#[test]
fn brackets_turn_gravity_by_one_step_each_way() {
    let mut app = app(3.0);
    let g0 = app.world().resource::<SphGravity>().0;
    press(&mut app, KeyCode::BracketRight, 4);
    let g1 = app.world().resource::<SphGravity>().0;
    assert!((g1.angle_between(g0).to_degrees() - GRAVITY_STEP_DEGREES).abs() < 0.01);
    assert!((g1.length() - g0.length()).abs() < 1e-4);
    press(&mut app, KeyCode::BracketLeft, 1);
    press(&mut app, KeyCode::BracketLeft, 1);
    let g3 = app.world().resource::<SphGravity>().0;
    assert!((g3.angle_between(g0).to_degrees() - GRAVITY_STEP_DEGREES).abs() < 0.01);
    assert!(
        g3.angle_between(g1).to_degrees() > 29.9,
        "turned back past the start"
    );
    // the fluid's own gravity follows at the next fixed step
    app.update();
    let core = app
        .world()
        .resource::<FluidParticles>()
        .world()
        .settings()
        .gravity;
    assert!((core - g3).length() < 1e-4);
}

#[test]
fn r_and_the_digits_load_scenes_and_tab_h_toggle_panels() {
    let mut app = app(1.0);
    press(&mut app, KeyCode::KeyR, 1);
    press(&mut app, KeyCode::Digit2, 1);
    press(&mut app, KeyCode::Digit1, 1);
    let loads = app.world().resource::<Loads>().0.clone();
    assert_eq!(
        loads,
        vec![
            LoadScene {
                kind: SceneKind::Teapot,
                keep_settings: true
            },
            LoadScene {
                kind: SceneKind::Box,
                keep_settings: false
            },
            LoadScene {
                kind: SceneKind::Teapot,
                keep_settings: false
            },
        ]
    );
    let ui = app.world().resource::<UiState>().clone();
    press(&mut app, KeyCode::Tab, 1);
    press(&mut app, KeyCode::KeyH, 1);
    let now = app.world().resource::<UiState>().clone();
    assert_eq!(now.inspector, !ui.inspector);
    assert_eq!(now.help, !ui.help);
}

#[test]
fn v_switches_the_fluid_cameras_between_surface_and_particles() {
    let mut app = app(1.0);
    let fluid_camera = app
        .world_mut()
        .spawn((Transform::default(), FluidRender::default()))
        .id();
    // a camera that did not ask for fluid is not given the component
    let other = app.world_mut().spawn(Transform::default()).id();
    let mode = |app: &App| app.world().get::<FluidRender>(fluid_camera).unwrap().mode;
    assert_eq!(mode(&app), FluidRenderMode::Surface);
    press(&mut app, KeyCode::KeyV, 3);
    assert_eq!(mode(&app), FluidRenderMode::Particles);
    press(&mut app, KeyCode::KeyV, 1);
    assert_eq!(mode(&app), FluidRenderMode::Surface);
    assert!(app.world().get::<FluidRender>(other).is_none());
    // the surface settings survive the round trip
    assert_eq!(
        app.world()
            .get::<FluidRender>(fluid_camera)
            .unwrap()
            .surface,
        FluidSurface::default()
    );
}
