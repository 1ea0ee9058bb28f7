//! The teapot: a procedural one (not the Utah patches), sized to go with the cup. Upright,
//! its base on y = 0, axis +Y, spout toward +X and handle toward −X.
//!
//! - `teapot_body`: a lathe of a bulging profile, a shell with a 4 mm wall, open at the top.
//! - `teapot_lid`: a lathe resting on the rim, with a plug that fits the opening and a knob.
//! - `teapot_spout`: a tapering pipe swept along a Bézier centreline that leaves the lower
//!   body and rises above the rim; it is hollow near the tip, where water comes out.
//! - `teapot_handle`: a tube swept along a C-shaped Bézier curve on the far side.
//! - `spout_tip`: a marker (no mesh) at the centre of the spout's opening, its −Z axis along
//!   the outflow direction.

use crate::curve::CubicBezier;
use crate::glb::{Node, TriMesh};
use crate::shapes::{sweep, tube};
use glam::{Mat3, Quat, Vec2, Vec3};
use std::f32::consts::PI;

/// Teapot dimensions (m).
pub mod dims {
    /// Largest outer radius of the body (at the bulge).
    pub const BODY_RADIUS: f32 = 0.087;
    /// Wall thickness of the body.
    pub const WALL: f32 = 0.004;
    /// Outer radius of the neck, just under the rim.
    pub const NECK_RADIUS: f32 = 0.058;
    /// Height of the top of the rim (the lid rests there).
    pub const RIM_HEIGHT: f32 = 0.110;
    /// Height of the top of the knob: the teapot's total height.
    pub const TOTAL_HEIGHT: f32 = 0.150;
    /// Outer radius of the spout where it leaves the body.
    pub const SPOUT_BASE_RADIUS: f32 = 0.019;
    /// Outer radius of the spout at its tip.
    pub const SPOUT_TIP_RADIUS: f32 = 0.0085;
    /// Wall thickness of the spout.
    pub const SPOUT_WALL: f32 = 0.0025;
    /// Inner radius of the spout at its tip (the opening water comes out of).
    pub const SPOUT_TIP_INNER_RADIUS: f32 = SPOUT_TIP_RADIUS - SPOUT_WALL;
    /// Radius of the handle's cross-section.
    pub const HANDLE_RADIUS: f32 = 0.0065;
}
use dims::*;

/// Angular resolution of the lathed parts and of the spout.
const SEGMENTS: u32 = 64;
/// Angular resolution of the spout and the handle.
const SIDES: u32 = 32;

/// The spout's centreline, from inside the lower body (t = 0) to the centre of the opening
/// (t = 1). It leaves the body horizontally and turns upward.
pub fn spout_curve() -> CubicBezier<Vec3> {
    CubicBezier::new(
        Vec3::new(0.060, 0.034, 0.0),
        Vec3::new(0.122, 0.030, 0.0),
        Vec3::new(0.136, 0.102, 0.0),
        Vec3::new(0.180, 0.132, 0.0),
    )
}

/// The handle's centreline: a C on the −X side, both ends sunk into the body wall.
pub fn handle_curve() -> CubicBezier<Vec3> {
    CubicBezier::new(
        Vec3::new(-0.054, 0.094, 0.0),
        Vec3::new(-0.125, 0.114, 0.0),
        Vec3::new(-0.142, 0.020, 0.0),
        Vec3::new(-0.076, 0.034, 0.0),
    )
}

/// Outer radius of the spout at parameter `t` of its centreline: a taper that narrows fastest
/// near the body.
pub fn spout_radius(t: f32) -> f32 {
    SPOUT_TIP_RADIUS + (SPOUT_BASE_RADIUS - SPOUT_TIP_RADIUS) * (1.0 - t).powf(1.4)
}

/// Centre of the spout's opening and the unit outflow direction there (the centreline's
/// tangent), teapot upright.
pub fn spout_tip() -> (Vec3, Vec3) {
    let c = spout_curve();
    (c.point(1.0), c.derivative(1.0).normalize())
}

