//! The teapot scene's geometry: the app's spout constants agree with the model generator, and
//! a stream leaving the tilted spout falls into the cup (ballistic flight under gravity).

use bevy::prelude::*;
use bevy_sph_app::scenes::*;

/// Cup inner radius and height (assetgen's cup).
const CUP_INNER_RADIUS: f32 = 0.06;
const CUP_INNER_HEIGHT: f32 = 0.12;

#[test]
fn spout_constants_match_the_model() {
    let (tip, _) = assetgen::teapot_spout_tip();
    assert!(
        tip.distance(SPOUT_TIP_LOCAL) < 1e-3,
        "app {SPOUT_TIP_LOCAL} vs model {tip}"
    );
    assert!((assetgen::TEAPOT_SPOUT_INNER_RADIUS - SPOUT_RADIUS).abs() < 1e-6);
}

#[test]
fn the_stream_falls_into_the_cup() {
    let (_, dir_local) = assetgen::teapot_spout_tip();
    let t = teapot_transform();
    let dir = t.rotation * dir_local;
    assert!(dir.y < 0.0, "the tilted spout points down: {dir}");
    let p0 = t.transform_point(SPOUT_TIP_LOCAL);
    let v0 = dir * SPOUT_SPEED;
    let g = -9.81;
    // where the centre of the stream crosses a height y (the later root)
    let at_height = |y: f32| {
        let (a, b, c) = (0.5 * g, v0.y, p0.y - y);
        let t = (-b - (b * b - 4.0 * a * c).sqrt()) / (2.0 * a);
        p0 + v0 * t + Vec3::new(0.0, 0.5 * g * t * t, 0.0)
    };
    let rim = at_height(CUP_POSITION.y + CUP_INNER_HEIGHT);
    let floor = at_height(CUP_POSITION.y);
    let off_axis = |p: Vec3| Vec2::new(p.x - CUP_POSITION.x, p.z - CUP_POSITION.z).length();
    // the stream is a few particles wide (the opening's radius): keep it that far inside
    let margin = SPOUT_RADIUS + 0.005;
    assert!(
        off_axis(rim) < CUP_INNER_RADIUS - margin,
        "enters the opening at {rim}"
    );
    assert!(
        off_axis(floor) < CUP_INNER_RADIUS - margin,
        "lands on the cup floor at {floor}"
    );
}
