//! DFSPH's warm start is per-particle state the solver carries from one step to the next
//! (`sph::carried`): it must follow its particle through every reorder, or reusing it costs
//! iterations instead of saving them. Measured on a resting column 20 particles deep in a tank, where the last
//! step's pressure is nearly the right one.

use sph::prelude::*;
use sph::solver::{DENSITY_KAPPA, DIVERGENCE_KAPPA};
use sph_test_support::rng::Rng;
use sph_test_support::tank::tank_world;

const DT: f32 = 2.5e-3;

fn resting_tank(warm_start: bool) -> FluidWorld {
    let settings = SimulationSettings {
        particle_radius: 0.0025,
        kinematic_viscosity: 1.0e-3,
        time_step: TimeStepMode::Fixed { dt: DT },
        solver: SolverSettings::Dfsph {
            max_density_error_pct: 0.05,
            min_iterations: 1,
            max_iterations: 100,
            divergence_solve: true,
            max_divergence_error_pct: 0.1,
            max_divergence_iterations: 100,
            warm_start,
        },
        ..Default::default()
    };
    // a column 10 × 20 × 10 particles, filled at the walls' rest gap so it starts at rest: 20
    // layers deep, where the pressure takes Jacobi many iterations to rebuild from scratch
    let (r, n) = (0.0025, [10u32, 20, 10]);
    let d = 2.0 * r;
    let gap = sph::sampling::WALL_REST_GAP * d;
    let column = Vec3::new(n[0] as f32, n[1] as f32, n[2] as f32) * d;
    let size = Vec3::new(
        2.0 * gap + column.x - d,
        2.0 * gap + 1.5 * column.y,
        2.0 * gap + column.z - d,
    );
    let mut world = tank_world(settings, size);
    let min = Vec3::splat(gap - r);
    world.fill_block(&FluidBlock {
        min,
        max: min + column,
        velocity: Vec3::ZERO,
    });
    world
}

/// Mean density iterations per step over steps 60..120 (the first 60 settle the block);
/// `shuffle` reorders the particles at random before every step.
fn mean_iterations(world: &mut FluidWorld, shuffle: Option<&mut Rng>) -> f64 {
    resting_run(world, shuffle).iterations
}

/// What steps 60..120 of a resting tank did.
struct RestingRun {
    /// Mean density iterations per step.
    iterations: f64,
    /// Mean over the steps of the mean compression (fraction).
    compression: f64,
    /// Steps whose neighbour lists were rebuilt from the last build's candidates.
    reused: u32,
}

/// Steps 120 times (`shuffle`: reordering the particles at random before every step) and
/// sums steps 60..120.
fn resting_run(world: &mut FluidWorld, shuffle: Option<&mut Rng>) -> RestingRun {
    let mut shuffle = shuffle;
    let mut order: Vec<u32> = Vec::new();
    let mut sum = 0u64;
    let mut compression = 0.0;
    let mut reused = 0;
    for step in 0..120 {
        if let Some(rng) = shuffle.as_deref_mut() {
            order.clear();
            order.extend(0..world.len() as u32);
            for i in (1..order.len()).rev() {
                let j = (rng.next_u64() % (i as u64 + 1)) as usize;
                order.swap(i, j);
            }
            world.particles.permute(&order);
        }
        let stats = world.step(DT);
        if step >= 60 {
            sum += u64::from(stats.pressure_iterations);
            compression += f64::from(stats.density_error_avg);
            reused += u32::from(stats.lists_reused);
        }
    }
    RestingRun {
        iterations: sum as f64 / 60.0,
        compression: compression / 60.0,
        reused,
    }
}

#[test]
fn lists_reused_at_rest_give_what_full_builds_give() {
    // at rest the lists are rebuilt from the last build's candidates in many steps (measured
    // 20 of 60: this small tank's surface particles still move about half the skin in a few
    // steps); shuffled before every step, every particle moves far and every step builds
    // from the grid
    let rested = resting_run(&mut resting_tank(true), None);
    let mut rng = Rng::new(0x5eed_cafe_f00d_0002);
    let built = resting_run(&mut resting_tank(true), Some(&mut rng));
    eprintln!(
        "reused {} of 60 steps: {:.2} iterations, compression {:.4} %; full builds: {:.2}, {:.4} %",
        rested.reused,
        rested.iterations,
        100.0 * rested.compression,
        built.iterations,
        100.0 * built.compression
    );
    assert!(
        rested.reused >= 10,
        "resting water reuses its lists: {}",
        rested.reused
    );
    assert_eq!(
        built.reused, 0,
        "particles that moved far are searched anew"
    );
    assert!(
        (rested.compression - built.compression).abs() <= 0.1 * built.compression + 1.0e-6,
        "the same mean compression: {} against {}",
        rested.compression,
        built.compression
    );
    assert!(
        (rested.iterations - built.iterations).abs() <= 0.1 * built.iterations + 0.5,
        "the same iterations: {:.2} against {:.2}",
        rested.iterations,
        built.iterations
    );
}

#[test]
fn the_warm_start_follows_its_particles_through_reordering() {
    let n = resting_tank(true).len();
    assert!(n >= 1000, "{n} particles");
    let cold = mean_iterations(&mut resting_tank(false), None);
    let warm = mean_iterations(&mut resting_tank(true), None);
    let mut rng = Rng::new(0x5eed_cafe_f00d_0001);
    let mut shuffled_world = resting_tank(true);
    let shuffled = mean_iterations(&mut shuffled_world, Some(&mut rng));
    eprintln!(
        "{n} particles: iterations/step cold {cold:.2}, warm {warm:.2}, warm + shuffled {shuffled:.2}"
    );
    assert!(
        warm <= 0.8 * cold,
        "the warm start saves iterations at rest: warm {warm:.2} vs cold {cold:.2}"
    );
    assert!(
        (shuffled - warm).abs() <= 0.1 * warm + 0.5,
        "shuffling the particles before every step must not change what the warm start saves: \
         {shuffled:.2} vs {warm:.2}"
    );
    assert!(shuffled_world.positions().iter().all(|p| p.is_finite()));
}

#[test]
fn switching_solver_keeps_only_the_new_solvers_fields() {
    let mut world = resting_tank(true);
    world.step(DT);
    let names = world.particles.carried().names().to_vec();
    assert_eq!(names.len(), 2);
    assert!(names.contains(&DENSITY_KAPPA) && names.contains(&DIVERGENCE_KAPPA));
    let kappa = world.particles.carried().get(DENSITY_KAPPA).unwrap();
    assert_eq!(kappa.len(), world.len());
    assert!(
        kappa.iter().any(|k| *k > 0.0),
        "water at rest carries pressure"
    );

    // rows follow removals and additions
    let n = world.len();
    world.particles.swap_remove(0);
    world
        .particles
        .push(Vec3::new(0.05, 0.15, 0.05), Vec3::ZERO);
    assert_eq!(
        world.particles.carried().get(DENSITY_KAPPA).unwrap().len(),
        n
    );
    assert_eq!(
        world.particles.carried().get(DENSITY_KAPPA).unwrap()[n - 1],
        0.0,
        "a new particle starts without pressure"
    );

    let mut settings = *world.settings();
    settings.solver = SolverSettings::WCSPH_DEFAULT;
    world.set_settings(settings).unwrap();
    world.step(1.0e-4);
    assert!(world.particles.carried().names().is_empty());
}
