//! Reference data the physics is checked against.
//!
//! `data/dam_break_front.csv`: the surge front of a collapsing water column, Z = x_front / L
//! against T = t √(2g/L), from the experiments of Koshizuka & Oka 1996 ("Moving-particle
//! semi-implicit method for fragmentation of incompressible fluid", Nucl. Sci. Eng. 123) and
//! Martin & Moyce 1952 ("An experimental study of the collapse of liquid columns on a rigid
//! horizontal plane", Phil. Trans. R. Soc. A 244).

/// A curve of (T, Z) points.
pub type Curve = Vec<(f64, f64)>;

/// The dam-break reference file, as committed.
pub const DAM_BREAK_FRONT_CSV: &str = include_str!("../data/dam_break_front.csv");

/// The reference surge-front series: (Koshizuka & Oka 1996, Martin & Moyce 1952).
pub fn dam_break_front() -> (Curve, Curve) {
    let (mut ko, mut mm) = (Vec::new(), Vec::new());
    for line in DAM_BREAK_FRONT_CSV
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("series") && !l.trim().is_empty())
    {
        let f: Vec<&str> = line.split(',').collect();
        let (Some(t), Some(z)) = (f.get(1), f.get(2)) else {
            continue;
        };
        let (Ok(t), Ok(z)) = (t.trim().parse(), z.trim().parse()) else {
            continue;
        };
        if f[0].starts_with("koshizuka") {
            ko.push((t, z));
        } else {
            mm.push((t, z));
        }
    }
    (ko, mm)
}

/// A curve Z(T), linearly interpolated; None outside its range.
pub fn interpolate(curve: &[(f64, f64)], t: f64) -> Option<f64> {
    curve.windows(2).find_map(|w| {
        let ((t0, z0), (t1, z1)) = (w[0], w[1]);
        (t >= t0 && t <= t1 && t1 > t0).then(|| z0 + (z1 - z0) * (t - t0) / (t1 - t0))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_series_are_read_and_increase() {
        let (ko, mm) = dam_break_front();
        assert!(
            ko.len() >= 5 && mm.len() >= 5,
            "{} and {} points",
            ko.len(),
            mm.len()
        );
        for curve in [&ko, &mm] {
            assert!(
                curve
                    .windows(2)
                    .all(|w| w[1].0 > w[0].0 && w[1].1 >= w[0].1)
            );
            // the front starts at the column's width (Z = 1) and runs ahead
            assert!(curve[0].1 >= 1.0 && curve[curve.len() - 1].1 > 2.0);
        }
        let mid = interpolate(&ko, 1.5).expect("in range");
        assert!((1.5..2.2).contains(&mid), "{mid}");
        assert_eq!(interpolate(&ko, 100.0), None);
    }
}
