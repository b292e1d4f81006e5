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
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
    if std::env::var_os("WGPU_BACKEND").is_none() {
        desc.backends = wgpu::Backends::PRIMARY;
    }
    wgpu::Instance::new(desc)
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
            required_limits: wgpu::Limits::downlevel_defaults().using_resolution(adapter.limits()),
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

/// For test suites: a headless device, or `None` (with a printed reason) when there is no
/// adapter. With `FURBAKE_REQUIRE_GPU=1` (CI) a missing adapter panics instead, so a suite
/// cannot skip its GPU tests silently.
pub fn headless_or_skip(test: &str) -> Option<Gpu> {
    match Gpu::headless() {
        Ok(g) => Some(g),
        Err(e) => {
            if std::env::var("FURBAKE_REQUIRE_GPU").as_deref() == Ok("1") {
                panic!("{test}: FURBAKE_REQUIRE_GPU=1 but {e}");
            }
            eprintln!("SKIPPED {test}: {e} (set FURBAKE_REQUIRE_GPU=1 to make this a failure)");
            None
        }
    }
}
