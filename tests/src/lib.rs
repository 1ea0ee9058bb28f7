//! Shared helpers of the integration tests (the tests themselves are in `tests/`).

use sph::prelude::*;

/// A closed tank of boundary particles with inner walls at [0, size], and a block of fluid on
/// the lattice of the walls, `counts` particles per axis, starting two spacings (4r) from the
/// walls. With less, the Akinci boundary makes the wall-adjacent layer over-dense (6 % at one
/// spacing, more in corners) and the first step throws the fluid off the walls; the peers'
/// dam-break spec leaves the same gap.
pub fn tank_with_block(settings: SimulationSettings, size: Vec3, counts: [u32; 3]) -> FluidWorld {
    sph_test_support::tank::tank_with_block(settings, size, counts)
}

/// Like [`tank_with_block`], with the first fluid particle at `first`.
pub fn tank_with_block_at(
    settings: SimulationSettings,
    size: Vec3,
    first: Vec3,
    counts: [u32; 3],
) -> FluidWorld {
    tank_with_walls(settings, size, first, counts, 1)
}

/// Like [`tank_with_block_at`], with walls `layers` particles thick.
pub fn tank_with_walls(
    settings: SimulationSettings,
    size: Vec3,
    first: Vec3,
    counts: [u32; 3],
    layers: u32,
) -> FluidWorld {
    sph_test_support::tank::tank_with_moving_block_in(settings, size, first, counts, layers, |_| {
        Vec3::ZERO
    })
}

/// DFSPH with these tolerances (per cent).
pub fn dfsph(density_pct: f32, divergence_pct: f32) -> SolverSettings {
    SolverSettings::Dfsph {
        max_density_error_pct: density_pct,
        min_iterations: 2,
        max_iterations: 200,
        divergence_solve: true,
        max_divergence_error_pct: divergence_pct,
        max_divergence_iterations: 100,
        warm_start: true,
    }
}
