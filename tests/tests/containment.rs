//! Walls hold: a closed box keeps every particle inside, for every solver; coincident particles
//! give no NaN.

use integration_tests::{dfsph, tank_with_block, tank_with_walls};
use sph::prelude::*;

/// Runs the sloshing box; returns (most particles outside at once, particles lost, largest
/// mean density error, substeps the engine reported too soft for the flow).
fn sloshing_box(solver: SolverSettings, layers: u32) -> (usize, usize, f32, u32) {
    let r = 0.02;
    let d = 2.0 * r;
    let settings = SimulationSettings {
        particle_radius: r,
        solver,
        ..Default::default()
    };
    let size = Vec3::new(20.0 * d, 13.0 * d, 11.0 * d);
    let mut world = tank_with_walls(settings, size, Vec3::splat(2.0 * d), [8, 8, 7], layers);
    // throw the block at the far wall and spin the gravity to slosh it around
    for v in world.particles.velocity.iter_mut() {
        *v = Vec3::new(3.0, 1.0, 0.5);
    }
    let mut outside = 0;
    let mut max_err: f32 = 0.0;
    let mut too_soft = 0;
    for f in 0..180 {
        let angle = f as f32 * 0.05;
        let mut s = *world.settings();
        s.gravity = Vec3::new(angle.sin(), -angle.cos(), 0.3 * angle.cos()) * 9.81;
        world.set_settings(s).unwrap();
        let fs = world.advance(1.0 / 60.0);
        max_err = max_err.max(fs.last.density_error_avg);
        too_soft += fs.too_soft;
        outside = outside.max(
            world
                .positions()
                .iter()
                .filter(|p| p.cmplt(Vec3::ZERO).any() || p.cmpgt(size).any())
                .count(),
        );
    }
    (outside, 448 - world.len(), max_err, too_soft)
}

#[test]
fn closed_box_keeps_every_particle_inside_dfsph() {
    let (outside, lost, err, too_soft) = sloshing_box(dfsph(0.1, 0.1), 1);
    assert_eq!((outside, lost), (0, 0), "particles outside the box / lost");
    assert!(err < 0.01, "mean density error {err}");
    assert_eq!(too_soft, 0, "DFSPH is incompressible: never too soft");
}

#[test]
fn closed_box_keeps_every_particle_inside_wcsph() {
    // WCSPH must be stiff enough for the flow: the usual rule c ≥ 10 v_max (1 % compression)
    // with v_max ≈ 4 m/s gives c = 40 m/s, B = ρ0 c² / γ ≈ 2.3e5 Pa.
    let wcsph = |stiffness| SolverSettings::Wcsph {
        stiffness,
        exponent: 7.0,
    };
    let (outside, lost, _, _) = sloshing_box(wcsph(2.3e5), 1);
    assert_eq!((outside, lost), (0, 0), "particles outside the box / lost");
}

#[test]
fn a_too_soft_wcsph_leaks_and_the_engine_says_so() {
    // at the benchmark's 5e4 Pa (c = 19 m/s) particles leak through the single-layer walls,
    // and the frames report the substeps where the flow outran a tenth of c
    let soft = SolverSettings::Wcsph {
        stiffness: 5.0e4,
        exponent: 7.0,
    };
    let (outside, lost, _, too_soft) = sloshing_box(soft, 1);
    eprintln!("B = 5e4 Pa: {outside} outside, {lost} lost, {too_soft} substeps too soft");
    assert!(outside + lost > 0, "expected leaks at this stiffness");
    assert!(too_soft > 0, "the leak came unannounced");
}

#[test]
fn closed_box_keeps_every_particle_inside_muller2003() {
    let (outside, lost, _, _) = sloshing_box(SolverSettings::MULLER_DEFAULT, 1);
    assert_eq!((outside, lost), (0, 0), "particles outside the box / lost");
}

#[test]
fn analytic_tank_keeps_every_particle_inside() {
    // the report's way: no boundary particles, an analytic container
    let r = 0.02;
    let settings = SimulationSettings {
        particle_radius: r,
        solver: SolverSettings::MULLER_DEFAULT,
        kernel: KernelKind::Muller2003,
        viscosity: ViscosityModel::MullerLaplacian,
        ..Default::default()
    };
    let size = Vec3::new(0.8, 0.5, 0.3);
    let mut world = FluidWorld::new(settings).unwrap();
    world.add_collider(Collider::tank(Vec3::ZERO, size, 0.1));
    world.fill_block(&FluidBlock {
        min: Vec3::ZERO,
        max: Vec3::new(0.3, 0.4, 0.3),
        velocity: Vec3::X * 2.0,
    });
    let n = world.len();
    for _ in 0..120 {
        world.advance(1.0 / 60.0);
    }
    let outside = world
        .positions()
        .iter()
        .filter(|p| p.cmplt(Vec3::splat(r * 0.99)).any() || p.cmpgt(size - r * 0.99).any())
        .count();
    assert_eq!((outside, world.len()), (0, n));
}

#[test]
fn coincident_particles_give_no_nan() {
    for solver in [
        dfsph(0.1, 0.1),
        SolverSettings::WCSPH_DEFAULT,
        SolverSettings::MULLER_DEFAULT,
    ] {
        let settings = SimulationSettings {
            solver,
            ..Default::default()
        };
        let mut world = tank_with_block(settings, Vec3::splat(1.0), [4, 4, 4]);
        // a thousand particles at one point, and pairs sharing a position inside the block
        let p = Vec3::new(0.5, 0.5, 0.5);
        world.add_particles((0..1000).map(|_| (p, Vec3::ZERO)));
        let first = world.positions()[0];
        world.add_particles((0..10).map(|_| (first, Vec3::ZERO)));
        let n = world.len();
        for _ in 0..60 {
            let fs = world.advance(1.0 / 60.0);
            assert_eq!(fs.non_finite, 0, "{}: quarantined particles", solver.name());
        }
        eprintln!(
            "{}: {} of {n} particles left, max speed {}",
            solver.name(),
            world.len(),
            world.last_stats().max_speed
        );
        assert!(world.positions().iter().all(|x| x.is_finite()));
        assert!(world.velocities().iter().all(|v| v.is_finite()));
    }
}
