//! [`SphRenderPlugin`]: the fluid drawn into the cameras that ask for it.
//!
//! A camera draws the fluid only when it carries a [`FluidRender`] component, which chooses
//! the mode:
//! - [`FluidRenderMode::Particles`]: every particle as a lit sphere impostor, coloured by
//!   speed, density or pressure ([`SphRenderSettings`]), for debugging;
//! - [`FluidRenderMode::Surface`]: a screen-space fluid surface (van der Laan, Green & Sainz
//!   2009) smoothed with a narrow-range filter (Truong & Yuksel 2018), shaded with Beer–Lambert
//!   absorption, Fresnel reflection and refraction ([`FluidSurface`]).
//!
//! A camera without [`FluidRender`] draws no fluid and is not touched in any way: the plugin
//! adds no component to it, and no pass of the plugin runs for it.
//!
//! Both modes run as one system in Bevy's `Core3d` schedule, after the opaque pass and before
//! the transparent pass, so the cup and the teapot occlude the water and transparent objects
//! drawn later sort against the depth the water writes. Once the particle count has settled, a
//! frame allocates no buffer.
//!
//! # Where the particles come from
//!
//! Both modes draw from one instance buffer (position, radius and colour per particle,
//! [`ParticleInstance`]), filled once per frame from one of two sources ([`ParticleSource`], a
//! render-world resource that says which one this frame used):
//! - **CPU backend**: built on the CPU in `PostUpdate` from [`FluidParticles::positions`] and
//!   [`FluidParticles::velocities`] (and the densities and pressures of the CPU world), copied
//!   into the render world ([`ParticleInstances`]) and uploaded;
//! - **GPU backend** (while [`FluidParticles::gpu_world`] runs): filled on the device from the
//!   simulation's own buffers, [`GpuWorld::position_buffer`](sph_gpu::GpuWorld::position_buffer)
//!   and [`GpuWorld::velocity_buffer`](sph_gpu::GpuWorld::velocity_buffer), by one compute
//!   dispatch (`particles_fill.wgsl`) submitted in the extract schedule; the buffers' handles
//!   and the GPU world's particle count are all that is extracted, nothing is read back
//!   ([`ParticleInstances`] stays empty). The picture shows the particles at the end of the
//!   last fixed step, where gameplay's [`FluidParticles::positions`] (an asynchronous
//!   read-back) lag one fixed step behind. Colouring by speed is computed on the device;
//!   the density and pressure colours are those of a fluid at rest (ρ = ρ0, p = 0), as the
//!   read-back carries neither.
//!
//! When the GPU world stops (a fault, an unsupported effect, the switch set back to `cpu`),
//! the next frame is built on the CPU again from the particles the CPU world took over. The
//! first frame of a GPU world drawn before the fill's compute pipeline has compiled draws no
//! fluid. A GPU world with more particles than one storage binding of the device holds as
//! instances (32 bytes each: 4 Mi particles in WebGPU's default 128 MiB) is drawn from the
//! read-back instead, as before (logged once).

mod gpu_source;
mod surface;

use crate::fluid::FluidParticles;
use bevy::asset::embedded_asset;
use bevy::prelude::*;
use bevy::render::{
    Extract, ExtractSchedule, RenderApp,
    extract_component::{ExtractComponent, ExtractComponentPlugin},
    render_resource::{Buffer, BufferDescriptor, BufferUsages},
    renderer::{RenderDevice, RenderQueue},
    sync_component::SyncComponent,
};
use bytemuck::{Pod, Zeroable};
use gpu_source::{FillRequest, GpuFill};

/// What the particle colour shows.
#[derive(Reflect, Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ParticleColorMode {
    /// Speed, from 0 to `SphRenderSettings::speed_range`.
    #[default]
    Speed,
    /// Density deviation ρ/ρ0 − 1, over ±`density_range`.
    Density,
    /// Pressure, from 0 to `pressure_range`.
    Pressure,
}

