//! The fluid's rendering, headless on whatever adapter wgpu finds (Mesa lavapipe in CI):
//! a resting block of water drawn as a surface is one continuous region on the picture, an
//! opaque box in front of it hides it, particles mode still draws, and a camera without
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
            max_particles: SIDE * SIDE * SIDE,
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
            .add_particles((0..SIDE * SIDE * SIDE).map(|k| {
                let (i, j, l) = (k % SIDE, (k / SIDE) % SIDE, k / (SIDE * SIDE));
                let p = (Vec3::new(i as f32, j as f32, l as f32) + 0.5) * SPACING - half;
                (p, Vec3::ZERO)
            }));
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
                materials.add(Color::srgb(0.35, 0.3, 0.25)),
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
        for fluid in cameras {
            let target = target_image(&mut world.resource_mut::<Assets<Image>>());
            let mut camera = world.spawn((
                Camera3d::default(),
                RenderTarget::Image(target.clone().into()),
                Transform::from_translation(eye).looking_at(Vec3::ZERO, Vec3::Y),
            ));
            if let Some(f) = fluid {
                camera.insert(f.clone());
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
