//! The plugin's glTF loader: Bevy's own `GltfLoader`, fed the plain file when the file is one
//! that Bevy's glTF crate refuses but the plugin can read.
//!
//! - `EXT_meshopt_compression` / `KHR_meshopt_compression` (`furbake bake --compress`): decoded
//!   by the core (`furbake_core::load`) into the plain GLB it encodes. The
//!   fur keeps its by-vertex numbering; the plugin needs no order (the shader reads each
//!   vertex's layer from `TEXCOORD_1.x`, the index list draws the shells inner to outer, LODs are not
//!   switched and the fins are in the index list).
//! - `KHR_mesh_quantization` (`--quantize`): the loader hook reads the fur's quantised
//!   accessors itself (`load::fur_mesh`) and furbake keeps the skins as they came, so the
//!   extension leaves `extensionsRequired` (it stays in `extensionsUsed`) in the bytes Bevy
//!   parses: its validation runs on the rest.
//!
//! Registered after Bevy's loader for the same extensions (`glb`, `gltf`), so Bevy picks it for
//! every glTF path, labels included; every other file goes to Bevy's loader byte for byte.

use bevy::asset::io::Reader;
use bevy::asset::{AssetLoader, LoadContext};
use bevy::gltf::{Gltf, GltfLoader, GltfLoaderSettings};
use bevy::prelude::*;
use furbake_core::format::{glb_container, GLB_MAX_BYTES, KHR_MESH_QUANTIZATION};
use furbake_core::load::json_of;
use furbake_core::load::{decompress, is_compressed};
use std::borrow::Cow;

/// Bevy's glTF loader behind the plugin's decoding (see the module).
#[derive(TypePath)]
pub struct FurGltfLoader {
    pub gltf: GltfLoader,
}

/// A load the plugin refused, naming the asset.
#[derive(Debug)]
pub struct FurLoadError(pub String);

impl std::fmt::Display for FurLoadError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for FurLoadError {}

/// `bytes` as Bevy's loader may parse them: decompressed, `KHR_mesh_quantization` no longer
/// required. The same bytes, borrowed, when neither applies. `name` names the file in errors.
pub fn plain_bytes<'a>(bytes: &'a [u8], name: &str) -> Result<Cow<'a, [u8]>, FurLoadError> {
    let bytes = if is_compressed(bytes) {
        // External buffers would be the asset source's to read, not the file system's.
        decompress(bytes, name.as_ref(), None, GLB_MAX_BYTES)
            .map_err(|e| FurLoadError(e.to_string()))?
    } else {
        Cow::Borrowed(bytes)
    };
    let Ok(mut json) = json_of(&bytes) else {
        return Ok(bytes); // Bevy's loader says what is wrong.
    };
    let Some(required) = json
        .get_mut("extensionsRequired")
        .and_then(serde_json::Value::as_array_mut)
    else {
        return Ok(bytes);
    };
    let before = required.len();
    required.retain(|n| n.as_str() != Some(KHR_MESH_QUANTIZATION));
    if required.len() == before {
        return Ok(bytes);
    }
    if required.is_empty() {
        json.as_object_mut()
            .expect("json_of gives an object")
            .remove("extensionsRequired");
    }
    let text = serde_json::to_vec(&json).map_err(|e| FurLoadError(format!("{name}: {e}")))?;
    if !bytes.starts_with(b"glTF") {
        return Ok(Cow::Owned(text));
    }
    let bin = gltf::binary::Glb::from_slice(&bytes)
        .map_err(|e| FurLoadError(format!("{name}: GLB: {e}")))?
        .bin
        .map(Cow::into_owned);
    Ok(Cow::Owned(match bin {
        Some(bin) => glb_container(&text, bin),
        None => glb_without_bin(&text),
    }))
}

/// A GLB of a JSON chunk alone (a file whose buffers are all URIs).
fn glb_without_bin(json: &[u8]) -> Vec<u8> {
    let full = glb_container(json, Vec::new());
    // glb_container always writes a BIN chunk header (8 bytes, empty): drop it.
    let mut out = full[..full.len() - 8].to_vec();
    let total = out.len() as u32;
    out[8..12].copy_from_slice(&total.to_le_bytes());
    out
}

impl AssetLoader for FurGltfLoader {
    type Asset = Gltf;
    type Settings = GltfLoaderSettings;
    type Error = BevyError;

    async fn load(
        &self,
        reader: &mut dyn Reader,
        settings: &GltfLoaderSettings,
        load_context: &mut LoadContext<'_>,
    ) -> Result<Gltf, BevyError> {
        let mut bytes = Vec::new();
        reader.read_to_end(&mut bytes).await?;
        let name = load_context.path().to_string();
        let plain = plain_bytes(&bytes, &name)?;
        Ok(GltfLoader::load_gltf(&self.gltf, &plain, load_context, settings).await?)
    }

    fn extensions(&self) -> &[&str] {
        &["gltf", "glb"]
    }
}
