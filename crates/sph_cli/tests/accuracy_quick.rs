//! `sph bench accuracy --quick`: the outputs are written and sane (run in release, as CI does).

use sph::settings::{SolverSettings, TimeStepMode};
use sph_cli::accuracy::{
    BenchOptions, CSV_COLUMNS, CSV_FILE, ERROR_PLOT, PresetsFile, REPORT_FILE, SCALING_PLOT,
    SolverKind, bench, quick_sweep,
};

/// Width and height of a PNG from its IHDR chunk, if the signature is right.
fn png_size(bytes: &[u8]) -> Option<(u32, u32)> {
    let sig = [0x89, b'P', b'N', b'G', 0x0d, 0x0a, 0x1a, 0x0a];
    if bytes.len() < 24 || bytes[..8] != sig || &bytes[12..16] != b"IHDR" {
        return None;
    }
    let be = |b: &[u8]| u32::from_be_bytes([b[0], b[1], b[2], b[3]]);
    Some((be(&bytes[16..20]), be(&bytes[20..24])))
}

#[test]
fn quick_accuracy_sweep_writes_sane_outputs() {
    let out = std::env::temp_dir().join(format!("sph_accuracy_quick_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let records = bench(&BenchOptions {
        quick: true,
        out: out.clone(),
        presets: out.join("accuracy_presets.json"),
        repeats: None,
        progress: false,
        only: None,
    })
    .expect("the quick sweep runs and writes its outputs");
    assert_eq!(records.len(), quick_sweep().points.len());

    // CSV: the header has the columns, one row per point, every row as wide as the header
    let csv = std::fs::read_to_string(out.join(CSV_FILE)).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header, CSV_COLUMNS);
    for col in [
        "dam_wall_s_per_sim_s",
        "dam_ms_per_step",
        "dam_density_err_mean_pct",
        "front_rms_err_pct",
        "hydro_bottom_err_pct",
        "rest_ke_per_particle_j",
        "dam_leaks",
        "stable",
        "repeats",
    ] {
        assert!(header.contains(&col), "CSV lacks {col}");
    }
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), records.len());
    for r in &rows {
        assert_eq!(r.len(), header.len(), "row {r:?}");
    }

    // physics: a tighter DFSPH tolerance gives a lower or equal mean density error
    let dfsph_cfl: Vec<_> = records
        .iter()
        .filter(|r| {
            r.point.family() == SolverKind::Dfsph
                && matches!(r.point.time_step, TimeStepMode::Cfl { .. })
                && r.point.particle_radius == quick_sweep().reference_radius
        })
        .collect();
    assert_eq!(dfsph_cfl.len(), 3, "DFSPH at three tolerances");
    let mut by_tol: Vec<(f32, f64, f64)> = dfsph_cfl
        .iter()
        .map(|r| match r.point.solver {
            SolverSettings::Dfsph {
                max_density_error_pct,
                ..
            } => (
                max_density_error_pct,
                r.dam.density_err_mean,
                r.tank.density_err_mean,
            ),
            _ => unreachable!(),
        })
        .collect();
    by_tol.sort_by(|a, b| b.0.total_cmp(&a.0));
    for w in by_tol.windows(2) {
        assert!(
            w[1].1 <= w[0].1,
            "dam break: tolerance {} % gave mean density error {} > {} at {} %",
            w[1].0,
            w[1].1,
            w[0].1,
            w[0].0
        );
    }
    // DFSPH with CFL steps is stable and follows the experiments to within the test's band
    for r in &dfsph_cfl {
        assert!(r.stable(), "{}: {}", r.point.label(), r.failure());
        let e = r.front_error_pct().expect("front measured");
        assert!(
            e.is_finite() && e < 15.0,
            "{}: front error {e} %",
            r.point.label()
        );
        assert!(r.cost() > 0.0 && r.dam.cost.ms_per_step() > 0.0);
    }

    // plots: non-empty PNGs of the drawn size
    for plot in [ERROR_PLOT, SCALING_PLOT] {
        let bytes = std::fs::read(out.join(plot)).unwrap();
        assert!(bytes.len() > 10_000, "{plot}: {} bytes", bytes.len());
        assert_eq!(png_size(&bytes), Some((1600, 700)), "{plot}");
    }

    // report and presets
    let md = std::fs::read_to_string(out.join(REPORT_FILE)).unwrap();
    for part in [
        "## Results",
        "## Presets",
        "## Findings",
        ERROR_PLOT,
        SCALING_PLOT,
        "N^",
    ] {
        assert!(md.contains(part), "report lacks {part}");
    }
    let presets: PresetsFile =
        serde_json::from_str(&std::fs::read_to_string(out.join("accuracy_presets.json")).unwrap())
            .unwrap();
    let names: Vec<&str> = presets.presets.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names, ["game", "balanced", "accurate"]);
    let (game, accurate) = (&presets.presets[0], &presets.presets[2]);
    assert!(game.wall_s_per_sim_s <= accurate.wall_s_per_sim_s);
    assert!(accurate.density_error_mean_pct <= game.density_error_mean_pct);
    for p in &presets.presets {
        assert!(
            p.front_error_pct <= 15.0 && p.density_error_mean_pct <= 1.0,
            "{p:?}"
        );
    }
    let _ = std::fs::remove_dir_all(&out);
}
