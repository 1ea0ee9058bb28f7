//! The conjugate gradient DFSPH solve on a settled tank (issue 14, `docs/deep_water.md`):
//! with the single wall term (`boundary_mirror = 1`, the operator the solve inverts is then the
//! Jacobian of the densities it predicts) and the complementarity stopping rule, the water
//! comes to rest and its pressure is hydrostatic.

use sph::solver::DfsphMethod;

/// The tank of `tests/tests/hydrostatic.rs`: 10 × 15 × 10 particles (r = 2 cm) two spacings
/// from the walls of a tank 13 × 30 × 13 spacings, 1200 steps of 2 ms, DFSPH at 0.05 % density
/// and 0.1 % divergence error, solved by conjugate gradient with the single wall term.
#[test]
fn conjugate_gradient_tank_comes_to_rest_with_hydrostatic_pressure() {
    let (mut world, size) = sph_test_support::hydrostatic::tank(0.05);
    let (r, d) = (world.settings().particle_radius, world.settings().spacing());
    let g = 9.81f32;
    {
        let dfsph = world.dfsph_mut().expect("DFSPH");
        dfsph.method = DfsphMethod::ConjugateGradient;
        dfsph.boundary_mirror = 1.0;
    }
    let n0 = world.len();
    let (mut slope, mut bottom, mut fastest) = (0.0f64, 0.0f64, 0.0f32);
    let mut profile = None;
    for s in 0..1200 {
        let st = world.step(0.002);
        if s >= 1100 {
            let p = sph_test_support::hydrostatic::pressure_profile(
                world.positions(),
                world.pressures(),
                size,
                d,
                1000.0,
                g,
            );
            slope += p.slope_ratio / 100.0;
            bottom += p.bottom_ratio / 100.0;
            fastest = fastest.max(st.max_speed);
            profile = Some(p);
        }
    }
    let p = profile.expect("read-out");
    eprintln!(
        "averaged gradient {slope:.3} ρ0 g, bottom {bottom:.3} ρ0 g h; fastest particle over \
         the last 100 steps {fastest:.3} m/s"
    );
    assert_eq!(world.len(), n0, "no particle lost");
    // at rest, read at the last step as `tests/tests/hydrostatic.rs` does: no particle faster
    // than 5 % of √(g h) (measured 0.084 m/s; before the fix 0.24 m/s). Over the last 100
    // steps the fastest particle reaches 0.17 m/s (Jacobi: 0.06 m/s at the last step).
    let depth = p.surface - p.bottom + r;
    let last = world.last_stats().max_speed;
    assert!(last < 0.05 * (g * depth).sqrt(), "not at rest: {last} m/s");
    // hydrostatic: measured 1.04 / 1.04
    assert!((slope - 1.0).abs() < 0.1, "averaged gradient {slope}");
    assert!(
        (bottom - 1.0).abs() < 0.1,
        "averaged bottom pressure {bottom}"
    );
}
