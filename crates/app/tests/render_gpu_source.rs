//! The renderers on the GPU backend, headless on whatever adapter wgpu finds (Mesa lavapipe in
//! CI): the per-particle data of both modes comes from the GPU world's own buffers (the
//! render world's `ParticleSource` holds the very buffers of `GpuWorld::position_buffer` and
//! `velocity_buffer`, and the draw has the GPU world's count), the pictures equal those the
//! CPU path draws of the same particles (brought back from the device), while the one-step-old
//! read-back gameplay sees draws a visibly different picture; and when the GPU world falls
//! back to the CPU the CPU path draws on.
//!
//! Pipelined rendering is left out so that the test can read the render world between frames
//! (the app's render world runs on its own thread otherwise); the fill is the same.

use bevy::asset::RenderAssetUsages;
use bevy::camera::RenderTarget;
use bevy::prelude::*;
use bevy::render::{
    RenderApp, RenderPlugin,
    pipelined_rendering::PipelinedRenderingPlugin,
    render_resource::{Extent3d, PollType, TextureDimension, TextureFormat, TextureUsages},
    renderer::RenderDevice,
    view::screenshot::{Screenshot, ScreenshotCaptured},
};
use bevy::time::TimeUpdateStrategy;
use bevy::window::ExitCondition;
use bevy::winit::WinitPlugin;
use bevy_sph::prelude::*;
use bevy_sph::render::{DrawnParticles, ParticleInstances, ParticleSource};
use bevy_sph::{Backend, ViscosityModel};
use std::sync::{Arc, Mutex};
use std::time::Duration;

const W: u32 = 160;
const H: u32 = 120;
const R: f32 = 0.01;
/// Particles per side of the block (spacing 2r).
const SIDE: usize = 8;
const HZ: f64 = 60.0;
const CLEAR: Color = Color::srgb(0.85, 0.85, 0.85);

/// One GPU app at a time: the tests share the adapter (and two CPU cores on lavapipe).
static GPU: Mutex<()> = Mutex::new(());

/// True if `SPH_SKIP_GPU_TESTS=1` asks to skip (as the other GPU tests).
fn skip() -> bool {
    let skip = std::env::var("SPH_SKIP_GPU_TESTS").is_ok_and(|v| v == "1");
    if skip {
        eprintln!("SPH_SKIP_GPU_TESTS=1: GPU test skipped");
    }
    skip
}

/// RGBA8 (sRGB), row-major.
struct Picture(Vec<u8>);

impl Picture {
    fn pixels(&self) -> impl Iterator<Item = [u8; 4]> + '_ {
        self.0.chunks_exact(4).map(|p| [p[0], p[1], p[2], p[3]])
    }

    /// Pixels where some colour channel of `self` and `other` differs by more than `threshold`.
    fn differing(&self, other: &Picture, threshold: u8) -> usize {
        self.pixels()
            .zip(other.pixels())
            .filter(|(a, b)| (0..3).any(|c| a[c].abs_diff(b[c]) > threshold))
            .count()
    }

    /// Largest difference of any channel.
    fn max_difference(&self, other: &Picture) -> u8 {
        self.pixels()
            .zip(other.pixels())
            .flat_map(|(a, b)| (0..3).map(move |c| a[c].abs_diff(b[c])))
            .max()
            .unwrap_or(0)
    }

    /// Pixels that are not the background: the fluid.
    fn fluid_pixels(&self) -> usize {
        let bg = CLEAR.to_srgba().to_u8_array();
        self.pixels()
            .filter(|p| (0..3).any(|c| p[c].abs_diff(bg[c]) > 8))
            .count()
    }
}

/// A block of fluid expanding from the origin (each particle's speed grows with its distance
/// from the centre, so the speed colours vary) under gravity, on the GPU backend; camera 0
/// draws particles, camera 1 the surface.
struct Scene {
    app: App,
    targets: [Handle<Image>; 2],
}

