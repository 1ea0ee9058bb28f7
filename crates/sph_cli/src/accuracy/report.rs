//! The Markdown report of the accuracy bench. Everything numeric, and the findings, are
//! generated from the records by fixed rules; a hand-written discussion between
//! [`KEEP_BEGIN`] and [`KEEP_END`] is carried over from the previous report.

use super::scenes::{self, reference_floor};
use super::{
    ERROR_PLOT, Exponent, PRESET_DENSITY_ERROR_PCT, PRESET_FRONT_ERROR_PCT,
    PRESET_HYDRO_SLOPE_ERROR_PCT, Preset, Record, RunInfo, SCALING_PLOT, SolverKind, exponents,
    family_settings, pareto_by, pareto_front, preset_eligible, round3,
};
use sph::settings::TimeStepMode;
use std::fmt::Write as _;

/// Start of the hand-written section that regenerating the report keeps.
pub const KEEP_BEGIN: &str = "<!-- hand-written: kept when the report is regenerated -->";
/// End of the hand-written section.
pub const KEEP_END: &str = "<!-- end of hand-written section -->";

/// Bound of the hydrostatic checks (fraction), as in `tests/tests/hydrostatic.rs`.
const HYDRO_BOUND: f64 = 0.05;

fn pct(v: Option<f64>) -> String {
    v.map_or("–".into(), |x| format!("{x:.2} %"))
}

fn secs(s: f64) -> String {
    if s >= 60.0 {
        format!("{} min {:02.0} s", (s / 60.0).floor(), s % 60.0)
    } else {
        format!("{s:.1} s")
    }
}

fn load(l: Option<f64>) -> String {
    l.map_or("unknown".into(), |x| format!("{x:.2}"))
}

/// The kept section of an old report (markers included), or a placeholder.
fn kept(old: Option<&str>) -> String {
    if let Some(old) = old
        && let (Some(a), Some(b)) = (old.find(KEEP_BEGIN), old.find(KEEP_END))
        && a < b
    {
        return old[a..b + KEEP_END.len()].to_string();
    }
    format!(
        "{KEEP_BEGIN}\n_No hand-written discussion yet: write it here after reading the \
         numbers above; the command keeps this section._\n{KEEP_END}"
    )
}

fn table(s: &mut String, records: &[Record]) {
    let front = pareto_front(records);
    let density_front = pareto_by(records, |r| Some(r.density_error_pct()));
    let _ = writeln!(
        s,
        "| # | point | particles (dam / tank) | stable | wall s per sim s | CPU s per sim s | \
         ms per step | steps | density error mean / max | front error RMS (bias) | tank density \
         error | dp/dy error | bottom p error | rest rms speed |"
    );
    let _ = writeln!(
        s,
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"
    );
    for (i, r) in records.iter().enumerate() {
        let (d, t) = (&r.dam, &r.tank);
        let mark = match (front.contains(&i), density_front.contains(&i)) {
            (true, true) => " **F D**",
            (true, false) => " **F**",
            (false, true) => " **D**",
            (false, false) => "",
        };
        let stable = if r.stable() {
            "yes".to_string()
        } else {
            format!("**no**: {}", r.failure())
        };
        let _ = writeln!(
            s,
            "| {} | {}{mark} | {} / {} | {stable} | {:.3} | {} | {:.3} | {} | {:.3} / {:.2} % | \
             {} | {:.3} % | {} | {} | {} |",
            i + 1,
            r.point.label(),
            d.particles,
            t.particles,
            r.cost(),
            d.cost
                .cpu_per_sim()
                .map_or("–".into(), |c| format!("{c:.3}")),
            d.cost.ms_per_step(),
            d.cost.steps,
            d.density_err_mean * 100.0,
            d.density_err_max * 100.0,
            match (d.front_rms, d.front_bias) {
                (Some(a), Some(b)) => format!("{:.1} % ({:+.1} %)", a * 100.0, b * 100.0),
                _ => "–".into(),
            },
            t.density_err_mean * 100.0,
            pct(t.slope_err.map(|x| x * 100.0)),
            pct(t.bottom_err.map(|x| x * 100.0)),
            if r.tank.health.stable() {
                format!("{:.1} mm/s", t.rms_speed * 1e3)
            } else {
                "–".into()
            },
        );
    }
}

