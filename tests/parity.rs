//! The parity table (README.md "Parity"): `tests/parity/make.sh` draws five cases with
//! `furbake view` and each port (three.js, Bevy, Blender Cycles) into docs/images/parity/; here
//! each port's picture is measured against the viewer's, and README's table must be the one
//! these pictures give (`FURBAKE_UPDATE_PARITY=1` rewrites it, as make.sh does).
//!
//! - **IoU**: the objects' overlap (a pixel is the object's where a channel differs from the
//!   corner's clear colour by more than 6 sRGB steps): the silhouette, fur included.
//! - **ΔE**: CIE76 difference of the mean colours (linear light, over the pixels both objects
//!   cover): the colour and brightness.
//! - **RMSE**: RGB RMSE (sRGB bytes, 0..1) over the pixels both objects cover: the shading.
//!
//! (The measures of furbake-bevy's own tests against the viewer, engines/bevy/README.md.)
//!
//! Every committed picture must also show its own case: its silhouette overlaps the viewer's of
//! its case more than the viewer's of every case of another model (the control: a picture of
//! the wrong model fails), and the back-lit sphere is darker than the front-lit one.

mod common;

use std::path::PathBuf;

use common::colour::{delta_e, srgb8_to_linear};
use common::{iou, object_mask, repo_root};

/// File stem, README label.
const CASES: [(&str, &str); 5] = [
    ("sphere_front", "demo sphere, front-lit (camera 30,15)"),
    ("sphere_back", "demo sphere, back-lit (camera 220,15)"),
    ("fox_walk", "Fox, Walk at 0.35 s"),
    ("alien", "alien (Kenney, CC0)"),
    ("sphere_gravity3", "demo sphere, gravity 3 ×"),
];
const PORTS: [(&str, &str); 3] = [
    ("threejs", "three.js"),
    ("bevy", "Bevy"),
    ("blender", "Blender Cycles"),
];
const TOLERANCE: i32 = 6;
const BEGIN: &str = "<!-- parity table: bash tests/parity/make.sh writes it -->";
const END: &str = "<!-- end of the parity table -->";

fn picture(case: &str, port: &str) -> Option<image::RgbaImage> {
    let p = dir().join(format!("{case}_{port}.png"));
    p.is_file().then(|| {
        image::open(&p)
            .unwrap_or_else(|e| panic!("{p:?}: {e}"))
            .to_rgba8()
    })
}

fn dir() -> PathBuf {
    repo_root().join("docs/images/parity")
}

struct Figures {
    iou: f64,
    delta_e: f64,
    rmse: f64,
}

fn mean_linear(img: &image::RgbaImage, over: &[bool]) -> [f64; 3] {
    let (mut s, mut n) = ([0.0; 3], 0.0f64);
    for (p, _) in img.pixels().zip(over).filter(|(_, m)| **m) {
        for c in 0..3 {
            s[c] += srgb8_to_linear(p[c] as f64);
        }
        n += 1.0;
    }
    s.map(|v| v / n.max(1.0))
}

fn figures(port: &image::RgbaImage, viewer: &image::RgbaImage) -> Figures {
    assert_eq!(port.dimensions(), viewer.dimensions(), "same size");
    let (a, b) = (object_mask(port, TOLERANCE), object_mask(viewer, TOLERANCE));
    let both: Vec<bool> = a.iter().zip(&b).map(|(x, y)| *x && *y).collect();
    Figures {
        iou: iou(&a, &b),
        delta_e: delta_e(mean_linear(port, &both), mean_linear(viewer, &both)),
        rmse: shared_rmse(port, viewer, &both),
    }
}

fn shared_rmse(a: &image::RgbaImage, b: &image::RgbaImage, over: &[bool]) -> f64 {
    let (mut s, mut n) = (0.0f64, 0.0f64);
    for ((p, q), _) in a.pixels().zip(b.pixels()).zip(over).filter(|(_, m)| **m) {
        for c in 0..3 {
            s += (p[c] as f64 - q[c] as f64).powi(2);
        }
        n += 3.0;
    }
    (s / n.max(1.0)).sqrt() / 255.0
}

