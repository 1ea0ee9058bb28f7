//! The deep-water family of the stability suite (`sph_cli::stability_deep`), small version:
//! columns and blocks 10 particles deep at rest, settling, dropped and thrown against a wall
//! and the ceiling, at r = 2.5 mm and 25 mm with Froude-scaled CFL steps, for every solver
//! (DFSPH with its default Jacobi solve and with the conjugate gradient solve).
//! Every run must lose no particle and stay within its compression and speed bounds, and the
//! two scales must give the same dimensionless result (final centre of mass within
//! `CENTRE_BAND` spacings, largest speed / v_ref within `SPEED_RATIO_BAND`).
//!
//! Runs that do not pass yet are listed with their reason ([`KNOWN`]): for them the test asserts
//! that they lose no particle and still fail (a fix makes the test ask for the entry to be
//! removed). The full family (20 particles deep, three scales) is `sph stability --deep`.

use sph_cli::stability_deep::{self, DeepResult, DeepSolver, scale_invariance};

/// (scene name, solver, why) of the runs that do not pass yet.
const KNOWN: &[(&str, DeepSolver, &str)] = &[
    (
        "dropped column",
        DeepSolver::Wcsph,
        "splash at 3 v_ref from the impact (c = 10 v_ref)",
    ),
    (
        "thrown at wall",
        DeepSolver::Wcsph,
        "splash at 3.2 v_ref from the impact (c = 10 v_ref)",
    ),
    (
        "thrown at ceiling",
        DeepSolver::Wcsph,
        "splash at 3.2 v_ref from the impact (c = 10 v_ref)",
    ),
    (
        "dropped column",
        DeepSolver::DfsphJacobi,
        "splash at 2.05 v_ref from the impact (bound 2 v_ref)",
    ),
];

fn describe(r: &DeepResult) -> String {
    format!(
        "{} r={} mm {}: {} | lost {}, mean compression {:.3} %, peak {:.1} %, max speed {:.2} m/s \
         (v_ref {:.2}), centre {:.2?}, {} steps, {:.1} DFSPH iterations/step",
        r.case.scene.name(),
        r.case.radius * 1000.0,
        r.case.solver.name(),
        if r.passed {
            "passed".to_string()
        } else {
            r.failures.join("; ")
        },
        r.lost,
        r.max_mean_compression_pct,
        r.peak_compression_pct,
        r.max_speed,
        r.v_ref,
        r.centre.to_array(),
        r.steps,
        r.iterations
    )
}

#[test]
fn deep_water_family_small() {
    let cases = stability_deep::quick_cases();
    assert_eq!(cases.len(), 5 * DeepSolver::ALL.len() * 2);
    let jobs = std::thread::available_parallelism().map_or(1, |n| n.get());
    let results = stability_deep::run_all(&cases, jobs, |r| eprintln!("{}", describe(r)));
    assert_eq!(results.len(), cases.len());
    for r in &results {
        assert_eq!(r.lost, 0, "{}", describe(r));
        assert!(
            !r.failures.iter().any(|f| f.contains("panicked")),
            "{}",
            describe(r)
        );
        let known = KNOWN
            .iter()
            .find(|(scene, solver, _)| *scene == r.case.scene.name() && *solver == r.case.solver);
        match known {
            None => assert!(r.passed, "{}", describe(r)),
            Some((_, _, why)) => assert!(
                !r.passed,
                "{} passes now (known failure: {why}): remove it from KNOWN",
                describe(r)
            ),
        }
    }
    // DFSPH on the resting column: the warm-started conjugate gradient solve
    for r in results
        .iter()
        .filter(|r| r.case.solver == DeepSolver::Dfsph && r.case.scene.name() == "resting column")
    {
        assert!(r.iterations <= 8.0, "{}", describe(r));
        assert!(r.peak_compression_pct <= 5.0, "{}", describe(r));
    }
    for (scene, solver, centre, speed, ok) in scale_invariance(&results) {
        assert!(
            ok,
            "{} / {}: not scale-invariant: centre spread {centre:.2} spacings, max speed / v_ref \
             spread {speed:.2}",
            scene.name(),
            solver.name()
        );
    }
}
