//! The render-world half of [`SphRenderPlugin`](super::SphRenderPlugin): pipelines, per-view
//! textures and uniforms, and the `Core3d` system that draws either mode.
//!
//! Surface mode, per camera, between the opaque and the transparent pass:
//! 1. thickness: every particle splatted additively as the chord length of its sphere, at half
//!    resolution, each fragment tested against the opaque depth;
//! 2. depth: every particle as a sphere impostor into a float target of eye depth, nearest
//!    wins (own depth buffer), fragments behind the opaque depth discarded;
//! 3. closing and smoothing: a depth-aware closing (horizontal, vertical) fills the gaps
//!    between nearby spheres, then `smoothing_iterations` separable narrow-range passes;
//! 4. composite: normals from the smoothed depth, absorption by thickness, Fresnel reflection
//!    of the camera's environment map (its specular cubemap, when the camera has an
//!    [`EnvironmentMapLight`]) or of the sky, refraction of a copy of the opaque colour,
//!    written into the main colour target with the water's depth.

use super::{
    DrawnParticles, ExtractedParticles, FluidRender, FluidRenderMode, FluidSurface, ParticleBuffer,
    ParticleInstance,
};
use bevy::asset::load_embedded_asset;
use bevy::camera::Viewport;
use bevy::core_pipeline::{
    Core3dSystems, FullscreenShader,
    core_3d::{CORE_3D_DEPTH_FORMAT, main_opaque_pass_3d, main_transparent_pass_3d},
    schedule::Core3d,
};
use bevy::light::EnvironmentMapLight;
use bevy::mesh::VertexBufferLayout;
use bevy::prelude::*;
use bevy::render::{
    Extract, ExtractSchedule, Render, RenderStartup, RenderSystems,
    camera::ExtractedCamera,
    render_asset::RenderAssets,
    render_phase::TrackedRenderPass,
    render_resource::{
        binding_types::{
            sampler, texture_2d, texture_cube, texture_depth_2d, texture_depth_2d_multisampled,
            uniform_buffer,
        },
        *,
    },
    renderer::{RenderContext, RenderDevice, RenderQueue, ViewQuery},
    sync_world::RenderEntity,
    texture::{CachedTexture, FallbackImage, GpuImage, TextureCache},
    view::{
        ExtractedView, Msaa, ViewDepthTexture, ViewTarget, ViewUniform, ViewUniformOffset,
        ViewUniforms,
    },
};
use bevy::shader::ShaderDefVal;

/// Registers the render-world systems (called from the plugin's `build`).
pub(super) fn build(render_app: &mut SubApp) {
    render_app
        .init_resource::<SpecializedRenderPipelines<FluidPipelines>>()
        .init_resource::<FluidUniforms>()
        .add_systems(RenderStartup, init_pipelines)
        .add_systems(ExtractSchedule, extract_environment_maps)
        .add_systems(
            Render,
            (
                allow_depth_reads
                    .in_set(RenderSystems::PrepareViews)
                    .after(bevy::render::view::prepare_view_targets),
                prepare_pipelines.in_set(RenderSystems::Prepare),
                (prepare_textures, prepare_uniforms).in_set(RenderSystems::PrepareResources),
            ),
        )
        .add_systems(
            Core3d,
            draw_fluid
                .after(main_opaque_pass_3d)
                .before(main_transparent_pass_3d)
                .in_set(Core3dSystems::MainPass),
        );
}

/// The thickness target is this many times smaller than the view in each direction.
const THICKNESS_DOWNSCALE: u32 = 2;
const FLUID_DEPTH_FORMAT: TextureFormat = TextureFormat::R32Float;
const THICKNESS_FORMAT: TextureFormat = TextureFormat::R16Float;

/// The per-view uniform all fluid shaders read.
#[derive(ShaderType, Clone, Copy, Default)]
struct FluidUniform {
    /// Absorption coefficient per metre of (scaled) thickness, rgb.
    absorption: Vec4,
    sky_zenith: Vec4,
    sky_horizon: Vec4,
    /// xyz: direction towards the sun (world), w: specular strength.
    sun: Vec4,
    /// Radius scale applied to the instance radius by the splat shaders.
    radius_scale: f32,
    /// Smoothing radius (m).
    smoothing_radius: f32,
    /// Narrow-range half width (m).
    depth_range: f32,
    /// Refraction shift (fraction of the view height per unit tilt).
    refraction: f32,
    max_filter_pixels: f32,
    /// 1 / THICKNESS_DOWNSCALE.
    thickness_scale_factor: f32,
    /// Particle radius (m).
    particle_radius: f32,
    /// The environment map's intensity (cd/m²), 0 when the view reflects the sky instead.
    env_intensity: f32,
    /// Rotation from world to environment-map directions (a quaternion, xyzw).
    env_rotation: Vec4,
}

