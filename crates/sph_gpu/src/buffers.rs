//! The GPU buffers of a world, their bind group, and the device limits they must fit.

use crate::error::GpuError;
use crate::params::{Params, slot};
use crate::pipelines::{SCAN_BLOCK, WORKGROUP, groups};

/// Bindings of the layout (binding 0 the uniform block, 1.. storage buffers).
pub(crate) const BINDINGS: u32 = 24;

/// Storage buffers bound at once (`max_storage_buffers_per_shader_stage` must allow them).
pub(crate) const STORAGE_BUFFERS: u32 = BINDINGS - 1;

/// Neighbour list entries per particle (fluid and boundary): a particle with more walks the
/// grid in every pass of the step instead (resting water has about 32 fluid neighbours, and
/// up to about 20 boundary ones in a corner).
pub const LIST_ENTRIES: u32 = 64;

/// Sizes of a world's buffers.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Sizes {
    /// Fluid particle capacity.
    pub capacity: u32,
    /// Buckets T (the tables hold T + 1 entries).
    pub table: u32,
    /// Boundary particles.
    pub boundary: u32,
    /// Neighbour list entries per particle (0: no lists).
    pub list_entries: u32,
    /// True if the surface normals are needed (surface tension on): one `vec4` per particle,
    /// else a placeholder of one entry.
    pub normals: bool,
}

impl Sizes {
    /// The list entries per particle that fit the device: [`LIST_ENTRIES`] if the lists fit
    /// one storage binding, else 0 (every pass walks the grid).
    pub(crate) fn lists_for(capacity: u32, limits: &wgpu::Limits) -> u32 {
        let bytes = 4 * LIST_ENTRIES as u64 * capacity.max(1) as u64;
        if bytes
            <= limits
                .max_storage_buffer_binding_size
                .min(limits.max_buffer_size)
        {
            LIST_ENTRIES
        } else {
            0
        }
    }

    fn scan_blocks(&self) -> u32 {
        (self.table + 1).div_ceil(SCAN_BLOCK)
    }

    /// Checks the sizes against the device's limits; the error names the limit and the
    /// particle count.
    pub(crate) fn check(&self, limits: &wgpu::Limits, particles: usize) -> Result<(), GpuError> {
        let exceeded = |limit, needed: u64, allowed: u64| {
            if needed > allowed {
                Err(GpuError::LimitExceeded {
                    limit,
                    needed,
                    allowed,
                    particles,
                })
            } else {
                Ok(())
            }
        };
        let largest = [
            16 * self.capacity as u64,
            4 * (self.table as u64 + 1),
            16 * self.boundary.max(1) as u64,
        ]
        .into_iter()
        .max()
        .unwrap_or(0);
        exceeded(
            "max_storage_buffer_binding_size",
            largest,
            limits.max_storage_buffer_binding_size,
        )?;
        exceeded("max_buffer_size", largest, limits.max_buffer_size)?;
        exceeded(
            "max_storage_buffers_per_shader_stage",
            STORAGE_BUFFERS as u64,
            limits.max_storage_buffers_per_shader_stage as u64,
        )?;
        let dispatch = groups(self.capacity)
            .max(groups(self.table + 1))
            .max(self.scan_blocks());
        exceeded(
            "max_compute_workgroups_per_dimension",
            dispatch as u64,
            limits.max_compute_workgroups_per_dimension as u64,
        )?;
        exceeded(
            "max_compute_invocations_per_workgroup",
            WORKGROUP as u64,
            limits.max_compute_invocations_per_workgroup as u64,
        )?;
        exceeded(
            "max_compute_workgroup_size_x",
            WORKGROUP as u64,
            limits.max_compute_workgroup_size_x as u64,
        )?;
        // shared_a (vec4 × WG), shared_u (u32 × WG), shared_flag
        exceeded(
            "max_compute_workgroup_storage_size",
            (WORKGROUP * 20 + 4) as u64,
            limits.max_compute_workgroup_storage_size as u64,
        )?;
        exceeded(
            "max_uniform_buffer_binding_size",
            std::mem::size_of::<Params>() as u64,
            limits.max_uniform_buffer_binding_size,
        )
    }
}

/// Every buffer of a world.
pub(crate) struct Buffers {
    pub params: wgpu::Buffer,
    pub pos: wgpu::Buffer,
    pub vel: wgpu::Buffer,
    pub kappa: wgpu::Buffer,
    pub ids: wgpu::Buffer,
    pub spos: wgpu::Buffer,
    pub svel: wgpu::Buffer,
    pub skappa: wgpu::Buffer,
    pub sids: wgpu::Buffer,
    pub fields: wgpu::Buffer,
    pub vtmp: wgpu::Buffer,
    pub bpos: wgpu::Buffer,
    pub bvel: wgpu::Buffer,
    pub bstart: wgpu::Buffer,
    pub control: wgpu::Buffer,
    /// Mappable copy of `control`.
    pub control_staging: wgpu::Buffer,
    pub bind_group: wgpu::BindGroup,
}

