//! The documents against the files they describe: the figures README.md and docs/study.md
//! quote are the ones in the study's CSVs and log (`furbake_study::quoted`), the committed CSVs
//! parse with every column filled, and docs/technique.md links to code that exists.
//!
//! After re-running `furbake study` or the bench, rewrite the quoted blocks with
//! `FURBAKE_UPDATE_QUOTED=1 cargo test -p furbake-study --test docs`.

use std::path::{Path, PathBuf};

use furbake_study::{chart, csv::Table, quoted};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The files with quoted blocks.
const QUOTING: [&str; 2] = ["README.md", "docs/study.md"];

#[test]
fn the_committed_study_files_parse_with_every_column() {
    let docs = repo().join("docs");
    // Every CSV: a header and rows of its width.
    for entry in std::fs::read_dir(&docs).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "csv") {
            let t = Table::read(&path).unwrap_or_else(|e| panic!("{e:#}"));
            assert!(!t.rows.is_empty(), "{}: no rows", path.display());
        }
    }
    let t = Table::read(&docs.join("study_chart.csv")).unwrap();
    let rows = chart::Row::from_table(&t).unwrap();
    let min = furbake_core::bake::auto::MIN_AUTO_SHELLS;
    for r in &rows {
        assert!(r.auto_shells >= min, "auto below its floor: {r:?}");
        assert!(
            r.fur_px > 0.0 && r.file_bytes > 0 && r.frame_ms > 0.0,
            "{r:?}"
        );
        assert!((0.0..=1.0).contains(&r.error.dssim), "{r:?}");
        assert!(r.error.flip > 0.0 && r.error.flip <= 1.0, "{r:?}");
    }
    // Every scene and view has both fin settings at every count.
    let n = |f: bool| rows.iter().filter(|r| r.fins == f).count();
    assert_eq!(n(false), n(true));
}

#[test]
fn quoted_figures_are_the_files_figures() {
    let root = repo();
    let sources = quoted::Sources::read(&root.join("docs")).unwrap_or_else(|e| panic!("{e:#}"));
    let blocks = quoted::blocks(&sources).unwrap_or_else(|e| panic!("{e:#}"));
    let update = std::env::var("FURBAKE_UPDATE_QUOTED").as_deref() == Ok("1");
    let mut stale = Vec::new();
    let mut used = Vec::new();
    for file in QUOTING {
        let path = root.join(file);
        let text = std::fs::read_to_string(&path).unwrap();
        used.extend(quoted::names_in(&text));
        let fresh = quoted::rewrite(&text, &blocks).unwrap_or_else(|e| panic!("{file}: {e:#}"));
        if fresh != text {
            if update {
                std::fs::write(&path, &fresh).unwrap();
            } else {
                let old = text.lines().collect::<Vec<_>>();
                let first = fresh
                    .lines()
                    .zip(&old)
                    .find(|(a, b)| a != *b)
                    .map(|(a, b)| format!("\n  committed: {b}\n  from data: {a}"))
                    .unwrap_or_default();
                stale.push(format!("{file}{first}"));
            }
        }
    }
    assert!(
        stale.is_empty(),
        "quoted figures differ from docs/*.csv and docs/study_run.log (rewrite them with \
         FURBAKE_UPDATE_QUOTED=1 cargo test -p furbake-study --test docs):\n{}",
        stale.join("\n")
    );
    for name in blocks.keys() {
        assert!(
            used.iter().any(|u| u == name),
            "the quoted block `{name}` is in no document"
        );
    }
}

#[test]
fn rewrite_replaces_only_the_marked_text() {
    let blocks = [("a", "new\ntext".to_string())].into_iter().collect();
    let doc = "before\n<!-- quoted:a -->\nold\n<!-- /quoted:a -->\nafter\n";
    assert_eq!(
        quoted::rewrite(doc, &blocks).unwrap(),
        "before\n<!-- quoted:a -->\nnew\ntext\n<!-- /quoted:a -->\nafter\n"
    );
    assert!(quoted::rewrite("<!-- quoted:b -->x<!-- /quoted:b -->", &blocks).is_err());
    assert!(quoted::rewrite("<!-- quoted:a -->x", &blocks).is_err());
    assert_eq!(quoted::sig2(0.0684), "0.068");
    assert_eq!(quoted::sig2(0.28), "0.28");
    assert_eq!(quoted::sig2(1.414), "1.4");
    assert_eq!(quoted::sig2(37.2), "37");
}

/// Every `[`name`](../path)` link of docs/technique.md: the file exists, and a name that looks
/// like a function is defined in it.
#[test]
fn technique_md_links_to_code_that_exists() {
    let root = repo();
    let text = std::fs::read_to_string(root.join("docs/technique.md")).unwrap();
    let mut checked = 0;
    let mut rest = text.as_str();
    while let Some(i) = rest.find("](../") {
        let label_start = rest[..i].rfind('[').unwrap();
        let label = &rest[label_start + 1..i];
        let after = &rest[i + "](../".len()..];
        let end = after.find(')').unwrap();
        let rel = &after[..end];
        rest = &after[end..];
        let path = root.join(rel);
        let code = std::fs::read_to_string(&path)
            .unwrap_or_else(|e| panic!("docs/technique.md links to {rel}: {e}"));
        let name = label.trim_matches('`');
        let is_ident = label.starts_with('`')
            && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
            && !name.contains('.');
        if is_ident {
            let defined = ["fn ", "struct ", "const ", "enum "]
                .iter()
                .any(|k| code.contains(&format!("{k}{name}")));
            assert!(
                defined,
                "docs/technique.md: `{name}` is not defined in {rel}"
            );
            checked += 1;
        }
    }
    assert!(checked > 30, "only {checked} code links checked");
}

