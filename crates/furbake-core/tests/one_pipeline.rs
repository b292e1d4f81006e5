//! "One pipeline" (ARCHITECTURE.md, "Invariants"): `pipeline.rs` is the only code that chains
//! the bake's shell stages. No other file of any crate, port, test, bench or fuzz target calls
//! the stage entry points (the masks, the shell bake, the quantize and compress passes) itself;
//! each goes through `pipeline::run` (or `pipeline::prepare` and `Prepared::bake`, as
//! `--budget` does). The stages' own files (`crates/furbake-core/src/bake/`), which define them
//! and unit-test them, are the exception.

use std::path::{Path, PathBuf};

/// The calls only the pipeline makes.
const STAGE_CALLS: [&str; 5] = [
    "bake_prepared(",
    "baked_masks(",
    "baked_masks_measured(",
    "quantize::quantize(",
    "compress::compress(",
];

/// Where the stages are defined (and unit-tested), and the pipeline that chains them.
const ALLOWED: [&str; 2] = [
    "crates/furbake-core/src/bake/",
    "crates/furbake-core/src/pipeline.rs",
];

fn repo_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Every `.rs` file below `dir`, build outputs and dependencies left out.
fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        let name = entry.file_name();
        let name = name.to_string_lossy();
        if path.is_dir() {
            if !matches!(name.as_ref(), "target" | "node_modules" | ".git") {
                rust_files(&path, out);
            }
        } else if name.ends_with(".rs") {
            out.push(path);
        }
    }
}

/// The lines of `source` (comments left out) that call a stage, as `line: call`.
fn stage_calls(source: &str) -> Vec<String> {
    source
        .lines()
        .enumerate()
        .filter_map(|(i, line)| {
            let code = line.split("//").next().unwrap_or("");
            STAGE_CALLS
                .iter()
                .find(|c| code.contains(*c))
                .map(|c| format!("{}: {c}", i + 1))
        })
        .collect()
}

#[test]
fn only_the_pipeline_chains_the_stages() {
    let root = repo_root();
    let mut files = Vec::new();
    for dir in ["crates", "src", "tests", "benches", "fuzz", "engines/bevy"] {
        rust_files(&root.join(dir), &mut files);
    }
    assert!(files.len() > 100, "only {} Rust files found", files.len());
    let mut found = Vec::new();
    for f in &files {
        let rel = f
            .strip_prefix(&root)
            .unwrap()
            .to_string_lossy()
            .replace('\\', "/");
        if ALLOWED.iter().any(|a| rel.starts_with(a)) || rel.ends_with("tests/one_pipeline.rs") {
            continue;
        }
        let text = std::fs::read_to_string(f).unwrap();
        found.extend(stage_calls(&text).into_iter().map(|c| format!("{rel}:{c}")));
    }
    assert!(
        found.is_empty(),
        "these call a bake stage themselves instead of going through furbake_core::pipeline: \
         {found:#?}"
    );
}

/// The control: a call is found, a comment that names one is not.
#[test]
fn the_scan_finds_a_planted_stage_call() {
    let planted = "let a = bake::bake_prepared(p, m, 1.0, 8, &n, &params)?;\n\
                   // bake_prepared( is named in a comment\n\
                   f.asset = bake::quantize::quantize(&f.asset);\n";
    assert_eq!(
        stage_calls(planted),
        vec!["1: bake_prepared(", "3: quantize::quantize("]
    );
}
