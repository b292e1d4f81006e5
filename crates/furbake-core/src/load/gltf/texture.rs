//! The skin material's base colour texture, which the fur's colour is sampled from (the image
//! itself is carried with the document), and where it is sampled (`texCoord`,
//! `KHR_texture_transform`).

use std::path::Path;

use crate::format::MAX_TEXTURE_SIZE;
use crate::load::options::read_external;
use crate::load::uri;
use crate::mesh::Texture;

/// Largest carried texture file.
const MAX_TEXTURE_BYTES: u64 = 256 << 20;

/// Where a base colour texture is sampled: its `texCoord` set (the `KHR_texture_transform`'s
/// own where it names one) and the transform, `uv' = offset + R(rotation) * (scale * uv)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sampling {
    pub tex_coord: u32,
    /// `[[a, b, c], [d, e, f]]`: `u' = a u + b v + c`, `v' = d u + e v + f`.
    pub transform: [[f32; 3]; 2],
}

impl Sampling {
    pub fn apply(&self, uv: glam::Vec2) -> glam::Vec2 {
        let [a, b] = self.transform;
        glam::Vec2::new(
            a[0] * uv.x + a[1] * uv.y + a[2],
            b[0] * uv.x + b[1] * uv.y + b[2],
        )
    }
    pub fn is_identity(&self) -> bool {
        self.transform == [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]
    }
}

/// The sampling of a texture reference (KHR_texture_transform: `T * R * S`, the rotation
/// counter-clockwise in UV space).
pub(crate) fn sampling(info: &gltf::texture::Info) -> Sampling {
    let Some(t) = info.texture_transform() else {
        return Sampling {
            tex_coord: info.tex_coord(),
            transform: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        };
    };
    let ([ox, oy], r, [sx, sy]) = (t.offset(), t.rotation(), t.scale());
    let (sin, cos) = r.sin_cos();
    Sampling {
        tex_coord: t.tex_coord().unwrap_or(info.tex_coord()),
        transform: [[cos * sx, sin * sy, ox], [-sin * sx, cos * sy, oy]],
    }
}

/// A texture's `source` image, `None` when only an image extension names one. Without the
/// `empty-textures` feature gltf refuses such a texture as it parses, so every one has it.
pub(crate) fn texture_image<'a>(texture: &gltf::Texture<'a>) -> Option<gltf::Image<'a>> {
    #[cfg(feature = "empty-textures")]
    {
        texture.source()
    }
    #[cfg(not(feature = "empty-textures"))]
    {
        Some(texture.source())
    }
}

/// A texture's candidate images, in the order they are tried: its `source` (the PNG or JPEG a
/// file with an image extension keeps as fallback), then `EXT_texture_webp`'s, then
/// `KHR_texture_basisu`'s (from the document's JSON: the gltf crate does not read them).
fn candidates(texture: &gltf::Texture, json: &serde_json::Value) -> Vec<usize> {
    let mut out: Vec<usize> = texture_image(texture)
        .map(|i| i.index())
        .into_iter()
        .collect();
    let ext = &json["textures"][texture.index()]["extensions"];
    for name in ["EXT_texture_webp", "KHR_texture_basisu"] {
        if let Some(i) = ext[name]["source"].as_u64() {
            out.push(i as usize);
        }
    }
    out.dedup();
    out
}

/// `images[3] (name.ktx2)`: an image as the warnings name it.
fn image_label(image: &gltf::Image) -> String {
    let name = image.name().map(str::to_string).or(match image.source() {
        gltf::image::Source::Uri { uri, .. } if !uri.starts_with("data:") => {
            Some(uri.rsplit('/').next().unwrap_or(uri).to_string())
        }
        gltf::image::Source::View { mime_type, .. } => Some(mime_type.to_string()),
        gltf::image::Source::Uri { mime_type, .. } => mime_type.map(str::to_string),
    });
    match name {
        Some(n) => format!("images[{}] ({n})", image.index()),
        None => format!("images[{}]", image.index()),
    }
}

/// An image's bytes, or why they cannot be read.
fn image_bytes(
    image: &gltf::Image,
    buffers: &[Vec<u8>],
    base_dir: &Path,
    allow_outside: bool,
) -> Result<Vec<u8>, String> {
    match image.source() {
        gltf::image::Source::View { view, .. } => buffers
            .get(view.buffer().index())
            .and_then(|data| data.get(view.offset()..view.offset().checked_add(view.length())?))
            .map(<[u8]>::to_vec)
            .ok_or_else(|| "its buffer view is out of range".to_string()),
        gltf::image::Source::Uri { uri, .. } => match uri::resolve(uri, base_dir, allow_outside)? {
            uri::Resolved::Data(d) => Ok(d),
            uri::Resolved::File(p) => {
                if !allow_outside {
                    uri::check_confined(&p, base_dir)?;
                }
                read_external(&p, MAX_TEXTURE_BYTES).map_err(|e| e.to_string())
            }
        },
    }
}

