//! Offscreen rendering: screenshots, turntables, the tests and the benchmark.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use crate::error::{Result, ViewerError};
use crate::gpu::Gpu;
use crate::mesh::ViewMesh;
use crate::motion::MotionState;
use crate::render::{
    AuxTargets, BlendMode, FrameMotion, FrameStats, FurDraw, GpuMesh, JointGpu, Renderer,
    ViewSettings,
};
use crate::skeleton::JointPose;

/// sRGB so the hardware applies the transfer curve the PNG expects.
pub const OFFSCREEN_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;

/// A mesh, its pipelines and an offscreen target.
pub struct Offscreen {
    pub gpu: Gpu,
    pub renderer: Renderer,
    pub mesh: GpuMesh,
    color: wgpu::Texture,
    color_view: wgpu::TextureView,
    aux: AuxTargets,
    readback: wgpu::Buffer,
    padded_row: u32,
}

impl Offscreen {
    pub fn new(
        gpu: Gpu,
        mesh: &ViewMesh,
        width: u32,
        height: u32,
        blend: BlendMode,
    ) -> Result<Offscreen> {
        Offscreen::with_upload(gpu, width, height, blend, |r, gpu| r.upload(gpu, mesh))
    }

    /// [`Offscreen::new`] for a mesh the caller is done with ([`Renderer::upload_owned`]:
    /// its arrays are freed as they reach the GPU).
    pub fn with_owned_mesh(
        gpu: Gpu,
        mesh: ViewMesh,
        width: u32,
        height: u32,
        blend: BlendMode,
    ) -> Result<Offscreen> {
        Offscreen::with_upload(gpu, width, height, blend, |r, gpu| {
            r.upload_owned(gpu, mesh)
        })
    }

    fn with_upload(
        gpu: Gpu,
        width: u32,
        height: u32,
        blend: BlendMode,
        upload: impl FnOnce(&Renderer, &Gpu) -> Result<GpuMesh>,
    ) -> Result<Offscreen> {
        let max = gpu.device.limits().max_texture_dimension_2d;
        if width == 0 || height == 0 || width > max || height > max {
            return Err(ViewerError::BadValue {
                name: "size".into(),
                message: format!(
                    "{width}x{height} is outside 1..={max} on {}",
                    gpu.describe()
                ),
            });
        }
        let renderer = Renderer::new(&gpu, OFFSCREEN_FORMAT, blend)?;
        let mesh = upload(&renderer, &gpu)?;
        let color = gpu.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("offscreen colour"),
            size: wgpu::Extent3d {
                width,
                height,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: OFFSCREEN_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let color_view = color.create_view(&Default::default());
        let aux = AuxTargets::new(&gpu, width, height, OFFSCREEN_FORMAT, blend.sample_count());
        let padded_row = (width * 4).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT)
            * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let readback = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size: padded_row as u64 * height as u64,
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        gpu.check_errors()?;
        Ok(Offscreen {
            gpu,
            renderer,
            mesh,
            color,
            color_view,
            aux,
            readback,
            padded_row,
        })
    }

    pub fn size(&self) -> (u32, u32) {
        (self.aux.width, self.aux.height)
    }

    /// Sets the pose the next renders use (one [`JointPose`] per skin joint).
    pub fn set_joints(&mut self, joints: &[JointPose]) -> Result<()> {
        let gpu: Vec<JointGpu> = joints.iter().map(JointGpu::from).collect();
        self.renderer.write_joints(&self.gpu, &self.mesh, &gpu)
    }

    fn submit(
        &mut self,
        s: &ViewSettings,
        motion: &FrameMotion,
        draw: FurDraw,
        copy: bool,
    ) -> FrameStats {
        let (w, h) = self.size();
        let lod = self.renderer.choose_lod(&self.mesh, s, motion, h, None);
        let frame = self
            .renderer
            .frame_uniform(&self.mesh, s, motion, w as f32 / h as f32);
        self.renderer
            .write_uniforms(&self.gpu, &self.mesh, &frame, &s.params, lod);
        let mut enc = self.gpu.device.create_command_encoder(&Default::default());
        let stats = self.renderer.encode(
            &mut enc,
            &self.mesh,
            &self.aux.targets(&self.color_view),
            s.clear_colour,
            draw,
            lod,
        );
        if copy {
            enc.copy_texture_to_buffer(
                self.color.as_image_copy(),
                wgpu::TexelCopyBufferInfo {
                    buffer: &self.readback,
                    layout: wgpu::TexelCopyBufferLayout {
                        offset: 0,
                        bytes_per_row: Some(self.padded_row),
                        rows_per_image: Some(h),
                    },
                },
                wgpu::Extent3d {
                    width: w,
                    height: h,
                    depth_or_array_layers: 1,
                },
            );
        }
        self.gpu.queue.submit([enc.finish()]);
        stats
    }

    fn wait(&self) -> Result<()> {
        self.gpu
            .device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| ViewerError::Gpu(e.to_string()))?;
        self.gpu.check_errors()
    }

    /// Renders one frame and reads it back.
    pub fn render(
        &mut self,
        s: &ViewSettings,
        motion: &FrameMotion,
        draw: FurDraw,
    ) -> Result<(image::RgbaImage, FrameStats)> {
        let stats = self.submit(s, motion, draw, true);
        let (w, h) = self.size();
        let slice = self.readback.slice(..);
        slice.map_async(wgpu::MapMode::Read, |_| {});
        self.wait()?;
        let data = slice
            .get_mapped_range()
            .map_err(|e| ViewerError::Gpu(e.to_string()))?;
        let mut pixels = Vec::with_capacity((w * h * 4) as usize);
        for row in data.chunks(self.padded_row as usize).take(h as usize) {
            pixels.extend_from_slice(&row[..(w * 4) as usize]);
        }
        drop(data);
        self.readback.unmap();
        let img = image::RgbaImage::from_raw(w, h, pixels)
            .ok_or_else(|| ViewerError::Gpu("readback size".into()))?;
        Ok((img, stats))
    }

    /// Renders `frames` frames without readback and returns the mean GPU-inclusive frame time
    /// (each frame waited for, so the figure is the frame's full cost on this device).
    pub fn time_frames(
        &mut self,
        s: &ViewSettings,
        motion: &FrameMotion,
        draw: FurDraw,
        frames: u32,
    ) -> Result<Duration> {
        self.submit(s, motion, draw, false);
        self.wait()?; // warm-up: pipeline compilation, first-use allocations.
        let start = Instant::now();
        for _ in 0..frames {
            self.submit(s, motion, draw, false);
            self.wait()?;
        }
        Ok(start.elapsed() / frames.max(1))
    }
}

/// Motion inputs at the state's current time.
pub fn frame_motion(m: &MotionState) -> FrameMotion {
    FrameMotion {
        time: m.time,
        object_position: m.position(),
        fur_velocity: m.fur_velocity(),
    }
}

pub fn save_png(img: &image::RgbaImage, path: &Path) -> Result<()> {
    img.save_with_format(path, image::ImageFormat::Png)
        .map_err(|e| ViewerError::Write {
            path: path.to_path_buf(),
            message: e.to_string(),
        })
}

/// `out.png` -> `out_007.png`.
pub fn numbered_path(path: &Path, i: u32, count: u32) -> PathBuf {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "frame".into());
    let ext = path
        .extension()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "png".into());
    let width = count.saturating_sub(1).max(1).to_string().len().max(3);
    path.with_file_name(format!("{stem}_{i:0width$}.{ext}"))
}
