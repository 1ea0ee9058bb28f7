//! The report's PNG plots, drawn with `plotters` on its bitmap backend. Text uses the Ubuntu
//! Light typeface embedded in the `epaint_default_fonts` crate, registered from bytes: no system
//! font or fontconfig is needed.

use super::{
    Record, SolverKind, exponents, log_slope, pareto_by, reference_radius, resolution_series,
    round3,
};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::{FontStyle, register_font};
use sph::settings::TimeStepMode;
use std::path::Path;
use std::sync::Once;

const FONT: &str = "sans-serif";

fn register() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // the bytes are a valid TrueType font; a failure here would only lose the text
        let _ = register_font(FONT, FontStyle::Normal, epaint_default_fonts::UBUNTU_LIGHT);
    });
}

fn color(f: SolverKind) -> RGBColor {
    match f {
        SolverKind::Muller2003 => RGBColor(214, 39, 40),
        SolverKind::Wcsph => RGBColor(31, 119, 180),
        SolverKind::Dfsph => RGBColor(44, 160, 44),
    }
}

fn err<E: std::fmt::Display>(e: E) -> String {
    format!("plot: {e}")
}

/// A number with three significant digits and no trailing zeros.
fn num(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let digits = (2 - v.abs().log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// A log range around the values, padded by a factor.
fn log_range(values: impl Iterator<Item = f64>, pad: f64) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    for v in values.filter(|v| v.is_finite() && *v > 0.0) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.1, 10.0);
    }
    if hi / lo < 3.0 {
        let mid = (hi * lo).sqrt();
        lo = mid / 1.8;
        hi = mid * 1.8;
    }
    // plotters labels a log axis from its first power of ten on: if that leaves more than
    // 0.4 decades at the bottom unlabelled, start the axis at the power of ten below
    let lo = lo / pad;
    let below = 10f64.powf(lo.log10().floor());
    let lo = if (10.0 * below / lo).log10() > 0.4 {
        below * 0.999
    } else {
        lo
    };
    (lo, hi * pad)
}

/// A short tag for a point: what distinguishes it within its family.
fn tag(r: &Record, reference: f32) -> String {
    let p = &r.point;
    if p.particle_radius != reference {
        return format!("r {} mm", round3(p.particle_radius as f64 * 1e3));
    }
    match p.time_step {
        TimeStepMode::Fixed { dt } => format!("dt {} ms", round3(dt as f64 * 1e3)),
        TimeStepMode::Cfl { .. } => match p.family() {
            SolverKind::Muller2003 => format!("k {}", p.parameter_value()),
            SolverKind::Wcsph => format!("B {}k", p.parameter_value() / 1e3),
            SolverKind::Dfsph => format!("{} %", round3(p.parameter_value())),
        },
    }
}

/// A log-log chart on `area` with the report's caption, label and grid styles.
fn log_log_chart<'a, 'b>(
    area: &'a DrawingArea<BitMapBackend<'b>, Shift>,
    title: &str,
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
    x_desc: &str,
    y_desc: &str,
) -> Result<LogLogChart<'a, 'b>, String> {
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FONT, 22))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(65)
        .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .label_style((FONT, 14))
        .axis_desc_style((FONT, 16))
        .light_line_style(RGBColor(238, 238, 238))
        .x_labels(12)
        .y_labels(12)
        .x_label_formatter(&|v| num(*v))
        .y_label_formatter(&|v| num(*v))
        .draw()
        .map_err(err)?;
    Ok(chart)
}

/// The chart type of [`log_log_chart`].
type LogLogChart<'a, 'b> =
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<LogCoord<f64>, LogCoord<f64>>>;

