//! The switch `backend: cpu | gpu | auto` ([`sph::settings::Backend`]): which executor runs a
//! world, and why, in words a user reads.

use crate::context::GpuContext;
use crate::error::GpuError;
use crate::world::{check_limits, check_supported};
use sph::settings::Backend;
use sph::world::FluidWorld;

/// The backend a host runs a world on, with the adapter and the reason.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BackendChoice {
    /// [`Backend::Cpu`] or [`Backend::Gpu`] (never `Auto`).
    pub backend: Backend,
    /// The adapter that was looked at ([`GpuContext::describe`]), if one was: for a CPU
    /// choice of `auto` it is the adapter that was passed over.
    pub adapter: Option<String>,
    /// Why this backend, e.g. "software adapter (llvmpipe …): its timings are not GPU
    /// timings" or "the GPU backend does not implement the effect SurfaceTension".
    pub reason: String,
}

impl BackendChoice {
    /// The CPU, for `reason`, having looked at `adapter` (if any).
    pub fn cpu(adapter: Option<String>, reason: impl Into<String>) -> Self {
        Self {
            backend: Backend::Cpu,
            adapter,
            reason: reason.into(),
        }
    }

    /// True if the choice is the GPU.
    pub fn is_gpu(&self) -> bool {
        self.backend == Backend::Gpu
    }
}

impl std::fmt::Display for BackendChoice {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.backend)?;
        if let Some(a) = &self.adapter {
            write!(f, " on {a}")?;
        }
        write!(f, ": {}", self.reason)
    }
}

/// Chooses the backend for `world` on `ctx`, a device the host already holds (or the error
/// that made one impossible: [`GpuError::NoAdapter`] for a host without a device).
///
/// - `cpu`: the CPU, without looking at the device.
/// - `gpu`: the GPU if the scene is implemented there ([`check_supported`]) and fits the
///   device's limits, else the error naming what is not implemented or the limit; a software
///   adapter is accepted (the reason says its timings are not GPU timings).
/// - `auto`: the GPU only when the adapter is a real one (not
///   [`wgpu::DeviceType::Cpu`], see [`GpuContext::is_software`]), the scene is implemented
///   there and fits; otherwise the CPU, and the reason says which of these failed.
pub fn select_backend_on(
    requested: Backend,
    ctx: Result<&GpuContext, &GpuError>,
    world: &FluidWorld,
) -> Result<BackendChoice, GpuError> {
    if requested == Backend::Cpu {
        return Ok(BackendChoice::cpu(None, "asked for the CPU"));
    }
    let ctx = match (ctx, requested) {
        (Ok(ctx), _) => ctx,
        (Err(e), Backend::Gpu) => return Err(e.clone()),
        (Err(e), _) => return Ok(BackendChoice::cpu(None, e.to_string())),
    };
    let adapter = Some(ctx.describe());
    let fits = check_supported(world).and_then(|()| check_limits(ctx, world));
    match (requested, fits) {
        (Backend::Gpu, Err(e)) => Err(e),
        (Backend::Gpu, Ok(())) => Ok(BackendChoice {
            backend: Backend::Gpu,
            adapter,
            reason: if ctx.is_software() {
                "asked for the GPU (a software adapter: its timings are not GPU timings)".into()
            } else {
                "asked for the GPU".into()
            },
        }),
        (_, Err(e)) => Ok(BackendChoice::cpu(adapter, e.to_string())),
        (_, Ok(())) if ctx.is_software() => Ok(BackendChoice::cpu(
            adapter,
            format!(
                "software adapter ({}): it runs the shaders on the CPU, slower than the CPU backend",
                ctx.adapter_info().name
            ),
        )),
        (_, Ok(())) => Ok(BackendChoice {
            backend: Backend::Gpu,
            adapter,
            reason: "a hardware adapter, and every part of the scene runs on the GPU".into(),
        }),
    }
}

/// Chooses the backend for `world` on a device of its own ([`GpuContext::headless`], created
/// only when `requested` is not `cpu`), as [`select_backend_on`]; returns the device with the
/// choice when the choice is the GPU.
pub fn select_backend(
    requested: Backend,
    world: &FluidWorld,
) -> Result<(BackendChoice, Option<GpuContext>), GpuError> {
    if requested == Backend::Cpu {
        return Ok((
            select_backend_on(requested, Err(&no_device()), world)?,
            None,
        ));
    }
    let ctx = GpuContext::headless();
    let choice = select_backend_on(requested, ctx.as_ref(), world)?;
    let ctx = if choice.is_gpu() { ctx.ok() } else { None };
    Ok((choice, ctx))
}

fn no_device() -> GpuError {
    GpuError::NoAdapter("no device was asked for".into())
}
