//! Render benchmark: frames per second with N particles drawn (one instanced draw) or hidden,
//! the same scene otherwise. The simulation is paused, so only rendering is measured.
//!
//! ```text
//! cargo run --release -p examples --example render_bench -- --particles 20000 [--hidden] [--seconds 10]
//! ```
//! Prints one JSON line: particles, hidden, frames, seconds, fps. Run the sizes one after
//! another in one session and compare ratios (this machine renders on the CPU).

use bevy::diagnostic::FrameCount;
use bevy::prelude::*;
use bevy::window::PresentMode;
use bevy_sph::prelude::*;
use std::time::Instant;

#[derive(Resource)]
struct Bench {
    particles: usize,
    hidden: bool,
    seconds: f64,
    warmup_frames: u32,
    start: Option<(Instant, u32)>,
}

fn arg(args: &[String], flag: &str) -> Option<String> {
    args.iter()
        .position(|a| a == flag)
        .and_then(|i| args.get(i + 1).cloned())
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let bench = Bench {
        particles: arg(&args, "--particles")
            .and_then(|v| v.parse().ok())
            .unwrap_or(20_000),
        hidden: args.iter().any(|a| a == "--hidden"),
        seconds: arg(&args, "--seconds")
            .and_then(|v| v.parse().ok())
            .unwrap_or(10.0),
        warmup_frames: 30,
        start: None,
    };
    App::new()
        .add_plugins(DefaultPlugins.set(WindowPlugin {
            primary_window: Some(Window {
                title: "bevy_sph render bench".into(),
                resolution: (1280, 720).into(),
                present_mode: PresentMode::AutoNoVsync,
                ..default()
            }),
            ..default()
        }))
        .add_plugins(SphPlugins)
        .insert_resource(SphSettings {
            particle_radius: 0.01,
            max_particles: bench.particles,
            ..default()
        })
        .insert_resource(SphStepping {
            paused: true,
            ..default()
        })
        .insert_resource(bench)
        .add_systems(Startup, setup)
        .add_systems(Update, measure)
        .run();
}

fn setup(
    mut commands: Commands,
    bench: Res<Bench>,
    mut fluid: ResMut<FluidParticles>,
    mut render: ResMut<SphRenderSettings>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<StandardMaterial>>,
) {
    // a cube of particles at spacing 2r around the origin
    let side = (bench.particles as f32).cbrt().ceil() as i32;
    let d = 0.02;
    let offset = Vec3::splat(side as f32 * d / 2.0);
    let points = (0..bench.particles as i32).map(|k| {
        let (i, j, l) = (k % side, (k / side) % side, k / (side * side));
        (
            Vec3::new(i as f32, j as f32, l as f32) * d - offset,
            Vec3::ZERO,
        )
    });
    fluid.world_mut().add_particles(points);
    render.visible = !bench.hidden;
    commands.spawn((
        Mesh3d(meshes.add(Cuboid::new(2.0, 0.05, 2.0))),
        MeshMaterial3d(materials.add(Color::srgb(0.5, 0.5, 0.5))),
        Transform::from_xyz(0.0, -offset.y - 0.05, 0.0),
    ));
    commands.spawn((
        DirectionalLight::default(),
        Transform::from_xyz(1.0, 3.0, 2.0).looking_at(Vec3::ZERO, Vec3::Y),
    ));
    let dist = side as f32 * d * 1.8 + 0.5;
    commands.spawn((
        Camera3d::default(),
        Transform::from_xyz(dist, dist * 0.6, dist).looking_at(Vec3::ZERO, Vec3::Y),
    ));
}

fn measure(
    mut bench: ResMut<Bench>,
    frames: Res<FrameCount>,
    fluid: Res<FluidParticles>,
    mut exit: MessageWriter<AppExit>,
) {
    let frame = frames.0;
    match bench.start {
        None if frame >= bench.warmup_frames => bench.start = Some((Instant::now(), frame)),
        Some((t0, f0)) => {
            let elapsed = t0.elapsed().as_secs_f64();
            if elapsed >= bench.seconds {
                let n = frame - f0;
                println!(
                    "{{\"particles\": {}, \"hidden\": {}, \"frames\": {n}, \"seconds\": {elapsed:.3}, \"fps\": {:.3}}}",
                    fluid.len(),
                    bench.hidden,
                    n as f64 / elapsed
                );
                exit.write(AppExit::Success);
            }
        }
        None => {}
    }
}
