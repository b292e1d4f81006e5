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
use crate::render::uniforms::{InstanceGpu, JointGpu};
use crate::render::vertex::{FurVertex, SkinWeights};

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
    /// Bounding sphere of the rest pose (world, every instance), for LOD selection.
    pub centre: Vec3,
    pub radius: f32,
    pub(super) bind_group: wgpu::BindGroup,
    /// The shader's `noise_kind` code (furbake_technique::constants).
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
    /// Its placements, as the draw's instance range: those that keep the handedness, then
    /// (from `mirrored_from`) those that mirror it.
    pub instances: Range<u32>,
    pub mirrored_from: u32,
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
        self.upload_from(gpu, Source::Borrowed(mesh), UPLOAD_CHUNK_BYTES)
    }

    /// [`Renderer::upload`] of a mesh the caller is done with: its vertex arrays and index
    /// lists are freed chunk by chunk as they reach the GPU, so a large file is not held twice
    /// (on a software GPU, whose buffers are host memory, that halves the peak).
    pub fn upload_owned(&self, gpu: &Gpu, mesh: ViewMesh) -> Result<GpuMesh> {
        self.upload_from(gpu, Source::Owned(Box::new(mesh)), UPLOAD_CHUNK_BYTES)
    }

    /// The upload, writing at most `chunk_bytes` at a time.
    fn upload_from(&self, gpu: &Gpu, mut source: Source, chunk_bytes: usize) -> Result<GpuMesh> {
        source.mesh().validate()?;
        let device = &gpu.device;
        let (n, (lo, hi)) = (source.mesh().positions.len(), source.mesh().bounds());
        let vertex_buf = new_buffer(
            gpu,
            "merged shells",
            n,
            std::mem::size_of::<FurVertex>(),
            wgpu::BufferUsages::VERTEX,
        )?;
        // One index buffer: the skin, then every level of detail, each written from its own
        // list (no concatenated copy).
        let m = source.mesh();
        let lengths: Vec<usize> = std::iter::once(m.skin_indices.len())
            .chain(m.lods.iter().map(|l| l.indices.len()))
            .collect();
        let index_buf = new_buffer(
            gpu,
            "skin + fur indices",
            lengths.iter().sum(),
            4,
            wgpu::BufferUsages::INDEX,
        )?;
        let mut lods = Vec::new();
        let mut at = lengths[0];
        for l in &m.lods {
            let start = at as u32;
            at += l.indices.len();
            lods.push(GpuLod {
                level: l.level,
                shells: l.shells,
                range: start..at as u32,
                density_factor: l.density_factor(&m.lods[0]),
            });
        }
        let skinned = m.joints.is_some() && m.weights.is_some();
        let skin_weights_buf = new_buffer(
            gpu,
            "skin weights",
            if skinned { n } else { 1 },
            std::mem::size_of::<SkinWeights>(),
            wgpu::BufferUsages::STORAGE,
        )?;
        let max_binding = device.limits().max_storage_buffer_binding_size;
        if skin_weights_buf.size() > max_binding {
            return Err(ViewerError::BadMesh(format!(
                "the skin weights are {} MiB, over this GPU's limit of {} MiB for one storage \
                 binding",
                skin_weights_buf.size() >> 20,
                max_binding >> 20
            )));
        }
        if !skinned {
            gpu.queue.write_buffer(
                &skin_weights_buf,
                0,
                bytemuck::bytes_of(&SkinWeights::UNSKINNED),
            );
        }
        // Indices first, then vertices: an owned mesh's index lists are gone before the vertex
        // buffer fills, so the two copies of the big arrays never coexist.
        match &mut source {
            Source::Borrowed(m) => {
                let mut at = 0;
                for (k, len) in lengths.iter().enumerate() {
                    let list = match k {
                        0 => &m.skin_indices,
                        _ => &m.lods[k - 1].indices,
                    };
                    write_chunked(gpu, &index_buf, at, *len, chunk_bytes, |r| &list[r])?;
                    at += len;
                }
                if skinned {
                    write_chunked(gpu, &skin_weights_buf, 0, n, chunk_bytes, |r| {
                        SkinWeights::from_mesh_range(m, r).unwrap_or_default()
                    })?;
                }
                write_chunked(gpu, &vertex_buf, 0, n, chunk_bytes, |r| {
                    FurVertex::from_mesh_range(m, r)
                })?;
            }
            Source::Owned(m) => {
                let mut at = 0;
                for (k, len) in lengths.iter().enumerate() {
                    let list = match k {
                        0 => &mut m.skin_indices,
                        _ => &mut m.lods[k - 1].indices,
                    };
                    write_chunked(gpu, &index_buf, at, *len, chunk_bytes, |r| {
                        let chunk = list[r.clone()].to_vec();
                        list.truncate(r.start);
                        list.shrink_to_fit();
                        chunk
                    })?;
                    at += len;
                }
                if skinned {
                    write_chunked(gpu, &skin_weights_buf, 0, n, chunk_bytes, |r| {
                        let chunk = SkinWeights::from_mesh_range(m, r.clone()).unwrap_or_default();
                        m.truncate_skinning(r.start);
                        chunk
                    })?;
                }
                write_chunked(gpu, &vertex_buf, 0, n, chunk_bytes, |r| {
                    let chunk = FurVertex::from_mesh_range(m, r.clone());
                    m.truncate_vertices(r.start);
                    chunk
                })?;
            }
        }
        let mesh = source.mesh();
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
        let skin_len = lengths[0] as u32;
        let instances: Vec<InstanceGpu> = mesh
            .instances
            .iter()
            .map(|&m| InstanceGpu::new(m))
            .collect();
        let instance_buf = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("instances"),
            contents: bytemuck::cast_slice(&instances),
            usage: wgpu::BufferUsages::STORAGE,
        });
        // The parts' ranges, made absolute in the one index buffer.
        let parts = mesh
            .parts
            .iter()
            .map(|p| GpuPart {
                kind: p.kind,
                material: p.material,
                instances: p.instances.clone(),
                // The reader lists a part's mirroring placements last.
                mirrored_from: p
                    .instances
                    .clone()
                    .find(|&i| mesh.instances[i as usize].determinant() < 0.0)
                    .unwrap_or(p.instances.end),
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
                wgpu::BindGroupEntry {
                    binding: 5,
                    resource: skin_weights_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 6,
                    resource: instance_buf.as_entire_binding(),
                },
            ],
        });
        gpu.check_errors()?;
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
            noise_code: furbake_technique::constants::noise_kind_code(mesh.noise_kind()),
            fur_length: mesh.extras.length,
            vertex_count: n as u32,
            parts,
            materials,
        })
    }
}

