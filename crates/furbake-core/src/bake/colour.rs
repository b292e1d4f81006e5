//! The fur's colour per base vertex (format version 2, "Colour"): the skin material's
//! `baseColorFactor` × its base colour texture sampled (bilinear, wrapping) at the vertex's UV,
//! in linear RGB; or `--fur-colour` for every vertex. Stock viewers see it through `COLOR_0`.

use crate::mesh::Mesh;
use crate::technique::srgb_to_linear;

/// A decoded base colour texture, linear RGB.
struct Linear {
    width: usize,
    height: usize,
    texels: Vec<[f32; 3]>,
}

impl Linear {
    fn decode(bytes: &[u8]) -> Option<Linear> {
        let image = image::load_from_memory(bytes).ok()?.to_rgb8();
        let (width, height) = (image.width() as usize, image.height() as usize);
        let lut: Vec<f32> = (0..=255u8)
            .map(|c| srgb_to_linear(c as f32 / 255.0))
            .collect();
        let texels = image
            .pixels()
            .map(|p| [lut[p[0] as usize], lut[p[1] as usize], lut[p[2] as usize]])
            .collect();
        Some(Linear {
            width,
            height,
            texels,
        })
    }
    /// Bilinear, REPEAT, texel centres at half-integers (as GPUs sample).
    fn sample(&self, u: f32, v: f32) -> [f32; 3] {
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

/// The fur colour of every vertex of `mesh`. Without a material the fur takes `fallback` (the
/// technique's default base colour); `fur_colour` (`--fur-colour`) overrides everything.
pub fn fur_colours(mesh: &Mesh, fur_colour: Option<[f32; 3]>, fallback: [f32; 3]) -> Vec<[f32; 3]> {
    let n = mesh.vertex_count();
    if let Some(c) = fur_colour {
        return vec![c; n];
    }
    let Some(factor) = mesh.base_colour_factor else {
        return vec![fallback; n];
    };
    let texture = mesh
        .base_colour_texture
        .as_ref()
        .zip(mesh.uvs.as_ref())
        .and_then(|(t, uvs)| Some((Linear::decode(&t.bytes)?, uvs)));
    match texture {
        Some((t, uvs)) => uvs
            .iter()
            .map(|uv| {
                let s = t.sample(uv.x, uv.y);
                [s[0] * factor[0], s[1] * factor[1], s[2] * factor[2]]
            })
            .collect(),
        None => vec![[factor[0], factor[1], factor[2]]; n],
    }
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