/// What is drawn for every camera with a [`FluidRender`]: whether the fluid is drawn at all,
/// and the colouring of [`FluidRenderMode::Particles`].
#[derive(Resource, Reflect, Debug, Clone, PartialEq)]
#[reflect(Resource)]
pub struct SphRenderSettings {
    /// Draw the fluid at all (in either mode).
    pub visible: bool,
    /// What the particle colour shows (particles mode).
    pub color_mode: ParticleColorMode,
    /// Drawn radius as a multiple of the particle radius (particles mode).
    pub radius_scale: f32,
    /// Speed (m/s) at the top of the colour ramp.
    pub speed_range: f32,
    /// Density deviation (fraction) at either end of the ramp.
    pub density_range: f32,
    /// Pressure (Pa) at the top of the ramp.
    pub pressure_range: f32,
}

impl Default for SphRenderSettings {
    fn default() -> Self {
        Self {
            visible: true,
            color_mode: ParticleColorMode::Speed,
            radius_scale: 1.0,
            speed_range: 3.0,
            density_range: 0.02,
            pressure_range: 10_000.0,
        }
    }
}

/// How a camera draws the fluid. Put it on a `Camera3d` (as Bevy's post-process settings are
/// put on cameras): a camera without it draws no fluid and renders exactly as without the
/// plugin.
///
/// ```
/// # use bevy::prelude::*;
/// # use bevy_sph::render::{FluidRender, FluidRenderMode};
/// # fn spawn(mut commands: Commands) {
/// commands.spawn((Camera3d::default(), FluidRender::default()));
/// commands.spawn((Camera3d::default(), FluidRender::particles()));
/// # }
/// ```
///
/// The surface mode reads the camera's depth texture, so the plugin adds
/// `TEXTURE_BINDING` to the render-world copy of that camera's depth usages (the main-world
/// `Camera3d` is left as it is). It supports perspective and orthographic projections, MSAA
/// on or off, HDR or not: the water is written in the linear colour of the main pass, before
/// tonemapping and the other post-processing.
#[derive(Component, Reflect, Debug, Clone, PartialEq, Default)]
#[reflect(Component, Default, Debug, Clone, PartialEq)]
pub struct FluidRender {
    /// Particles or surface.
    pub mode: FluidRenderMode,
    /// The surface's settings (kept while the mode is particles, so that switching back
    /// restores them).
    pub surface: FluidSurface,
}

impl FluidRender {
    /// The surface, with the default [`FluidSurface`].
    pub fn surface() -> Self {
        Self::default()
    }

    /// The particles (debug colouring from [`SphRenderSettings`]).
    pub fn particles() -> Self {
        Self {
            mode: FluidRenderMode::Particles,
            ..default()
        }
    }
}

/// How a [`FluidRender`] camera draws the fluid.
#[derive(Reflect, Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FluidRenderMode {
    /// Every particle as a lit sphere, coloured as [`SphRenderSettings`] says.
    Particles,
    /// A continuous, smoothed, transparent water surface.
    #[default]
    Surface,
}

impl FluidRenderMode {
    /// The other mode.
    pub fn toggled(self) -> Self {
        match self {
            Self::Particles => Self::Surface,
            Self::Surface => Self::Particles,
        }
    }

    /// The mode's name, as the command line spells it.
    pub fn name(self) -> &'static str {
        match self {
            Self::Particles => "particles",
            Self::Surface => "surface",
        }
    }

    /// Parses `surface` or `particles` (case-insensitive).
    pub fn parse(s: &str) -> Option<Self> {
        match s.to_ascii_lowercase().as_str() {
            "surface" => Some(Self::Surface),
            "particles" | "particle" => Some(Self::Particles),
            _ => None,
        }
    }
}

