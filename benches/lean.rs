//! What a baked file costs to ship (issue 22): the whole `furbake bake` process on the shared
//! assets and a generated ~250 k-vertex sphere, at 32 shells, plain, `--quantize`, `--compress`
//! and both, timed in the same run (runs alternate between the flags, medians reported).
//!
//! Columns: the input's bytes (a `.gltf` counts every file of its folder), the output's, their
//! ratio; the bytes the bake added per fur vertex (the fur, its noise texture and its JSON,
//! indices included); the GPU bytes per fur vertex (the decoded vertex, as `--json` reports it);
//! the bake's wall time and its ratio to the plain bake's.
//!
//! `cargo bench --bench lean` prints the table; `FURBAKE_BENCH_CSV=docs/bench_lean.csv` also
//! writes it as CSV. The shared assets are read from `../shared/assets` (skipped, with a note,
//! when missing). `FURBAKE_BENCH_RUNS=N` sets the repeats (default 3), `FURBAKE_BENCH_DIR` the
//! folder (default `target/bench-lean`).

use std::path::{Path, PathBuf};
use std::process::Command;

use furbake_core::demo;

mod support;
use support::{median, run_timed, write_glb, FLAGS, SHELLS};

/// The bytes a user ships for `input`: the file, or every file of a `.gltf`'s folder.
fn input_bytes(input: &Path) -> u64 {
    if input.extension().is_some_and(|e| e == "gltf") {
        std::fs::read_dir(input.parent().unwrap())
            .unwrap()
            .map(|e| e.unwrap().metadata().unwrap().len())
            .sum()
    } else {
        std::fs::metadata(input).unwrap().len()
    }
}

fn bake(exe: &Path, input: &Path, output: &Path, flags: &[&str], json: bool) -> Command {
    let mut cmd = Command::new(exe);
    cmd.arg("bake")
        .arg(input)
        .arg("-o")
        .arg(output)
        .args(["--shells", &SHELLS.to_string(), "--max-output", "100000"])
        .args(flags)
        .arg(if json { "--json" } else { "--quiet" });
    cmd
}

fn main() {
    let exe = PathBuf::from(env!("CARGO_BIN_EXE_furbake"));
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let runs = support::runs(3);
    let dir = support::bench_dir("bench-lean");

    let mut inputs: Vec<(String, PathBuf)> = Vec::new();
    for name in [
        "Fox.glb",
        "alien.glb",
        "speeder/craft_speederD.gltf",
        "alligator.obj",
    ] {
        let p = root.join("../shared/assets").join(name);
        if p.exists() {
            inputs.push((name.rsplit('/').next().unwrap().to_string(), p));
        } else {
            eprintln!("note: {} is missing; skipped", p.display());
        }
    }
    let sphere = dir.join("sphere_250k.glb");
    write_glb(&demo::sphere(1.0, 707, 353), &sphere);
    inputs.push(("sphere 250k".into(), sphere));

    let mut csv = String::from(
        "input,flags,input_bytes,output_bytes,output_over_input,added_bytes_per_fur_vertex,gpu_bytes_per_fur_vertex,bake_ms,time_over_plain\n",
    );
    println!(
        "{:<22} {:<18} {:>10} {:>11} {:>7} {:>9} {:>8} {:>8} {:>6}",
        "input",
        "flags",
        "in bytes",
        "out bytes",
        "out/in",
        "added B/v",
        "GPU B/v",
        "bake ms",
        "×plain"
    );
    for (name, input) in &inputs {
        let in_bytes = input_bytes(input);
        let out = |tag: &str| dir.join(format!("{}_{tag}.glb", name.replace(' ', "_")));
        // Sizes and the decoded vertex from one `--json` bake per flag set.
        let summaries: Vec<serde_json::Value> = FLAGS
            .iter()
            .map(|(tag, flags)| {
                let o = bake(&exe, input, &out(tag), flags, true).output().unwrap();
                assert!(
                    o.status.success(),
                    "{name} {flags:?}: {}",
                    String::from_utf8_lossy(&o.stderr)
                );
                serde_json::from_slice(&o.stdout).unwrap()
            })
            .collect();
        // Times: every flag set once per round, rounds repeated.
        let mut times = vec![Vec::new(); FLAGS.len()];
        for _ in 0..runs {
            for (i, (tag, flags)) in FLAGS.iter().enumerate() {
                let (t, _) = run_timed(&mut bake(&exe, input, &out(tag), flags, false));
                times[i].push(t.as_secs_f64() * 1e3);
            }
        }
        let ms: Vec<f64> = times.into_iter().map(median).collect();
        for (i, (tag, _)) in FLAGS.iter().enumerate() {
            let s = &summaries[i];
            let out_bytes = std::fs::metadata(out(tag)).unwrap().len();
            let fur_vertices = s["vertices"].as_u64().unwrap().max(1);
            let added = (out_bytes as f64 - in_bytes as f64) / fur_vertices as f64;
            let gpu = s["bytes_per_vertex"].as_u64().unwrap();
            let ratio = out_bytes as f64 / in_bytes as f64;
            println!(
                "{name:<22} {tag:<18} {in_bytes:>10} {out_bytes:>11} {ratio:>7.1} {added:>9.1} {gpu:>8} {:>8.0} {:>6.2}",
                ms[i],
                ms[i] / ms[0]
            );
            csv.push_str(&format!(
                "{name},{tag},{in_bytes},{out_bytes},{ratio:.2},{added:.2},{gpu},{:.1},{:.3}\n",
                ms[i],
                ms[i] / ms[0]
            ));
        }
    }
    if let Some(path) = std::env::var_os("FURBAKE_BENCH_CSV") {
        std::fs::write(&path, csv).unwrap();
        eprintln!("wrote {}", PathBuf::from(path).display());
    }
}
