//! The shader module, its bind group layouts (group 0: frame, parameters, noise, joints,
//! placements; group 1: a part's material) and the pipelines (skin culled, culled for
//! mirroring placements, and double-sided; merged fur; instanced fur) for one colour format
//! and blend mode.

use crate::error::{Result, ViewerError};
use crate::gpu::Gpu;
use crate::reference::{Sh9, SkyGradient};
use crate::render::settings::BlendMode;
use crate::render::targets::DEPTH_FORMAT;
use crate::render::uniforms::{FrameUniform, FurParamsGpu};
use crate::render::vertex;

/// Bindings and entry points of the render shader (beside this file).
pub const ENTRY_WGSL: &str = include_str!("fur.wgsl");

/// The full render shader: the prelude's constants, the technique's functions, then the
/// bindings and entry points.
pub fn render_source() -> String {
    format!("{}\n{ENTRY_WGSL}", crate::shader::functions_source())
}

/// Pipelines and uniforms for one colour format and blend mode.
pub struct Renderer {
    pub color_format: wgpu::TextureFormat,
    pub blend: BlendMode,
    pub(super) bind_layout: wgpu::BindGroupLayout,
    pub(super) material_layout: wgpu::BindGroupLayout,
    pub(super) skin: wgpu::RenderPipeline,
    /// The skin of a double-sided material: no culling.
    pub(super) skin_double_sided: wgpu::RenderPipeline,
    /// The skin at placements that mirror it: its fronts wind clockwise there.
    pub(super) skin_mirrored: wgpu::RenderPipeline,
    pub(super) fur: wgpu::RenderPipeline,
    pub(super) fur_instanced: wgpu::RenderPipeline,
    pub(super) frame_buf: wgpu::Buffer,
    pub(super) params_buf: wgpu::Buffer,
    pub(super) sampler: wgpu::Sampler,
    /// Base colour textures: REPEAT, linear, mipmapped.
    pub(super) colour_sampler: wgpu::Sampler,
    /// The last SH projection, keyed by its environment (projection costs ~20k samples).
    pub(super) sh_cache: Option<(SkyGradient, Sh9)>,
}

/// A buffer binding: uniform or read-only storage, seen by `visibility`.
fn buffer_entry(
    binding: u32,
    visibility: wgpu::ShaderStages,
    ty: wgpu::BufferBindingType,
) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility,
        ty: wgpu::BindingType::Buffer {
            ty,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

/// A filterable 2D texture and its filtering sampler, at `binding` and `binding + 1`, read by
/// the fragment stage.
fn texture_and_sampler(binding: u32) -> [wgpu::BindGroupLayoutEntry; 2] {
    [
        wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Texture {
                sample_type: wgpu::TextureSampleType::Float { filterable: true },
                view_dimension: wgpu::TextureViewDimension::D2,
                multisampled: false,
            },
            count: None,
        },
        wgpu::BindGroupLayoutEntry {
            binding: binding + 1,
            visibility: wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
            count: None,
        },
    ]
}

/// Group 0: the frame and the technique's parameters (uniforms), the noise texture and its
/// sampler, the joints, the skin weights and the placements.
fn bind_layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
    let uniform = |binding| {
        buffer_entry(
            binding,
            wgpu::ShaderStages::VERTEX_FRAGMENT,
            wgpu::BufferBindingType::Uniform,
        )
    };
    let storage = |binding| {
        buffer_entry(
            binding,
            wgpu::ShaderStages::VERTEX,
            wgpu::BufferBindingType::Storage { read_only: true },
        )
    };
    let [noise, noise_sampler] = texture_and_sampler(2);
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("fur bindings"),
        entries: &[
            uniform(0),
            uniform(1),
            noise,
            noise_sampler,
            // The joints: a storage buffer, so a rig of any size fits (a uniform array
            // would cap it at 16 KiB / 128 B = 128 joints on downlevel limits).
            storage(4),
            // Each vertex's joints and weights (fur.wgsl `skin_weights`).
            storage(5),
            // Where each placement shows the data (fur.wgsl `instances`).
            storage(6),
        ],
    })
}

/// Group 1: a part's material (`Material` uniform, base colour texture, its sampler).
fn material_layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
    let [colour, colour_sampler] = texture_and_sampler(1);
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("material bindings"),
        entries: &[
            buffer_entry(
                0,
                wgpu::ShaderStages::FRAGMENT,
                wgpu::BufferBindingType::Uniform,
            ),
            colour,
            colour_sampler,
        ],
    })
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
            source: wgpu::ShaderSource::Wgsl(render_source().into()),
        });
        let bind_layout = bind_layout(device);
        let material_layout = material_layout(device);
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("fur layout"),
            bind_group_layouts: &[Some(&bind_layout), Some(&material_layout)],
            immediate_size: 0,
        });
        let merged_layout = [Some(vertex::layout())];
        // The instanced draw reads the same vertices and takes its layer per instance.
        let instanced_layout = [Some(vertex::layout()), Some(vertex::instance_layout())];
        let samples = blend.sample_count();
        let make = |label: &str,
                    vs: &str,
                    buffers: &[Option<wgpu::VertexBufferLayout>],
                    fs: &str,
                    is_fur: bool,
                    cull_mode: Option<wgpu::Face>,
                    front_face: wgpu::FrontFace| {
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
                    front_face,
                    cull_mode,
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
        let (back, ccw) = (Some(wgpu::Face::Back), wgpu::FrontFace::Ccw);
        let skin = make(
            "skin",
            "vs_main",
            &merged_layout,
            "fs_skin",
            false,
            back,
            ccw,
        );
        let skin_mirrored = make(
            "skin, mirrored",
            "vs_main",
            &merged_layout,
            "fs_skin",
            false,
            back,
            wgpu::FrontFace::Cw,
        );
        let skin_double_sided = make(
            "skin, double-sided",
            "vs_main",
            &merged_layout,
            "fs_skin",
            false,
            None,
            ccw,
        );
        // No culling for the fur draw: fins (in the same draw) are seen from either side, and
        // the far side's shells show past the silhouette. (The file's material is
        // single-sided for stock viewers, FORMAT.md.)
        let fur = make("fur", "vs_main", &merged_layout, "fs_fur", true, None, ccw);
        let fur_instanced = make(
            "fur instanced",
            "vs_instanced",
            &instanced_layout,
            "fs_fur",
            true,
            None,
            ccw,
        );
        let uniform = |label, size: usize| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: size as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        };
        let frame_buf = uniform("frame uniform", std::mem::size_of::<FrameUniform>());
        let params_buf = uniform("fur params uniform", std::mem::size_of::<FurParamsGpu>());
        // The noise tiles (FORMAT.md): REPEAT, linear.
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("noise sampler"),
            address_mode_u: wgpu::AddressMode::Repeat,
            address_mode_v: wgpu::AddressMode::Repeat,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        let colour_sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("base colour sampler"),
            address_mode_u: wgpu::AddressMode::Repeat,
            address_mode_v: wgpu::AddressMode::Repeat,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            mipmap_filter: wgpu::MipmapFilterMode::Linear,
            ..Default::default()
        });
        gpu.check_errors()?;
        Ok(Renderer {
            color_format,
            blend,
            bind_layout,
            material_layout,
            skin,
            skin_double_sided,
            skin_mirrored,
            fur,
            fur_instanced,
            frame_buf,
            params_buf,
            sampler,
            colour_sampler,
            sh_cache: None,
        })
    }
}
