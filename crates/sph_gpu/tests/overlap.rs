//! A compressed start (fluid at half the rest spacing, eight times the rest density): far
//! more neighbours than a neighbour list holds, so the GPU walks the grid for those particles;
//! the densities are the CPU's, and the separation-speed guard holds the speeds the pressure
//! solve gives at its limit on both.

mod common;
use common::*;
use sph::emitter::lattice;
use sph::prelude::*;
use sph_gpu::GpuWorld;

#[test]
fn overlapping_fluid_densities_match_the_cpu_and_the_guard_holds() {
    let Some(ctx) = gpu() else { return };
    let r = 0.02;
    let d = 2.0 * r;
    let settings = SimulationSettings {
        particle_radius: r,
        solver: dfsph(0.05, 0.1),
        ..Default::default()
    };
    let size = Vec3::splat(14.0 * d);
    let mut cpu = tank_with_block(settings, size, [6, 6, 6]);
    // a clump at half the spacing in the middle of the resting block
    let clump = lattice(Vec3::splat(4.0 * d + 0.25 * d), [4, 4, 4], 0.5 * d);
    cpu.add_particles(clump.into_iter().map(|p| (p, Vec3::ZERO)));
    let n0 = cpu.len();
    let mut gpu = GpuWorld::from_world(&ctx, &cpu).expect("GPU world");
    let g = gpu.step(0.002).expect("GPU step");
    let c = cpu.step(0.002);
    eprintln!(
        "densest ρ/ρ0 − 1: GPU {:.4} CPU {:.4}; mean compression GPU {:.5} CPU {:.5}; mean \
         neighbours GPU {:.1} CPU {:.1}; separation guard GPU {} CPU {}; fastest GPU {:.2} CPU {:.2} m/s",
        g.density_error_max,
        c.density_error_max,
        g.density_error_avg,
        c.density_error_avg,
        g.mean_neighbors,
        c.mean_neighbors,
        g.pressure_clamped,
        c.pressure_clamped,
        g.max_speed,
        c.max_speed
    );
    assert!(g.density_error_max > 4.0, "the clump is compressed");
    assert!((g.density_error_max / c.density_error_max - 1.0).abs() < 1e-3);
    assert!((g.density_error_avg / c.density_error_avg - 1.0).abs() < 1e-3);
    assert!((g.mean_neighbors - c.mean_neighbors).abs() < 1e-3 * c.mean_neighbors);
    let limit = StepGuards::default().max_separation_speed;
    assert!(
        g.pressure_clamped > 0 && c.pressure_clamped > 0,
        "the guard acted"
    );
    assert!(
        g.max_speed <= limit * 1.001,
        "GPU speed {} above the guard",
        g.max_speed
    );
    let mut gpu_densities = gpu.densities().expect("read-back");
    let mut cpu_densities = cpu.densities().to_vec();
    gpu_densities.sort_by(f32::total_cmp);
    cpu_densities.sort_by(f32::total_cmp);
    let worst = gpu_densities
        .iter()
        .zip(&cpu_densities)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f32, f32::max);
    assert!(worst < 1e-4, "sorted densities differ by {worst}");
    for _ in 0..30 {
        gpu.step(0.002).expect("GPU step");
    }
    assert_eq!(gpu.len(), n0, "nothing lost");
    assert!(
        gpu.positions()
            .expect("read-back")
            .iter()
            .all(|p| p.is_finite())
    );
}
