//! The GPU backend's particle source: the instance buffer filled on the device, by one
//! compute dispatch (`particles_fill.wgsl`), from the GPU world's own position and velocity
//! buffers, with no copy through the CPU.
//!
//! The dispatch is encoded and submitted in the extract schedule. That is the one moment the
//! simulation's buffers are known to hold a finished step: the main world is stopped there,
//! its fixed steps of this frame are submitted to the queue before, and the next frame's are
//! submitted after. With pipelined rendering the render world draws while the main world
//! runs the next frame's steps on the same queue, so a draw that read the simulation's
//! buffers itself could see them half-way through a step; the instance buffer it reads
//! instead is the renderer's own, and stays as the extract left it.

use super::{ParticleBuffer, ParticleInstance};
use bevy::asset::load_embedded_asset;
use bevy::ecs::system::SystemParam;
use bevy::prelude::*;
use bevy::render::{
    render_resource::{
        BindGroup, BindGroupEntries, BindGroupLayoutDescriptor, BindGroupLayoutEntries, BufferId,
        CachedComputePipelineId, ComputePassDescriptor, ComputePipelineDescriptor, PipelineCache,
        ShaderStages, ShaderType, UniformBuffer,
        binding_types::{storage_buffer_read_only_sized, storage_buffer_sized, uniform_buffer},
    },
    renderer::{RenderDevice, RenderQueue},
};

/// Invocations per workgroup of `particles_fill.wgsl`.
const WORKGROUP: u32 = 64;

/// What one fill is asked for ([`GpuFill::fill`]).
#[derive(Clone, Copy, Debug)]
pub(super) struct FillRequest {
    /// Live particles (the GPU world's count).
    pub count: u32,
    /// 0: no colour, 1: speed, 2: `constant_t` for every particle.
    pub color_mode: u32,
    /// Particle radius (m).
    pub radius: f32,
    /// Speed (m/s) at the top of the ramp.
    pub speed_range: f32,
    /// The ramp's parameter for colour mode 2.
    pub constant_t: f32,
}

/// The fill shader's uniform (`Params` in `particles_fill.wgsl`).
#[derive(ShaderType, Clone, Copy, Default)]
struct FillParams {
    count: u32,
    color_mode: u32,
    radius: f32,
    speed_range: f32,
    constant_t: f32,
    row: u32,
}

/// The fill pipeline (queued at render startup).
#[derive(Resource)]
pub(super) struct FillPipeline {
    layout: BindGroupLayoutDescriptor,
    pipeline: CachedComputePipelineId,
}

/// What a bind group was made for: the simulation's two buffers, the instance buffer, the
/// uniform, and the particles bound.
type BindKey = (wgpu::Buffer, wgpu::Buffer, BufferId, BufferId, u32);

/// The fill's uniform, and its bind group kept while the buffers stay the same.
#[derive(Resource, Default)]
pub(super) struct FillState {
    params: UniformBuffer<FillParams>,
    bind_group: Option<(BindKey, BindGroup)>,
}

pub(super) fn init_fill_pipeline(
    mut commands: Commands,
    asset_server: Res<AssetServer>,
    cache: Res<PipelineCache>,
) {
    let layout = BindGroupLayoutDescriptor::new(
        "bevy_sph particles fill",
        &BindGroupLayoutEntries::sequential(
            ShaderStages::COMPUTE,
            (
                storage_buffer_read_only_sized(false, None),
                storage_buffer_read_only_sized(false, None),
                storage_buffer_sized(false, None),
                uniform_buffer::<FillParams>(false),
            ),
        ),
    );
    let pipeline = cache.queue_compute_pipeline(ComputePipelineDescriptor {
        label: Some("bevy_sph particles fill".into()),
        layout: vec![layout.clone()],
        shader: load_embedded_asset!(asset_server.as_ref(), "particles_fill.wgsl"),
        entry_point: Some("fill".into()),
        ..default()
    });
    commands.insert_resource(FillPipeline { layout, pipeline });
}

