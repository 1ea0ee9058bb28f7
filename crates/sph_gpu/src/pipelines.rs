//! The WGSL module and one compute pipeline per entry point, all on one bind group layout.

use crate::buffers::BINDINGS;

/// The shader source: the common part and the passes, one module.
pub(crate) fn shader_source() -> String {
    [
        include_str!("shaders/common.wgsl"),
        include_str!("shaders/grid.wgsl"),
        include_str!("shaders/density.wgsl"),
        include_str!("shaders/solve.wgsl"),
        include_str!("shaders/effects.wgsl"),
        include_str!("shaders/forces.wgsl"),
    ]
    .join("\n")
}

/// Workgroup size of every entry point (`WG` in the shaders).
pub(crate) const WORKGROUP: u32 = 256;

/// Counts per scan block (`SCAN_BLOCK` in `grid.wgsl`).
pub(crate) const SCAN_BLOCK: u32 = 1024;

macro_rules! passes {
    ($($variant:ident => $entry:literal,)*) => {
        /// The compute passes, one per entry point of the shader module.
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        pub(crate) enum Pass {
            $($variant,)*
        }

        impl Pass {
            pub(crate) const ALL: &'static [Pass] = &[$(Pass::$variant,)*];

            pub(crate) fn entry_point(self) -> &'static str {
                match self {
                    $(Pass::$variant => $entry,)*
                }
            }
        }
    };
}

passes! {
    ClearGrid => "clear_grid",
    CountCells => "count_cells",
    ScanBlocks => "scan_blocks",
    ScanBlockSums => "scan_block_sums",
    ScanAdd => "scan_add",
    Scatter => "scatter",
    Density => "density",
    FinishDensity => "finish_density",
    WarmDensity => "warm_density",
    WarmDivergence => "warm_divergence",
    ApplyStart => "apply_start",
    ResidualDensity => "residual_density",
    ResidualDivergence => "residual_divergence",
    ReduceDensity => "reduce_density",
    ReduceDivergence => "reduce_divergence",
    ApplyDensity => "apply_density",
    ApplyDivergence => "apply_divergence",
    WcsphPressure => "wcsph_pressure",
    SurfaceNormals => "surface_normals",
    NonPressure => "non_pressure",
    LimitSeparation => "limit_separation",
    Integrate => "integrate",
    FinishSpeed => "finish_speed",
}

/// The bind group layout and the pipelines.
pub(crate) struct Pipelines {
    pub(crate) layout: wgpu::BindGroupLayout,
    pipelines: Vec<wgpu::ComputePipeline>,
}

impl Pipelines {
    /// Compiles the module and creates every pipeline.
    pub(crate) fn new(device: &wgpu::Device) -> Self {
        let entries: Vec<wgpu::BindGroupLayoutEntry> = (0..BINDINGS)
            .map(|binding| wgpu::BindGroupLayoutEntry {
                binding,
                visibility: wgpu::ShaderStages::COMPUTE,
                ty: wgpu::BindingType::Buffer {
                    ty: if binding == 0 {
                        wgpu::BufferBindingType::Uniform
                    } else {
                        wgpu::BufferBindingType::Storage { read_only: false }
                    },
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            })
            .collect();
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("sph_gpu"),
            entries: &entries,
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("sph_gpu"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("sph_gpu"),
            source: wgpu::ShaderSource::Wgsl(shader_source().into()),
        });
        let pipelines = Pass::ALL
            .iter()
            .map(|p| {
                device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                    label: Some(p.entry_point()),
                    layout: Some(&pipeline_layout),
                    module: &module,
                    entry_point: Some(p.entry_point()),
                    compilation_options: wgpu::PipelineCompilationOptions {
                        constants: &[],
                        zero_initialize_workgroup_memory: false,
                    },
                    cache: None,
                })
            })
            .collect();
        Self { layout, pipelines }
    }

    /// The pipeline of `pass`.
    pub(crate) fn get(&self, pass: Pass) -> &wgpu::ComputePipeline {
        &self.pipelines[pass as usize]
    }
}

/// Workgroups for `n` invocations.
pub(crate) fn groups(n: u32) -> u32 {
    n.div_ceil(WORKGROUP)
}