/// The rotation that turns −Z (Bevy's forward) to `forward`, keeping +Y as near up as it can.
pub fn look_rotation(forward: Vec3) -> Quat {
    let z = -forward.normalize();
    let x = Vec3::Y.cross(z).normalize();
    let y = z.cross(x);
    let q = Quat::from_mat3(&Mat3::from_cols(x, y, z)).normalize();
    // q and −q are the same rotation: write the one with w ≥ 0
    if q.w < 0.0 { -q } else { q }
}

/// The outer profile of the body (r, y), from the centre of the base up to the neck just
/// below the rim: a flat foot, the bulge, the shoulder and a short vertical neck.
pub fn body_outer_profile() -> Vec<Vec2> {
    let lower = CubicBezier::new(
        Vec2::new(0.055, 0.0),
        Vec2::new(0.075, 0.0),
        Vec2::new(BODY_RADIUS, 0.018),
        Vec2::new(BODY_RADIUS, 0.045),
    );
    let shoulder = CubicBezier::new(
        Vec2::new(BODY_RADIUS, 0.045),
        Vec2::new(BODY_RADIUS, 0.074),
        Vec2::new(NECK_RADIUS, 0.084),
        Vec2::new(NECK_RADIUS, 0.100),
    );
    let mut p = vec![Vec2::ZERO, Vec2::new(0.03, 0.0)];
    p.extend(lower.sample(24));
    p.extend(shoulder.sample(28).into_iter().skip(1));
    p.push(Vec2::new(NECK_RADIUS, RIM_HEIGHT - WALL / 2.0));
    p
}

/// Outer radius of the body at height `y` (0 outside the body's height range).
pub fn body_radius_at(y: f32) -> f32 {
    let p = body_outer_profile();
    p.windows(2)
        .find(|w| w[0].y <= y && y <= w[1].y && w[1].y > w[0].y)
        .map_or(0.0, |w| {
            let s = (y - w[0].y) / (w[1].y - w[0].y);
            w[0].x + (w[1].x - w[0].x) * s
        })
}

/// Offsets a profile polyline by `d` to its right (inward for a profile that runs up the
/// outside of a lathe).
fn offset_inward(p: &[Vec2], d: f32) -> Vec<Vec2> {
    (0..p.len())
        .map(|i| {
            let (a, b) = (p[i.saturating_sub(1)], p[(i + 1).min(p.len() - 1)]);
            let t = (b - a).normalize();
            p[i] - Vec2::new(t.y, -t.x) * d
        })
        .collect()
}

/// The body: the outer profile up to a rounded rim, then the same curve offset inward by the
/// wall thickness down to the inner floor.
fn body() -> TriMesh {
    let outer = body_outer_profile();
    // the wall below the foot's flat part is the floor; offset the curved part only
    let curved = &outer[2..];
    let inner = offset_inward(curved, WALL);
    let mut p = outer.clone();
    // a half-round rim between the outer and the inner wall
    let (ro, ri) = (curved[curved.len() - 1], inner[inner.len() - 1]);
    let centre = (ro + ri) / 2.0;
    for k in 1..8 {
        let a = k as f32 / 8.0 * PI;
        p.push(centre + Vec2::new(a.cos(), a.sin()) * (WALL / 2.0));
    }
    p.extend(inner.iter().rev());
    p.push(Vec2::new(0.0, inner[0].y));
    sweep(|y| Vec3::Y * y, |_| Vec3::Y, &p, SEGMENTS)
}

