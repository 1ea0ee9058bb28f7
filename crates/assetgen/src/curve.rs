//! Cubic Bézier curves, in the profile plane (`Vec2`) or in space (`Vec3`).

use std::ops::{Add, Mul, Sub};

/// A cubic Bézier curve through `points[0]` and `points[3]`, pulled by the two inner points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CubicBezier<T> {
    /// Start, two control points, end.
    pub points: [T; 4],
}

impl<T> CubicBezier<T>
where
    T: Copy + Add<Output = T> + Sub<Output = T> + Mul<f32, Output = T>,
{
    /// A curve from its start, control and end points.
    pub const fn new(p0: T, p1: T, p2: T, p3: T) -> Self {
        CubicBezier {
            points: [p0, p1, p2, p3],
        }
    }

    /// The point at parameter `t` in [0, 1] (Bernstein form).
    pub fn point(&self, t: f32) -> T {
        let [p0, p1, p2, p3] = self.points;
        let u = 1.0 - t;
        p0 * (u * u * u) + p1 * (3.0 * u * u * t) + p2 * (3.0 * u * t * t) + p3 * (t * t * t)
    }

    /// The derivative d point / dt at `t` (not normalised).
    pub fn derivative(&self, t: f32) -> T {
        let [p0, p1, p2, p3] = self.points;
        let u = 1.0 - t;
        (p1 - p0) * (3.0 * u * u) + (p2 - p1) * (6.0 * u * t) + (p3 - p2) * (3.0 * t * t)
    }

    /// `steps + 1` points at evenly spaced parameters, both ends included.
    pub fn sample(&self, steps: u32) -> Vec<T> {
        (0..=steps)
            .map(|i| self.point(i as f32 / steps as f32))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec2;

    #[test]
    fn ends_and_end_tangents() {
        let c = CubicBezier::new(
            Vec2::ZERO,
            Vec2::new(1.0, 0.0),
            Vec2::new(2.0, 1.0),
            Vec2::new(2.0, 2.0),
        );
        assert_eq!(c.point(0.0), Vec2::ZERO);
        assert_eq!(c.point(1.0), Vec2::new(2.0, 2.0));
        assert_eq!(c.derivative(0.0), Vec2::new(3.0, 0.0));
        assert_eq!(c.derivative(1.0), Vec2::new(0.0, 3.0));
        // the derivative matches a central difference
        let e = 1e-3;
        let fd = (c.point(0.4 + e) - c.point(0.4 - e)) / (2.0 * e);
        assert!((fd - c.derivative(0.4)).length() < 1e-3);
    }
}
