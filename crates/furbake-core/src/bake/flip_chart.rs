//! The study's calibration of error against shell count, for `--budget` to say what its choice
//! costs. The one source is the study's own chart, `docs/study_chart.csv`; this crate carries
//! its calibration rows as `flip_chart.csv` beside this file ([`calibration_csv`] of the chart,
//! so the crate builds on its own), and the study's `tests/docs.rs` fails when the two differ
//! (`FURBAKE_UPDATE_QUOTED=1` rewrites the copy, as it does the quoted figures).
//!
//! The figure quoted is the sphere's: its reference is the ray-marched volume (the Fox's is
//! its own 1024-shell render, so it measures convergence, not error against the truth).

/// The chart's calibration rows, as committed ([`calibration_csv`] of `docs/study_chart.csv`).
pub const CHART: &str = include_str!("flip_chart.csv");
/// Where [`CHART`]'s rows come from.
pub const SOURCE: &str = "docs/study_chart.csv";

/// The scene whose rows calibrate the figure.
pub const SCENE: &str = "sphere";

/// The views quoted: head-on and at a grazing angle (the chart also has `silhouette`).
pub const VIEWS: [&str; 2] = ["front", "grazing"];

/// One row of the chart: the FLIP of one scene, view and shell count, with or without fins.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    pub scene: String,
    pub view: String,
    pub fins: bool,
    pub shells: u32,
    pub flip: f64,
}

/// Read a chart in the study's CSV layout (a header naming `scene`, `view`, `fins`, `shells`,
/// `flip` among its columns).
pub fn parse(csv: &str) -> Result<Vec<Row>, String> {
    let mut lines = csv.lines().filter(|l| !l.trim().is_empty());
    let header: Vec<&str> = lines
        .next()
        .ok_or("the chart is empty")?
        .split(',')
        .collect();
    let column = |name: &str| {
        header
            .iter()
            .position(|h| h.trim() == name)
            .ok_or(format!("the chart has no '{name}' column"))
    };
    let [scene, view, fins, shells, flip] = ["scene", "view", "fins", "shells", "flip"].map(column);
    let (scene, view, fins, shells, flip) = (scene?, view?, fins?, shells?, flip?);
    lines
        .enumerate()
        .map(|(i, line)| {
            let cells: Vec<&str> = line.split(',').map(str::trim).collect();
            let bad = |what: &str| format!("chart row {}: {what} in '{line}'", i + 2);
            let cell = |c: usize| cells.get(c).copied().ok_or_else(|| bad("too few cells"));
            Ok(Row {
                scene: cell(scene)?.into(),
                view: cell(view)?.into(),
                fins: cell(fins)?.parse().map_err(|_| bad("a bad 'fins'"))?,
                shells: cell(shells)?.parse().map_err(|_| bad("a bad 'shells'"))?,
                flip: cell(flip)?.parse().map_err(|_| bad("a bad 'flip'"))?,
            })
        })
        .collect()
}

/// The committed chart's rows.
pub fn rows() -> Vec<Row> {
    parse(CHART).expect("flip_chart.csv parses (tested)")
}

/// The rows of a chart this module reads (the calibration scene's [`VIEWS`]), as a CSV of the
/// columns [`parse`] needs: what `flip_chart.csv` holds of the study's chart.
pub fn calibration_csv(rows: &[Row]) -> String {
    let mut out = String::from("scene,view,fins,shells,flip\n");
    for r in rows
        .iter()
        .filter(|r| r.scene == SCENE && VIEWS.contains(&r.view.as_str()))
    {
        out += &format!(
            "{},{},{},{},{}\n",
            r.scene, r.view, r.fins, r.shells, r.flip
        );
    }
    out
}

/// The chart's FLIP at one shell count.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Flip {
    pub value: f64,
    /// Where `shells` lies against the charted counts.
    pub place: Place,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Place {
    /// A charted count, or between two (interpolated linearly in log2 of the count, as the
    /// chart is drawn).
    Within,
    /// Fewer shells than the chart's fewest: the value is the fewest's, and the error is worse.
    Below(u32),
    /// More than the chart's most: the value is the most's, and the error no worse.
    Above(u32),
}

