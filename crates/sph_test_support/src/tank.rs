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

/// A closed single-layer tank with inner walls at [0, size] and a block of fluid on the walls'
/// lattice, `counts` particles per axis, its first particle at `first`, each particle moving
/// at `velocity(position)`.
pub fn tank_with_moving_block(
    settings: SimulationSettings,
    size: Vec3,
    first: Vec3,
    counts: [u32; 3],
    velocity: impl Fn(Vec3) -> Vec3,
) -> FluidWorld {
    tank_with_moving_block_in(settings, size, first, counts, 1, velocity)
}

/// Like [`tank_with_moving_block`], with walls `layers` particles thick.
pub fn tank_with_moving_block_in(
    settings: SimulationSettings,
    size: Vec3,
    first: Vec3,
    counts: [u32; 3],
    layers: u32,
    velocity: impl Fn(Vec3) -> Vec3,
) -> FluidWorld {
    let mut world = tank_world_with_layers(settings, size, layers);
    let points = sph::emitter::lattice(first, counts, settings.spacing());
    world.add_particles(points.into_iter().map(|p| (p, velocity(p))));
    world
}

/// A closed single-layer tank with a block of fluid at rest, its first particle two spacings
/// (4r) from the walls. With less, the Akinci boundary makes the wall-adjacent layer over-dense
/// (6 % at one spacing, more in corners) and the first step throws the fluid off the walls;
/// the peers' dam-break spec leaves the same gap.
pub fn tank_with_block(settings: SimulationSettings, size: Vec3, counts: [u32; 3]) -> FluidWorld {
    let first = Vec3::splat(2.0 * settings.spacing());
    tank_with_moving_block(settings, size, first, counts, |_| Vec3::ZERO)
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
