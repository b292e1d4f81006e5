//! The hostile-input corpus (`tests/hostile/`, table in `tests/hostile/cases.txt`): every file
//! goes through the `furbake` binary and through the library, and must give its clear error
//! (or bake, with its warning), name the file, never panic, and leave no output and no
//! temporary file behind. Plus the things a file cannot show: links and FIFOs, signals,
//! determinism, never writing over an input.

#[path = "hostile/gen.rs"]
mod gen;

mod common;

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
                // A refusal of the output's size names the output (issue 9), any other the input.
                let named = if case.fragment.starts_with("the output would be") {
                    stderr.contains(&format!("{}:", output.display()))
                } else {
                    stderr.contains(&format!("{}:", case.file))
                        || stderr.contains(&format!("{} ", case.file))
                };
                if !named {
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
                // What survives hostile input is a glTF with no error or warning that the input
                // (whose own data is carried unchanged) did not already have.
                let input = corpus_dir().join(&case.file);
                let input_codes: Vec<String> = if case.file.ends_with(".obj") {
                    Vec::new()
                } else {
                    common::validate(&[input.as_path()])
                        .into_iter()
                        .flat_map(|r| r.messages)
                        .filter(|m| m["severity"].as_u64() <= Some(1))
                        .filter_map(|m| m["code"].as_str().map(String::from))
                        .collect()
                };
                for r in common::validate(&[output.as_path()]) {
                    let new: Vec<_> = r
                        .messages
                        .iter()
                        .filter(|m| {
                            m["severity"].as_u64() <= Some(1)
                                && !input_codes.iter().any(|c| m["code"].as_str() == Some(c))
                        })
                        .collect();
                    if !new.is_empty() {
                        problems.push(format!("validator: new errors or warnings: {new:?}"));
                    }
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
    use furbake_core::pipeline::{run, Input, Silent};
    use furbake_core::{params::UvMode, BakeParams, Shells};
    for case in cases().iter().filter(|c| c.expect != Expect::Data) {
        let path = corpus_dir().join(&case.file);
        let result = std::panic::catch_unwind(|| -> Result<(), String> {
            let params = BakeParams {
                shells: Shells::Fixed(2),
                noise_size: Some(64),
                noise_frequency: 8.0,
                uv: UvMode::InputOrBox,
                ..BakeParams::default()
            };
            let baked =
                run(Input::File(path.clone()), &params, &mut Silent).map_err(|e| e.to_string())?;
            let glb = furbake_core::write::glb_bytes(&baked.scene);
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

/// A folder holding the valid quad as `name.gltf` + `name.bin` (external buffer).
fn quad_with_external_buffer(dir: &Path, name: &str) -> PathBuf {
    let bin = format!("{name}.bin");
    std::fs::write(dir.join(&bin), gen::quad_bin()).unwrap();
    let gltf = dir.join(format!("{name}.gltf"));
    std::fs::write(
        &gltf,
        serde_json::to_vec(&gen::quad_json(Some(&bin))).unwrap(),
    )
    .unwrap();
    gltf
}

fn bake(input: &Path, output: &Path, extra: &[&str]) -> std::process::Output {
    furbake()
        .arg("bake")
        .arg(input)
        .arg("-o")
        .arg(output)
        .args(SMALL)
        .args(extra)
        .output()
        .unwrap()
}

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn temp_files_in(dir: &Path) -> Vec<String> {
    names_in(dir)
        .into_iter()
        .filter(|n| n.starts_with(".furbake-"))
        .collect()
}

#[cfg(unix)]
#[test]
fn a_link_out_of_the_folder_is_refused_unless_allowed() {
    let outside = tempfile::tempdir().unwrap();
    std::fs::write(outside.path().join("secret.bin"), gen::quad_bin()).unwrap();
    let assets = tempfile::tempdir().unwrap();
    std::os::unix::fs::symlink(
        outside.path().join("secret.bin"),
        assets.path().join("link.bin"),
    )
    .unwrap();
    let input = assets.path().join("linked.gltf");
    std::fs::write(
        &input,
        serde_json::to_vec(&gen::quad_json(Some("link.bin"))).unwrap(),
    )
    .unwrap();
    let out = tempfile::tempdir().unwrap();
    let refused = bake(&input, &out.path().join("o.glb"), &[]);
    assert!(!refused.status.success());
    let e = stderr(&refused);
    assert!(
        e.contains("linked.gltf") && e.contains("outside the asset's folder"),
        "{e}"
    );
    assert!(names_in(out.path()).is_empty());
    let allowed = bake(&input, &out.path().join("o.glb"), &["--allow-outside"]);
    assert!(allowed.status.success(), "{}", stderr(&allowed));
}

/// Run `cmd`, killing it if it has not finished in 20 s (a FIFO read would block forever).
fn run_bounded(cmd: &mut std::process::Command) -> std::process::Output {
    let child = cmd
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let id = child.id();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || tx.send(child.wait_with_output().unwrap()));
    match rx.recv_timeout(std::time::Duration::from_secs(20)) {
        Ok(o) => o,
        Err(_) => {
            let _ = std::process::Command::new("kill")
                .args(["-KILL", &id.to_string()])
                .status();
            panic!("furbake hung");
        }
    }
}

#[cfg(unix)]
#[test]
fn fifos_and_folders_are_never_read() {
    let dir = tempfile::tempdir().unwrap();
    let mkfifo = |p: &Path| {
        let ok = std::process::Command::new("mkfifo")
            .arg(p)
            .status()
            .unwrap()
            .success();
        assert!(ok, "mkfifo {}", p.display());
    };
    let fifo_input = dir.path().join("pipe.glb");
    mkfifo(&fifo_input);
    mkfifo(&dir.path().join("pipe.bin"));
    let fifo_buffer = dir.path().join("fifo_buffer.gltf");
    std::fs::write(
        &fifo_buffer,
        serde_json::to_vec(&gen::quad_json(Some("pipe.bin"))).unwrap(),
    )
    .unwrap();
    let folder_input = dir.path().join("folder.obj");
    std::fs::create_dir(&folder_input).unwrap();
    let out = tempfile::tempdir().unwrap();
    for (input, name) in [
        (&fifo_input, "pipe.glb"),
        (&fifo_buffer, "pipe.bin"),
        (&folder_input, "folder.obj"),
    ] {
        let o = run_bounded(
            furbake()
                .arg("bake")
                .arg(input)
                .arg("-o")
                .arg(out.path().join("o.glb"))
                .args(SMALL),
        );
        let e = stderr(&o);
        assert!(!o.status.success() && !e.contains("panicked"), "{e}");
        assert!(
            e.contains(name) && e.contains("is not a regular file"),
            "{e}"
        );
    }
    assert!(names_in(out.path()).is_empty());
}

#[test]
fn never_writes_over_an_input_image() {
    // The case: a .gltf whose base colour is an external out.png, baked to out.gltf.
    // The output's own files are out.bin, out_noise.png and the copy out_0_out.png; the input's
    // image is never written.
    let dir = tempfile::tempdir().unwrap();
    let input = quad_with_external_buffer(dir.path(), "fox");
    let mut json = gen::quad_json(Some("fox.bin"));
    json["images"] = serde_json::json!([{ "uri": "out.png" }]);
    json["textures"] = serde_json::json!([{ "source": 0 }]);
    json["materials"] =
        serde_json::json!([{ "pbrMetallicRoughness": { "baseColorTexture": { "index": 0 } } }]);
    json["meshes"][0]["primitives"][0]["material"] = serde_json::json!(0);
    std::fs::write(&input, serde_json::to_vec(&json).unwrap()).unwrap();
    let img = image::RgbaImage::from_pixel(4, 4, image::Rgba([10, 200, 30, 255]));
    img.save(dir.path().join("out.png")).unwrap();
    let png = std::fs::read(dir.path().join("out.png")).unwrap();
    let before = snapshot(dir.path());
    let o = bake(&input, &dir.path().join("copy.gltf"), &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    // The carried copy is the input's image, byte for byte.
    assert_eq!(
        std::fs::read(dir.path().join("copy_0_out.png")).unwrap(),
        png
    );
    // An output whose noise would be the input's image is refused, and nothing is written.
    std::fs::copy(dir.path().join("out.png"), dir.path().join("out_noise.png")).unwrap();
    json["images"] = serde_json::json!([{ "uri": "out_noise.png" }]);
    std::fs::write(&input, serde_json::to_vec(&json).unwrap()).unwrap();
    let before = {
        let _ = before;
        snapshot(dir.path())
    };
    let o = bake(&input, &dir.path().join("out.gltf"), &[]);
    let e = stderr(&o);
    assert!(
        !o.status.success() && e.contains("furbake never overwrites its input"),
        "{e}"
    );
    assert!(e.contains("out_noise.png"), "{e}");
    assert!(
        snapshot(dir.path()) == before,
        "an input changed or a file was written"
    );
}

#[test]
fn never_writes_over_an_input_or_its_buffers() {
    let dir = tempfile::tempdir().unwrap();
    let input = quad_with_external_buffer(dir.path(), "a");
    // b.gltf would write b.bin and b.png: make the input's buffer b.bin.
    std::fs::rename(dir.path().join("a.bin"), dir.path().join("b.bin")).unwrap();
    std::fs::write(
        &input,
        serde_json::to_vec(&gen::quad_json(Some("b.bin"))).unwrap(),
    )
    .unwrap();
    let before = snapshot(dir.path());
    for output in [
        dir.path().join("b.gltf"),
        dir.path().join("a.gltf"),
        dir.path().join(".").join("a.gltf"),
    ] {
        let o = bake(&input, &output, &[]);
        let e = stderr(&o);
        assert!(!o.status.success(), "{}", output.display());
        assert!(e.contains("furbake never overwrites its input"), "{e}");
    }
    assert!(snapshot(dir.path()) == before, "an input changed");
}

#[test]
fn an_existing_output_is_replaced_atomically_by_default() {
    let out = tempfile::tempdir().unwrap();
    let output = out.path().join("o.glb");
    std::fs::write(&output, b"an older bake").unwrap();
    let o = bake(&corpus_dir().join("ok_quad.glb"), &output, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(std::fs::read(&output).unwrap().starts_with(b"glTF"));
    assert_eq!(names_in(out.path()), ["o.glb"]);
    // A failed bake leaves the old output as it was.
    let o = bake(&corpus_dir().join("truncated.glb"), &output, &[]);
    assert!(!o.status.success());
    assert!(std::fs::read(&output).unwrap().starts_with(b"glTF"));
    assert_eq!(names_in(out.path()), ["o.glb"]);
}

#[test]
fn output_is_byte_identical_across_runs_and_thread_counts() {
    let out = tempfile::tempdir().unwrap();
    let inputs: [(&str, Option<PathBuf>, &[&str]); 3] = [
        ("demo", None, &["--shells", "24"]),
        (
            "obj",
            Some(corpus_dir().join("ok_quad.obj")),
            &["--uv", "box"],
        ),
        (
            "glb",
            Some(corpus_dir().join("ok_quad.glb")),
            &["--noise", "strands"],
        ),
    ];
    for (label, input, extra) in inputs {
        let mut outputs = Vec::new();
        for (run, threads) in ["1", "2", "4", "2"].iter().enumerate() {
            let path = out.path().join(format!("{label}-{run}.glb"));
            let mut cmd = furbake();
            cmd.arg("bake");
            if let Some(i) = &input {
                cmd.arg(i);
            }
            let o = cmd
                .arg("-o")
                .arg(&path)
                .args(["--quiet", "--noise-size", "128"])
                .args(extra)
                .env("RAYON_NUM_THREADS", threads)
                .output()
                .unwrap();
            assert!(o.status.success(), "{}", stderr(&o));
            outputs.push(std::fs::read(&path).unwrap());
        }
        for (i, o) in outputs.iter().enumerate() {
            assert!(o == &outputs[0], "{label}: run {i} differs from run 0");
        }
    }
}

/// Start a bake big enough that its write takes a while; return it once its temporary file
/// exists (or `None` if it finished before one was seen).
#[cfg(unix)]
fn bake_caught_writing(out: &Path) -> Option<std::process::Child> {
    let mut child = furbake()
        .args(["bake", "-o"])
        .arg(out.join("big.glb"))
        .args(["--quiet", "--shells", "256"])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let started = std::time::Instant::now();
    loop {
        if !temp_files_in(out).is_empty() {
            return Some(child);
        }
        if child.try_wait().unwrap().is_some() {
            return None;
        }
        assert!(started.elapsed().as_secs() < 60, "the bake never wrote");
        std::thread::sleep(std::time::Duration::from_micros(200));
    }
}

#[cfg(unix)]
fn signal(child: &std::process::Child, sig: &str) {
    let ok = std::process::Command::new("kill")
        .args([sig, &child.id().to_string()])
        .status()
        .unwrap()
        .success();
    assert!(ok);
}

#[cfg(unix)]
#[test]
fn an_interrupted_bake_leaves_no_file_behind() {
    for sig in ["-INT", "-TERM"] {
        let mut caught = false;
        for _ in 0..5 {
            let out = tempfile::tempdir().unwrap();
            let Some(child) = bake_caught_writing(out.path()) else {
                continue;
            };
            signal(&child, sig);
            let o = child.wait_with_output().unwrap();
            let names = names_in(out.path());
            assert!(
                o.status.code() == Some(130) || o.status.success(),
                "{sig}: {:?} {}",
                o.status,
                stderr(&o)
            );
            if names.is_empty() {
                caught = true;
                assert_eq!(o.status.code(), Some(130));
            } else {
                // The rename won the race: then the output is whole, and nothing else is left.
                assert_eq!(names, ["big.glb"], "{sig}");
                let inspect = furbake()
                    .arg("inspect")
                    .arg(out.path().join("big.glb"))
                    .output()
                    .unwrap();
                assert!(inspect.status.success(), "{sig}: a partial output");
            }
        }
        assert!(caught, "{sig} never arrived during a write");
    }
}

#[cfg(target_os = "linux")]
#[test]
fn a_killed_bakes_temp_file_is_removed_by_the_next_bake() {
    let out = tempfile::tempdir().unwrap();
    let mut orphan = None;
    for _ in 0..5 {
        let Some(mut child) = bake_caught_writing(out.path()) else {
            continue;
        };
        signal(&child, "-KILL");
        child.wait().unwrap();
        if let Some(t) = temp_files_in(out.path()).pop() {
            orphan = Some(t);
            break;
        }
    }
    // SIGKILL runs no code: the temporary file stays (documented), never the output.
    let orphan = orphan.expect("SIGKILL never arrived during a write");
    assert!(!out.path().join("big.glb").exists());
    // Orphans are removed once a minute old; age this one.
    let old = std::time::SystemTime::now() - std::time::Duration::from_secs(120);
    std::fs::File::options()
        .write(true)
        .open(out.path().join(&orphan))
        .unwrap()
        .set_modified(old)
        .unwrap();
    let o = bake(
        &corpus_dir().join("ok_quad.glb"),
        &out.path().join("next.glb"),
        &[],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(names_in(out.path()), ["next.glb"]);
}
