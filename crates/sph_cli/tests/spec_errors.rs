//! A peers-format dam-break spec with a bad value is refused naming the spec's own field, as
//! a user who wrote the file reads it (not the core setting it becomes).

use serde_json::Value;
use sph_cli::dambreak::{BUNDLED_SPEC, DamBreakSpec};

/// The bundled spec with `field` set to `value`.
fn with(field: &str, value: Value) -> DamBreakSpec {
    let mut json: Value = serde_json::from_str(BUNDLED_SPEC).unwrap();
    assert!(json.get(field).is_some(), "the spec has `{field}`");
    json[field] = value;
    DamBreakSpec::from_json(&json.to_string()).unwrap()
}

/// The error of building `spec` with `method`.
fn refusal(spec: &DamBreakSpec, method: &str) -> String {
    spec.build(method)
        .err()
        .unwrap_or_else(|| panic!("{method}: accepted"))
}

#[test]
fn the_bundled_spec_is_accepted_by_every_method() {
    let spec = DamBreakSpec::from_json(BUNDLED_SPEC).unwrap();
    spec.validate().unwrap();
    for method in ["DFSPH", "WCSPH", "MULLER2003"] {
        let world = spec.build(method).unwrap();
        assert_eq!(world.len() as u64, spec.particle_count());
    }
}

#[test]
fn bad_values_are_named_as_the_spec_writes_them() {
    let cases: Vec<(&str, Value, &str, &str)> = vec![
        ("density0", 0.0.into(), "DFSPH", "`density0`"),
        (
            "support_radius_factor",
            (-2.0).into(),
            "DFSPH",
            "`support_radius_factor`",
        ),
        ("dt", 0.0.into(), "DFSPH", "`dt`"),
        (
            "pressure_max_error_percent",
            (-1.0).into(),
            "DFSPH",
            "`pressure_max_error_percent`",
        ),
        (
            "pressure_max_iterations",
            0.into(),
            "DFSPH",
            "`pressure_max_iterations`",
        ),
        (
            "wcsph_stiffness",
            (-5.0).into(),
            "WCSPH",
            "`wcsph_stiffness`",
        ),
        (
            "fluid_counts",
            serde_json::json!([4_000_000_000u32, 4_000_000_000u32, 4]),
            "DFSPH",
            "`fluid_counts`",
        ),
        (
            "fluid_counts",
            serde_json::json!([24, 0, 23]),
            "DFSPH",
            "`fluid_counts`",
        ),
        (
            "fluid_first",
            serde_json::json!([3.0, 0.1, 0.1]),
            "DFSPH",
            "`fluid_first`",
        ),
        (
            "tank_max",
            serde_json::json!([-1.0, 2.0, 1.3]),
            "DFSPH",
            "`tank_max`",
        ),
        ("t_end", (-1.0).into(), "DFSPH", "`t_end`"),
    ];
    let core_names = [
        "rest_density",
        "support_factor",
        "time_step",
        "max_particles",
        "solver.",
        "domain",
    ];
    for (field, value, method, named) in cases {
        let e = refusal(&with(field, value.clone()), method);
        assert!(e.contains(named), "{field} = {value}: {e}");
        for core in core_names {
            assert!(!e.contains(core), "{field} = {value}: names `{core}`: {e}");
        }
    }
}
