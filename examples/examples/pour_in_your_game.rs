//! Water in an ordinary little Bevy game: a ground, a few objects, a light and a camera.
//! Adding [`SphPlugins`] and two components — an [`SphCollider`] on each object and a
//! [`FluidEmitter`] above them — makes water pour over them.
//!
//! ```text
//! cargo run --release -p examples --example pour_in_your_game
//! cargo run --release -p examples --example pour_in_your_game -- --screenshot shot.png --frames 240
//! ```
//!
//! | key | action |
//! | --- | --- |
//! | Space | pause / resume the water |
//! | N | one fixed step while paused |
//! | O | turn the stream on / off |

use bevy::prelude::*;
use bevy::render::view::screenshot::{Screenshot, save_to_disk};
use bevy_sph::prelude::*;

fn main() {
    let shot = ScreenshotRequest::from_args();
    App::new()
        .add_plugins(DefaultPlugins.set(WindowPlugin {
            primary_window: Some(Window {
                title: "bevy_sph: water in your game".into(),
                resolution: (1280, 720).into(),
                ..default()
            }),
            ..default()
        }))
        // 1. the plugin
        .add_plugins(SphPlugins::default())
        .insert_resource(SphSettings {
            particle_radius: 0.012,
            max_particles: 12_000,
            ..default()
        })
        .insert_resource(shot)
        .add_systems(Startup, setup)
        .add_systems(Update, (controls, screenshot_after_frames))
        .run();
}

fn setup(
    mut commands: Commands,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<StandardMaterial>>,
) {
    let stone = materials.add(Color::srgb(0.55, 0.52, 0.48));
    let wood = materials.add(Color::srgb(0.55, 0.35, 0.2));
    let grass = materials.add(Color::srgb(0.25, 0.45, 0.2));

    // the game's own objects, each with 2. an SphCollider
    commands.spawn((
        Mesh3d(meshes.add(Cuboid::new(3.0, 0.1, 3.0))),
        MeshMaterial3d(grass),
        Transform::from_xyz(0.0, -0.05, 0.0),
        SphCollider::cuboid(Vec3::new(1.5, 0.05, 1.5)),
    ));
    commands.spawn((
        Mesh3d(meshes.add(Cuboid::new(0.4, 0.3, 0.4))),
        MeshMaterial3d(wood.clone()),
        Transform::from_xyz(0.0, 0.15, 0.0).with_rotation(Quat::from_rotation_y(0.4)),
        SphCollider::cuboid(Vec3::new(0.2, 0.15, 0.2)),
    ));
    commands.spawn((
        Mesh3d(meshes.add(Sphere::new(0.15).mesh().uv(32, 16))),
        MeshMaterial3d(stone.clone()),
        Transform::from_xyz(0.35, 0.15, 0.25),
        SphCollider::sphere(0.15),
    ));
    commands.spawn((
        Mesh3d(meshes.add(Cylinder::new(0.1, 0.5))),
        MeshMaterial3d(stone),
        Transform::from_xyz(-0.4, 0.25, -0.2),
        SphCollider::cylinder(0.1, 0.25),
    ));

    // 3. a FluidEmitter: a nozzle above the box, pouring down
    commands.spawn((
        FluidEmitter {
            speed: 1.5,
            radius: 0.04,
            ..default()
        },
        Transform::from_xyz(0.05, 0.9, 0.05).looking_to(Vec3::NEG_Y, Vec3::X),
    ));

    commands.spawn((
        DirectionalLight {
            illuminance: 8000.0,
            shadow_maps_enabled: true,
            ..default()
        },
        Transform::from_xyz(2.0, 4.0, 1.0).looking_at(Vec3::ZERO, Vec3::Y),
    ));
    commands.spawn((
        Camera3d::default(),
        // this camera draws the water (a camera without it draws none)
        FluidRender::default(),
        Transform::from_xyz(1.6, 1.2, 1.9).looking_at(Vec3::new(0.0, 0.2, 0.0), Vec3::Y),
    ));
}

fn controls(
    keys: Res<ButtonInput<KeyCode>>,
    mut clock: ResMut<Time<Sph>>,
    mut emitters: Query<&mut FluidEmitter>,
) {
    if keys.just_pressed(KeyCode::Space) {
        clock.toggle_pause();
    }
    if keys.just_pressed(KeyCode::KeyN) {
        clock.step_once();
    }
    if keys.just_pressed(KeyCode::KeyO) {
        for mut e in &mut emitters {
            e.enabled = !e.enabled;
        }
    }
}

/// `--screenshot PATH --frames N`: save the window after N frames and quit.
#[derive(Resource, Default)]
struct ScreenshotRequest {
    path: Option<String>,
    frames: u32,
    frame: u32,
}

impl ScreenshotRequest {
    fn from_args() -> Self {
        let args: Vec<String> = std::env::args().collect();
        let value = |flag: &str| {
            args.iter()
                .position(|a| a == flag)
                .and_then(|i| args.get(i + 1).cloned())
        };
        Self {
            path: value("--screenshot"),
            frames: value("--frames")
                .and_then(|f| f.parse().ok())
                .unwrap_or(240),
            frame: 0,
        }
    }
}

fn screenshot_after_frames(
    mut commands: Commands,
    mut request: ResMut<ScreenshotRequest>,
    mut exit: MessageWriter<AppExit>,
) {
    let Some(path) = request.path.clone() else {
        return;
    };
    request.frame += 1;
    if request.frame == request.frames {
        commands
            .spawn(Screenshot::primary_window())
            .observe(save_to_disk(path));
    }
    if request.frame == request.frames + 10 {
        exit.write(AppExit::Success);
    }
}
