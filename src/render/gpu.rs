//! The wgpu device, and the one place render tests decide to run or skip.

/// A device and its queue.
pub struct Gpu {
    /// The device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// What the adapter says it is.
    pub info: wgpu::AdapterInfo,
}

/// What the renderer asks of an adapter's device: no features; the default limits, but as
/// large textures and buffers as the adapter allows (a scattered million-block grid needs a
/// bone buffer over the default 128 MiB binding). The sandbox window asks eframe for the same
/// device, so that the viewport can be drawn on it.
pub fn device_descriptor(adapter: &wgpu::Adapter) -> wgpu::DeviceDescriptor<'static> {
    let limits = adapter.limits();
    wgpu::DeviceDescriptor {
        label: Some("dentlab"),
        required_features: wgpu::Features::empty(),
        required_limits: wgpu::Limits {
            max_storage_buffer_binding_size: limits.max_storage_buffer_binding_size,
            max_buffer_size: limits.max_buffer_size,
            ..wgpu::Limits::default().using_resolution(limits)
        },
        ..Default::default()
    }
}

/// Why no device could be made.
#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    /// No adapter (no GPU, and no software Vulkan/GL such as Mesa's lavapipe).
    #[error("no wgpu adapter: {0}")]
    NoAdapter(String),
    /// The adapter refused a device.
    #[error("wgpu device: {0}")]
    Device(String),
}

impl Gpu {
    /// A device on the first adapter wgpu finds (Vulkan or GL; `WGPU_BACKEND` may choose).
    pub fn new() -> Result<Self, GpuError> {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
        desc.backends = wgpu::Backends::VULKAN | wgpu::Backends::GL;
        let instance = wgpu::Instance::new(desc.with_env());
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            force_fallback_adapter: false,
            compatible_surface: None,
            ..Default::default()
        }))
        .map_err(|e| GpuError::NoAdapter(e.to_string()))?;
        let info = adapter.get_info();
        let (device, queue) =
            pollster::block_on(adapter.request_device(&device_descriptor(&adapter)))
                .map_err(|e| GpuError::Device(e.to_string()))?;
        Ok(Self { device, queue, info })
    }

    /// A `Gpu` over a device someone else made (the sandbox window's, shared with egui):
    /// the same device and queue, not a copy. Fails where the device lacks what the renderer
    /// needs ([`Self::suits`]).
    pub fn shared(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        info: wgpu::AdapterInfo,
    ) -> Result<Self, GpuError> {
        Self::suits(device)?;
        Ok(Self { device: device.clone(), queue: queue.clone(), info })
    }

    /// Whether `device` can run the renderer: bones are read from two storage buffers in the
    /// vertex stage, which WebGL2-level devices (a GL adapter's usual limits) cannot do.
    pub fn suits(device: &wgpu::Device) -> Result<(), GpuError> {
        let l = device.limits();
        if l.max_storage_buffers_per_shader_stage < 2 || l.max_storage_buffer_binding_size == 0 {
            return Err(GpuError::Device(format!(
                "the device allows {} storage buffers a shader stage; the renderer needs 2",
                l.max_storage_buffers_per_shader_stage
            )));
        }
        Ok(())
    }

    /// Blocks until the queue has done its work.
    pub fn wait(&self) {
        let _ = self.device.poll(wgpu::PollType::Wait { submission_index: None, timeout: None });
    }
}

/// For render tests: a device, or `None` after printing a loud `SKIPPED: no wgpu adapter` to
/// stderr. With `DENTLAB_REQUIRE_ADAPTER=1` (CI) a missing adapter panics instead.
pub fn gpu_or_skip(test: &str) -> Option<Gpu> {
    match Gpu::new() {
        Ok(g) => Some(g),
        Err(e) => {
            if std::env::var("DENTLAB_REQUIRE_ADAPTER").is_ok_and(|v| v == "1") {
                panic!("{test}: DENTLAB_REQUIRE_ADAPTER=1 but {e}");
            }
            // Straight to the stderr handle: libtest captures `eprintln!`, not this.
            use std::io::Write as _;
            let _ =
                writeln!(std::io::stderr(), "\n*** SKIPPED: no wgpu adapter ({test}: {e}) ***\n");
            None
        }
    }
}
