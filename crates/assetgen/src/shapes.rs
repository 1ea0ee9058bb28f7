//! Mesh builders: surfaces of revolution, boxes, swept tubes.

use crate::glb::TriMesh;
use glam::{Vec2, Vec3};
use std::f32::consts::TAU;

/// Revolves a profile (r, y) about the y axis with `segments` steps. The profile runs so that
/// the surface faces outward when the profile goes up on the outside (counter-clockwise in the
/// r-y plane); points with r = 0 are shared.
pub fn lathe(profile: &[Vec2], segments: u32) -> TriMesh {
    let mut m = TriMesh::default();
    let ring = segments + 1;
    for p in profile {
        for s in 0..ring {
            let a = s as f32 / segments as f32 * TAU;
            m.positions
                .push(Vec3::new(p.x * a.cos(), p.y, -p.x * a.sin()));
        }
    }
    for i in 0..profile.len() as u32 - 1 {
        for s in 0..segments {
            let (a, b) = (i * ring + s, i * ring + s + 1);
            let (c, d) = (a + ring, b + ring);
            m.indices.extend_from_slice(&[a, b, d, a, d, c]);
        }
    }
    // drop degenerate triangles (at the axis)
    let pos = m.positions.clone();
    let idx: Vec<u32> = m
        .indices
        .chunks_exact(3)
        .filter(|t| {
            let (a, b, c) = (pos[t[0] as usize], pos[t[1] as usize], pos[t[2] as usize]);
            (b - a).cross(c - a).length_squared() > 1e-14
        })
        .flatten()
        .copied()
        .collect();
    m.indices = idx;
    m.smooth_normals();
    m
}

/// An axis-aligned box centred at `center`, flat-shaded.
pub fn cuboid(center: Vec3, half: Vec3) -> TriMesh {
    let mut m = TriMesh::default();
    let faces = [
        (Vec3::X, Vec3::Y, Vec3::Z),
        (Vec3::NEG_X, Vec3::Y, Vec3::NEG_Z),
        (Vec3::Y, Vec3::Z, Vec3::X),
        (Vec3::NEG_Y, Vec3::Z, Vec3::NEG_X),
        (Vec3::Z, Vec3::Y, Vec3::NEG_X),
        (Vec3::NEG_Z, Vec3::Y, Vec3::X),
    ];
    for (n, u, v) in faces {
        let base = m.positions.len() as u32;
        let c = center + n * half;
        let (u, v) = (u * half, v * half);
        for (su, sv) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            m.positions.push(c + u * su + v * sv);
            m.normals.push(n);
        }
        // u × v = n for every face above, so this winding faces outward
        m.indices
            .extend_from_slice(&[base, base + 2, base + 1, base, base + 3, base + 2]);
    }
    fix_winding(&mut m, center);
    m
}

/// Makes every triangle face away from `inside` (for convex shapes).
fn fix_winding(m: &mut TriMesh, inside: Vec3) {
    for t in m.indices.chunks_exact_mut(3) {
        let (a, b, c) = (
            m.positions[t[0] as usize],
            m.positions[t[1] as usize],
            m.positions[t[2] as usize],
        );
        let n = (b - a).cross(c - a);
        if n.dot((a + b + c) / 3.0 - inside) < 0.0 {
            t.swap(1, 2);
        }
    }
}

