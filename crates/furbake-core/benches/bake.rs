//! Bake throughput: demo spheres of ~10 k, ~100 k and ~1 M input vertices into 8, 32 and 128
//! shells, each against a memcpy of the same number of bytes into a fresh buffer, measured in
//! the same run, with the peak heap the bake allocates (a counting global allocator) and the
//! time of the bake's fixed part (the noise PNG encode). Every bake is `pipeline::run`, the
//! call a user waits for (`pipeline_ms`); its progress callbacks time the shell stage
//! (`bake_ms`, the one compared with memcpy) and bound the peak heap to it.
//!
//! `cargo bench -p furbake-core --bench bake` prints a table; with `FURBAKE_BENCH_CSV=path`
//! it also writes it as CSV (docs/bench_bake.csv). 1 M × 128 shells (about 11 GiB of output,
//! over the default 2 GiB `--max-output`) runs only with `FURBAKE_BENCH_HUGE=1`.
//! `FURBAKE_BENCH_ONLY=VERTS,SHELLS` runs one case (for profiling under perf).

use std::alloc::{GlobalAlloc, Layout, System};
use std::hint::black_box;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use furbake_core::pipeline::{self, Input, Progress, Stage};
use furbake_core::{demo, noise, BakeParams, Shells};

struct Counting;
static CURRENT: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(l) };
        if !p.is_null() {
            let now = CURRENT.fetch_add(l.size(), Ordering::Relaxed) + l.size();
            PEAK.fetch_max(now, Ordering::Relaxed);
        }
        p
    }
    unsafe fn alloc_zeroed(&self, l: Layout) -> *mut u8 {
        let p = unsafe { System.alloc_zeroed(l) };
        if !p.is_null() {
            let now = CURRENT.fetch_add(l.size(), Ordering::Relaxed) + l.size();
            PEAK.fetch_max(now, Ordering::Relaxed);
        }
        p
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) };
        CURRENT.fetch_sub(l.size(), Ordering::Relaxed);
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, new: usize) -> *mut u8 {
        let q = unsafe { System.realloc(p, l, new) };
        if !q.is_null() {
            if new >= l.size() {
                let now = CURRENT.fetch_add(new - l.size(), Ordering::Relaxed) + new - l.size();
                PEAK.fetch_max(now, Ordering::Relaxed);
            } else {
                CURRENT.fetch_sub(l.size() - new, Ordering::Relaxed);
            }
        }
        q
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v[v.len() / 2]
}

/// Times the shell stage of a run and resets the peak heap when it starts.
struct StageClock {
    shells_started: Option<Instant>,
    heap_before: usize,
}

impl Progress for StageClock {
    fn stage(&mut self, stage: Stage) {
        if let Stage::Shells(_) = stage {
            self.heap_before = CURRENT.load(Ordering::Relaxed);
            PEAK.store(self.heap_before, Ordering::Relaxed);
            self.shells_started = Some(Instant::now());
        }
    }
}

/// One bake: (shell stage time, whole pipeline time, peak heap of the shell stage, bytes,
/// prepared base vertices).
fn bake_once(
    mesh: &furbake_core::mesh::Mesh,
    params: &BakeParams,
) -> (Duration, Duration, usize, usize, usize) {
    let mut clock = StageClock {
        shells_started: None,
        heap_before: 0,
    };
    let t = Instant::now();
    let baked = pipeline::run(Input::Mesh(mesh.clone()), params, &mut clock).unwrap();
    // The writer fills the buffer straight into the output file; here, in memory.
    black_box(baked.scene.furs[0].asset.bin());
    let (total, shells) = (
        t.elapsed(),
        clock.shells_started.expect("a shell stage").elapsed(),
    );
    let peak = PEAK.load(Ordering::Relaxed) - clock.heap_before;
    let layout = &black_box(&baked).scene.furs[0].asset.layout;
    (shells, total, peak, layout.total, layout.base_vertices)
}

struct Case {
    label: &'static str,
    segments: u32,
    rings: u32,
}

const CASES: [Case; 3] = [
    Case {
        label: "10k",
        segments: 140,
        rings: 70,
    },
    Case {
        label: "100k",
        segments: 446,
        rings: 223,
    },
    Case {
        label: "1M",
        segments: 1414,
        rings: 707,
    },
];