/// The settings of the screen-space surface ([`FluidRenderMode::Surface`]).
#[derive(Reflect, Debug, Clone, PartialEq)]
#[reflect(Default, Debug, Clone, PartialEq)]
pub struct FluidSurface {
    /// Radius of the sphere splatted per particle, in particle radii.
    pub radius_scale: f32,
    /// World-space radius of the depth smoothing filter, in particle radii (projected to
    /// pixels at each pixel's depth, at most [`FluidSurface::MAX_FILTER_PIXELS`] pixels).
    pub smoothing_radius: f32,
    /// Separable (horizontal + vertical) smoothing passes; 0 leaves the spheres' depth as
    /// it is.
    pub smoothing_iterations: u32,
    /// Half-width of the narrow depth range of the filter, in particle radii: neighbours
    /// farther behind than this are ignored, nearer ones are clamped to it.
    pub depth_range: f32,
    /// The colour white light keeps after crossing `1 / thickness_scale` metres of water
    /// (Beer–Lambert absorption).
    pub absorption_color: Color,
    /// Multiplies the measured thickness (metres) before absorption: the larger, the darker
    /// a given depth of water.
    pub thickness_scale: f32,
    /// Screen-space shift of the refracted background per unit of normal tilt, as a
    /// fraction of the view height.
    pub refraction: f32,
    /// Sky colour reflected upwards (linear, display-referred like an unlit colour).
    pub sky_zenith: Color,
    /// Sky colour reflected at the horizon and below.
    pub sky_horizon: Color,
    /// Direction towards the sun, for the specular highlight (world space).
    pub sun_direction: Vec3,
    /// Strength of the specular highlight (0 turns it off).
    pub sun_intensity: f32,
}

impl FluidSurface {
    /// The largest filter radius in pixels, whatever the depth and the settings.
    pub const MAX_FILTER_PIXELS: u32 = 24;
}

impl Default for FluidSurface {
    fn default() -> Self {
        Self {
            radius_scale: 1.3,
            smoothing_radius: 3.0,
            smoothing_iterations: 3,
            depth_range: 2.5,
            absorption_color: Color::srgb(0.35, 0.68, 0.85),
            thickness_scale: 20.0,
            refraction: 0.015,
            sky_zenith: Color::srgb(0.55, 0.7, 0.9),
            sky_horizon: Color::srgb(0.9, 0.93, 0.96),
            sun_direction: Vec3::new(0.4, 1.0, 0.3),
            sun_intensity: 1.5,
        }
    }
}

impl SyncComponent for FluidRender {
    type Target = Self;
}

impl ExtractComponent for FluidRender {
    type QueryData = &'static FluidRender;
    type QueryFilter = With<Camera3d>;
    type Out = Self;

    fn extract_component(item: &FluidRender) -> Option<Self> {
        Some(item.clone())
    }
}

/// Draws the fluid of [`FluidParticles`] into every camera with a [`FluidRender`].
#[derive(Default)]
pub struct SphRenderPlugin;

/// One particle as the GPU sees it.
#[derive(Clone, Copy, Pod, Zeroable, Debug, PartialEq)]
#[repr(C)]
pub struct ParticleInstance {
    /// World position.
    pub position: Vec3,
    /// Particle radius (the modes scale it).
    pub radius: f32,
    /// Linear RGBA (particles mode).
    pub color: [f32; 4],
}

/// The instances of this frame (main world), rebuilt from the fluid in `PostUpdate` (empty
/// while the render world fills them from the GPU world's buffers).
#[derive(Resource, Default)]
pub struct ParticleInstances(pub Vec<ParticleInstance>);

/// This frame's choice (main world, made in `PostUpdate` with the instances): true if the
/// render world fills the instances from the GPU world's buffers, false if they were built on
/// the CPU. `warned` keeps the too-large warning to once per GPU world size.
#[derive(Resource, Default)]
struct GpuSourceChoice {
    gpu: bool,
    warned: Option<usize>,
}

/// True if `count` instances fit one storage binding and one buffer of a device with
/// `limits`, as the GPU fill binds them (32 bytes each; the simulation's own bindings are 16).
fn gpu_fill_fits(count: usize, limits: &wgpu::Limits) -> bool {
    let bytes = count as u64 * size_of::<ParticleInstance>() as u64;
    bytes
        <= limits
            .max_storage_buffer_binding_size
            .min(limits.max_buffer_size)
}

/// The instances copied into the render world (CPU backend), and the particles' drawn
/// radius scale.
#[derive(Resource, Default)]
struct ExtractedParticles {
    instances: Vec<ParticleInstance>,
    particle_radius: f32,
    particle_radius_scale: f32,
}

