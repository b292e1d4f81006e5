//! A part's material on the GPU: its `Material` uniform and its base colour texture (an
//! `Rgba8UnormSrgb` texture, so sampling returns linear colour, with a mip chain averaged in
//! linear light on the CPU), or 1×1 white for a material without one.

use wgpu::util::DeviceExt;

use crate::error::Result;
use crate::gpu::Gpu;
use crate::mesh::{AlphaMode, ColourImage, MaterialLook};
use crate::render::pipelines::Renderer;
use crate::render::uniforms::MaterialGpu;

/// One material, bound as group 1 by every draw of a part that uses it.
pub struct GpuMaterial {
    pub(super) bind_group: wgpu::BindGroup,
    /// Its skin draws without culling.
    pub double_sided: bool,
}

/// The `Material` uniform of a look. `fur_uses_material`: a fur part takes this material's
/// base colour (false: the shader's `base_colour`, `--fur-colour`).
pub fn material_uniform(look: &MaterialLook, fur_uses_material: bool) -> MaterialGpu {
    MaterialGpu {
        base_colour_factor: look.base_colour_factor,
        fur_uses_material: fur_uses_material as u32,
        alpha_cutoff: match look.alpha_mode {
            AlphaMode::Mask(cutoff) => cutoff,
            // BLEND is drawn opaque: the skin pass has no sorting or blending.
            AlphaMode::Opaque | AlphaMode::Blend => 0.0,
        },
        _pad0: 0.0,
        _pad1: 0.0,
    }
}

/// Half the size (at least 1 px a side): each pixel the mean of its 2×2 (or fewer, at an odd
/// edge) source pixels, colour averaged in linear light, alpha as it is.
fn half(img: &ColourImage, lut: &[f32; 256]) -> ColourImage {
    let (w, h) = (img.width as usize, img.height as usize);
    let (hw, hh) = ((w / 2).max(1), (h / 2).max(1));
    let mut rgba8 = Vec::with_capacity(hw * hh * 4);
    for y in 0..hh {
        for x in 0..hw {
            let mut sum = [0.0f32; 4];
            let mut n = 0.0;
            for sy in (2 * y)..(2 * y + 2).min(h) {
                for sx in (2 * x)..(2 * x + 2).min(w) {
                    let p = &img.rgba8[(sy * w + sx) * 4..][..4];
                    for c in 0..3 {
                        sum[c] += lut[p[c] as usize];
                    }
                    sum[3] += p[3] as f32 / 255.0;
                    n += 1.0;
                }
            }
            for (c, s) in sum.iter().enumerate() {
                let v = if c < 3 {
                    furbake_core::technique::linear_to_srgb(s / n)
                } else {
                    s / n
                };
                rgba8.push((v * 255.0).round().clamp(0.0, 255.0) as u8);
            }
        }
    }
    ColourImage {
        width: hw as u32,
        height: hh as u32,
        rgba8,
    }
}

/// The mip chain of `img` down to 1×1, starting at the first level whose sides fit in
/// `max_side` (a texture larger than the GPU allows is drawn from a smaller level).
pub fn mip_chain(img: &ColourImage, max_side: u32) -> Vec<ColourImage> {
    let lut: [f32; 256] =
        std::array::from_fn(|i| furbake_core::technique::srgb_to_linear(i as f32 / 255.0));
    let mut chain = vec![img.clone()];
    loop {
        let last = chain.last().expect("non-empty");
        if last.width == 1 && last.height == 1 {
            break;
        }
        let next = half(last, &lut);
        chain.push(next);
    }
    let first = chain
        .iter()
        .position(|l| l.width <= max_side && l.height <= max_side)
        .unwrap_or(chain.len() - 1);
    chain.split_off(first)
}

const WHITE: [u8; 4] = [255; 4];

impl Renderer {
    /// Uploads one material: its uniform, texture (mipmapped) and bind group.
    pub(super) fn upload_material(
        &self,
        gpu: &Gpu,
        look: &MaterialLook,
        fur_uses_material: bool,
    ) -> Result<GpuMaterial> {
        let device = &gpu.device;
        let white = ColourImage {
            width: 1,
            height: 1,
            rgba8: WHITE.to_vec(),
        };
        let levels = mip_chain(
            look.base_colour_texture.as_ref().unwrap_or(&white),
            device.limits().max_texture_dimension_2d,
        );
        let size = wgpu::Extent3d {
            width: levels[0].width,
            height: levels[0].height,
            depth_or_array_layers: 1,
        };
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some(&format!("base colour of {}", look.name)),
            size,
            mip_level_count: levels.len() as u32,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            // sRGB-encoded texels: the sampler returns linear colour (glTF's base colour).
            format: wgpu::TextureFormat::Rgba8UnormSrgb,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        for (mip, level) in levels.iter().enumerate() {
            gpu.queue.write_texture(
                wgpu::TexelCopyTextureInfo {
                    texture: &texture,
                    mip_level: mip as u32,
                    origin: wgpu::Origin3d::ZERO,
                    aspect: wgpu::TextureAspect::All,
                },
                &level.rgba8,
                wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(4 * level.width),
                    rows_per_image: Some(level.height),
                },
                wgpu::Extent3d {
                    width: level.width,
                    height: level.height,
                    depth_or_array_layers: 1,
                },
            );
        }
        let view = texture.create_view(&Default::default());
        let uniform = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("material uniform"),
            contents: bytemuck::bytes_of(&material_uniform(look, fur_uses_material)),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("material bind group"),
            layout: &self.material_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: uniform.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::TextureView(&view),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: wgpu::BindingResource::Sampler(&self.colour_sampler),
                },
            ],
        });
        Ok(GpuMaterial {
            bind_group,
            double_sided: look.double_sided,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_mip_chain_halves_to_one_pixel_averaging_in_linear_light() {
        // 4×2: black and white columns.
        let px = |v: u8| [v, v, v, 255];
        let row: Vec<u8> = [0, 255, 0, 255].into_iter().flat_map(px).collect();
        let img = ColourImage {
            width: 4,
            height: 2,
            rgba8: [row.clone(), row].concat(),
        };
        let chain = mip_chain(&img, 8192);
        let sizes: Vec<_> = chain.iter().map(|l| (l.width, l.height)).collect();
        assert_eq!(sizes, vec![(4, 2), (2, 1), (1, 1)]);
        // Half black, half white is linear 0.5: sRGB 188, not 128.
        assert_eq!(chain[1].rgba8, [188, 188, 188, 255, 188, 188, 188, 255]);
        assert_eq!(chain[2].rgba8, [188, 188, 188, 255]);
        // Too large for the GPU: the chain starts at the first level that fits.
        let small = mip_chain(&img, 2);
        assert_eq!((small[0].width, small[0].height), (2, 1));
    }

    #[test]
    fn a_mask_material_discards_below_its_cutoff_and_blend_draws_opaque() {
        let mut look = MaterialLook {
            name: "m".into(),
            base_colour_factor: [0.1, 0.2, 0.3, 0.4],
            base_colour_texture: None,
            double_sided: true,
            alpha_mode: AlphaMode::Mask(0.3),
        };
        let u = material_uniform(&look, true);
        assert_eq!(
            (u.base_colour_factor, u.fur_uses_material, u.alpha_cutoff),
            ([0.1, 0.2, 0.3, 0.4], 1, 0.3)
        );
        look.alpha_mode = AlphaMode::Blend;
        assert_eq!(material_uniform(&look, false).alpha_cutoff, 0.0);
        assert_eq!(material_uniform(&look, false).fur_uses_material, 0);
    }
}