/// The environment map a fluid camera reflects: its [`EnvironmentMapLight`]'s specular
/// cubemap, extracted onto the render-world view.
#[derive(Component, Clone)]
struct FluidEnvironment {
    specular: AssetId<Image>,
    intensity: f32,
    rotation: Quat,
}

/// The view's environment cubemap, once it is on the GPU (and is a cubemap).
fn cubemap<'a>(
    env: Option<&FluidEnvironment>,
    images: &'a RenderAssets<GpuImage>,
) -> Option<&'a GpuImage> {
    env.and_then(|e| images.get(e.specular)).filter(|image| {
        image
            .texture_view_descriptor
            .as_ref()
            .and_then(|d| d.dimension)
            == Some(TextureViewDimension::Cube)
    })
}

/// The fluid cameras of the main world, with their environment maps.
type FluidCameras<'w, 's> = Query<
    'w,
    's,
    (RenderEntity, Option<&'static EnvironmentMapLight>),
    (With<Camera3d>, With<FluidRender>),
>;

/// Copies the environment map of every fluid camera that has one, and removes it from those
/// that no longer do.
fn extract_environment_maps(mut commands: Commands, cameras: Extract<FluidCameras>) {
    for (entity, env) in &cameras {
        let Ok(mut view) = commands.get_entity(entity) else {
            continue;
        };
        match env {
            Some(env) => {
                view.insert(FluidEnvironment {
                    specular: env.specular_map.id(),
                    intensity: env.intensity,
                    rotation: env.rotation,
                });
            }
            None => {
                view.remove::<FluidEnvironment>();
            }
        }
    }
}

/// The uniforms of all fluid views this frame.
#[derive(Resource, Default)]
struct FluidUniforms(DynamicUniformBuffer<FluidUniform>);

/// Offset of a view's [`FluidUniform`] in [`FluidUniforms`].
#[derive(Component)]
struct FluidUniformOffset(u32);

/// The textures the surface passes of one view render into.
#[derive(Component)]
struct FluidViewTextures {
    /// Eye depth of the nearest fluid (0 = none), and its ping-pong partner for smoothing.
    depth: [CachedTexture; 2],
    /// Depth buffer of the depth splat (nearest sphere wins).
    splat_depth: CachedTexture,
    /// Additive thickness (m), reduced resolution.
    thickness: CachedTexture,
    /// A copy of the opaque colour, refracted through the water.
    scene: CachedTexture,
}

/// The pipelines one view uses.
#[derive(Component)]
struct FluidViewPipelines {
    particles: CachedRenderPipelineId,
    depth: CachedRenderPipelineId,
    thickness: CachedRenderPipelineId,
    smooth: [CachedRenderPipelineId; 2],
    close: [CachedRenderPipelineId; 2],
    composite: CachedRenderPipelineId,
    write_depth: CachedRenderPipelineId,
}

/// Layouts and shaders of every fluid pipeline.
#[derive(Resource)]
struct FluidPipelines {
    /// view + fluid uniform
    particles_layout: BindGroupLayoutDescriptor,
    /// view + fluid uniform + opaque depth; [single-sampled, multisampled]
    splat_layout: [BindGroupLayoutDescriptor; 2],
    /// view + fluid uniform + fluid depth
    smooth_layout: BindGroupLayoutDescriptor,
    /// view + fluid uniform + fluid depth + thickness + scene + opaque depth + sampler +
    /// environment cubemap; [single-sampled, multisampled]
    composite_layout: [BindGroupLayoutDescriptor; 2],
    sampler: Sampler,
    particles_shader: Handle<Shader>,
    splat_shader: Handle<Shader>,
    smooth_shader: Handle<Shader>,
    composite_shader: Handle<Shader>,
    fullscreen: VertexState,
}

/// Which pipeline, for which view format and sample count.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
enum FluidPipelineKey {
    Particles { format: TextureFormat, samples: u32 },
    Depth { samples: u32 },
    Thickness { samples: u32 },
    Smooth { vertical: bool },
    Close { vertical: bool },
    Composite { format: TextureFormat, samples: u32 },
    WriteDepth { samples: u32 },
}

fn ms(samples: u32) -> usize {
    usize::from(samples > 1)
}

fn init_pipelines(
    mut commands: Commands,
    device: Res<RenderDevice>,
    asset_server: Res<AssetServer>,
    fullscreen: Res<FullscreenShader>,
) {
    let vf = ShaderStages::VERTEX_FRAGMENT;
    let view = || uniform_buffer::<ViewUniform>(true).visibility(vf);
    let fluid = || uniform_buffer::<FluidUniform>(true).visibility(vf);
    let float = || texture_2d(TextureSampleType::Float { filterable: false });
    let filtered = || texture_2d(TextureSampleType::Float { filterable: true });
    let layout = BindGroupLayoutDescriptor::new;
    let splat = [
        layout(
            "bevy_sph splat",
            &BindGroupLayoutEntries::sequential(vf, (view(), fluid(), texture_depth_2d())),
        ),
        layout(
            "bevy_sph splat (msaa)",
            &BindGroupLayoutEntries::sequential(
                vf,
                (view(), fluid(), texture_depth_2d_multisampled()),
            ),
        ),
    ];
    let composite = [
        layout(
            "bevy_sph composite",
            &BindGroupLayoutEntries::sequential(
                vf,
                (
                    view(),
                    fluid(),
                    float(),
                    filtered(),
                    filtered(),
                    texture_depth_2d(),
                    sampler(SamplerBindingType::Filtering),
                    texture_cube(TextureSampleType::Float { filterable: true }),
                ),
            ),
        ),
        layout(
            "bevy_sph composite (msaa)",
            &BindGroupLayoutEntries::sequential(
                vf,
                (
                    view(),
                    fluid(),
                    float(),
                    filtered(),
                    filtered(),
                    texture_depth_2d_multisampled(),
                    sampler(SamplerBindingType::Filtering),
                    texture_cube(TextureSampleType::Float { filterable: true }),
                ),
            ),
        ),
    ];
    commands.insert_resource(FluidPipelines {
        particles_layout: layout(
            "bevy_sph particles",
            &BindGroupLayoutEntries::sequential(vf, (view(), fluid())),
        ),
        splat_layout: splat,
        smooth_layout: layout(
            "bevy_sph smooth",
            &BindGroupLayoutEntries::sequential(vf, (view(), fluid(), float())),
        ),
        composite_layout: composite,
        sampler: device.create_sampler(&SamplerDescriptor {
            label: Some("bevy_sph linear clamp"),
            mag_filter: FilterMode::Linear,
            min_filter: FilterMode::Linear,
            ..default()
        }),
        particles_shader: load_embedded_asset!(asset_server.as_ref(), "particles.wgsl"),
        splat_shader: load_embedded_asset!(asset_server.as_ref(), "surface_splat.wgsl"),
        smooth_shader: load_embedded_asset!(asset_server.as_ref(), "surface_smooth.wgsl"),
        composite_shader: load_embedded_asset!(asset_server.as_ref(), "surface_composite.wgsl"),
        fullscreen: fullscreen.to_vertex_state(),
    });
}

fn instance_layout() -> VertexBufferLayout {
    VertexBufferLayout {
        array_stride: size_of::<ParticleInstance>() as u64,
        step_mode: VertexStepMode::Instance,
        attributes: vec![
            VertexAttribute {
                format: VertexFormat::Float32x4,
                offset: 0,
                shader_location: 0,
            },
            VertexAttribute {
                format: VertexFormat::Float32x4,
                offset: VertexFormat::Float32x4.size(),
                shader_location: 1,
            },
        ],
    }
}

fn multisample(count: u32) -> MultisampleState {
    MultisampleState {
        count,
        mask: !0,
        alpha_to_coverage_enabled: false,
    }
}

fn depth_state(format: TextureFormat, write: bool, compare: CompareFunction) -> DepthStencilState {
    DepthStencilState {
        format,
        depth_write_enabled: Some(write),
        depth_compare: Some(compare),
        stencil: StencilState::default(),
        bias: DepthBiasState::default(),
    }
}

fn strip() -> PrimitiveState {
    PrimitiveState {
        topology: PrimitiveTopology::TriangleStrip,
        ..default()
    }
}

fn samples_defs(samples: u32) -> Vec<ShaderDefVal> {
    if samples > 1 {
        vec!["MULTISAMPLED".into()]
    } else {
        vec![]
    }
}

impl SpecializedRenderPipeline for FluidPipelines {
    type Key = FluidPipelineKey;

    fn specialize(&self, key: Self::Key) -> RenderPipelineDescriptor {
        let target = |format, blend| {
            vec![Some(ColorTargetState {
                format,
                blend,
                write_mask: ColorWrites::ALL,
            })]
        };
        match key {
            FluidPipelineKey::Particles { format, samples } => RenderPipelineDescriptor {
                label: Some("bevy_sph particles".into()),
                layout: vec![self.particles_layout.clone()],
                vertex: VertexState {
                    shader: self.particles_shader.clone(),
                    entry_point: Some("vertex".into()),
                    buffers: vec![instance_layout()],
                    ..default()
                },
                primitive: strip(),
                depth_stencil: Some(depth_state(
                    CORE_3D_DEPTH_FORMAT,
                    true,
                    CompareFunction::GreaterEqual,
                )),
                multisample: multisample(samples),
                fragment: Some(FragmentState {
                    shader: self.particles_shader.clone(),
                    entry_point: Some("fragment".into()),
                    targets: target(format, None),
                    ..default()
                }),
                ..default()
            },
            FluidPipelineKey::Depth { samples } => RenderPipelineDescriptor {
                label: Some("bevy_sph surface depth".into()),
                layout: vec![self.splat_layout[ms(samples)].clone()],
                vertex: VertexState {
                    shader: self.splat_shader.clone(),
                    shader_defs: samples_defs(samples),
                    entry_point: Some("vertex".into()),
                    buffers: vec![instance_layout()],
                },
                primitive: strip(),
                depth_stencil: Some(depth_state(
                    CORE_3D_DEPTH_FORMAT,
                    true,
                    CompareFunction::Greater,
                )),
                fragment: Some(FragmentState {
                    shader: self.splat_shader.clone(),
                    shader_defs: samples_defs(samples),
                    entry_point: Some("depth".into()),
                    targets: target(FLUID_DEPTH_FORMAT, None),
                }),
                ..default()
            },
            FluidPipelineKey::Thickness { samples } => RenderPipelineDescriptor {
                label: Some("bevy_sph surface thickness".into()),
                layout: vec![self.splat_layout[ms(samples)].clone()],
                vertex: VertexState {
                    shader: self.splat_shader.clone(),
                    shader_defs: samples_defs(samples),
                    entry_point: Some("vertex".into()),
                    buffers: vec![instance_layout()],
                },
                primitive: strip(),
                fragment: Some(FragmentState {
                    shader: self.splat_shader.clone(),
                    shader_defs: samples_defs(samples),
                    entry_point: Some("thickness".into()),
                    targets: target(
                        THICKNESS_FORMAT,
                        Some(BlendState {
                            color: BlendComponent {
                                src_factor: BlendFactor::One,
                                dst_factor: BlendFactor::One,
                                operation: BlendOperation::Add,
                            },
                            alpha: BlendComponent::REPLACE,
                        }),
                    ),
                }),
                ..default()
            },
            FluidPipelineKey::Smooth { vertical } => RenderPipelineDescriptor {
                label: Some("bevy_sph surface smooth".into()),
                layout: vec![self.smooth_layout.clone()],
                vertex: self.fullscreen.clone(),
                fragment: Some(FragmentState {
                    shader: self.smooth_shader.clone(),
                    entry_point: Some(if vertical { "smooth_y" } else { "smooth_x" }.into()),
                    targets: target(FLUID_DEPTH_FORMAT, None),
                    ..default()
                }),
                ..default()
            },
            FluidPipelineKey::Close { vertical } => RenderPipelineDescriptor {
                label: Some("bevy_sph surface close".into()),
                layout: vec![self.smooth_layout.clone()],
                vertex: self.fullscreen.clone(),
                fragment: Some(FragmentState {
                    shader: self.smooth_shader.clone(),
                    entry_point: Some(if vertical { "close_y" } else { "close_x" }.into()),
                    targets: target(FLUID_DEPTH_FORMAT, None),
                    ..default()
                }),
                ..default()
            },
            FluidPipelineKey::Composite { format, samples } => RenderPipelineDescriptor {
                label: Some("bevy_sph surface composite".into()),
                layout: vec![self.composite_layout[ms(samples)].clone()],
                vertex: self.fullscreen.clone(),
                // the opaque depth is read in the pass: the attachment is read-only
                depth_stencil: Some(depth_state(
                    CORE_3D_DEPTH_FORMAT,
                    false,
                    CompareFunction::Always,
                )),
                multisample: multisample(samples),
                fragment: Some(FragmentState {
                    shader: self.composite_shader.clone(),
                    shader_defs: samples_defs(samples),
                    entry_point: Some("composite".into()),
                    targets: target(format, None),
                }),
                ..default()
            },
            FluidPipelineKey::WriteDepth { samples } => RenderPipelineDescriptor {
                label: Some("bevy_sph surface depth write".into()),
                layout: vec![self.smooth_layout.clone()],
                vertex: self.fullscreen.clone(),
                depth_stencil: Some(depth_state(
                    CORE_3D_DEPTH_FORMAT,
                    true,
                    CompareFunction::Always,
                )),
                multisample: multisample(samples),
                fragment: Some(FragmentState {
                    shader: self.smooth_shader.clone(),
                    entry_point: Some("write_depth".into()),
                    targets: vec![],
                    ..default()
                }),
                ..default()
            },
        }
    }
}

/// The surface reads the opaque depth: add `TEXTURE_BINDING` to the render-world copy of the
/// camera's depth usages (as Bevy does for occlusion culling), before the depth textures are
/// made.
fn allow_depth_reads(mut views: Query<(&mut Camera3d, &FluidRender)>) {
    for (mut camera, fluid) in &mut views {
        if fluid.mode != FluidRenderMode::Surface {
            continue;
        }
        let usages = TextureUsages::from(camera.depth_texture_usages);
        if !usages.contains(TextureUsages::TEXTURE_BINDING) {
            camera.depth_texture_usages = (usages | TextureUsages::TEXTURE_BINDING).into();
        }
    }
}

fn prepare_pipelines(
    mut commands: Commands,
    cache: Res<PipelineCache>,
    mut specialized: ResMut<SpecializedRenderPipelines<FluidPipelines>>,
    pipelines: Option<Res<FluidPipelines>>,
    views: Query<(Entity, &ExtractedView, &Msaa), With<FluidRender>>,
) {
    let Some(pipelines) = pipelines else {
        return;
    };
    for (entity, view, msaa) in &views {
        let (format, samples) = (view.target_format, msaa.samples());
        let mut get = |key| specialized.specialize(&cache, &pipelines, key);
        let ids = FluidViewPipelines {
            particles: get(FluidPipelineKey::Particles { format, samples }),
            depth: get(FluidPipelineKey::Depth { samples }),
            thickness: get(FluidPipelineKey::Thickness { samples }),
            smooth: [
                get(FluidPipelineKey::Smooth { vertical: false }),
                get(FluidPipelineKey::Smooth { vertical: true }),
            ],
            close: [
                get(FluidPipelineKey::Close { vertical: false }),
                get(FluidPipelineKey::Close { vertical: true }),
            ],
            composite: get(FluidPipelineKey::Composite { format, samples }),
            write_depth: get(FluidPipelineKey::WriteDepth { samples }),
        };
        commands.entity(entity).insert(ids);
    }
}

fn prepare_textures(
    mut commands: Commands,
    mut cache: ResMut<TextureCache>,
    device: Res<RenderDevice>,
    views: Query<(Entity, &ExtractedCamera, &ViewTarget, &FluidRender)>,
) {
    for (entity, camera, view_target, fluid) in &views {
        if fluid.mode != FluidRenderMode::Surface {
            commands.entity(entity).remove::<FluidViewTextures>();
            continue;
        }
        let Some(size) = camera.physical_target_size else {
            continue;
        };
        let mut get = |label: &'static str, size: UVec2, format, usage| {
            cache.get(
                &device,
                TextureDescriptor {
                    label: Some(label),
                    size: Extent3d {
                        width: size.x.max(1),
                        height: size.y.max(1),
                        depth_or_array_layers: 1,
                    },
                    mip_level_count: 1,
                    sample_count: 1,
                    dimension: TextureDimension::D2,
                    format,
                    usage,
                    view_formats: &[],
                },
            )
        };
        let target = TextureUsages::RENDER_ATTACHMENT | TextureUsages::TEXTURE_BINDING;
        let textures = FluidViewTextures {
            depth: [
                get("bevy_sph fluid depth a", size, FLUID_DEPTH_FORMAT, target),
                get("bevy_sph fluid depth b", size, FLUID_DEPTH_FORMAT, target),
            ],
            splat_depth: get(
                "bevy_sph splat depth",
                size,
                CORE_3D_DEPTH_FORMAT,
                TextureUsages::RENDER_ATTACHMENT,
            ),
            thickness: get(
                "bevy_sph thickness",
                (size + UVec2::splat(THICKNESS_DOWNSCALE - 1)) / THICKNESS_DOWNSCALE,
                THICKNESS_FORMAT,
                target,
            ),
            scene: get(
                "bevy_sph scene colour",
                size,
                view_target.main_texture_format(),
                TextureUsages::COPY_DST | TextureUsages::TEXTURE_BINDING,
            ),
        };
        commands.entity(entity).insert(textures);
    }
}

