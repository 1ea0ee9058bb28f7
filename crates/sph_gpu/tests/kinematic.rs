//! A kinematic wall (a paddle of boundary particles moving at 0.5 m/s) pushes water along a
//! tank: on the GPU the paddle is placed anew every step from its pose, its velocity enters
//! the solves, and the water's centre of mass follows the CPU's run of the same start.

mod common;
use common::*;
use sph::boundary::{BoundaryMotion, BoundarySet, Pose};
use sph::prelude::*;
use sph_gpu::GpuWorld;

fn centre(points: &[Vec3]) -> Vec3 {
    points.iter().copied().sum::<Vec3>() / points.len() as f32
}

#[test]
fn kinematic_paddle_pushes_the_water_like_on_the_cpu() {
    let Some(ctx) = gpu() else { return };
    let r = 0.02;
    let d = 2.0 * r;
    let settings = SimulationSettings {
        particle_radius: r,
        solver: dfsph(0.05, 0.1),
        ..Default::default()
    };
    let size = Vec3::new(20.0 * d, 10.0 * d, 8.0 * d);
    let mut cpu = tank_with_block_at(
        settings,
        size,
        Vec3::new(4.0 * d, 2.0 * d, 2.0 * d),
        [8, 5, 5],
    );
    // a paddle across the tank, one spacing apart, left of the water
    let points: Vec<Vec3> = (0..10)
        .flat_map(|j| (0..9).map(move |k| Vec3::new(0.0, j as f32 * d, k as f32 * d)))
        .collect();
    let mut paddle = BoundarySet::new(
        "paddle",
        BoundaryMotion::Kinematic,
        points,
        Pose {
            translation: Vec3::new(2.0 * d, 0.0, 0.0),
            ..Default::default()
        },
    );
    paddle.linear_velocity = Vec3::new(0.5, 0.0, 0.0);
    let id = cpu.add_boundary(paddle);
    let mut gpu = GpuWorld::from_world(&ctx, &cpu).expect("GPU world");
    let n0 = cpu.len();
    let x0 = centre(cpu.positions()).x;
    let mut worst = 0.0f32;
    for _ in 0..30 {
        let g = gpu.advance(1.0 / 60.0).expect("GPU frame");
        cpu.advance(1.0 / 60.0);
        assert!(g.boundary_placed > 0, "the paddle is placed anew");
        let x = gpu.positions().expect("read-back");
        worst = worst.max((centre(&x) - centre(cpu.positions())).length());
    }
    let paddle_x = gpu.boundary(id).expect("paddle").pose.translation.x;
    let cpu_paddle_x = cpu.boundaries.get(id).expect("paddle").pose.translation.x;
    let x = gpu.positions().expect("read-back");
    let moved = centre(&x).x - x0;
    eprintln!(
        "paddle at {paddle_x:.3} m (CPU {cpu_paddle_x:.3} m); water moved {moved:.4} m; centre of \
         mass GPU − CPU at most {worst:.4} m"
    );
    assert!((paddle_x - cpu_paddle_x).abs() < 1e-4, "the same pose");
    assert_eq!(x.len(), n0, "nothing lost");
    assert!(moved > 0.05, "the paddle pushed the water ({moved} m)");
    // within one spacing of the CPU's (measured: 0.16 spacings)
    assert!(worst < d, "centre of mass {worst} m from the CPU's");
    assert!(
        x.iter().all(|p| p.x > paddle_x - 0.5 * d),
        "no particle behind the paddle"
    );
}
