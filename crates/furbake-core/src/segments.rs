//! A file's bytes as independent segments, each produced into whatever bytes it is given: the
//! in-memory fill ([`fill_all`]) and the file writer ([`write_all`]) run the same segments, so
//! both give the same bytes.
//!
//! The writer fills consecutive segments into small buffers (a few MiB, so they stay in
//! cache) on every core but one, and one thread writes each with one positioned write: every byte of the
//! output is written once into the page cache, as a plain copy of a file does, and no buffer the
//! size of the output exists. (A mapping of the file costs more here: every page is zeroed by
//! the kernel before the fill writes it.) Large input bytes are written straight from where
//! they are.

use std::collections::BTreeMap;
use std::fs::File;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{mpsc, Mutex};

use rayon::prelude::*;

/// Target size of one write; segments are split by their producers to at most about this.
pub const BATCH_BYTES: usize = 4 << 20;

/// One range of a file: its bytes, or how to fill them.
pub struct Segment<'a> {
    pub offset: usize,
    pub len: usize,
    source: Source<'a>,
}

type FillFn<'a> = Box<dyn Fn(&mut [u8]) + Send + Sync + 'a>;

enum Source<'a> {
    Bytes(&'a [u8]),
    /// Writes every byte of the (4-aligned) slice it gets, `len` long.
    Fill(FillFn<'a>),
}

impl<'a> Segment<'a> {
    /// These bytes at `offset`.
    pub fn bytes(offset: usize, bytes: &'a [u8]) -> Segment<'a> {
        Segment {
            offset,
            len: bytes.len(),
            source: Source::Bytes(bytes),
        }
    }

    /// `len` bytes at `offset` that `fill` writes, every one of them, into the slice it gets
    /// (4-aligned when `offset` is).
    pub fn filled(
        offset: usize,
        len: usize,
        fill: impl Fn(&mut [u8]) + Send + Sync + 'a,
    ) -> Segment<'a> {
        Segment {
            offset,
            len,
            source: Source::Fill(Box::new(fill)),
        }
    }

    /// The same segment `by` bytes further on.
    pub fn shifted(mut self, by: usize) -> Segment<'a> {
        self.offset += by;
        self
    }

    fn end(&self) -> usize {
        self.offset + self.len
    }

    fn produce(&self, out: &mut [u8]) {
        debug_assert_eq!(out.len(), self.len);
        match &self.source {
            Source::Bytes(b) => out.copy_from_slice(b),
            Source::Fill(f) => f(out),
        }
    }
}