fn prepare_uniforms(
    mut commands: Commands,
    mut uniforms: ResMut<FluidUniforms>,
    device: Res<RenderDevice>,
    queue: Res<RenderQueue>,
    particles: Res<ExtractedParticles>,
    images: Res<RenderAssets<GpuImage>>,
    views: Query<(Entity, &FluidRender, Option<&FluidEnvironment>)>,
) {
    let buffer = &mut uniforms.0;
    buffer.clear();
    let r = particles.particle_radius;
    for (entity, fluid, env) in &views {
        let s: &FluidSurface = &fluid.surface;
        let absorb = s.absorption_color.to_linear();
        // transmittance c over 1/scale metres: T = c^(t·scale) = exp(ln(c)·scale·t)
        let k = |c: f32| -c.clamp(1e-4, 1.0).ln() * s.thickness_scale.max(0.0);
        let lin = |c: Color| c.to_linear().to_vec4();
        let u = FluidUniform {
            absorption: Vec4::new(k(absorb.red), k(absorb.green), k(absorb.blue), 0.0),
            sky_zenith: lin(s.sky_zenith),
            sky_horizon: lin(s.sky_horizon),
            sun: s
                .sun_direction
                .normalize_or(Vec3::Y)
                .extend(s.sun_intensity.max(0.0)),
            radius_scale: match fluid.mode {
                FluidRenderMode::Particles => particles.particle_radius_scale,
                FluidRenderMode::Surface => s.radius_scale,
            },
            smoothing_radius: s.smoothing_radius.max(0.0) * r,
            depth_range: s.depth_range.max(0.0) * r,
            refraction: s.refraction,
            max_filter_pixels: FluidSurface::MAX_FILTER_PIXELS as f32,
            thickness_scale_factor: 1.0 / THICKNESS_DOWNSCALE as f32,
            particle_radius: r,
            // the sky until the cubemap is on the GPU
            env_intensity: match (env, cubemap(env, &images)) {
                (Some(e), Some(_)) => e.intensity.max(0.0),
                _ => 0.0,
            },
            // as Bevy's light probes: the inverse of the map's world rotation
            env_rotation: env.map_or(Vec4::W, |e| Vec4::from(e.rotation.inverse())),
        };
        let offset = buffer.push(&u);
        commands.entity(entity).insert(FluidUniformOffset(offset));
    }
    buffer.write_buffer(&device, &queue);
}