/// What [`GpuFill::fill`] needs of the render world.
#[derive(SystemParam)]
pub(super) struct GpuFill<'w> {
    device: Res<'w, RenderDevice>,
    queue: Res<'w, RenderQueue>,
    cache: Res<'w, PipelineCache>,
    pipeline: Option<Res<'w, FillPipeline>>,
    state: ResMut<'w, FillState>,
}

impl GpuFill<'_> {
    /// Fills the first `request.count` instances of `buffer` from `positions` and
    /// `velocities` (grown first if needed) and submits the work at once. False if the
    /// pipeline is not compiled yet (the first frame): nothing is filled.
    pub(super) fn fill(
        &mut self,
        buffer: &mut ParticleBuffer,
        positions: &wgpu::Buffer,
        velocities: &wgpu::Buffer,
        request: FillRequest,
    ) -> bool {
        let Some(pipeline) = self.pipeline.as_deref() else {
            return false;
        };
        let Some(compute) = self.cache.get_compute_pipeline(pipeline.pipeline) else {
            return false;
        };
        let count = request.count;
        let instances = buffer.reserve(&self.device, count as usize).clone();
        let groups = count.div_ceil(WORKGROUP);
        let max = self
            .device
            .limits()
            .max_compute_workgroups_per_dimension
            .max(1);
        let (x, y) = (groups.min(max), groups.div_ceil(max));
        self.state.params.set(FillParams {
            count,
            color_mode: request.color_mode,
            radius: request.radius,
            speed_range: request.speed_range.max(1e-6),
            constant_t: request.constant_t,
            row: x * WORKGROUP,
        });
        self.state.params.write_buffer(&self.device, &self.queue);
        let Some(uniform) = self.state.params.buffer().map(|b| b.id()) else {
            return false;
        };
        let key: BindKey = (
            positions.clone(),
            velocities.clone(),
            instances.id(),
            uniform,
            count,
        );
        if self
            .state
            .bind_group
            .as_ref()
            .is_none_or(|(k, _)| *k != key)
        {
            let Some(params) = self.state.params.binding() else {
                return false;
            };
            let group = self.device.create_bind_group(
                "bevy_sph particles fill",
                &self.cache.get_bind_group_layout(&pipeline.layout),
                // the live particles only: the bindings stay within the device's limit as long
                // as the instances do (`gpu_fill_fits`), whatever the buffers' capacities
                &BindGroupEntries::sequential((
                    sized(positions, 16 * u64::from(count)),
                    sized(velocities, 16 * u64::from(count)),
                    sized(&instances, 32 * u64::from(count)),
                    params,
                )),
            );
            self.state.bind_group = Some((key, group));
        }
        let Some((_, group)) = &self.state.bind_group else {
            return false;
        };
        let mut encoder =
            self.device
                .wgpu_device()
                .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                    label: Some("bevy_sph particles fill"),
                });
        {
            let mut pass = encoder.begin_compute_pass(&ComputePassDescriptor {
                label: Some("bevy_sph particles fill"),
                timestamp_writes: None,
            });
            pass.set_pipeline(compute);
            pass.set_bind_group(0, Some(&**group), &[]);
            if groups > 0 {
                pass.dispatch_workgroups(x, y, 1);
            }
        }
        self.queue.submit([encoder.finish()]);
        buffer.len = count as usize;
        true
    }
}

/// The first `bytes` of `buffer` as a binding (all of it if `bytes` is 0).
fn sized(buffer: &wgpu::Buffer, bytes: u64) -> wgpu::BufferBinding<'_> {
    wgpu::BufferBinding {
        buffer,
        offset: 0,
        size: std::num::NonZero::new(bytes),
    }
}

/// The instance layout the shader writes: 32 bytes, as `Instance` in `particles_fill.wgsl`.
const _: () = assert!(size_of::<ParticleInstance>() == 32);