/// A clone from a code host has no `../shared/docs`: nothing may point there.
#[test]
fn nothing_cites_the_shared_docs_folder() {
    let needle = ["shared", "docs"].join("/");
    let mut hits = Vec::new();
    let mut stack = vec![repo()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            let name = path.file_name().unwrap().to_string_lossy().to_string();
            if path.is_dir() {
                if !(matches!(name.as_str(), "target" | "node_modules" | "shared")
                    || name.starts_with('.'))
                {
                    stack.push(path);
                }
            } else if path.metadata().is_ok_and(|m| m.len() < 4 << 20) {
                let Ok(text) = std::fs::read_to_string(&path) else {
                    continue;
                };
                if text.contains(&needle) && !path.ends_with("tests/docs.rs") {
                    hits.push(path.display().to_string());
                }
            }
        }
    }
    assert!(hits.is_empty(), "these files cite {needle}: {hits:?}");
}

/// `--budget`'s calibration, compiled into the core (`bake/flip_chart.csv`), is the committed
/// chart's: a study run that moves the chart fails here until the copy is rewritten
/// (`FURBAKE_UPDATE_QUOTED=1`, with the quoted figures).
#[test]
fn the_cores_flip_calibration_is_the_committed_chart() {
    use furbake_core::bake::flip_chart;
    let chart = std::fs::read_to_string(repo().join(flip_chart::SOURCE)).unwrap();
    let fresh = flip_chart::calibration_csv(&flip_chart::parse(&chart).unwrap());
    let copy = repo().join("crates/furbake-core/src/bake/flip_chart.csv");
    if std::env::var("FURBAKE_UPDATE_QUOTED").as_deref() == Ok("1") && fresh != flip_chart::CHART {
        std::fs::write(&copy, &fresh).unwrap();
        return;
    }
    assert_eq!(
        flip_chart::CHART,
        fresh,
        "{} differs from {}'s calibration rows (rewrite it with FURBAKE_UPDATE_QUOTED=1 cargo \
         test -p furbake-study --test docs)",
        copy.display(),
        flip_chart::SOURCE
    );
    assert!(flip_chart::rows().len() >= 2 * 2 * 4);
}

/// The chart's file sizes are what the current baker writes for the sphere scene: a change to
/// the bake that the committed study does not reflect fails here (re-run `furbake study`).
#[test]
fn the_charted_file_sizes_are_the_current_bakes() {
    let t = Table::read(&repo().join("docs/study_chart.csv")).unwrap();
    let rows = chart::Row::from_table(&t).unwrap();
    let sphere = furbake_study::scene::sphere_scene();
    let mut checked = 0;
    for r in rows
        .iter()
        .filter(|r| r.scene == "sphere" && r.view == "front")
    {
        let b = furbake_study::scene::bake_scene(&sphere, r.shells, r.fins).unwrap();
        assert_eq!(
            b.file_bytes, r.file_bytes,
            "sphere, {} shells, fins {}: the bake writes {} bytes, docs/study_chart.csv says {}",
            r.shells, r.fins, b.file_bytes, r.file_bytes
        );
        assert_eq!(b.view.positions.len(), r.vertices, "{r:?}");
        checked += 1;
    }
    assert!(checked >= 2, "no sphere rows in docs/study_chart.csv");
}

