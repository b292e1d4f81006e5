//! The checked-in JS and Python modules are what the table and constants generate now: a
//! default or constant changed in the Rust only, or in a port's module only (by hand), fails
//! here. `FURBAKE_UPDATE_PORTS=1 cargo test -p furbake-technique --test ports` rewrites them.

use std::path::PathBuf;

use furbake_technique::ports;

fn repo_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// What the error says to do.
const REGENERATE: &str = "Change the Rust in crates/furbake-technique, then run FURBAKE_UPDATE_PORTS=1 cargo test -p furbake-technique --test ports";

/// Compares (or, with the switch, rewrites) one checked-in module.
fn check(path: &str, generated: &str) {
    if let Err(e) = ports::check_or_update(&repo_root().join(path), generated, REGENERATE) {
        panic!("{e}");
    }
}

#[test]
fn the_javascript_module_is_current() {
    check(ports::JS_PATH, &ports::javascript());
}

#[test]
fn the_python_module_is_current() {
    check(ports::PYTHON_PATH, &ports::python());
}

/// The control: the checked-in JS module with one default edited by hand (sss_intensity's),
/// and the Python one with a spring constant edited, both fail the comparison, naming the line.
#[test]
fn a_default_edited_by_hand_in_one_module_is_caught() {
    for (path, generated, from, to) in [
        (
            ports::JS_PATH,
            ports::javascript(),
            "fallback: 0.6,",
            "fallback: 0.7,",
        ),
        (
            ports::PYTHON_PATH,
            ports::python(),
            "SPRING_HZ = 1.5",
            "SPRING_HZ = 2.0",
        ),
    ] {
        let file = repo_root().join(path);
        let caught = furbake_technique::ports::hand_edit_is_caught(&file, &generated, from, to);
        caught.unwrap_or_else(|e| panic!("{e}"));
    }
}

/// The ports' own sources (not the generated modules) under `engines/`.
fn port_sources() -> Vec<PathBuf> {
    let mut out = Vec::new();
    for dir in [
        "engines/three",
        "engines/blender/furbake_blender",
        "engines/bevy/src",
    ] {
        for entry in std::fs::read_dir(repo_root().join(dir)).unwrap() {
            let path = entry.unwrap().path();
            let generated = [ports::JS_PATH, ports::PYTHON_PATH]
                .iter()
                .any(|g| path.ends_with(g.rsplit('/').next().unwrap()));
            let source = matches!(
                path.extension().and_then(|e| e.to_str()),
                Some("js" | "py" | "rs" | "html" | "wgsl")
            );
            if source && !generated {
                out.push(path);
            }
        }
    }
    out
}

/// A port that types a default or constant again (instead of reading its generated module or
/// the crate) would drift from the table unseen: none of the table's vec3 defaults, the sun's
/// radiance, the spring's sub-step or the length-scaled defaults appear as text in a port.
#[test]
fn no_port_types_the_tables_defaults_again() {
    let mut needles: Vec<String> = furbake_technique::params::PARAMS
        .iter()
        .filter_map(|p| match p.default {
            furbake_technique::params::ParamValue::Vec3([x, y, z])
                if !(x == y && y == z && x == 1.0) =>
            {
                Some(format!("{x}, {y}, {z}"))
            }
            _ => None,
        })
        .collect();
    let [r, g, b] = furbake_technique::scene::SUN_RADIANCE;
    needles.push(format!("{r}, {g}, {b}"));
    needles.extend(["1 / 240", "1.0 / 240", "fallback: 0", "fallback: 1"].map(String::from));
    for k in [
        furbake_technique::params::GRAVITY_PER_LENGTH,
        furbake_technique::params::MOVEMENT_PER_LENGTH,
    ] {
        needles.push(format!("{k} * length"));
        needles.push(format!("{k} * self.length"));
    }
    let sources = port_sources();
    assert!(sources.len() > 10, "found the ports: {sources:?}");
    for path in sources {
        let text = std::fs::read_to_string(&path).unwrap();
        for n in &needles {
            assert!(
                !text.contains(n.as_str()),
                "{} types `{n}`: read it from the generated module or furbake_technique",
                path.display()
            );
        }
    }
}
