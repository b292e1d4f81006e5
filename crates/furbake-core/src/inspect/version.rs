//! [`read_baked`]: which reader a baked file needs, by its `format_version`.

use std::path::Path;

use super::read::{mesh_extras, read_v1, BakedFile};
use crate::error::{Error, Result};
use crate::format::{Primitives, FORMAT_VERSION, FUR_VEC4_FORMAT_VERSION};

/// Read a baked file of format version 1, 2 or 3 into one merged view. A version-2 or -3 file's
/// vertex and index views are read from disk one at a time ([`streamed_views`]); the two differ
/// only in `_FUR`'s width (the reader takes either).
pub fn read_baked(path: &Path) -> Result<BakedFile> {
    let (gltf, buffers) = crate::load::buffers::read_streamed(path, streamed_views)?;
    let file_bytes = std::fs::metadata(path)
        .map_err(|source| Error::Io {
            path: path.into(),
            source,
        })?
        .len();
    let bad = Error::gltf_in(path);
    let mut furry = None;
    for mesh in gltf.meshes() {
        if let Some(extras) = mesh_extras(&mesh).map_err(bad)? {
            furry = Some((mesh, extras));
            break;
        }
    }
    let (mesh, extras) =
        furry.ok_or_else(|| bad("not a furbake file: no mesh has extras.furbake".into()))?;
    match extras.format_version {
        1 => read_v1(path, &gltf, &buffers, mesh, extras, file_bytes),
        FUR_VEC4_FORMAT_VERSION | FORMAT_VERSION => {
            super::read_v2::read(path, &gltf, &buffers, file_bytes)
        }
        v => Err(bad(format!(
            "furbake format version {v} (this build reads 1 to {FORMAT_VERSION})"
        ))),
    }
}

/// The views [`super::read_v2`] reads through `Buffers::view`: every triangle primitive's
/// attributes and indices, and the levels of detail's index lists. A view that a skin, an
/// animation or an image also reads stays in memory, for their readers. A version-1 file
/// streams nothing (its reader is the old one).
fn streamed_views(gltf: &gltf::Gltf) -> Vec<usize> {
    let version = gltf
        .meshes()
        .find_map(|m| mesh_extras(&m).ok().flatten())
        .map(|x| x.format_version);
    if !matches!(version, Some(FUR_VEC4_FORMAT_VERSION | FORMAT_VERSION)) {
        return Vec::new();
    }
    let view_of = |a: Option<gltf::Accessor>| a.and_then(|a| a.view()).map(|v| v.index());
    let mut streamed = Vec::new();
    for mesh in gltf.meshes() {
        for p in mesh.primitives() {
            streamed.extend(p.attributes().filter_map(|(_, a)| view_of(Some(a))));
            streamed.extend(view_of(p.indices()));
        }
        if let Ok(Some(extras)) = mesh_extras(&mesh) {
            if let Primitives::List(records) = extras.primitives {
                for lod in records.iter().flat_map(|r| &r.lods) {
                    streamed.extend(view_of(gltf.accessors().nth(lod.accessor as usize)));
                }
            }
        }
    }
    let mut kept = Vec::new();
    for skin in gltf.skins() {
        kept.extend(view_of(skin.inverse_bind_matrices()));
    }
    for animation in gltf.animations() {
        for sampler in animation.samplers() {
            kept.extend(view_of(Some(sampler.input())));
            kept.extend(view_of(Some(sampler.output())));
        }
    }
    kept.extend(gltf.images().filter_map(|i| match i.source() {
        gltf::image::Source::View { view, .. } => Some(view.index()),
        _ => None,
    }));
    streamed.sort_unstable();
    streamed.dedup();
    streamed.retain(|v| !kept.contains(v));
    streamed
}

#[cfg(test)]
mod tests {
    use std::path::PathBuf;

    /// What the `baked` fuzz target found (`tests/data/fuzz/`), with the message each must now
    /// give.
    const FINDINGS: [(&str, &str); 1] = [
        // A _FUR accessor shorter than POSITION: the merged arrays did not line up, and the
        // format rules indexed past the end.
        ("attribute_count.glb", "has 24 elements, POSITION has 48"),
    ];

    #[test]
    fn fuzz_findings_are_clear_errors_not_panics() {
        let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/fuzz");
        for (name, fragment) in FINDINGS {
            let path = dir.join(name);
            let message = match super::read_baked(&path) {
                Ok(f) => panic!("{name} reads, with {:?}", crate::inspect::check_baked(&f)),
                Err(e) => e.to_string(),
            };
            assert!(message.contains(fragment), "{name}: {message}");
            assert!(message.contains(name), "{name}: {message}");
        }
    }
}