impl Buffers {
    /// Creates the buffers (contents zero) and their bind group.
    pub(crate) fn new(device: &wgpu::Device, layout: &wgpu::BindGroupLayout, s: Sizes) -> Self {
        let storage = wgpu::BufferUsages::STORAGE
            | wgpu::BufferUsages::COPY_DST
            | wgpu::BufferUsages::COPY_SRC;
        let make = |label: &str, bytes: u64, usage| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: bytes.max(16),
                usage,
                mapped_at_creation: false,
            })
        };
        let cap = s.capacity.max(1) as u64;
        let cells = s.table as u64 + 1;
        let nb = s.boundary.max(1) as u64;
        let params = make(
            "params",
            std::mem::size_of::<Params>() as u64,
            wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        );
        let pos = make("pos", 16 * cap, storage);
        let vel = make("vel", 16 * cap, storage);
        let kappa = make("kappa", 8 * cap, storage);
        let ids = make("ids", 4 * cap, storage);
        let spos = make("spos", 16 * cap, storage);
        let svel = make("svel", 16 * cap, storage);
        let skappa = make("skappa", 8 * cap, storage);
        let sids = make("sids", 4 * cap, storage);
        let cell_count = make("cell_count", 4 * cells, storage);
        let cell_start = make("cell_start", 4 * cells, storage);
        let pkey = make("pkey", 8 * cap, storage);
        let fields = make("fields", 16 * cap, storage);
        let delta = make("delta", 4 * cap, storage);
        let vtmp = make("vtmp", 16 * cap, storage);
        let bpos = make("bpos", 16 * nb, storage);
        let bvel = make("bvel", 16 * nb, storage);
        let bstart = make("bstart", 4 * cells, storage);
        let partials = make("partials", 16 * groups(cap as u32) as u64, storage);
        let control = make("control", 4 * slot::COUNT as u64, storage);
        let scan_sums = make("scan_sums", 4 * s.scan_blocks() as u64, storage);
        let nbr = make("nbr", 4 * cap * s.list_entries as u64, storage);
        let nbr_count = make(
            "nbr_count",
            if s.list_entries > 0 { 4 * cap } else { 0 },
            storage,
        );
        let normal = make("normal", if s.normals { 16 * cap } else { 16 }, storage);
        let control_staging = make(
            "control_staging",
            4 * slot::COUNT as u64,
            wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        );
        let bound = [
            &params,
            &pos,
            &vel,
            &kappa,
            &ids,
            &spos,
            &svel,
            &skappa,
            &sids,
            &cell_count,
            &cell_start,
            &pkey,
            &fields,
            &delta,
            &vtmp,
            &bpos,
            &bvel,
            &bstart,
            &partials,
            &control,
            &scan_sums,
            &nbr,
            &nbr_count,
            &normal,
        ];
        debug_assert_eq!(bound.len() as u32, BINDINGS);
        let entries: Vec<wgpu::BindGroupEntry> = bound
            .iter()
            .enumerate()
            .map(|(i, b)| wgpu::BindGroupEntry {
                binding: i as u32,
                resource: b.as_entire_binding(),
            })
            .collect();
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("sph_gpu"),
            layout,
            entries: &entries,
        });
        Self {
            params,
            pos,
            vel,
            kappa,
            ids,
            spos,
            svel,
            skappa,
            sids,
            fields,
            vtmp,
            bpos,
            bvel,
            bstart,
            control,
            control_staging,
            bind_group,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limits_are_named_with_the_particle_count() {
        let sizes = Sizes {
            capacity: 1_000_000,
            table: 1 << 21,
            boundary: 10_000,
            list_entries: 0,
            normals: false,
        };
        let mut limits = wgpu::Limits::defaults();
        limits.max_storage_buffers_per_shader_stage = 32;
        limits.max_storage_buffer_binding_size = 1 << 30;
        limits.max_buffer_size = 1 << 30;
        assert_eq!(sizes.check(&limits, 1_000_000), Ok(()));
        limits.max_storage_buffer_binding_size = 1 << 23;
        let e = sizes.check(&limits, 1_000_000).unwrap_err();
        assert_eq!(
            e,
            GpuError::LimitExceeded {
                limit: "max_storage_buffer_binding_size",
                needed: 16_000_000,
                allowed: 1 << 23,
                particles: 1_000_000,
            }
        );
        assert!(e.to_string().contains("1000000 particles"), "{e}");
        let webgl = wgpu::Limits::downlevel_defaults();
        let small = Sizes {
            capacity: 1000,
            table: 2048,
            boundary: 100,
            list_entries: 0,
            normals: false,
        };
        let e = small.check(&webgl, 1000).unwrap_err();
        assert!(
            matches!(
                e,
                GpuError::LimitExceeded {
                    limit: "max_storage_buffers_per_shader_stage",
                    ..
                }
            ),
            "{e}"
        );
        let huge = Sizes {
            capacity: 40_000_000,
            table: 1 << 27,
            boundary: 0,
            list_entries: 0,
            normals: false,
        };
        limits.max_storage_buffer_binding_size = 1 << 32;
        limits.max_buffer_size = 1 << 32;
        let e = huge.check(&limits, 40_000_000).unwrap_err();
        assert!(
            e.to_string()
                .contains("max_compute_workgroups_per_dimension"),
            "{e}"
        );
    }
}