/// A primitive's base colour texture (PNG, JPEG, WebP or uncompressed KTX2:
/// `crate::colour_image`), for the fur's colour, with where it is sampled. Only the header is
/// read here, to check the declared size. Anything odd is a warning naming the image, never an
/// error: the fur then takes the factor alone (the skin keeps its texture).
pub fn base_colour_texture(
    primitive: &gltf::Primitive,
    document: &gltf::Document,
    json: &serde_json::Value,
    buffers: &[Vec<u8>],
    base_dir: &Path,
    allow_outside: bool,
    warnings: &mut Vec<String>,
) -> Option<(Texture, Sampling)> {
    let info = primitive
        .material()
        .pbr_metallic_roughness()
        .base_color_texture()?;
    let texture = info.texture();
    let images: Vec<gltf::Image> = candidates(&texture, json)
        .into_iter()
        .filter_map(|i| document.images().nth(i))
        .collect();
    let fallback = "the fur takes the material's baseColorFactor only (the skin keeps the image)";
    if images.is_empty() {
        warnings.push(format!(
            "base colour texture {} has no image furbake reads; {fallback}",
            texture.index()
        ));
        return None;
    }
    let mut why = Vec::new();
    for image in &images {
        let label = image_label(image);
        let checked = image_bytes(image, buffers, base_dir, allow_outside).and_then(|bytes| {
            let encoding = crate::colour_image::Encoding::of(&bytes)
                .ok_or_else(|| format!("is not {}", crate::colour_image::ACCEPTED))?;
            let (w, h) = crate::colour_image::decodable_dimensions(&bytes)?;
            if w == 0 || h == 0 || w > MAX_TEXTURE_SIZE || h > MAX_TEXTURE_SIZE {
                return Err(format!("is {w}x{h}, over {MAX_TEXTURE_SIZE} px a side"));
            }
            Ok(Texture {
                bytes,
                mime_type: encoding.mime_type().into(),
                width: w,
                height: h,
            })
        });
        match checked {
            Ok(t) => {
                // A fallback image was used: say which one could not be.
                for w in why {
                    warnings.push(format!("{w}; the fur is coloured from {label} instead"));
                }
                return Some((t, sampling(&info)));
            }
            Err(e) => why.push(format!("base colour image {label}: {e}")),
        }
    }
    for w in why {
        warnings.push(format!("{w}; {fallback}"));
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::load::document::tests::{parsed, triangle_scene};

    /// The triangle with a material whose base colour image is the data URI `uri`.
    fn with_image(uri: &str) -> String {
        triangle_scene("")
            .replace("\"indices\": 1", "\"indices\": 1, \"material\": 0")
            .replace(
                "\"scene\": 0,",
                &format!(
                    r#""scene": 0, "materials": [{{"pbrMetallicRoughness": {{"baseColorTexture": {{"index": 0}}}}}}],
                    "textures": [{{"source": 0}}], "images": [{{"uri": "{uri}"}}],"#
                ),
            )
    }

    fn texture_of(json: &str) -> (Option<Texture>, Vec<String>) {
        let (t, warnings) = sampled_texture(json);
        (t.map(|(t, _)| t), warnings)
    }

    #[test]
    fn a_png_is_carried_byte_for_byte_with_its_size() {
        let mut png = Vec::new();
        image::RgbaImage::new(3, 2)
            .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
            .unwrap();
        let uri = format!("data:image/png;base64,{}", base64::encode(&png));
        let (t, warnings) = texture_of(&with_image(&uri));
        let t = t.expect("carried");
        assert_eq!(
            (t.width, t.height, t.mime_type.as_str()),
            (3, 2, "image/png")
        );
        assert_eq!(t.bytes, png);
        assert!(warnings.is_empty());
    }

    #[test]
    fn anything_else_is_dropped_with_a_warning() {
        let uri = format!("data:image/png;base64,{}", base64::encode(b"not an image"));
        let (t, warnings) = texture_of(&with_image(&uri));
        assert!(t.is_none());
        assert!(
            warnings[0].contains("images[0]") && warnings[0].contains("is not a PNG, JPEG"),
            "{warnings:?}"
        );
        // A file outside the folder is never read.
        let (t, warnings) = texture_of(&with_image("../outside.png"));
        assert!(
            t.is_none()
                && warnings[0].contains(
                    "the fur takes the material's baseColorFactor only (the skin keeps the image)"
                ),
            "{warnings:?}"
        );
        // No material, no texture, no warning.
        let (t, warnings) = texture_of(&triangle_scene(""));
        assert!(t.is_none() && warnings.is_empty());
    }

    /// The triangle whose texture's only image is `uri`, through the image extension `ext`.
    fn with_extension_image(ext: &str, uri: &str, name: &str) -> String {
        triangle_scene("")
            .replace("\"indices\": 1", "\"indices\": 1, \"material\": 0")
            .replace(
                "\"scene\": 0,",
                &format!(
                    r#""scene": 0, "extensionsUsed": ["{ext}"], "extensionsRequired": ["{ext}"],
                    "materials": [{{"pbrMetallicRoughness": {{"baseColorTexture": {{"index": 0,
                        "extensions": {{"KHR_texture_transform": {{"offset": [0.5, 0.25],
                        "rotation": 1.5707964, "scale": [2.0, 3.0], "texCoord": 1}}}}}}}}}}],
                    "textures": [{{"extensions": {{"{ext}": {{"source": 0}}}}}}],
                    "images": [{{"uri": "{uri}", "name": "{name}"}}],"#
                ),
            )
    }

    fn sampled_texture(json: &str) -> (Option<(Texture, Sampling)>, Vec<String>) {
        let (gltf, buffers) = parsed(json);
        let p = gltf.meshes().next().unwrap().primitives().next().unwrap();
        let json: serde_json::Value = serde_json::from_str(json).unwrap();
        let mut warnings = Vec::new();
        let t = base_colour_texture(
            &p,
            &gltf,
            &json,
            &buffers,
            Path::new("/nonexistent"),
            false,
            &mut warnings,
        );
        (t, warnings)
    }

    #[test]
    fn a_webp_only_texture_is_read_with_its_transform() {
        let img = image::RgbaImage::from_pixel(4, 2, image::Rgba([10, 200, 30, 255]));
        let mut webp = Vec::new();
        img.write_to(
            &mut std::io::Cursor::new(&mut webp),
            image::ImageFormat::WebP,
        )
        .unwrap();
        let uri = format!("data:image/webp;base64,{}", base64::encode(&webp));
        let (t, warnings) = sampled_texture(&with_extension_image("EXT_texture_webp", &uri, "w"));
        let (t, s) = t.expect("the WebP is read");
        assert!(warnings.is_empty(), "{warnings:?}");
        assert_eq!(
            (t.mime_type.as_str(), t.width, t.height),
            ("image/webp", 4, 2)
        );
        // The extension's texCoord wins; T * R(90°) * S maps (1, 0) to (0.5, 0.25 - 2).
        assert_eq!(s.tex_coord, 1);
        let uv = s.apply(glam::Vec2::new(1.0, 0.0));
        assert!((uv - glam::Vec2::new(0.5, -1.75)).length() < 1e-5, "{uv}");
        let uv = s.apply(glam::Vec2::new(0.0, 1.0));
        assert!((uv - glam::Vec2::new(3.5, 0.25)).length() < 1e-5, "{uv}");
    }

    #[test]
    fn a_basis_ktx2_is_named_in_a_warning_and_the_file_still_loads() {
        let px = [128u8; 16];
        // Format 0: how Basis Universal UASTC is stored; not transcoded.
        let ktx2 = crate::colour_image::ktx2_rgba8_for_tests(2, 2, &px, 0);
        let uri = format!("data:image/ktx2;base64,{}", base64::encode(&ktx2));
        let json = with_extension_image("KHR_texture_basisu", &uri, "skin.ktx2");
        let (t, warnings) = sampled_texture(&json);
        assert!(t.is_none());
        assert!(
            warnings.len() == 1
                && warnings[0].contains("images[0] (skin.ktx2)")
                && warnings[0].contains("Basis Universal")
                && warnings[0].contains("baseColorFactor only"),
            "{warnings:?}"
        );
        // An uncompressed KTX2 is read.
        let ktx2 = crate::colour_image::ktx2_rgba8_for_tests(2, 2, &px, 43);
        let uri = format!("data:image/ktx2;base64,{}", base64::encode(&ktx2));
        let (t, warnings) =
            sampled_texture(&with_extension_image("KHR_texture_basisu", &uri, "a.ktx2"));
        assert_eq!(t.expect("read").0.mime_type, "image/ktx2");
        assert!(warnings.is_empty(), "{warnings:?}");
    }
}
