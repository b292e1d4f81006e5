//! The checked-in JS and Python name modules are what `furbake_core::format` generates now: a
//! name changed in format.rs only, or in a port's module only (by hand), fails here.
//! `FURBAKE_UPDATE_PORTS=1 cargo test -p furbake-core --test format_ports` rewrites them (the
//! switch furbake-technique's `tests/ports.rs` uses for the technique's modules).

use std::path::PathBuf;

use furbake_core::format::ports;

fn repo_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// What the error says to do.
const REGENERATE: &str = "Change crates/furbake-core/src/format.rs, then run FURBAKE_UPDATE_PORTS=1 cargo test -p furbake-core --test format_ports";

/// Compares (or, with the switch, rewrites) one checked-in module.
fn check(path: &str, generated: &str) {
    let file = repo_root().join(path);
    if let Err(e) = furbake_technique::ports::check_or_update(&file, generated, REGENERATE) {
        panic!("{e}");
    }
}

#[test]
fn the_javascript_name_module_is_current() {
    check(ports::JS_PATH, &ports::javascript());
}

#[test]
fn the_python_name_module_is_current() {
    check(ports::PYTHON_PATH, &ports::python());
}

/// The control: each checked-in module with one attribute name edited by hand fails the
/// comparison, naming the edited line.
#[test]
fn a_name_edited_by_hand_in_one_module_is_caught() {
    for (path, generated, from, to) in [
        (
            ports::JS_PATH,
            ports::javascript(),
            "FUR: '_FUR',",
            "FUR: '_FUR_DIR',",
        ),
        (
            ports::PYTHON_PATH,
            ports::python(),
            "\"COLOUR_UV\": \"TEXCOORD_3\",",
            "\"COLOUR_UV\": \"TEXCOORD_4\",",
        ),
    ] {
        let file = repo_root().join(path);
        let caught = furbake_technique::ports::hand_edit_is_caught(&file, &generated, from, to);
        caught.unwrap_or_else(|e| panic!("{e}"));
    }
}

/// Each port states the newest format version it was written against (it reads the names of
/// every version from its generated module): a new version, `format::FORMAT_VERSION` raised,
/// fails here until each port has been reviewed for it and its number raised.
#[test]
fn each_port_was_written_against_the_newest_format_version() {
    for (path, prefix, end) in [
        (
            "engines/three/furbake.js",
            "export const FORMAT_VERSION = ",
            ";",
        ),
        (
            "engines/blender/furbake_blender/format.py",
            "WRITTEN_FOR_VERSION = ",
            "",
        ),
    ] {
        let text = std::fs::read_to_string(repo_root().join(path)).unwrap();
        let line = text
            .lines()
            .find(|l| l.starts_with(prefix))
            .unwrap_or_else(|| panic!("{path} states `{prefix}N`"));
        let version: u32 = line[prefix.len()..]
            .trim_end_matches(end)
            .trim()
            .parse()
            .unwrap_or_else(|e| panic!("{path}: `{line}`: {e}"));
        assert_eq!(
            version,
            furbake_core::format::FORMAT_VERSION,
            "{path} was written against format version {version}: review it for the new \
             version, then raise its number"
        );
    }
}