/// The lid: a plug that fits the opening, a lip resting on the rim, a low dome and a knob.
fn lid() -> TriMesh {
    let plug = NECK_RADIUS - WALL - 0.003;
    let lip = NECK_RADIUS + 0.003;
    let y0 = RIM_HEIGHT;
    let mut p = vec![
        Vec2::new(0.0, y0 - 0.012),
        Vec2::new(plug, y0 - 0.012),
        Vec2::new(plug, y0 - 0.012),
        Vec2::new(plug, y0),
        Vec2::new(plug, y0),
        Vec2::new(lip, y0),
        Vec2::new(lip + 0.0012, y0 + 0.0015),
        Vec2::new(lip, y0 + 0.003),
    ];
    let dome = CubicBezier::new(
        Vec2::new(lip, y0 + 0.003),
        Vec2::new(0.045, y0 + 0.007),
        Vec2::new(0.025, y0 + 0.018),
        Vec2::new(0.009, y0 + 0.019),
    );
    p.extend(dome.sample(20).into_iter().skip(1));
    // the knob: a neck, then most of a ball, flattened to a tiny disc at the very top
    let ball_r = 0.011;
    let ball_c = Vec2::new(0.0, TOTAL_HEIGHT - ball_r);
    p.push(Vec2::new(0.0065, y0 + 0.021));
    for k in 0..=16 {
        let a = -0.25 * PI + k as f32 / 16.0 * 0.72 * PI;
        p.push(ball_c + Vec2::new(a.cos(), a.sin()) * ball_r);
    }
    p.push(Vec2::new(0.0, TOTAL_HEIGHT));
    sweep(|y| Vec3::Y * y, |_| Vec3::Y, &p, SEGMENTS)
}

/// The spout: solid where it is inside the body, a pipe from `BORE_START` to the tip.
fn spout() -> TriMesh {
    const STEPS: u32 = 32;
    const BORE_START: f32 = 0.125;
    let c = spout_curve();
    let inner = |t: f32| spout_radius(t) - SPOUT_WALL;
    let mut p = vec![Vec2::ZERO, Vec2::new(spout_radius(0.0), 0.0)];
    p.extend((0..=STEPS).map(|i| {
        let t = i as f32 / STEPS as f32;
        Vec2::new(spout_radius(t), t)
    }));
    p.push(Vec2::new(SPOUT_TIP_RADIUS, 1.0));
    p.push(Vec2::new(SPOUT_TIP_INNER_RADIUS, 1.0));
    let bore = (BORE_START * STEPS as f32) as u32;
    p.extend((bore..=STEPS).rev().map(|i| {
        let t = i as f32 / STEPS as f32;
        Vec2::new(inner(t), t)
    }));
    p.push(Vec2::new(inner(BORE_START), BORE_START));
    p.push(Vec2::new(0.0, BORE_START));
    sweep(|t| c.point(t), |t| c.derivative(t), &p, SIDES)
}

/// The handle: a round tube along the C curve.
fn handle() -> TriMesh {
    let c = handle_curve();
    tube(|t| c.point(t), |_| HANDLE_RADIUS, 40, SIDES / 2)
}