/// Fill `out` (zero, 4-aligned) with `segments` (ascending, not overlapping, inside `out`), in
/// parallel. The bytes between segments stay as they are.
pub fn fill_all(segments: &[Segment<'_>], out: &mut [u8]) {
    let mut pieces = Vec::with_capacity(segments.len());
    let mut rest = out;
    let mut consumed = 0;
    for s in segments {
        let (_, tail) = rest.split_at_mut(s.offset - consumed);
        let (piece, tail) = tail.split_at_mut(s.len);
        pieces.push((s, piece));
        rest = tail;
        consumed = s.end();
    }
    pieces
        .into_par_iter()
        .for_each(|(s, piece)| s.produce(piece));
}

/// A run of the file written by one write: `segments[first..last]` filled into a buffer
/// covering `start..end` (the bytes between them zero), or one large byte segment written from
/// where it is.
struct Batch {
    start: usize,
    end: usize,
    first: usize,
    last: usize,
    direct: bool,
}

/// Cut `0..len` into batches, in order, with no gap.
fn batches(segments: &[Segment<'_>], len: usize) -> Vec<Batch> {
    let mut out = Vec::new();
    let mut cursor = 0;
    let mut i = 0;
    let is_direct = |s: &Segment| matches!(s.source, Source::Bytes(_)) && s.len >= BATCH_BYTES;
    while i < segments.len() {
        let s = &segments[i];
        assert!(s.offset >= cursor && s.end() <= len, "segments overlap");
        if is_direct(s) {
            if s.offset > cursor {
                out.push(Batch {
                    start: cursor,
                    end: s.offset,
                    first: i,
                    last: i,
                    direct: false,
                });
            }
            out.push(Batch {
                start: s.offset,
                end: s.end(),
                first: i,
                last: i + 1,
                direct: true,
            });
            cursor = s.end();
            i += 1;
            continue;
        }
        let first = i;
        i += 1;
        while i < segments.len()
            && !is_direct(&segments[i])
            && segments[i].end() - cursor <= BATCH_BYTES
        {
            i += 1;
        }
        // Up to the next segment, so the zero bytes between batches are written too.
        let end = segments.get(i).map_or(len, |s| s.offset);
        out.push(Batch {
            start: cursor,
            end,
            first,
            last: i,
            direct: false,
        });
        cursor = end;
    }
    if cursor < len {
        out.push(Batch {
            start: cursor,
            end: len,
            first: segments.len(),
            last: segments.len(),
            direct: false,
        });
    }
    out
}

/// Write a file of `len` bytes made of `segments` (ascending, not overlapping; the bytes
/// between them zero) into `file` (empty), each byte once. The batches are filled in parallel
/// and written by this thread alone, in file order: a filesystem lets one buffered writer into a
/// file at a time (ext4's and XFS's inode lock), so a second writer would only wait, spinning,
/// where it could be filling.
pub fn write_all(file: &File, len: usize, segments: &[Segment<'_>]) -> std::io::Result<()> {
    let batches = batches(segments, len);
    if batches.is_empty() {
        return Ok(());
    }
    let fillers = rayon::current_num_threads()
        .saturating_sub(1)
        .clamp(1, batches.len());
    // Buffers in flight: each filler holds one while it fills, the writer one while it writes,
    // and a few wait in between. A filler takes its buffer before its batch, so the lowest
    // batch not yet written always has one and the writer never waits for ever.
    let (pool_tx, pool_rx) = mpsc::sync_channel::<Vec<u32>>(2 * fillers + 2);
    for _ in 0..2 * fillers + 2 {
        pool_tx.send(Vec::new()).expect("the pool is open");
    }
    let pool_rx = Mutex::new(pool_rx);
    let (filled_tx, filled_rx) = mpsc::channel::<(usize, Vec<u32>)>();
    let next = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    std::thread::scope(|scope| {
        for _ in 0..fillers {
            let filled_tx = filled_tx.clone();
            let (pool_rx, next, stop, batches) = (&pool_rx, &next, &stop, &batches);
            scope.spawn(move || loop {
                let Some(mut words) = pool_rx.lock().ok().and_then(|rx| rx.recv().ok()) else {
                    return;
                };
                let b = next.fetch_add(1, Ordering::Relaxed);
                if b >= batches.len() || stop.load(Ordering::Relaxed) {
                    return;
                }
                let batch = &batches[b];
                // A fill that panics stops the write and still hands its batch on, so the
                // writer is not left waiting for it; the scope then re-raises the panic.
                let filled = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                    if !batch.direct {
                        fill_batch(batch, segments, &mut words);
                    }
                }));
                if filled.is_err() {
                    stop.store(true, Ordering::Relaxed);
                }
                let sent = filled_tx.send((b, words));
                if let Err(panic) = filled {
                    std::panic::resume_unwind(panic);
                }
                if sent.is_err() {
                    return;
                }
            });
        }
        drop(filled_tx);
        // The writer: batches as they come, written in order.
        let mut waiting: BTreeMap<usize, Vec<u32>> = BTreeMap::new();
        let mut to_write = 0;
        let mut result = Ok(());
        for (b, words) in filled_rx {
            waiting.insert(b, words);
            while let Some(words) = waiting.remove(&to_write) {
                let batch = &batches[to_write];
                if result.is_ok() && !stop.load(Ordering::Relaxed) {
                    result = if batch.direct {
                        match &segments[batch.first].source {
                            Source::Bytes(bytes) => write_at(file, bytes, batch.start),
                            Source::Fill(_) => {
                                unreachable!("only byte segments are written directly")
                            }
                        }
                    } else {
                        let n = batch.end - batch.start;
                        write_at(
                            file,
                            &bytemuck::cast_slice::<u32, u8>(&words)[..n],
                            batch.start,
                        )
                    }
                    // Start writing the batch back to disk now, so the final sync waits for less.
                    .and_then(|()| start_writeback(file, batch.start, batch.end));
                    if result.is_err() {
                        stop.store(true, Ordering::Relaxed);
                    }
                }
                // Back to the pool (a filler that has stopped no longer takes it: ignore that).
                let _ = pool_tx.send(words);
                to_write += 1;
            }
        }
        // Every filler has stopped: free a filler blocked on an empty pool.
        drop(pool_tx);
        result
    })
}