/// One colour attachment, cleared to zero.
fn clear_target(view: &TextureView) -> [Option<RenderPassColorAttachment<'_>>; 1] {
    [Some(RenderPassColorAttachment {
        view,
        depth_slice: None,
        resolve_target: None,
        ops: Operations {
            load: LoadOp::Clear(default()),
            store: StoreOp::Store,
        },
    })]
}

/// A pass into `color` only.
fn no_depth_pass<'a>(
    label: &'static str,
    color: &'a [Option<RenderPassColorAttachment<'a>>],
) -> RenderPassDescriptor<'a> {
    RenderPassDescriptor {
        label: Some(label),
        color_attachments: color,
        depth_stencil_attachment: None,
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    }
}

/// Sets the camera's viewport on a pass, scaled down by `downscale`.
fn set_viewport(pass: &mut TrackedRenderPass, camera: &ExtractedCamera, downscale: u32) {
    if let Some(v) = camera.viewport.as_ref() {
        let v = Viewport {
            physical_position: v.physical_position / downscale,
            physical_size: (v.physical_size / downscale).max(UVec2::ONE),
            depth: v.depth.clone(),
        };
        pass.set_camera_viewport(&v);
    }
}

/// What [`draw_fluid`] reads of the view it draws.
type FluidViewQuery = (
    &'static ExtractedCamera,
    &'static ViewTarget,
    &'static ViewDepthTexture,
    &'static ViewUniformOffset,
    &'static FluidRender,
    &'static FluidViewPipelines,
    &'static FluidUniformOffset,
    Option<&'static FluidViewTextures>,
    Option<&'static FluidEnvironment>,
);

