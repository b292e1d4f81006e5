//! The wgpu renderer: one vertex buffer (the merged shells), the skin drawn opaque first, then
//! the whole fur primitive in one draw call.

use std::ops::Range;

use glam::{Mat4, Vec3};
use wgpu::util::DeviceExt;

use crate::camera::{Light, OrbitCamera};
use crate::error::{Result, ViewerError};
use crate::gpu::Gpu;
use crate::mesh::{NoiseKind, ViewMesh};
use crate::params::FurParams;
use crate::reference::{Sh9, SkyGradient};

/// How the fur's alpha reaches the framebuffer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum BlendMode {
    /// The technique's way: SrcAlpha / OneMinusSrcAlpha, depth write on, inner shells first.
    #[default]
    Blend,
    /// Opaque fragments where alpha >= the cutoff, discarded elsewhere (no sorting needed).
    AlphaTest,
    /// Alpha to coverage with 4x MSAA: order-independent, anti-aliased.
    A2c,
}

impl BlendMode {
    pub fn sample_count(self) -> u32 {
        match self {
            BlendMode::A2c => 4,
            _ => 1,
        }
    }
    fn shader_id(self) -> u32 {
        match self {
            BlendMode::Blend => 0,
            BlendMode::AlphaTest => 1,
            BlendMode::A2c => 2,
        }
    }
}

/// How the fur is submitted. `Merged` is furbake's; `Instanced` is the technique's original
/// (the base mesh drawn N times with a per-instance layer), kept for the benchmark.
/// `SkinOnly` leaves the fur out (the window's fur toggle; the tests' reference mask).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FurDraw {
    #[default]
    Merged,
    Instanced,
    SkinOnly,
}

/// Draw calls recorded for one frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FrameStats {
    pub draw_calls_fur: u32,
    pub draw_calls_total: u32,
    /// The level of detail drawn (its position in [`ViewMesh::lods`]) and its index count.
    pub lod: u32,
    pub fur_indices: u32,
}

/// Which fur elements the fur draw shows (the window's N key, `--fins`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum FinMode {
    /// Shells and fins (fins weighted towards silhouettes).
    #[default]
    On,
    /// Shells only.
    Off,
    /// Fins only, in flat magenta (a debug view; the skin is still drawn and occludes).
    Only,
}

impl FinMode {
    fn shader_id(self) -> u32 {
        match self {
            FinMode::Off => 0,
            FinMode::On => 1,
            FinMode::Only => 2,
        }
    }
}

/// The largest on-screen distance between neighbouring shells (pixels, the fur seen
/// side-on) automatic LOD selection accepts: the core's `--shells auto` default
/// (`--max-gap-px 1`), the gap below which the shell stack still reads as strands; wider
/// spacing shows the layers as lines.
pub const MAX_SHELL_SPACING_PX: f32 = 1.0;

/// The window's LOD selection holds the current level until the wanted one is this much
/// (relative) past a threshold, so a level does not flicker at the boundary.
pub const LOD_HYSTERESIS: f32 = 0.1;

/// Everything about a frame that is not the mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct ViewSettings {
    pub camera: OrbitCamera,
    pub light: Light,
    pub params: FurParams,
    pub sky: SkyGradient,
    pub exposure: f32,
    /// Bend strands about their roots, keeping their length (true), or add the technique's
    /// offset to the shell vertices and let strands stretch (false, the technique's way).
    /// Both bound the offset so tips stay outside the skin.
    pub length_preserving: bool,
    /// Cutoff of [`BlendMode::AlphaTest`]: the alpha the baker's stock-viewer mask is fitted
    /// to (FORMAT.md, `n*(l)` at 0.25).
    pub alpha_cutoff: f32,
    pub clear_colour: [f64; 3],
    /// `Some(k)`: always draw level `k` (`--lod`); `None`: choose by on-screen size.
    pub lod: Option<u32>,
    pub fins: FinMode,
    /// The fin weight's exponent `k` in `pow(1 - |dot(V, N)|, k)`: larger keeps fins
    /// closer to the silhouette.
    pub fin_power: f32,
}

impl ViewSettings {
    pub fn for_mesh(mesh: &ViewMesh) -> Self {
        let (lo, hi) = mesh.bounds();
        ViewSettings {
            camera: OrbitCamera::framing((lo + hi) * 0.5, (hi - lo).length() * 0.5),
            light: Light::default(),
            params: FurParams::from(&mesh.extras.shader_defaults),
            sky: SkyGradient::default(),
            exposure: 1.0,
            length_preserving: false,
            alpha_cutoff: 0.25,
            clear_colour: [0.02, 0.02, 0.025],
            lod: None,
            fins: FinMode::On,
            fin_power: 4.0,
        }
    }
}

