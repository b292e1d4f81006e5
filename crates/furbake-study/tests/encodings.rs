//! The committed bytes-against-FLIP study (`docs/study_encodings.csv`, `furbake study --part
//! encodings`): what each encoding must keep and save, checked on the measured rows, and one
//! row's bytes measured again.

use std::path::{Path, PathBuf};

use furbake_study::csv::Table;
use furbake_study::encodings::{self, Encoding, Row};
use furbake_study::scene;

fn docs() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs")
}

fn rows() -> Vec<Row> {
    let t = Table::read(&docs().join("study_encodings.csv")).unwrap_or_else(|e| panic!("{e:#}"));
    Row::from_table(&t).unwrap_or_else(|e| panic!("{e:#}"))
}

/// How far an encoding's FLIP may be from float's in one view. Quantizing moves positions by
/// under a 16-bit step and compressing alone decodes to float's values; neither may move FLIP by
/// more than a small part of one step between charted counts. The largest is at 2 shells, where
/// a strands shell reads its 16 sub-slabs along the view ray and the quantized UVs move the
/// farthest reads most: the Fox's grazing close-up, 0.0030, against 0.025 from 2 to 4 shells.
const FLIP_TOLERANCE: f32 = 0.004;

/// The same with both: the EXPONENTIAL filter's error on the fur's POSITION (FORMAT.md,
/// "Compressed files") moves the sphere's grazing close-up at 8 shells by over 0.01 (the study's
/// quoted "encodings" block names the worst row; why that view at that count, not investigated).
const FLIP_TOLERANCE_FILTERED: f32 = 0.02;

fn find<'a>(rows: &'a [Row], r: &Row, e: Encoding) -> &'a Row {
    rows.iter()
        .find(|x| x.scene == r.scene && x.view == r.view && x.shells == r.shells && x.encoding == e)
        .unwrap_or_else(|| panic!("no {} row for {r:?}", e.name()))
}

#[test]
fn every_encoding_is_leaner_than_float_and_draws_alike() {
    let rows = rows();
    assert!(!rows.is_empty());
    for f in rows.iter().filter(|r| r.encoding == Encoding::Float) {
        let q = find(&rows, f, Encoding::Quantized);
        let c = find(&rows, f, Encoding::Compressed);
        let qc = find(&rows, f, Encoding::QuantizedCompressed);
        // Files: each step saves bytes.
        assert!(q.file_bytes < f.file_bytes, "{q:?} vs {f:?}");
        assert!(c.file_bytes < f.file_bytes, "{c:?} vs {f:?}");
        assert!(
            qc.file_bytes < q.file_bytes && qc.file_bytes < c.file_bytes,
            "{qc:?}"
        );
        // The GPU holds the decoded arrays: quantizing shrinks them, compressing does not.
        assert!(q.gpu_bytes < f.gpu_bytes, "{q:?} vs {f:?}");
        assert_eq!(c.gpu_bytes, f.gpu_bytes, "{c:?}");
        assert_eq!(qc.gpu_bytes, q.gpu_bytes, "{qc:?}");
        // The same vertices in every encoding.
        for x in [q, c, qc] {
            assert_eq!(x.fur_vertices, f.fur_vertices, "{x:?}");
            let d = (x.error.flip - f.error.flip).abs();
            let tolerance = if x.encoding == Encoding::QuantizedCompressed {
                FLIP_TOLERANCE_FILTERED
            } else {
                FLIP_TOLERANCE
            };
            assert!(
                d <= tolerance,
                "{} FLIP {d} from float: {x:?}",
                x.encoding.name()
            );
        }
    }
    // Every scene and view has every encoding at every count, and more shells cost more bytes.
    for sc in encodings::scenes(&rows) {
        for e in Encoding::ALL {
            let c = encodings::curve(&rows, &sc, e);
            let float = encodings::curve(&rows, &sc, Encoding::Float);
            assert_eq!(
                c.iter().map(|p| p.shells).collect::<Vec<_>>(),
                float.iter().map(|p| p.shells).collect::<Vec<_>>()
            );
            for w in c.windows(2) {
                assert!(w[1].file_bytes > w[0].file_bytes && w[1].gpu_bytes > w[0].gpu_bytes);
            }
        }
    }
}

/// The sphere's smallest count, baked again in the leanest encoding: the same bytes as the CSV
/// (the bake is deterministic; a change to the bake or the writer shows here until the study
/// is run again). The FLIP is not re-measured: the ray-marched reference takes minutes.
#[test]
fn a_rows_bytes_measure_again_to_the_csv() {
    let rows = rows();
    let r = rows
        .iter()
        .filter(|r| r.scene == "sphere" && r.encoding == Encoding::QuantizedCompressed)
        .min_by_key(|r| r.shells)
        .expect("a sphere row");
    let b = encodings::bake(&scene::sphere_scene(), r.shells, r.encoding).unwrap();
    assert_eq!(
        (b.file_bytes, b.fur_gpu_bytes, b.fur_vertices),
        (r.file_bytes, r.gpu_bytes, r.fur_vertices),
        "re-run `furbake study --part encodings`"
    );
}
