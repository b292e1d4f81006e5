//! What a user waits for: the whole `furbake bake` process (this build's binary), beside a copy
//! of the same output file with fsync (what the bake does: it syncs its file before the
//! rename) and one without (the page cache's speed, the floor of issue 22), timed in the same
//! run, with the bake's peak RSS.
//!
//! Inputs are the core's demo sphere at ~10 k, ~100 k, ~250 k and ~1 M vertices, written as GLB
//! first; each is baked into 8, 32 and 128 shells (250 k into 32 only: the issue-14 case).
//! Every case runs several times, alternating bake and copy; the table gives medians.
//!
//! `cargo bench --bench cli` prints the table; `FURBAKE_BENCH_CSV=docs/bench_cli.csv` also writes
//! it as CSV. `FURBAKE_BENCH_BASELINE=/path/to/furbake` times another binary (an older build)
//! in the same runs. 1 M × 128 shells (~11 GiB, twice on disk with its copy) runs only with
//! `FURBAKE_BENCH_HUGE=1`. `FURBAKE_BENCH_DIR` picks the folder (default `target/bench-cli`;
//! it must be on a real disk, like a user's output). `FURBAKE_BENCH_ONLY=VERTS,SHELLS` runs one
//! case, `FURBAKE_BENCH_RUNS=N` sets the repeats. `FURBAKE_BENCH_KEEP=1` leaves the input GLBs
//! (`sphere_<label>.glb`) in that folder, to profile a bake by hand.

use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use furbake_core::demo;

mod support;
use support::{median, run_timed, write_glb};

struct Case {
    label: &'static str,
    segments: u32,
    rings: u32,
    shells: &'static [u32],
}

const CASES: [Case; 4] = [
    Case {
        label: "10k",
        segments: 140,
        rings: 70,
        shells: &[8, 32, 128],
    },
    Case {
        label: "100k",
        segments: 446,
        rings: 223,
        shells: &[8, 32, 128],
    },
    Case {
        label: "250k",
        segments: 707,
        rings: 353,
        shells: &[32],
    },
    Case {
        label: "1M",
        segments: 1414,
        rings: 707,
        shells: &[8, 32, 128],
    },
];

/// A user-space copy (1 MiB reads and writes) and fsync: the cost of writing the bytes once.
fn copy_synced(from: &Path, to: &Path) -> Duration {
    copy(from, to, true)
}

/// The copy into the page cache alone (no fsync); the copy is removed at once, so its dirty
/// pages are dropped rather than written back while the next run is timed.
fn copy_unsynced(from: &Path, to: &Path) -> Duration {
    let t = copy(from, to, false);
    let _ = std::fs::remove_file(to);
    t
}

fn copy(from: &Path, to: &Path, sync: bool) -> Duration {
    let t = Instant::now();
    let mut src = std::fs::File::open(from).unwrap();
    let mut dst = std::fs::File::create(to).unwrap();
    let mut buf = vec![0u8; 1 << 20];
    loop {
        let n = src.read(&mut buf).unwrap();
        if n == 0 {
            break;
        }
        dst.write_all(&buf[..n]).unwrap();
    }
    if sync {
        dst.sync_all().unwrap();
    }
    t.elapsed()
}

fn bake_command(exe: &Path, input: &Path, output: &Path, shells: u32) -> Command {
    let mut cmd = Command::new(exe);
    cmd.arg("bake")
        .arg(input)
        .arg("-o")
        .arg(output)
        .args(["--quiet", "--shells", &shells.to_string()])
        .args(["--max-output", "1000000"]);
    cmd
}

