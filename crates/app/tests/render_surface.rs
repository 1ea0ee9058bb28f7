//! The fluid's rendering, headless on whatever adapter wgpu finds (Mesa lavapipe in CI):
//! a resting block of water drawn as a surface is one continuous region on the picture, an
//! opaque box in front of it hides it, a thin stream of spaced particles is one thread
//! without gaps and with a clean outline, a camera's environment map is what the water
//! reflects at grazing angles, particles mode still draws, and a camera without
//! [`FluidRender`] renders exactly as if the fluid were not there and is not modified.
//!
//! Every test renders to an image (no window) and compares pictures of the same scene with the
//! fluid drawn and hidden (`SphRenderSettings::visible`): the pixels that differ are the water.

use bevy::asset::RenderAssetUsages;
use bevy::camera::RenderTarget;
use bevy::prelude::*;
use bevy::render::{
    RenderPlugin,
    render_resource::{Extent3d, PollType, TextureDimension, TextureFormat, TextureUsages},
    renderer::RenderDevice,
    view::{
        NoIndirectDrawing,
        screenshot::{Screenshot, ScreenshotCaptured},
    },
};
use bevy::window::ExitCondition;
use bevy::winit::WinitPlugin;
use bevy_sph::prelude::*;
use std::sync::{Arc, Mutex};

const W: u32 = 320;
const H: u32 = 240;
/// Particles per side of the block (spacing 2r = 2 cm).
const SIDE: usize = 10;
const SPACING: f32 = 0.02;
/// The background, bright so that absorption shows.
const CLEAR: Color = Color::srgb(0.85, 0.85, 0.85);

/// One GPU app at a time: the tests share the adapter (and two CPU cores on lavapipe).
static GPU: Mutex<()> = Mutex::new(());

/// A picture: RGBA8 (sRGB), row-major.
struct Picture {
    rgba: Vec<u8>,
}

impl Picture {
    fn pixel(&self, x: u32, y: u32) -> [u8; 4] {
        let i = ((y * W + x) * 4) as usize;
        [
            self.rgba[i],
            self.rgba[i + 1],
            self.rgba[i + 2],
            self.rgba[i + 3],
        ]
    }

    /// Pixels where `self` and `other` differ by more than `threshold` in some channel.
    fn differs(&self, other: &Picture, threshold: u8) -> Vec<bool> {
        (0..H)
            .flat_map(|y| (0..W).map(move |x| (x, y)))
            .map(|(x, y)| {
                let (a, b) = (self.pixel(x, y), other.pixel(x, y));
                (0..3).any(|c| a[c].abs_diff(b[c]) > threshold)
            })
            .collect()
    }
}

struct Scene {
    app: App,
    targets: Vec<Handle<Image>>,
}

/// What a test scene holds besides the floor, the light and the cameras.
#[derive(Clone, Copy, PartialEq)]
enum Fluid {
    /// A resting SIDE³ block at the origin.
    Block,
    /// The block with every particle moved by up to ±0.3 r on each axis (deterministic), as
    /// the particles of a fluid at rest sit: a surface that is bumpy at the particle scale.
    JitteredBlock,
    /// A thin stream: one particle after another along a slanted line, spaced 1.45
    /// diameters (the 1.3 r splats leave a gap between neighbours), each a little off the
    /// line (deterministic), as water falling from a spout is.
    Stream,
}

/// Particles of the stream.
const STREAM: usize = 40;