/// README's table from the pictures there are.
fn table() -> String {
    let img =
        |case: &str, port: &str| format!("![{case} {port}](docs/images/parity/{case}_{port}.png)");
    let mut t = String::from("| case | furbake view |");
    for (_, label) in PORTS {
        t += &format!(" {label} |");
    }
    t += "\n|---|---|";
    t += &"---|".repeat(PORTS.len());
    t += "\n";
    for (case, label) in CASES {
        let viewer = picture(case, "viewer");
        t += &format!("| {label} | ");
        t += &viewer.as_ref().map_or("—".into(), |_| img(case, "viewer"));
        t += " |";
        for (port, _) in PORTS {
            t += &match (picture(case, port), &viewer) {
                (Some(p), Some(v)) => {
                    let f = figures(&p, v);
                    format!(
                        " {}<br>IoU {:.3} · ΔE {:.1} · RMSE {:.3} |",
                        img(case, port),
                        f.iou,
                        f.delta_e,
                        f.rmse
                    )
                }
                _ => " — |".into(),
            };
        }
        t += "\n";
    }
    t
}

#[test]
fn parity_table_in_readme_is_the_pictures() {
    let readme_path = repo_root().join("README.md");
    let readme = std::fs::read_to_string(&readme_path).unwrap();
    let (Some(b), Some(e)) = (readme.find(BEGIN), readme.find(END)) else {
        panic!("README.md has no parity table between `{BEGIN}` and `{END}`");
    };
    let start = b + BEGIN.len() + 1;
    let want = table();
    if std::env::var_os("FURBAKE_UPDATE_PARITY").is_some() {
        let new = format!("{}{want}{}", &readme[..start], &readme[e..]);
        std::fs::write(&readme_path, new).unwrap();
        println!("README.md's parity table rewritten");
        return;
    }
    assert_eq!(
        &readme[start..e],
        want,
        "README.md's parity table is not the pictures' (bash tests/parity/make.sh, or FURBAKE_UPDATE_PARITY=1 cargo test --test parity)"
    );
}

/// The model each case draws.
fn model(case: &str) -> &str {
    case.split('_').next().unwrap()
}

fn mean_luminance(img: &image::RgbaImage) -> f64 {
    let m = object_mask(img, TOLERANCE);
    let [r, g, b] = mean_linear(img, &m);
    0.2126 * r + 0.7152 * g + 0.0722 * b
}

#[test]
fn parity_pictures_show_their_cases() {
    let viewers: Vec<_> = CASES
        .iter()
        .map(|(c, _)| {
            picture(c, "viewer")
                .unwrap_or_else(|| panic!("no {c}_viewer.png: bash tests/parity/make.sh"))
        })
        .collect();
    let mut checked = 0;
    for (i, (case, _)) in CASES.iter().enumerate() {
        for (port, _) in PORTS {
            let Some(p) = picture(case, port) else {
                continue;
            };
            let mask = object_mask(&p, TOLERANCE);
            let own = iou(&mask, &object_mask(&viewers[i], TOLERANCE));
            for (j, (other, _)) in CASES.iter().enumerate() {
                if model(other) == model(case) {
                    continue;
                }
                let theirs = iou(&mask, &object_mask(&viewers[j], TOLERANCE));
                assert!(
                    own > theirs,
                    "{case}_{port}.png has the silhouette of the viewer's {other} (IoU {theirs:.3}), not its own case's ({own:.3})"
                );
            }
            checked += 1;
        }
    }
    // The sphere lit from behind is darker than lit from the front, in every picture.
    for port in ["viewer", "threejs", "bevy", "blender"] {
        if let (Some(front), Some(back)) =
            (picture("sphere_front", port), picture("sphere_back", port))
        {
            let (f, b) = (mean_luminance(&front), mean_luminance(&back));
            assert!(
                f > 1.5 * b,
                "{port}: the back-lit sphere ({b:.3}) is not darker than the front-lit ({f:.3})"
            );
        }
    }
    // three.js renders wherever the tests run; the table has at least its column.
    assert!(checked >= CASES.len(), "only {checked} port pictures");
}
