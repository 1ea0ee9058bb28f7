//! The device the GPU backend runs on: a headless one of its own, or one a host (the Bevy
//! plugin, with its `RenderDevice`) already holds.

use crate::error::GpuError;
use std::sync::{Arc, Mutex};

/// A wgpu device and queue, with what is known about the adapter behind them.
#[derive(Clone)]
pub struct GpuContext {
    device: wgpu::Device,
    queue: wgpu::Queue,
    info: wgpu::AdapterInfo,
    /// Set by the device-lost callback or the uncaptured-error handler of a headless device.
    fault: Arc<Mutex<Option<GpuError>>>,
}

impl std::fmt::Debug for GpuContext {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GpuContext")
            .field("adapter", &self.describe())
            .finish()
    }
}

impl GpuContext {
    /// A device of its own, without a window: the highest-performance adapter wgpu finds
    /// (a real GPU, or a software driver such as Mesa's lavapipe), with the adapter's limits.
    /// Blocks until the device is ready.
    pub fn headless() -> Result<Self, GpuError> {
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle());
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            force_fallback_adapter: false,
            compatible_surface: None,
        }))
        .map_err(|e| GpuError::NoAdapter(e.to_string()))?;
        let info = adapter.get_info();
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("sph_gpu"),
            required_features: wgpu::Features::empty(),
            required_limits: adapter.limits(),
            ..Default::default()
        }))
        .map_err(|e| GpuError::RequestDevice(e.to_string()))?;
        let fault: Arc<Mutex<Option<GpuError>>> = Arc::default();
        let lost = fault.clone();
        device.set_device_lost_callback(move |reason, message| {
            if let Ok(mut f) = lost.lock() {
                f.get_or_insert(GpuError::DeviceLost(format!("{reason:?}: {message}")));
            }
        });
        let errors = fault.clone();
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            if let Ok(mut f) = errors.lock() {
                f.get_or_insert(match e {
                    wgpu::Error::OutOfMemory { .. } => GpuError::DeviceLost(e.to_string()),
                    _ => GpuError::Validation(e.to_string()),
                });
            }
        }));
        Ok(Self {
            device,
            queue,
            info,
            fault,
        })
    }

    /// Runs on a device that a host already holds (e.g. Bevy's `RenderDevice` and
    /// `RenderQueue`). The host's device-lost and error handlers are left in place; a lost
    /// device is then noticed when a submission or read-back fails.
    pub fn from_device(device: wgpu::Device, queue: wgpu::Queue, info: wgpu::AdapterInfo) -> Self {
        Self {
            device,
            queue,
            info,
            fault: Arc::default(),
        }
    }

    /// The device.
    pub fn device(&self) -> &wgpu::Device {
        &self.device
    }

    /// The queue.
    pub fn queue(&self) -> &wgpu::Queue {
        &self.queue
    }

    /// What the adapter says about itself.
    pub fn adapter_info(&self) -> &wgpu::AdapterInfo {
        &self.info
    }

    /// The device's limits.
    pub fn limits(&self) -> wgpu::Limits {
        self.device.limits()
    }

    /// True if the adapter is a software rasteriser on the CPU (lavapipe, SwiftShader, WARP):
    /// its timings are not GPU timings.
    pub fn is_software(&self) -> bool {
        self.info.device_type == wgpu::DeviceType::Cpu
    }

    /// "name (driver driver_info, backend)", for reports.
    pub fn describe(&self) -> String {
        let i = &self.info;
        format!(
            "{} ({} {}, {:?}, {:?})",
            i.name, i.driver, i.driver_info, i.backend, i.device_type
        )
    }

    /// The first fault the device reported (lost, out of memory, validation), if any.
    pub fn fault(&self) -> Option<GpuError> {
        self.fault.lock().ok().and_then(|f| f.clone())
    }

    /// Fails with the device's fault, if it reported one.
    pub(crate) fn check(&self) -> Result<(), GpuError> {
        match self.fault() {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }
}
