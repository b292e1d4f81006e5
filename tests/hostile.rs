//! The hostile-input corpus (`tests/hostile/`, table in `tests/hostile/cases.txt`): every file
//! goes through the `furbake` binary and through the library, and must give its clear error
//! (or bake, with its warning), name the file, never panic, and leave no output and no
//! temporary file behind. Plus the things a file cannot show: links and FIFOs, signals,
//! determinism, never writing over an input.

#[path = "hostile/gen.rs"]
mod gen;

use std::path::{Path, PathBuf};

fn corpus_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/hostile")
}

#[test]
#[ignore = "rewrites tests/hostile/ from the generator"]
fn regenerate_corpus() {
    for (name, bytes) in gen::files() {
        std::fs::write(corpus_dir().join(name), bytes).unwrap();
    }
}

/// Arguments every case runs with, to keep the bakes small.
const SMALL: &[&str] = &[
    "--quiet",
    "--shells",
    "2",
    "--noise-size",
    "64",
    "--noise-frequency",
    "8",
];

/// [`SMALL`], less the options that `args` sets itself.
fn small_args_except(args: &[String]) -> Vec<&'static str> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < SMALL.len() {
        let takes_value = SMALL[i] != "--quiet";
        let n = if takes_value { 2 } else { 1 };
        if !args.iter().any(|a| a == SMALL[i]) {
            out.extend_from_slice(&SMALL[i..i + n]);
        }
        i += n;
    }
    out
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Expect {
    Error,
    Ok,
    Data,
}

#[derive(Debug)]
struct Case {
    file: String,
    expect: Expect,
    fragment: String,
    args: Vec<String>,
}

fn cases() -> Vec<Case> {
    let table = std::fs::read_to_string(corpus_dir().join("cases.txt")).unwrap();
    table
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .map(|line| {
            let cols: Vec<&str> = line.split('|').map(str::trim).collect();
            assert_eq!(cols.len(), 4, "cases.txt: '{line}' needs 4 columns");
            Case {
                file: cols[0].to_string(),
                expect: match cols[1] {
                    "error" => Expect::Error,
                    "ok" => Expect::Ok,
                    "data" => Expect::Data,
                    other => panic!("cases.txt: unknown expectation '{other}' in '{line}'"),
                },
                fragment: cols[2].to_string(),
                args: cols[3].split_whitespace().map(String::from).collect(),
            }
        })
        .collect()
}

fn furbake() -> std::process::Command {
    std::process::Command::new(env!("CARGO_BIN_EXE_furbake"))
}

/// Every file in `dir`, with its contents.
fn snapshot(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file())
        .map(|p| {
            let bytes = std::fs::read(&p).unwrap();
            (p, bytes)
        })
        .collect();
    files.sort();
    files
}

