//! Adapter and device setup (lavapipe-friendly: Vulkan first, no surface needed).

use crate::error::{Error, Result};

/// Device, queue and what the adapter offers.
pub struct Gpu {
    /// The instance (kept for surface creation).
    pub instance: wgpu::Instance,
    /// The adapter.
    pub adapter: wgpu::Adapter,
    /// The device.
    pub device: wgpu::Device,
    /// The queue.
    pub queue: wgpu::Queue,
    /// TIMESTAMP_QUERY is enabled.
    pub timestamps: bool,
}

/// An instance for `WGPU_BACKEND` if set, else Vulkan (lavapipe on CPU-only machines).
pub fn instance() -> wgpu::Instance {
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
    if std::env::var_os("WGPU_BACKEND").is_none() {
        desc.backends = wgpu::Backends::VULKAN;
    }
    wgpu::Instance::new(desc)
}

impl Gpu {
    /// A headless device.
    pub fn headless() -> Result<Gpu> {
        Self::new(instance(), None)
    }

    /// A device on `instance`, able to present to `surface` if given.
    pub fn new(instance: wgpu::Instance, surface: Option<&wgpu::Surface<'_>>) -> Result<Gpu> {
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            compatible_surface: surface,
            ..Default::default()
        }))
        .map_err(|e| {
            Error::msg(format!(
                "no GPU adapter ({e}); on a machine without a GPU install mesa-vulkan-drivers (lavapipe)"
            ))
        })?;
        let timestamps = adapter.features().contains(wgpu::Features::TIMESTAMP_QUERY);
        let mut required_features = wgpu::Features::empty();
        if timestamps {
            required_features |= wgpu::Features::TIMESTAMP_QUERY;
        }
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("celhull-player"),
            required_features,
            required_limits: wgpu::Limits::default().using_resolution(adapter.limits()),
            ..Default::default()
        }))
        .map_err(|e| Error::msg(format!("cannot open the GPU device: {e}")))?;
        Ok(Gpu {
            instance,
            adapter,
            device,
            queue,
            timestamps,
        })
    }

    /// Adapter name and backend, for reports.
    pub fn describe(&self) -> String {
        let i = self.adapter.get_info();
        format!("{} ({:?}, {:?})", i.name, i.backend, i.device_type)
    }
}
