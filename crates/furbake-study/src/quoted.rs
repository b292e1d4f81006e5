//! The figures README.md and docs/study.md quote, written from the study's own files (the CSVs
//! and the run log in `docs/`), so that the prose cannot drift from the data.
//!
//! A quoted block in a Markdown file sits between two comments:
//!
//! ```text
//! <!-- quoted:grazing -->
//! ...generated text...
//! <!-- /quoted:grazing -->
//! ```
//!
//! [`rewrite`] replaces every block's text with what [`blocks`] makes of the files. The test
//! `tests/docs.rs` fails when a committed block differs; `FURBAKE_UPDATE_QUOTED=1 cargo test
//! -p furbake-study --test docs` rewrites them after `furbake study` or the bench.

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::Context;

use crate::chart::{self, Row};
use crate::csv::{rows_of, Table};
use crate::encodings::{self, Encoding};
use crate::stability::grazing;

/// Everything the quoted figures come from.
pub struct Sources {
    pub chart: Vec<Row>,
    pub log: String,
    pub grazing: Table,
    pub curvature: Table,
    pub motion: Table,
    pub seams: Table,
    pub bench: Table,
    /// The whole-process bench (`cargo bench --bench cli`).
    pub bench_cli: Table,
    /// The whole-process preview bench (`cargo bench --bench view`).
    pub bench_view: Table,
    /// The LOD switches (`lod_switch.csv`).
    pub lod_switch: Table,
    /// What a baked file costs to ship (`cargo bench --bench lean`).
    pub bench_lean: Table,
    /// The time until the three.js port shows a baked file (`cargo bench --bench three`).
    pub bench_three: Table,
    /// Bytes against FLIP per encoding (`study_encodings.csv`).
    pub encodings: Vec<encodings::Row>,
}

impl Sources {
    /// The files `furbake study --out DOCS` and the bake bench write.
    pub fn read(docs: &Path) -> anyhow::Result<Sources> {
        let t = |name: &str| Table::read(&docs.join(name));
        let log_path = docs.join("study_run.log");
        Ok(Sources {
            chart: Row::from_table(&t("study_chart.csv")?).context("study_chart.csv")?,
            log: std::fs::read_to_string(&log_path)
                .with_context(|| format!("reading {}", log_path.display()))?,
            grazing: t("stability_grazing.csv")?,
            curvature: t("stability_curvature.csv")?,
            motion: t("stability_motion.csv")?,
            seams: t("stability_seams.csv")?,
            bench: t("bench_bake.csv")?,
            bench_cli: t("bench_cli.csv")?,
            bench_view: t("bench_view.csv")?,
            lod_switch: t("lod_switch.csv")?,
            bench_lean: t("bench_lean.csv")?,
            bench_three: t("bench_three.csv")?,
            encodings: encodings::Row::from_table(&t("study_encodings.csv")?)
                .context("study_encodings.csv")?,
        })
    }
}

/// Every quoted block, by name.
pub fn blocks(s: &Sources) -> anyhow::Result<BTreeMap<&'static str, String>> {
    let mut b = BTreeMap::new();
    b.insert("device", device(s)?);
    b.insert("reference-check", reference_check(s)?);
    b.insert("convergence", convergence(s)?);
    b.insert("lod-switches", lod_switches(s)?);
    b.insert("readme-convergence", readme_convergence(s)?);
    b.insert("chart-table", chart_table(s)?);
    b.insert("chart-findings", chart_findings(s)?);
    b.insert("readme-chart", readme_chart(s)?);
    b.insert("grazing", grazing_text(s, false)?);
    b.insert("readme-grazing", grazing_text(s, true)?);
    b.insert("curvature", curvature_text(s)?);
    b.insert("motion", motion_text(s, false)?);
    b.insert("readme-motion", motion_text(s, true)?);
    b.insert("seams", seams_text(s, false)?);
    b.insert("readme-seams", seams_text(s, true)?);
    b.insert("bench-table", bench_table(s)?);
    b.insert("bench-findings", bench_findings(s, false)?);
    b.insert("readme-bench", bench_findings(s, true)?);
    b.insert("readme-bench-cli", bench_cli_findings(s)?);
    b.insert("readme-bench-view", bench_view_findings(s)?);
    b.insert("readme-bench-lean", bench_lean_findings(s)?);
    b.insert("readme-bench-three", bench_three_findings(s)?);
    b.insert("encodings", encodings_text(s, false)?);
    b.insert("readme-encodings", encodings_text(s, true)?);
    Ok(b.into_iter().map(|(k, v)| (k, wrap(&v, 100))).collect())
}

/// Wraps prose lines at `width` columns (a bullet's continuation indented by two spaces);
/// table rows stay whole.
pub fn wrap(text: &str, width: usize) -> String {
    let mut out = String::new();
    for line in text.lines() {
        if line.starts_with('|') || line.chars().count() <= width {
            out += line;
            out.push('\n');
            continue;
        }
        let indent = if line.starts_with("- ") { "  " } else { "" };
        let mut current = String::new();
        for word in line.split(' ') {
            let len = current.chars().count();
            if len > 0 && len + 1 + word.chars().count() > width {
                out += &current;
                out.push('\n');
                current = format!("{indent}{word}");
            } else {
                if len > 0 {
                    current.push(' ');
                }
                current += word;
            }
        }
        out += &current;
        out.push('\n');
    }
    out
}

/// "a", "a and b", "a, b and c".
fn and_list(items: &[String]) -> String {
    match items {
        [] => String::new(),
        [a] => a.clone(),
        [rest @ .., last] => format!("{} and {last}", rest.join(", ")),
    }
}

/// The names of the quoted blocks in `text`, in order.
pub fn names_in(text: &str) -> Vec<String> {
    text.match_indices("<!-- quoted:")
        .filter_map(|(i, _)| {
            let rest = &text[i + "<!-- quoted:".len()..];
            rest.find(" -->").map(|e| rest[..e].to_string())
        })
        .collect()
}

/// `text` with every quoted block's content replaced by `blocks[name]`. An unknown name or an
/// unclosed block is an error.
pub fn rewrite(text: &str, blocks: &BTreeMap<&str, String>) -> anyhow::Result<String> {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(i) = rest.find("<!-- quoted:") {
        let after = &rest[i + "<!-- quoted:".len()..];
        let e = after
            .find(" -->")
            .context("an unclosed `<!-- quoted:` comment")?;
        let name = &after[..e];
        let open_end = i + "<!-- quoted:".len() + e + " -->".len();
        let close = format!("<!-- /quoted:{name} -->");
        let c = rest[open_end..]
            .find(&close)
            .with_context(|| format!("quoted block `{name}` has no {close}"))?;
        let body = blocks
            .get(name)
            .with_context(|| format!("no quoted block is called `{name}`"))?;
        out += &rest[..open_end];
        out.push('\n');
        out += body.trim_end();
        out.push('\n');
        out += &close;
        rest = &rest[open_end + c + close.len()..];
    }
    out += rest;
    Ok(out)
}

// ---------------------------------------------------------------------------------------------
// Formatting

/// Two significant digits (0.28, 0.068, 1.4, 37).
pub fn sig2(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let decimals = (1 - x.abs().log10().floor() as i32).max(0) as usize;
    format!("{x:.decimals$}")
}

/// Three significant digits.
fn sig3(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let decimals = (2 - x.abs().log10().floor() as i32).max(0) as usize;
    format!("{x:.decimals$}")
}

fn pct(x: f64) -> String {
    format!("{} %", sig2(100.0 * x))
}

fn count_word(n: usize) -> String {
    const W: [&str; 13] = [
        "none", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten",
        "eleven", "twelve",
    ];
    W.get(n).map_or(n.to_string(), |w| w.to_string())
}

fn mb(bytes: f64) -> String {
    let m = bytes / 1e6;
    if m >= 1000.0 {
        format!("{:.1} GB", m / 1000.0)
    } else if m >= 10.0 {
        format!("{m:.0} MB")
    } else {
        format!("{m:.1} MB")
    }
}

