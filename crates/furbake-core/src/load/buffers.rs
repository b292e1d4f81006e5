//! A document's buffers for a reader of baked files, with the large views left on disk: the
//! reader names the views it will read one at a time (the vertex attributes and index lists),
//! and gets each through [`Buffers::view`], read from the file when it asks. Reading a large
//! file back then holds its decoded arrays and one view, not also the whole file (issue 14:
//! `furbake view` in about the file's size).
//!
//! The document and every buffer are checked as [`super::read_document`] checks them; a GLB
//! whose container does not read here is read whole by it, so its error is the one message.

use std::borrow::Cow;
use std::fs::File;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::document::{checked, parse, read_document};
use super::options::mib;
use super::uri;
use crate::error::{Error, Result};
use crate::format::GLB_MAX_BYTES;

/// Every buffer of a document at its declared length. The bytes of each view outside the
/// streamed set are in memory; a streamed view's bytes are read from disk by [`Buffers::view`]
/// (in [`Buffers::slices`] they are zero, unless another view shares them).
pub struct Buffers<'a> {
    data: Cow<'a, [Vec<u8>]>,
    /// By view index: where a streamed view lies in its file.
    on_disk: Vec<Option<DiskRange>>,
}

#[derive(Clone)]
struct DiskRange {
    file: Arc<File>,
    path: PathBuf,
    offset: u64,
    len: usize,
}

/// Where a buffer's bytes are, once its source is resolved and checked.
enum Source {
    Memory(Vec<u8>),
    /// `len` bytes of `file` from `offset`.
    Disk(DiskRange),
}

impl Buffers<'static> {
    /// Buffers already read whole.
    pub fn in_memory(data: Vec<Vec<u8>>) -> Buffers<'static> {
        Buffers {
            data: Cow::Owned(data),
            on_disk: Vec::new(),
        }
    }
}

impl<'a> Buffers<'a> {
    /// Buffers another loader read whole (Bevy's glTF loader hands its own).
    pub fn borrowed(data: &'a [Vec<u8>]) -> Buffers<'a> {
        Buffers {
            data: Cow::Borrowed(data),
            on_disk: Vec::new(),
        }
    }

    /// Every buffer, whole, for readers of views outside the streamed set (images, skins,
    /// animations) and for bounds checks.
    pub fn slices(&self) -> &[Vec<u8>] {
        &self.data
    }

    /// A view's bytes: borrowed when they are in memory, read from the file when the view is
    /// streamed (each call reads it again: a streamed view is read once).
    pub fn view(&self, view: &gltf::buffer::View) -> std::result::Result<Cow<'_, [u8]>, String> {
        let range = view.offset()..view.offset().saturating_add(view.length());
        let buffer_len = self.data.get(view.buffer().index()).map_or(0, Vec::len);
        if range.end > buffer_len {
            return Err(format!(
                "buffer view {} ({} bytes at offset {}) runs past the end of its buffer ({buffer_len} bytes)",
                view.index(),
                view.length(),
                view.offset()
            ));
        }
        match self.on_disk.get(view.index()).and_then(Option::as_ref) {
            None => Ok(Cow::Borrowed(&self.data[view.buffer().index()][range])),
            Some(d) => {
                let mut bytes = vec![0; d.len];
                read_at(&d.file, &mut bytes, d.offset)
                    .map_err(|e| format!("cannot read {}: {e}", d.path.display()))?;
                Ok(Cow::Owned(bytes))
            }
        }
    }
}

