//! Shared helpers of the GPU tests: the device (or a failure saying how to get one) and the
//! scenes, built like the CPU integration tests build theirs.

#![allow(dead_code)]

use sph::prelude::*;
use sph_gpu::GpuContext;

/// The headless device, or `None` if `SPH_SKIP_GPU_TESTS=1` asks to skip. Without a device
/// (and without the variable) the test fails, saying how to install lavapipe.
pub fn gpu() -> Option<GpuContext> {
    if std::env::var("SPH_SKIP_GPU_TESTS").is_ok_and(|v| v == "1") {
        eprintln!("SPH_SKIP_GPU_TESTS=1: GPU test skipped");
        return None;
    }
    match GpuContext::headless() {
        Ok(ctx) => {
            eprintln!("adapter: {}", ctx.describe());
            Some(ctx)
        }
        Err(e) => panic!(
            "{e}\nThe GPU tests need a Vulkan, Metal or DX12 adapter. On Debian/Ubuntu install \
             Mesa's software driver: `apt-get install mesa-vulkan-drivers`; or set \
             SPH_SKIP_GPU_TESTS=1 to skip them."
        ),
    }
}

/// A closed single-layer tank of boundary particles with inner walls at [0, size], and a
/// block of fluid at rest on the walls' lattice starting at `first`, `counts` particles per
/// axis (`sph_test_support::tank`, as the CPU integration tests build theirs).
pub fn tank_with_block_at(
    settings: SimulationSettings,
    size: Vec3,
    first: Vec3,
    counts: [u32; 3],
) -> FluidWorld {
    sph_test_support::tank::tank_with_moving_block(settings, size, first, counts, |_| Vec3::ZERO)
}

/// Like [`tank_with_block_at`], the block two spacings from the walls.
pub fn tank_with_block(settings: SimulationSettings, size: Vec3, counts: [u32; 3]) -> FluidWorld {
    sph_test_support::tank::tank_with_block(settings, size, counts)
}

/// DFSPH with these tolerances (per cent), as the CPU integration tests use it.
pub fn dfsph(density_pct: f32, divergence_pct: f32) -> SolverSettings {
    SolverSettings::Dfsph {
        max_density_error_pct: density_pct,
        min_iterations: 2,
        max_iterations: 200,
        divergence_solve: true,
        max_divergence_error_pct: divergence_pct,
        max_divergence_iterations: 100,
        warm_start: true,
    }
}

/// Edge of the bulk along an axis: the coordinate beyond which fewer than 0.5 % of the
/// particles lie (as `sph_cli::accuracy::scenes::extent`).
pub fn extent(points: &[Vec3], axis: usize) -> f32 {
    let mut xs: Vec<f32> = points.iter().map(|p| p[axis]).collect();
    if xs.is_empty() {
        return 0.0;
    }
    xs.sort_by(f32::total_cmp);
    xs[xs.len() - 1 - xs.len() / 200]
}

/// Mean of a slice.
pub fn mean(x: &[f32]) -> f32 {
    x.iter().sum::<f32>() / x.len().max(1) as f32
}
