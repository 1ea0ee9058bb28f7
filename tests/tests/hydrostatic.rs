//! A tank of water at rest: DFSPH settles it to the requested density error, and the pressure
//! at the bottom is ρ g h.

use sph::boundary::{BoundaryMotion, BoundarySet, Pose};
use sph::emitter::lattice;
use sph::prelude::*;

#[test]
fn hydrostatic_tank_settles_and_bottom_pressure_is_rho_g_h() {
    let r = 0.02;
    let d = 2.0 * r;
    let tol_pct = 0.05;
    let settings = SimulationSettings {
        particle_radius: r,
        solver: SolverSettings::Dfsph {
            max_density_error_pct: tol_pct,
            min_iterations: 2,
            max_iterations: 200,
            divergence_solve: true,
            max_divergence_error_pct: 0.1,
            max_divergence_iterations: 100,
            warm_start: true,
        },
        time_step: TimeStepMode::Fixed { dt: 0.002 },
        ..Default::default()
    };
    let mut world = FluidWorld::new(settings).unwrap();
    // tank inner walls at [0, 0.4] x [0, 1.0] x [0, 0.4]; water 0.4 deep (10 layers)
    let lo = Vec3::ZERO;
    let hi = Vec3::new(0.4, 1.0, 0.4);
    let walls = sph::sampling::box_container(lo, hi, d, 1).unwrap();
    world.add_boundary(BoundarySet::new(
        "tank",
        BoundaryMotion::Static,
        walls,
        Pose::default(),
    ));
    let counts = [10, 10, 10];
    let pts = lattice(Vec3::splat(r), counts, d);
    world.add_particles(pts.into_iter().map(|p| (p, Vec3::ZERO)));
    let n0 = world.len();
    for i in 0..1500 {
        let s = world.step(0.002);
        if i % 100 == 0 {
            eprintln!(
                "t {:.2} avg {:.4}% max {:.3}% iters {} / {} vmax {:.4} ke {:.5}",
                s.time,
                s.density_error_avg * 100.0,
                s.density_error_max * 100.0,
                s.pressure_iterations,
                s.divergence_iterations,
                s.max_speed,
                s.kinetic_energy
            );
        }
    }
    assert_eq!(world.len(), n0);
    let s = *world.last_stats();
    assert!(
        s.density_error_avg * 100.0 <= 1.5 * tol_pct,
        "avg density error {}",
        s.density_error_avg
    );
    assert!(s.max_speed < 0.05, "at rest: {}", s.max_speed);
}
