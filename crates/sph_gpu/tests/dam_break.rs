//! The dam break of `tests/tests/dam_break.rs` at half its resolution (840 particles): the
//! column settles behind a gate on the GPU, then the settled state runs on the GPU and on the
//! CPU. The GPU's surge front follows the experiments of Koshizuka & Oka 1996 and Martin &
//! Moyce 1952 (`sph_test_support::reference`) within the CPU
//! test's ±15 % band for T = t·sqrt(2g/L) in [0.5, 2.5], and the CPU's front within 10 %.

mod common;
use common::*;
use sph::prelude::*;
use sph_gpu::GpuWorld;
use sph_test_support::reference::{dam_break_front, interpolate};
use sph_test_support::tank::gate;

#[test]
fn dam_break_front_on_the_gpu_follows_experiments_and_the_cpu() {
    let Some(ctx) = gpu() else { return };
    let r = 0.01;
    let d = 2.0 * r;
    let (nx, ny, nz) = (10, 21, 4);
    let settings = SimulationSettings {
        particle_radius: r,
        solver: dfsph(0.05, 0.1),
        time_step: TimeStepMode::Cfl {
            cfl: 0.4,
            dt_min: 1.0e-5,
            dt_max: 1.0e-3,
        },
        ..Default::default()
    };
    let gap = sph::sampling::WALL_REST_GAP * d;
    let depth = (nz - 1) as f32 * d + 2.0 * gap;
    let first = Vec3::new(2.0 * d, 2.0 * d, gap);
    let mut cpu = tank_with_block_at(settings, Vec3::new(1.0, 0.6, depth), first, [nx, ny, nz]);
    let gate_x = (nx + 1) as f32 * d + gap;
    // the column settles behind the gate on the GPU; the settled state starts both runs
    let gate = cpu.add_boundary(gate(gate_x, 0.6, depth, nz + 2, d));
    let mut settle = GpuWorld::from_world(&ctx, &cpu).expect("GPU world");
    for _ in 0..150 {
        settle.advance(0.002).expect("GPU frame");
    }
    settle.write_to(&mut cpu).expect("read-back");
    drop(settle);
    cpu.boundaries.remove(gate);
    cpu.particles
        .velocity
        .iter_mut()
        .for_each(|v| *v = Vec3::ZERO);
    let l = extent(cpu.positions(), 0);
    let h = extent(cpu.positions(), 1);
    eprintln!("column L = {l:.4} m, H = {h:.4} m, H/L = {:.3}", h / l);
    assert!((h / l - 2.0).abs() < 0.2, "the reference is for H = 2L");
    let mut gpu = GpuWorld::from_world(&ctx, &cpu).expect("GPU world");
    let n0 = cpu.len();
    let t0 = cpu.time();
    let time_scale = (2.0 * 9.81 / l as f64).sqrt();
    let (mut g_curve, mut c_curve) = (vec![(0.0, 1.0)], vec![(0.0, 1.0)]);
    let (mut steps, mut iterations) = (0u32, 0u32);
    let clock = std::time::Instant::now();
    while (gpu.time() - t0) * time_scale < 2.6 {
        let f = gpu.advance(0.002).expect("GPU frame");
        steps += f.substeps;
        iterations += f.pressure_iterations;
        let x = gpu.positions().expect("read-back");
        assert!(x.iter().all(|p| p.is_finite()), "GPU positions finite");
        g_curve.push(((gpu.time() - t0) * time_scale, (extent(&x, 0) / l) as f64));
    }
    let gpu_s = clock.elapsed().as_secs_f64();
    while (cpu.time() - t0) * time_scale < 2.6 {
        cpu.advance(0.002);
        c_curve.push((
            (cpu.time() - t0) * time_scale,
            (extent(cpu.positions(), 0) / l) as f64,
        ));
    }
    eprintln!(
        "GPU: {steps} steps, {:.1} ms/step, {:.1} density iterations/step",
        gpu_s * 1e3 / steps as f64,
        iterations as f64 / steps as f64
    );
    assert_eq!(gpu.len(), n0, "no particle lost on the GPU");
    let (ko, mm) = dam_break_front();
    for t in [0.5, 1.0, 1.5, 2.0, 2.5] {
        let z = interpolate(&g_curve, t).expect("simulated far enough");
        let zc = interpolate(&c_curve, t).expect("simulated far enough");
        let refs: Vec<f64> = [interpolate(&ko, t), interpolate(&mm, t)]
            .into_iter()
            .flatten()
            .collect();
        let lo = refs.iter().cloned().fold(f64::MAX, f64::min) * 0.85;
        let hi = refs.iter().cloned().fold(f64::MIN, f64::max) * 1.15;
        eprintln!("T {t:.1}: GPU Z {z:.3}, CPU Z {zc:.3}, reference {refs:?}");
        assert!(
            z >= lo && z <= hi,
            "GPU front Z = {z:.3} at T = {t}, outside [{lo:.3}, {hi:.3}]"
        );
        assert!(
            (z / zc - 1.0).abs() < 0.10,
            "GPU front {z:.3} vs CPU {zc:.3} at T = {t}"
        );
    }
}