/// The teapot's nodes: body, lid, spout, handle (a blue glaze) and the `spout_tip` marker.
pub fn teapot() -> Vec<Node> {
    // a cobalt glaze, linear RGBA; low roughness for the glassy look
    let glaze = [0.05, 0.12, 0.42, 1.0];
    let (tip, dir) = spout_tip();
    vec![
        Node::with_mesh("teapot_body", body(), glaze, 0.12),
        Node::with_mesh("teapot_lid", lid(), glaze, 0.12),
        Node::with_mesh("teapot_spout", spout(), glaze, 0.12),
        Node::with_mesh("teapot_handle", handle(), glaze, 0.12),
        Node::marker("spout_tip", tip, look_rotation(dir)),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes::signed_volume;

    fn part(name: &str) -> TriMesh {
        teapot()
            .into_iter()
            .find(|n| n.name == name)
            .and_then(|n| n.mesh)
            .expect(name)
    }

    #[test]
    fn parts_are_closed_and_face_outward() {
        for name in ["teapot_body", "teapot_lid", "teapot_spout", "teapot_handle"] {
            let v = signed_volume(&part(name));
            assert!(v > 0.0, "{name}: {v}");
        }
        // the body is a thin shell: far less than the volume it encloses
        let v = signed_volume(&part("teapot_body"));
        let enclosed = PI * BODY_RADIUS.powi(2) * RIM_HEIGHT;
        assert!(v < 0.2 * enclosed, "{v} vs {enclosed}");
        // ... that does not change when moved (a closed surface)
        let moved = part("teapot_body").translated(Vec3::new(0.3, -0.2, 0.1));
        assert!((signed_volume(&moved) - v).abs() < 1e-3 * v);
    }

    #[test]
    fn spout_opening_is_a_ring_around_the_marker() {
        let (tip, dir) = spout_tip();
        let spout = part("teapot_spout");
        let ring: Vec<f32> = spout
            .positions
            .iter()
            .filter(|p| (**p - tip).dot(dir).abs() < 1e-5)
            .map(|p| (*p - tip).length())
            .collect();
        assert!(ring.len() >= 2 * SIDES as usize, "{}", ring.len());
        for r in &ring {
            let on_inner = (r - SPOUT_TIP_INNER_RADIUS).abs() < 1e-5;
            let on_outer = (r - SPOUT_TIP_RADIUS).abs() < 1e-5;
            assert!(on_inner || on_outer, "{r}");
        }
        assert!(
            ring.iter()
                .any(|r| (r - SPOUT_TIP_INNER_RADIUS).abs() < 1e-5)
        );
        // nothing of the spout lies beyond the opening
        assert!(spout.positions.iter().all(|p| (*p - tip).dot(dir) < 1e-5));
    }

    #[test]
    fn spout_and_handle_ends_are_sunk_into_the_body() {
        // the end circles of both parts lie inside the body's outer surface
        for (curve, radius) in [
            (spout_curve(), spout_radius(0.0)),
            (handle_curve(), HANDLE_RADIUS),
        ] {
            for t in [0.0, 1.0] {
                if curve.points == spout_curve().points && t == 1.0 {
                    continue; // the spout's far end is its opening
                }
                let (c, d) = (curve.point(t), curve.derivative(t).normalize());
                let (u, v) = d.any_orthonormal_pair();
                for k in 0..16 {
                    let a = k as f32 / 16.0 * 2.0 * PI;
                    let p = c + (u * a.cos() + v * a.sin()) * radius;
                    let r = Vec2::new(p.x, p.z).length();
                    assert!(r < body_radius_at(p.y), "{p} outside the body");
                }
            }
        }
        // and their middles are well outside it
        for curve in [spout_curve(), handle_curve()] {
            let p = curve.point(0.5);
            assert!(Vec2::new(p.x, p.z).length() > body_radius_at(p.y) + 0.02);
        }
    }

    #[test]
    fn lid_fits_the_opening_and_rests_on_the_rim() {
        let lid = part("teapot_lid");
        let body = part("teapot_body");
        let inner_neck = NECK_RADIUS - WALL;
        // the part of the lid below the rim (its plug) is narrower than the opening
        for p in lid.positions.iter().filter(|p| p.y < RIM_HEIGHT - 1e-6) {
            assert!(Vec2::new(p.x, p.z).length() < inner_neck - 0.001, "{p}");
        }
        let lid_low = lid.positions.iter().map(|p| p.y).fold(f32::MAX, f32::min);
        let rim = body.positions.iter().map(|p| p.y).fold(f32::MIN, f32::max);
        assert!((rim - RIM_HEIGHT).abs() < 1e-5, "{rim}");
        assert!(lid_low < RIM_HEIGHT && lid_low > 0.08, "{lid_low}");
        let top = lid.positions.iter().map(|p| p.y).fold(f32::MIN, f32::max);
        assert!((top - TOTAL_HEIGHT).abs() < 1e-6);
    }

    #[test]
    fn look_rotation_turns_forward_and_keeps_up() {
        for f in [
            Vec3::X,
            Vec3::new(0.8, 0.6, 0.0),
            Vec3::new(-0.3, -0.2, 0.9),
        ] {
            let q = look_rotation(f);
            assert!((q * Vec3::NEG_Z - f.normalize()).length() < 1e-5);
            assert!((q * Vec3::X).y.abs() < 1e-5, "no roll");
            assert!(q.w >= 0.0 && q.is_normalized());
        }
    }
}
