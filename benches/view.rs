//! What a user waits for when previewing a baked file: the whole `furbake view FILE
//! --screenshot` process (this build's binary), its wall time and its peak RSS against the
//! file's size, with `FURBAKE_BENCH_BASELINE=/path/to/furbake` (an older build) timed in the
//! same runs, alternating.
//!
//! Inputs are the core's demo sphere at ~10 k, ~100 k and ~250 k vertices, baked by this build
//! into 32 shells (250 k × 32 is issue 14's case, an 801 MB file). The screenshot is 64 × 64, so
//! the time is the load and upload, not the drawing; on lavapipe the GPU's buffers are host
//! memory, so they count in the RSS.
//!
//! `cargo bench --profile release --bench view` prints the table; `FURBAKE_BENCH_CSV=docs/bench_view.csv`
//! also writes it. `FURBAKE_BENCH_RUNS=N` sets the repeats (default 3), `FURBAKE_BENCH_DIR` the
//! folder (default `target/bench-view`).

use std::path::{Path, PathBuf};
use std::process::Command;

use furbake_core::demo;

mod support;
use support::{median, run_timed, write_glb};

/// (label, sphere segments, rings): the inputs of benches/cli.rs.
const CASES: [(&str, u32, u32); 3] = [("10k", 140, 70), ("100k", 446, 223), ("250k", 707, 353)];
const SHELLS: u32 = 32;

fn view_command(exe: &Path, file: &Path, png: &Path) -> Command {
    let mut cmd = Command::new(exe);
    cmd.arg("view")
        .arg(file)
        .arg("--screenshot")
        .arg(png)
        .args(["--size", "64x64"])
        .stdout(std::process::Stdio::null());
    cmd
}

fn main() {
    let exe = PathBuf::from(env!("CARGO_BIN_EXE_furbake"));
    let baseline = std::env::var_os("FURBAKE_BENCH_BASELINE").map(PathBuf::from);
    let runs = support::runs(3);
    let dir = support::bench_dir("bench-view");
    let mut csv =
        String::from("input_vertices,shells,file_bytes,runs,view_ms,peak_rss_bytes,rss_over_file");
    if baseline.is_some() {
        csv.push_str(",baseline_ms,baseline_rss_bytes,baseline_rss_over_file");
    }
    csv.push('\n');
    println!(
        "{:>9} {:>6} {:>12} {:>4} {:>9} {:>9} {}",
        "vertices",
        "shells",
        "file bytes",
        "runs",
        "view ms",
        "rss/file",
        if baseline.is_some() {
            "| baseline ms, rss/file"
        } else {
            ""
        }
    );
    let (input, file, png) = (
        dir.join("sphere.glb"),
        dir.join("baked.glb"),
        dir.join("view.png"),
    );
    for (_, segments, rings) in CASES {
        let mesh = demo::sphere(1.0, segments, rings);
        write_glb(&mesh, &input);
        let mut bake = Command::new(&exe);
        bake.arg("bake").arg(&input).arg("-o").arg(&file).args([
            "--quiet",
            "--shells",
            &SHELLS.to_string(),
        ]);
        run_timed(&mut bake);
        let bytes = std::fs::metadata(&file).unwrap().len();
        // One untimed view: a warm page cache, as for every timed run after it.
        run_timed(&mut view_command(&exe, &file, &png));
        let (mut t, mut rss, mut old_t, mut old_rss) = (vec![], vec![], vec![], vec![]);
        for _ in 0..runs {
            let (d, r) = run_timed(&mut view_command(&exe, &file, &png));
            t.push(d.as_secs_f64());
            rss.push(r);
            if let Some(b) = &baseline {
                let (d, r) = run_timed(&mut view_command(b, &file, &png));
                old_t.push(d.as_secs_f64());
                old_rss.push(r);
            }
        }
        let over = |r: u64| r as f64 / bytes as f64;
        let (t, rss) = (median(t), median(rss));
        let mut line = format!(
            "{},{SHELLS},{bytes},{runs},{:.1},{rss},{:.3}",
            mesh.positions.len(),
            t * 1e3,
            over(rss)
        );
        let mut extra = String::new();
        if baseline.is_some() {
            let (ot, or) = (median(old_t), median(old_rss));
            line.push_str(&format!(",{:.1},{or},{:.3}", ot * 1e3, over(or)));
            extra = format!("| {:>9.1} {:>6.2}", ot * 1e3, over(or));
        }
        csv.push_str(&line);
        csv.push('\n');
        println!(
            "{:>9} {SHELLS:>6} {bytes:>12} {runs:>4} {:>9.1} {:>9.2} {extra}",
            mesh.positions.len(),
            t * 1e3,
            over(rss)
        );
    }
    for p in [&input, &file, &png] {
        let _ = std::fs::remove_file(p);
    }
    if let Some(path) = std::env::var_os("FURBAKE_BENCH_CSV") {
        std::fs::write(&path, csv).unwrap();
        println!("wrote {}", PathBuf::from(path).display());
    }
}
