//! Closed tanks and the dam's gate: the containers the stability suite, the benches and the
//! integration tests run their water in.

use sph::boundary::{BoundaryMotion, BoundarySet, Pose};
use sph::prelude::*;

/// A world with a closed single-layer tank of boundary particles, inner walls at [0, size].
pub fn tank_world(settings: SimulationSettings, size: Vec3) -> FluidWorld {
    tank_world_with_layers(settings, size, 1)
}

/// Like [`tank_world`], with walls `layers` particles thick (extra layers outward).
pub fn tank_world_with_layers(settings: SimulationSettings, size: Vec3, layers: u32) -> FluidWorld {
    let mut world = FluidWorld::new(settings).expect("valid settings");
    let walls = sph::sampling::box_container(Vec3::ZERO, size, settings.spacing(), layers)
        .expect("tank sampling");
    world.add_boundary(BoundarySet::new(
        "tank",
        BoundaryMotion::Static,
        walls,
        Pose::default(),
    ));
    world
}

/// The dam's gate: a static plane of boundary particles at x = `x`, rows `spacing` apart from
/// the floor to `height`, `z_steps` equal steps across the tank's `depth`.
pub fn gate(x: f32, height: f32, depth: f32, z_steps: u32, spacing: f32) -> BoundarySet {
    let rows = (height / spacing).ceil() as u32;
    let points = (0..=rows)
        .flat_map(|j| {
            (0..=z_steps)
                .map(move |k| Vec3::new(x, j as f32 * spacing, depth * k as f32 / z_steps as f32))
        })
        .collect();
    BoundarySet::new("gate", BoundaryMotion::Static, points, Pose::default())
}

/// Edge of the bulk along an axis: the coordinate beyond which fewer than 0.5 % of the
/// particles lie (splashes do not count); 0 for no particles.
pub fn extent(world: &FluidWorld, axis: usize) -> f32 {
    let mut xs: Vec<f32> = world.positions().iter().map(|p| p[axis]).collect();
    if xs.is_empty() {
        return 0.0;
    }
    xs.sort_by(f32::total_cmp);
    xs[xs.len() - 1 - xs.len() / 200]
}
