//! Adapter and device selection, with errors instead of panics when there is no GPU.

use std::sync::{Arc, Mutex};

use crate::error::{Result, ViewerError};

/// An open device. `errors` collects wgpu validation errors (instead of wgpu's default
/// panicking handler) so the renderer can report them as [`ViewerError::Gpu`].
pub struct Gpu {
    pub instance: wgpu::Instance,
    pub adapter: wgpu::Adapter,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    errors: Arc<Mutex<Vec<String>>>,
}

/// The instance the viewer uses: Vulkan/Metal/DX12 unless `WGPU_BACKEND` says otherwise.
pub fn make_instance() -> wgpu::Instance {
    quiet_device_select();
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
    if std::env::var_os("WGPU_BACKEND").is_none() {
        desc.backends = wgpu::Backends::PRIMARY;
    }
    wgpu::Instance::new(desc)
}

/// Mesa's Vulkan device-select layer (an implicit layer, on by default) asks the Wayland
/// compositor which GPU drives the display, and libwayland prints `error: XDG_RUNTIME_DIR is
/// invalid or not set in the environment.` on every instance of a machine without a session
/// (CI, ssh), which a user reads as a failure. Without `XDG_RUNTIME_DIR` there is no
/// compositor to ask, so the layer has nothing to add (wgpu orders the adapters by the power
/// preference itself): switch it off with its own `NODEVICE_SELECT=1`, unless the user set
/// that variable. Done once, before the first instance.
fn quiet_device_select() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let has_runtime_dir =
            std::env::var_os("XDG_RUNTIME_DIR").is_some_and(|d| std::path::Path::new(&d).is_dir());
        if cfg!(target_os = "linux")
            && !has_runtime_dir
            && std::env::var_os("NODEVICE_SELECT").is_none()
        {
            std::env::set_var("NODEVICE_SELECT", "1");
        }
    });
}

impl Gpu {
    /// A device for offscreen rendering.
    pub fn headless() -> Result<Gpu> {
        Gpu::with_instance(make_instance(), None)
    }

    /// A device on `instance`, able to present to `surface` when given. Tries a hardware
    /// adapter first, then a software fallback (lavapipe, WARP).
    pub fn with_instance(
        instance: wgpu::Instance,
        surface: Option<&wgpu::Surface<'_>>,
    ) -> Result<Gpu> {
        let mut last_err = String::from("no adapters");
        let mut found = None;
        for force_fallback_adapter in [false, true] {
            let opts = wgpu::RequestAdapterOptions {
                power_preference: wgpu::PowerPreference::HighPerformance,
                force_fallback_adapter,
                compatible_surface: surface,
                apply_limit_buckets: false,
            };
            match pollster::block_on(instance.request_adapter(&opts)) {
                Ok(a) => {
                    found = Some(a);
                    break;
                }
                Err(e) => last_err = e.to_string(),
            }
        }
        let adapter = found.ok_or(ViewerError::NoAdapter(last_err))?;
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("furbake-viewer"),
            required_features: wgpu::Features::empty(),
            // The merged vertex buffer of a large bake is over the default 256 MiB, and a large
            // skinned bake's skin weights (32 bytes a vertex) over the default 128 MiB storage
            // binding: ask for the adapter's own limits.
            required_limits: wgpu::Limits {
                max_buffer_size: adapter.limits().max_buffer_size,
                max_storage_buffer_binding_size: adapter.limits().max_storage_buffer_binding_size,
                ..wgpu::Limits::downlevel_defaults().using_resolution(adapter.limits())
            },
            ..Default::default()
        }))
        .map_err(|e| ViewerError::Device(e.to_string()))?;
        let errors = Arc::new(Mutex::new(Vec::new()));
        let sink = errors.clone();
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            if let Ok(mut v) = sink.lock() {
                v.push(e.to_string());
            }
        }));
        Ok(Gpu {
            instance,
            adapter,
            device,
            queue,
            errors,
        })
    }

    /// Returns the first validation error raised since the last call, as an error.
    pub fn check_errors(&self) -> Result<()> {
        let mut v = self
            .errors
            .lock()
            .map_err(|_| ViewerError::Gpu("error sink poisoned".into()))?;
        if v.is_empty() {
            return Ok(());
        }
        let msg = v.join("; ");
        v.clear();
        Err(ViewerError::Gpu(msg))
    }

    /// A one-line description of the adapter, for logs and benchmark reports.
    pub fn describe(&self) -> String {
        let i = self.adapter.get_info();
        format!("{} ({:?}, {:?})", i.name, i.backend, i.device_type)
    }

    /// Whether `format` supports `samples`-x multisampling as a render target here.
    pub fn supports_samples(&self, format: wgpu::TextureFormat, samples: u32) -> bool {
        samples == 1
            || self
                .adapter
                .get_texture_format_features(format)
                .flags
                .sample_count_supported(samples)
    }
}