/// One log-log panel of an error against the cost, a series per family, the Pareto front
/// marked.
fn error_panel(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    records: &[Record],
    title: &str,
    y_desc: &str,
    error: impl Fn(&Record) -> Option<f64> + Copy,
) -> Result<(), String> {
    let reference = reference_radius(records).unwrap_or(0.0);
    let pts: Vec<(&Record, f64, f64)> = records
        .iter()
        .filter(|r| r.stable())
        .filter_map(|r| Some((r, r.cost(), error(r)?)))
        .filter(|(_, c, e)| *c > 0.0 && *e > 0.0 && c.is_finite() && e.is_finite())
        .collect();
    let (x0, x1) = log_range(pts.iter().map(|p| p.1), 1.6);
    let (y0, y1) = log_range(pts.iter().map(|p| p.2), 1.6);
    // room for the legend above the points
    let y1 = y1 * 3.0;
    let mut chart = log_log_chart(
        area,
        title,
        (x0, x1),
        (y0, y1),
        "cost: wall seconds per simulated second (dam break)",
        y_desc,
    )?;
    // Pareto front first, under the points
    let front: Vec<(f64, f64)> = pareto_by(records, error)
        .into_iter()
        .filter_map(|i| Some((records[i].cost(), error(&records[i])?)))
        .collect();
    chart
        .draw_series(LineSeries::new(front.clone(), BLACK.stroke_width(2)))
        .map_err(err)?
        .label("Pareto front")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
    chart
        .draw_series(
            front
                .iter()
                .map(|&(x, y)| Circle::new((x, y), 9, BLACK.stroke_width(1))),
        )
        .map_err(err)?;
    for family in SolverKind::ALL {
        let c = color(family);
        let fam: Vec<&(&Record, f64, f64)> = pts
            .iter()
            .filter(|p| p.0.point.family() == family)
            .collect();
        if fam.is_empty() {
            continue;
        }
        let style = |r: &Record| {
            if r.point.particle_radius == reference {
                c.filled()
            } else {
                c.stroke_width(2)
            }
        };
        let cfl = |r: &Record| matches!(r.point.time_step, TimeStepMode::Cfl { .. });
        chart
            .draw_series(
                fam.iter()
                    .filter(|p| cfl(p.0))
                    .map(|&&(r, x, y)| Circle::new((x, y), 5, style(r))),
            )
            .map_err(err)?
            .label(family.display_name())
            .legend(move |(x, y)| Circle::new((x + 10, y), 5, c.filled()));
        chart
            .draw_series(
                fam.iter()
                    .filter(|p| !cfl(p.0))
                    .map(|&&(r, x, y)| TriangleMarker::new((x, y), 7, style(r))),
            )
            .map_err(err)?;
        chart
            .draw_series(fam.iter().map(|&&(r, x, y)| {
                EmptyElement::at((x, y)) + Text::new(tag(r, reference), (7, -14), (FONT, 12))
            }))
            .map_err(err)?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font((FONT, 15))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(err)?;
    Ok(())
}

/// Plot (1): dam-break front error and mean density error against cost, log-log, one series
/// per solver family, the Pareto front of each panel marked (circles: CFL stepping, triangles:
/// fixed steps; filled: the reference radius, hollow: other radii). Unstable points are left
/// out.
pub fn error_vs_cost(path: &Path, records: &[Record]) -> Result<(), String> {
    register();
    let root = BitMapBackend::new(path, (1600, 700)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let (left, right) = root.split_horizontally(800);
    error_panel(
        &left,
        records,
        "Dam-break front error against cost",
        "RMS front error vs experiments (%)",
        Record::front_error_pct,
    )?;
    error_panel(
        &right,
        records,
        "Mean density error against cost",
        "mean density error, dam break (%)",
        |r| Some(r.density_error_pct()),
    )?;
    root.present().map_err(err)?;
    Ok(())
}

/// Plot (2): cost against the dam break's particle count, log-log, for each family's
/// resolution series, with the fitted growth exponent in the legend; left wall seconds per
/// simulated second, right milliseconds per step.
pub fn cost_vs_particles(path: &Path, records: &[Record]) -> Result<(), String> {
    register();
    let root = BitMapBackend::new(path, (1600, 700)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let (left, right) = root.split_horizontally(800);
    let series = resolution_series(records);
    let fits = exponents(records);
    type Metric = fn(&Record) -> f64;
    type Panel<'a, 'b> = (
        &'a DrawingArea<BitMapBackend<'b>, Shift>,
        &'static str,
        &'static str,
        Metric,
        bool,
    );
    let panels: [Panel<'_, '_>; 2] = [
        (
            &left,
            "Cost per simulated second against particle count",
            "wall seconds per simulated second",
            |r: &Record| r.cost(),
            true,
        ),
        (
            &right,
            "Cost per step against particle count",
            "milliseconds per step",
            |r: &Record| r.dam.cost.ms_per_step(),
            false,
        ),
    ];
    for (area, title, y_desc, metric, wall) in panels {
        let (x0, x1) = log_range(
            series
                .iter()
                .flat_map(|(_, rs)| rs.iter().map(|r| r.dam.particles as f64)),
            1.3,
        );
        let (y0, y1) = log_range(
            series
                .iter()
                .flat_map(|(_, rs)| rs.iter().map(|r| metric(r))),
            1.6,
        );
        let mut chart = log_log_chart(
            area,
            title,
            (x0, x1),
            (y0, y1),
            "fluid particles (dam break)",
            y_desc,
        )?;
        for (family, rs) in &series {
            let c = color(*family);
            let pts: Vec<(f64, f64)> = rs
                .iter()
                .map(|r| (r.dam.particles as f64, metric(r)))
                .collect();
            let fit = fits.iter().find(|f| f.family == *family);
            let exponent = fit
                .map(|f| if wall { f.wall_per_sim } else { f.ms_per_step })
                .or_else(|| log_slope(&pts));
            let label = match (exponent, fit) {
                (Some(e), Some(f)) => {
                    format!("{} {}: ~ N^{e:.2}", family.display_name(), f.setting)
                }
                _ => family.display_name().to_string(),
            };
            chart
                .draw_series(LineSeries::new(pts.clone(), c.stroke_width(2)))
                .map_err(err)?
                .label(label)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                });
            chart
                .draw_series(pts.iter().map(|&(x, y)| Circle::new((x, y), 5, c.filled())))
                .map_err(err)?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .label_font((FONT, 15))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(err)?;
    }
    root.present().map_err(err)?;
    Ok(())
}
