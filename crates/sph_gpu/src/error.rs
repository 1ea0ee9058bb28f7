//! Errors of the GPU backend.

use std::fmt;

/// Why the GPU backend cannot run (or stopped running) a scene.
#[derive(Debug, Clone, PartialEq)]
pub enum GpuError {
    /// No GPU adapter (hardware or software Vulkan/Metal/DX12) was found.
    NoAdapter(String),
    /// The adapter refused to create a device.
    RequestDevice(String),
    /// The device was lost (driver reset, GPU removed, out of memory), or a submission or
    /// read-back could not complete.
    DeviceLost(String),
    /// The scene needs more than the device allows.
    LimitExceeded {
        /// Name of the `wgpu::Limits` field.
        limit: &'static str,
        /// What the scene needs.
        needed: u64,
        /// What the device allows.
        allowed: u64,
        /// Fluid particles (capacity) of the scene.
        particles: usize,
    },
    /// An effect the GPU backend does not implement was asked for (named as in
    /// `sph::effects::EffectKind::name`).
    UnsupportedEffect(String),
    /// A pressure solver the GPU backend does not implement.
    UnsupportedSolver(&'static str),
    /// Another part of the scene the GPU backend does not implement (a kernel, a viscosity
    /// model, analytic colliders, ...), named.
    Unsupported(String),
    /// The scene description itself is invalid.
    Scene(String),
    /// The GPU reported a validation error (a bug of this crate, or a driver bug).
    Validation(String),
}

impl fmt::Display for GpuError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            GpuError::NoAdapter(why) => write!(
                f,
                "no GPU adapter found ({why}); for a software Vulkan driver install Mesa's \
                 lavapipe (Debian/Ubuntu: `apt-get install mesa-vulkan-drivers`)"
            ),
            GpuError::RequestDevice(why) => write!(f, "the GPU adapter refused a device: {why}"),
            GpuError::DeviceLost(why) => write!(f, "the GPU device was lost: {why}"),
            GpuError::LimitExceeded {
                limit,
                needed,
                allowed,
                particles,
            } => write!(
                f,
                "a scene of {particles} particles needs {limit} = {needed}, the device allows {allowed}"
            ),
            GpuError::UnsupportedEffect(name) => {
                write!(f, "the GPU backend does not implement the effect {name}")
            }
            GpuError::UnsupportedSolver(name) => {
                write!(f, "the GPU backend does not implement the solver {name}")
            }
            GpuError::Unsupported(what) => {
                write!(f, "the GPU backend does not implement {what}")
            }
            GpuError::Scene(why) => write!(f, "invalid scene: {why}"),
            GpuError::Validation(why) => write!(f, "GPU validation error: {why}"),
        }
    }
}

impl std::error::Error for GpuError {}
