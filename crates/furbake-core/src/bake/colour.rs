//! The fur's colour per base vertex (format version 2, "Colour"): what the skin's surface shows
//! there, `baseColorFactor × COLOR_0 × the base colour texture` sampled (bilinear, wrapping) at
//! the vertex's colour UV (the texture's `texCoord` set under its `KHR_texture_transform`), in
//! linear RGB; or `--fur-colour` for every vertex. Stock viewers see it through `COLOR_0`.
//! The surface's alpha, the same product's, governs the fur under MASK and BLEND
//! ([`surface_alpha`]).

use crate::mesh::{AlphaMode, Mesh};
use crate::technique::srgb_to_linear;

/// A decoded base colour texture, linear RGB and alpha.
struct Linear {
    width: usize,
    height: usize,
    texels: Vec<[f32; 4]>,
}

impl Linear {
    fn decode(bytes: &[u8]) -> Option<Linear> {
        let (w, h, rgba8) = crate::colour_image::decode_rgba8(bytes).ok()?;
        let (width, height) = (w as usize, h as usize);
        let lut: Vec<f32> = (0..=255u8)
            .map(|c| srgb_to_linear(c as f32 / 255.0))
            .collect();
        let texels = rgba8
            .chunks_exact(4)
            .map(|p| {
                [
                    lut[p[0] as usize],
                    lut[p[1] as usize],
                    lut[p[2] as usize],
                    p[3] as f32 / 255.0,
                ]
            })
            .collect();
        Some(Linear {
            width,
            height,
            texels,
        })
    }
    /// Bilinear, REPEAT, texel centres at half-integers (as GPUs sample).
    fn sample(&self, u: f32, v: f32) -> [f32; 4] {
        let x = u * self.width as f32 - 0.5;
        let y = v * self.height as f32 - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let wrap = |i: f32, n: usize| (i as i64).rem_euclid(n as i64) as usize;
        let at =
            |i: f32, j: f32| self.texels[wrap(j, self.height) * self.width + wrap(i, self.width)];
        let (a, b, c, d) = (
            at(x0, y0),
            at(x0 + 1.0, y0),
            at(x0, y0 + 1.0),
            at(x0 + 1.0, y0 + 1.0),
        );
        std::array::from_fn(|k| {
            let top = a[k] + (b[k] - a[k]) * fx;
            let bottom = c[k] + (d[k] - c[k]) * fx;
            top + (bottom - top) * fy
        })
    }
}

/// The surface's linear RGBA at every vertex of `mesh`: factor × COLOR_0 × texture (the
/// texture where it decodes, at the colour UVs). `None` without a material and COLOR_0.
fn surface(mesh: &Mesh) -> Option<Vec<[f32; 4]>> {
    let n = mesh.vertex_count();
    if mesh.base_colour_factor.is_none() && mesh.colors.is_none() {
        return None;
    }
    // A primitive without a material has glTF's default one: white.
    let factor = mesh.base_colour_factor.unwrap_or([1.0; 4]);
    let mut out = vec![factor; n];
    if let Some(colors) = &mesh.colors {
        for (o, c) in out.iter_mut().zip(colors) {
            *o = std::array::from_fn(|k| o[k] * c[k]);
        }
    }
    let texture = mesh
        .base_colour_texture
        .as_ref()
        .zip(mesh.colour_uvs())
        .and_then(|(t, uvs)| Some((Linear::decode(&t.bytes)?, uvs)));
    if let Some((t, uvs)) = texture {
        for (o, uv) in out.iter_mut().zip(uvs) {
            let s = t.sample(uv.x, uv.y);
            *o = std::array::from_fn(|k| o[k] * s[k]);
        }
    }
    Some(out)
}

/// The fur colour of every vertex of `mesh`: the surface's colour there. Without a material
/// or COLOR_0 the fur takes `fallback` (the technique's default base colour); `fur_colour`
/// (`--fur-colour`) overrides everything.
pub fn fur_colours(mesh: &Mesh, fur_colour: Option<[f32; 3]>, fallback: [f32; 3]) -> Vec<[f32; 3]> {
    let n = mesh.vertex_count();
    if let Some(c) = fur_colour {
        return vec![c; n];
    }
    match surface(mesh) {
        Some(s) => s.into_iter().map(|c| [c[0], c[1], c[2]]).collect(),
        None => vec![fallback; n],
    }
}

