//! A mesh on the GPU: the merged vertex buffer, one index buffer (the skin, then every level
//! of detail's fur indices), the joints, the noise texture and the bind group, and each
//! part's index ranges in that buffer with its material.

use std::ops::Range;

use glam::Vec3;
use wgpu::util::DeviceExt;

use crate::error::{Result, ViewerError};
use crate::gpu::Gpu;
use crate::mesh::{PartKind, ViewMesh};
use crate::render::lod;
use crate::render::material::GpuMaterial;
use crate::render::pipelines::Renderer;
use crate::render::uniforms::JointGpu;
use crate::render::vertex::FurVertex;

/// A mesh on the GPU.
pub struct GpuMesh {
    pub(super) vertex_buf: wgpu::Buffer,
    pub(super) index_buf: wgpu::Buffer,
    pub(super) instance_layers: wgpu::Buffer,
    pub(super) joint_buf: wgpu::Buffer,
    pub(super) joint_count: usize,
    pub(super) skin_range: Range<u32>,
    /// Per level of detail: its index range, shell count and density factor.
    pub(super) lods: Vec<GpuLod>,
    pub(super) shells: u32,
    /// `extras.furbake.reference_shells`, as the shader's `Frame.reference_shells`.
    pub(super) reference_shells: f32,
    /// Bounding sphere of the rest pose (mesh units), for LOD selection.
    pub centre: Vec3,
    pub radius: f32,
    pub(super) bind_group: wgpu::BindGroup,
    /// The shader's `noise_kind` code (furbake_core::wgsl_prelude).
    pub noise_code: u32,
    pub fur_length: f32,
    pub vertex_count: u32,
    /// What to draw, in draw order (the mesh's parts).
    pub(super) parts: Vec<GpuPart>,
    pub(super) materials: Vec<GpuMaterial>,
}

/// One part's draws: its ranges in the index buffer and its material.
#[derive(Debug, Clone, PartialEq)]
pub struct GpuPart {
    pub kind: PartKind,
    /// Index into the mesh's materials.
    pub material: usize,
    /// Skin: one range. Fur: one per level of detail (parallel to [`GpuMesh::lods`]).
    pub ranges: Vec<Range<u32>>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct GpuLod {
    pub level: u32,
    pub shells: u32,
    pub range: Range<u32>,
    pub density_factor: f32,
}

impl GpuMesh {
    pub fn shells(&self) -> u32 {
        self.shells
    }

    pub fn lods(&self) -> &[GpuLod] {
        &self.lods
    }

    pub fn joint_count(&self) -> usize {
        self.joint_count
    }

    /// The skin's index range: every skin part (drawn first, opaque).
    pub fn skin_range(&self) -> Range<u32> {
        self.skin_range.clone()
    }

    /// The parts, in draw order.
    pub fn parts(&self) -> &[GpuPart] {
        &self.parts
    }

    /// The index range part `part` draws at level of detail position `lod` (a skin part's
    /// one range whatever the level).
    pub fn part_range(&self, part: &GpuPart, lod: usize) -> Range<u32> {
        match part.kind {
            PartKind::Skin => part.ranges[0].clone(),
            PartKind::Fur => part.ranges[lod.min(part.ranges.len() - 1)].clone(),
        }
    }