/// Byte-for-byte mirror of the WGSL `Frame` struct (fur.wgsl).
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub struct FrameUniform {
    pub view_proj: [[f32; 4]; 4],
    pub model: [[f32; 4]; 4],
    pub camera_pos: [f32; 3],
    pub time: f32,
    pub light_dir: [f32; 3],
    pub fur_length: f32,
    pub light_colour: [f32; 3],
    pub exposure: f32,
    pub velocity: [f32; 3],
    pub alpha_cutoff: f32,
    pub down: [f32; 3],
    pub noise_kind: u32,
    pub sh: [[f32; 4]; 9],
    pub alpha_mode: u32,
    pub length_preserving: u32,
    pub fin_mode: u32,
    pub fin_power: f32,
}

/// The per-frame motion inputs.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FrameMotion {
    pub time: f32,
    /// Object translation (world).
    pub object_position: Vec3,
    /// Spring-filtered object velocity the shader turns into the movement offset.
    pub fur_velocity: Vec3,
}

// position 3, normal 3, uv 2, layer 1, direction 3, kind 1, weights 4, joints 4 (u32 bits),
// density factor 1 and length factor 1 (the masks' `_FUR_MASK.y` and `.x`).
const VERTEX_WORDS: usize = 23;
const VERTEX_STRIDE: u64 = (VERTEX_WORDS * 4) as u64;
const MERGED_ATTRS: [wgpu::VertexAttribute; 10] = wgpu::vertex_attr_array![
    0 => Float32x3, 1 => Float32x3, 2 => Float32x2, 3 => Float32, 4 => Float32x3,
    6 => Float32, 7 => Float32x4, 8 => Uint32x4, 9 => Float32, 10 => Float32
];
// The instanced path reads the same buffer but takes its layer per instance (location 5).
const BASE_ATTRS: [wgpu::VertexAttribute; 6] = [
    wgpu::VertexAttribute {
        format: wgpu::VertexFormat::Float32x3,
        offset: 0,
        shader_location: 0,
    },
    wgpu::VertexAttribute {
        format: wgpu::VertexFormat::Float32x3,
        offset: 12,
        shader_location: 1,
    },
    wgpu::VertexAttribute {
        format: wgpu::VertexFormat::Float32x2,
        offset: 24,
        shader_location: 2,
    },
    wgpu::VertexAttribute {
        format: wgpu::VertexFormat::Float32x3,
        offset: 36,
        shader_location: 4,
    },
    wgpu::VertexAttribute {
        format: wgpu::VertexFormat::Float32x4,
        offset: 52,
        shader_location: 7,
    },
    wgpu::VertexAttribute {
        format: wgpu::VertexFormat::Uint32x4,
        offset: 68,
        shader_location: 8,
    },
];
const INSTANCE_ATTRS: [wgpu::VertexAttribute; 1] = wgpu::vertex_attr_array![5 => Float32];

pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// A mesh on the GPU.
pub struct GpuMesh {
    vertex_buf: wgpu::Buffer,
    index_buf: wgpu::Buffer,
    instance_layers: wgpu::Buffer,
    joint_buf: wgpu::Buffer,
    joint_count: usize,
    skin_range: Range<u32>,
    /// Per level of detail: its index range, shell count and density factor.
    lods: Vec<GpuLod>,
    shells: u32,
    /// Bounding sphere of the rest pose (mesh units), for LOD selection.
    pub centre: Vec3,
    pub radius: f32,
    bind_group: wgpu::BindGroup,
    pub noise_kind: NoiseKind,
    pub fur_length: f32,
    pub vertex_count: u32,
}

#[cfg(test)]
mod lod_tests {
    use super::*;