/// [`read_document`], with the views `streamed` picks (by index, from the parsed document)
/// left on disk when their buffer is the GLB's BIN chunk or an external file.
pub fn read_streamed(
    path: &Path,
    streamed: impl FnOnce(&gltf::Gltf) -> Vec<usize>,
) -> Result<(gltf::Gltf, Buffers<'static>)> {
    let bad = Error::gltf_in(path);
    let io = |source| Error::Io {
        path: path.into(),
        source,
    };
    let file = File::open(path).map_err(io)?;
    let file_len = file.metadata().map_err(io)?.len();
    let mut head = [0u8; 20];
    let is_glb = read_at(&file, &mut head, 0).is_ok() && head.starts_with(b"glTF");
    let (gltf, bin) = if is_glb {
        let Some(container) = glb_container(&file, &head, file_len) else {
            // Not a container this reads: the whole-file reader says what is wrong.
            let (gltf, buffers) = read_document(path)?;
            return Ok((gltf, Buffers::in_memory(buffers)));
        };
        let mut json = vec![0; container.json.len()];
        read_at(&file, &mut json, container.json.start as u64).map_err(io)?;
        if needs_twin(&json) {
            return whole(path);
        }
        let root: gltf::json::Root = gltf::json::deserialize::from_slice(&json)
            .map_err(|e| bad(gltf::Error::from(e).to_string()))?;
        let document = gltf::Document::from_json_without_validation(root);
        let gltf = gltf::Gltf {
            document: checked(document, true, path).map_err(bad)?,
            blob: None,
        };
        let file = Arc::new(file);
        let bin = container.bin.map(|r| DiskRange {
            file,
            path: path.into(),
            offset: r.start as u64,
            len: r.len(),
        });
        (gltf, bin)
    } else {
        // A .gltf: its JSON is small and read whole; its buffer files are what is large.
        drop(file);
        let bytes = std::fs::read(path).map_err(io)?;
        if needs_twin(&bytes) {
            return whole(path);
        }
        (parse(&bytes, path).map_err(bad)?, None)
    };
    let base = path.parent().unwrap_or(Path::new("."));
    let sources = resolve(&gltf, bin, base).map_err(bad)?;
    let streamed = streamed(&gltf);
    let buffers = load(&gltf, sources, &streamed).map_err(bad)?;
    Ok((gltf, buffers))
}

/// Whether a document's JSON has compressed or sparse data, which only the plain twin reads
/// (`super::plain`): such a file is read whole by [`read_document`]. Shipped files are small;
/// a baked file's own fur is never compressed this way.
fn needs_twin(json: &[u8]) -> bool {
    serde_json::from_slice::<serde_json::Value>(json).is_ok_and(|j| super::plain::needed(&j))
}

fn whole(path: &Path) -> Result<(gltf::Gltf, Buffers<'static>)> {
    let (gltf, buffers) = read_document(path)?;
    Ok((gltf, Buffers::in_memory(buffers)))
}

/// A GLB's JSON and BIN chunks as byte ranges of the file, when its header and chunk headers
/// are consistent with the file (`None` otherwise).
struct Container {
    json: Range<usize>,
    bin: Option<Range<usize>>,
}

fn glb_container(file: &File, head: &[u8; 20], file_len: u64) -> Option<Container> {
    let word = |b: &[u8]| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize;
    let (version, length) = (word(&head[4..8]), word(&head[8..12]));
    let (json_len, json_type) = (word(&head[12..16]), &head[16..20]);
    if version != 2 || length as u64 > file_len || json_type != b"JSON" {
        return None;
    }
    let json = 20..20usize.checked_add(json_len)?;
    if json.end > length {
        return None;
    }
    if json.end == length {
        return Some(Container { json, bin: None });
    }
    let mut chunk = [0u8; 8];
    read_at(file, &mut chunk, json.end as u64).ok()?;
    let start = json.end.checked_add(8)?;
    let bin = start..start.checked_add(word(&chunk[0..4]))?;
    if &chunk[4..8] != b"BIN\0" || bin.end > length {
        return None;
    }
    Some(Container {
        json,
        bin: Some(bin),
    })
}

