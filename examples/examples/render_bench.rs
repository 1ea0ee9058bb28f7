//! Render benchmark: frames per second with N particles drawn as particles (one instanced
//! draw of sphere impostors), as the screen-space surface, as the surface hidden behind an
//! opaque wall (every splat fragment rasterised and discarded, the full-screen passes run on
//! an empty fluid depth), or not drawn at all, the same scene otherwise. The simulation is
//! paused, so only rendering is measured.
//!
//! ```text
//! cargo run --release -p examples --example render_bench -- --particles 20000 [--surface | --occluded | --hidden] [--seconds 10]
//! cargo run --release -p examples --example render_bench -- --sweep 5000,20000,50000 [--seconds 10]
//! ```
//! One configuration prints one JSON line: particles, mode, frames, seconds, fps. `--sweep`
//! measures every size in the list drawn as particles, as surface, occluded and hidden, one
//! after another in the same window (so side by side on the same machine state): a JSON line
//! each, then a table of fps and of frame time relative to the hidden frame.

use bevy::diagnostic::FrameCount;
use bevy::prelude::*;
use bevy::window::PresentMode;
use bevy_sph::prelude::*;
use std::time::Instant;

/// How one configuration draws the fluid.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Mode {
    Particles,
    Surface,
    /// Surface mode, an opaque wall between the camera and the fluid.
    Occluded,
    Hidden,
}

impl Mode {
    fn name(self) -> &'static str {
        match self {
            Mode::Particles => "particles",
            Mode::Surface => "surface",
            Mode::Occluded => "occluded",
            Mode::Hidden => "hidden",
        }
    }
}

/// One measured configuration.
#[derive(Clone, Copy, Debug)]
struct Run {
    particles: usize,
    mode: Mode,
}

#[derive(Resource)]
struct Bench {
    runs: Vec<Run>,
    next: usize,
    seconds: f64,
    warmup_frames: u32,
    /// Frame at which the current run was set up, then its measurement start.
    setup_frame: Option<u32>,
    start: Option<(Instant, u32)>,
    results: Vec<(Run, f64)>,
}

