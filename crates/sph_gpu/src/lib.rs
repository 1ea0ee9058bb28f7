//! The GPU backend of the SPH core: the same [`sph::scene::Scene`] stepped by wgpu compute
//! shaders (WGSL), without Bevy.
//!
//! ```no_run
//! use sph_gpu::{GpuContext, GpuWorld};
//! # fn run(world: &sph::world::FluidWorld) -> Result<(), sph_gpu::GpuError> {
//! let ctx = GpuContext::headless()?;
//! let mut gpu = GpuWorld::from_world(&ctx, world)?;
//! let frame = gpu.advance(1.0 / 60.0)?;
//! let positions = gpu.positions()?;
//! # Ok(()) }
//! ```

mod buffers;
pub mod context;
pub mod error;
mod grid;
pub mod params;
mod pipelines;
pub mod world;

pub use context::GpuContext;
pub use error::GpuError;
pub use world::{GpuState, GpuWorld, check_supported};
