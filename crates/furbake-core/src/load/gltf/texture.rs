//! The skin material's base colour texture, which the fur's colour is sampled from (the image
//! itself is carried with the document).

use std::path::Path;

use crate::format::MAX_TEXTURE_SIZE;
use crate::load::options::read_external;
use crate::load::uri;
use crate::mesh::Texture;

/// Largest carried texture file.
const MAX_TEXTURE_BYTES: u64 = 256 << 20;

/// A primitive's base colour texture (PNG or JPEG), for the fur's colour. Only the header is
/// read here, to check the declared size. Anything odd is a warning, not an error: the fur
/// then takes the factor alone.
pub fn base_colour_texture(
    primitive: &gltf::Primitive,
    buffers: &[Vec<u8>],
    base_dir: &Path,
    allow_outside: bool,
    warnings: &mut Vec<String>,
) -> Option<Texture> {
    let info = primitive
        .material()
        .pbr_metallic_roughness()
        .base_color_texture()?;
    let image = info.texture().source();
    let label = format!("base colour image {}", image.index());
    if info.tex_coord() != 0 {
        warnings.push(format!(
            "{label} is read at TEXCOORD_{}: the fur takes the material's baseColorFactor only \
             (the skin keeps the texture)",
            info.tex_coord()
        ));
        return None;
    }
    let bytes = match image.source() {
        gltf::image::Source::View { view, .. } => {
            let data = buffers.get(view.buffer().index())?;
            data.get(view.offset()..view.offset().checked_add(view.length())?)?
                .to_vec()
        }
        gltf::image::Source::Uri { uri, .. } => match uri::resolve(uri, base_dir, allow_outside) {
            Ok(uri::Resolved::Data(d)) => d,
            Ok(uri::Resolved::File(p)) => {
                let read = if allow_outside {
                    Ok(())
                } else {
                    uri::check_confined(&p, base_dir)
                }
                .and_then(|()| read_external(&p, MAX_TEXTURE_BYTES));
                match read {
                    Ok(d) => d,
                    Err(e) => {
                        warnings.push(format!("{label}: {e}; the fur takes the material's baseColorFactor only (the skin keeps the image)"));
                        return None;
                    }
                }
            }
            Err(e) => {
                warnings.push(format!("{label}: {e}; the fur takes the material's baseColorFactor only (the skin keeps the image)"));
                return None;
            }
        },
    };
    let format = image::guess_format(&bytes).ok();
    let mime_type = match format {
        Some(image::ImageFormat::Png) => "image/png",
        Some(image::ImageFormat::Jpeg) => "image/jpeg",
        _ => {
            warnings.push(format!(
                "{label} is not a PNG or JPEG; the fur takes the material's baseColorFactor only (the skin keeps the image)"
            ));
            return None;
        }
    };
    let size = {
        // Only the header is read: no pixel memory, so no limit applies.
        let mut reader = image::ImageReader::with_format(std::io::Cursor::new(&bytes), format?);
        reader.no_limits();
        reader.into_dimensions()
    };
    match size {
        Ok((w, h)) if w > 0 && h > 0 && w <= MAX_TEXTURE_SIZE && h <= MAX_TEXTURE_SIZE => {
            Some(Texture {
                bytes,
                mime_type: mime_type.into(),
                width: w,
                height: h,
            })
        }
        Ok((w, h)) => {
            warnings.push(format!("{label} is {w}x{h}, over {MAX_TEXTURE_SIZE} px a side; the fur takes the material's baseColorFactor only (the skin keeps the image)"));
            None
        }
        Err(e) => {
            warnings.push(format!(
                "{label}: unreadable header ({e}); the fur takes the material's baseColorFactor only (the skin keeps the image)"
            ));
            None
        }
    }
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
        let (gltf, buffers) = parsed(json);
        let p = gltf.meshes().next().unwrap().primitives().next().unwrap();
        let mut warnings = Vec::new();
        let t = base_colour_texture(
            &p,
            &buffers,
            Path::new("/nonexistent"),
            false,
            &mut warnings,
        );
        (t, warnings)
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
        assert!(warnings[0].contains("is not a PNG or JPEG"), "{warnings:?}");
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
}