/// Fill `batch` (not a direct one) into `words`, grown to fit: its segments, and zeros
/// between them.
fn fill_batch(batch: &Batch, segments: &[Segment<'_>], words: &mut Vec<u32>) {
    // As u32, so the buffer is 4-aligned like the file offsets the fills expect.
    let n = batch.end - batch.start;
    if words.len() * 4 < n {
        words.resize(n.div_ceil(4), 0);
    }
    let buf = &mut bytemuck::cast_slice_mut::<u32, u8>(words)[..n];
    let mut at = 0;
    for s in &segments[batch.first..batch.last] {
        let from = s.offset - batch.start;
        buf[at..from].fill(0);
        s.produce(&mut buf[from..from + s.len]);
        at = from + s.len;
    }
    buf[at..].fill(0);
}

/// Ask the kernel to start writing `start..end` of `file` to disk, without waiting (Linux);
/// nothing elsewhere. A hint: the caller still syncs the file.
fn start_writeback(file: &File, start: usize, end: usize) -> std::io::Result<()> {
    #[cfg(target_os = "linux")]
    {
        use std::os::fd::AsRawFd;
        // SAFETY: a plain system call on an open file descriptor.
        let rc = unsafe {
            libc::sync_file_range(
                file.as_raw_fd(),
                start as libc::off64_t,
                (end - start) as libc::off64_t,
                libc::SYNC_FILE_RANGE_WRITE,
            )
        };
        if rc != 0 {
            let e = std::io::Error::last_os_error();
            // Not every filesystem takes the hint.
            if !matches!(
                e.raw_os_error(),
                Some(libc::ENOSYS | libc::EINVAL | libc::ESPIPE)
            ) {
                return Err(e);
            }
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = (file, start, end);
    Ok(())
}

#[cfg(unix)]
fn write_at(file: &File, bytes: &[u8], offset: usize) -> std::io::Result<()> {
    use std::os::unix::fs::FileExt;
    file.write_all_at(bytes, offset as u64)
}

#[cfg(windows)]
fn write_at(file: &File, mut bytes: &[u8], offset: usize) -> std::io::Result<()> {
    use std::os::windows::fs::FileExt;
    let mut offset = offset as u64;
    while !bytes.is_empty() {
        let n = file.seek_write(bytes, offset)?;
        if n == 0 {
            return Err(std::io::ErrorKind::WriteZero.into());
        }
        bytes = &bytes[n..];
        offset += n as u64;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Segments of every kind and size around the batch size, with gaps.
    fn sample(data: &[u8]) -> (Vec<Segment<'_>>, usize) {
        let mut segments = Vec::new();
        let mut at = 8; // a gap first
        for (i, len) in [12usize, 3 << 20, BATCH_BYTES + 4, 100, BATCH_BYTES * 2, 36]
            .into_iter()
            .enumerate()
        {
            if i % 2 == 0 {
                segments.push(Segment::bytes(at, &data[..len]));
            } else {
                segments.push(Segment::filled(at, len, move |out: &mut [u8]| {
                    for (k, b) in out.iter_mut().enumerate() {
                        *b = (k % 253) as u8 ^ i as u8;
                    }
                }));
            }
            at += len.div_ceil(4) * 4 + 4 * (i % 3);
        }
        (segments, at + 20)
    }

    #[test]
    fn the_written_file_is_the_in_memory_fill() {
        let data: Vec<u8> = (0..3 * BATCH_BYTES).map(|i| (i % 249) as u8 + 1).collect();
        let (segments, len) = sample(&data);
        let mut memory = vec![0u8; len];
        fill_all(&segments, &mut memory);
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("f");
        let file = File::create(&path).unwrap();
        write_all(&file, len, &segments).unwrap();
        drop(file);
        let back = std::fs::read(&path).unwrap();
        assert_eq!(back.len(), len);
        assert!(back == memory);
        // The gaps are zero, the byte segments are theirs.
        assert_eq!(&back[..8], &[0; 8]);
        assert_eq!(&back[8..20], &data[..12]);
    }

    #[test]
    fn batches_cover_the_file_in_order() {
        let data = vec![1u8; 3 * BATCH_BYTES];
        let (segments, len) = sample(&data);
        let b = batches(&segments, len);
        assert_eq!(b[0].start, 0);
        assert_eq!(b.last().unwrap().end, len);
        for w in b.windows(2) {
            assert_eq!(w[0].end, w[1].start);
        }
        assert!(b.iter().any(|b| b.direct));
        assert!(batches(&[], 10).len() == 1 && batches(&[], 0).is_empty());
    }

    #[test]
    fn a_fill_that_panics_stops_the_write_and_panics_rather_than_hangs() {
        let segments: Vec<Segment> = (0..12)
            .map(|i| {
                Segment::filled(i * BATCH_BYTES, BATCH_BYTES, move |out: &mut [u8]| {
                    assert!(i != 5, "fill {i} fails");
                    out.fill(1);
                })
            })
            .collect();
        let dir = tempfile::tempdir().unwrap();
        let file = File::create(dir.path().join("f")).unwrap();
        let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            write_all(&file, 12 * BATCH_BYTES, &segments)
        }));
        assert!(result.is_err(), "the panic reaches the caller");
    }
}
