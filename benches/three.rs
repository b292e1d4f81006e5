//! The time until the three.js port shows a baked file (issue 22): the shared Fox and alien and a
//! generated ~250 k-vertex sphere, baked at 32 shells plain, `--quantize`, `--compress` and both,
//! each loaded by `engines/three/viewer.html?file=` in headless Chromium (Debian's, WebGL 2 on
//! SwiftShader) from a local HTTP server, timed from the navigation's start to the end of the
//! first frame that draws the fur (`benches/three_first_picture.mjs`, the viewer's performance
//! marks). Every load is a first visit (a fresh browser and profile); loads alternate between
//! the files, medians reported.
//!
//! Columns: the file's bytes and their ratio to the plain file's; the phases, in ms (each its
//! own median, so they need not add up to the total): `page` (navigation start to the file's
//! fetch: the page, three.js and the WebGL context), `download` (the file's fetch, over a
//! socket on this machine: no network's bandwidth), `decode` (the response's end to GLTFLoader's
//! result: parse, meshopt decoding, the geometry), `fur` (`applyFur`, its levels of detail, the
//! framing), `submit` (to the end of the first `render()` after that: waiting for the animation
//! frame, three.js's shader compiles, buffer uploads and draw calls), `finish` (until the GPU
//! process has done that frame's work, which WebGL defers: the uploads, the compiles, the
//! rasterisation; one pixel read back); `first_frame_ms`, the total, and its ratio to the plain
//! file's in the same run; `steady_frame_ms`, a later frame's `render()` and read-back once the
//! queue is drained (the rasterisation alone: nothing left to compile or upload); the triangles
//! of the first frame (the same for every variant of an input).
//!
//! `cargo bench --bench three` prints the table; `FURBAKE_BENCH_CSV=docs/bench_three.csv` also
//! writes it as CSV. Needs node, Chromium and `bash tests/three/setup.sh`; the shared assets are
//! read from `../shared/assets` (skipped, with a note, when missing). `FURBAKE_BENCH_RUNS=N` sets
//! the repeats (default 3), `FURBAKE_BENCH_DIR` the folder (default `target/bench-three`),
//! `FURBAKE_CHROMIUM` and `FURBAKE_NODE` the programs.

use std::path::{Path, PathBuf};
use std::process::Command;

use furbake_core::demo;

// run_timed is the other benches'.
#[allow(dead_code)]
mod support;
use support::{median, write_glb, FLAGS, SHELLS};

/// The phases of a load, in order (the module comment says where each starts and ends).
const PHASES: [&str; 6] = ["page", "download", "decode", "fur", "submit", "finish"];

fn node() -> PathBuf {
    std::env::var_os("FURBAKE_NODE")
        .map(PathBuf::from)
        .or_else(|| {
            std::env::split_paths(&std::env::var_os("PATH")?)
                .map(|d| d.join("node"))
                .find(|p| p.is_file())
        })
        .expect("no node on PATH (set FURBAKE_NODE)")
}

/// One load's phases in ms, then its total, from the script's record of the run.
fn phases(run: &serde_json::Value) -> ([f64; 6], f64) {
    let mark = |m: &str| {
        run["marks"][format!("furbake:{m}")]
            .as_f64()
            .unwrap_or_else(|| panic!("no mark furbake:{m}: {run}"))
    };
    let fetch = |f: &str| {
        run["fetch"][f]
            .as_f64()
            .expect("the file's resource timing")
    };
    let (start, end) = (fetch("start"), fetch("responseEnd"));
    let t = [
        start,
        end - start,
        mark("gltf") - end,
        mark("loaded") - mark("gltf"),
        mark("first-frame-submitted") - mark("loaded"),
        mark("first-frame") - mark("first-frame-submitted"),
    ];
    (t, mark("first-frame"))
}