fn fluid_positions(fluid: Fluid) -> Vec<Vec3> {
    let half = SIDE as f32 * SPACING / 2.0;
    match fluid {
        Fluid::Block => (0..SIDE * SIDE * SIDE)
            .map(|k| {
                let (i, j, l) = (k % SIDE, (k / SIDE) % SIDE, k / (SIDE * SIDE));
                (Vec3::new(i as f32, j as f32, l as f32) + 0.5) * SPACING - half
            })
            .collect(),
        Fluid::JitteredBlock => fluid_positions(Fluid::Block)
            .into_iter()
            .enumerate()
            .map(|(k, p)| {
                let hash = |salt: usize| ((k * 2654435761 + salt * 40503) % 1000) as f32 / 999.0;
                let jitter = Vec3::new(hash(1), hash(2), hash(3)) - 0.5;
                p + jitter * 0.6 * SPACING / 2.0
            })
            .collect(),
        Fluid::Stream => {
            let along = Vec3::new(0.35, 1.0, 0.0).normalize();
            let side = Vec3::new(1.0, -0.35, 0.0).normalize();
            (0..STREAM)
                .map(|k| {
                    let t = (k as f32 - STREAM as f32 / 2.0) * SPACING * 1.45;
                    // a deterministic wobble of ±0.3 r across the line
                    let wobble = ((k * 7919) % 13) as f32 / 12.0 - 0.5;
                    along * t + side * wobble * 0.6 * SPACING / 2.0
                })
                .collect()
        }
    }
}

/// A camera of a test scene.
#[derive(Clone, Default)]
struct View {
    /// The `FluidRender` on it, if any.
    fluid: Option<FluidRender>,
    /// An environment map of uniform radiance this colour (linear, times the default
    /// exposure's inverse: it reads as this colour on the picture).
    environment: Option<LinearRgba>,
}

impl View {
    fn fluid(fluid: FluidRender) -> Self {
        Self {
            fluid: Some(fluid),
            environment: None,
        }
    }
}

fn target_image(images: &mut Assets<Image>) -> Handle<Image> {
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
    image.texture_descriptor.usage |= TextureUsages::RENDER_ATTACHMENT | TextureUsages::COPY_SRC;
    images.add(image)
}

impl Scene {
    /// A paused fluid block of SIDE³ particles at the origin, a floor, a light, and one camera
    /// per entry of `cameras` (each `Some` puts that `FluidRender` on it), all looking at the
    /// block. `box_in_front` adds an opaque box between the cameras and the block.
    fn new(cameras: &[Option<FluidRender>], box_in_front: bool) -> Self {
        let views: Vec<View> = cameras
            .iter()
            .map(|fluid| View {
                fluid: fluid.clone(),
                environment: None,
            })
            .collect();
        Self::with(Fluid::Block, &views, box_in_front, false)
    }

    /// As [`Scene::new`], with `fluid`, cameras described by `views`, and the floor unlit
    /// when `unlit_floor` (so that an environment map lights nothing but what the water
    /// reflects).
    fn with(fluid: Fluid, views: &[View], box_in_front: bool, unlit_floor: bool) -> Self {
        let positions = fluid_positions(fluid);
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
                .disable::<WinitPlugin>(),
        )
        .insert_resource(SphSettings {
            particle_radius: SPACING / 2.0,
            max_particles: positions.len(),
            ..default()
        })
        .insert_resource(ClearColor(CLEAR))
        .add_plugins(SphPlugins::default());
        app.finish();
        app.cleanup();
        app.world_mut().resource_mut::<Time<Sph>>().pause();