/// The mesh [`Renderer::upload_from`] reads: borrowed (the caller keeps it), or owned (its
/// arrays are freed as they are uploaded).
enum Source<'a> {
    Borrowed(&'a ViewMesh),
    Owned(Box<ViewMesh>),
}

impl Source<'_> {
    fn mesh(&self) -> &ViewMesh {
        match self {
            Source::Borrowed(m) => m,
            Source::Owned(m) => m,
        }
    }
}

/// The most bytes one upload write stages: the vertex and index buffers are written a chunk at
/// a time, so the upload holds one chunk besides the buffer, not a second copy of it.
const UPLOAD_CHUNK_BYTES: usize = 16 << 20;

/// A `COPY_DST` buffer of `count` items of `item_bytes`, or an error naming the device's
/// limit when it does not fit one buffer (rather than an invalid buffer and a panic).
fn new_buffer(
    gpu: &Gpu,
    label: &str,
    count: usize,
    item_bytes: usize,
    usage: wgpu::BufferUsages,
) -> Result<wgpu::Buffer> {
    let size = count as u64 * item_bytes as u64;
    let max = gpu.device.limits().max_buffer_size;
    if size > max {
        return Err(ViewerError::BadMesh(format!(
            "the {label} buffer is {} MiB, over this GPU's limit of {} MiB for one buffer",
            size >> 20,
            max >> 20
        )));
    }
    Ok(gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size,
        usage: usage | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    }))
}

/// Writes items `0..len` into `buffer` from item `at`, `chunk_bytes` at a time, last
/// chunk first; each chunk (made by `chunk`) is submitted and waited for, which frees its
/// staging memory.
fn write_chunked<T: bytemuck::Pod, C: AsRef<[T]>>(
    gpu: &Gpu,
    buffer: &wgpu::Buffer,
    at: usize,
    len: usize,
    chunk_bytes: usize,
    mut chunk: impl FnMut(Range<usize>) -> C,
) -> Result<()> {
    let item = std::mem::size_of::<T>();
    let per_chunk = (chunk_bytes / item).max(1);
    // From the last chunk to the first, so an owned source can free its tail as it goes.
    let mut end = len;
    while end > 0 {
        let start = end.saturating_sub(per_chunk);
        let data = chunk(start..end);
        gpu.queue.write_buffer(
            buffer,
            ((at + start) * item) as u64,
            bytemuck::cast_slice(data.as_ref()),
        );
        gpu.queue.submit(std::iter::empty::<wgpu::CommandBuffer>());
        gpu.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| ViewerError::Gpu(e.to_string()))?;
        end = start;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::NoiseKind;
    use crate::render::{BlendMode, FrameMotion, FurDraw, ViewSettings};
    use crate::Offscreen;

    /// The owned upload, written in many small chunks last first while it frees the mesh,
    /// draws the very picture of the borrowed upload written in one chunk.
    #[test]
    fn a_chunked_owned_upload_draws_what_a_one_chunk_upload_draws() {
        let Some(gpu) = crate::testing::gpu_or_skip("chunked_upload") else {
            return;
        };
        let mesh = crate::testing::small_sphere(NoiseKind::Classic, 6);
        let settings = ViewSettings::for_mesh(&mesh);
        let mut off = Offscreen::new(gpu, &mesh, 48, 48, BlendMode::Blend).unwrap();
        let mut picture = |source: Source, chunk_bytes: usize| {
            off.mesh = off
                .renderer
                .upload_from(&off.gpu, source, chunk_bytes)
                .unwrap();
            off.render(&settings, &FrameMotion::default(), FurDraw::Merged)
                .unwrap()
                .0
        };
        let whole = picture(Source::Borrowed(&mesh), usize::MAX);
        // 4 KiB: 40 vertices or 1024 indices a chunk, so every list takes several.
        let chunked = picture(Source::Owned(Box::new(mesh.clone())), 4096);
        assert!(mesh.positions.len() > 40 * 10 && mesh.lods[0].indices.len() > 1024 * 10);
        assert_eq!(off.mesh.vertex_count as usize, mesh.positions.len());
        assert!(
            whole.pixels().any(|p| p.0 != whole.get_pixel(0, 0).0),
            "a blank picture"
        );
        assert!(whole == chunked, "the chunked upload draws another picture");
    }
}