#[allow(clippy::too_many_arguments)]
fn draw_fluid(
    view: ViewQuery<FluidViewQuery>,
    pipelines: Option<Res<FluidPipelines>>,
    cache: Res<PipelineCache>,
    view_uniforms: Res<ViewUniforms>,
    fluid_uniforms: Res<FluidUniforms>,
    particles: Res<ParticleBuffer>,
    images: Res<RenderAssets<GpuImage>>,
    fallback: Res<FallbackImage>,
    mut drawn: ResMut<DrawnParticles>,
    mut ctx: RenderContext,
) {
    let (camera, target, depth, view_offset, fluid, ids, fluid_offset, textures, env) =
        view.into_inner();
    let (Some(pipelines), Some(instances)) = (pipelines, particles.buffer.as_ref()) else {
        return;
    };
    let count = particles.len as u32;
    if count == 0 {
        return;
    }
    let (Some(view_binding), Some(fluid_binding)) =
        (view_uniforms.uniforms.binding(), fluid_uniforms.0.binding())
    else {
        return;
    };
    let offsets = [view_offset.offset, fluid_offset.0];

    if fluid.mode == FluidRenderMode::Particles {
        let Some(pipeline) = cache.get_render_pipeline(ids.particles) else {
            return;
        };
        let bind_group = ctx.render_device().create_bind_group(
            "bevy_sph particles",
            &cache.get_bind_group_layout(&pipelines.particles_layout),
            &BindGroupEntries::sequential((view_binding, fluid_binding)),
        );
        let color = [Some(target.get_color_attachment())];
        let mut pass = ctx.begin_tracked_render_pass(RenderPassDescriptor {
            label: Some("bevy_sph particles"),
            color_attachments: &color,
            depth_stencil_attachment: Some(depth.get_attachment(StoreOp::Store)),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        set_viewport(&mut pass, camera, 1);
        pass.set_render_pipeline(pipeline);
        pass.set_bind_group(0, &bind_group, &offsets);
        pass.set_vertex_buffer(0, instances.slice(..));
        pass.draw(0..4, 0..count);
        drawn.instances = count;
        return;
    }

    let Some(textures) = textures else {
        return;
    };
    let get = |id| cache.get_render_pipeline(id);
    let (
        Some(depth_pipeline),
        Some(thickness_pipeline),
        Some(smooth_x),
        Some(smooth_y),
        Some(close_x),
        Some(close_y),
        Some(composite_pipeline),
        Some(write_depth),
    ) = (
        get(ids.depth),
        get(ids.thickness),
        get(ids.smooth[0]),
        get(ids.smooth[1]),
        get(ids.close[0]),
        get(ids.close[1]),
        get(ids.composite),
        get(ids.write_depth),
    )
    else {
        return;
    };
    let multisampled = target.sampled_main_texture().is_some();
    let msi = usize::from(multisampled);
    let device = ctx.render_device().clone();
    let splat_group = device.create_bind_group(
        "bevy_sph splat",
        &cache.get_bind_group_layout(&pipelines.splat_layout[msi]),
        &BindGroupEntries::sequential((view_binding.clone(), fluid_binding.clone(), depth.view())),
    );
    let smooth_groups: [BindGroup; 2] = std::array::from_fn(|i| {
        device.create_bind_group(
            "bevy_sph smooth",
            &cache.get_bind_group_layout(&pipelines.smooth_layout),
            &BindGroupEntries::sequential((
                view_binding.clone(),
                fluid_binding.clone(),
                &textures.depth[i].default_view,
            )),
        )
    });
    let iterations = fluid.surface.smoothing_iterations.min(16) as usize;
    // the environment's specular cubemap, or a placeholder the shader does not read
    let env_map = cubemap(env, &images).map_or(&fallback.cube.texture_view, |i| &i.texture_view);
    // after 2·iterations ping-pong passes the result is back in depth[0]
    let composite_group = device.create_bind_group(
        "bevy_sph composite",
        &cache.get_bind_group_layout(&pipelines.composite_layout[msi]),
        &BindGroupEntries::sequential((
            view_binding.clone(),
            fluid_binding.clone(),
            &textures.depth[0].default_view,
            &textures.thickness.default_view,
            &textures.scene.default_view,
            depth.view(),
            &pipelines.sampler,
            env_map,
        )),
    );

    // the opaque colour, to refract
    let main = target.main_texture();
    ctx.command_encoder().copy_texture_to_texture(
        main.as_image_copy(),
        textures.scene.texture.as_image_copy(),
        main.size(),
    );

    // 1. thickness
    {
        let color = clear_target(&textures.thickness.default_view);
        let mut pass = ctx.begin_tracked_render_pass(no_depth_pass("bevy_sph thickness", &color));
        set_viewport(&mut pass, camera, THICKNESS_DOWNSCALE);
        pass.set_render_pipeline(thickness_pipeline);
        pass.set_bind_group(0, &splat_group, &offsets);
        pass.set_vertex_buffer(0, instances.slice(..));
        pass.draw(0..4, 0..count);
    }
    // 2. depth
    {
        let color = clear_target(&textures.depth[0].default_view);
        let mut pass = ctx.begin_tracked_render_pass(RenderPassDescriptor {
            label: Some("bevy_sph surface depth"),
            color_attachments: &color,
            depth_stencil_attachment: Some(RenderPassDepthStencilAttachment {
                view: &textures.splat_depth.default_view,
                depth_ops: Some(Operations {
                    load: LoadOp::Clear(0.0),
                    store: StoreOp::Discard,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        set_viewport(&mut pass, camera, 1);
        pass.set_render_pipeline(depth_pipeline);
        pass.set_bind_group(0, &splat_group, &offsets);
        pass.set_vertex_buffer(0, instances.slice(..));
        pass.draw(0..4, 0..count);
        drawn.instances = count;
    }
    // 3. closing, then smoothing: 0 → 1 (horizontal), 1 → 0 (vertical)
    let closing = [(0, close_x), (1, close_y)];
    let smoothing = [(0, smooth_x), (1, smooth_y)];
    for passes in std::iter::once(closing).chain(std::iter::repeat_n(smoothing, iterations)) {
        for (src, pipeline) in passes {
            let color = clear_target(&textures.depth[1 - src].default_view);
            let mut pass =
                ctx.begin_tracked_render_pass(no_depth_pass("bevy_sph surface smoothing", &color));
            set_viewport(&mut pass, camera, 1);
            pass.set_render_pipeline(pipeline);
            pass.set_bind_group(0, &smooth_groups[src], &offsets);
            pass.draw(0..3, 0..1);
        }
    }
    // 4. composite into the main colour (the opaque depth read-only: it is also sampled)
    {
        let color = [Some(target.get_color_attachment())];
        let mut pass = ctx.begin_tracked_render_pass(RenderPassDescriptor {
            label: Some("bevy_sph surface composite"),
            color_attachments: &color,
            depth_stencil_attachment: Some(RenderPassDepthStencilAttachment {
                view: depth.view(),
                depth_ops: None,
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        set_viewport(&mut pass, camera, 1);
        pass.set_render_pipeline(composite_pipeline);
        pass.set_bind_group(0, &composite_group, &offsets);
        pass.draw(0..3, 0..1);
    }
    // 5. the water's depth into the main depth
    {
        let mut pass = ctx.begin_tracked_render_pass(RenderPassDescriptor {
            label: Some("bevy_sph surface depth write"),
            color_attachments: &[],
            depth_stencil_attachment: Some(depth.get_attachment(StoreOp::Store)),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        set_viewport(&mut pass, camera, 1);
        pass.set_render_pipeline(write_depth);
        pass.set_bind_group(0, &smooth_groups[0], &offsets);
        pass.draw(0..3, 0..1);
    }
}