    #[test]
    fn levels_follow_the_on_screen_size_with_hysteresis() {
        // 32 / 16 / 8 shells of a fur 1/50 of the sphere's diameter: 1600 / 800 / 400 px.
        let t = [1600.0, 800.0, 400.0];
        assert_eq!(
            select_level(&t, 2000.0, None),
            0,
            "bigger than every threshold"
        );
        assert_eq!(select_level(&t, 1000.0, None), 0);
        assert_eq!(select_level(&t, 700.0, None), 1);
        assert_eq!(select_level(&t, 100.0, None), 2);
        // Just past a boundary the current level holds; clearly past it, it switches.
        assert_eq!(
            select_level(&t, 780.0, Some(0)),
            0,
            "shrank 2.5 %: keep 32 shells"
        );
        assert_eq!(select_level(&t, 700.0, Some(0)), 1, "shrank 12 %: switch");
        assert_eq!(
            select_level(&t, 820.0, Some(1)),
            1,
            "grew 2.5 %: keep 16 shells"
        );
        assert_eq!(select_level(&t, 900.0, Some(1)), 0, "grew 12 %: switch");
        assert_eq!(select_level(&[1600.0], 10.0, Some(0)), 0, "one level");
    }

    #[test]
    fn a_sphere_filling_the_view_projects_to_the_viewport_height() {
        let cam = OrbitCamera {
            azimuth_deg: 0.0,
            elevation_deg: 0.0,
            distance: 10.0,
            target: Vec3::ZERO,
            fov_y_deg: 40.0,
        };
        // tan(asin(r / d)) = tan(20 deg): the sphere spans the view exactly.
        let r = 10.0 * (20f32).to_radians().sin();
        let px = projected_sphere_px(&cam, Vec3::ZERO, r, 600);
        assert!((px - 600.0).abs() < 0.5, "{px}");
        // Twice as far: about half the height.
        let far = OrbitCamera {
            distance: 20.0,
            ..cam
        };
        let half = projected_sphere_px(&far, Vec3::ZERO, r, 600);
        assert!((half / px - 0.5).abs() < 0.03, "{half}");
    }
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

    /// The sphere height (pixels) below which each level is fine, by
    /// [`MAX_SHELL_SPACING_PX`]: level `k` needs `fur_px / shells_k <= MAX_SHELL_SPACING_PX`
    /// with `fur_px = sphere_px * length / (2 * radius)`.
    pub fn lod_thresholds_px(&self) -> Vec<f32> {
        self.lods
            .iter()
            .map(|l| {
                2.0 * self.radius * l.shells as f32 * MAX_SHELL_SPACING_PX
                    / self.fur_length.max(1e-9)
            })
            .collect()
    }
}

/// Height in pixels of a bounding sphere (`centre`, `radius`, world) seen by `camera` in a
/// viewport `viewport_h` pixels high.
pub fn projected_sphere_px(
    camera: &OrbitCamera,
    centre: Vec3,
    radius: f32,
    viewport_h: u32,
) -> f32 {
    let d = camera.eye().distance(centre).max(radius * 1.0001).max(1e-6);
    let half = (camera.fov_y_deg.to_radians() * 0.5).tan();
    // The sphere's angular radius is asin(r / d); its half height on the image plane is
    // tan(asin(r/d)) / tan(fov/2) of the half viewport.
    let s = (radius / d).clamp(0.0, 0.9999);
    let t = s / (1.0 - s * s).sqrt();
    viewport_h as f32 * t / half
}

/// The level to draw: the forced one (the position of level `k`; past the last, the last),
/// or by size (see [`select_level`]).
pub fn select_lod(
    mesh: &GpuMesh,
    s: &ViewSettings,
    sphere_px: f32,
    current: Option<usize>,
) -> usize {
    let n = mesh.lods.len();
    if let Some(k) = s.lod {
        return mesh.lods.iter().position(|l| l.level == k).unwrap_or(n - 1);
    }
    select_level(&mesh.lod_thresholds_px(), sphere_px, current)
}

/// The cheapest level (highest position) whose threshold the sphere's pixel height is at or
/// below (`thresholds` fall with the level: fewer shells suit a smaller image); level 0
/// when the sphere is larger than every threshold. `current`: the level drawn last frame,
/// kept until the size is [`LOD_HYSTERESIS`] past the boundary, so it does not flicker.
pub fn select_level(thresholds: &[f32], sphere_px: f32, current: Option<usize>) -> usize {
    let n = thresholds.len();
    let want = |px: f32| (0..n).rev().find(|&k| px <= thresholds[k]).unwrap_or(0);
    let wanted = want(sphere_px);
    match current {
        Some(c) if c < n && c != wanted => {
            // Finer wanted (the sphere grew): stay while 10 % less would still allow c.
            // Coarser wanted (it shrank): stay while 10 % more would still need c.
            let stay = if wanted < c {
                want(sphere_px * (1.0 - LOD_HYSTERESIS)) >= c
            } else {
                want(sphere_px * (1.0 + LOD_HYSTERESIS)) <= c
            };
            if stay {
                c
            } else {
                wanted
            }
        }
        _ => wanted,
    }
}