fn exponent_table(s: &mut String, ex: &[Exponent]) {
    if ex.is_empty() {
        let _ = writeln!(
            s,
            "No family has a stable resolution series of three or more sizes in this sweep, \
             so no exponent is fitted.\n"
        );
        return;
    }
    let _ = writeln!(
        s,
        "| solver (CFL 0.4) | particle counts | wall s per sim s ∝ N^a | ms per step ∝ N^b |"
    );
    let _ = writeln!(s, "| --- | --- | --- | --- |");
    for e in ex {
        let counts: Vec<String> = e.particles.iter().map(|n| n.to_string()).collect();
        let _ = writeln!(
            s,
            "| {} {} | {} | a = {:.2} | b = {:.2} |",
            e.family.display_name(),
            e.setting,
            counts.join(", "),
            e.wall_per_sim,
            e.ms_per_step
        );
    }
    let _ = writeln!(s);
}

fn preset_table(s: &mut String, presets: Option<&[Preset; 3]>) {
    let Some(presets) = presets else {
        let _ = writeln!(
            s,
            "No preset could be chosen: no stable point met the bounds.\n"
        );
        return;
    };
    let _ = writeln!(
        s,
        "| preset | solver, step, radius | wall s per sim s | ms per step | front error | \
         density error mean / max | bottom p error |"
    );
    let _ = writeln!(s, "| --- | --- | --- | --- | --- | --- | --- |");
    for p in presets {
        let _ = writeln!(
            s,
            "| **{}** | {} | {:.3} | {:.3} | {:.1} % | {:.3} / {:.2} % | {} |",
            p.name,
            p.label,
            p.wall_s_per_sim_s,
            p.ms_per_step,
            p.front_error_pct,
            p.density_error_mean_pct,
            p.density_error_max_pct,
            pct(p.hydrostatic_bottom_error_pct)
        );
    }
    let _ = writeln!(s);
}

