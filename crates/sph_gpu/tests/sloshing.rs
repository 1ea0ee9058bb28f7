//! A closed box with a block of water thrown at a wall: on the GPU every particle stays in the
//! box, nothing turns non-finite, and the water's centre of mass and kinetic energy follow the
//! CPU's run of the same start.

mod common;
use common::*;
use sph::prelude::*;
use sph_gpu::GpuWorld;

fn centre(points: &[Vec3]) -> Vec3 {
    points.iter().copied().sum::<Vec3>() / points.len() as f32
}

#[test]
fn sloshing_box_keeps_every_particle_and_follows_the_cpu() {
    let Some(ctx) = gpu() else { return };
    let r = 0.02;
    let d = 2.0 * r;
    let settings = SimulationSettings {
        particle_radius: r,
        solver: dfsph(0.05, 0.1),
        time_step: TimeStepMode::Cfl {
            cfl: 0.4,
            dt_min: 1.0e-5,
            dt_max: 4.0e-3,
        },
        ..Default::default()
    };
    let size = Vec3::new(16.0 * d, 12.0 * d, 8.0 * d);
    let mut cpu = tank_with_block(settings, size, [8, 6, 5]);
    cpu.particles
        .velocity
        .iter_mut()
        .for_each(|v| *v = Vec3::new(1.5, 0.0, 0.0));
    let mut gpu = GpuWorld::from_world(&ctx, &cpu).expect("GPU world");
    let n0 = cpu.len();
    let frames = 40;
    let (mut worst_com, mut non_finite, mut clamped) = (0.0f32, 0, 0);
    let (mut ke_g, mut ke_c) = (0.0, 0.0);
    for frame in 0..frames {
        let g = gpu.advance(1.0 / 60.0).expect("GPU frame");
        let c = cpu.advance(1.0 / 60.0);
        non_finite += g.non_finite;
        clamped += g.pressure_clamped;
        let x = gpu.positions().expect("read-back");
        assert_eq!(x.len(), n0, "frame {frame}: particle lost");
        let margin = r;
        for p in &x {
            assert!(
                p.is_finite()
                    && p.cmpge(Vec3::splat(-margin)).all()
                    && p.cmple(size + Vec3::splat(margin)).all(),
                "frame {frame}: particle at {p} outside the box"
            );
        }
        worst_com = worst_com.max((centre(&x) - centre(cpu.positions())).length());
        ke_g = g.last.kinetic_energy;
        ke_c = c.last.kinetic_energy;
    }
    eprintln!(
        "{n0} particles, {frames} frames: centre of mass GPU − CPU at most {:.4} m ({:.2} spacings); \
         kinetic energy GPU {ke_g:.4} J CPU {ke_c:.4} J; separation guard {clamped}",
        worst_com,
        worst_com / d
    );
    assert_eq!(non_finite, 0, "no non-finite particle");
    // within one spacing of the CPU's (measured: 0.16 spacings with the CPU's Jacobi DFSPH,
    // the GPU's scheme, 0.55 with its conjugate-gradient DFSPH)
    assert!(worst_com < d, "centre of mass {worst_com} m from the CPU's");
    // the flow is damped: both lose most of the start's energy (½ m v² at 1.5 m/s), alike
    let ke0 = 0.5 * settings.particle_mass() as f64 * n0 as f64 * 1.5 * 1.5;
    assert!(
        ke_g < 0.8 * ke0 && ke_c < 0.8 * ke0,
        "energy {ke_g} {ke_c} of {ke0}"
    );
    assert!(
        (ke_g - ke_c).abs() < 0.4 * ke_c.max(1e-6),
        "GPU {ke_g} J vs CPU {ke_c} J"
    );
}
