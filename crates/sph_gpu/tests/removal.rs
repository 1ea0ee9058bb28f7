//! Particles leave the GPU world exactly as they leave the CPU world: non-finite ones are
//! quarantined, those outside the domain or in a kill volume removed, each counted in the
//! same `StepStats` field; emitters add the same particles as on the CPU, up to the budget (the
//! same per step until the first removal; then each refills what its kill volume took).

mod common;
use common::*;
use sph::prelude::*;
use sph_gpu::GpuWorld;

#[test]
fn non_finite_and_out_of_domain_particles_are_removed_and_counted_like_the_cpu() {
    let Some(ctx) = gpu() else { return };
    let r = 0.02;
    let d = 2.0 * r;
    let size = Vec3::new(10.0 * d, 10.0 * d, 10.0 * d);
    let settings = SimulationSettings {
        particle_radius: r,
        solver: dfsph(0.05, 0.1),
        domain: Aabb::new(Vec3::splat(-0.1), size + Vec3::splat(0.1)),
        ..Default::default()
    };
    let mut cpu = tank_with_block(settings, size, [5, 5, 5]);
    let n0 = cpu.len();
    cpu.particles.velocity[3] = Vec3::new(f32::NAN, 0.0, 0.0);
    cpu.particles.position[7] = Vec3::new(f32::INFINITY, 0.1, 0.1);
    cpu.particles.position[11] = Vec3::new(0.2, 5.0, 0.2);
    let mut gpu = GpuWorld::from_world(&ctx, &cpu).expect("GPU world");
    let g = gpu.step(0.002).expect("GPU step");
    let c = cpu.step(0.002);
    assert_eq!(
        (g.non_finite, g.removed),
        (2, 1),
        "GPU quarantine and domain"
    );
    assert_eq!(
        (c.non_finite, c.removed),
        (2, 1),
        "CPU quarantine and domain"
    );
    assert_eq!(gpu.len(), n0 - 3);
    assert_eq!(g.fluid_particles, c.fluid_particles);
    let s = gpu.read_state().expect("read-back");
    assert_eq!(s.positions.len(), n0 - 3);
    assert!(s.positions.iter().all(|p| p.is_finite()));
    assert!(s.velocities.iter().all(|v| v.is_finite()));
    let mut ids = s.ids.clone();
    ids.sort_unstable();
    assert!(
        !ids.contains(&3) && !ids.contains(&7) && !ids.contains(&11),
        "{ids:?}"
    );
    for _ in 0..20 {
        let g = gpu.step(0.002).expect("GPU step");
        assert_eq!((g.non_finite, g.removed), (0, 0));
    }
    assert_eq!(gpu.len(), n0 - 3);
}

/// A nozzle 0.5 m up pouring down at 2 m/s.
fn nozzle() -> NozzleEmitter {
    NozzleEmitter {
        position: Vec3::new(0.0, 0.5, 0.0),
        direction: Vec3::NEG_Y,
        radius: 0.1,
        speed: 2.0,
        rate: None,
        enabled: true,
    }
}

/// A scene that starts empty (the app's teapot pours from an emitter) hands its particles back
/// to the CPU before and after the first ones are emitted: the empty read-back is not cast in
/// place (an empty `Vec<u8>` is not 4-aligned).
#[test]
fn an_empty_world_and_its_first_emitted_particles_hand_back_to_the_cpu() {
    let Some(ctx) = gpu() else { return };
    let settings = SimulationSettings {
        particle_radius: 0.02,
        solver: dfsph(0.05, 0.1),
        max_particles: 100,
        ..Default::default()
    };
    let mut cpu = FluidWorld::new(settings).expect("settings");
    cpu.add_emitter(nozzle());
    let mut gpu = GpuWorld::from_world(&ctx, &cpu).expect("GPU world");
    assert_eq!(gpu.len(), 0);
    gpu.write_to(&mut cpu).expect("empty hand-back");
    assert!(cpu.is_empty());
    assert!(
        gpu.read_state()
            .expect("empty read-back")
            .positions
            .is_empty()
    );
    let mut steps = 0;
    while gpu.is_empty() && steps < 50 {
        gpu.step(0.002).expect("GPU step");
        steps += 1;
    }
    let n = gpu.len();
    assert!(n > 0, "the emitter emitted within {steps} steps");
    gpu.write_to(&mut cpu).expect("hand-back");
    assert_eq!(cpu.len(), n);
    assert!(cpu.positions().iter().all(|p| p.y > 0.3 && p.is_finite()));
}