fn main() {
    // `cargo bench` passes `--bench`; `cargo test --benches` passes nothing useful: run small.
    let quick = std::env::args().any(|a| a == "--test")
        || std::env::var_os("FURBAKE_BENCH_QUICK").is_some();
    let huge = std::env::var_os("FURBAKE_BENCH_HUGE").is_some();
    let only: Option<(String, u32)> = std::env::var("FURBAKE_BENCH_ONLY").ok().and_then(|s| {
        let (v, n) = s.split_once(',')?;
        Some((v.to_string(), n.parse().ok()?))
    });
    let threads = rayon::current_num_threads();
    let mut csv = String::from(
        "input_vertices,shells,output_bytes,bake_ms,memcpy_ms,ratio,bake_gb_s,memcpy_gb_s,peak_heap_bytes,peak_over_output,png_ms,threads,pipeline_ms\n",
    );
    println!(
        "{:>9} {:>6} {:>12} {:>9} {:>9} {:>6} {:>8} {:>8} {:>12} {:>6} {:>7} {:>9}",
        "vertices",
        "shells",
        "out bytes",
        "bake ms",
        "memcpy ms",
        "ratio",
        "bake GB/s",
        "copy GB/s",
        "peak heap",
        "peak/out",
        "png ms",
        "total ms"
    );
    for case in CASES.iter().take(if quick { 1 } else { 3 }) {
        let mesh = demo::sphere(1.0, case.segments, case.rings);
        let base = BakeParams {
            max_output_bytes: u64::MAX,
            ..BakeParams::default()
        };
        let texture = noise::generate(
            base.noise_kind,
            base.noise_size(),
            base.noise_frequency,
            base.seed,
            base.clump,
        )
        .unwrap();
        let t = Instant::now();
        black_box(texture.to_png());
        let png_ms = t.elapsed().as_secs_f64() * 1e3;
        for shells in [8u32, 32, 128] {
            if let Some((v, n)) = &only {
                if v != case.label || *n != shells {
                    continue;
                }
            }
            if case.label == "1M" && shells == 128 && !huge {
                println!(
                    "{:>9} {:>6} skipped: ~11 GiB of output (FURBAKE_BENCH_HUGE=1 runs it)",
                    mesh.vertex_count(),
                    shells
                );
                continue;
            }
            let params = BakeParams {
                shells: Shells::Fixed(shells),
                ..base.clone()
            };
            let (_, _, peak, bytes, base_vertices) = bake_once(&mesh, &params);
            let runs = if quick {
                1
            } else if bytes > 1 << 30 {
                3
            } else if bytes > 100 << 20 {
                5
            } else {
                15
            };
            let mut bake_t = Vec::new();
            let mut total_t = Vec::new();
            let mut copy_t = Vec::new();
            let source = vec![0x5Au8; bytes];
            for _ in 0..runs {
                let (shells_time, total, ..) = bake_once(&mesh, &params);
                bake_t.push(shells_time);
                total_t.push(total);
                let t = Instant::now();
                let mut dest = vec![0u8; bytes];
                dest.copy_from_slice(black_box(&source));
                black_box(&dest);
                copy_t.push(t.elapsed());
                drop(dest);
            }
            drop(source);
            let (b, c) = (median(bake_t).as_secs_f64(), median(copy_t).as_secs_f64());
            let total = median(total_t).as_secs_f64();
            let gbs = |s: f64| bytes as f64 / s / 1e9;
            // Each figure once, for the printed row and the CSV line.
            let (bake_ms, copy_ms, total_ms) = (b * 1e3, c * 1e3, total * 1e3);
            let (vs_copy, gb_s, copy_gb_s) = (b / c, gbs(b), gbs(c));
            let peak_over = peak as f64 / bytes as f64;
            println!(
                "{base_vertices:>9} {shells:>6} {bytes:>12} {bake_ms:>9.2} {copy_ms:>9.2} \
                 {vs_copy:>6.2} {gb_s:>8.2} {copy_gb_s:>8.2} {peak:>12} {peak_over:>6.2} \
                 {png_ms:>7.2} {total_ms:>9.2}"
            );
            csv.push_str(&format!(
                "{base_vertices},{shells},{bytes},{bake_ms:.3},{copy_ms:.3},{vs_copy:.3},{gb_s:.3},\
                 {copy_gb_s:.3},{peak},{peak_over:.3},{png_ms:.3},{threads},{total_ms:.3}\n"
            ));
        }
    }
    if let Ok(path) = std::env::var("FURBAKE_BENCH_CSV") {
        std::fs::write(&path, csv).unwrap();
        println!("wrote {path}");
    }
}