/// Where this frame's per-particle data came from (a render-world resource, set in the
/// extract schedule): what the renderers of both modes draw.
#[derive(Resource, Debug, Clone, Default, PartialEq)]
pub enum ParticleSource {
    /// Nothing to draw: no fluid, the fluid hidden, no active fluid camera, or the GPU fill
    /// not compiled yet.
    #[default]
    None,
    /// Built on the CPU from [`FluidParticles`] and uploaded (the CPU backend).
    Cpu {
        /// Particles drawn.
        count: usize,
    },
    /// Filled on the device from the GPU world's own buffers (the GPU backend).
    Gpu {
        /// The simulation's position buffer ([`sph_gpu::GpuWorld::position_buffer`]: a
        /// handle to the same device memory, not a copy).
        positions: wgpu::Buffer,
        /// The simulation's velocity buffer ([`sph_gpu::GpuWorld::velocity_buffer`]).
        velocities: wgpu::Buffer,
        /// Particles drawn: the GPU world's count ([`sph_gpu::GpuWorld::len`]).
        count: usize,
        /// The simulation step the buffers held ([`sph_gpu::GpuWorld::step_count`]).
        step: u64,
    },
}

impl ParticleSource {
    /// Particles drawn from this source.
    pub fn count(&self) -> usize {
        match self {
            Self::None => 0,
            Self::Cpu { count } | Self::Gpu { count, .. } => *count,
        }
    }
}

/// What the last frame drew (a render-world resource): the instances of the fluid's last
/// draw call, 0 if no view drew the fluid.
#[derive(Resource, Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct DrawnParticles {
    /// Instances of the last draw of the particles (either mode).
    pub instances: u32,
}

/// The GPU instance buffer, grown when needed and rewritten every frame.
#[derive(Resource, Default)]
struct ParticleBuffer {
    buffer: Option<Buffer>,
    capacity: usize,
    len: usize,
}

impl ParticleBuffer {
    /// The buffer, grown to hold at least `n` instances (a power of two, at least 1024, or
    /// `n` where that is more than the device's largest buffer).
    fn reserve(&mut self, device: &RenderDevice, n: usize) -> &Buffer {
        if self.capacity < n || self.buffer.is_none() {
            let largest = device.limits().max_buffer_size / size_of::<ParticleInstance>() as u64;
            let capacity = n
                .next_power_of_two()
                .max(1024)
                .min(usize::try_from(largest).unwrap_or(usize::MAX))
                .max(n);
            self.buffer = Some(device.create_buffer(&BufferDescriptor {
                label: Some("bevy_sph particle instances"),
                size: (capacity * size_of::<ParticleInstance>()) as u64,
                // the vertex input of every draw; written by the CPU path or by the GPU fill
                usage: BufferUsages::VERTEX
                    | BufferUsages::COPY_DST
                    | BufferUsages::STORAGE
                    | BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            }));
            self.capacity = capacity;
        }
        self.buffer.as_ref().expect("allocated above")
    }
}

impl Plugin for SphRenderPlugin {
    fn build(&self, app: &mut App) {
        // the uniform struct the water shaders import (`bevy_sph::fluid_uniform`)
        bevy::shader::load_shader_library!(app, "fluid_uniform.wgsl");
        embedded_asset!(app, "particles.wgsl");
        embedded_asset!(app, "surface_splat.wgsl");
        embedded_asset!(app, "surface_smooth.wgsl");
        embedded_asset!(app, "surface_composite.wgsl");
        embedded_asset!(app, "particles_fill.wgsl");
        app.register_type::<SphRenderSettings>()
            .register_type::<FluidRender>()
            .init_resource::<SphRenderSettings>()
            .init_resource::<ParticleInstances>()
            .init_resource::<GpuSourceChoice>()
            .add_plugins(ExtractComponentPlugin::<FluidRender>::default())
            .add_systems(PostUpdate, fill_instances);
        let Some(render_app) = app.get_sub_app_mut(RenderApp) else {
            return;
        };
        render_app
            .init_resource::<ExtractedParticles>()
            .init_resource::<ParticleBuffer>()
            .init_resource::<ParticleSource>()
            .init_resource::<DrawnParticles>()
            .init_resource::<gpu_source::FillState>()
            .add_systems(bevy::render::RenderStartup, gpu_source::init_fill_pipeline)
            .add_systems(ExtractSchedule, extract_particles)
            .add_systems(
                bevy::render::Render,
                prepare_buffer.in_set(bevy::render::RenderSystems::PrepareResources),
            );
        surface::build(render_app);
    }
}