/// Each buffer's source, checked as [`super::document::read_buffers`] checks it: the BIN chunk
/// for buffer 0 only, URIs resolved and confined to the file's folder, the declared length
/// present, the total within the GLB limit.
fn resolve(
    gltf: &gltf::Gltf,
    mut bin: Option<DiskRange>,
    base_dir: &Path,
) -> std::result::Result<Vec<Source>, String> {
    let mut out = Vec::new();
    let mut total = 0u64;
    for buffer in gltf.buffers() {
        let declared = buffer.length();
        total = total.saturating_add(declared as u64);
        if total > GLB_MAX_BYTES {
            return Err(format!(
                "the buffers declare {} MiB in all, over the limit of {} MiB",
                mib(total),
                GLB_MAX_BYTES >> 20
            ));
        }
        let index = buffer.index();
        let source = match buffer.source() {
            gltf::buffer::Source::Bin => Source::Disk(bin.take().ok_or_else(|| {
                if index == 0 {
                    format!("buffer {index} refers to the GLB BIN chunk, which is missing")
                } else {
                    format!(
                        "buffer {index} refers to the GLB BIN chunk, which only buffer 0 may use"
                    )
                }
            })?),
            gltf::buffer::Source::Uri(u) => {
                match uri::resolve(u, base_dir, false)
                    .map_err(|e| format!("buffer {index}: {e}"))?
                {
                    uri::Resolved::Data(d) => Source::Memory(d),
                    uri::Resolved::File(p) => {
                        uri::check_confined(&p, base_dir)
                            .map_err(|e| format!("buffer {index}: {e}"))?;
                        let cannot = |e: std::io::Error| {
                            format!("buffer {index}: cannot read {}: {e}", p.display())
                        };
                        let meta = std::fs::metadata(&p).map_err(cannot)?;
                        if !meta.is_file() {
                            return Err(format!(
                                "buffer {index}: {} is not a regular file (a folder, FIFO or device is never read)",
                                p.display()
                            ));
                        }
                        let file = File::open(&p).map_err(cannot)?;
                        Source::Disk(DiskRange {
                            file: Arc::new(file),
                            len: meta.len().min(declared as u64) as usize,
                            path: p,
                            offset: 0,
                        })
                    }
                }
            }
        };
        let held = match &source {
            Source::Memory(d) => d.len(),
            Source::Disk(d) => d.len,
        };
        if held < declared {
            return Err(format!(
                "buffer {index} declares {declared} bytes but holds {held}"
            ));
        }
        out.push(source);
    }
    Ok(out)
}

/// Reads every view outside `streamed` into its buffer (zeros elsewhere: the allocation's
/// untouched pages cost no memory), and records where each streamed view lies on disk.
fn load(
    gltf: &gltf::Gltf,
    sources: Vec<Source>,
    streamed: &[usize],
) -> std::result::Result<Buffers<'static>, String> {
    let mut on_disk = vec![None; gltf.views().len()];
    let mut data = Vec::with_capacity(sources.len());
    for (index, source) in sources.into_iter().enumerate() {
        let disk = match source {
            Source::Memory(bytes) => {
                data.push(bytes);
                continue;
            }
            Source::Disk(d) => d,
        };
        let mut bytes = vec![0u8; disk.len];
        let mut resident: Vec<Range<usize>> = Vec::new();
        for view in gltf.views().filter(|v| v.buffer().index() == index) {
            let range = view.offset()..view.offset().saturating_add(view.length());
            if range.end > disk.len {
                continue; // Refused by the accessor checks before anything reads it.
            }
            if streamed.contains(&view.index()) {
                on_disk[view.index()] = Some(DiskRange {
                    offset: disk.offset + range.start as u64,
                    len: range.len(),
                    ..disk.clone()
                });
            } else {
                resident.push(range);
            }
        }
        resident.sort_by_key(|r| r.start);
        let mut at = 0;
        for r in resident {
            let start = r.start.max(at);
            if start < r.end {
                read_at(
                    &disk.file,
                    &mut bytes[start..r.end],
                    disk.offset + start as u64,
                )
                .map_err(|e| format!("cannot read {}: {e}", disk.path.display()))?;
            }
            at = at.max(r.end);
        }
        data.push(bytes);
    }
    Ok(Buffers {
        data: Cow::Owned(data),
        on_disk,
    })
}

#[cfg(unix)]
fn read_at(file: &File, bytes: &mut [u8], offset: u64) -> std::io::Result<()> {
    use std::os::unix::fs::FileExt;
    file.read_exact_at(bytes, offset)
}