        let world = app.world_mut();
        let half = SIDE as f32 * SPACING / 2.0;
        world
            .resource_mut::<FluidParticles>()
            .world_mut()
            .add_particles(positions.iter().map(|&p| (p, Vec3::ZERO)));
        let (floor, wall) = {
            let mut meshes = world.resource_mut::<Assets<Mesh>>();
            (
                meshes.add(Cuboid::new(1.0, 0.02, 1.0)),
                meshes.add(Cuboid::new(0.05, 0.05, 0.02)),
            )
        };
        let (floor_material, box_material) = {
            let mut materials = world.resource_mut::<Assets<StandardMaterial>>();
            (
                materials.add(StandardMaterial {
                    base_color: Color::srgb(0.35, 0.3, 0.25),
                    unlit: unlit_floor,
                    ..default()
                }),
                materials.add(StandardMaterial {
                    base_color: Color::srgb(0.8, 0.1, 0.1),
                    unlit: true,
                    ..default()
                }),
            )
        };
        world.spawn((
            Mesh3d(floor),
            MeshMaterial3d(floor_material),
            Transform::from_xyz(0.0, -half - 0.011, 0.0),
        ));
        world.spawn((
            DirectionalLight::default(),
            Transform::from_xyz(1.0, 3.0, 2.0).looking_at(Vec3::ZERO, Vec3::Y),
        ));
        let eye = Vec3::new(0.0, 0.25, 0.55);
        if box_in_front {
            // a small box between the eye and the block, hiding its middle
            let at = eye * 0.5;
            world.spawn((
                Mesh3d(wall),
                MeshMaterial3d(box_material),
                Transform::from_translation(at).looking_at(eye, Vec3::Y),
            ));
        }
        let mut targets = Vec::new();
        for view in views {
            let target = target_image(&mut world.resource_mut::<Assets<Image>>());
            let environment = view.environment.map(|c| {
                let mut env = EnvironmentMapLight::solid_color(
                    &mut world.resource_mut::<Assets<Image>>(),
                    Color::from(c),
                );
                // the default exposure (EV100 9.7) divides by 2^9.7 · 1.2
                env.intensity = 2f32.powf(9.7) * 1.2;
                env
            });
            let mut camera = world.spawn((
                Camera3d::default(),
                RenderTarget::Image(target.clone().into()),
                Transform::from_translation(eye).looking_at(Vec3::ZERO, Vec3::Y),
            ));
            if let Some(f) = &view.fluid {
                camera.insert(f.clone());
            }
            if let Some(env) = environment {
                camera.insert(env);
            }
            targets.push(target);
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

    /// Renders a few frames and returns camera `index`'s picture, with the fluid drawn or not.
    fn picture(&mut self, index: usize, fluid_visible: bool) -> Picture {
        self.app
            .world_mut()
            .resource_mut::<SphRenderSettings>()
            .visible = fluid_visible;
        for _ in 0..3 {
            self.update();
        }
        let slot: Arc<Mutex<Option<Vec<u8>>>> = Arc::default();
        let out = slot.clone();
        self.app
            .world_mut()
            .spawn(Screenshot::image(self.targets[index].clone()))
            .observe(move |shot: On<ScreenshotCaptured>| {
                *out.lock().unwrap() = shot.image.data.clone();
                // BEVY_SPH_TEST_PICTURES=DIR keeps the pictures, to look at
                if let Some(dir) = std::env::var_os("BEVY_SPH_TEST_PICTURES")
                    && let Ok(picture) = shot.image.clone().try_into_dynamic()
                {
                    let name = format!(
                        "{}_{index}_{}.png",
                        std::thread::current()
                            .name()
                            .unwrap_or("test")
                            .replace("::", "_"),
                        if fluid_visible { "water" } else { "dry" }
                    );
                    let _ = picture
                        .to_rgb8()
                        .save(std::path::Path::new(&dir).join(name));
                }
            });
        for _ in 0..10 {
            self.update();
            if let Some(rgba) = slot.lock().unwrap().take() {
                assert_eq!(rgba.len(), (W * H * 4) as usize, "an RGBA8 picture");
                return Picture { rgba };
            }
        }
        panic!("no screenshot after 10 frames");
    }
}

/// Pixels of `mask` not reachable from the border through unmasked pixels: holes.
fn holes(mask: &[bool]) -> usize {
    let mut outside = vec![false; mask.len()];
    let mut stack: Vec<(u32, u32)> = Vec::new();
    for x in 0..W {
        stack.push((x, 0));
        stack.push((x, H - 1));
    }
    for y in 0..H {
        stack.push((0, y));
        stack.push((W - 1, y));
    }
    while let Some((x, y)) = stack.pop() {
        let i = (y * W + x) as usize;
        if mask[i] || outside[i] {
            continue;
        }
        outside[i] = true;
        if x > 0 {
            stack.push((x - 1, y));
        }
        if x + 1 < W {
            stack.push((x + 1, y));
        }
        if y > 0 {
            stack.push((x, y - 1));
        }
        if y + 1 < H {
            stack.push((x, y + 1));
        }
    }
    mask.iter()
        .zip(&outside)
        .filter(|&(&m, &o)| !m && !o)
        .count()
}

fn count(mask: &[bool]) -> usize {
    mask.iter().filter(|&&m| m).count()
}

/// Connected regions of `mask` (8-neighbours).
fn regions(mask: &[bool]) -> usize {
    let mut seen = vec![false; mask.len()];
    let mut n = 0;
    for start in 0..mask.len() {
        if !mask[start] || seen[start] {
            continue;
        }
        n += 1;
        let mut stack = vec![start];
        seen[start] = true;
        while let Some(i) = stack.pop() {
            let (x, y) = ((i as u32 % W) as i64, (i as u32 / W) as i64);
            for (dx, dy) in (-1..=1).flat_map(|dx| (-1..=1).map(move |dy| (dx, dy))) {
                let (nx, ny) = (x + dx, y + dy);
                if nx < 0 || ny < 0 || nx >= W as i64 || ny >= H as i64 {
                    continue;
                }
                let j = (ny * W as i64 + nx) as usize;
                if mask[j] && !seen[j] {
                    seen[j] = true;
                    stack.push(j);
                }
            }
        }
    }
    n
}

/// Whether the square of half-width `k` around pixel `i` is all `value` in `mask`.
fn all_around(mask: &[bool], i: usize, k: i64, value: bool) -> bool {
    let (x, y) = ((i as u32 % W) as i64, (i as u32 / W) as i64);
    (-k..=k).all(|dy| {
        (-k..=k).all(|dx| {
            let (nx, ny) = (x + dx, y + dy);
            let inside = nx >= 0 && ny >= 0 && nx < W as i64 && ny < H as i64;
            let m = inside && mask[(ny * W as i64 + nx) as usize];
            m == value
        })
    })
}

/// Water pixels brighter than each of their 8 neighbours by more than 25 (of 255, mean of
/// r, g, b): single-pixel glints of a noisy normal, along a silhouette or inside.
fn speckles(picture: &Picture, mask: &[bool]) -> usize {
    let luma = |x: u32, y: u32| {
        let p = picture.pixel(x, y);
        (p[0] as f32 + p[1] as f32 + p[2] as f32) / 3.0
    };
    (1..H - 1)
        .flat_map(|y| (1..W - 1).map(move |x| (x, y)))
        .filter(|&(x, y)| {
            mask[(y * W + x) as usize]
                && (-1i32..=1)
                    .flat_map(|dy| (-1i32..=1).map(move |dx| (dx, dy)))
                    .filter(|&d| d != (0, 0))
                    .all(|(dx, dy)| {
                        luma(x, y) > luma((x as i32 + dx) as u32, (y as i32 + dy) as u32) + 25.0
                    })
        })
        .count()
}

/// Ragged pixels of a silhouette: those that a morphological opening then closing with a
/// 5 × 5 square changes (spurs and single pixels sticking out, notches and pinholes going
/// in). A clean outline at the scale of a few pixels has none; a frayed one, many.
fn ragged(mask: &[bool]) -> usize {
    let erode =
        |m: &[bool]| -> Vec<bool> { (0..m.len()).map(|i| all_around(m, i, 2, true)).collect() };
    let dilate =
        |m: &[bool]| -> Vec<bool> { (0..m.len()).map(|i| !all_around(m, i, 2, false)).collect() };
    let opened = dilate(&erode(mask));
    let closed = erode(&dilate(&opened));
    mask.iter().zip(&closed).filter(|(a, b)| a != b).count()
}

#[test]
fn a_resting_block_drawn_as_surface_is_one_region_without_holes() {
    let _gpu = GPU.lock().unwrap_or_else(|e| e.into_inner());
    let mut scene = Scene::new(&[Some(FluidRender::surface())], false);
    let water = scene.picture(0, true);
    let dry = scene.picture(0, false);
    let mask = water.differs(&dry, 6);
    let area = count(&mask);
    // the block is 0.2 m across at ~0.6 m: well over a thousand pixels
    assert!(area > 3000, "the water covers {area} px");
    let inside = holes(&mask);
    assert_eq!(
        inside, 0,
        "{inside} px of holes inside the water's silhouette"
    );
    let (frayed, glints) = (ragged(&mask), speckles(&water, &mask));
    eprintln!("block: {area} px, {frayed} ragged px, {glints} speckles");
    assert!(glints <= 10, "{glints} isolated bright pixels on the block");
    // deep water absorbs red first: the middle of the block is bluish
    let centre = water.pixel(W / 2, H / 2);
    assert!(
        centre[2] > centre[0],
        "centre pixel {centre:?} is not bluish"
    );
}

#[test]
fn an_opaque_box_in_front_hides_the_surface() {
    let _gpu = GPU.lock().unwrap_or_else(|e| e.into_inner());
    let mut scene = Scene::new(&[Some(FluidRender::surface())], true);
    let water = scene.picture(0, true);
    let dry = scene.picture(0, false);
    let mask = water.differs(&dry, 2);
    // the box is the unlit red of the dry picture
    let is_box = |x, y| {
        let p = dry.pixel(x, y);
        p[0] > 150 && p[1] < 60 && p[2] < 60
    };
    let (mut box_px, mut over_box, mut around) = (0, 0, 0);
    for y in 0..H {
        for x in 0..W {
            let on_box = is_box(x, y);
            let wet = mask[(y * W + x) as usize];
            box_px += usize::from(on_box);
            over_box += usize::from(on_box && wet);
            around += usize::from(!on_box && wet);
        }
    }
    assert!(box_px > 1000, "the box covers {box_px} px");
    assert_eq!(
        over_box, 0,
        "{over_box} px of water drawn over the box in front of it"
    );
    assert!(around > 3000, "the water around the box covers {around} px");
}

#[test]
fn a_bumpy_block_is_drawn_with_a_smooth_surface() {
    let _gpu = GPU.lock().unwrap_or_else(|e| e.into_inner());
    let mut scene = Scene::with(
        Fluid::JitteredBlock,
        &[View::fluid(FluidRender::surface())],
        false,
        false,
    );
    let water = scene.picture(0, true);
    let dry = scene.picture(0, false);
    let mask = water.differs(&dry, 6);
    let glints = speckles(&water, &mask);
    eprintln!("bumpy block: {} px, {glints} speckles", count(&mask));
    assert!(
        glints <= 10,
        "{glints} isolated bright pixels on the bumpy block"
    );
}

#[test]
fn a_thin_stream_is_one_thread_with_a_clean_outline() {
    let _gpu = GPU.lock().unwrap_or_else(|e| e.into_inner());
    let mut scene = Scene::with(
        Fluid::Stream,
        &[View::fluid(FluidRender::surface())],
        false,
        false,
    );
    let water = scene.picture(0, true);
    let dry = scene.picture(0, false);
    let mask = water.differs(&dry, 6);
    let (area, pieces, frayed) = (count(&mask), regions(&mask), ragged(&mask));
    let glints = speckles(&water, &mask);
    eprintln!("stream: {area} px, {pieces} regions, {frayed} ragged px, {glints} speckles");
    // 40 spheres of 2.6 cm, 1.45 diameters apart: about 1.1 m of thread, ~10 px wide
    assert!(area > 1500, "the stream covers {area} px");
    assert_eq!(pieces, 1, "the stream falls apart into {pieces} pieces");
    assert_eq!(holes(&mask), 0, "holes inside the stream");
    assert!(
        frayed * 20 < area,
        "{frayed} ragged px on a stream of {area} px"
    );
    assert!(glints <= 4, "{glints} isolated bright pixels on the stream");
}

#[test]
fn the_water_reflects_the_cameras_environment_map_at_grazing_angles() {
    let _gpu = GPU.lock().unwrap_or_else(|e| e.into_inner());
    // a red environment on one camera, none on the other (the sky); the same view
    let red = LinearRgba::rgb(1.0, 0.0, 0.0);
    let mut scene = Scene::with(
        Fluid::Block,
        &[
            View {
                fluid: Some(FluidRender::surface()),
                environment: Some(red),
            },
            View::fluid(FluidRender::surface()),
        ],
        false,
        true,
    );
    let env_water = scene.picture(0, true);
    let env_dry = scene.picture(0, false);
    let sky_water = scene.picture(1, true);
    let sky_dry = scene.picture(1, false);
    // with an unlit floor the environment map changes nothing but the water
    assert_eq!(count(&env_dry.differs(&sky_dry, 0)), 0);
    let mask = sky_water.differs(&sky_dry, 6);
    // the block's top face is seen at ~75° from its normal (Schlick: F ≈ 0.24), its front
    // face at ~30° (F ≈ 0.02): the upper fifth of the water's rows and its lower half
    let rows: Vec<u32> = (0..H)
        .filter(|&y| (0..W).any(|x| mask[(y * W + x) as usize]))
        .collect();
    let (top, bottom) = (rows[0] as f32, *rows.last().unwrap() as f32);
    let span = bottom - top;
    let (mut grazing, mut facing) = ((0.0, 0usize), (0.0, 0usize));
    for i in (0..mask.len()).filter(|&i| mask[i] && all_around(&mask, i, 4, true)) {
        let (x, y) = (i as u32 % W, i as u32 / W);
        let (a, b) = (env_water.pixel(x, y), sky_water.pixel(x, y));
        // how much redder the environment camera's water is (linear light): red up, green
        // and blue down
        let lin = |v: u8| Color::srgb_u8(v, v, v).to_linear().red;
        let redder = (lin(a[0]) - lin(b[0])) + (lin(b[1]) - lin(a[1])) + (lin(b[2]) - lin(a[2]));
        let t = (y as f32 - top) / span;
        if t < 0.2 {
            grazing = (grazing.0 + redder, grazing.1 + 1);
        } else if t > 0.5 {
            facing = (facing.0 + redder, facing.1 + 1);
        }
    }
    assert!(grazing.1 > 300 && facing.1 > 1000, "{grazing:?} {facing:?}");
    let (grazing, facing) = (grazing.0 / grazing.1 as f32, facing.0 / facing.1 as f32);
    eprintln!("redder by {grazing:.3} on the top face, {facing:.3} on the front (0–3)");
    assert!(
        grazing > 0.2,
        "the top face reflects the red environment by only {grazing:.3}"
    );
    assert!(
        grazing > 3.0 * facing.max(0.01),
        "the top face ({grazing:.3}) reflects no more than 3× the front ({facing:.3})"
    );
}

#[test]
fn particles_mode_still_draws() {
    let _gpu = GPU.lock().unwrap_or_else(|e| e.into_inner());
    let mut scene = Scene::new(&[Some(FluidRender::particles())], false);
    let water = scene.picture(0, true);
    let dry = scene.picture(0, false);
    let area = count(&water.differs(&dry, 6));
    assert!(area > 3000, "the particles cover {area} px");
}

#[test]
fn a_camera_without_the_component_is_untouched() {
    let _gpu = GPU.lock().unwrap_or_else(|e| e.into_inner());
    let mut scene = Scene::new(&[Some(FluidRender::surface()), None], false);
    // the fluid camera draws water; the other one, beside it, none
    let with = scene.picture(0, true);
    let with_dry = scene.picture(0, false);
    assert!(count(&with.differs(&with_dry, 6)) > 3000);
    let plain = scene.picture(1, true);
    let plain_dry = scene.picture(1, false);
    let changed = count(&plain.differs(&plain_dry, 0));
    assert_eq!(
        changed, 0,
        "{changed} px changed on the camera without FluidRender"
    );
    // and the plugin added nothing to it, nor changed its depth usages
    let world = scene.app.world_mut();
    let mut cameras =
        world.query::<(Entity, &Camera3d, Has<FluidRender>, Has<NoIndirectDrawing>)>();
    let plain: Vec<_> = cameras
        .iter(world)
        .filter(|(_, _, fluid, _)| !fluid)
        .collect();
    assert_eq!(plain.len(), 1);
    let (_, camera, _, no_indirect) = plain[0];
    assert!(
        !no_indirect,
        "the plugin marked a camera it was not asked to"
    );
    assert_eq!(
        TextureUsages::from(camera.depth_texture_usages),
        TextureUsages::from(Camera3d::default().depth_texture_usages)
    );
}