fn thousands(n: u64) -> String {
    let s = n.to_string();
    let mut out = String::new();
    for (i, c) in s.chars().enumerate() {
        if i > 0 && (s.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}

fn range(values: impl IntoIterator<Item = f64>, f: impl Fn(f64) -> String) -> String {
    let (lo, hi) = values
        .into_iter()
        .fold((f64::MAX, f64::MIN), |(lo, hi), v| (lo.min(v), hi.max(v)));
    let (a, b) = (f(lo), f(hi));
    if a == b {
        a
    } else {
        format!("{a}–{b}")
    }
}

// ---------------------------------------------------------------------------------------------
// The chart

fn device(s: &Sources) -> anyhow::Result<String> {
    let d = s
        .log
        .lines()
        .find_map(|l| l.split_once("] device ").map(|(_, d)| d.trim().to_string()))
        .context("no `device` line in study_run.log")?;
    let seconds = s
        .log
        .lines()
        .filter_map(|l| {
            l.strip_prefix('[')?
                .split_once(" s]")?
                .0
                .trim()
                .parse::<f64>()
                .ok()
        })
        .fold(0.0, f64::max);
    Ok(format!(
        "Device of this run (from `docs/study_run.log`): **{d}**. The run took {seconds:.0} s of \
         wall time on the shared machine (other jobs on its cores inflate that and scatter the \
         frame times)."
    ))
}

/// The "check" lines of the log: merged bake against the instanced path at the same N.
fn reference_check(s: &Sources) -> anyhow::Result<String> {
    let mut n = 0;
    let (mut dssim, mut rmse, mut shells) = (0.0f64, 0.0f64, String::new());
    for l in s.log.lines().filter(|l| l.contains("] check ")) {
        let num = |key: &str| -> anyhow::Result<f64> {
            let at = l.find(key).with_context(|| format!("`{key}` in `{l}`"))? + key.len();
            let v = l[at..].split_whitespace().next().unwrap_or("");
            v.trim_end_matches(':')
                .parse()
                .with_context(|| format!("`{key}` in `{l}`"))
        };
        dssim = dssim.max(num("1-SSIM ")?);
        rmse = rmse.max(num("RMSE ")?);
        shells = format!("{}", num("N=")?);
        n += 1;
    }
    anyhow::ensure!(n > 0, "no `check` lines in study_run.log");
    Ok(format!(
        "at N = {shells} the merged bake and the instanced path give 1 − SSIM ≤ {dssim:.5} and \
         RMSE ≤ {rmse:.5} in all {} scene/views (`docs/study_run.log`, \"check\" lines).",
        count_word(n)
    ))
}

/// One "converged" line of the log: a very high shell count against the ray-marched volume.
struct Converged {
    view: String,
    shells: u32,
    flip: f64,
    near_half_flip: f64,
}

fn converged_lines(log: &str) -> anyhow::Result<Vec<Converged>> {
    let mut out = Vec::new();
    for l in log.lines().filter(|l| l.contains("] converged ")) {
        let after = |key: &str| -> anyhow::Result<&str> {
            let at = l.find(key).with_context(|| format!("`{key}` in `{l}`"))? + key.len();
            Ok(l[at..]
                .split_whitespace()
                .next()
                .unwrap_or("")
                .trim_end_matches([':', ';']))
        };
        let num = |key: &str| -> anyhow::Result<f64> {
            after(key)?
                .parse()
                .with_context(|| format!("`{key}` in `{l}`"))
        };
        let flips: Vec<f64> = l
            .match_indices("FLIP ")
            .map(|(i, _)| {
                l[i + 5..]
                    .split_whitespace()
                    .next()
                    .unwrap_or("")
                    .trim_end_matches([':', ';'])
                    .parse::<f64>()
            })
            .collect::<Result<_, _>>()
            .with_context(|| format!("FLIP in `{l}`"))?;
        anyhow::ensure!(flips.len() == 2, "two FLIP figures in `{l}`");
        let view = l
            .split("] converged ")
            .nth(1)
            .and_then(|r| r.split(':').next())
            .and_then(|r| r.split_whitespace().nth(1))
            .context("view")?;
        out.push(Converged {
            view: view.to_string(),
            shells: num("N=")? as u32,
            flip: flips[0],
            near_half_flip: flips[1],
        });
    }
    anyhow::ensure!(!out.is_empty(), "no `converged` lines in study_run.log");
    Ok(out)
}

/// The very high shell counts against the ray-marched volume, and the charted counts' error in
/// the same views, for comparison.
fn convergence(s: &Sources) -> anyhow::Result<String> {
    let lines = converged_lines(&s.log)?;
    let counts = chart::shell_counts(lines.iter().map(|c| c.shells));
    let mut t = String::from("| sphere view |");
    for n in &counts {
        t += &format!(" N = {n} vs volume |");
    }
    t += " without the far half |";
    let largest_charted = counts_of(&s.chart, "sphere").last().copied().unwrap_or(0);
    t += &format!(" charted N = {largest_charted} |\n|---|");
    t += &"---|".repeat(counts.len() + 2);
    t.push('\n');
    let mut views: Vec<String> = Vec::new();
    for c in &lines {
        if !views.contains(&c.view) {
            views.push(c.view.clone());
        }
    }
    let top = *counts.last().context("no counts")?;
    for v in &views {
        t += &format!("| {v} |");
        for n in &counts {
            let c = lines.iter().find(|c| &c.view == v && c.shells == *n);
            t += &format!(" {} |", c.map_or("–".into(), |c| sig2(c.flip)));
        }
        let near = lines.iter().find(|c| &c.view == v && c.shells == top);
        t += &format!(" {} |", near.map_or("–".into(), |c| sig2(c.near_half_flip)));
        let charted = |n: u32| {
            curve(&s.chart, "sphere", v, false)
                .into_iter()
                .find(|r| r.shells == n)
                .map_or("–".into(), |r| sig2(r.error.flip as f64))
        };
        t += &format!(" {} |\n", charted(largest_charted));
    }
    Ok(format!(
        "FLIP of very high shell counts (drawn instanced) against the ray-marched volume, the \
         sphere's three views (`docs/study_run.log`, \"converged\" lines; \"without the far half\": \
         N = {top} against the volume with each ray stopped at its closest approach to the \
         centre):\n\n{t}"
    ))
}

fn counts_of(rows: &[Row], scene: &str) -> Vec<u32> {
    let mut n: Vec<u32> = rows
        .iter()
        .filter(|r| r.scene == scene)
        .map(|r| r.shells)
        .collect();
    n.sort();
    n.dedup();
    n
}

/// README's summary of the reference's convergence and the LOD switches.
fn readme_convergence(s: &Sources) -> anyhow::Result<String> {
    let lines = converged_lines(&s.log)?;
    let top = lines.iter().map(|c| c.shells).max().unwrap_or(0);
    let flips: Vec<f64> = lines
        .iter()
        .filter(|c| c.shells == top)
        .map(|c| c.flip)
        .collect();
    let t = &s.lod_switch;
    let mut worst = 0.0f64;
    for r in 0..t.rows.len() {
        worst = worst.max(t.get(r, "flip")?);
    }
    Ok(format!(
        "Very many shells stop short of the volume: {top} shells are FLIP {} from it in the \
         sphere's three views, the shell renderer's own floor (flat facets, the unsorted far side \
         of the silhouette, 8-bit blending; docs/study.md). The viewer's LOD switches are at most \
         FLIP {} at the distance where they happen (levels are now drawn once the gap between \
         their shells is under 1/16 px).",
        range(flips, sig2),
        sig2(worst)
    ))
}

/// The LOD switches (`lod_switch.csv`).
fn lod_switches(s: &Sources) -> anyhow::Result<String> {
    let t = &s.lod_switch;
    anyhow::ensure!(!t.rows.is_empty(), "lod_switch.csv: no rows");
    let mut table = String::from(
        "| switch | direction | sphere on screen | fur on screen | FLIP | 1 − SSIM |\n|---|---|---|---|---|---|\n",
    );
    let mut worst = 0.0f64;
    let mut viewport = 0u32;
    for r in 0..t.rows.len() {
        let flip: f64 = t.get(r, "flip")?;
        worst = worst.max(flip);
        viewport = t.get(r, "viewport_px")?;
        table += &format!(
            "| {} → {} shells | {} | {:.0} px | {} px | {} | {} |\n",
            t.get::<u32>(r, "finer_shells")?,
            t.get::<u32>(r, "coarser_shells")?,
            t.get::<String>(r, "direction")?,
            t.get::<f64>(r, "sphere_px")?,
            sig2(t.get(r, "fur_px")?),
            sig2(flip),
            sig2(t.get(r, "dssim")?)
        );
    }
    Ok(format!(
        "The demo sphere baked with 32 shells and `--lods`, seen in a {viewport}-px viewport from \
         the distance where the viewer switches level (`docs/lod_switch.csv`): FLIP between the two \
         levels' renders there is at most **{}**.\n\n{table}",
        sig2(worst)
    ))
}

/// (scene, view) pairs in file order.
fn views(rows: &[Row]) -> Vec<(String, String)> {
    let mut v: Vec<(String, String)> = Vec::new();
    for r in rows {
        let k = (r.scene.clone(), r.view.clone());
        if !v.contains(&k) {
            v.push(k);
        }
    }
    v
}

/// One curve without fins, sorted by N.
/// One step of a curve as text: ("N → M", "FLIP → FLIP").
fn step(w: &[&Row]) -> (String, String) {
    (
        format!("{} → {}", w[0].shells, w[1].shells),
        format!(
            "{} → {}",
            sig3(w[0].error.flip as f64),
            sig3(w[1].error.flip as f64)
        ),
    )
}

fn fins_label(fins: bool) -> &'static str {
    if fins {
        " with fins"
    } else {
        ""
    }
}

fn curve<'a>(rows: &'a [Row], scene: &str, view: &str, fins: bool) -> Vec<&'a Row> {
    let mut c: Vec<&Row> = rows
        .iter()
        .filter(|r| r.scene == scene && r.view == view && r.fins == fins)
        .collect();
    c.sort_by_key(|r| r.shells);
    c
}