#[cfg(windows)]
fn read_at(file: &File, mut bytes: &mut [u8], mut offset: u64) -> std::io::Result<()> {
    use std::os::windows::fs::FileExt;
    while !bytes.is_empty() {
        let n = file.seek_read(bytes, offset)?;
        if n == 0 {
            return Err(std::io::ErrorKind::UnexpectedEof.into());
        }
        bytes = &mut bytes[n..];
        offset += n as u64;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pipeline::{self, Input};
    use crate::{params::Shells, BakeParams};

    fn demo_scene() -> crate::bake::scene::BakedScene {
        let params = BakeParams {
            shells: Shells::Fixed(4),
            fins: true,
            lods: true,
            ..BakeParams::default()
        };
        pipeline::run(Input::Demo, &params, &mut pipeline::Silent)
            .unwrap()
            .scene
    }

    /// Every view reads the same bytes as from the whole file, the streamed ones from disk
    /// (not loaded: zero in the buffer), the others from memory.
    fn check_views(path: &Path) {
        let (whole, whole_buffers) = read_document(path).unwrap();
        let everything_with_indices = |g: &gltf::Gltf| {
            g.accessors()
                .filter(|a| a.count() > 100)
                .filter_map(|a| a.view().map(|v| v.index()))
                .collect::<Vec<_>>()
        };
        let picked = everything_with_indices(&whole);
        assert!(!picked.is_empty());
        let (gltf, buffers) = read_streamed(path, everything_with_indices).unwrap();
        assert_eq!(gltf.views().len(), whole.views().len());
        for (a, b) in gltf.views().zip(whole.views()) {
            let expected = &whole_buffers[b.buffer().index()][b.offset()..b.offset() + b.length()];
            assert!(
                *buffers.view(&a).unwrap() == *expected,
                "view {}",
                a.index()
            );
            let in_memory = &buffers.slices()[a.buffer().index()][a.offset()..][..a.length()];
            if picked.contains(&a.index()) {
                assert!(
                    in_memory.iter().all(|&x| x == 0),
                    "view {} loaded",
                    a.index()
                );
            } else {
                assert!(in_memory == expected, "view {} not loaded", a.index());
            }
        }
    }

    #[test]
    fn a_glb_and_a_gltf_read_their_streamed_views_from_disk() {
        let dir = tempfile::tempdir().unwrap();
        let scene = demo_scene();
        let glb = dir.path().join("a.glb");
        crate::write::write_glb(&scene, &glb).unwrap();
        check_views(&glb);
        let gltf = dir.path().join("a.gltf");
        crate::write::write_gltf(&scene, &gltf).unwrap();
        check_views(&gltf);
    }

    #[test]
    fn a_broken_container_gets_the_whole_file_readers_error() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.glb");
        crate::write::write_glb(&demo_scene(), &path).unwrap();
        let mut bytes = std::fs::read(&path).unwrap();
        for cut in [bytes.len() - 100, 30, 16] {
            bytes.truncate(cut);
            std::fs::write(&path, &bytes).unwrap();
            let expected = read_document(&path).err().unwrap().to_string();
            let got = read_streamed(&path, |_| Vec::new())
                .err()
                .unwrap()
                .to_string();
            assert_eq!(got, expected, "cut at {cut}");
        }
        // A BIN chunk shorter than its buffer: refused, as the whole-file reader refuses it.
        crate::write::write_glb(&demo_scene(), &path).unwrap();
        let mut bytes = std::fs::read(&path).unwrap();
        let json_len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
        let bin_len_at = 20 + json_len;
        let bin_len = u32::from_le_bytes(bytes[bin_len_at..bin_len_at + 4].try_into().unwrap());
        bytes[bin_len_at..bin_len_at + 4].copy_from_slice(&(bin_len - 64).to_le_bytes());
        std::fs::write(&path, &bytes).unwrap();
        let streamed = read_streamed(&path, |_| Vec::new())
            .err()
            .unwrap()
            .to_string();
        assert!(streamed.contains("declares"), "{streamed}");
        assert!(read_document(&path).is_err());
    }
}