fn main() {
    let exe = PathBuf::from(env!("CARGO_BIN_EXE_furbake"));
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let runs = support::runs(3);
    let dir = support::bench_dir("bench-three");
    for p in [
        "engines/three/node_modules/three/build/three.module.js",
        "tests/three/node_modules/puppeteer-core/package.json",
    ] {
        assert!(
            root.join(p).is_file(),
            "{p} is missing: run `bash tests/three/setup.sh`"
        );
    }

    let mut inputs: Vec<(String, PathBuf)> = Vec::new();
    for name in ["Fox.glb", "alien.glb"] {
        let p = root.join("../shared/assets").join(name);
        if p.exists() {
            inputs.push((name.to_string(), p));
        } else {
            eprintln!("note: {} is missing; skipped", p.display());
        }
    }
    let sphere = dir.join("sphere_250k.glb");
    write_glb(&demo::sphere(1.0, 707, 353), &sphere);
    inputs.push(("sphere 250k".into(), sphere));

    // Every input baked every way, then all of them loaded in one alternating plan.
    let mut files = Vec::new();
    for (name, input) in &inputs {
        for (tag, flags) in FLAGS {
            let out = dir.join(format!("{}_{tag}.glb", name.replace(' ', "_")));
            let o = Command::new(&exe)
                .arg("bake")
                .arg(input)
                .arg("-o")
                .arg(&out)
                .args(["--shells", &SHELLS.to_string(), "--max-output", "100000"])
                .args(flags)
                .arg("--quiet")
                .output()
                .unwrap();
            assert!(
                o.status.success(),
                "{name} {flags:?}: {}",
                String::from_utf8_lossy(&o.stderr)
            );
            files.push(serde_json::json!({ "name": format!("{name} {tag}"), "path": out }));
        }
    }
    let plan = dir.join("plan.json");
    let result = dir.join("result.json");
    let plan_json = serde_json::json!({ "runs": runs, "files": files });
    std::fs::write(&plan, serde_json::to_string_pretty(&plan_json).unwrap()).unwrap();
    let status = Command::new(node())
        .arg(root.join("benches/three_first_picture.mjs"))
        .arg(&plan)
        .arg("--out")
        .arg(&result)
        .status()
        .expect("run node");
    assert!(status.success(), "benches/three_first_picture.mjs failed");
    let result: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&result).unwrap()).unwrap();
    let result = result["files"].as_array().unwrap();

    let mut csv = format!(
        "input,flags,file_bytes,bytes_over_plain,{},first_frame_ms,time_over_plain,steady_frame_ms,triangles\n",
        PHASES.map(|p| format!("{p}_ms")).join(",")
    );
    println!(
        "{:<12} {:<18} {:>11} {:>6} {:>7} {:>8} {:>7} {:>6} {:>7} {:>7} {:>8} {:>6} {:>7} {:>9}",
        "input",
        "flags",
        "bytes",
        "×plain",
        "page",
        "download",
        "decode",
        "fur",
        "submit",
        "finish",
        "total ms",
        "×plain",
        "steady",
        "triangles"
    );
    for (k, (name, _)) in inputs.iter().enumerate() {
        let rows = &result[k * FLAGS.len()..(k + 1) * FLAGS.len()];
        let mut plain = (0u64, 0f64);
        let mut triangles0 = None;
        for (i, (tag, _)) in FLAGS.iter().enumerate() {
            let file = &rows[i];
            assert_eq!(file["name"], format!("{name} {tag}"));
            let bytes = std::fs::metadata(file["path"].as_str().unwrap())
                .unwrap()
                .len();
            let loads = file["runs"].as_array().unwrap();
            // The file crossed the socket whole, and its fur was drawn.
            for r in loads {
                assert_eq!(r["fetch"]["bytes"].as_u64(), Some(bytes), "{name} {tag}");
                assert!(r["furPrimitives"].as_u64().unwrap() >= 1, "{name} {tag}");
            }
            let triangles = loads[0]["firstFrame"]["triangles"].as_u64().unwrap();
            for r in loads {
                assert_eq!(r["firstFrame"]["triangles"].as_u64(), Some(triangles));
            }
            // Every variant of an input draws the same triangles.
            assert_eq!(
                *triangles0.get_or_insert(triangles),
                triangles,
                "{name} {tag}: not the plain file's triangles"
            );
            let per: Vec<([f64; 6], f64)> = loads.iter().map(phases).collect();
            let phase: Vec<f64> = (0..PHASES.len())
                .map(|j| median(per.iter().map(|p| p.0[j]).collect()))
                .collect();
            let total = median(per.iter().map(|p| p.1).collect());
            let steady = median(
                loads
                    .iter()
                    .map(|r| r["steadyFrame"].as_f64().expect("steadyFrame"))
                    .collect(),
            );
            if i == 0 {
                plain = (bytes, total);
            }
            let (bytes_ratio, time_ratio) = (bytes as f64 / plain.0 as f64, total / plain.1);
            println!(
                "{name:<12} {tag:<18} {bytes:>11} {bytes_ratio:>6.2} {:>7.0} {:>8.0} {:>7.0} {:>6.0} {:>7.0} {:>7.0} {total:>8.0} {time_ratio:>6.2} {steady:>7.0} {triangles:>9}",
                phase[0], phase[1], phase[2], phase[3], phase[4], phase[5]
            );
            csv.push_str(&format!(
                "{name},{tag},{bytes},{bytes_ratio:.3},{},{total:.0},{time_ratio:.3},{steady:.0},{triangles}\n",
                phase
                    .iter()
                    .map(|p| format!("{p:.0}"))
                    .collect::<Vec<_>>()
                    .join(",")
            ));
        }
    }
    if let Some(path) = std::env::var_os("FURBAKE_BENCH_CSV") {
        std::fs::write(&path, csv).unwrap();
        eprintln!("wrote {}", PathBuf::from(path).display());
    }
}
