//! OBJ loading through tobj: triangulated, single-indexed, every object merged. OBJ's V axis
//! points up, glTF's down: V is flipped so textures land where the artist painted them.
//! Materials (`mtllib`) are never opened.

use std::path::Path;

use glam::{Vec2, Vec3};

use super::options::{LoadOptions, Loaded};
use crate::{error::Error, error::Result, mesh::Mesh};

pub fn load_bytes(path: &Path, bytes: &[u8], options: &LoadOptions) -> Result<Loaded> {
    let bad = |message: String| Error::Obj {
        path: path.into(),
        message,
    };
    let load_options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ..Default::default()
    };
    check_face_indices(bytes).map_err(bad)?;
    // Materials are never read: furbake does not use them, and `mtllib` may name any path
    // (`../../etc/passwd`, a FIFO) that tobj's own loader would open.
    let mut reader = std::io::Cursor::new(bytes);
    let (models, _materials) = tobj::load_obj_buf(&mut reader, &load_options, |_| {
        Err(tobj::LoadError::OpenFileFailed)
    })
    .map_err(|e| {
        bad(match e {
            tobj::LoadError::ReadError => "cannot read it as text (not UTF-8?)".into(),
            e => e.to_string(),
        })
    })?;
    let mut warnings = Vec::new();
    let models: Vec<_> = match &options.mesh_name {
        Some(n) => {
            let picked: Vec<_> = models.iter().filter(|m| &m.name == n).collect();
            if picked.is_empty() {
                let names: Vec<_> = models.iter().map(|m| m.name.as_str()).collect();
                return Err(bad(format!(
                    "no object named '{n}' (objects: {})",
                    names.join(", ")
                )));
            }
            picked
        }
        None => models.iter().collect(),
    };
    let has_normals = models.iter().all(|m| !m.mesh.normals.is_empty());
    let has_uvs = models.iter().all(|m| !m.mesh.texcoords.is_empty());
    if !has_uvs && models.iter().any(|m| !m.mesh.texcoords.is_empty()) {
        warnings.push("some objects have no UVs: UVs are dropped for all".into());
    }
    let mut mesh = Mesh {
        name: models.first().map(|m| m.name.clone()).unwrap_or_default(),
        normals: has_normals.then(Vec::new),
        uvs: has_uvs.then(Vec::new),
        ..Mesh::default()
    };
    for model in models {
        let m = &model.mesh;
        let count = m.positions.len() / 3;
        if has_normals && m.normals.len() != count * 3 || has_uvs && m.texcoords.len() != count * 2
        {
            return Err(bad(format!(
                "object '{}': attribute counts do not match its positions",
                model.name
            )));
        }
        if mesh.positions.len() + count > u32::MAX as usize {
            return Err(bad(format!(
                "more than {} vertices, more than 32-bit indices address",
                u32::MAX
            )));
        }
        let offset = mesh.positions.len() as u32;
        if let Some(&i) = m.indices.iter().find(|&&i| i as usize >= count) {
            return Err(bad(format!(
                "object '{}': index {i} is out of range ({count} vertices)",
                model.name
            )));
        }
        mesh.indices.extend(m.indices.iter().map(|i| i + offset));
        mesh.positions.extend(
            m.positions
                .chunks_exact(3)
                .map(|p| Vec3::new(p[0], p[1], p[2])),
        );
        if let Some(n) = &mut mesh.normals {
            n.extend(
                m.normals
                    .chunks_exact(3)
                    .map(|p| Vec3::new(p[0], p[1], p[2]).normalize_or_zero()),
            );
        }
        if let Some(uv) = &mut mesh.uvs {
            uv.extend(
                m.texcoords
                    .chunks_exact(2)
                    .map(|t| Vec2::new(t[0], 1.0 - t[1])),
            );
        }
    }
    if mesh.positions.is_empty() {
        return Err(bad("no faces".into()));
    }
    if let Some(n) = &mesh.normals {
        let broken = n.iter().filter(|v| **v == Vec3::ZERO).count();
        if broken > 0 {
            warnings.push(format!(
                "{broken} of {} normals are zero or non-finite; normals are computed instead",
                n.len()
            ));
            mesh.normals = None;
        }
    }
    Ok(Loaded {
        mesh,
        carried: None,
        surfaces: Vec::new(),
        warnings,
        external_files: Vec::new(),
    })
}

/// tobj turns a face index of 0, or a relative one that reaches before the first element, into
/// a wrapped `usize`, then multiplies it unchecked (a panic in debug builds, a wrong element in
/// release; found by fuzzing). Every `f`/`l` index is checked here first, as tobj reads it:
/// relative indices against the elements read so far, absolute ones against the file's total.
fn check_face_indices(bytes: &[u8]) -> std::result::Result<(), String> {
    const KINDS: [&str; 3] = ["vertices", "texture coordinates", "normals"];
    let text = String::from_utf8_lossy(bytes);
    let kind_of = |word: Option<&str>| match word {
        Some("v") => Some(0),
        Some("vt") => Some(1),
        Some("vn") => Some(2),
        _ => None,
    };
    let mut total = [0usize; 3];
    for line in text.lines() {
        if let Some(k) = kind_of(line.split_whitespace().next()) {
            total[k] += 1;
        }
    }
    let mut seen = [0usize; 3];
    for (n, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        let first = words.next();
        if let Some(k) = kind_of(first) {
            seen[k] += 1;
            continue;
        }
        if !matches!(first, Some("f") | Some("l")) {
            continue;
        }
        for word in words {
            for (k, part) in word.split('/').enumerate().take(3) {
                // Anything that is not a number is tobj's own parse error.
                let Ok(x) = part.parse::<i64>() else {
                    continue;
                };
                let line = n + 1;
                if x == 0 {
                    return Err(format!(
                        "line {line}: face index 0 (OBJ indices start at 1)"
                    ));
                }
                if x < 0 && x.unsigned_abs() > seen[k] as u64 {
                    return Err(format!(
                        "line {line}: relative face index {x} reaches before the first of the {} {} read so far",
                        seen[k], KINDS[k]
                    ));
                }
                if x > 0 && x as u64 > total[k] as u64 {
                    return Err(format!(
                        "line {line}: face index {x} is out of range (the file has {} {})",
                        total[k], KINDS[k]
                    ));
                }
            }
        }
    }
    Ok(())
}
