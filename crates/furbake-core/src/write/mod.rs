//! Writing a [`BakedScene`]: GLB (default) or `.gltf` with its `.bin`, its noise `.png` and
//! the input's image files beside it, every file written to a temporary file beside its
//! destination and renamed into place (a `.gltf` and its files as one group), so a reader
//! never sees half a file and a failed bake leaves nothing behind. Entry point: [`write`],
//! which picks the kind by extension and never writes over a file the bake read.

mod atomic;
pub(crate) mod document;

use std::path::{Path, PathBuf};

use crate::segments::{self, Segment};
use crate::{
    bake::scene::BakedScene,
    error::{Error, Result},
};
pub use atomic::{
    cleanup_and_exit, remove_stale_temp_files, write_atomically, write_atomically_segmented,
    write_group_atomically,
};
use document::{Piece, Plan, SideFile, Storage};

/// A GLB's bytes before the buffer (header, JSON chunk, BIN chunk header), and the GLB's
/// length; the buffer follows, zero-padded to that length.
fn glb_prefix(plan: &Plan) -> (Vec<u8>, usize) {
    let json = serde_json::to_vec(&plan.json).expect("glTF JSON serialises");
    let json_len = json.len().div_ceil(4) * 4;
    let bin_len = plan.buffer_len;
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

/// The buffer of `plan` as segments, `at` bytes into the file: every piece where the plan puts
/// it, the fur filled where it lives (the bytes between pieces are zero).
fn buffer_segments<'a>(plan: &'a Plan, scene: &'a BakedScene, at: usize) -> Vec<Segment<'a>> {
    let mut out = Vec::new();
    for &(offset, piece) in &plan.pieces {
        let at = at + offset;
        match piece {
            Piece::Buffer(i) => out.push(Segment::bytes(at, &scene.carried.buffers[i])),
            Piece::Image(i) => out.push(Segment::bytes(
                at,
                &scene.carried.images[i]
                    .as_ref()
                    .expect("the plan places only carried images")
                    .bytes,
            )),
            Piece::Fur(i) => match &scene.furs[i].asset.compression {
                Some(c) => out.push(Segment::bytes(at, &c.bytes)),
                None => out.extend(scene.furs[i].asset.segments(at)),
            },
            Piece::Morph(i, t) => {
                let target = &scene.furs[i].asset.morph_targets[t];
                let p: &[u8] = bytemuck::cast_slice(&target.positions);
                out.push(Segment::bytes(at, p));
                if let Some(n) = &target.normals {
                    out.push(Segment::bytes(at + p.len(), bytemuck::cast_slice(n)));
                }
            }
            Piece::Noise => out.push(Segment::bytes(at, &plan.noise_png)),
        }
    }
    // The plan's pieces are in buffer order; empty ones are no segment.
    out.retain(|s| s.len > 0);
    out
}

fn planned(scene: &BakedScene, storage: &Storage, path: &Path) -> Result<Plan> {
    document::plan(scene, storage).map_err(|message| Error::Refused {
        path: path.into(),
        message,
    })
}

/// The GLB bytes of a scene (in memory; [`write`] writes the same bytes to a file without
/// building them here).
pub fn glb_bytes(scene: &BakedScene) -> Vec<u8> {
    let plan = document::plan(scene, &Storage::Glb).expect("a baked scene lays out");
    let (mut out, total) = glb_prefix(&plan);
    let head = out.len();
    out.resize(total, 0);
    segments::fill_all(&buffer_segments(&plan, scene, head), &mut out);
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

/// A `.gltf` output's file stem (its name without the extension).
fn stem_of(path: &Path) -> Result<String> {
    path.file_stem()
        .and_then(|s| s.to_str())
        .map(String::from)
        .ok_or_else(|| Error::Refused {
            path: path.into(),
            message: "output needs a UTF-8 file name".into(),
        })
}

/// The files a bake to `path` writes whatever the input: the file itself and, for `.gltf`,
/// its `.bin` and noise `.png` (the input's image files are copied beside them too, as
/// `STEM_<index>_<name>`; [`write`] checks those once it knows them). Refuses an unknown
/// extension.
pub fn output_files(path: &Path) -> Result<Vec<PathBuf>> {
    let mut files = vec![path.to_path_buf()];
    if OutputKind::of(path)? == OutputKind::Gltf {
        let dir = path.parent().unwrap_or(Path::new(""));
        let stem = stem_of(path)?;
        for name in [format!("{stem}.bin"), format!("{stem}_noise.png")] {
            files.push(dir.join(name));
        }
    }
    Ok(files)
}

/// Refuse a bake to `output` that would write over one of `inputs`, whichever way the paths
/// are spelled.
pub fn refuse_overwriting_inputs(inputs: &[PathBuf], output: &Path) -> Result<()> {
    refuse_overwriting(inputs, &output_files(output)?)
}

fn refuse_overwriting(inputs: &[PathBuf], outputs: &[PathBuf]) -> Result<()> {
    for out in outputs.iter().cloned() {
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

/// Write `scene` to `path`: GLB or `.gltf` by the extension, creating the folder, never over a
/// file the bake read ([`BakedScene::inputs`]). Returns every path written.
pub fn write(path: &Path, scene: &BakedScene) -> Result<Vec<PathBuf>> {
    let kind = OutputKind::of(path)?;
    refuse_overwriting_inputs(&scene.inputs, path)?;
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|source| Error::Write {
            path: dir.into(),
            source,
        })?;
    }
    match kind {
        OutputKind::Glb => write_glb(scene, path).map(|()| vec![path.to_path_buf()]),
        OutputKind::Gltf => write_gltf(scene, path),
    }
}

pub fn write_glb(scene: &BakedScene, path: &Path) -> Result<()> {
    let plan = planned(scene, &Storage::Glb, path)?;
    let (prefix, total) = glb_prefix(&plan);
    if total as u64 > GLB_MAX_BYTES {
        return Err(Error::Refused {
            path: path.into(),
            message: format!(
                "a GLB holds at most 4 GiB; this bake is about {} MiB",
                total >> 20
            ),
        });
    }
    // The buffer is filled piece by piece into the output file, behind the prefix.
    let mut all = vec![Segment::bytes(0, &prefix)];
    all.extend(buffer_segments(&plan, scene, prefix.len()));
    write_atomically_segmented(path, total, &all)
}

/// A `.gltf` side file's bytes.
fn side_bytes<'a>(plan: &'a Plan, scene: &'a BakedScene, what: &SideFile) -> &'a [u8] {
    match what {
        SideFile::Noise => &plan.noise_png,
        SideFile::Image(i) => {
            &scene.carried.images[*i]
                .as_ref()
                .expect("the plan copies only carried images")
                .bytes
        }
    }
}

/// The bytes [`write`] would write for `scene` at `path`, in all, without writing anything:
/// the GLB, or a `.gltf`'s JSON, `.bin`, noise PNG and image copies (`--budget` sizes its
/// bakes by it). Refuses what [`write`] would refuse for its size or layout.
pub fn output_bytes(path: &Path, scene: &BakedScene) -> Result<u64> {
    match OutputKind::of(path)? {
        OutputKind::Glb => {
            let plan = planned(scene, &Storage::Glb, path)?;
            Ok(glb_prefix(&plan).1 as u64)
        }
        OutputKind::Gltf => {
            let storage = Storage::Gltf {
                stem: stem_of(path)?,
            };
            let plan = planned(scene, &storage, path)?;
            let side: usize = plan
                .side_files
                .iter()
                .map(|(_, what)| side_bytes(&plan, scene, what).len())
                .sum();
            let json = gltf_json(&plan).len();
            Ok((json + plan.buffer_len + side) as u64)
        }
    }
}

/// A `.gltf`'s JSON text.
fn gltf_json(plan: &Plan) -> Vec<u8> {
    serde_json::to_vec_pretty(&plan.json).expect("glTF JSON serialises")
}

/// `.gltf` with `STEM.bin`, `STEM_noise.png` and the input's image files beside it, written as
/// one group. Returns the paths written.
pub fn write_gltf(scene: &BakedScene, path: &Path) -> Result<Vec<PathBuf>> {
    let storage = Storage::Gltf {
        stem: stem_of(path)?,
    };
    let plan = planned(scene, &storage, path)?;
    let dir = path.parent().unwrap_or(Path::new(""));
    let bin_path = dir.join(
        plan.bin_name
            .as_deref()
            .expect("a .gltf plan names its .bin"),
    );
    let side: Vec<(PathBuf, &[u8])> = plan
        .side_files
        .iter()
        .map(|(name, what)| (dir.join(name), side_bytes(&plan, scene, what)))
        .collect();
    let mut written = vec![path.to_path_buf(), bin_path.clone()];
    written.extend(side.iter().map(|(p, _)| p.clone()));
    // Now that every name is known: none may be a file the bake read.
    refuse_overwriting(&scene.inputs, &written)?;
    let json = gltf_json(&plan);
    let mut group: Vec<(PathBuf, atomic::GroupWrite<'_>)> = vec![(
        bin_path,
        atomic::segmented(plan.buffer_len, buffer_segments(&plan, scene, 0)),
    )];
    for (p, bytes) in &side {
        group.push((p.clone(), atomic::bytes(bytes)));
    }
    group.push((path.to_path_buf(), atomic::bytes(&json)));
    write_group_atomically(group)?;
    Ok(written)
}