fn counts(rows: &[Row]) -> Vec<u32> {
    let mut n: Vec<u32> = rows.iter().map(|r| r.shells).collect();
    n.sort();
    n.dedup();
    n
}

fn knee_of(rows: &[Row], scene: &str, view: &str) -> Option<u32> {
    chart::knees(rows)
        .per_view
        .into_iter()
        .find(|k| k.0 == scene && k.1 == view)
        .map(|k| k.2)
}

fn chart_table(s: &Sources) -> anyhow::Result<String> {
    let ns = counts(&s.chart);
    let mut t = String::from("| scene / view |");
    for (i, n) in ns.iter().enumerate() {
        t += &if i == 0 {
            format!(" N={n} |")
        } else {
            format!(" {n} |")
        };
    }
    t += " knee | auto |\n|---|";
    t += &"---|".repeat(ns.len() + 2);
    t.push('\n');
    for (sc, v) in views(&s.chart) {
        let c = curve(&s.chart, &sc, &v, false);
        t += &format!("| {sc} {v} |");
        for n in &ns {
            let e = c.iter().find(|r| r.shells == *n);
            t += &format!(" {} |", e.map_or("–".into(), |r| sig2(r.error.flip as f64)));
        }
        let knee = knee_of(&s.chart, &sc, &v).map_or("–".into(), |k| k.to_string());
        t += &format!(" {knee} | {} |\n", c[0].auto_shells);
    }
    Ok(t)
}