impl Scene {
    fn new() -> Self {
        let mut app = App::new();
        app.add_plugins(
            DefaultPlugins
                .set(WindowPlugin {
                    primary_window: None,
                    exit_condition: ExitCondition::DontExit,
                    ..default()
                })
                .set(RenderPlugin {
                    synchronous_pipeline_compilation: true,
                    ..default()
                })
                .disable::<WinitPlugin>()
                .disable::<PipelinedRenderingPlugin>(),
        )
        // one fixed step per update
        .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f64(
            1.0 / HZ,
        )))
        .insert_resource(Time::<Fixed>::from_hz(HZ))
        .insert_resource(SphSettings {
            particle_radius: R,
            kinematic_viscosity: 1.0e-3,
            viscosity: ViscosityModel::Standard,
            backend: Backend::Gpu,
            max_particles: SIDE * SIDE * SIDE,
            ..default()
        })
        // what the GPU runs (the default game water declares surface tension)
        .insert_resource(SphEffects::none())
        .insert_resource(ClearColor(CLEAR))
        // speeds up to about 1.5 m/s: the colours span most of the ramp
        .insert_resource(SphRenderSettings {
            speed_range: 1.5,
            ..default()
        })
        .add_plugins(SphPlugins::default());
        app.finish();
        app.cleanup();
        let half = SIDE as f32 * R;
        let particles: Vec<(Vec3, Vec3)> = (0..SIDE * SIDE * SIDE)
            .map(|k| {
                let (i, j, l) = (k % SIDE, (k / SIDE) % SIDE, k / (SIDE * SIDE));
                let p = (Vec3::new(i as f32, j as f32, l as f32) + 0.5) * 2.0 * R - half;
                (p, p * 6.0)
            })
            .collect();
        let world = app.world_mut();
        world
            .resource_mut::<FluidParticles>()
            .world_mut()
            .add_particles(particles);
        let targets = [(); 2].map(|_| {
            let mut image = Image::new_uninit(
                Extent3d {
                    width: W,
                    height: H,
                    depth_or_array_layers: 1,
                },
                TextureDimension::D2,
                TextureFormat::Rgba8UnormSrgb,
                RenderAssetUsages::RENDER_WORLD,
            );
            image.texture_descriptor.usage |=
                TextureUsages::RENDER_ATTACHMENT | TextureUsages::COPY_SRC;
            world.resource_mut::<Assets<Image>>().add(image)
        });
        for (target, fluid) in targets
            .iter()
            .zip([FluidRender::particles(), FluidRender::surface()])
        {
            world.spawn((
                Camera3d::default(),
                fluid,
                RenderTarget::Image(target.clone().into()),
                Transform::from_xyz(0.0, 0.1, 0.6).looking_at(Vec3::new(0.0, -0.05, 0.0), Vec3::Y),
            ));
        }
        Self { app, targets }
    }

    fn update(&mut self) {
        self.app.update();
        self.app
            .world()
            .resource::<RenderDevice>()
            .wgpu_device()
            .poll(PollType::Wait {
                submission_index: None,
                timeout: None,
            })
            .expect("device poll");
    }

    fn run(&mut self, updates: usize) {
        for _ in 0..updates {
            self.update();
        }
    }

    fn fluid(&self) -> &FluidParticles {
        self.app.world().resource::<FluidParticles>()
    }

    fn fluid_mut(&mut self) -> Mut<'_, FluidParticles> {
        self.app.world_mut().resource_mut::<FluidParticles>()
    }

    /// The render world's particle source and the instances of its last draw.
    fn rendered(&self) -> (ParticleSource, u32) {
        let world = self.app.sub_app(RenderApp).world();
        (
            world.resource::<ParticleSource>().clone(),
            world.resource::<DrawnParticles>().instances,
        )
    }

    /// Camera `index`'s next picture.
    fn picture(&mut self, index: usize, name: &str) -> Picture {
        let slot: Arc<Mutex<Option<Vec<u8>>>> = Arc::default();
        let out = slot.clone();
        let name = format!("render_gpu_source_{name}_{index}.png");
        self.app
            .world_mut()
            .spawn(Screenshot::image(self.targets[index].clone()))
            .observe(move |shot: On<ScreenshotCaptured>| {
                *out.lock().unwrap() = shot.image.data.clone();
                // BEVY_SPH_TEST_PICTURES=DIR keeps the pictures, to look at
                if let Some(dir) = std::env::var_os("BEVY_SPH_TEST_PICTURES")
                    && let Ok(picture) = shot.image.clone().try_into_dynamic()
                {
                    let _ = picture
                        .to_rgb8()
                        .save(std::path::Path::new(&dir).join(&name));
                }
            });
        for _ in 0..10 {
            self.update();
            if let Some(rgba) = slot.lock().unwrap().take() {
                assert_eq!(rgba.len(), (W * H * 4) as usize, "an RGBA8 picture");
                return Picture(rgba);
            }
        }
        panic!("no screenshot after 10 frames");
    }
}