/// The findings, each derived from the records by a fixed rule.
pub fn findings(records: &[Record], reference: f32) -> Vec<String> {
    let mut out = Vec::new();
    let at_ref: Vec<&Record> = records
        .iter()
        .filter(|r| r.point.particle_radius == reference)
        .collect();
    let stable_ref: Vec<&Record> = at_ref.iter().copied().filter(|r| r.stable()).collect();
    let floor = reference_floor() * 100.0;

    // the cheapest point for an error bound
    for bound in [PRESET_FRONT_ERROR_PCT, 10.0, 5.0] {
        let best = stable_ref
            .iter()
            .filter(|r| r.front_error_pct().is_some_and(|e| e <= bound))
            .min_by(|a, b| a.cost().total_cmp(&b.cost()));
        out.push(match best {
            Some(r) => format!(
                "Front error ≤ {bound} % at r = {} mm: the cheapest stable point is {} at {:.3} \
                 wall s per simulated second ({:.1} % front error, {:.3} % mean density error).",
                round3(reference as f64 * 1e3),
                r.point.label(),
                r.cost(),
                r.front_error_pct().unwrap_or(f64::NAN),
                r.density_error_pct()
            ),
            None => format!(
                "Front error ≤ {bound} % at r = {} mm: no stable point reached it.",
                round3(reference as f64 * 1e3)
            ),
        });
    }
    if let Some(r) = records
        .iter()
        .filter(|r| r.stable() && r.front_error_pct().is_some())
        .min_by(|a, b| {
            a.front_error_pct()
                .unwrap_or(f64::MAX)
                .total_cmp(&b.front_error_pct().unwrap_or(f64::MAX))
        })
    {
        out.push(format!(
            "The lowest front error measured is {:.1} % ({}); the two experimental series \
             themselves are {floor:.1} % RMS from their mean: differences in front error of \
             that size are within the experiments' scatter.",
            r.front_error_pct().unwrap_or(f64::NAN),
            r.point.label()
        ));
    }
    // the cheapest point for a density bound
    for bound in [1.0, 0.1, 0.01] {
        let best = stable_ref
            .iter()
            .filter(|r| r.density_error_pct() <= bound)
            .min_by(|a, b| a.cost().total_cmp(&b.cost()));
        if let Some(r) = best {
            out.push(format!(
                "Mean density error ≤ {bound} % in the dam break at r = {} mm: the cheapest \
                 stable point is {} at {:.3} wall s per simulated second.",
                round3(reference as f64 * 1e3),
                r.point.label(),
                r.cost()
            ));
        }
    }
    // each family's sweep of its parameter
    for family in SolverKind::ALL {
        let rs: Vec<&Record> = family_settings(family)
            .iter()
            .filter_map(|s| {
                at_ref.iter().copied().find(|r| {
                    r.point.solver == *s && matches!(r.point.time_step, TimeStepMode::Cfl { .. })
                })
            })
            .collect();
        if rs.len() < 2 {
            continue;
        }
        let parts: Vec<String> = rs
            .iter()
            .map(|r| {
                if r.stable() {
                    format!(
                        "{}: {:.3} s/s, density {:.3} %, front {}",
                        r.point.solver_parameter(),
                        r.cost(),
                        r.density_error_pct(),
                        pct(r.front_error_pct())
                    )
                } else {
                    format!("{}: unstable", r.point.solver_parameter())
                }
            })
            .collect();
        out.push(format!(
            "{} with CFL stepping at r = {} mm — {}.",
            family.display_name(),
            round3(reference as f64 * 1e3),
            parts.join("; ")
        ));
    }
    // DFSPH iteration caps
    let capped: Vec<String> = records
        .iter()
        .filter(|r| r.point.family() == SolverKind::Dfsph && r.dam.solver_capped > 0)
        .map(|r| {
            format!(
                "{} ({} of {} steps)",
                r.point.label(),
                r.dam.solver_capped,
                r.dam.cost.steps
            )
        })
        .collect();
    if !capped.is_empty() {
        out.push(format!(
            "DFSPH stopped a solve at its 100-iteration cap before its tolerance in: {}.",
            capped.join(", ")
        ));
    }
    // where each family broke down
    for family in SolverKind::ALL {
        let bad: Vec<String> = records
            .iter()
            .filter(|r| r.point.family() == family && !r.stable())
            .map(|r| format!("{} ({})", r.point.label(), r.failure()))
            .collect();
        let n = records
            .iter()
            .filter(|r| r.point.family() == family)
            .count();
        if n == 0 {
            continue;
        }
        out.push(if bad.is_empty() {
            format!("{}: all {n} points stayed stable.", family.display_name())
        } else {
            format!(
                "{}: {} of {n} points were unstable: {}.",
                family.display_name(),
                bad.len(),
                bad.join("; ")
            )
        });
    }
    // fixed steps
    let splits: Vec<String> = records
        .iter()
        .filter(|r| r.dam.fixed_splits > 0)
        .map(|r| format!("{} ({} splits)", r.point.label(), r.dam.fixed_splits))
        .collect();
    if !splits.is_empty() {
        out.push(format!(
            "The engine split fixed steps that exceeded one of its bounds at a Courant number of \
             1 (advective; acoustic for the compressible solvers; explicit viscosity) in: {}.",
            splits.join(", ")
        ));
    }
    // hydrostatics
    let hydro: Vec<&Record> = records
        .iter()
        .filter(|r| r.tank.health.stable() && r.tank.bottom_err.is_some())
        .collect();
    if !hydro.is_empty() {
        let ok = hydro
            .iter()
            .filter(|r| {
                r.tank.bottom_err.is_some_and(|e| e.abs() <= HYDRO_BOUND)
                    && r.tank.slope_err.is_some_and(|e| e.abs() <= HYDRO_BOUND)
            })
            .count();
        let worst = hydro
            .iter()
            .max_by(|a, b| {
                let e = |r: &Record| r.tank.bottom_err.unwrap_or(0.0).abs();
                e(a).total_cmp(&e(b))
            })
            .copied();
        let mut line = format!(
            "Resting tank: {ok} of {} stable points have both the fitted pressure gradient and \
             the bottom pressure within {:.0} % of hydrostatics",
            hydro.len(),
            HYDRO_BOUND * 100.0
        );
        if let Some(w) = worst {
            let _ = write!(
                line,
                "; the largest bottom-pressure error is {} ({}).",
                pct(w.tank.bottom_err.map(|x| x * 100.0)),
                w.point.label()
            );
        }
        out.push(line);
        if let Some(w) = hydro
            .iter()
            .max_by(|a, b| a.tank.rms_speed.total_cmp(&b.tank.rms_speed))
        {
            let calm = hydro
                .iter()
                .min_by(|a, b| a.tank.rms_speed.total_cmp(&b.tank.rms_speed))
                .copied()
                .unwrap_or(w);
            out.push(format!(
                "At rest (after {:.1} s of settling) the rms speed ranges from {:.2} mm/s ({}) \
                 to {:.2} mm/s ({}).",
                scenes::TANK_SETTLE_S,
                calm.tank.rms_speed * 1e3,
                calm.point.label(),
                w.tank.rms_speed * 1e3,
                w.point.label()
            ));
        }
    }
    // the resolution series' front errors
    for (family, rs) in super::resolution_series(records) {
        let parts: Vec<String> = rs
            .iter()
            .map(|r| {
                format!(
                    "r {} mm: {}",
                    round3(r.point.particle_radius as f64 * 1e3),
                    pct(r.front_error_pct())
                )
            })
            .collect();
        out.push(format!(
            "{} {} front error by resolution — {}.",
            family.display_name(),
            rs[0].point.solver_parameter(),
            parts.join(", ")
        ));
    }
    out
}

