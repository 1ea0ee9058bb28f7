//! [`SphRenderPlugin`]: every fluid particle in **one instanced draw**.
//!
//! One entity holds a small sphere mesh; a per-instance vertex buffer (position, radius,
//! colour) is refilled from [`FluidParticles`] every frame and drawn with a custom pipeline
//! specialised from Bevy's mesh pipeline. The buffers are reused: once the particle count has
//! settled, a frame allocates nothing and only uploads the instance data.

use crate::fluid::FluidParticles;
use bevy::asset::{embedded_asset, load_embedded_asset};
use bevy::camera::visibility::NoFrustumCulling;
use bevy::core_pipeline::core_3d::{Transparent3d, TransparentSortingInfo3d};
use bevy::ecs::system::{SystemParamItem, lifetimeless::SRes};
use bevy::mesh::{MeshVertexBufferLayoutRef, VertexBufferLayout};
use bevy::pbr::{
    MeshPipeline, MeshPipelineKey, MeshPipelineSystems, RenderMeshInstances, SetMeshBindGroup,
    SetMeshViewBindGroup, SetMeshViewBindingArrayBindGroup, ViewKeyCache,
};
use bevy::prelude::*;
use bevy::render::{
    Extract, ExtractSchedule, Render, RenderApp, RenderStartup, RenderSystems,
    extract_component::{ExtractComponent, ExtractComponentPlugin},
    mesh::{RenderMesh, RenderMeshBufferInfo, allocator::MeshAllocator},
    render_asset::RenderAssets,
    render_phase::{
        AddRenderCommand, DrawFunctions, PhaseItem, PhaseItemExtraIndex, RenderCommand,
        RenderCommandResult, SetItemPipeline, TrackedRenderPass, ViewSortedRenderPhases,
    },
    render_resource::*,
    renderer::{RenderDevice, RenderQueue},
    sync_component::SyncComponent,
    sync_world::MainEntity,
    view::{ExtractedView, NoIndirectDrawing},
};
use bytemuck::{Pod, Zeroable};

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

/// How the particles are drawn.
#[derive(Resource, Reflect, Debug, Clone, PartialEq)]
#[reflect(Resource)]
pub struct SphRenderSettings {
    /// Draw the particles at all.
    pub visible: bool,
    /// What the colour shows.
    pub color_mode: ParticleColorMode,
    /// Drawn radius as a multiple of the particle radius.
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

/// Draws every particle of [`FluidParticles`] in one instanced draw call.
#[derive(Default)]
pub struct SphRenderPlugin;

/// Marks the entity that carries the particle mesh.
#[derive(Component, Clone, Copy, Default)]
pub struct SphParticleMesh;

impl SyncComponent for SphParticleMesh {
    type Target = Self;
}

impl ExtractComponent for SphParticleMesh {
    type QueryData = ();
    type QueryFilter = With<SphParticleMesh>;
    type Out = Self;

