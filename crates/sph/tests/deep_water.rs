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
    let (mut slope, mut bottom, mut rms) = (0.0f64, 0.0f64, 0.0f64);
    let mut fastest = Vec::new();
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
            let v = world.velocities();
            let mean_sq = v.iter().map(|v| v.length_squared() as f64).sum::<f64>() / v.len() as f64;
            rms += mean_sq.sqrt() / 100.0;
            fastest.push(st.max_speed);
            profile = Some(p);
        }
    }
    let p = profile.expect("read-out");
    fastest.sort_by(f32::total_cmp);
    let (median_fastest, top_fastest) = (fastest[fastest.len() / 2], fastest[fastest.len() - 1]);
    let depth = p.surface - p.bottom + r;
    let scale = (g * depth).sqrt() as f64;
    eprintln!(
        "averaged gradient {slope:.3} ρ0 g, bottom {bottom:.3} ρ0 g h; over the last 100 steps: \
         rms speed {rms:.4} m/s, fastest particle median {median_fastest:.3} m/s, largest \
         {top_fastest:.3} m/s; √(g h) {scale:.3} m/s"
    );
    assert_eq!(world.len(), n0, "no particle lost");
    // at rest, read over the last 100 steps (not at one step: the fastest particle of a single
    // step swings by half under a change of rounding alone, 0.08–0.12 m/s at the last step
    // against a median of 0.085–0.117 m/s). The bulk: the rms speed below 2 % of √(g h)
    // (measured 0.029 m/s = 1.4 %; the default Jacobi solve on this tank 0.019 m/s); no particle
    // thrown: the median over the steps of the fastest particle below 7.5 % of √(g h) (measured
    // 0.085–0.117 m/s = 4.2–5.7 %; Jacobi 0.050 m/s). The mirrored wall term, which does not
    // rest (docs/deep_water.md section 3.1), fails both: 0.058 m/s and 0.231 m/s.
    assert!(rms < 0.02 * scale, "not at rest: rms speed {rms:.4} m/s");
    assert!(
        (median_fastest as f64) < 0.075 * scale,
        "not at rest: the fastest particle's median speed {median_fastest:.3} m/s"
    );
    // hydrostatic: measured 1.04 / 1.04
    assert!((slope - 1.0).abs() < 0.1, "averaged gradient {slope}");
    assert!(
        (bottom - 1.0).abs() < 0.1,
        "averaged bottom pressure {bottom}"
    );
}

/// What [`tank_run`] measured over the last 100 steps of the settled tank.
struct TankRun {
    /// Pressure gradient over ρ0 g, averaged over the steps.
    gradient: f64,
    /// Bottom pressure over ρ0 g h, averaged over the steps.
    bottom: f64,
    /// Rms speed (m/s), averaged over the steps.
    rms: f64,
    /// Density iterations per step.
    iterations: f64,
    /// √(g h) (m/s).
    scale: f64,
    /// Particles lost over the run.
    lost: usize,
}

/// Runs the tank of [`conjugate_gradient_tank_comes_to_rest_with_hydrostatic_pressure`],
/// started on the lattice (`seed` `None`) or jittered off it, at the density tolerance
/// `tol_pct` with the conjugate gradient solve, the single wall term and, if `drift`, the
/// density solve split into pressure and drift.
fn tank_run(tol_pct: f32, drift: bool, seed: Option<u64>) -> TankRun {
    let settled = sph_test_support::hydrostatic::settled_profile(tol_pct, seed, 100, |world| {
        let dfsph = world.dfsph_mut().expect("DFSPH");
        dfsph.method = DfsphMethod::ConjugateGradient;
        dfsph.boundary_mirror = 1.0;
        dfsph.drift_correction = drift;
    });
    let p = settled.last.expect("a profile read");
    let depth = f64::from(p.surface - p.bottom) + 0.02;
    TankRun {
        gradient: settled.slope_ratio,
        bottom: settled.bottom_ratio,
        rms: settled.rms_speed,
        iterations: settled.iterations,
        scale: (9.81 * depth).sqrt(),
        lost: settled.lost,
    }
}

/// The split density solve (`Dfsph::drift_correction`): the correction of each step's density
/// errors moves the particles instead of staying in their velocities, so the next solve starts
/// from the stationary pressure. On the tank at 0.005 %, started on the lattice and from three
/// jittered lattices, every start loses nothing and rests, the pressure averaged over the last
/// 100 steps and the starts is hydrostatic within the 5 % of `tests/tests/hydrostatic.rs`, and
/// once at rest it takes fewer density iterations per step than the single solve. How many
/// varies with the start: measured over six starts 2.0–5.9 per step (mean 4.4) against the
/// single solve's 5.4–6.7 (mean 6.0), over these four 3.8 against 5.6.
#[test]
fn split_density_solve_rests_hydrostatic_in_fewer_iterations() {
    const STARTS: u64 = 4;
    let seeds = || (0..STARTS).map(|k| (k > 0).then_some(k));
    let split: Vec<TankRun> = seeds().map(|s| tank_run(0.005, true, s)).collect();
    let single: Vec<TankRun> = seeds().map(|s| tank_run(0.005, false, s)).collect();
    for (k, (a, b)) in split.iter().zip(&single).enumerate() {
        eprintln!(
            "start {k}: split gradient {:.3} ρ0 g, bottom {:.3} ρ0 g h, rms speed {:.4} m/s, \
             {:.2} iterations per step; single solve: rms {:.4} m/s, {:.2} iterations per step",
            a.gradient, a.bottom, a.rms, a.iterations, b.rms, b.iterations
        );
        assert_eq!(a.lost, 0, "start {k}: no particle lost");
        assert!(
            a.rms < 0.02 * a.scale,
            "start {k}: not at rest: rms speed {:.4} m/s",
            a.rms
        );
    }
    let mean = |runs: &[TankRun], f: fn(&TankRun) -> f64| {
        runs.iter().map(f).sum::<f64>() / runs.len() as f64
    };
    let (gradient, bottom) = (mean(&split, |r| r.gradient), mean(&split, |r| r.bottom));
    let (iterations, single_iterations) = (
        mean(&split, |r| r.iterations),
        mean(&single, |r| r.iterations),
    );
    eprintln!(
        "over {STARTS} starts: gradient {gradient:.3}, bottom {bottom:.3}; {iterations:.2} \
         against {single_iterations:.2} iterations per step"
    );
    assert!((gradient - 1.0).abs() < 0.05, "gradient {gradient}");
    assert!((bottom - 1.0).abs() < 0.05, "bottom {bottom}");
    assert!(
        iterations < 0.8 * single_iterations,
        "split {iterations:.2} against single {single_iterations:.2} iterations per step"
    );
}
