//! A 2D-like dam break (thin in z, free-slip side walls): the surge front follows the
//! experiments of Koshizuka & Oka 1996 and Martin & Moyce 1952
//! (crates/sph_test_support/data/dam_break_front.csv)
//! within ±15 % for T = t·sqrt(2g/L) in [0.5, 2.5].

use integration_tests::{dfsph, tank_with_block_at};
use sph::prelude::*;
use sph_test_support::reference::{dam_break_front, interpolate};
use sph_test_support::tank::{extent, gate};

/// The surge front, measured from the back wall's water edge.
fn front(world: &FluidWorld) -> f32 {
    extent(world, 0)
}

/// Runs the dam break and returns (T, Z) samples. The column first settles behind a gate (a
/// plane of boundary particles), as in the experiments; the clock starts when the gate goes.
fn run_dam_break(solver: SolverSettings) -> Vec<(f64, f64)> {
    let r = 0.005;
    let d = 2.0 * r;
    let (nx, ny, nz) = (20, 42, 4);
    let settings = SimulationSettings {
        particle_radius: r,
        solver,
        time_step: TimeStepMode::Cfl {
            cfl: 0.4,
            dt_min: 1.0e-5,
            dt_max: 1.0e-3,
        },
        ..Default::default()
    };
    // Thin in z: the side walls hold exactly nz layers, each outer layer at the walls' rest gap
    // (a compressed start throws the wall layers off). The gate holds nx columns, also at the
    // rest gap. The fluid starts one spacing above the floor and from the back wall, and settles.
    let gap = sph::sampling::WALL_REST_GAP * d;
    let depth = (nz - 1) as f32 * d + 2.0 * gap;
    let first = Vec3::new(2.0 * d, 2.0 * d, gap);
    let mut world = tank_with_block_at(settings, Vec3::new(1.0, 0.6, depth), first, [nx, ny, nz]);
    let gate_x = (nx + 1) as f32 * d + gap;
    // gate samples across the depth no further apart than d
    let gate = world.add_boundary(gate(gate_x, 0.6, depth, nz + 2, d));
    for _ in 0..150 {
        world.advance(0.002);
    }
    world.boundaries.remove(gate);
    world
        .particles
        .velocity
        .iter_mut()
        .for_each(|v| *v = Vec3::ZERO);
    // the settled column: width and height measured like the front (water edges at x = r, y = r)
    let l = front(&world);
    let h = extent(&world, 1);
    eprintln!("column L = {l:.4} m, H = {h:.4} m, H/L = {:.3}", h / l);
    assert!((h / l - 2.0).abs() < 0.15, "the reference is for H = 2L");
    let t0 = world.time();
    let time_scale = (2.0 * 9.81 / l as f64).sqrt();
    let mut out = vec![(0.0, 1.0)];
    while (world.time() - t0) * time_scale < 2.6 {
        world.advance(0.002);
        out.push(((world.time() - t0) * time_scale, (front(&world) / l) as f64));
    }
    assert_eq!(world.len(), (nx * ny * nz) as usize, "no particle lost");
    out
}

fn check(name: &str, sim: &[(f64, f64)]) {
    let (ko, mm) = dam_break_front();
    for t in [0.5, 1.0, 1.5, 2.0, 2.5] {
        let z = interpolate(sim, t).expect("simulated far enough");
        let refs: Vec<f64> = [interpolate(&ko, t), interpolate(&mm, t)]
            .into_iter()
            .flatten()
            .collect();
        let lo = refs.iter().cloned().fold(f64::MAX, f64::min) * 0.85;
        let hi = refs.iter().cloned().fold(f64::MIN, f64::max) * 1.15;
        eprintln!("{name}: T {t:.1} Z {z:.3} reference {refs:?}");
        assert!(
            z >= lo && z <= hi,
            "{name}: front Z = {z:.3} at T = {t}, outside [{lo:.3}, {hi:.3}]"
        );
    }
}

#[test]
fn dam_break_front_follows_experiments_dfsph() {
    check("DFSPH", &run_dam_break(dfsph(0.05, 0.1)));
}

#[test]
fn dam_break_front_follows_experiments_wcsph() {
    check("WCSPH", &run_dam_break(SolverSettings::WCSPH_DEFAULT));
}
