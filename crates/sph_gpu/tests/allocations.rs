//! What a GPU step allocates on the CPU, counted by a global allocator. This crate's own code
//! allocates nothing per step once warm: every buffer is created with the world, the uniform
//! block is rewritten in place, and the convergence counters are read straight out of the
//! mapped staging buffer (`map_with`). What remains is wgpu's and the driver's: recording and
//! submitting the command buffers (compute-pass encoding, resource tracking and barriers,
//! `Queue::write_buffer`), measured on lavapipe at 337 allocations and 81 KB per step, the
//! same at 1,000 and 8,000 particles (a `perf` malloc probe puts them under
//! `wgpu_core::command`). A fixed number per step whatever the particle count is the bound
//! this test holds.

mod common;
use common::*;
use sph::prelude::*;
use sph_gpu::GpuWorld;
use sph_test_support::counting_alloc::CountingAllocator;

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator::new();

const STEPS: usize = 20;

/// Allocations and bytes per warm step of a block of `counts` particles in a tank, with the
/// game's water effects; also the density iterations per step (a fair comparison needs the
/// same number of solver passes).
fn per_step(ctx: &sph_gpu::GpuContext, counts: [u32; 3]) -> (f64, f64, f64) {
    let r = 0.01;
    let size = Vec3::new(40.0, 30.0, 40.0) * 2.0 * r;
    let settings = SimulationSettings {
        particle_radius: r,
        solver: dfsph(0.05, 0.1),
        ..Default::default()
    };
    let mut cpu = tank_with_block(settings, size, counts);
    cpu.set_effects(vec![EffectSpec::GAME_WATER[0]]).unwrap();
    let mut gpu = GpuWorld::from_world(ctx, &cpu).expect("GPU world");
    for _ in 0..10 {
        gpu.step(0.001).expect("GPU step");
    }
    let (iterations, counted) = GLOBAL.count(|| {
        let mut iterations = 0;
        for _ in 0..STEPS {
            iterations += gpu.step(0.001).expect("GPU step").pressure_iterations;
        }
        iterations
    });
    let steps = STEPS as f64;
    (
        counted.count as f64 / steps,
        counted.bytes as f64 / steps,
        iterations as f64 / steps,
    )
}

#[test]
fn a_gpu_step_allocates_a_fixed_amount_whatever_the_particle_count() {
    let Some(ctx) = gpu() else { return };
    let small = per_step(&ctx, [10, 10, 10]);
    let large = per_step(&ctx, [20, 20, 20]);
    eprintln!(
        "per step: 1,000 particles {:.1} allocations / {:.0} B ({:.1} it), \
         8,000 particles {:.1} / {:.0} B ({:.1} it)",
        small.0, small.1, small.2, large.0, large.1, large.2
    );
    // 8 times the particles: what scales with them would show as 8 times the bytes
    assert!(
        large.1 <= 1.5 * small.1 + 4096.0,
        "bytes per step grow with the particle count: {:.0} → {:.0}",
        small.1,
        large.1
    );
    assert!(
        large.0 <= 1.5 * small.0 + 20.0,
        "allocations per step grow with the particle count: {:.1} → {:.1}",
        small.0,
        large.0
    );
}
