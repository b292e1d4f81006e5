//! Writing a [`BakedAsset`]: GLB (default) or `.gltf` + `.bin` + `.png`, each file written to a
//! temporary file beside its destination and renamed into place, so a reader never sees half a
//! file and a failed bake leaves nothing behind. Entry point: [`write`], which picks the kind by
//! extension and never writes over a file the bake read.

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

pub use crate::format::GLB_MAX_BYTES;

/// What a path's extension asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutputKind {
    /// `.glb`, or no extension.
    Glb,
    /// `.gltf` with `.bin`, `.png` (and `_base_colour.*`) beside it.
    Gltf,
}

impl OutputKind {
    pub fn of(path: &Path) -> Result<OutputKind> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("gltf") => Ok(OutputKind::Gltf),
            Some("glb") | None => Ok(OutputKind::Glb),
            Some(other) => Err(Error::Refused {
                path: path.into(),
                message: format!("unknown output type '.{other}' (use .glb or .gltf)"),
            }),
        }
    }
}

/// The files beside a `.gltf`, by the names its JSON gives them.
struct GltfFiles {
    bin: String,
    png: String,
    albedo_png: String,
    albedo_jpg: String,
}

impl GltfFiles {
    fn of(path: &Path) -> Result<GltfFiles> {
        let stem = path
            .file_stem()
            .and_then(|s| s.to_str())
            .ok_or_else(|| Error::Refused {
                path: path.into(),
                message: "output needs a UTF-8 file name".into(),
            })?;
        Ok(GltfFiles {
            bin: format!("{stem}.bin"),
            png: format!("{stem}.png"),
            albedo_png: format!("{stem}_base_colour.png"),
            albedo_jpg: format!("{stem}_base_colour.jpg"),
        })
    }
    fn albedo(&self, asset: &BakedAsset) -> &str {
        match asset
            .base_colour_texture
            .as_ref()
            .map(|t| t.mime_type.as_str())
        {
            Some("image/jpeg") => &self.albedo_jpg,
            _ => &self.albedo_png,
        }
    }
}

/// Every file a bake to `path` may write: the file itself and, for `.gltf`, its `.bin`,
/// `.png` and base colour texture. Refuses an unknown extension.
pub fn output_files(path: &Path) -> Result<Vec<PathBuf>> {
    let mut files = vec![path.to_path_buf()];
    if OutputKind::of(path)? == OutputKind::Gltf {
        let dir = path.parent().unwrap_or(Path::new(""));
        let names = GltfFiles::of(path)?;
        for name in [names.bin, names.png, names.albedo_png, names.albedo_jpg] {
            files.push(dir.join(name));
        }
    }
    Ok(files)
}

/// Refuse a bake to `output` that would write over one of `inputs`, whichever way the paths
/// are spelled.
pub fn refuse_overwriting_inputs(inputs: &[PathBuf], output: &Path) -> Result<()> {
    for out in output_files(output)? {
        for input in inputs {
            let same = match (input.canonicalize(), out.canonicalize()) {
                (Ok(a), Ok(b)) => a == b,
                _ => *input == out,
            };
            if same {
                return Err(Error::Refused {
                    path: out,
                    message: format!(
                        "the output path is the input {}; furbake never overwrites its input",
                        input.display()
                    ),
                });
            }
        }
    }
    Ok(())
}

/// Write `asset` to `path`: GLB or `.gltf` by the extension, creating the folder, never over a
/// file the bake read ([`BakedAsset::inputs`]). Returns every path written.
pub fn write(path: &Path, asset: &BakedAsset) -> Result<Vec<PathBuf>> {
    let kind = OutputKind::of(path)?;
    refuse_overwriting_inputs(&asset.inputs, path)?;
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|source| Error::Write {
            path: dir.into(),
            source,
        })?;
    }
    match kind {
        OutputKind::Glb => write_glb(asset, path).map(|()| vec![path.to_path_buf()]),
        OutputKind::Gltf => write_gltf(asset, path),
    }
}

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
    let names = GltfFiles::of(path)?;
    let (bin_name, png_name, albedo_name) = (&names.bin, &names.png, names.albedo(asset));
    let doc = document::document(
        asset,
        Storage::External {
            bin_uri: bin_name,
            png_uri: png_name,
            albedo_uri: albedo_name,
        },
    );
    let json = doc.to_vec_pretty().expect("glTF JSON serialises");
    let dir = path.parent().unwrap_or(Path::new(""));
    let (bin_path, png_path) = (dir.join(bin_name), dir.join(png_name));
    // The image lives in its own file, so the .bin stops before the image range.
    write_atomically_filled(&bin_path, asset.layout.image.offset, |bytes| {
        asset.write_bin(bytes)
    })?;
    write_atomically(&png_path, &asset.noise.to_png())?;
    let mut written = vec![path.to_path_buf(), bin_path, png_path];
    if let Some(t) = &asset.base_colour_texture {
        let albedo_path = dir.join(albedo_name);
        write_atomically(&albedo_path, &t.bytes)?;
        written.push(albedo_path);
    }
    write_atomically(path, &json)?;
    Ok(written)
}