fn main() {
    let exe = PathBuf::from(env!("CARGO_BIN_EXE_furbake"));
    let baseline = std::env::var_os("FURBAKE_BENCH_BASELINE").map(PathBuf::from);
    let huge = std::env::var_os("FURBAKE_BENCH_HUGE").is_some();
    let keep_inputs = std::env::var_os("FURBAKE_BENCH_KEEP").is_some();
    let only: Option<(String, u32)> = std::env::var("FURBAKE_BENCH_ONLY").ok().and_then(|s| {
        let (v, n) = s.split_once(',')?;
        Some((v.to_string(), n.parse().ok()?))
    });
    let runs_override: Option<usize> = std::env::var("FURBAKE_BENCH_RUNS")
        .ok()
        .and_then(|s| s.parse().ok());
    let dir = support::bench_dir("bench-cli");

    let mut csv = String::from(
        "input_vertices,shells,output_bytes,runs,bake_ms,copy_ms,ratio,bake_gb_s,copy_gb_s,peak_rss_bytes,rss_over_output,copy_nosync_ms,ratio_nosync",
    );
    if baseline.is_some() {
        csv.push_str(
            ",baseline_ms,baseline_ratio,baseline_rss_bytes,baseline_rss_over_output,baseline_ratio_nosync",
        );
    }
    csv.push('\n');
    println!(
        "{:>9} {:>6} {:>12} {:>4} {:>9} {:>9} {:>6} {:>9} {:>8} {:>9} {:>6} {}",
        "vertices",
        "shells",
        "out bytes",
        "runs",
        "bake ms",
        "copy ms",
        "ratio",
        "bake GB/s",
        "rss/out",
        "nosync ms",
        "ratio",
        if baseline.is_some() {
            "| baseline ms, ratio, rss/out, nosync ratio"
        } else {
            ""
        }
    );
    for case in &CASES {
        let wanted: Vec<u32> = case
            .shells
            .iter()
            .copied()
            .filter(|&n| {
                only.as_ref()
                    .is_none_or(|(v, s)| v == case.label && *s == n)
            })
            .collect();
        if wanted.is_empty() {
            continue;
        }
        let mesh = demo::sphere(1.0, case.segments, case.rings);
        let input = dir.join(format!("sphere_{}.glb", case.label));
        write_glb(&mesh, &input);
        for shells in wanted {
            if case.label == "1M" && shells == 128 && !huge {
                println!(
                    "{:>9} {:>6} skipped: ~11 GiB of output, twice (FURBAKE_BENCH_HUGE=1 runs it)",
                    mesh.positions.len(),
                    shells
                );
                continue;
            }
            let out = dir.join("bake.glb");
            let copy = dir.join("copy.glb");
            let old = dir.join("baseline.glb");
            let clean = || {
                for p in [&out, &copy, &old] {
                    let _ = std::fs::remove_file(p);
                }
            };
            // One untimed bake: the output size, and a warm page cache for the input.
            clean();
            run_timed(&mut bake_command(&exe, &input, &out, shells));
            let bytes = std::fs::metadata(&out).unwrap().len();
            let runs = runs_override.unwrap_or(if bytes > 1 << 30 {
                3
            } else if bytes > 100 << 20 {
                5
            } else {
                9
            });
            let (mut bake_t, mut copy_t, mut rss) = (Vec::new(), Vec::new(), Vec::new());
            let mut plain_t = Vec::new();
            let (mut old_t, mut old_rss) = (Vec::new(), Vec::new());
            for _ in 0..runs {
                clean();
                let (t, r) = run_timed(&mut bake_command(&exe, &input, &out, shells));
                bake_t.push(t.as_secs_f64());
                rss.push(r);
                copy_t.push(copy_synced(&out, &copy).as_secs_f64());
                let _ = std::fs::remove_file(&copy);
                plain_t.push(copy_unsynced(&out, &copy).as_secs_f64());
                if let Some(b) = &baseline {
                    let (t, r) = run_timed(&mut bake_command(b, &input, &old, shells));
                    old_t.push(t.as_secs_f64());
                    old_rss.push(r);
                }
            }
            clean();
            let (b, c, r) = (median(bake_t), median(copy_t), median(rss));
            let plain = median(plain_t);
            let over = |r: u64| r as f64 / bytes as f64;
            // Each figure once, for the CSV line and the printed row.
            let v = mesh.positions.len();
            let (bake_ms, copy_ms, plain_ms) = (b * 1e3, c * 1e3, plain * 1e3);
            let (vs_copy, vs_plain, over_r) = (b / c, b / plain, over(r));
            let (gb_s, copy_gb_s) = (bytes as f64 / b / 1e9, bytes as f64 / c / 1e9);
            let mut line = format!(
                "{v},{shells},{bytes},{runs},{bake_ms:.1},{copy_ms:.1},{vs_copy:.3},{gb_s:.3},\
                 {copy_gb_s:.3},{r},{over_r:.3},{plain_ms:.1},{vs_plain:.3}"
            );
            let mut extra = String::new();
            if baseline.is_some() {
                let (ob, or) = (median(old_t), median(old_rss));
                let (old_ms, old_vs_copy, old_over, old_vs_plain) =
                    (ob * 1e3, ob / c, over(or), ob / plain);
                line.push_str(&format!(
                    ",{old_ms:.1},{old_vs_copy:.3},{or},{old_over:.3},{old_vs_plain:.3}"
                ));
                extra = format!(
                    "| {old_ms:>9.1} {old_vs_copy:>6.2} {old_over:>6.2} {old_vs_plain:>6.2}"
                );
            }
            csv.push_str(&line);
            csv.push('\n');
            println!(
                "{v:>9} {shells:>6} {bytes:>12} {runs:>4} {bake_ms:>9.1} {copy_ms:>9.1} \
                 {vs_copy:>6.2} {gb_s:>9.2} {over_r:>8.2} {plain_ms:>9.1} {vs_plain:>6.2} {extra}"
            );
        }
        if !keep_inputs {
            let _ = std::fs::remove_file(&input);
        }
    }
    if let Some(path) = std::env::var_os("FURBAKE_BENCH_CSV") {
        std::fs::write(&path, csv).unwrap();
        println!("wrote {}", PathBuf::from(path).display());
    }
}