    fn extract_component(_: ()) -> Option<Self> {
        Some(SphParticleMesh)
    }
}

/// One particle as the GPU sees it.
#[derive(Clone, Copy, Pod, Zeroable, Debug, PartialEq)]
#[repr(C)]
pub struct ParticleInstance {
    /// World position.
    pub position: Vec3,
    /// Drawn radius.
    pub radius: f32,
    /// Linear RGBA.
    pub color: [f32; 4],
}

/// The instances of this frame (main world), rebuilt from the fluid in `PostUpdate`.
#[derive(Resource, Default)]
pub struct ParticleInstances(pub Vec<ParticleInstance>);

/// The instances copied into the render world.
#[derive(Resource, Default)]
struct ExtractedParticles(Vec<ParticleInstance>);

/// The GPU instance buffer, grown when needed and rewritten every frame.
#[derive(Resource, Default)]
struct ParticleBuffer {
    buffer: Option<Buffer>,
    capacity: usize,
    len: usize,
}

impl Plugin for SphRenderPlugin {
    fn build(&self, app: &mut App) {
        embedded_asset!(app, "particles.wgsl");
        app.register_type::<SphRenderSettings>()
            .init_resource::<SphRenderSettings>()
            .init_resource::<ParticleInstances>()
            .add_plugins(ExtractComponentPlugin::<SphParticleMesh>::default())
            .add_observer(mark_camera)
            .add_systems(Startup, spawn_particle_mesh)
            .add_systems(PostUpdate, fill_instances);
        let Some(render_app) = app.get_sub_app_mut(RenderApp) else {
            return;
        };
        render_app
            .add_render_command::<Transparent3d, DrawParticles>()
            .init_resource::<SpecializedMeshPipelines<ParticlePipeline>>()
            .init_resource::<ExtractedParticles>()
            .init_resource::<ParticleBuffer>()
            .add_systems(RenderStartup, init_pipeline.after(MeshPipelineSystems))
            .add_systems(ExtractSchedule, extract_particles)
            .add_systems(
                Render,
                (
                    queue_particles.in_set(RenderSystems::QueueMeshes),
                    prepare_buffer.in_set(RenderSystems::PrepareResources),
                ),
            );
    }
}

fn spawn_particle_mesh(mut commands: Commands, mut meshes: ResMut<Assets<Mesh>>) {
    commands.spawn((
        Name::new("SPH particles"),
        SphParticleMesh,
        Mesh3d(meshes.add(Sphere::new(1.0).mesh().ico(1).expect("ico sphere"))),
        Transform::default(),
        Visibility::default(),
        // the instances are not where the mesh is: never cull it
        NoFrustumCulling,
    ));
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

/// Rebuilds the instance list from the fluid (capacity is kept between frames).
fn fill_instances(
    fluid: Option<Res<FluidParticles>>,
    settings: Res<SphRenderSettings>,
    mut instances: ResMut<ParticleInstances>,
) {
    let out = &mut instances.0;
    out.clear();
    let Some(fluid) = fluid else {
        return;
    };
    if !settings.visible {
        return;
    }
    let world = fluid.world();
    let radius = world.settings().particle_radius * settings.radius_scale;
    let (pos, vel) = (world.positions(), world.velocities());
    let (rho, p) = (world.densities(), world.pressures());
    out.extend(pos.iter().enumerate().map(|(i, x)| {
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
        ParticleInstance {
            position: *x,
            radius,
            color: ramp(t),
        }
    }));
}

fn extract_particles(
    instances: Extract<Res<ParticleInstances>>,
    mut out: ResMut<ExtractedParticles>,
) {
    out.0.clear();
    out.0.extend_from_slice(&instances.0);
}

fn prepare_buffer(
    particles: Res<ExtractedParticles>,
    mut buffer: ResMut<ParticleBuffer>,
    device: Res<RenderDevice>,
    queue: Res<RenderQueue>,
) {
    let n = particles.0.len();
    buffer.len = n;
    if n == 0 {
        return;
    }
    if buffer.buffer.is_none() || buffer.capacity < n {
        let capacity = n.next_power_of_two().max(1024);
        buffer.buffer = Some(device.create_buffer(&BufferDescriptor {
            label: Some("bevy_sph particle instances"),
            size: (capacity * size_of::<ParticleInstance>()) as u64,
            usage: BufferUsages::VERTEX | BufferUsages::COPY_DST,
            mapped_at_creation: false,
        }));
        buffer.capacity = capacity;
    }
    if let Some(b) = &buffer.buffer {
        queue.write_buffer(b, 0, bytemuck::cast_slice(&particles.0));
    }
}

#[derive(Resource)]
struct ParticlePipeline {
    shader: Handle<Shader>,
    mesh_pipeline: MeshPipeline,
}

fn init_pipeline(
    mut commands: Commands,
    asset_server: Res<AssetServer>,
    mesh_pipeline: Res<MeshPipeline>,
) {
    commands.insert_resource(ParticlePipeline {
        shader: load_embedded_asset!(asset_server.as_ref(), "particles.wgsl"),
        mesh_pipeline: mesh_pipeline.clone(),
    });
}

impl SpecializedMeshPipeline for ParticlePipeline {
    type Key = MeshPipelineKey;

    fn specialize(
        &self,
        key: Self::Key,
        layout: &MeshVertexBufferLayoutRef,
    ) -> Result<RenderPipelineDescriptor, SpecializedMeshPipelineError> {
        let mut descriptor = self.mesh_pipeline.specialize(key, layout)?;
        descriptor.label = Some("bevy_sph particles".into());
        descriptor.vertex.shader = self.shader.clone();
        descriptor.vertex.buffers.push(VertexBufferLayout {
            array_stride: size_of::<ParticleInstance>() as u64,
            step_mode: VertexStepMode::Instance,
            attributes: vec![
                VertexAttribute {
                    format: VertexFormat::Float32x4,
                    offset: 0,
                    // 0–2 are the mesh's position, normal and uv
                    shader_location: 3,
                },
                VertexAttribute {
                    format: VertexFormat::Float32x4,
                    offset: VertexFormat::Float32x4.size(),
                    shader_location: 4,
                },
            ],
        });
        if let Some(fragment) = descriptor.fragment.as_mut() {
            fragment.shader = self.shader.clone();
        }
        Ok(descriptor)
    }
}

#[allow(clippy::too_many_arguments)]
fn queue_particles(
    draw_functions: Res<DrawFunctions<Transparent3d>>,
    pipeline: Res<ParticlePipeline>,
    mut pipelines: ResMut<SpecializedMeshPipelines<ParticlePipeline>>,
    pipeline_cache: Res<PipelineCache>,
    meshes: Res<RenderAssets<RenderMesh>>,
    render_mesh_instances: Res<RenderMeshInstances>,
    particle_meshes: Query<(Entity, &MainEntity), With<SphParticleMesh>>,
    mut phases: ResMut<ViewSortedRenderPhases<Transparent3d>>,
    views: Query<&ExtractedView>,
    view_key_cache: Res<ViewKeyCache>,
    buffer: Res<ParticleBuffer>,
) {
    if buffer.len == 0 {
        return;
    }
    let draw = draw_functions.read().id::<DrawParticles>();
    for view in &views {
        let Some(phase) = phases.get_mut(&view.retained_view_entity) else {
            continue;
        };
        let Some(&view_key) = view_key_cache.get(&view.retained_view_entity) else {
            continue;
        };
        for (entity, main_entity) in &particle_meshes {
            let Some(instance) = render_mesh_instances.render_mesh_queue_data(*main_entity) else {
                continue;
            };
            let Some(mesh) = meshes.get(instance.mesh_asset_id()) else {
                continue;
            };
            let key = view_key
                | MeshPipelineKey::from_primitive_topology_and_strip_index(
                    mesh.primitive_topology(),
                    mesh.index_format(),
                );
            let Ok(pipeline) = pipelines.specialize(&pipeline_cache, &pipeline, key, &mesh.layout)
            else {
                continue;
            };
            phase.add_retained(Transparent3d {
                sorting_info: TransparentSortingInfo3d::Sorted {
                    mesh_center: Vec3::ZERO,
                    depth_bias: 0.0,
                },
                entity: (entity, *main_entity),
                pipeline,
                draw_function: draw,
                distance: 0.0,
                batch_range: 0..1,
                extra_index: PhaseItemExtraIndex::None,
                indexed: true,
            });
        }
    }
}

type DrawParticles = (
    SetItemPipeline,
    SetMeshViewBindGroup<0>,
    SetMeshViewBindingArrayBindGroup<1>,
    SetMeshBindGroup<2>,
    DrawParticleInstances,
);

struct DrawParticleInstances;

impl<P: PhaseItem> RenderCommand<P> for DrawParticleInstances {
    type Param = (
        SRes<RenderAssets<RenderMesh>>,
        SRes<RenderMeshInstances>,
        SRes<MeshAllocator>,
        SRes<ParticleBuffer>,
    );
    type ViewQuery = ();
    type ItemQuery = ();

    #[inline]
    fn render<'w>(
        item: &P,
        _view: (),
        _entity: Option<()>,
        (meshes, render_mesh_instances, mesh_allocator, particles): SystemParamItem<
            'w,
            '_,
            Self::Param,
        >,
        pass: &mut TrackedRenderPass<'w>,
    ) -> RenderCommandResult {
        let mesh_allocator = mesh_allocator.into_inner();
        let particles = particles.into_inner();
        let Some(instance) = render_mesh_instances.render_mesh_queue_data(item.main_entity())
        else {
            return RenderCommandResult::Skip;
        };
        let Some(gpu_mesh) = meshes.into_inner().get(instance.mesh_asset_id()) else {
            return RenderCommandResult::Skip;
        };
        let (Some(buffer), count) = (particles.buffer.as_ref(), particles.len as u32) else {
            return RenderCommandResult::Skip;
        };
        if count == 0 {
            return RenderCommandResult::Skip;
        }
        let Some(vertices) = mesh_allocator.mesh_vertex_slice(&instance.mesh_asset_id()) else {
            return RenderCommandResult::Skip;
        };
        pass.set_vertex_buffer(0, vertices.buffer.slice(..));
        pass.set_vertex_buffer(1, buffer.slice(..));
        match &gpu_mesh.buffer_info {
            RenderMeshBufferInfo::Indexed {
                index_format,
                count: index_count,
            } => {
                let Some(indices) = mesh_allocator.mesh_index_slice(&instance.mesh_asset_id())
                else {
                    return RenderCommandResult::Skip;
                };
                pass.set_index_buffer(indices.buffer.slice(..), *index_format);
                pass.draw_indexed(
                    indices.range.start..(indices.range.start + index_count),
                    vertices.range.start as i32,
                    0..count,
                );
            }
            RenderMeshBufferInfo::NonIndexed => {
                pass.draw(vertices.range, 0..count);
            }
        }
        RenderCommandResult::Success
    }
}

/// The particle draw is a direct (not GPU-indirect) draw, which Bevy 0.19 allows only in views
/// marked [`NoIndirectDrawing`]: every 3D camera gets the marker when it is spawned.
fn mark_camera(add: On<Add, Camera3d>, mut commands: Commands) {
    commands.entity(add.entity).insert(NoIndirectDrawing);
}