#[test]
fn the_gpu_backend_draws_the_simulation_buffers_as_the_cpu_path_draws_the_same_particles() {
    let _gpu = GPU.lock().unwrap_or_else(|e| e.into_inner());
    if skip() {
        return;
    }
    let mut scene = Scene::new();
    scene.run(8);
    let f = scene.fluid();
    assert_eq!(
        f.backend().choice.backend,
        Backend::Gpu,
        "{}",
        f.backend().choice
    );
    // a paused clock keeps the GPU world and its buffers as they are
    scene.app.world_mut().resource_mut::<Time<Sph>>().pause();
    scene.run(2);
    let f = scene.fluid();
    let gpu = f.gpu_world().expect("on the GPU");
    let n = gpu.len();
    assert!(n > 0);
    let (source, drawn) = scene.rendered();
    match &source {
        ParticleSource::Gpu {
            positions,
            velocities,
            count,
            step,
        } => {
            assert_eq!(positions, gpu.position_buffer(), "the simulation's buffer");
            assert_eq!(velocities, gpu.velocity_buffer(), "the simulation's buffer");
            assert_eq!(*count, n, "the GPU world's count");
            assert_eq!(*step, gpu.step_count(), "the current step");
        }
        other => panic!("the source is {other:?}, not the GPU world's buffers"),
    }
    assert_eq!(drawn as usize, n, "drawn instances");
    assert!(
        scene
            .app
            .world()
            .resource::<ParticleInstances>()
            .0
            .is_empty(),
        "nothing is built on the CPU"
    );
    // gameplay's read-back is one fixed step old (its substeps behind): a renderer that drew
    // it would show the particles one fixed step earlier (drawn below, it differs)
    assert!(f.readback_step() < gpu.step_count());
    let stale: Vec<(Vec3, Vec3)> = f
        .positions()
        .iter()
        .copied()
        .zip(f.velocities().iter().copied())
        .collect();
    let on_gpu = [0, 1].map(|i| scene.picture(i, "gpu"));

    // the same particles on the CPU path: brought back from the device (same order)
    scene.fluid_mut().world_mut();
    assert!(scene.fluid().gpu_world().is_none());
    let on_cpu = [0, 1].map(|i| scene.picture(i, "cpu"));
    let (source, drawn) = scene.rendered();
    assert_eq!(source, ParticleSource::Cpu { count: n });
    assert_eq!(drawn as usize, n);
    for (mode, (g, c)) in ["particles", "surface"]
        .iter()
        .zip(on_gpu.iter().zip(&on_cpu))
    {
        let (fluid, differing, max) = (g.fluid_pixels(), g.differing(c, 2), g.max_difference(c));
        eprintln!(
            "{mode}: {fluid} px of fluid; GPU against CPU path: {differing} px differ by > 2, \
             max difference {max}"
        );
        assert!(fluid > 1000, "{mode}: the fluid is drawn ({fluid} px)");
        assert!(
            differing <= 2,
            "{mode}: the GPU source's picture is the CPU path's ({differing} px differ)"
        );
    }

    // the one-step-old read-back, drawn on the CPU path: another picture
    {
        let mut f = scene.fluid_mut();
        f.clear_fluid();
        f.world_mut().add_particles(stale);
    }
    let old = scene.picture(0, "readback");
    let differing = old.differing(&on_gpu[0], 2);
    eprintln!("the read-back one step old: {differing} px differ from the GPU source's picture");
    assert!(differing > 500, "{differing} px");
}

/// A program's own force, which the GPU backend does not run.
struct Updraft;

impl bevy_sph::core::effects::custom::CustomForce for Updraft {
    fn name(&self) -> &str {
        "updraft"
    }
    fn accelerate(
        &mut self,
        _state: &bevy_sph::core::effects::custom::ForceState<'_>,
        acceleration: &mut [Vec3],
    ) {
        for a in acceleration {
            a.y += 1.0;
        }
    }
}

#[test]
fn when_the_gpu_world_falls_back_to_the_cpu_the_cpu_path_draws_on() {
    let _gpu = GPU.lock().unwrap_or_else(|e| e.into_inner());
    if skip() {
        return;
    }
    let mut scene = Scene::new();
    scene.run(4);
    let n = scene.fluid().len();
    let (source, drawn) = scene.rendered();
    assert!(
        matches!(source, ParticleSource::Gpu { count, .. } if count == n),
        "{source:?}"
    );
    assert_eq!(drawn as usize, n);
    // a force the GPU cannot run (a program's own, on the CPU): the fluid goes back to the
    // CPU with every particle, and so does the renderer's source
    scene
        .fluid_mut()
        .world_mut()
        .add_custom_force(Updraft)
        .unwrap();
    scene.run(3);
    let f = scene.fluid();
    assert!(
        f.backend_error().is_some_and(|e| e.contains("updraft")),
        "{:?}",
        f.backend_error()
    );
    assert_eq!(f.backend().choice.backend, Backend::Cpu);
    assert!(f.gpu_world().is_none());
    assert_eq!(f.len(), n, "no particle lost");
    let (source, drawn) = scene.rendered();
    assert_eq!(source, ParticleSource::Cpu { count: n });
    assert_eq!(drawn as usize, n);
    let picture = scene.picture(0, "fallback");
    let fluid = picture.fluid_pixels();
    assert!(fluid > 1000, "the fluid is drawn ({fluid} px)");
}
