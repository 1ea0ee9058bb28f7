//! The runner's two executors behind the switch `--backend cpu|gpu|auto`: the CPU world or
//! the GPU world, with the calls the runs need and the backend's name and adapter for their
//! JSON lines.

use sph::glam::Vec3;
use sph::settings::Backend;
use sph::stats::{FrameStats, StepStats};
use sph::world::FluidWorld;
use sph_gpu::{BackendChoice, GpuWorld, select_backend};

/// A world on the backend the switch chose.
pub enum Executor {
    /// The CPU world (the reference).
    Cpu(Box<FluidWorld>),
    /// The GPU world, with the CPU world it was uploaded from (its boundaries and settings).
    Gpu {
        /// The device's world.
        gpu: Box<GpuWorld>,
        /// The world it was built from, as it was at the upload.
        cpu: Box<FluidWorld>,
    },
}

/// Reads `--backend` (`cpu`, `gpu` or `auto`; absent: `auto`).
pub fn parse_backend(value: Option<&str>) -> Result<Backend, String> {
    match value {
        None => Ok(Backend::Auto),
        Some(v) => v
            .parse::<Backend>()
            .map_err(|_| format!("--backend: `{v}` is not a backend (cpu, gpu or auto)")),
    }
}

impl Executor {
    /// Puts `world` on the backend that `requested` selects ([`select_backend`]); `gpu`
    /// that cannot run fails with the reason (no adapter, an effect not implemented there, a
    /// device limit), `auto` then takes the CPU and says why in the choice.
    pub fn new(requested: Backend, world: FluidWorld) -> Result<(Self, BackendChoice), String> {
        let (choice, ctx) =
            select_backend(requested, &world).map_err(|e| format!("--backend {requested}: {e}"))?;
        match ctx {
            Some(ctx) if choice.is_gpu() => {
                let gpu = GpuWorld::from_world(&ctx, &world)
                    .map_err(|e| format!("--backend {requested}: {e}"))?;
                Ok((
                    Executor::Gpu {
                        gpu: Box::new(gpu),
                        cpu: Box::new(world),
                    },
                    choice,
                ))
            }
            _ => Ok((Executor::Cpu(Box::new(world)), choice)),
        }
    }

    /// One step of `dt` seconds.
    pub fn step(&mut self, dt: f32) -> Result<StepStats, String> {
        match self {
            Executor::Cpu(w) => Ok(w.step(dt)),
            Executor::Gpu { gpu, .. } => gpu.step(dt).map_err(|e| e.to_string()),
        }
    }

    /// Advances by a frame of `frame_time` seconds in CFL substeps.
    pub fn advance(&mut self, frame_time: f32) -> Result<FrameStats, String> {
        match self {
            Executor::Cpu(w) => Ok(w.advance(frame_time)),
            Executor::Gpu { gpu, .. } => gpu.advance(frame_time).map_err(|e| e.to_string()),
        }
    }

    /// Positions (read back from the device on the GPU).
    pub fn positions(&self) -> Result<Vec<Vec3>, String> {
        match self {
            Executor::Cpu(w) => Ok(w.positions().to_vec()),
            Executor::Gpu { gpu, .. } => gpu.positions().map_err(|e| e.to_string()),
        }
    }

    /// Velocities (read back from the device on the GPU).
    pub fn velocities(&self) -> Result<Vec<Vec3>, String> {
        match self {
            Executor::Cpu(w) => Ok(w.velocities().to_vec()),
            Executor::Gpu { gpu, .. } => gpu.velocities().map_err(|e| e.to_string()),
        }
    }

    /// Fluid particles now.
    pub fn len(&self) -> usize {
        match self {
            Executor::Cpu(w) => w.len(),
            Executor::Gpu { gpu, .. } => gpu.len(),
        }
    }

    /// True if there is no fluid.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        match self {
            Executor::Cpu(w) => w.time(),
            Executor::Gpu { gpu, .. } => gpu.time(),
        }
    }

    /// Steps taken.
    pub fn step_count(&self) -> u64 {
        match self {
            Executor::Cpu(w) => w.step_count(),
            Executor::Gpu { gpu, .. } => gpu.step_count(),
        }
    }

    /// Statistics of the last step.
    pub fn last_stats(&self) -> StepStats {
        match self {
            Executor::Cpu(w) => *w.last_stats(),
            Executor::Gpu { gpu, .. } => *gpu.last_stats(),
        }
    }

    /// The CPU world: the one that runs, or the one the GPU world was uploaded from (its
    /// settings, boundaries and effects; its particles are those of the upload).
    pub fn world(&self) -> &FluidWorld {
        match self {
            Executor::Cpu(w) => w,
            Executor::Gpu { cpu, .. } => cpu,
        }
    }
}
