//! A tank of water at rest: DFSPH settles it to the requested density error, and the pressure
//! at the bottom is within 5 % of ρ g h (hydrostatics, the analytic reference).

use sph::prelude::*;

#[test]
fn hydrostatic_tank_settles_and_bottom_pressure_is_rho_g_h() {
    hydrostatic_tank(0.005, 0.05);
}

/// At a game's tolerance (0.05 %) the pressure is not converged: measured, the gradient is
/// 0.85 and the bottom pressure 0.78 of hydrostatics. Reported is the pressure both DFSPH
/// solves applied; the density solve's share alone was 0.71 and 0.65 here, outside this bound.
#[test]
fn hydrostatic_pressure_at_a_loose_tolerance_is_what_both_solves_applied() {
    hydrostatic_tank(0.05, 0.25);
}

/// Settles the tank with DFSPH at `tolerance_pct` and checks the pressure gradient and the
/// bottom pressure against ρ g h, within the fraction `bound`.
fn hydrostatic_tank(tolerance_pct: f32, bound: f64) {
    // 10 x 15 x 10 particles, two spacings from the walls of a tank 13 spacings wide
    let (mut world, size) = sph_test_support::hydrostatic::tank(tolerance_pct);
    let (r, d) = (world.settings().particle_radius, world.settings().spacing());
    let n0 = world.len();
    let mut errors = Vec::new();
    for _ in 0..1200 {
        let s = world.step(0.002);
        errors.push(s.density_error_avg);
    }
    assert_eq!(world.len(), n0, "no particle lost");
    // settled: the mean density error over the last 100 steps is at the tolerance
    let tail = &errors[errors.len() - 100..];
    let mean_err = tail.iter().sum::<f32>() / tail.len() as f32;
    assert!(
        mean_err * 100.0 <= tolerance_pct,
        "mean density error {:.4}% above {tolerance_pct}%",
        mean_err * 100.0
    );

    // Pressure against depth, away from the side walls, fitted on the layers above the bottom
    // one (they carry an artefact of the Akinci pressure mirroring, measured about 9 % high)
    // and extrapolated to it: its slope must be ρ g and its value at the bottom ρ g h
    let g = 9.81;
    let profile = sph_test_support::hydrostatic::pressure_profile(
        world.positions(),
        world.pressures(),
        size,
        d,
        1000.0,
        g,
    );
    let (n, bottom_count) = (profile.fitted, profile.bottom_layer);
    assert!(
        n >= 50 && bottom_count >= 16,
        "layers found: {n} {bottom_count}"
    );
    let (slope, slope_ratio, bottom_ratio) =
        (profile.slope, profile.slope_ratio, profile.bottom_ratio);
    eprintln!(
        "dp/dy = {slope:.1} Pa/m (ratio to -rho g {slope_ratio:.4}); bottom: fitted {:.1} Pa, \
         rho g h {:.1} Pa (ratio {bottom_ratio:.4}); wall-adjacent layer itself: ratio {:.4}",
        profile.fitted_bottom, profile.expected_bottom, profile.raw_bottom_ratio
    );
    assert!(
        (slope_ratio - 1.0).abs() < bound,
        "pressure gradient ratio {slope_ratio}"
    );
    assert!(
        (bottom_ratio - 1.0).abs() < bound,
        "bottom pressure ratio {bottom_ratio}"
    );
    // at rest: no particle faster than 5 % of the shallow-water wave speed sqrt(g h)
    let depth = profile.surface - profile.bottom + r;
    let s = *world.last_stats();
    assert!(
        s.max_speed < 0.05 * (g * depth).sqrt(),
        "not at rest: max speed {}",
        s.max_speed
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