/// A blue → cyan → white ramp for t in [0, 1].
fn ramp(t: f32) -> [f32; 4] {
    let t = t.clamp(0.0, 1.0);
    let deep = Vec3::new(0.02, 0.12, 0.55);
    let mid = Vec3::new(0.05, 0.55, 0.95);
    let top = Vec3::new(0.9, 0.97, 1.0);
    let c = if t < 0.5 {
        deep.lerp(mid, t * 2.0)
    } else {
        mid.lerp(top, (t - 0.5) * 2.0)
    };
    [c.x, c.y, c.z, 1.0]
}

/// Whether the fluid is drawn this frame, and whether some camera shows the particles'
/// colours: `None` if hidden or no fluid camera is active, else `Some(colour)`.
fn drawn<'a>(
    settings: &SphRenderSettings,
    cameras: impl Iterator<Item = (&'a FluidRender, &'a Camera)>,
) -> Option<bool> {
    if !settings.visible {
        return None;
    }
    cameras
        .filter(|(_, c)| c.is_active)
        .map(|(f, _)| f.mode == FluidRenderMode::Particles)
        .reduce(|a, b| a || b)
}

/// Rebuilds the instance list from the fluid on the CPU backend (capacity is kept between
/// frames). Nothing is built while no camera draws the fluid, nor while the fluid runs on
/// the GPU (the render world fills the instances from the GPU world's buffers), unless the
/// GPU world has more particles than one storage binding of the device holds as instances:
/// then they are built from the read-back, as on the CPU (logged once).
fn fill_instances(
    fluid: Option<Res<FluidParticles>>,
    settings: Res<SphRenderSettings>,
    cameras: Query<(&FluidRender, &Camera)>,
    device: Option<Res<RenderDevice>>,
    mut instances: ResMut<ParticleInstances>,
    mut choice: ResMut<GpuSourceChoice>,
) {
    let out = &mut instances.0;
    out.clear();
    choice.gpu = false;
    let Some(fluid) = fluid else {
        return;
    };
    let Some(colour) = drawn(&settings, cameras.iter()) else {
        return;
    };
    if let Some(gpu) = fluid.gpu_world() {
        let n = gpu.len();
        if device.is_none_or(|d| gpu_fill_fits(n, &d.limits())) {
            choice.gpu = true;
            return;
        }
        if choice.warned != Some(n) {
            warn!(
                "bevy_sph: {n} GPU particles are more instances than one storage binding of \
                 the device holds: drawn from the read-back (one fixed step old)"
            );
            choice.warned = Some(n);
        }
    }
    let world = fluid.world();
    let radius = world.settings().particle_radius;
    // on the GPU (too many particles for the fill) the last read-back, without densities
    let (pos, vel) = (fluid.positions(), fluid.velocities());
    let (rho, p) = if fluid.gpu_world().is_none() {
        (world.densities(), world.pressures())
    } else {
        (&[][..], &[][..])
    };
    out.extend(pos.iter().enumerate().map(|(i, x)| {
        let color = if colour {
            let t = match settings.color_mode {
                ParticleColorMode::Speed => vel[i].length() / settings.speed_range.max(1e-6),
                ParticleColorMode::Density => {
                    0.5 + 0.5 * (rho.get(i).copied().unwrap_or(1.0) - 1.0)
                        / settings.density_range.max(1e-6)
                }
                ParticleColorMode::Pressure => {
                    p.get(i).copied().unwrap_or(0.0) / settings.pressure_range.max(1e-6)
                }
            };
            ramp(t)
        } else {
            [0.0; 4]
        };
        ParticleInstance {
            position: *x,
            radius,
            color,
        }
    }));
}

