//! Render targets: the depth buffer and, for alpha to coverage, the multisampled colour
//! target that resolves into the final single-sample view.

use crate::gpu::Gpu;

pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// Views a frame renders into.
pub struct FrameTargets<'a> {
    /// The (possibly multisampled) colour target.
    pub color: &'a wgpu::TextureView,
    /// The single-sample view MSAA resolves into, when multisampled.
    pub resolve: Option<&'a wgpu::TextureView>,
    pub depth: &'a wgpu::TextureView,
}

/// Depth (and MSAA colour) textures sized to a frame.
pub struct AuxTargets {
    pub width: u32,
    pub height: u32,
    pub depth: wgpu::TextureView,
    pub msaa: Option<wgpu::TextureView>,
}

impl AuxTargets {
    pub fn new(
        gpu: &Gpu,
        width: u32,
        height: u32,
        format: wgpu::TextureFormat,
        samples: u32,
    ) -> AuxTargets {
        let size = wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        };
        let tex = |label, format, samples| {
            gpu.device
                .create_texture(&wgpu::TextureDescriptor {
                    label: Some(label),
                    size,
                    mip_level_count: 1,
                    sample_count: samples,
                    dimension: wgpu::TextureDimension::D2,
                    format,
                    usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
                    view_formats: &[],
                })
                .create_view(&Default::default())
        };
        AuxTargets {
            width,
            height,
            depth: tex("depth", DEPTH_FORMAT, samples),
            msaa: (samples > 1).then(|| tex("msaa colour", format, samples)),
        }
    }

    /// The targets for a final single-sample view `out`.
    pub fn targets<'a>(&'a self, out: &'a wgpu::TextureView) -> FrameTargets<'a> {
        match &self.msaa {
            Some(m) => FrameTargets {
                color: m,
                resolve: Some(out),
                depth: &self.depth,
            },
            None => FrameTargets {
                color: out,
                resolve: None,
                depth: &self.depth,
            },
        }
    }
}