/// How much fur the surface's alpha lets grow at every vertex, in [0, 1] (FORMAT.md
/// "Colour"): under MASK 0 where the alpha is under the cutoff and 1 elsewhere (it cuts the
/// length); under BLEND the alpha itself (it scales the density). `None` when the alpha
/// governs nothing: OPAQUE, no material, or an alpha of 1 everywhere.
pub fn surface_alpha(mesh: &Mesh) -> Option<Vec<f32>> {
    if mesh.alpha_mode == AlphaMode::Opaque {
        return None;
    }
    let alpha: Vec<f32> = surface(mesh)?.into_iter().map(|c| c[3]).collect();
    let out: Vec<f32> = match mesh.alpha_mode {
        AlphaMode::Mask(cutoff) => alpha.iter().map(|&a| (a >= cutoff) as u8 as f32).collect(),
        _ => alpha.iter().map(|a| a.clamp(0.0, 1.0)).collect(),
    };
    (out.iter().any(|&a| a < 1.0)).then_some(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Texture;
    use glam::{Vec2, Vec3};

    fn two_colour_png() -> Vec<u8> {
        // Left half red, right half blue.
        let img = image::RgbImage::from_fn(8, 2, |x, _| {
            if x < 4 {
                image::Rgb([255, 0, 0])
            } else {
                image::Rgb([0, 0, 255])
            }
        });
        let mut png = Vec::new();
        img.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
            .unwrap();
        png
    }

    fn mesh(uvs: Vec<Vec2>, factor: Option<[f32; 4]>, texture: bool) -> Mesh {
        Mesh {
            positions: vec![Vec3::ZERO; uvs.len()],
            uvs: Some(uvs),
            base_colour_factor: factor,
            base_colour_texture: texture.then(|| Texture {
                bytes: two_colour_png(),
                mime_type: "image/png".into(),
                width: 8,
                height: 2,
            }),
            ..Mesh::default()
        }
    }

    #[test]
    fn the_texture_is_sampled_at_each_vertex_times_the_factor() {
        let m = mesh(
            vec![Vec2::new(0.2, 0.5), Vec2::new(0.8, 0.5)],
            Some([0.5, 1.0, 1.0, 1.0]),
            true,
        );
        let c = fur_colours(&m, None, [0.0; 3]);
        assert!((c[0][0] - 0.5).abs() < 1e-6 && c[0][2] == 0.0, "{c:?}");
        assert!(c[1][0] == 0.0 && (c[1][2] - 1.0).abs() < 1e-6, "{c:?}");
        // COLOR_0 multiplies, and the texture is read at the colour UVs where they are set.
        let mut m = m;
        m.colors = Some(vec![[1.0, 0.5, 0.5, 1.0], [1.0, 1.0, 0.25, 1.0]]);
        m.colour_uvs = Some(vec![Vec2::new(0.8, 0.5), Vec2::new(0.2, 0.5)]);
        let c = fur_colours(&m, None, [0.0; 3]);
        assert!(c[0][0] == 0.0 && (c[0][2] - 0.5).abs() < 1e-6, "{c:?}");
        assert!((c[1][0] - 0.5).abs() < 1e-6 && c[1][2] == 0.0, "{c:?}");
        // Without a material, COLOR_0 alone (glTF's default material is white).
        let mut bare = mesh(vec![Vec2::ZERO], None, false);
        bare.colors = Some(vec![[0.1, 0.6, 0.2, 1.0]]);
        assert_eq!(fur_colours(&bare, None, [0.8, 0.5, 0.3]), [[0.1, 0.6, 0.2]]);
    }

    #[test]
    fn the_alpha_cuts_the_fur_under_mask_and_thins_it_under_blend() {
        let mut m = mesh(
            vec![Vec2::ZERO, Vec2::ZERO, Vec2::ZERO],
            Some([1.0, 1.0, 1.0, 0.8]),
            false,
        );
        m.colors = Some(vec![[1.0, 1.0, 1.0, 1.0], [1.0, 1.0, 1.0, 0.5], [1.0; 4]]);
        assert_eq!(surface_alpha(&m), None, "opaque: the alpha governs nothing");
        m.alpha_mode = AlphaMode::Mask(0.5);
        assert_eq!(surface_alpha(&m), Some(vec![1.0, 0.0, 1.0]));
        m.alpha_mode = AlphaMode::Blend;
        let a = surface_alpha(&m).unwrap();
        assert!(
            (a[0] - 0.8).abs() < 1e-6 && (a[1] - 0.4).abs() < 1e-6,
            "{a:?}"
        );
    }

    #[test]
    fn factor_alone_fallback_and_override() {
        let m = mesh(vec![Vec2::ZERO], Some([0.1, 0.2, 0.3, 1.0]), false);
        assert_eq!(fur_colours(&m, None, [0.0; 3]), [[0.1, 0.2, 0.3]]);
        assert_eq!(
            fur_colours(&m, Some([1.0, 0.0, 0.0]), [0.0; 3]),
            [[1.0, 0.0, 0.0]]
        );
        let bare = mesh(vec![Vec2::ZERO], None, true);
        assert_eq!(fur_colours(&bare, None, [0.8, 0.5, 0.3]), [[0.8, 0.5, 0.3]]);
    }

    #[test]
    fn srgb_decoding_is_the_standard_curve() {
        assert_eq!(srgb_to_linear(0.0), 0.0);
        assert!((srgb_to_linear(1.0) - 1.0).abs() < 1e-6);
        assert!((srgb_to_linear(188.0 / 255.0) - 0.5).abs() < 0.005);
    }
}
