//! `teapot --headless`: the app's scenes without a window or GPU, measured. The box keeps
//! every particle of its block at DFSPH's density error; the teapot loads its glTF colliders
//! and pours; the binary prints one JSON line and refuses a bad command line.

use bevy_sph_app::cli::Options;
use bevy_sph_app::headless;
use bevy_sph_app::scenes::{SceneKind, box_block};

#[test]
fn the_box_scene_keeps_its_water_at_the_solvers_density_error() {
    let options = Options {
        scene: SceneKind::Box,
        headless: true,
        ..Options::default()
    };
    let report = headless::run(&options, 0.25).expect("the box runs");
    let block = box_block().count(0.008) as usize;
    assert_eq!(report.particles, block, "a closed box keeps every particle");
    assert_eq!(report.particles_max, block);
    assert_eq!(report.fixed_steps, 15, "0.25 s of 1/60 s steps");
    assert!((report.simulated_s - 0.25).abs() < 1e-3);
    assert!(report.substeps >= report.fixed_steps);
    assert_eq!(report.solver, "DFSPH");
    assert_eq!(report.backend, "cpu");
    // the scene asks DFSPH for 0.05 % mean compression; the block starts at rest density
    assert!(
        report.density_error_avg_pct < 0.1,
        "mean compression {} %",
        report.density_error_avg_pct
    );
    assert!(report.boundary_particles > 1000, "the box's walls");
    assert_eq!(report.guards.non_finite, 0);
    assert!(report.wall_s_per_simulated_s > 0.0 && report.ms_per_substep > 0.0);
    assert!((report.real_time_factor * report.wall_s_per_simulated_s - 1.0).abs() < 1e-9);
}

/// On the GPU backend (lavapipe in CI) the report counts the GPU world's particles, not the
/// CPU world's (empty while the GPU runs).
#[test]
fn the_box_scene_on_the_gpu_reports_the_gpu_worlds_particles() {
    let options = Options {
        scene: SceneKind::Box,
        headless: true,
        backend: Some(bevy_sph::Backend::Gpu),
        ..Options::default()
    };
    let report = headless::run(&options, 0.05).expect("the box runs");
    assert_eq!(report.backend, "gpu", "{:?}", report.backend_error);
    assert_eq!(report.backend_error, None);
    let block = box_block().count(0.008) as usize;
    assert_eq!(report.particles, block, "a closed box keeps every particle");
    assert_eq!(report.particles_max, block);
}

#[test]
fn the_teapot_scene_loads_its_models_and_pours() {
    let options = Options {
        headless: true,
        ..Options::default()
    };
    let report = headless::run(&options, 0.5).expect("the teapot runs");
    assert_eq!(report.scene, "teapot");
    // the cup's and the table top's colliders were sampled from their glTF meshes
    assert!(
        report.boundary_particles > 50_000,
        "{} boundary particles",
        report.boundary_particles
    );
    assert!(
        report.particles > 100,
        "the spout pours: {}",
        report.particles
    );
    assert!(report.particles <= 8000, "the scene's budget");
    assert_eq!(report.guards.non_finite, 0);
}

#[test]
fn the_binary_prints_one_json_line_and_refuses_bad_input() {
    let exe = env!("CARGO_BIN_EXE_teapot");
    let out = std::process::Command::new(exe)
        .args(["--headless", "--scene", "box", "--seconds", "0.05"])
        .output()
        .expect("teapot runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8(out.stdout).expect("utf-8");
    let lines: Vec<&str> = stdout.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "one line: {stdout}");
    let v: serde_json::Value = serde_json::from_str(lines[0]).expect("JSON");
    for key in [
        "particles",
        "substeps",
        "ms_per_substep",
        "wall_s_per_simulated_s",
        "density_error_avg_pct",
        "density_error_max_pct",
        "guards",
    ] {
        assert!(v.get(key).is_some(), "{key} in {v}");
    }
    assert_eq!(v["scene"], "box");
    let bad = std::process::Command::new(exe)
        .args(["--headless", "--seconds", "-2"])
        .output()
        .expect("teapot runs");
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--seconds"));
}

#[test]
fn a_scene_file_given_relative_to_the_working_directory_is_applied() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_teapot"))
        .current_dir(root)
        .args([
            "--headless",
            "--scene-file",
            "assets/scenes/honey.ron",
            "--seconds",
            "0.05",
        ])
        .output()
        .expect("teapot runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value =
        serde_json::from_str(String::from_utf8_lossy(&out.stdout).trim()).expect("one JSON line");
    assert_eq!(v["scene"], "assets/scenes/honey.ron");
    // the file's own radius and fluid, not the teapot's
    assert_eq!(v["particle_radius"], 0.01);
    assert!(v["particles"].as_u64().is_some_and(|n| n > 1000), "{v}");
}