#[test]
fn emitter_budget_and_kill_volume_counts_follow_the_cpu() {
    let Some(ctx) = gpu() else { return };
    let r = 0.02;
    let settings = SimulationSettings {
        particle_radius: r,
        solver: dfsph(0.05, 0.1),
        max_particles: 150,
        ..Default::default()
    };
    let mut cpu = FluidWorld::new(settings).expect("settings");
    cpu.add_emitter(nozzle());
    cpu.kill_volumes.push(KillVolume {
        region: Aabb::new(Vec3::new(-1.0, -1.0, -1.0), Vec3::new(1.0, -0.6, 1.0)),
    });
    let mut gpu = GpuWorld::from_world(&ctx, &cpu).expect("GPU world");
    assert_eq!(gpu.capacity(), 150, "the budget sizes the buffers");
    let (mut emitted, mut removed) = ((0, 0), (0, 0));
    let mut most = 0;
    for step in 0..300 {
        let g = gpu.step(0.002).expect("GPU step");
        let c = cpu.step(0.002);
        if removed.0 + removed.1 + g.removed + c.removed == 0 {
            // until the first removal the room in the budget is the same on both
            assert_eq!(g.emitted, c.emitted, "step {step}: emitted");
        }
        emitted.0 += g.emitted;
        emitted.1 += c.emitted;
        removed.0 += g.removed;
        removed.1 += c.removed;
        assert!(gpu.len() <= 150, "budget");
        assert_eq!(
            gpu.len(),
            emitted.0 - removed.0,
            "step {step}: counts add up"
        );
        most = most.max(gpu.len());
    }
    eprintln!(
        "emitted GPU {} CPU {}, removed GPU {} CPU {}, most at once {most}",
        emitted.0, emitted.1, removed.0, removed.1
    );
    assert_eq!(most, 150, "the budget was reached");
    assert!(removed.0 > 100, "the kill volume removed the stream");
    let (a, b) = (removed.0 as f64, removed.1 as f64);
    assert!((a / b - 1.0).abs() < 0.05, "removed GPU {a} vs CPU {b}");
    assert!((emitted.0 as f64 / emitted.1 as f64 - 1.0).abs() < 0.05);
}

#[test]
fn asynchronous_position_read_back_arrives_after_the_next_step_with_the_requested_state() {
    let Some(ctx) = gpu() else { return };
    let r = 0.02;
    let d = 2.0 * r;
    let settings = SimulationSettings {
        particle_radius: r,
        solver: dfsph(0.05, 0.1),
        ..Default::default()
    };
    let cpu = tank_with_block(settings, Vec3::splat(10.0 * d), [5, 5, 5]);
    let mut gpu = GpuWorld::from_world(&ctx, &cpu).expect("GPU world");
    gpu.step(0.002).expect("GPU step");
    let now = gpu.positions().expect("read-back");
    let pending = gpu.request_positions();
    assert_eq!(pending.step(), gpu.step_count());
    gpu.step(0.002).expect("GPU step");
    let Ok(later) = gpu.take_positions(pending).expect("device") else {
        panic!("not ready after a step");
    };
    assert_eq!(later, now, "the positions as they were when requested");
    assert_ne!(
        gpu.positions().expect("read-back"),
        now,
        "the step moved the water"
    );
}
