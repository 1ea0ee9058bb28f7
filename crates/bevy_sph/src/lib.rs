//! # bevy_sph — SPH water for Bevy
//!
//! Add [`SphPlugins`], put components on entities, and water behaves. The simulation is the
//! [`core`] crate (`sph`), a Bevy-free SPH engine; this crate is a thin adapter around it:
//! sync colliders and emitters in, step in the fixed timestep, write statistics and render data
//! back. Particles live in the [`FluidParticles`] resource and are never entities.
//!
//! | plugin | what it does |
//! | --- | --- |
//! | [`SphPlugin`] | settings, the fluid resource, the systems in [`SphSystems`] (schedule injectable, default [`FixedUpdate`](bevy::app::FixedUpdate)), pause and single step |
//! | [`SphDiagnosticsPlugin`] | particle count, step time, substeps, density error in Bevy's `DiagnosticsStore` |
//! | `SphRenderPlugin` (feature `render`) | every particle in one instanced draw, coloured by speed, density or pressure |
//!
//! | component / resource | meaning |
//! | --- | --- |
//! | [`SphCollider`] | a box, tank, sphere, cylinder, cup, plane or the entity's mesh; boundary particles or analytic; static or kinematic |
//! | [`SphColliderHierarchy`] | on a glTF scene root: colliders for the meshes it names, once the scene has spawned |
//! | [`FluidEmitter`] | a nozzle at the entity's transform, pouring along its forward axis |
//! | [`FluidKillVolume`] | removes the particles that enter it |
//! | [`SphSettings`], [`SphGravity`], [`SphStepping`] | numerics, gravity, pause / single step |
//!
//! ## Quick start
//!
//! ```no_run
//! use bevy::prelude::*;
//! use bevy_sph::prelude::*;
//!
//! fn main() {
//!     App::new()
//!         .add_plugins((DefaultPlugins, SphPlugins))
//!         .add_systems(Startup, setup)
//!         .run();
//! }
//!
//! fn setup(mut commands: Commands) {
//!     // a cup of boundary particles, and a nozzle above it pointing down
//!     commands.spawn((SphCollider::cup(0.08, 0.12, 0.02), Transform::default()));
//!     commands.spawn((
//!         FluidEmitter { speed: 1.0, radius: 0.02, ..default() },
//!         Transform::from_xyz(0.0, 0.3, 0.0).looking_to(Vec3::NEG_Y, Vec3::X),
//!     ));
//! }
//! ```

pub mod collider;
pub mod diagnostics;
pub mod emitter;
pub mod fluid;
mod plugin;
#[cfg(feature = "render")]
pub mod render;
pub mod settings;

pub use collider::{
    ColliderMotion, ColliderRepresentation, SphCollider, SphColliderBody, SphColliderHierarchy,
    SphColliderHierarchyFailed, SphColliderShape, SphCollidersReady,
};
pub use diagnostics::SphDiagnosticsPlugin;
pub use emitter::{FluidEmitter, FluidKillVolume};
pub use fluid::FluidParticles;
pub use plugin::{SphPlugin, SphPlugins, SphSystems};
#[cfg(feature = "render")]
pub use render::{ParticleColorMode, SphRenderPlugin, SphRenderSettings};
pub use settings::{
    SphGravity, SphKernel, SphSettings, SphSolver, SphStepping, SphTimeStep, SphViscosity,
};

/// The Bevy-free SPH core.
pub use sph as core;

/// Everything a game needs.
pub mod prelude {
    pub use crate::{
        ColliderMotion, ColliderRepresentation, FluidEmitter, FluidKillVolume, FluidParticles,
        SphCollider, SphColliderHierarchy, SphColliderHierarchyFailed, SphColliderShape,
        SphCollidersReady, SphGravity, SphPlugin, SphPlugins, SphSettings, SphSolver, SphStepping,
        SphSystems,
    };
    #[cfg(feature = "render")]
    pub use crate::{ParticleColorMode, SphRenderPlugin, SphRenderSettings};
}
