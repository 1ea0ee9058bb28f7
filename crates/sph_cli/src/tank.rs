//! The closed tank of boundary particles that the stability suite, the benches and the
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
