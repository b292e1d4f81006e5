//! Writing a [`BakedAsset`]: GLB (default) or `.gltf` + `.bin` + `.png`, each file written to a
//! temporary file beside its destination and renamed into place, so a reader never sees half a
//! file and a failed bake leaves nothing behind.

mod atomic;
pub mod document;

use std::path::{Path, PathBuf};

use crate::{
    bake::BakedAsset,
    error::{Error, Result},
};
pub use atomic::{
    cleanup_and_exit, remove_stale_temp_files, write_atomically, write_atomically_filled,
};
use document::Storage;

/// A GLB's bytes before the buffer (header, JSON chunk, BIN chunk header), and the GLB's
/// length; the buffer follows, zero-padded to that length.
fn glb_prefix(asset: &BakedAsset) -> (Vec<u8>, usize) {
    let json = document::document(asset, Storage::Glb)
        .to_vec()
        .expect("glTF JSON serialises");
    let json_len = json.len().div_ceil(4) * 4;
    let bin_len = asset.layout.total.div_ceil(4) * 4;
    let total = 12 + 8 + json_len + 8 + bin_len;
    let mut out = Vec::with_capacity(20 + json_len + 8);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json_len as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json);
    out.resize(20 + json_len, b' ');
    out.extend_from_slice(&(bin_len as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    (out, total)
}

/// The GLB bytes of an asset (in memory; [`write_glb`] writes the same bytes to a file without
/// building them here).
pub fn glb_bytes(asset: &BakedAsset) -> Vec<u8> {
    let (mut out, total) = glb_prefix(asset);
    out.extend_from_slice(asset.bin());
    out.resize(total, 0);
    out
}

/// Largest GLB: its header stores the length as `u32`.
pub const GLB_MAX_BYTES: u64 = u32::MAX as u64;

pub fn write_glb(asset: &BakedAsset, path: &Path) -> Result<()> {
    let estimate = asset.layout.total as u64 + 64 * 1024;
    if estimate > GLB_MAX_BYTES {
        return Err(Error::Refused {
            path: path.into(),
            message: format!(
                "a GLB holds at most 4 GiB; this bake is about {} MiB",
                estimate >> 20
            ),
        });
    }
    let (prefix, total) = glb_prefix(asset);
    // The buffer is filled straight into the output file, behind the prefix.
    write_atomically_filled(path, total, |bytes| {
        let (head, bin) = bytes.split_at_mut(prefix.len());
        head.copy_from_slice(&prefix);
        asset.write_bin(&mut bin[..asset.layout.total]);
    })
}

/// `.gltf` with `NAME.bin`, `NAME.png` (and `NAME_base_colour.*`) beside it. Returns the
/// paths written.
pub fn write_gltf(asset: &BakedAsset, path: &Path) -> Result<Vec<PathBuf>> {
    let stem = path
        .file_stem()
        .and_then(|s| s.to_str())
        .ok_or_else(|| Error::Refused {
            path: path.into(),
            message: "output needs a UTF-8 file name".into(),
        })?;
    let (bin_name, png_name) = (format!("{stem}.bin"), format!("{stem}.png"));
    let albedo_name = match asset
        .base_colour_texture
        .as_ref()
        .map(|t| t.mime_type.as_str())
    {
        Some("image/jpeg") => format!("{stem}_base_colour.jpg"),
        _ => format!("{stem}_base_colour.png"),
    };
    let doc = document::document(
        asset,
        Storage::External {
            bin_uri: &bin_name,
            png_uri: &png_name,
            albedo_uri: &albedo_name,
        },
    );
    let json = doc.to_vec_pretty().expect("glTF JSON serialises");
    let dir = path.parent().unwrap_or(Path::new(""));
    let (bin_path, png_path) = (dir.join(&bin_name), dir.join(&png_name));
    // The image lives in its own file, so the .bin stops before the image range.
    write_atomically_filled(&bin_path, asset.layout.image.offset, |bytes| {
        asset.write_bin(bytes)
    })?;
    write_atomically(&png_path, &asset.noise.to_png())?;
    let mut written = vec![path.to_path_buf(), bin_path, png_path];
    if let Some(t) = &asset.base_colour_texture {
        let albedo_path = dir.join(&albedo_name);
        write_atomically(&albedo_path, &t.bytes)?;
        written.push(albedo_path);
    }
    write_atomically(path, &json)?;
    Ok(written)
}
