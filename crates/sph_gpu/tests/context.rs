//! A GPU world on a device the host already holds (as the plugin will pass Bevy's
//! `RenderDevice`) steps like one on the backend's own headless device.

mod common;
use common::*;
use sph::prelude::*;
use sph_gpu::{GpuContext, GpuWorld};

#[test]
fn a_host_device_steps_the_same_scene_as_the_headless_one() {
    let Some(own) = gpu() else { return };
    let host = GpuContext::from_device(
        own.device().clone(),
        own.queue().clone(),
        own.adapter_info().clone(),
    );
    assert_eq!(host.describe(), own.describe());
    let r = 0.02;
    let settings = SimulationSettings {
        particle_radius: r,
        solver: dfsph(0.05, 0.1),
        ..Default::default()
    };
    let cpu = tank_with_block(settings, Vec3::splat(20.0 * r), [5, 5, 5]);
    let mut a = GpuWorld::from_world(&own, &cpu).expect("GPU world");
    let mut b = GpuWorld::from_world(&host, &cpu).expect("GPU world on the host device");
    for _ in 0..10 {
        let (sa, sb) = (a.step(0.002).expect("step"), b.step(0.002).expect("step"));
        assert_eq!(sa.fluid_particles, sb.fluid_particles);
        assert!(
            (sa.max_speed - sb.max_speed).abs() < 1e-4,
            "{} {}",
            sa.max_speed,
            sb.max_speed
        );
        assert!((sa.density_error_avg - sb.density_error_avg).abs() < 1e-5);
    }
    // free fall of the resting block for 20 ms: v = g t within the solver's touch
    assert!(
        (a.last_stats().max_speed - 9.81 * 0.02).abs() < 0.02,
        "{}",
        a.last_stats().max_speed
    );
}