    /// The sphere height (pixels) below which each level is fine ([`lod::thresholds_px`]).
    pub fn lod_thresholds_px(&self) -> Vec<f32> {
        lod::thresholds_px(
            self.lods.iter().map(|l| l.shells),
            self.radius,
            self.fur_length,
        )
    }
}

impl Renderer {
    /// Uploads a mesh (validated first, so bad input is an error, not a GPU panic).
    pub fn upload(&self, gpu: &Gpu, mesh: &ViewMesh) -> Result<GpuMesh> {
        mesh.validate()?;
        let device = &gpu.device;
        let vertex_buf = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("merged shells"),
            contents: bytemuck::cast_slice(&FurVertex::from_mesh(mesh)),
            usage: wgpu::BufferUsages::VERTEX,
        });
        let mut indices = mesh.skin_indices.clone();
        let level0 = &mesh.lods[0];
        let mut lods = Vec::new();
        for l in &mesh.lods {
            let start = indices.len() as u32;
            indices.extend_from_slice(&l.indices);
            lods.push(GpuLod {
                level: l.level,
                shells: l.shells,
                range: start..indices.len() as u32,
                density_factor: l.density_factor(level0),
            });
        }
        // The rest pose until the first set_joints (identity for an unskinned mesh).
        let joints: Vec<JointGpu> = match &mesh.skeleton {
            Some(sk) => sk
                .skin_matrices(None, 0.0)
                .iter()
                .map(|m| JointGpu {
                    skin: m.to_cols_array_2d(),
                    ..JointGpu::IDENTITY
                })
                .collect(),
            None => vec![JointGpu::IDENTITY],
        };
        let joint_buf = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("joints"),
            contents: bytemuck::cast_slice(&joints),
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        });
        let index_buf = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("skin + fur indices"),
            contents: bytemuck::cast_slice(&indices),
            usage: wgpu::BufferUsages::INDEX,
        });
        let skin_len = mesh.skin_indices.len() as u32;
        // The parts' ranges, made absolute in the one index buffer.
        let parts = mesh
            .parts
            .iter()
            .map(|p| GpuPart {
                kind: p.kind,
                material: p.material,
                ranges: p
                    .ranges
                    .iter()
                    .enumerate()
                    .map(|(k, r)| {
                        let start = match p.kind {
                            PartKind::Skin => 0,
                            PartKind::Fur => lods[k].range.start,
                        };
                        start + r.start as u32..start + r.end as u32
                    })
                    .collect(),
            })
            .collect();
        let materials = mesh
            .materials
            .iter()
            .map(|look| self.upload_material(gpu, look, !mesh.fur_colour_override))
            .collect::<Result<Vec<_>>>()?;
        let shells = mesh.extras.shells.max(1);
        let layers: Vec<f32> = (1..=shells).map(|k| k as f32 / shells as f32).collect();
        let instance_layers = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("instance layers"),
            contents: bytemuck::cast_slice(&layers),
            usage: wgpu::BufferUsages::VERTEX,
        });
        let size = mesh.noise.size;
        let max = device.limits().max_texture_dimension_2d;
        if size > max {
            return Err(ViewerError::BadMesh(format!(
                "noise texture {size} px exceeds this GPU's {max} px"
            )));
        }
        let extent = wgpu::Extent3d {
            width: size,
            height: size,
            depth_or_array_layers: 1,
        };
        let noise = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("noise"),
            size: extent,
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            // Linear: the noise channels are data (heights, distances), not colours.
            format: wgpu::TextureFormat::Rgba8Unorm,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        gpu.queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture: &noise,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            &mesh.noise.rgba,
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(4 * size),
                rows_per_image: Some(size),
            },
            extent,
        );
        let noise_view = noise.create_view(&Default::default());
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("fur bind group"),
            layout: &self.bind_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: self.frame_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: self.params_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: wgpu::BindingResource::TextureView(&noise_view),
                },
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: wgpu::BindingResource::Sampler(&self.sampler),
                },
                wgpu::BindGroupEntry {
                    binding: 4,
                    resource: joint_buf.as_entire_binding(),
                },
            ],
        });
        gpu.check_errors()?;
        let (lo, hi) = mesh.bounds();
        Ok(GpuMesh {
            vertex_buf,
            index_buf,
            instance_layers,
            joint_count: joints.len(),
            joint_buf,
            skin_range: 0..skin_len,
            lods,
            shells,
            reference_shells: mesh.extras.reference_shells.max(1) as f32,
            centre: (lo + hi) * 0.5,
            radius: (hi - lo).length() * 0.5,
            bind_group,
            noise_code: furbake_core::wgsl_prelude::noise_kind_code(mesh.noise_kind()),
            fur_length: mesh.extras.length,
            vertex_count: mesh.positions.len() as u32,
            parts,
            materials,
        })
    }
}