/// The FLIP of `scene`'s `view` at `shells`, from `rows` (`None` if it has no such rows).
pub fn flip_in(rows: &[Row], scene: &str, view: &str, fins: bool, shells: u32) -> Option<Flip> {
    let mut points: Vec<(u32, f64)> = rows
        .iter()
        .filter(|r| r.scene == scene && r.view == view && r.fins == fins && r.shells > 0)
        .map(|r| (r.shells, r.flip))
        .collect();
    points.sort_by_key(|p| p.0);
    let (&first, &last) = (points.first()?, points.last()?);
    if shells <= first.0 {
        let place = if shells < first.0 {
            Place::Below(first.0)
        } else {
            Place::Within
        };
        return Some(Flip {
            value: first.1,
            place,
        });
    }
    if shells >= last.0 {
        let place = if shells > last.0 {
            Place::Above(last.0)
        } else {
            Place::Within
        };
        return Some(Flip {
            value: last.1,
            place,
        });
    }
    let i = points.partition_point(|p| p.0 <= shells);
    let ((n0, f0), (n1, f1)) = (points[i - 1], points[i]);
    let t =
        ((shells as f64).log2() - (n0 as f64).log2()) / ((n1 as f64).log2() - (n0 as f64).log2());
    Some(Flip {
        value: f0 + t * (f1 - f0),
        place: Place::Within,
    })
}

/// The calibration scene's FLIP for each of [`VIEWS`] at `shells`, from the committed chart.
pub fn flips(shells: u32, fins: bool) -> [Flip; 2] {
    let rows = rows();
    VIEWS.map(|view| {
        flip_in(&rows, SCENE, view, fins, shells)
            .expect("the chart has the calibration scene's views (tested)")
    })
}

/// What `shells` costs, in words: "the study's sphere at 12 shells: FLIP 0.12 front (0.29
/// grazing), against 0.078 (0.17) at 32 (docs/study_chart.csv, without fins)".
pub fn describe(shells: u32, fins: bool) -> String {
    let default = crate::format::DEFAULT_SHELLS;
    let [front, grazing] = flips(shells, fins);
    let [front_d, grazing_d] = flips(default, fins);
    let qualifier = match front.place {
        Place::Within => String::new(),
        Place::Below(n) => format!(" (worse than the chart's fewest, {n})"),
        Place::Above(n) => format!(" (no worse than the chart's most, {n})"),
    };
    let at = if shells == default {
        String::new()
    } else {
        format!(
            ", against {} ({}) at {default}",
            sig(front_d.value),
            sig(grazing_d.value)
        )
    };
    format!(
        "the study's {SCENE} at {shells} shell{}{qualifier}: FLIP {} {} ({} {}){at} ({SOURCE}, {} fins)",
        if shells == 1 { "" } else { "s" },
        sig(front.value),
        VIEWS[0],
        sig(grazing.value),
        VIEWS[1],
        if fins { "with" } else { "without" },
    )
}

/// Two significant figures.
fn sig(v: f64) -> String {
    if v >= 0.1 {
        format!("{v:.2}")
    } else {
        format!("{v:.3}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The calibration rows compiled in.
    fn committed() -> Vec<Row> {
        parse(CHART).unwrap()
    }

    #[test]
    fn the_lookup_gives_the_charts_rows_at_charted_counts() {
        let disk = committed();
        let mut checked = 0;
        for r in disk.iter().filter(|r| r.scene == SCENE) {
            let f = flips(r.shells, r.fins);
            if let Some(i) = VIEWS.iter().position(|v| *v == r.view) {
                assert_eq!(
                    f[i],
                    Flip {
                        value: r.flip,
                        place: Place::Within
                    },
                    "{r:?}"
                );
                checked += 1;
            }
        }
        // Both views, with and without fins, at several counts.
        assert!(checked >= 2 * 2 * 4, "only {checked} rows");
    }

    #[test]
    fn between_counts_the_lookup_interpolates_in_log2() {
        let rows = committed();
        let at = |n| flip_in(&rows, SCENE, "front", false, n).unwrap();
        // 8 and 16 are charted; 12 lies log2(12) - 3 = 0.585 of the way between them.
        let (f8, f16, f12) = (at(8).value, at(16).value, at(12).value);
        let t = (12f64.log2() - 3.0) / 1.0;
        assert!(
            (f12 - (f8 + t * (f16 - f8))).abs() < 1e-12,
            "{f8} {f12} {f16}"
        );
        assert!(f16 < f12 && f12 < f8);
        assert_eq!(at(1).place, Place::Below(2));
        assert_eq!(at(256).place, Place::Above(128));
        assert_eq!(at(256).value, at(128).value);
    }

    #[test]
    fn the_description_names_the_scene_views_and_the_default() {
        let d = describe(12, false);
        assert!(
            d.contains("sphere at 12 shells")
                && d.contains("front")
                && d.contains("grazing")
                && d.contains("at 32"),
            "{d}"
        );
        assert!(describe(1, false).contains("worse than the chart's fewest, 2"));
    }

    #[test]
    fn a_chart_without_a_column_is_refused_by_name() {
        let e = parse("scene,view,shells,flip\nsphere,front,2,0.1\n").unwrap_err();
        assert!(e.contains("'fins'"), "{e}");
        let e = parse("scene,view,fins,shells,flip\nsphere,front,false,two,0.1\n").unwrap_err();
        assert!(e.contains("'shells'") && e.contains("row 2"), "{e}");
    }
}