fn arg(args: &[String], flag: &str) -> Option<String> {
    args.iter()
        .position(|a| a == flag)
        .and_then(|i| args.get(i + 1).cloned())
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let runs: Vec<Run> = if let Some(list) = arg(&args, "--sweep") {
        list.split(',')
            .filter_map(|v| v.trim().parse().ok())
            .flat_map(|particles| {
                [Mode::Particles, Mode::Surface, Mode::Occluded, Mode::Hidden]
                    .map(|mode| Run { particles, mode })
            })
            .collect()
    } else {
        let mode = if args.iter().any(|a| a == "--hidden") {
            Mode::Hidden
        } else if args.iter().any(|a| a == "--occluded") {
            Mode::Occluded
        } else if args.iter().any(|a| a == "--surface") {
            Mode::Surface
        } else {
            Mode::Particles
        };
        let particles = arg(&args, "--particles")
            .and_then(|v| v.parse().ok())
            .unwrap_or(20_000);
        vec![Run { particles, mode }]
    };
    assert!(!runs.is_empty(), "render_bench: nothing to measure");
    let max = runs.iter().map(|r| r.particles).max().unwrap_or(1);
    let bench = Bench {
        runs,
        next: 0,
        seconds: arg(&args, "--seconds")
            .and_then(|v| v.parse().ok())
            .unwrap_or(10.0),
        warmup_frames: 20,
        setup_frame: None,
        start: None,
        results: Vec::new(),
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
        .add_plugins(SphPlugins::default())
        .insert_resource(SphSettings {
            particle_radius: 0.01,
            max_particles: max,
            ..default()
        })
        .insert_resource({
            let mut clock = Time::<Sph>::default();
            clock.pause();
            clock
        })
        .insert_resource(bench)
        .add_systems(Startup, setup)
        .add_systems(Update, measure)
        .run();
}

/// Side of the cube of `n` particles at spacing 2r (m).
fn cube_side(n: usize) -> f32 {
    (n as f32).cbrt().ceil() * 0.02
}

fn setup(
    mut commands: Commands,
    bench: Res<Bench>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<StandardMaterial>>,
) {
    // the floor and the camera fit the largest cube; every run fills its own cube
    let max = bench.runs.iter().map(|r| r.particles).max().unwrap_or(1);
    let half = cube_side(max) / 2.0;
    commands.spawn((
        Mesh3d(meshes.add(Cuboid::new(4.0, 0.05, 4.0))),
        MeshMaterial3d(materials.add(Color::srgb(0.5, 0.5, 0.5))),
        Transform::from_xyz(0.0, -half - 0.05, 0.0),
    ));
    commands.spawn((
        DirectionalLight::default(),
        Transform::from_xyz(1.0, 3.0, 2.0).looking_at(Vec3::ZERO, Vec3::Y),
    ));
    let dist = half * 3.6 + 0.5;
    let eye = Vec3::new(dist, dist * 0.6, dist);
    commands.spawn((
        Camera3d::default(),
        FluidRender::default(),
        Transform::from_translation(eye).looking_at(Vec3::ZERO, Vec3::Y),
    ));
    // the wall of the occluded runs: halfway to the fluid, wider than the view there
    let size = eye.length();
    commands.spawn((
        Wall,
        Mesh3d(meshes.add(Cuboid::new(size, size, 0.01))),
        // unlit: the wall itself costs about what the floor and the clear colour it hides do
        MeshMaterial3d(materials.add(StandardMaterial {
            base_color: Color::srgb(0.3, 0.32, 0.35),
            unlit: true,
            ..default()
        })),
        Transform::from_translation(eye * 0.5).looking_at(eye, Vec3::Y),
        Visibility::Hidden,
    ));
}

/// The opaque wall in front of the fluid, shown in the occluded runs only.
#[derive(Component)]
struct Wall;

/// Fills the fluid and sets the mode for `run`.
fn start_run(
    run: Run,
    fluid: &mut FluidParticles,
    render: &mut SphRenderSettings,
    views: &mut Query<&mut FluidRender>,
    wall: &mut Query<&mut Visibility, With<Wall>>,
) {
    let world = fluid.world_mut();
    world.clear_fluid();
    let n = run.particles;
    let side = (n as f32).cbrt().ceil() as usize;
    let d = 0.02;
    let offset = Vec3::splat(side as f32 * d / 2.0);
    world.add_particles((0..n).map(|k| {
        let (i, j, l) = (k % side, (k / side) % side, k / (side * side));
        (
            Vec3::new(i as f32, j as f32, l as f32) * d - offset,
            Vec3::ZERO,
        )
    }));
    render.visible = run.mode != Mode::Hidden;
    for mut view in views.iter_mut() {
        view.mode = if matches!(run.mode, Mode::Surface | Mode::Occluded) {
            FluidRenderMode::Surface
        } else {
            FluidRenderMode::Particles
        };
    }
    for mut visibility in wall.iter_mut() {
        *visibility = if run.mode == Mode::Occluded {
            Visibility::Visible
        } else {
            Visibility::Hidden
        };
    }
}

fn measure(
    mut bench: ResMut<Bench>,
    frames: Res<FrameCount>,
    mut fluid: ResMut<FluidParticles>,
    mut render: ResMut<SphRenderSettings>,
    mut views: Query<&mut FluidRender>,
    mut wall: Query<&mut Visibility, With<Wall>>,
    mut exit: MessageWriter<AppExit>,
) {
    let frame = frames.0;
    let Some(&run) = bench.runs.get(bench.next) else {
        return;
    };
    match (bench.setup_frame, bench.start) {
        (None, _) => {
            start_run(run, &mut fluid, &mut render, &mut views, &mut wall);
            bench.setup_frame = Some(frame);
        }
        (Some(f), None) if frame >= f + bench.warmup_frames => {
            bench.start = Some((Instant::now(), frame));
        }
        (Some(_), Some((t0, f0))) => {
            let elapsed = t0.elapsed().as_secs_f64();
            if elapsed >= bench.seconds {
                let n = frame - f0;
                let fps = n as f64 / elapsed;
                println!(
                    "{{\"particles\": {}, \"mode\": \"{}\", \"frames\": {n}, \"seconds\": {elapsed:.3}, \"fps\": {fps:.3}}}",
                    fluid.len(),
                    run.mode.name(),
                );
                bench.results.push((run, fps));
                bench.next += 1;
                bench.setup_frame = None;
                bench.start = None;
                if bench.next == bench.runs.len() {
                    print_table(&bench.results);
                    exit.write(AppExit::Success);
                }
            }
        }
        _ => {}
    }
}

/// The sweep's table: fps per mode, and each mode's frame time over the hidden frame's.
fn print_table(results: &[(Run, f64)]) {
    if results.len() < 2 {
        return;
    }
    let mut sizes: Vec<usize> = results.iter().map(|(r, _)| r.particles).collect();
    sizes.dedup();
    let fps = |n: usize, m: Mode| {
        results
            .iter()
            .find(|(r, _)| r.particles == n && r.mode == m)
            .map(|&(_, f)| f)
    };
    println!(
        "| particles | particles fps | surface fps | occluded fps | hidden fps | particles / hidden frame | surface / hidden frame | occluded / hidden frame | surface / particles frame |"
    );
    println!("| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |");
    for n in sizes {
        let (p, s, o, h) = (
            fps(n, Mode::Particles),
            fps(n, Mode::Surface),
            fps(n, Mode::Occluded),
            fps(n, Mode::Hidden),
        );
        let cell = |v: Option<f64>| v.map_or("–".into(), |v| format!("{v:.2}"));
        let ratio = |a: Option<f64>, b: Option<f64>| match (a, b) {
            // frame time a / frame time b = fps b / fps a
            (Some(a), Some(b)) if a > 0.0 => format!("{:.2}×", b / a),
            _ => "–".into(),
        };
        println!(
            "| {n} | {} | {} | {} | {} | {} | {} | {} | {} |",
            cell(p),
            cell(s),
            cell(o),
            cell(h),
            ratio(p, h),
            ratio(s, h),
            ratio(o, h),
            ratio(s, p)
        );
    }
}