/// Copies the CPU backend's instances into the render world, or, on the GPU backend, fills
/// the instance buffer from the GPU world's buffers (submitted here, while the main world is
/// stopped between two frames' fixed steps: see `gpu_source`).
#[allow(clippy::too_many_arguments)]
fn extract_particles(
    instances: Extract<Res<ParticleInstances>>,
    choice: Extract<Res<GpuSourceChoice>>,
    settings: Extract<Res<SphRenderSettings>>,
    fluid: Extract<Option<Res<FluidParticles>>>,
    cameras: Extract<Query<(&FluidRender, &Camera)>>,
    mut out: ResMut<ExtractedParticles>,
    mut source: ResMut<ParticleSource>,
    mut buffer: ResMut<ParticleBuffer>,
    mut drawn_last: ResMut<DrawnParticles>,
    mut gpu_fill: GpuFill,
) {
    *drawn_last = DrawnParticles::default();
    out.instances.clear();
    out.particle_radius_scale = settings.radius_scale;
    out.particle_radius = fluid
        .as_ref()
        .map_or(0.0, |f| f.world().settings().particle_radius);
    let gpu = fluid
        .as_ref()
        .and_then(|f| f.gpu_world())
        .filter(|_| choice.gpu);
    let Some(gpu) = gpu else {
        out.instances.extend_from_slice(&instances.0);
        *source = match out.instances.len() {
            0 => ParticleSource::None,
            count => ParticleSource::Cpu { count },
        };
        return;
    };
    // the GPU backend: nothing was built on the CPU
    let count = gpu.len();
    let colour = drawn(&settings, cameras.iter());
    let filled = match colour {
        Some(colour) if count > 0 => {
            let (color_mode, constant_t) = match (colour, settings.color_mode) {
                (false, _) => (0, 0.0),
                (true, ParticleColorMode::Speed) => (1, 0.0),
                // as the CPU path colours a fluid at rest: ρ/ρ0 = 1, p = 0
                (true, ParticleColorMode::Density) => (2, 0.5),
                (true, ParticleColorMode::Pressure) => (2, 0.0),
            };
            gpu_fill.fill(
                &mut buffer,
                gpu.position_buffer(),
                gpu.velocity_buffer(),
                FillRequest {
                    count: count as u32,
                    color_mode,
                    radius: gpu.settings().particle_radius,
                    speed_range: settings.speed_range,
                    constant_t,
                },
            )
        }
        _ => false,
    };
    *source = if filled {
        ParticleSource::Gpu {
            positions: gpu.position_buffer().clone(),
            velocities: gpu.velocity_buffer().clone(),
            count,
            step: gpu.step_count(),
        }
    } else {
        buffer.len = 0;
        ParticleSource::None
    };
}

/// Uploads the CPU backend's instances (the GPU backend's were filled in the extract).
fn prepare_buffer(
    particles: Res<ExtractedParticles>,
    source: Res<ParticleSource>,
    mut buffer: ResMut<ParticleBuffer>,
    device: Res<RenderDevice>,
    queue: Res<RenderQueue>,
) {
    if matches!(*source, ParticleSource::Gpu { .. }) {
        return;
    }
    let n = particles.instances.len();
    buffer.len = n;
    if n == 0 {
        return;
    }
    let b = buffer.reserve(&device, n);
    queue.write_buffer(b, 0, bytemuck::cast_slice(&particles.instances));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_gpu_fill_takes_as_many_particles_as_one_binding_holds_as_instances() {
        let limits = wgpu::Limits {
            max_storage_buffer_binding_size: 128 << 20,
            max_buffer_size: 256 << 20,
            ..wgpu::Limits::default()
        };
        // 32 bytes per instance: 4 Mi particles in 128 MiB
        assert!(gpu_fill_fits(4 << 20, &limits));
        assert!(!gpu_fill_fits((4 << 20) + 1, &limits));
        let small_buffers = wgpu::Limits {
            max_buffer_size: 64 << 20,
            ..limits
        };
        assert!(!gpu_fill_fits((2 << 20) + 1, &small_buffers));
    }

    #[test]
    fn render_mode_parses_and_toggles() {
        assert_eq!(
            FluidRenderMode::parse("Surface"),
            Some(FluidRenderMode::Surface)
        );
        assert_eq!(
            FluidRenderMode::parse("particles"),
            Some(FluidRenderMode::Particles)
        );
        assert_eq!(FluidRenderMode::parse("spheres"), None);
        assert_eq!(
            FluidRenderMode::Surface.toggled(),
            FluidRenderMode::Particles
        );
        for m in [FluidRenderMode::Surface, FluidRenderMode::Particles] {
            assert_eq!(FluidRenderMode::parse(m.name()), Some(m));
        }
    }
}