/// A tube of radius `radius(t)` swept along `path(t)`, t in [0, 1], closed at both ends.
pub fn tube(
    path: impl Fn(f32) -> Vec3,
    radius: impl Fn(f32) -> f32,
    steps: u32,
    sides: u32,
) -> TriMesh {
    let mut m = TriMesh::default();
    let mut normal_ref = Vec3::Y;
    let ring = sides + 1;
    for i in 0..=steps {
        let t = i as f32 / steps as f32;
        let e = 1e-3;
        let tangent = (path((t + e).min(1.0)) - path((t - e).max(0.0))).normalize();
        // a frame that turns as little as possible along the path
        let mut n = normal_ref - tangent * normal_ref.dot(tangent);
        if n.length_squared() < 1e-8 {
            n = tangent.any_orthonormal_vector();
        }
        let n = n.normalize();
        normal_ref = n;
        let b = tangent.cross(n);
        let c = path(t);
        let r = radius(t);
        for s in 0..ring {
            let a = s as f32 / sides as f32 * TAU;
            let dir = n * a.cos() + b * a.sin();
            m.positions.push(c + dir * r);
        }
    }
    for i in 0..steps {
        for s in 0..sides {
            let (a, b2) = (i * ring + s, i * ring + s + 1);
            let (c, d) = (a + ring, b2 + ring);
            m.indices.extend_from_slice(&[a, d, c, a, b2, d]);
        }
    }
    // end caps
    for (i, t) in [(0u32, 0.0f32), (steps, 1.0)] {
        let centre = m.positions.len() as u32;
        m.positions.push(path(t));
        for s in 0..sides {
            let (a, b2) = (i * ring + s, i * ring + s + 1);
            if i == 0 {
                m.indices.extend_from_slice(&[centre, a, b2]);
            } else {
                m.indices.extend_from_slice(&[centre, b2, a]);
            }
        }
    }
    m.smooth_normals();
    m
}

/// Signed volume enclosed by a closed mesh: positive when its triangles face outward.
pub fn signed_volume(m: &TriMesh) -> f32 {
    m.indices
        .chunks_exact(3)
        .map(|t| {
            let (a, b, c) = (
                m.positions[t[0] as usize],
                m.positions[t[1] as usize],
                m.positions[t[2] as usize],
            );
            a.dot(b.cross(c)) / 6.0
        })
        .sum()
}

/// Sweeps a profile along a curve: the generalisation of [`lathe`] to a bent axis.
///
/// Each profile point (r, t) becomes a ring of `sides` vertices (no seam: the ring wraps
/// around) of radius r about `path(t)`, in the plane normal to `tangent(t)`. The rings' frame
/// is carried along the curve by parallel transport from t = 0, so it twists as little as
/// possible. As with `lathe`, the surface faces outward where the profile runs toward larger
/// t on the outside; points with r = 0 close the surface. Repeating a profile point gives a
/// sharp edge there (the rings are not smoothed across it).
pub fn sweep(
    path: impl Fn(f32) -> Vec3,
    tangent: impl Fn(f32) -> Vec3,
    profile: &[Vec2],
    sides: u32,
) -> TriMesh {
    let start = tangent(0.0).normalize();
    let n0 = start.any_orthonormal_vector();
    // the frame (tangent, normal) at t, transported from t = 0 in fixed steps
    let frame = |t: f32| {
        const STEPS: u32 = 256;
        let mut n = n0;
        let mut tan = start;
        for k in 1..=STEPS {
            tan = tangent(t * k as f32 / STEPS as f32).normalize();
            n = (n - tan * n.dot(tan)).normalize();
        }
        (tan, n)
    };
    let mut m = TriMesh::default();
    for p in profile {
        let (tan, n) = frame(p.y);
        let b = tan.cross(n);
        let c = path(p.y);
        for s in 0..sides {
            let a = s as f32 / sides as f32 * TAU;
            m.positions.push(c + (n * a.cos() + b * a.sin()) * p.x);
        }
    }
    for i in 0..profile.len() as u32 - 1 {
        for s in 0..sides {
            let (a, b) = (i * sides + s, i * sides + (s + 1) % sides);
            let (c, d) = (a + sides, b + sides);
            m.indices.extend_from_slice(&[a, b, d, a, d, c]);
        }
    }
    let pos = &m.positions;
    m.indices = m
        .indices
        .chunks_exact(3)
        .filter(|t| {
            let (a, b, c) = (pos[t[0] as usize], pos[t[1] as usize], pos[t[2] as usize]);
            (b - a).cross(c - a).length_squared() > 1e-14
        })
        .flatten()
        .copied()
        .collect();
    m.smooth_normals();
    m
}
