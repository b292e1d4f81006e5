//! `furbake bake --budget SIZE` through the binary: the file fits, one more shell would not, a
//! budget under one shell is refused with nothing written (naming the noise texture where it is
//! most of the file), and `--shells` is refused beside it.

use std::path::Path;
use std::process::{Command, Output};

fn furbake(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_furbake"))
        .current_dir(dir)
        .args(args)
        .output()
        .unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn the_budget_bake_fits_and_one_more_shell_would_not() {
    let dir = tempfile::tempdir().unwrap();
    let budget = 1_200_000u64; // --budget 1.2M
    let o = furbake(
        dir.path(),
        &["bake", "--budget", "1.2M", "-o", "b.glb", "--json"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let b = &json["budget"];
    let shells = b["shells"].as_u64().unwrap();
    let written = std::fs::metadata(dir.path().join("b.glb")).unwrap().len();
    assert!(written <= budget, "{written} bytes over {budget}");
    assert_eq!(b["bytes"].as_u64(), Some(written));
    assert_eq!(json["shells"].as_u64(), Some(shells));
    assert_eq!(b["encoding"], "--quantize --compress");
    assert_eq!(b["flip"]["scene"], "sphere");
    assert!(b["flip"]["front"].as_f64().unwrap() > 0.0);

    let more = (shells + 1).to_string();
    let args = [
        "bake",
        "--shells",
        &more,
        "--quantize",
        "--compress",
        "-o",
        "c.glb",
        "-q",
    ];
    let o = furbake(dir.path(), &args);
    assert!(o.status.success(), "{}", stderr(&o));
    let over = std::fs::metadata(dir.path().join("c.glb")).unwrap().len();
    assert!(
        over > budget,
        "{more} shells write {over} bytes, under {budget}"
    );
}

#[test]
fn a_budget_under_one_shell_is_refused_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let o = furbake(dir.path(), &["bake", "--budget", "50K", "-o", "small.glb"]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(
        e.contains("small.glb")
            && e.contains("--budget 50.0 KB (50000 bytes)")
            && e.contains("smallest output possible: 1 shell"),
        "{e}"
    );
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[test]
fn budget_and_shells_together_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let o = furbake(dir.path(), &["bake", "--budget", "1M", "--shells", "8"]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("'--budget <SIZE>' cannot be used with '--shells"),
        "{}",
        stderr(&o)
    );
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

/// A tiny input (the 24-vertex cube) whose noise texture alone is over the budget: the refusal
/// says so and names the flags that shrink it, and with a smaller texture the same budget fits.
#[test]
fn a_budget_the_noise_texture_alone_breaks_says_so_and_a_smaller_texture_fits() {
    let dir = tempfile::tempdir().unwrap();
    let cube = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/cube.obj");
    let cube = cube.to_str().unwrap();
    let o = furbake(
        dir.path(),
        &["bake", cube, "--budget", "150K", "-o", "a.glb"],
    );
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(
        e.contains("its noise texture alone is") && e.contains("--noise-size"),
        "{e}"
    );
    let args = ["bake", cube, "--budget", "150K", "--noise-size", "256"];
    let o = furbake(dir.path(), &[&args[..], &["-o", "b.glb"]].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    let bytes = std::fs::metadata(dir.path().join("b.glb")).unwrap().len();
    assert!(bytes <= 150_000, "{bytes} bytes");
}
