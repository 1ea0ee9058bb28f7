//! The dam-break runner prints the keys the peer harness reads.

use sph_cli::dambreak::{BUNDLED_SPEC, DamBreakSpec, RunOptions, run};

#[test]
fn dam_break_json_has_the_peer_keys() {
    let spec = DamBreakSpec::from_json(BUNDLED_SPEC).unwrap();
    let opts = RunOptions {
        method: "DFSPH".into(),
        dt: None,
        t_end: Some(0.02),
        progress_every: 0,
        backend: sph::settings::Backend::Cpu,
    };
    let r = run(&spec, &opts).unwrap();
    for key in [
        "fluid_particles",
        "boundary_particles",
        "ms_per_step",
        "wall_s_per_sim_s",
        "density_err_avg_pct",
        "density_err_max_pct",
        "probes",
        "escaped_particles",
        "final_max_speed",
        "threads",
    ] {
        assert!(r.get(key).is_some(), "missing {key}");
    }
    assert_eq!(r["fluid_particles"], 13_248);
    assert_eq!(
        (r["backend"].as_str(), r["adapter"].is_null()),
        (Some("cpu"), true)
    );
    assert_eq!(r["escaped_particles"], 0);
    assert!(r["probes"]["final"]["front_x"].as_f64().unwrap() > 1.2);
    assert!(spec.settings("SPH9000").is_err());
}