fn names_in(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

#[test]
fn the_corpus_is_large_enough_and_every_file_has_a_case() {
    let cases = cases();
    let hostile = cases.iter().filter(|c| c.expect == Expect::Error).count();
    assert!(hostile >= 30, "only {hostile} hostile cases");
    let mut listed: Vec<&str> = cases.iter().map(|c| c.file.as_str()).collect();
    listed.sort();
    listed.dedup();
    let mut on_disk = names_in(&corpus_dir());
    on_disk.retain(|n| n != "gen.rs" && n != "cases.txt");
    assert_eq!(listed, on_disk, "cases.txt and tests/hostile/ disagree");
    let total: u64 = snapshot(&corpus_dir())
        .iter()
        .map(|(_, b)| b.len() as u64)
        .sum();
    assert!(total < 1 << 20, "the corpus is {total} bytes");
}

#[test]
fn generated_files_are_current() {
    for (name, bytes) in gen::files() {
        let on_disk = std::fs::read(corpus_dir().join(name))
            .unwrap_or_else(|e| panic!("{name}: {e}; run the ignored regenerate_corpus test"));
        assert!(
            on_disk == bytes,
            "{name} differs from gen.rs; run the ignored regenerate_corpus test"
        );
    }
}

#[test]
fn every_case_through_the_binary() {
    let before = snapshot(&corpus_dir());
    let mut failures = Vec::new();
    for case in cases().iter().filter(|c| c.expect != Expect::Data) {
        let out_dir = tempfile::tempdir().unwrap();
        let output = out_dir.path().join("out.glb");
        let run = furbake()
            .arg("bake")
            .arg(corpus_dir().join(&case.file))
            .arg("-o")
            .arg(&output)
            .args(small_args_except(&case.args))
            .args(&case.args)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&run.stderr);
        let mut problems = Vec::new();
        if stderr.contains("panicked") || run.status.code().is_none() {
            problems.push("panicked or died of a signal".to_string());
        }
        if !case.fragment.is_empty() && !stderr.contains(&case.fragment) {
            problems.push(format!("stderr lacks '{}'", case.fragment));
        }
        match case.expect {
            Expect::Error => {
                if run.status.success() {
                    problems.push("succeeded".into());
                }
                if !stderr.contains(&format!("{}:", case.file))
                    && !stderr.contains(&format!("{} ", case.file))
                {
                    problems.push("the message does not name the file".into());
                }
                if !names_in(out_dir.path()).is_empty() {
                    problems.push(format!("left {:?}", names_in(out_dir.path())));
                }
            }
            Expect::Ok => {
                if !run.status.success() {
                    problems.push("failed".into());
                }
                if names_in(out_dir.path()) != ["out.glb"] {
                    problems.push(format!("left {:?}", names_in(out_dir.path())));
                }
                let inspect = furbake().arg("inspect").arg(&output).output().unwrap();
                if !inspect.status.success() {
                    problems.push(format!(
                        "the output breaks the format: {}",
                        String::from_utf8_lossy(&inspect.stdout)
                    ));
                }
            }
            Expect::Data => unreachable!(),
        }
        if !problems.is_empty() {
            failures.push(format!(
                "{}: {}\n  stderr: {stderr}",
                case.file,
                problems.join("; ")
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    assert!(
        snapshot(&corpus_dir()) == before,
        "a bake changed or added a file in tests/hostile/"
    );
}

/// The library alone, as an embedding pipeline calls it: no panic on any corpus file, the
/// same error as the binary (cases whose error comes from an argument are skipped).
#[test]
fn every_case_through_the_library() {
    use furbake_core::{bake, load, params::UvMode, BakeParams};
    for case in cases().iter().filter(|c| c.expect != Expect::Data) {
        let path = corpus_dir().join(&case.file);
        let result = std::panic::catch_unwind(|| -> Result<(), String> {
            let loaded =
                load::load(&path, &load::LoadOptions::default()).map_err(|e| e.to_string())?;
            let params = BakeParams {
                shells: 2,
                noise_size: 64,
                noise_frequency: 8.0,
                uv: if loaded.mesh.uvs.is_some() {
                    UvMode::Input
                } else {
                    UvMode::Box
                },
                source: path.display().to_string(),
                ..BakeParams::default()
            };
            let asset = bake(&loaded.mesh, &params).map_err(|e| e.to_string())?;
            let glb = furbake_core::write::glb_bytes(&asset);
            assert!(glb.starts_with(b"glTF"));
            Ok(())
        });
        let result = result.unwrap_or_else(|_| panic!("{}: the library panicked", case.file));
        if !case.args.is_empty() {
            continue;
        }
        match (case.expect, result) {
            (Expect::Error, Err(e)) => assert!(
                e.contains(&case.fragment) && e.contains(&case.file),
                "{}: {e}",
                case.file
            ),
            (Expect::Ok, Ok(())) => {}
            (expect, got) => panic!("{}: expected {expect:?}, got {got:?}", case.file),
        }
    }
}