/// Pipelines and uniforms for one colour format and blend mode.
pub struct Renderer {
    pub color_format: wgpu::TextureFormat,
    pub blend: BlendMode,
    bind_layout: wgpu::BindGroupLayout,
    skin: wgpu::RenderPipeline,
    fur: wgpu::RenderPipeline,
    fur_instanced: wgpu::RenderPipeline,
    frame_buf: wgpu::Buffer,
    params_buf: wgpu::Buffer,
    sampler: wgpu::Sampler,
    /// The last SH projection, keyed by its environment (projection costs ~20k samples).
    sh_cache: Option<(SkyGradient, Sh9)>,
}

impl Renderer {
    pub fn new(gpu: &Gpu, color_format: wgpu::TextureFormat, blend: BlendMode) -> Result<Renderer> {
        if !gpu.supports_samples(color_format, blend.sample_count())
            || !gpu.supports_samples(DEPTH_FORMAT, blend.sample_count())
        {
            return Err(ViewerError::Gpu(format!(
                "{} does not support {}x MSAA needed by --blend a2c",
                gpu.describe(),
                blend.sample_count()
            )));
        }
        let device = &gpu.device;
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("fur.wgsl"),
            source: wgpu::ShaderSource::Wgsl(crate::shader::render_source().into()),
        });
        let uniform_entry = |binding| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
        let bind_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("fur bindings"),
            entries: &[
                uniform_entry(0),
                uniform_entry(1),
                wgpu::BindGroupLayoutEntry {
                    binding: 2,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: true },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 3,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
                // The joints: a storage buffer, so a rig of any size fits (a uniform array
                // would cap it at 16 KiB / 128 B = 128 joints on downlevel limits).
                wgpu::BindGroupLayoutEntry {
                    binding: 4,
                    visibility: wgpu::ShaderStages::VERTEX,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Storage { read_only: true },
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                },
            ],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("fur layout"),
            bind_group_layouts: &[Some(&bind_layout)],
            immediate_size: 0,
        });
        let merged_layout = [Some(wgpu::VertexBufferLayout {
            array_stride: VERTEX_STRIDE,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &MERGED_ATTRS,
        })];
        let instanced_layout = [
            Some(wgpu::VertexBufferLayout {
                array_stride: VERTEX_STRIDE,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &BASE_ATTRS,
            }),
            Some(wgpu::VertexBufferLayout {
                array_stride: 4,
                step_mode: wgpu::VertexStepMode::Instance,
                attributes: &INSTANCE_ATTRS,
            }),
        ];
        let samples = blend.sample_count();
        let make = |label: &str,
                    vs: &str,
                    buffers: &[Option<wgpu::VertexBufferLayout>],
                    fs: &str,
                    is_fur: bool| {
            let blend_state =
                (is_fur && blend == BlendMode::Blend).then_some(wgpu::BlendState::ALPHA_BLENDING);
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(&layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some(vs),
                    compilation_options: Default::default(),
                    buffers,
                },
                primitive: wgpu::PrimitiveState {
                    topology: wgpu::PrimitiveTopology::TriangleList,
                    front_face: wgpu::FrontFace::Ccw,
                    // No culling for the fur draw: fins (in the same draw) are seen from
                    // either side, and the far side's shells show past the silhouette. (The
                    // file's material is single-sided for stock viewers, FORMAT.md.)
                    cull_mode: if is_fur { None } else { Some(wgpu::Face::Back) },
                    ..Default::default()
                },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    // The technique keeps depth writes on for the fur too.
                    depth_write_enabled: Some(true),
                    depth_compare: Some(wgpu::CompareFunction::LessEqual),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: wgpu::MultisampleState {
                    count: samples,
                    mask: !0,
                    alpha_to_coverage_enabled: is_fur && blend == BlendMode::A2c,
                },
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some(fs),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format: color_format,
                        blend: blend_state,
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let skin = make("skin", "vs_main", &merged_layout, "fs_skin", false);
        let fur = make("fur", "vs_main", &merged_layout, "fs_fur", true);
        let fur_instanced = make(
            "fur instanced",
            "vs_instanced",
            &instanced_layout,
            "fs_fur",
            true,
        );
        let frame_buf = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("frame uniform"),
            size: std::mem::size_of::<FrameUniform>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let params_buf = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("fur params uniform"),
            size: std::mem::size_of::<crate::params::FurParamsGpu>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        // The noise tiles (FORMAT.md): REPEAT, linear.
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("noise sampler"),
            address_mode_u: wgpu::AddressMode::Repeat,
            address_mode_v: wgpu::AddressMode::Repeat,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        gpu.check_errors()?;
        Ok(Renderer {
            color_format,
            blend,
            bind_layout,
            skin,
            fur,
            fur_instanced,
            frame_buf,
            params_buf,
            sampler,
            sh_cache: None,
        })
    }

    /// Uploads a mesh (validated first, so bad input is an error, not a GPU panic).
    pub fn upload(&self, gpu: &Gpu, mesh: &ViewMesh) -> Result<GpuMesh> {
        mesh.validate()?;
        let device = &gpu.device;
        let mut verts: Vec<u32> = Vec::with_capacity(mesh.positions.len() * VERTEX_WORDS);
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<u32>>();
        for i in 0..mesh.positions.len() {
            verts.extend(bits(&mesh.positions[i]));
            verts.extend(bits(&mesh.normals[i]));
            verts.extend(bits(&mesh.uvs[i]));
            verts.push(mesh.layers[i].to_bits());
            verts.extend(bits(&mesh.directions[i]));
            verts.push(mesh.kinds[i].to_bits());
            // An unskinned mesh is skinned by joint 0 = identity with weight 1; weights are
            // renormalised (glTF wants a sum of 1; exporters round), an all-zero row too.
            let (w, j) = match (&mesh.weights, &mesh.joints) {
                (Some(w), Some(j)) => (w[i], j[i]),
                _ => ([1.0, 0.0, 0.0, 0.0], [0; 4]),
            };
            let sum: f32 = w.iter().sum();
            let w = if sum > 1e-6 {
                w.map(|x| x / sum)
            } else {
                [1.0, 0.0, 0.0, 0.0]
            };
            verts.extend(bits(&w));
            verts.extend(j.map(u32::from));
            verts.push(
                mesh.density_scale
                    .as_ref()
                    .map_or(1.0f32, |d| d[i])
                    .to_bits(),
            );
            verts.push(
                mesh.length_scale
                    .as_ref()
                    .map_or(1.0f32, |d| d[i])
                    .to_bits(),
            );
        }
        debug_assert_eq!(verts.len(), mesh.positions.len() * VERTEX_WORDS);
        let vertex_buf = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("merged shells"),
            contents: bytemuck::cast_slice(&verts),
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
        let joints: Vec<crate::skeleton::JointGpu> = match &mesh.skeleton {
            Some(sk) => sk
                .skin_matrices(None, 0.0)
                .iter()
                .map(|m| crate::skeleton::JointGpu {
                    skin: m.to_cols_array_2d(),
                    ..crate::skeleton::JointGpu::IDENTITY
                })
                .collect(),
            None => vec![crate::skeleton::JointGpu::IDENTITY],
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
            centre: (lo + hi) * 0.5,
            radius: (hi - lo).length() * 0.5,
            bind_group,
            noise_kind: mesh.noise_kind(),
            fur_length: mesh.extras.length,
            vertex_count: mesh.positions.len() as u32,
        })
    }

    /// The frame uniform for these settings.
    pub fn frame_uniform(
        &mut self,
        mesh: &GpuMesh,
        s: &ViewSettings,
        motion: &FrameMotion,
        aspect: f32,
    ) -> FrameUniform {
        let sh = match &self.sh_cache {
            Some((sky, sh)) if *sky == s.sky => *sh,
            _ => {
                let sh = s.sky.project_sh9();
                self.sh_cache = Some((s.sky, sh));
                sh
            }
        };
        // The camera follows the object so a moving object stays in frame.
        let mut cam = s.camera;
        cam.target += motion.object_position;
        FrameUniform {
            view_proj: cam.view_proj(aspect).to_cols_array_2d(),
            model: Mat4::from_translation(motion.object_position).to_cols_array_2d(),
            camera_pos: cam.eye().into(),
            time: motion.time,
            light_dir: s.light.direction().into(),
            fur_length: mesh.fur_length,
            light_colour: s.light.colour.into(),
            exposure: s.exposure,
            velocity: motion.fur_velocity.into(),
            alpha_cutoff: s.alpha_cutoff,
            down: [0.0, -1.0, 0.0],
            noise_kind: match mesh.noise_kind {
                NoiseKind::Classic => 0,
                NoiseKind::Strands => 1,
            },
            sh: sh.to_gpu(),
            alpha_mode: self.blend.shader_id(),
            length_preserving: s.length_preserving as u32,
            fin_mode: s.fins.shader_id(),
            fin_power: s.fin_power,
        }
    }

    /// Writes the frame and parameter uniforms for drawing level `lod` (its density factor
    /// scales `density`, FORMAT.md "Levels of detail").
    pub fn write_uniforms(
        &self,
        gpu: &Gpu,
        mesh: &GpuMesh,
        frame: &FrameUniform,
        params: &FurParams,
        lod: usize,
    ) {
        gpu.queue
            .write_buffer(&self.frame_buf, 0, bytemuck::bytes_of(frame));
        let mut p = params.to_gpu();
        p.density *= mesh.lods.get(lod).map_or(1.0, |l| l.density_factor);
        gpu.queue
            .write_buffer(&self.params_buf, 0, bytemuck::bytes_of(&p));
    }

    /// Uploads this frame's joints (skinning matrices and their lag, one per skin joint).
    pub fn write_joints(
        &self,
        gpu: &Gpu,
        mesh: &GpuMesh,
        joints: &[crate::skeleton::JointGpu],
    ) -> Result<()> {
        if joints.len() != mesh.joint_count {
            return Err(ViewerError::BadValue {
                name: "joints".into(),
                message: format!(
                    "{} joint matrices for a mesh with {} joints",
                    joints.len(),
                    mesh.joint_count
                ),
            });
        }
        gpu.queue
            .write_buffer(&mesh.joint_buf, 0, bytemuck::cast_slice(joints));
        Ok(())
    }

    /// The level to draw for this frame (see [`select_lod`]).
    pub fn choose_lod(
        &self,
        mesh: &GpuMesh,
        s: &ViewSettings,
        motion: &FrameMotion,
        viewport_h: u32,
        current: Option<usize>,
    ) -> usize {
        let mut cam = s.camera;
        cam.target += motion.object_position;
        let px = projected_sphere_px(
            &cam,
            mesh.centre + motion.object_position,
            mesh.radius,
            viewport_h,
        );
        select_lod(mesh, s, px, current)
    }

    /// Records the frame: skin (opaque) first, then the fur in one draw call.
    pub fn encode(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        mesh: &GpuMesh,
        targets: &FrameTargets<'_>,
        clear: [f64; 3],
        draw: FurDraw,
        lod: usize,
    ) -> FrameStats {
        let lod = lod.min(mesh.lods.len() - 1);
        let mut stats = FrameStats {
            lod: lod as u32,
            ..Default::default()
        };
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("furbake frame"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: targets.color,
                depth_slice: None,
                resolve_target: targets.resolve,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color {
                        r: clear[0],
                        g: clear[1],
                        b: clear[2],
                        a: 1.0,
                    }),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: targets.depth,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Discard,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_bind_group(0, &mesh.bind_group, &[]);
        pass.set_vertex_buffer(0, mesh.vertex_buf.slice(..));
        pass.set_index_buffer(mesh.index_buf.slice(..), wgpu::IndexFormat::Uint32);
        if !mesh.skin_range.is_empty() {
            pass.set_pipeline(&self.skin);
            pass.draw_indexed(mesh.skin_range.clone(), 0, 0..1);
            stats.draw_calls_total += 1;
        }
        match draw {
            FurDraw::Merged => {
                // furbake's point: every shell, inner to outer, in one plain draw.
                // One level of detail's index range (level 0: the whole fur primitive).
                let range = mesh.lods[lod].range.clone();
                stats.fur_indices = range.len() as u32;
                pass.set_pipeline(&self.fur);
                pass.draw_indexed(range, 0, 0..1);
            }
            FurDraw::Instanced => {
                // The technique's way: the skin triangles once per shell, layer per instance.
                pass.set_pipeline(&self.fur_instanced);
                pass.set_vertex_buffer(1, mesh.instance_layers.slice(..));
                pass.draw_indexed(mesh.skin_range.clone(), 0, 0..mesh.shells);
                stats.fur_indices = mesh.skin_range.len() as u32 * mesh.shells;
            }
            FurDraw::SkinOnly => return stats,
        }
        stats.draw_calls_fur += 1;
        stats.draw_calls_total += 1;
        stats
    }
}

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
