//! The stability suite (`sph_cli::stability`): one test per hard case, each running every
//! solver the case applies to. A run must pass every check of its case: no NaN/Inf, no particle
//! through a wall, mean density error and speed within the stated bounds, no panic, and the
//! case's own checks (see the module's documentation).
//!
//! Runs that do not pass yet are listed with their reason in the test ([`KnownFailure`]): for
//! them the test asserts what still holds (no panic, nothing non-finite) and that the run still
//! fails, so a fix shows up as a failing test that asks for the entry to be removed. The same
//! results, as a table, are in `docs/stability.md` (`sph stability --markdown`).

use sph_cli::stability::{self, CaseResult};

/// A run that does not pass yet: solver and why.
type KnownFailure = (&'static str, &'static str);

fn describe(r: &CaseResult) -> String {
    format!(
        "{} / {}: {} | leaks {}, non-finite {}, mean density error {:.3} % (≤ {} %), max speed \
         {:.2} m/s (≤ {:.2}) | {}",
        r.case,
        r.solver,
        if r.failures.is_empty() {
            "passed".to_string()
        } else {
            r.failures.join("; ")
        },
        r.leaks,
        r.non_finite,
        r.max_density_error_pct,
        r.bounds.density_error_pct,
        r.max_speed,
        r.bounds.speed,
        r.notes
    )
}

fn check_case(name: &str, known: &[KnownFailure]) {
    let case = stability::case(name).unwrap_or_else(|| panic!("no case {name}"));
    assert!(!case.solvers.is_empty());
    let results = case.run_all();
    assert_eq!(results.len(), case.solvers.len());
    for r in &results {
        eprintln!("{}", describe(r));
    }
    for r in &results {
        match known.iter().find(|(solver, _)| *solver == r.solver) {
            None => assert!(r.passed, "{}", describe(r)),
            Some((_, why)) => {
                assert!(
                    !r.failures.iter().any(|f| f.starts_with("panicked")),
                    "{}",
                    describe(r)
                );
                assert_eq!(r.non_finite, 0, "{}", describe(r));
                assert!(
                    !r.passed,
                    "{} / {} passes now (known failure: {why}): remove it from the list",
                    r.case, r.solver
                );
            }
        }
    }
}

#[test]
fn case_1_tall_dam_break() {
    check_case("1", &[]);
}

#[test]
fn case_2_stream_into_cup() {
    check_case("2", &[]);
}

#[test]
fn case_3a_jerked_cup() {
    check_case("3a", &[]);
}

#[test]
fn case_3b_cup_teleported_into_water() {
    check_case("3b", &[]);
}

#[test]
fn case_4_gravity_flips() {
    check_case("4", &[]);
}

#[test]
fn case_5_spawned_overlapping() {
    check_case("5", &[]);
}

#[test]
fn case_6_thousand_at_a_point() {
    check_case("6", &[]);
}

#[test]
fn case_7a_one_particle() {
    check_case("7a", &[]);
}

#[test]
fn case_7b_no_particles() {
    check_case("7b", &[]);
}

#[test]
fn case_7c_all_removed() {
    check_case("7c", &[]);
}

#[test]
fn case_7d_added_mid_run() {
    check_case("7d", &[]);
}

#[test]
fn case_8a_dt_far_beyond() {
    check_case("8a", &[]);
}

#[test]
fn case_8b_stiffness_far_beyond() {
    check_case("8b", &[]);
}

#[test]
fn case_9_emitter_at_budget() {
    check_case("9", &[]);
}

#[test]
fn case_10_open_scene_recycles() {
    check_case("10", &[]);
}

#[test]
fn case_11_resting_100k_steps() {
    check_case(
        "11",
        &[(
            "Muller2003",
            "does not come to rest: the particles keep rattling at several cm/s (kinetic energy \
             7e4 times WCSPH's at the same c, dt and viscosity). The cause is eq. 10's averaged \
             pressure force, which is not the variational form and feeds energy in at the free \
             surface: tests/tests/muller_force_form.rs isolates it",
        )],
    );
}

#[test]
fn case_12_non_finite_injected() {
    check_case("12", &[]);
}

#[test]
fn every_case_has_a_test() {
    let names: Vec<&str> = stability::cases().iter().map(|c| c.name).collect();
    let tested = [
        "1", "2", "3a", "3b", "4", "5", "6", "7a", "7b", "7c", "7d", "8a", "8b", "9", "10", "11",
        "12",
    ];
    assert_eq!(names.len(), tested.len(), "{names:?}");
    for n in names {
        let number = n.split(' ').next().unwrap_or_default();
        assert!(tested.contains(&number), "case {n} has no test");
    }
}