/// The report: run facts, what was measured, the table, the plots, the exponents, the presets,
/// the generated findings and the kept hand-written section.
pub fn markdown(
    records: &[Record],
    info: &RunInfo,
    presets: Option<&[Preset; 3]>,
    old: Option<&str>,
) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# What accuracy costs in time\n");
    let _ = writeln!(
        s,
        "Generated by `{}` (the {} sweep: {} points, costs are medians of {} timing \
         passes; an unstable point has the cost of its one run). Machine: {}. The sweep took {}; the one-minute load \
         average was {} before and {} after it, and between {} and {} when the points started \
         (the load counts the bench itself: above the core count, other work shared the cores \
         and slowed the timings).\n",
        info.command,
        info.sweep,
        records.len(),
        info.repeats,
        info.machine,
        secs(info.wall_s),
        load(info.load.0),
        load(info.load.1),
        load(records.iter().filter_map(|r| r.load).reduce(f64::min)),
        load(records.iter().filter_map(|r| r.load).reduce(f64::max)),
    );
    let _ = writeln!(s, "## What is measured\n");
    let _ = writeln!(
        s,
        "Each point runs two scenes (`crates/sph_cli/src/accuracy/scenes.rs`) at a fixed width \
         and height and a fixed number of particle layers in z, so the particle count grows \
         as r⁻². The fluid starts on a lattice {gap} spacings from the walls, where the \
         boundary gives it its rest density:\n\n\
         * **Dam break**: 2D-like, {dl} layers between free-slip walls in z. A column {w} m \
         wide and twice as high settles behind a gate for \
         {settle:.1} s; the gate goes and the surge front Z = x_front / L is sampled every \
         {frame} ms against T = t √(2g/L). The **front error** is the RMS of (Z − Z_ref)/Z_ref \
         over the reference points with T in [{t0}, {t1}] of Koshizuka & Oka 1996 and Martin & \
         Moyce 1952 (`crates/sph_test_support/data/dam_break_front.csv`), the bias its mean (> 0: ahead of the \
         experiments). The **cost** is the wall time of the collapse per simulated second \
         (the settling is not timed) and per step. The density error is the mean compression \
         max(ρ/ρ0 − 1, 0) of the frames (mean over the collapse) and the largest single-particle \
         compression of any substep.\n\
         * **Resting tank**: a slab {tw} m wide and deep, {tl} layers thick, settles for \
         {ts:.1} s and is measured for {tm:.1} s: mean density error, the pressure profile \
         against hydrostatics (fitted over the particles three spacings or more from the side \
         walls, above the wall-adjacent bottom layer and two spacings below the surface, pooled \
         over the window's frames: slope vs −ρ0 g, fitted bottom pressure vs ρ0 g h, as \
         `tests/tests/hydrostatic.rs` does), and the kinetic energy left at rest (as an rms \
         speed; the CSV also has the energy per particle and its drift over the window).\n\
         * **Stable** means, in both scenes: no non-finite value, no particle outside the \
         tank or removed by the domain, and no particle faster than 1.5 v_ref, v_ref = 2√(gH) \
         with H the water's height (the bound of the stability suite, `docs/stability.md`). \
         A run that exceeds ten times that bound, goes non-finite or leaks is stopped.\n\n\
         The sweep is not the full product: every solver setting with CFL stepping (Courant \
         number 0.4, dt ≤ 2 ms) at the reference radius r = {rr} mm, each family's middle \
         setting at every radius, and fixed steps for each family's middle setting at the \
         reference radius. Viscosity is the engine's default (standard SPH viscosity, ν = \
         0.01 m²/s), the kernel the cubic spline with h = 4r. Müller 2003 keeps negative \
         pressures as in the paper; its speed of sound is √k. WCSPH uses γ = 7 (Becker & \
         Teschner 2007), speed of sound √(γB/ρ0). DFSPH (Bender & Koschier 2015) runs its \
         divergence solve at 0.1 % and at most 100 iterations per solve; its reported \
         pressure is the density solve's (the divergence solve's share of the pressure force \
         is not in it). Fixed steps beyond the engine's bounds (a particle moving more than its \
         diameter, the speed of sound for the compressible solvers at a Courant number of 1, \
         the explicit-viscosity bound) are split by the engine and the splits are counted. The \
         separation-speed guard is off (a setting that throws particles shows as unstable). \
         Costs are wall times of nothing but `FluidWorld::advance`: the medians of the timing \
         passes, which replay each point's timed phase from a copy of its settled state after \
         all points were measured (interleaved, so that other load on the machine spreads over \
         the points); the CSV also has the CPU time and the load when each point started. In \
         the table **F** marks the Pareto front of (cost, front error), **D** that of (cost, \
         mean density error).\n",
        w = scenes::DAM_WIDTH,
        gap = scenes::WALL_GAP,
        dl = scenes::LAYERS_Z,
        tl = scenes::TANK_LAYERS_Z,
        settle = scenes::DAM_SETTLE_FRAMES as f32 * scenes::FRAME,
        frame = round3(scenes::FRAME as f64 * 1e3),
        t0 = scenes::T_RANGE.0,
        t1 = scenes::T_RANGE.1,
        tw = scenes::TANK_WATER,
        ts = scenes::TANK_SETTLE_S,
        tm = scenes::TANK_MEASURE_S,
        rr = round3(info.reference_radius as f64 * 1e3),
    );
    let _ = writeln!(s, "## Results\n");
    table(&mut s, records);
    let _ = writeln!(
        s,
        "\nThe numbers are also in `accuracy.csv` (one row per point, all measured columns).\n"
    );
    let _ = writeln!(
        s,
        "![front and density error against cost]({ERROR_PLOT})\n\n\
         Error against cost, log-log (circles: CFL stepping, triangles: fixed dt; filled: the \
         reference radius, hollow: other radii; black: the Pareto front; unstable points are \
         left out).\n"
    );
    let _ = writeln!(
        s,
        "![cost against particle count]({SCALING_PLOT})\n\n\
         Cost against particle count, log-log, for each family's middle setting with CFL \
         stepping.\n"
    );
    let _ = writeln!(s, "## Growth with particle count\n");
    let _ = writeln!(
        s,
        "Least-squares slopes of log cost against log N (dam break) over the radii, for each \
         family's middle setting with CFL steps (runs that were stopped early are left out; a \
         run that completed counts even if it was flagged unstable). With CFL stepping the step \
         shrinks with the spacing, so the cost per simulated second grows faster than the cost \
         per step.\n"
    );
    exponent_table(&mut s, &exponents(records));
    let _ = writeln!(s, "## Presets\n");
    let span = records
        .iter()
        .filter(|r| r.point.particle_radius == info.reference_radius && preset_eligible(r))
        .filter_map(Record::front_error_pct)
        .fold((f64::NAN, f64::NAN), |(a, b), e| (a.min(e), b.max(e)));
    let _ = writeln!(
        s,
        "Chosen by `sph_cli::accuracy::presets_from` among the points at the reference radius \
         that are stable and have a front error ≤ {PRESET_FRONT_ERROR_PCT} % (the band of the \
         dam-break integration test), a mean density error ≤ {PRESET_DENSITY_ERROR_PCT} % (the \
         variation a speed of sound of ten times the flow speed aims at, Monaghan 1994) and a \
         hydrostatic gradient error ≤ {PRESET_HYDRO_SLOPE_ERROR_PCT} %, from their Pareto front \
         of (cost, mean density error): *game* is the cheapest, *accurate* the one with the \
         lowest density error, *balanced* the one whose cost is nearest, on a log scale, to the \
         geometric mean of the other two. The front error does not rank them well: the \
         eligible points' front errors span {lo:.1}–{hi:.1} %, while the two experiments are \
         {floor:.1} % RMS from their mean. The presets are in `{presets_path}`, which the core ships (the engine's serde form of \
         `SolverSettings` and `TimeStepMode`). The costs are for the dam break's particle count \
         on this machine; the particle radius is the app's own choice.\n",
        floor = reference_floor() * 100.0,
        presets_path = sph::presets::MEASURED_PATH,
        lo = span.0,
        hi = span.1
    );
    preset_table(&mut s, presets);
    let _ = writeln!(s, "## Findings\n");
    let _ = writeln!(
        s,
        "Generated from the numbers above by fixed rules (`report::findings`).\n"
    );
    for f in findings(records, info.reference_radius) {
        let _ = writeln!(s, "* {f}");
    }
    let _ = writeln!(s, "\n## Discussion\n");
    let _ = writeln!(s, "{}", kept(old));
    s
}
