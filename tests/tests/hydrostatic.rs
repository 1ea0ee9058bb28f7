//! A tank of water at rest: DFSPH settles it to the requested density error, and its pressure
//! is hydrostatic (gradient ρ0 g, bottom pressure ρ0 g h; the analytic reference).

use sph::prelude::*;
use sph_test_support::hydrostatic::{SettledProfile, settled_profile};

#[test]
fn hydrostatic_tank_settles_and_bottom_pressure_is_rho_g_h() {
    hydrostatic_tank(0.005, 0.05);
}

/// At a game's tolerance (0.05 %) one step's pressure is far from converged (measured, a
/// single step's gradient read 0.67–1.04 of ρ0 g over the four starts, and as low as 0.40 in
/// other runs), but what both DFSPH solves apply holds the water up: averaged over steps and
/// starts it reads 1.043 / 1.044. Its starts' averages scatter about twice as wide as at
/// 0.005 % (eight starts: 1.019–1.068 against 1.025–1.050), so the bound is 10 %.
#[test]
fn hydrostatic_pressure_at_a_loose_tolerance_is_what_both_solves_applied() {
    hydrostatic_tank(0.05, 0.10);
}

/// Starts the tank of `sph_test_support::hydrostatic` on the lattice and from three jittered
/// lattices, settles each with DFSPH at `tolerance_pct` and averages its pressure profile over
/// the last 100 steps. The gradient and the bottom pressure, averaged over the four starts,
/// must be within the fraction `bound` of ρ0 g and ρ0 g h.
///
/// One step's read-out is a poor estimate: rounding alone (a reordered sum, a start moved by
/// 10⁻³ spacings) moved the 0.005 % tank's one-step gradient between 0.96 and 1.07 and its
/// 100-step average between 1.025 and 1.050 (eight starts, `sph bench deep --hydro 0.005
/// --method jacobi --seeds 8`: mean 1.039, the discretisation's own bias; measured here 1.037
/// / 1.040 over the four starts; `docs/performance.md`).
fn hydrostatic_tank(tolerance_pct: f32, bound: f64) {
    const STARTS: u64 = 4;
    let runs: Vec<SettledProfile> = (0..STARTS)
        .map(|k| settled_profile(tolerance_pct, (k > 0).then_some(k), 100, |_| {}))
        .collect();
    let (world, _) = sph_test_support::hydrostatic::tank(tolerance_pct);
    let r = world.settings().particle_radius;
    let g = 9.81;
    for (k, run) in runs.iter().enumerate() {
        let last = run.last.expect("a profile read");
        eprintln!(
            "start {k}: gradient {:.4} (last step {:.4}), bottom {:.4} (last step {:.4}), \
             mean error {:.5} %, {:.2} iterations, max speed {:.3} m/s (last step {:.3})",
            run.slope_ratio,
            last.slope_ratio,
            run.bottom_ratio,
            last.bottom_ratio,
            run.mean_error * 100.0,
            run.iterations,
            run.window_max_speed,
            run.max_speed
        );
        assert_eq!(run.lost, 0, "start {k}: no particle lost");
        // settled: the mean density error over the last 100 steps is at the tolerance
        assert!(
            run.mean_error * 100.0 <= f64::from(tolerance_pct),
            "start {k}: mean density error {:.4}% above {tolerance_pct}%",
            run.mean_error * 100.0
        );
        assert!(
            last.fitted >= 50 && last.bottom_layer >= 16,
            "start {k}: layers found: {} {}",
            last.fitted,
            last.bottom_layer
        );
        // at rest: no particle faster than 5 % of the shallow-water wave speed sqrt(g h),
        // the largest speed averaged over the window as the pressure is: one step's largest
        // speed, like its pressure, moves with rounding (eight starts at 0.05 %, `sph bench
        // deep --hydro 0.05 --method jacobi --seeds 8`: 0.033-0.095 m/s, and 0.043-0.114
        // with the solves' sums reordered, where the window's average read 0.047-0.084)
        let depth = last.surface - last.bottom + r;
        assert!(
            run.window_max_speed < f64::from(0.05 * (g * depth).sqrt()),
            "start {k}: not at rest: largest speed {} m/s averaged over the window",
            run.window_max_speed
        );
    }
    let mean = |f: fn(&SettledProfile) -> f64| runs.iter().map(f).sum::<f64>() / STARTS as f64;
    let (slope, bottom) = (mean(|r| r.slope_ratio), mean(|r| r.bottom_ratio));
    eprintln!("over {STARTS} starts: gradient {slope:.4} of ρ0 g, bottom {bottom:.4} of ρ0 g h");
    assert!(
        (slope - 1.0).abs() < bound,
        "pressure gradient ratio {slope}"
    );
    assert!(
        (bottom - 1.0).abs() < bound,
        "bottom pressure ratio {bottom}"
    );
}

/// Densities ρ/ρ0 a lattice block reads before it moves, with its outer layers `gap` spacings
/// from the single-layer walls of a tank that fits it exactly: for the particles that touch
/// one, two and three walls (face, edge, corner), the density furthest from ρ0.
fn densities_at_wall_gap(gap: f32) -> (f32, f32, f32) {
    let r = 0.01;
    let d = 2.0 * r;
    let settings = SimulationSettings {
        particle_radius: r,
        solver: SolverSettings::WCSPH_DEFAULT,
        time_step: TimeStepMode::Fixed { dt: 1.0e-7 },
        gravity: Vec3::ZERO,
        ..Default::default()
    };
    let counts = 7u32;
    let size = Vec3::splat((counts - 1) as f32 * d + 2.0 * gap * d);
    let mut world = integration_tests::tank_with_block_at(
        settings,
        size,
        Vec3::splat(gap * d),
        [counts, counts, counts],
    );
    world.step(1.0e-7); // densities are summed at the start of a step
    let mut worst = [1.0f32; 4]; // by the number of walls touched
    for (x, &rho) in world.positions().iter().zip(world.densities()) {
        let walls = (0..3)
            .filter(|&a| x[a] < gap * d + 0.5 * d || x[a] > size[a] - gap * d - 0.5 * d)
            .count();
        if (rho - 1.0).abs() > (worst[walls] - 1.0).abs() {
            worst[walls] = rho;
        }
    }
    (worst[1], worst[2], worst[3])
}

#[test]
fn fluid_at_the_wall_rest_gap_starts_at_rest_density() {
    // at one spacing the wall layer starts compressed (measured: face 1.064, edge 1.111,
    // corner 1.148); at WALL_REST_GAP faces, edges and corners read ρ0 within 1 %
    let (face, edge, corner) = densities_at_wall_gap(1.0);
    eprintln!("gap 1.0 d: face {face:.4} edge {edge:.4} corner {corner:.4}");
    assert!(face > 1.04 && corner > face, "compressed at 1.0 d");
    let gap = sph::sampling::WALL_REST_GAP;
    let (face, edge, corner) = densities_at_wall_gap(gap);
    eprintln!("gap {gap} d: face {face:.4} edge {edge:.4} corner {corner:.4}");
    for (name, rho) in [("face", face), ("edge", edge), ("corner", corner)] {
        assert!(
            (rho - 1.0).abs() < 0.01,
            "{name} particle reads ρ/ρ0 = {rho}"
        );
    }
}