/// Least-squares slope of log(FLIP) against log(N) over the rows with N >= from.
fn power(c: &[&Row], from: u32) -> f64 {
    let pts: Vec<(f64, f64)> = c
        .iter()
        .filter(|r| r.shells >= from && r.error.flip > 0.0)
        .map(|r| ((r.shells as f64).ln(), (r.error.flip as f64).ln()))
        .collect();
    let n = pts.len() as f64;
    let (mx, my) = (
        pts.iter().map(|p| p.0).sum::<f64>() / n,
        pts.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    sxy / sxx
}

/// `--shells auto` against the authored look per view (`chart::auto_look`): the list, how many
/// views reach it (FLIP within `chart::AUTO_FLIP_OVER_AUTHORED` of the authored count's), and
/// how many a fixed quarter of the authored count reaches (the control).
struct AutoVsAuthored {
    list: String,
    reached: usize,
    quarter: u32,
    quarter_reached: usize,
}

fn auto_vs_authored(rows: &[Row]) -> AutoVsAuthored {
    let limit = chart::AUTO_FLIP_OVER_AUTHORED;
    let looks = chart::auto_look(rows, None).per_view;
    let quarter = chart::AUTHORED_SHELLS / 4;
    let control = chart::auto_look(rows, Some(quarter)).per_view;
    AutoVsAuthored {
        list: looks
            .iter()
            .map(|(sc, v, n, r)| format!("{sc} {v} {n} ({r:.2}×)"))
            .collect::<Vec<_>>()
            .join(", "),
        reached: looks.iter().filter(|l| l.3 <= limit).count(),
        quarter,
        quarter_reached: control.iter().filter(|l| l.3 <= limit).count(),
    }
}

fn knee_summary(rows: &[Row]) -> String {
    let knees = chart::knees(rows).per_view;
    let mut by: BTreeMap<u32, Vec<String>> = BTreeMap::new();
    for (sc, v, k, _) in &knees {
        by.entry(*k).or_default().push(format!("{sc} {v}"));
    }
    let (common, views) = by
        .iter()
        .max_by_key(|(_, v)| v.len())
        .map(|(k, v)| (*k, v.len()))
        .unwrap_or((0, 0));
    let others: Vec<String> = by
        .iter()
        .filter(|(k, _)| **k != common)
        .map(|(k, v)| format!("{k} for {}", v.join(" and ")))
        .collect();
    if others.is_empty() {
        format!("**N = {common}** in every view")
    } else {
        format!(
            "**N = {common}** in {} of the {} views, {}",
            count_word(views),
            count_word(knees.len()),
            others.join(", ")
        )
    }
}

fn chart_findings(s: &Sources) -> anyhow::Result<String> {
    let rows = &s.chart;
    let ns = counts(rows);
    let (first, last) = (ns[0], *ns.last().context("empty chart")?);
    let vs = views(rows);
    let from = chart::falling_from(rows).unwrap_or(last);
    let slopes: Vec<f64> = vs
        .iter()
        .map(|(sc, v)| power(&curve(rows, sc, v, false), from))
        .collect();
    let mut out = String::new();
    let at_last = |sc: &str, v: &str| {
        curve(rows, sc, v, false)
            .last()
            .map_or(f64::NAN, |r| r.error.flip as f64)
    };
    let fronts: Vec<String> = vs
        .iter()
        .filter(|(_, v)| v == "front")
        .map(|(sc, v)| format!("{} ({sc})", sig2(at_last(sc, v))))
        .collect();
    // Steps at the floor: rising by less than FLAT_FLIP.
    let mut flat = Vec::new();
    for (sc, v) in &vs {
        for fins in [false, true] {
            for w in curve(rows, sc, v, fins).windows(2) {
                if w[0].shells >= from && w[1].error.flip >= w[0].error.flip {
                    let (n, flip) = step(w);
                    flat.push(format!("{sc} {v}{} {n} ({flip})", fins_label(fins)));
                }
            }
        }
    }
    out += &format!(
        "- **Every curve falls with N from {from} shells on**, with and without fins, roughly as a \
         power of N (FLIP ∝ N^{} to N^{}, a least-squares fit on log axes from N = {from}); at N = \
         {last} the front views are FLIP {} from their references.",
        sig2(slopes.iter().cloned().fold(f64::MIN, f64::max)),
        sig2(slopes.iter().cloned().fold(f64::MAX, f64::min)),
        fronts.join(" and ")
    );
    if !flat.is_empty() {
        out += &format!(
            " It no longer falls where it has reached the sphere's floor, the distance of the \
             converged shell render itself from the volume (table above): {}, a rise under {}.",
            flat.join(", "),
            chart::FLAT_FLIP
        );
    }
    let rising: Vec<String> = vs
        .iter()
        .flat_map(|(sc, v)| [(sc, v, false), (sc, v, true)])
        .filter_map(|(sc, v, fins)| {
            let c = curve(rows, sc, v, fins);
            let w = c
                .windows(2)
                .find(|w| w[1].shells <= from && w[1].error.flip > w[0].error.flip)?;
            let (n, flip) = step(w);
            Some(format!("{sc} {v}{} {n} shells: {flip}", fins_label(fins)))
        })
        .collect();
    if !rising.is_empty() {
        out += &format!(
            " Below {from} shells some views *rise* with N ({}): under the authored {} shells \
             every strands shell integrates its slab's authored layers along the view ray, so \
             there the count changes little but how those layers are sampled.",
            rising.join("; "),
            chart::AUTHORED_SHELLS
        );
    }
    out.push('\n');
    if let Some((sc, v)) = vs.first() {
        let c = curve(rows, sc, v, false);
        let (a, b) = (c[0], *c.last().unwrap());
        out += &format!(
            "- **Frame time and file size grow with N** ({sc} {v}: {:.0} ms at {first} shells, \
             {:.0} ms at {last}; GLB {} → {}), so the error-vs-cost curves have the same shape \
             as error-vs-N on log axes.\n",
            a.frame_ms,
            b.frame_ms,
            mb(a.file_bytes as f64),
            mb(b.file_bytes as f64)
        );
    }
    out += &format!(
        "- **The knee** (diminishing returns per unit of cost) is at {}.\n",
        knee_summary(rows)
    );
    let ava = auto_vs_authored(rows);
    out += &format!(
        "- **`--shells auto` against the authored look** (auto, and its FLIP over the authored \
         {} shells'): {}. `auto` is within {}× of the authored count's error in {} of the {} \
         views; a fixed {} shells is in {}.\n",
        chart::AUTHORED_SHELLS,
        ava.list,
        chart::AUTO_FLIP_OVER_AUTHORED,
        count_word(ava.reached),
        count_word(vs.len()),
        ava.quarter,
        count_word(ava.quarter_reached)
    );
    let few = ns.iter().copied().find(|&n| n >= 4).unwrap_or(first);
    let with_fins: Vec<String> = vs
        .iter()
        .filter(|(_, v)| v == "front")
        .filter_map(|(sc, v)| {
            let a = curve(rows, sc, v, false)
                .into_iter()
                .find(|r| r.shells == few)?;
            let b = curve(rows, sc, v, true)
                .into_iter()
                .find(|r| r.shells == few)?;
            Some(format!(
                "{sc} {} vs {}",
                sig2(b.error.flip as f64),
                sig2(a.error.flip as f64)
            ))
        })
        .collect();
    if let Some((sc, v)) = vs.first() {
        let a = curve(rows, sc, v, false)
            .into_iter()
            .find(|r| r.shells == few);
        let b = curve(rows, sc, v, true)
            .into_iter()
            .find(|r| r.shells == few);
        if let (Some(a), Some(b)) = (a, b) {
            let extra = b.fur_triangles - a.fur_triangles;
            let per_shell = a.fur_triangles / few as usize;
            out += &format!(
                "- **Fins** change the error at few shells in the front views (N = {few}, FLIP with \
                 fins vs without: {}) and at grazing angles (below). They are not free: on the \
                 {sc} they add {} triangles (about {} shells' worth), which at N = {few} takes \
                 the {v} frame from {:.1} to {:.1} ms on this device.\n",
                with_fins.join(", "),
                thousands(extra as u64),
                (extra as f64 / per_shell as f64).round(),
                a.frame_ms,
                b.frame_ms
            );
        }
    }
    Ok(out)
}

fn readme_chart(s: &Sources) -> anyhow::Result<String> {
    let ava = auto_vs_authored(&s.chart);
    let from = chart::falling_from(&s.chart).unwrap_or(0);
    let fewest = counts(&s.chart).first().copied().unwrap_or(0);
    let below = if from > fewest {
        format!(" (below {from}, some views get slightly worse)")
    } else {
        String::new()
    };
    let mut t = format!(
        "FLIP falls with N from {from} shells on in every view, down to a floor{below}; frame \
         time and file size grow with it; the knee is at {}. `--shells auto` (marked ▲; a gap of \
         up to {} px between shells on screen, never below {} shells) is within {}× of the \
         authored {} shells' error in {} of the {} views (a fixed {} shells: {})",
        knee_summary(&s.chart),
        furbake_core::bake::auto::DEFAULT_MAX_GAP_PX,
        furbake_core::bake::auto::MIN_AUTO_SHELLS,
        chart::AUTO_FLIP_OVER_AUTHORED,
        chart::AUTHORED_SHELLS,
        count_word(ava.reached),
        count_word(views(&s.chart).len()),
        ava.quarter,
        count_word(ava.quarter_reached)
    );
    t += ".";
    Ok(t)
}

// ---------------------------------------------------------------------------------------------
// Stability

struct GrazingPoint {
    angle: f32,
    shells: u32,
    fins: bool,
    dssim: f64,
    rmse: f64,
}

fn grazing_points(t: &Table) -> anyhow::Result<Vec<GrazingPoint>> {
    rows_of!(
        t,
        GrazingPoint {
            angle: "angle_deg",
            shells,
            fins,
            dssim,
            rmse,
        }
    )
}

fn grazing_text(s: &Sources, readme: bool) -> anyhow::Result<String> {
    let pts = grazing_points(&s.grazing)?;
    let mut shells: Vec<u32> = pts.iter().map(|p| p.shells).collect();
    shells.sort();
    shells.dedup();
    let mut angles: Vec<f32> = pts.iter().map(|p| p.angle).collect();
    angles.sort_by(f32::total_cmp);
    angles.dedup();
    let (a0, a1) = (angles[0], *angles.last().context("no angles")?);
    let at = |n: u32, a: f32, fins: bool| {
        pts.iter()
            .find(|p| p.shells == n && p.angle == a && p.fins == fins)
    };
    let e = |n: u32, a: f32, fins: bool| at(n, a, fins).map_or(f64::NAN, |p| p.dssim);
    // Where the error falls as the angle grows.
    let mut falls = Vec::new();
    for &n in &shells {
        for w in angles.windows(2) {
            let (x, y) = (e(n, w[0], false), e(n, w[1], false));
            if y < x {
                falls.push(format!(
                    "{n} shells {}°→{}° ({} → {})",
                    w[0],
                    w[1],
                    sig3(x),
                    sig3(y)
                ));
            }
        }
    }
    let mid = shells[shells.len() / 2];
    // The smallest angle from which fins lower the error at every larger angle, at `mid`.
    let fins_from = angles
        .iter()
        .copied()
        .find(|&a| {
            angles
                .iter()
                .filter(|&&b| b >= a)
                .all(|&b| e(mid, b, true) < e(mid, b, false))
        })
        .unwrap_or(a1);
    let rmse = |n: u32, a: f32, fins: bool| at(n, a, fins).map_or(f64::NAN, |p| p.rmse);
    if readme {
        let mut t = format!(
            "- **Grazing views**: error against the reference grows with the view angle \
             ({mid} shells: 1 − SSIM {} head-on, {} at {a1}°",
            sig2(e(mid, a0, false)),
            sig2(e(mid, a1, false))
        );
        if !falls.is_empty() {
            t += &format!(
                "; it dips in {} of the {} steps, listed in docs/study.md",
                count_word(falls.len()),
                shells.len() * (angles.len() - 1)
            );
        }
        t += &format!(
            "); fins, shown at silhouettes, lower it at every angle from {fins_from}° on ({} at \
             {a1}°, RMSE {:.3} vs {:.3}). Figure: `docs/stability_grazing.png`.",
            sig2(e(mid, a1, true)),
            rmse(mid, a1, true),
            rmse(mid, a1, false)
        );
        return Ok(t);
    }
    let per_n: Vec<String> = shells
        .iter()
        .map(|&n| {
            format!(
                "{n} shells: {} at {a0}°, {} at {a1}°",
                sig2(e(n, a0, false)),
                sig2(e(n, a1, false))
            )
        })
        .collect();
    let mut t = format!(
        "The sphere's grazing close-up at angles {a0}°…{a1}° from the normal, {} shells, against \
         the {}-shell reference at the same angle (160 px). The error grows with the angle \
         ({}): the shells separate into visible sheets as the view goes grazing.",
        shells
            .iter()
            .map(u32::to_string)
            .collect::<Vec<_>>()
            .join(" / "),
        grazing::REFERENCE_SHELLS,
        per_n.join("; ")
    );
    if falls.is_empty() {
        t += " It rises at every step, at every N.";
    } else {
        t += &format!(
            " Not at every step: it falls in {} of the {} steps ({}).",
            count_word(falls.len()),
            shells.len() * (angles.len() - 1),
            falls.join(", ")
        );
    }
    let head_on = shells
        .iter()
        .map(|&n| (e(n, a0, true) - e(n, a0, false)).abs())
        .fold(0.0, f64::max);
    let fin_pairs: Vec<String> = shells
        .iter()
        .take(2)
        .map(|&n| {
            format!(
                "{n} shells at {a1}°: {} with fins against {} without",
                sig2(e(n, a1, true)),
                sig2(e(n, a1, false))
            )
        })
        .collect();
    t += &format!(
        " More shells close the gaps ({} shells at {a1}°: {}). Fins lower the error at {mid} \
         shells at every angle from {fins_from}° on ({}), and {} head-on.",
        shells.last().unwrap(),
        sig2(e(*shells.last().unwrap(), a1, false)),
        fin_pairs.join("; "),
        if head_on < 1e-5 {
            "change nothing".to_string()
        } else {
            format!("change it by at most {head_on:.0e}")
        }
    );
    Ok(t)
}

fn curvature_text(s: &Sources) -> anyhow::Result<String> {
    let t = &s.curvature;
    let rows: Vec<(String, f64, f64, Option<f64>)> = (0..t.rows.len())
        .map(|r| {
            let inv: String = t.get(r, "inversion_length")?;
            Ok((
                t.get(r, "mesh")?,
                t.get(r, "length_ratio")?,
                t.get(r, "tip_flipped_fraction")?,
                inv.parse().ok(),
            ))
        })
        .collect::<anyhow::Result<_>>()?;
    let shells: u32 = t.get(0, "shells")?;
    let of = |mesh: &str| -> Vec<&(String, f64, f64, Option<f64>)> {
        rows.iter().filter(|r| r.0 == mesh).collect()
    };
    let at = |m: &[&(String, f64, f64, Option<f64>)], ratio: f64| {
        m.iter().find(|r| r.1 == ratio).map(|r| pct(r.2))
    };
    let torus = of("torus");
    let first = torus
        .iter()
        .find(|r| r.2 > 0.0)
        .context("the torus never folds")?;
    let last_clean = torus
        .iter()
        .rfind(|r| r.1 < first.1)
        .context("the torus folds at once")?;
    let mut out = format!(
        "Torus (major 1, minor 0.3: concave radius 0.7 at the inner equator), {shells} shells: no \
         flipped triangle up to length / radius = {}; the first flip is at {} (inversion length \
         {:.3}, at the inner equator), and the flipped fraction of the outermost shell grows to \
         {} at 1.5 and {} at 3.",
        last_clean.1,
        first.1,
        first.3.unwrap_or(f64::NAN),
        at(&torus, 1.5).unwrap_or_default(),
        at(&torus, 3.0).unwrap_or_default()
    );
    let fox = of("fox");
    if let Some(f) = fox.iter().find(|r| r.2 > 0.0) {
        out += &format!(
            " The Fox folds from a fur length of {} of its diagonal (inversion length {:.2} \
             units: its tightest concave crease), {} of the tip shell there, {} at 10 %.",
            pct(f.1),
            f.3.unwrap_or(f64::NAN),
            pct(f.2),
            at(&fox, 0.1).unwrap_or_default()
        );
    }
    Ok(out)
}

fn motion_text(s: &Sources, readme: bool) -> anyhow::Result<String> {
    let t = &s.motion;
    struct M {
        gravity: f64,
        dt: f64,
        preserve: bool,
        height: f64,
        stretch: f64,
        finite: bool,
    }
    let rows: Vec<M> = rows_of!(
        t,
        M {
            gravity: "gravity_over_length",
            dt: "frame_dt",
            preserve: "preserve_length",
            height: "min_height_fraction",
            stretch: "max_stretch",
            finite: "all_finite",
        }
    )?;
    let floor = furbake_viewer::reference::MIN_HEIGHT_FRACTION as f64;
    let min_h = |preserve: bool| {
        rows.iter()
            .filter(|r| r.preserve == preserve)
            .map(|r| r.height)
            .fold(f64::MAX, f64::min)
    };
    let mut gravities: Vec<f64> = rows.iter().map(|r| r.gravity).collect();
    gravities.sort_by(f64::total_cmp);
    gravities.dedup();
    // The largest gravity up to which the stretch mode keeps the floor (to 1e-3).
    let holds_to = gravities
        .iter()
        .copied()
        .take_while(|&g| {
            rows.iter()
                .filter(|r| !r.preserve && r.gravity <= g)
                .all(|r| r.height >= floor - 1e-3)
        })
        .last();
    let g_max = *gravities.last().context("no rows")?;
    let at_g_max = rows
        .iter()
        .filter(|r| !r.preserve && r.gravity == g_max)
        .map(|r| r.height)
        .fold(f64::MAX, f64::min);
    let all_finite = rows.iter().all(|r| r.finite);
    let overall = min_h(false).min(min_h(true));
    let holds = holds_to.map_or("at no gravity".to_string(), |g| {
        format!("up to gravity {g} × length")
    });
    let gpu = s
        .log
        .lines()
        .find_map(|l| {
            let i = l.find("fur reaches ")? + "fur reaches ".len();
            l[i..].split_whitespace().next().map(str::to_string)
        })
        .context("no `fur reaches` line in study_run.log")?;
    if readme {
        return Ok(format!(
            "- **Extreme motion**: at speeds up to 1e8, gravity up to {g_max:e} × length and frame \
             times up to 1e7 s {} and no tip goes through the skin (tips stay ≥ {} of their \
             height; the {} floor holds {holds}, f32 cancellation lowers it beyond). Figure: \
             `docs/stability_motion.png`.",
            if all_finite {
                "everything stays finite"
            } else {
                "NOT everything stays finite (see docs/stability_motion.csv)"
            },
            pct(overall),
            pct(floor)
        ));
    }
    let max_dt = rows.iter().map(|r| r.dt).fold(0.0, f64::max);
    let max_stretch = rows
        .iter()
        .filter(|r| !r.preserve)
        .map(|r| r.stretch)
        .fold(0.0, f64::max);
    let preserve_dev = rows
        .iter()
        .filter(|r| r.preserve)
        .map(|r| (r.stretch - 1.0).abs())
        .fold(0.0, f64::max);
    Ok(format!(
        "- {};\n\
         - **no tip goes through the skin anywhere**: the smallest tip height is {} of its rest \
         height (stretch mode) and {} (length-preserving mode){};\n\
         - stretch mode: strands stretch to at most {:.1} × (the cap, 1 + `BEND_CAP`); the floor \
         of {} of the height holds (to 1e-3) {holds}; at gravity {g_max:e} × length it degrades \
         to {} through float cancellation in `bound_offset` (an offset of 1e5 units minus its \
         own component along the direction in f32);\n\
         - length-preserving mode: strand length stays 1.0 (to {:.0e}); by design its floor is \
         lower (the bounded offset is renormalised to the strand length, which can tilt the tip \
         below the stretch mode's height).\n\
         - GPU: the demo sphere rendered at speed 1e8 and gravity 1e6 × length keeps all fur \
         inside the bound's projected radius (fur reaches {gpu} of it).",
        if all_finite {
            format!("every value is finite at every setting, including a {max_dt:e}-s frame")
        } else {
            "**some values are not finite** (docs/stability_motion.csv)".to_string()
        },
        pct(min_h(false)),
        pct(min_h(true)),
        if overall > 0.0 {
            ", always positive"
        } else {
            ""
        },
        max_stretch,
        pct(floor),
        pct(at_g_max),
        preserve_dev.max(1e-6)
    ))
}

fn seams_text(s: &Sources, readme: bool) -> anyhow::Result<String> {
    let t = &s.seams;
    let mut meshes: Vec<String> = Vec::new();
    let mut gap: BTreeMap<String, f64> = BTreeMap::new();
    let mut naive_tip: BTreeMap<String, f64> = BTreeMap::new();
    for r in 0..t.rows.len() {
        let m: String = t.get(r, "mesh")?;
        if !meshes.contains(&m) {
            meshes.push(m.clone());
        }
        let g: f64 = t.get(r, "gap_furbake_over_length")?;
        let e = gap.entry(m.clone()).or_insert(0.0);
        *e = e.max(g);
        if t.get::<f64>(r, "layer")? == 1.0 {
            naive_tip.insert(m, t.get(r, "gap_naive_over_length")?);
        }
    }
    let exact: Vec<String> = meshes.iter().filter(|m| gap[*m] == 0.0).cloned().collect();
    let rounding: Vec<String> = meshes
        .iter()
        .filter(|m| gap[*m] > 0.0)
        .map(|m| format!("{m} ≤ {:.0e}", gap[m]))
        .collect();
    let worst = meshes.iter().map(|m| gap[m]).fold(0.0, f64::max);
    let opened: Vec<String> = meshes
        .iter()
        .filter(|m| naive_tip.get(*m).is_some_and(|g| *g > 0.01))
        .map(|m| format!("the {m} by {} ×", sig2(naive_tip[m])))
        .collect();
    if readme {
        return Ok(format!(
            "- **Hard edges, seams, soups**: the largest gap between coincident shell vertices is \
             {} × the fur length (float rounding; exactly 0 for the {}); extruding along `NORMAL` \
             would open {} at the tips. Figure: `docs/stability_seams.png`.",
            if worst == 0.0 {
                "0".to_string()
            } else {
                format!("≤ {worst:.0e}")
            },
            and_list(&exact),
            and_list(&opened)
        ));
    }
    Ok(format!(
        "furbake's bake: **0 exactly** for the {}{}, in units of the fur length. The naive \
         extrusion along `NORMAL` would open {} the fur length at the tips.",
        and_list(&exact),
        if rounding.is_empty() {
            String::new()
        } else {
            format!("; float rounding for the rest ({})", rounding.join(", "))
        },
        and_list(&opened)
    ))
}

// ---------------------------------------------------------------------------------------------
// The bake bench

struct Bench {
    vertices: u64,
    shells: u32,
    bytes: f64,
    bake_ms: f64,
    memcpy_ms: f64,
    ratio: f64,
    gb_s: f64,
    peak: f64,
    png_ms: f64,
}

fn bench_rows(t: &Table) -> anyhow::Result<Vec<Bench>> {
    rows_of!(
        t,
        Bench {
            vertices: "input_vertices",
            shells,
            bytes: "output_bytes",
            bake_ms,
            memcpy_ms,
            ratio,
            gb_s: "bake_gb_s",
            peak: "peak_over_output",
            png_ms,
        }
    )
}

/// A bench table's inputs and flag sets (columns `input` and `flags`), each once, in order.
fn inputs_and_flags(t: &Table) -> anyhow::Result<(Vec<String>, Vec<String>)> {
    let (mut inputs, mut flags): (Vec<String>, Vec<String>) = (Vec::new(), Vec::new());
    for r in 0..t.rows.len() {
        let (i, fl) = (t.get::<String>(r, "input")?, t.get::<String>(r, "flags")?);
        if !flags.contains(&fl) {
            flags.push(fl);
        }
        if !inputs.contains(&i) {
            inputs.push(i);
        }
    }
    Ok((inputs, flags))
}

/// The row of a bench table for `input` baked with `flags`.
fn row_of(t: &Table, input: &str, flags: &str) -> Option<usize> {
    (0..t.rows.len()).find(|&r| {
        t.get::<String>(r, "input").is_ok_and(|x| x == input)
            && t.get::<String>(r, "flags").is_ok_and(|x| x == flags)
    })
}

/// A bench table as Markdown: a line per input, a column per flag set, each cell `cell(row)`
/// ("–" where that input was not baked with those flags).
fn input_flag_table(
    t: &Table,
    cell: impl Fn(usize) -> anyhow::Result<String>,
) -> anyhow::Result<String> {
    let (inputs, flags) = inputs_and_flags(t)?;
    let mut text = format!(
        "| input | {} |\n|---|{}\n",
        flags.join(" | "),
        "---|".repeat(flags.len())
    );
    for i in &inputs {
        let cells = flags
            .iter()
            .map(|fl| row_of(t, i, fl).map_or(Ok("–".into()), &cell))
            .collect::<anyhow::Result<Vec<_>>>()?;
        text += &format!("| {i} | {} |\n", cells.join(" | "));
    }
    Ok(text)
}

/// Column `column` of `rows` of a table, as numbers.
fn values(
    t: &Table,
    rows: impl IntoIterator<Item = usize>,
    column: &str,
) -> anyhow::Result<Vec<f64>> {
    rows.into_iter().map(|r| t.get(r, column)).collect()
}

/// The lean-files bench: a table of output over input and bytes per fur vertex per flag set, and
/// the medians over the shared assets (every input but the generated sphere).
fn bench_lean_findings(s: &Sources) -> anyhow::Result<String> {
    let t = &s.bench_lean;
    anyhow::ensure!(!t.rows.is_empty(), "bench_lean.csv has no rows");
    let f = |r: usize, c: &str| t.get::<f64>(r, c);
    let (inputs, flags) = inputs_and_flags(t)?;
    let mut text = String::from(
        "What a baked file costs to ship (`cargo bench --bench lean`, `docs/bench_lean.csv`, 32 \
         shells, release build): the output over the input's bytes, and the bytes the bake adds per \
         fur vertex (fur, indices, noise texture and JSON); the whole bake's time over the plain \
         bake's in the same run.\n\n",
    );
    text += &input_flag_table(t, |r| {
        Ok(format!(
            "{:.1}×, {:.0} B/v, {:.2}× time",
            f(r, "output_over_input")?,
            f(r, "added_bytes_per_fur_vertex")?,
            f(r, "time_over_plain")?
        ))
    })?;
    let median = |mut v: Vec<f64>| {
        v.sort_by(|a, b| a.total_cmp(b));
        let n = v.len();
        if n == 0 {
            f64::NAN
        } else if n % 2 == 1 {
            v[n / 2]
        } else {
            (v[n / 2 - 1] + v[n / 2]) / 2.0
        }
    };
    let shared: Vec<&String> = inputs.iter().filter(|i| !i.starts_with("sphere")).collect();
    text += "\nMedian output over input, over the shared assets:";
    for fl in &flags {
        let runs = shared.iter().filter_map(|i| row_of(t, i, fl));
        text += &format!(
            " {fl} {:.1}×;",
            median(values(t, runs, "output_over_input")?)
        );
    }
    text.pop();
    text += ".";
    Ok(text)
}

fn bench_three_findings(s: &Sources) -> anyhow::Result<String> {
    let t = &s.bench_three;
    anyhow::ensure!(!t.rows.is_empty(), "bench_three.csv has no rows");
    let f = |r: usize, c: &str| t.get::<f64>(r, c);
    let mut text = String::from(
        "The time until the three.js port shows a baked file (`cargo bench --bench three`, \
         `docs/bench_three.csv`, 32 shells, release build): `engines/three/viewer.html?file=` in \
         headless Chromium on SwiftShader at 800 × 600, a fresh browser and profile per load, the \
         file served over a local socket; from the navigation's start to the end of the first \
         frame that draws the fur (the viewer's performance marks), medians of the loads, which \
         alternate between the files. Each cell: the file's bytes, the time, and both over the \
         plain file's in the same run.\n\n",
    );
    text += &input_flag_table(t, |r| {
        Ok(format!(
            "{:.1} MB ({:.2}×), {:.1} s ({:.2}×)",
            f(r, "file_bytes")? / 1e6,
            f(r, "bytes_over_plain")?,
            f(r, "first_frame_ms")? / 1e3,
            f(r, "time_over_plain")?
        ))
    })?;
    // Each phase's median over the total's, over every file.
    let rows = 0..t.rows.len();
    let share = |c: &str| -> anyhow::Result<String> {
        let v: Vec<f64> = rows
            .clone()
            .map(|r| Ok(f(r, c)? / f(r, "first_frame_ms")?))
            .collect::<anyhow::Result<_>>()?;
        Ok(range(v, |x| format!("{:.0}", 100.0 * x)))
    };
    let compressed = rows.clone().filter(|&r| {
        t.get::<String>(r, "flags")
            .is_ok_and(|x| x.contains("compress"))
    });
    let compressed = values(t, compressed, "time_over_plain")?;
    let over = rows
        .clone()
        .map(|r| Ok(f(r, "steady_frame_ms")? > f(r, "first_frame_ms")?))
        .collect::<anyhow::Result<Vec<bool>>>()?
        .contains(&true);
    text += &format!(
        "\nWhat the time goes to (each phase's median over the total's, over every file): \
         rasterising one frame on SwiftShader (a later frame alone, timed in the same loads) {} %{}; \
         the page, three.js and the WebGL context before the file's fetch {} %; the download over \
         the local socket {} %; parsing and decoding {} %. The compressed files show in {}× the \
         plain file's time: here the bytes saved are a local socket's, and every variant draws \
         the same triangles; over a network, the download takes the bytes above at its bandwidth \
         instead.",
        share("steady_frame_ms")?,
        if over {
            " (over 100 %: the loads' noise on shared cores)"
        } else {
            ""
        },
        share("page_ms")?,
        share("download_ms")?,
        share("decode_ms")?,
        range(compressed, |x| format!("{x:.2}"))
    );
    Ok(text)
}

fn bench_cli_findings(s: &Sources) -> anyhow::Result<String> {
    let t = &s.bench_cli;
    anyhow::ensure!(!t.rows.is_empty(), "bench_cli.csv has no rows");
    let f = |r: usize, c: &str| t.get::<f64>(r, c);
    let rows = 0..t.rows.len();
    let ratio = range(values(t, rows.clone(), "ratio")?, |x| format!("{x:.2}"));
    // Peak RSS over the output, past the fixed cost of a process (the binary, the allocator).
    let big: Vec<usize> = rows
        .clone()
        .filter(|&r| f(r, "output_bytes").is_ok_and(|b| b >= 50e6))
        .collect();
    anyhow::ensure!(!big.is_empty(), "bench_cli.csv has no output over 50 MB");
    let rss = range(values(t, big, "rss_over_output")?, |x| format!("{x:.2}"));
    let runs = range(values(t, rows.clone(), "runs")?, |x| format!("{x:.0}"));
    let mut text = format!(
        "The whole `furbake bake` process (`cargo bench --bench cli`, `docs/bench_cli.csv`, release \
         build, medians of {runs} runs on 2 shared, noisy cores) takes {ratio} × the time of a copy \
         of its output with fsync, measured in the same run; peak RSS is {rss} × the output from \
         50 MB up."
    );
    // The issue-14 case, 250 k vertices × 32 shells, when it ran.
    if let Some(r) = rows.clone().find(|&r| {
        f(r, "shells").is_ok_and(|n| n == 32.0)
            && f(r, "input_vertices").is_ok_and(|v| (200e3..300e3).contains(&v))
    }) {
        text += &format!(
            " {} vertices × 32 shells ({}): {:.2} s against the copy's {:.2} s ({:.2} ×), peak RSS \
             {:.2} × the output",
            thousands(f(r, "input_vertices")? as u64),
            mb(f(r, "output_bytes")?),
            f(r, "bake_ms")? / 1e3,
            f(r, "copy_ms")? / 1e3,
            f(r, "ratio")?,
            f(r, "rss_over_output")?
        );
        if t.column("baseline_ms").is_ok() {
            text += &format!(
                "; the baseline build in the same runs (`FURBAKE_BENCH_BASELINE`): {:.2} s ({:.2} \
                 ×), peak RSS {:.2} ×",
                f(r, "baseline_ms")? / 1e3,
                f(r, "baseline_ratio")?,
                f(r, "baseline_rss_over_output")?
            );
        }
        text += ".";
    }
    Ok(text)
}

fn bench_view_findings(s: &Sources) -> anyhow::Result<String> {
    let t = &s.bench_view;
    anyhow::ensure!(!t.rows.is_empty(), "bench_view.csv has no rows");
    let f = |r: usize, c: &str| t.get::<f64>(r, c);
    let rows = 0..t.rows.len();
    // The smallest file's peak is mostly the process's own memory.
    let mut by_size: Vec<usize> = rows.collect();
    by_size.sort_by(|&a, &b| {
        let size = |r| f(r, "file_bytes").unwrap_or(0.0);
        size(a).total_cmp(&size(b))
    });
    let (smallest, largest) = (by_size[0], by_size[by_size.len() - 1]);
    let fixed = f(smallest, "peak_rss_bytes")?;
    let mut text = format!(
        "Previewing (`cargo bench --bench view`, `docs/bench_view.csv`: the whole `furbake view FILE \
         --screenshot` process at 64 × 64 on lavapipe, medians of {:.0} runs): the {} file of \
         {} vertices × {:.0} shells peaks at {:.2} × its size ({}) in {:.2} s. On lavapipe the \
         GPU's buffers are host memory and count in that; the {small} file peaks at {fixed}, most of \
         it the process's own.",
        f(largest, "runs")?,
        mb(f(largest, "file_bytes")?),
        thousands(f(largest, "input_vertices")? as u64),
        f(largest, "shells")?,
        f(largest, "rss_over_file")?,
        mb(f(largest, "peak_rss_bytes")?),
        f(largest, "view_ms")? / 1e3,
        small = mb(f(smallest, "file_bytes")?),
        fixed = mb(fixed),
    );
    if t.column("baseline_ms").is_ok() {
        text += &format!(
            " The baseline build in the same runs: {:.2} × in {:.2} s.",
            f(largest, "baseline_rss_over_file")?,
            f(largest, "baseline_ms")? / 1e3
        );
    }
    Ok(text)
}

fn bench_table(s: &Sources) -> anyhow::Result<String> {
    let mut t = String::from(
        "| input vertices | shells | output | bake ms | memcpy ms | bake / memcpy | bake GB/s | peak heap / output |\n|---|---|---|---|---|---|---|---|\n",
    );
    for b in bench_rows(&s.bench)? {
        t += &format!(
            "| {} | {} | {} | {:.1} | {:.1} | {:.2} | {:.2} | {:.2} |\n",
            thousands(b.vertices),
            b.shells,
            mb(b.bytes),
            b.bake_ms,
            b.memcpy_ms,
            b.ratio,
            b.gb_s,
            b.peak
        );
    }
    Ok(t)
}

fn bench_findings(s: &Sources, readme: bool) -> anyhow::Result<String> {
    let rows = bench_rows(&s.bench)?;
    anyhow::ensure!(!rows.is_empty(), "bench_bake.csv has no rows");
    let gbs = range(rows.iter().map(|b| b.gb_s), |x| format!("{x:.2}"));
    // "Large": past the fixed costs (the noise PNG, the allocator's first pages).
    let big: Vec<&Bench> = rows.iter().filter(|b| b.bytes >= 50e6).collect();
    anyhow::ensure!(!big.is_empty(), "bench_bake.csv has no output over 50 MB");
    let big_from = mb(big.iter().map(|b| b.bytes).fold(f64::MAX, f64::min));
    let ratio = range(big.iter().map(|b| b.ratio), |x| format!("{x:.2}"));
    let peak_big = range(big.iter().map(|b| b.peak), |x| format!("{x:.2}"));
    let small = rows
        .iter()
        .min_by(|a, b| a.bytes.total_cmp(&b.bytes))
        .unwrap();
    let large = rows
        .iter()
        .max_by(|a, b| a.bytes.total_cmp(&b.bytes))
        .unwrap();
    let vert = range(rows.iter().map(|b| b.vertices as f64), |x| {
        if x >= 1e6 {
            format!("{:.0} M", x / 1e6)
        } else {
            format!("{:.0} k", x / 1e3)
        }
    });
    let shells = range(rows.iter().map(|b| b.shells as f64), |x| format!("{x:.0}"));
    if readme {
        return Ok(format!(
            "Bake speed (`cargo bench -p furbake-core --bench bake`, `docs/bench_bake.csv`): \
             {gbs} GB/s of output from {vert} input vertices and {shells} shells, \
             {ratio} × a single-threaded memcpy of the same bytes for outputs from {big_from} \
             up, peak heap = the output ({peak_big} ×). {} vertices × {} shells ({}): {:.1} s.",
            thousands(large.vertices),
            large.shells,
            mb(large.bytes),
            large.bake_ms / 1e3
        ));
    }
    // Time per output byte, against the smallest case's.
    let per_byte = |b: &Bench| b.bake_ms / b.bytes;
    let dearest = rows
        .iter()
        .max_by(|a, b| per_byte(a).total_cmp(&per_byte(b)))
        .unwrap();
    let linear = if std::ptr::eq(dearest, small) {
        format!(
            "- **Cost is at most linear in the output size**: throughput is {gbs} GB/s, lowest \
             for the smallest output ({} GB/s at {}), {} GB/s at the largest ({}): {:.0}× the \
             output took {:.0}× the time, and no case costs more per byte than the smallest.",
            sig3(small.gb_s),
            mb(small.bytes),
            sig3(large.gb_s),
            mb(large.bytes),
            large.bytes / small.bytes,
            large.bake_ms / small.bake_ms
        )
    } else {
        format!(
            "- **Cost per byte is not flat**: throughput is {gbs} GB/s; the dearest case per \
             byte is {} vertices × {} shells ({} GB/s).",
            thousands(dearest.vertices),
            dearest.shells,
            sig3(dearest.gb_s)
        )
    };
    Ok(format!(
        "{linear} The only fixed cost is the noise PNG encode ({} ms), which is what makes the \
         smallest case slower than memcpy.\n\
         - **Ratio to memcpy** is {ratio} for outputs from {big_from} up (the bake fills in \
         parallel, the baseline copies on one thread): the bake runs at memory speed.\n\
         - **Peak memory is the output itself**: peak heap / output = {peak_big} from {big_from} \
         up ({:.2} for the smallest case, where the noise texture and PNG weigh in).",
        range(rows.iter().map(|b| b.png_ms), |x| format!("{x:.1}")),
        small.peak
    ))
}

/// The bytes and FLIP of every encoding at [`encodings::QUOTED_SHELLS`] shells, per scene (a
/// table for docs/study.md, a sentence per scene for README.md), and how far any encoding's FLIP
/// is from float's over the whole CSV.
fn encodings_text(s: &Sources, readme: bool) -> anyhow::Result<String> {
    let rows = &s.encodings;
    anyhow::ensure!(!rows.is_empty(), "study_encodings.csv has no rows");
    let n = encodings::QUOTED_SHELLS;
    let mib = |b: usize| b as f64 / (1 << 20) as f64;
    let mut text = String::new();
    if !readme {
        text += &format!(
            "At N = {n} (`docs/study_encodings.csv`; FLIP the mean of the three views; GPU: the \
             fur's decoded vertex and index bytes):\n\n\
             | scene | encoding | file MiB | file × float | GPU MiB | GPU B per fur vertex | \
             file / GPU | FLIP | FLIP − float |\n|---|---|---|---|---|---|---|---|---|\n"
        );
    }
    for sc in encodings::scenes(rows) {
        let at = |e: Encoding| -> anyhow::Result<(encodings::Point, usize)> {
            let p = encodings::curve(rows, &sc, e)
                .into_iter()
                .find(|p| p.shells == n)
                .ok_or_else(|| anyhow::anyhow!("{sc}: no {} row at N = {n}", e.name()))?;
            let v = rows
                .iter()
                .find(|r| r.scene == sc && r.encoding == e && r.shells == n)
                .map_or(0, |r| r.fur_vertices);
            Ok((p, v))
        };
        let (float, _) = at(Encoding::Float)?;
        if readme {
            let (qc, _) = at(Encoding::QuantizedCompressed)?;
            let (q, _) = at(Encoding::Quantized)?;
            let (c, _) = at(Encoding::Compressed)?;
            text += &format!(
                "- {sc}, N = {n}: file {:.2} MiB float, {:.2} quantized, {:.2} compressed, **{:.2} \
                 both** ({:.2}× float); on the GPU {:.2} MiB float, {:.2} quantized, so the leanest \
                 file is {:.2}× its GPU bytes; FLIP {:.4} float, {:.4} both.\n",
                mib(float.file_bytes),
                mib(q.file_bytes),
                mib(c.file_bytes),
                mib(qc.file_bytes),
                qc.file_bytes as f64 / float.file_bytes as f64,
                mib(float.gpu_bytes),
                mib(q.gpu_bytes),
                qc.file_bytes as f64 / qc.gpu_bytes as f64,
                float.flip,
                qc.flip,
            );
            continue;
        }
        for e in Encoding::ALL {
            let (p, v) = at(e)?;
            text += &format!(
                "| {sc} | {} | {:.2} | {:.2} | {:.2} | {:.1} | {:.2} | {:.4} | {:+.4} |\n",
                e.name(),
                mib(p.file_bytes),
                p.file_bytes as f64 / float.file_bytes as f64,
                mib(p.gpu_bytes),
                p.gpu_bytes as f64 / v.max(1) as f64,
                p.file_bytes as f64 / p.gpu_bytes as f64,
                p.flip,
                p.flip - float.flip,
            );
        }
    }
    // Over every scene, view and count: how far each encoding's FLIP is from float's.
    let mut worst = Vec::new();
    for e in &Encoding::ALL[1..] {
        let worst_row = rows
            .iter()
            .filter(|r| r.encoding == *e)
            .filter_map(|r| {
                rows.iter()
                    .find(|f| {
                        f.encoding == Encoding::Float
                            && f.scene == r.scene
                            && f.view == r.view
                            && f.shells == r.shells
                    })
                    .map(|f| (r, (r.error.flip - f.error.flip).abs()))
            })
            .max_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((r, d)) = worst_row {
            worst.push(format!(
                "{} {d:.4} (worst: {} {} at N = {})",
                e.name(),
                r.scene,
                r.view,
                r.shells
            ));
        }
    }
    let counts: Vec<u32> = {
        let mut c: Vec<u32> = rows.iter().map(|r| r.shells).collect();
        c.sort();
        c.dedup();
        c
    };
    text += &format!(
        "{}At every count from {} to {} shells and in every view, each encoding's FLIP is within \
         this of float's: {}.",
        if readme { "" } else { "\n" },
        counts.first().copied().unwrap_or(0),
        counts.last().copied().unwrap_or(0),
        worst.join(", ")
    );
    Ok(text)
}
