//! The models of the teapot scene. Units are metres, y is up; every part is a named node so
//! that colliders can be built from it by name.

use crate::glb::{Node, TriMesh};
use crate::shapes::{cuboid, lathe, tube};
use glam::{Vec2, Vec3};
use std::f32::consts::PI;

/// Cup dimensions (also used by the app to place things).
pub mod cup_dims {
    /// Inner radius (m).
    pub const INNER_RADIUS: f32 = 0.06;
    /// Inner height, floor to rim (m).
    pub const INNER_HEIGHT: f32 = 0.12;
    /// Wall thickness (m).
    pub const WALL: f32 = 0.008;
    /// Bottom thickness (m).
    pub const BOTTOM: f32 = 0.012;
}

fn node(name: &str, mesh: TriMesh, color: [f32; 4], roughness: f32) -> Node {
    Node::with_mesh(name, mesh, color, roughness)
}

/// The cup: a hollow, open-top body of revolution with a handle. Its inner floor is at y = 0.
pub fn cup() -> Vec<Node> {
    use cup_dims::*;
    let (r, h, t, b) = (INNER_RADIUS, INNER_HEIGHT, WALL, BOTTOM);
    let profile = [
        Vec2::new(0.0, -b),
        Vec2::new(r + t - 0.004, -b),
        Vec2::new(r + t, -b + 0.004),
        Vec2::new(r + t, h),
        Vec2::new(r + 0.5 * t, h + 0.002),
        Vec2::new(r, h),
        Vec2::new(r, 0.004),
        Vec2::new(r - 0.004, 0.0),
        Vec2::new(0.0, 0.0),
    ];
    let body = lathe(&profile, 64);
    let handle = tube(
        |s| {
            let a = -PI / 2.0 + s * PI;
            Vec3::new(r + t + 0.025 * a.cos(), 0.06 + 0.035 * a.sin(), 0.0)
        },
        |_| 0.006,
        24,
        12,
    );
    let white = [0.92, 0.9, 0.86, 1.0];
    vec![
        node("cup_body", body, white, 0.3),
        node("cup_handle", handle, white, 0.3),
    ]
}

/// The table: a top 1.2 × 0.8 m at 0.75 m, 4 legs.
pub fn table() -> Vec<Node> {
    let wood = [0.45, 0.27, 0.14, 1.0];
    let mut out = vec![node(
        "table_top",
        cuboid(Vec3::new(0.0, 0.73, 0.0), Vec3::new(0.6, 0.02, 0.4)),
        wood,
        0.6,
    )];
    for (i, (x, z)) in [(-0.54, -0.34), (0.54, -0.34), (-0.54, 0.34), (0.54, 0.34)]
        .into_iter()
        .enumerate()
    {
        out.push(node(
            &format!("table_leg_{i}"),
            cuboid(Vec3::new(x, 0.355, z), Vec3::new(0.03, 0.355, 0.03)),
            wood,
            0.6,
        ));
    }
    out
}

/// The room: a 5 × 5 m floor and four 3 m walls, 10 cm thick.
pub fn room() -> Vec<Node> {
    let floor = [0.5, 0.47, 0.43, 1.0];
    let wall = [0.82, 0.8, 0.74, 1.0];
    vec![
        node(
            "floor",
            cuboid(Vec3::new(0.0, -0.05, 0.0), Vec3::new(2.6, 0.05, 2.6)),
            floor,
            0.8,
        ),
        node(
            "wall_north",
            cuboid(Vec3::new(0.0, 1.5, -2.55), Vec3::new(2.6, 1.5, 0.05)),
            wall,
            0.9,
        ),
        node(
            "wall_south",
            cuboid(Vec3::new(0.0, 1.5, 2.55), Vec3::new(2.6, 1.5, 0.05)),
            wall,
            0.9,
        ),
        node(
            "wall_west",
            cuboid(Vec3::new(-2.55, 1.5, 0.0), Vec3::new(0.05, 1.5, 2.5)),
            wall,
            0.9,
        ),
        node(
            "wall_east",
            cuboid(Vec3::new(2.55, 1.5, 0.0), Vec3::new(0.05, 1.5, 2.5)),
            wall,
            0.9,
        ),
    ]
}