/// The committed chart (`docs/study_chart.csv`): against its reference (the ray-marched volume
/// for the sphere, the converged shell render for the Fox) the FLIP error falls with every
/// charted step of N from the authored count (32) on, with and without fins, in every view (a
/// step at the converged floor may rise by less than `chart::FLAT_FLIP`), and no count below
/// it comes closer: a strands shell integrates its slab along the view ray, so fewer shells
/// keep the authored look rather than beat it (docs/technique.md "A shell stands for its slab").
#[test]
fn the_charted_error_falls_with_every_shell_count_from_the_authored_one() {
    let t = Table::read(&repo().join("docs/study_chart.csv")).unwrap();
    let rows = chart::Row::from_table(&t).unwrap();
    let mut keys: Vec<(String, String, bool)> = Vec::new();
    for r in &rows {
        let k = (r.scene.clone(), r.view.clone(), r.fins);
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    assert_eq!(keys.len(), 12, "2 scenes x 3 views x 2 fin settings");
    let authored = chart::AUTHORED_SHELLS;
    for (sc, v, fins) in keys {
        let mut c: Vec<&chart::Row> = rows
            .iter()
            .filter(|r| r.scene == sc && r.view == v && r.fins == fins)
            .collect();
        c.sort_by_key(|r| r.shells);
        let e: Vec<(u32, f32)> = c.iter().map(|r| (r.shells, r.error.flip)).collect();
        assert!(
            c.first().is_some_and(|r| r.shells == 2) && chart::falls_from(&c, authored),
            "{sc} {v} fins {fins}: FLIP must fall with N from {authored} shells: {e:?}"
        );
        // Strictly up to 64: only the last step may sit at the floor.
        assert!(
            c.windows(2)
                .filter(|w| w[0].shells >= authored && w[1].shells <= 64)
                .all(|w| w[1].error.flip < w[0].error.flip),
            "{sc} {v} fins {fins}: {e:?}"
        );
        let at_authored = c.iter().find(|r| r.shells == authored).unwrap().error.flip;
        assert!(
            c.iter()
                .filter(|r| r.shells < authored)
                .all(|r| r.error.flip > at_authored),
            "{sc} {v} fins {fins}: a count below {authored} is closer than {authored}: {e:?}"
        );
        let reference = if sc == "sphere" {
            chart::Reference::RayMarch
        } else {
            chart::Reference::Shells
        };
        assert!(c.iter().all(|r| r.reference == reference), "{sc}: {c:?}");
    }
    assert!(chart::falling_from(&rows).is_some_and(|n| n <= authored));
}

/// `--shells auto`, as the core picks it now from each view's fur length on screen, reaches the
/// authored look in every view of the committed chart: its FLIP is within
/// `chart::AUTO_FLIP_OVER_AUTHORED` of the authored count's. A fixed quarter of the authored
/// count (8 shells) misses it somewhere, so the limit can fail. `auto` is also what the chart
/// marks (a change to the rule that the committed study does not reflect fails here).
#[test]
fn shells_auto_reaches_the_authored_look_in_every_view() {
    use furbake_core::bake::auto::{auto_shells, DEFAULT_MAX_GAP_PX};
    let t = Table::read(&repo().join("docs/study_chart.csv")).unwrap();
    let rows = chart::Row::from_table(&t).unwrap();
    let looks = chart::auto_look(&rows, None).per_view;
    assert_eq!(looks.len(), 6, "every view: {looks:?}");
    for (sc, v, charted_auto, ratio) in &looks {
        let r = rows
            .iter()
            .find(|r| &r.scene == sc && &r.view == v && !r.fins)
            .unwrap();
        let auto = auto_shells(r.fur_px, DEFAULT_MAX_GAP_PX).shells;
        assert_eq!(
            auto, *charted_auto,
            "{sc} {v}: the core picks {auto} for {} px, the chart says {charted_auto} (re-run \
             `furbake study`)",
            r.fur_px
        );
        assert!(
            *ratio <= chart::AUTO_FLIP_OVER_AUTHORED,
            "{sc} {v}: auto's {auto} shells err {ratio:.3} x the authored count's"
        );
    }
    let quarter = chart::AUTHORED_SHELLS / 4;
    let control = chart::auto_look(&rows, Some(quarter)).per_view;
    assert!(
        control
            .iter()
            .any(|(_, _, _, ratio)| *ratio > chart::AUTO_FLIP_OVER_AUTHORED),
        "{quarter} shells in every view would pass too: {control:?}"
    );
}

/// Rewrites `docs/study_chart.csv`'s file sizes with what the current baker writes, leaving
/// every other figure as the study measured it: for a change to the bake's bytes alone (the
/// noise PNG's encoding, issue 22) that changes no picture; any other change re-runs
/// `furbake study`. Run with
/// `cargo test -p furbake-study --test docs -- --ignored rewrite_the_charted_file_sizes`, then
/// `FURBAKE_UPDATE_QUOTED=1 cargo test -p furbake-study --test docs quoted` for the quotes.
#[test]
#[ignore = "rewrites docs/study_chart.csv"]
fn rewrite_the_charted_file_sizes() {
    let path = repo().join("docs/study_chart.csv");
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    let column = |name: &str| header.split(',').position(|c| c == name).unwrap();
    let (scene, fins, shells, bytes) = (
        column("scene"),
        column("fins"),
        column("shells"),
        column("file_bytes"),
    );
    let sphere = furbake_study::scene::sphere_scene();
    let fox = furbake_study::scene::fox_scene(&repo().join("../shared/assets/Fox.glb")).unwrap();
    let mut sizes = std::collections::HashMap::new();
    let mut out = vec![header.to_string()];
    for line in lines {
        let mut fields: Vec<String> = line.split(',').map(String::from).collect();
        let key = (
            fields[scene].clone(),
            fields[shells].parse::<u32>().unwrap(),
            fields[fins] == "true",
        );
        let size = *sizes.entry(key.clone()).or_insert_with(|| {
            let s = if key.0 == "sphere" { &sphere } else { &fox };
            furbake_study::scene::bake_scene(s, key.1, key.2)
                .unwrap()
                .file_bytes
        });
        fields[bytes] = size.to_string();
        out.push(fields.join(","));
    }
    std::fs::write(&path, out.join("\n") + "\n").unwrap();
}
