//! # sph — the SPH core of bevy_sph
//!
//! A smoothed-particle-hydrodynamics fluid engine with no window and no game engine: it runs,
//! is tested and is benchmarked headless, and the `bevy_sph` plugin wraps it.
//!
//! | piece | module |
//! | --- | --- |
//! | particles as structure of arrays | [`particles`] |
//! | per-particle state a solver keeps across steps (DFSPH's warm start) | [`carried`] |
//! | uniform grid, z-order sorted | [`grid`], [`neighbors`] |
//! | kernels: cubic spline, Wendland C2, Müller 2003 set | [`kernel`] |
//! | solvers: Müller 2003, WCSPH, DFSPH | [`solver`], [`settings::SolverSettings`] |
//! | Akinci 2012 boundary particles, static and kinematic | [`boundary`], [`sampling`] |
//! | solid geometry: one shape vocabulary (half extents, metres) | [`shape`] |
//! | analytic colliders (plane, box, sphere, cylinder, cup) | [`collider`] |
//! | emitters, lattice fills, kill volumes | [`emitter`] |
//! | fixed and CFL-adaptive stepping | [`world::FluidWorld::advance`] |
//! | opt-in effects: viscosity (explicit, implicit), XSPH, surface tension and adhesion, vorticity confinement, boundary friction | [`effects`] |
//! | per-step statistics | [`stats`] |
//! | scene description (serde) | [`scene`] |
//! | measured solver presets (game, balanced, accurate) | [`presets`] |
//! | refused input: one error with the path of the bad value | [`error`] |
//!
//! ```
//! use sph::prelude::*;
//! let mut world = FluidWorld::new(SimulationSettings::default()).unwrap();
//! world.add_collider(Collider::tank(Vec3::ZERO, Vec3::new(1.0, 1.0, 0.4), 0.1));
//! world.fill_block(&FluidBlock { min: Vec3::ZERO, max: Vec3::new(0.3, 0.5, 0.4), velocity: Vec3::ZERO });
//! for _ in 0..10 {
//!     world.advance(1.0 / 60.0);
//! }
//! assert!(world.last_stats().density_error_avg < 0.01);
//! ```

pub mod boundary;
pub mod carried;
pub mod collider;
pub mod effects;
pub mod emitter;
pub mod error;
pub mod grid;
pub mod guards;
pub mod kernel;
pub mod neighbors;
pub mod particles;
pub mod presets;
pub mod sampling;
pub mod scene;
pub mod settings;
pub mod shape;
pub mod solver;
pub mod stats;
pub mod viscosity;
pub mod world;

/// The types most programs need.
pub mod prelude {
    pub use crate::boundary::{BoundaryId, BoundaryMotion, BoundarySet, Pose};
    pub use crate::collider::{Collider, ColliderMode, ColliderShape};
    pub use crate::effects::{EffectKind, EffectSpec};
    pub use crate::emitter::{FluidBlock, KillVolume, NozzleEmitter};
    pub use crate::error::ValidationError;
    pub use crate::guards::StepGuards;
    pub use crate::kernel::KernelKind;
    pub use crate::scene::Scene;
    pub use crate::settings::{
        Aabb, SimulationSettings, SolverKind, SolverSettings, TimeStepMode, ViscosityModel,
    };
    pub use crate::shape::Shape;
    pub use crate::stats::{FrameStats, StepStats};
    pub use crate::world::FluidWorld;
    pub use glam::{Quat, Vec3};
}

pub use glam;

/// Size of the thread pool the engine runs on.
pub fn rayon_threads() -> usize {
    rayon::current_num_threads()
}
