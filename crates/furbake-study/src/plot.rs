//! Charts with plotters: every figure is written as SVG and PNG from the same drawing code.
//! Both need a TrueType font for their text (plotters' `ab_glyph` backend, no system font
//! library); one is looked up among the usual system paths (or `FURBAKE_STUDY_FONT`), and
//! without one the figure is an error.

use std::path::{Path, PathBuf};

use anyhow::Context;
use plotters::coord::Shift;
use plotters::prelude::*;

/// One curve.
#[derive(Debug, Clone)]
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    /// Index into the palette.
    pub colour: usize,
    pub dashed: bool,
}

/// A labelled point (the knee, `--shells auto`).
#[derive(Debug, Clone)]
pub struct Marker {
    pub x: f64,
    pub y: f64,
    pub label: String,
    /// Filled circle (false) or triangle (true).
    pub triangle: bool,
}

/// One chart panel.
#[derive(Debug, Clone, Default)]
pub struct Panel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub log_x: bool,
    pub log_y: bool,
    pub series: Vec<Series>,
    pub markers: Vec<Marker>,
}

/// A titled grid of panels, written as one SVG and one PNG.
#[derive(Debug, Clone, Default)]
pub struct Figure {
    pub title: String,
    pub panels: Vec<Panel>,
    /// Panels per row.
    pub cols: usize,
}

impl Figure {
    /// Writes `stem.svg` and `stem.png` (see [`write_figure`]).
    pub fn write(&self, stem: &Path) -> anyhow::Result<Vec<PathBuf>> {
        write_figure(stem, &self.title, &self.panels, self.cols)
    }
}

const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
    RGBColor(140, 86, 75),
    RGBColor(127, 127, 127),
];

pub fn colour(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

const FONT_PATHS: [&str; 4] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
    "/Library/Fonts/Arial.ttf",
];

/// Registers a font for the bitmap backend once. `false` when none was found.
fn font_ready() -> bool {
    static READY: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *READY.get_or_init(|| {
        let path = std::env::var("FURBAKE_STUDY_FONT")
            .ok()
            .into_iter()
            .chain(FONT_PATHS.iter().map(|s| s.to_string()))
            .find(|p| Path::new(p).is_file());
        let Some(path) = path else { return false };
        let Ok(bytes) = std::fs::read(&path) else {
            return false;
        };
        let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
        plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).is_ok()
    })
}

/// Axis numbers: plain for 0.01..10000, `1e6` style outside, at most 4 significant digits.
pub fn fmt_num(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if !(0.01..10000.0).contains(&a) {
        let s = format!("{v:.0e}");
        return s;
    }
    let s = format!(
        "{:.*}",
        (3 - a.log10().floor() as i32).clamp(0, 4) as usize,
        v
    );
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    s
}

fn bounds(p: &Panel) -> ((f64, f64), (f64, f64)) {
    let pts = p
        .series
        .iter()
        .flat_map(|s| s.points.iter().copied())
        .chain(p.markers.iter().map(|m| (m.x, m.y)))
        .filter(|(x, y)| {
            x.is_finite() && y.is_finite() && (!p.log_x || *x > 0.0) && (!p.log_y || *y > 0.0)
        });
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for (x, y) in pts {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if x0 > x1 {
        return ((1.0, 10.0), (0.1, 1.0));
    }
    let pad = |lo: f64, hi: f64, log: bool| {
        if log {
            let (a, b) = (lo.log10(), hi.log10());
            let m = ((b - a) * 0.06).max(0.05);
            (10f64.powf(a - m), 10f64.powf(b + m))
        } else {
            let m = ((hi - lo) * 0.06).max(0.02 * hi.abs().max(lo.abs()).max(1e-3));
            (lo - m, hi + m)
        }
    };
    (pad(x0, x1, p.log_x), pad(y0, y1, p.log_y))
}

fn draw_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &Panel) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    let ((x0, x1), (y0, y1)) = bounds(p);
    macro_rules! body {
        ($chart:expr) => {{
            let mut chart = $chart;
            chart
                .configure_mesh()
                .x_desc(p.x_label.as_str())
                .y_desc(p.y_label.as_str())
                .label_style(("sans-serif", 13))
                .axis_desc_style(("sans-serif", 14))
                .light_line_style(RGBColor(235, 235, 235))
                .x_label_formatter(&|x| fmt_num(*x))
                .y_label_formatter(&|y| fmt_num(*y))
                .draw()
                .map_err(|e| anyhow::anyhow!("{e:?}"))?;
            for s in &p.series {
                let c = colour(s.colour);
                let pts: Vec<(f64, f64)> = s.points.clone();
                if s.dashed {
                    chart
                        .draw_series(DashedLineSeries::new(pts.clone(), 6, 4, c.stroke_width(2)))
                        .map_err(|e| anyhow::anyhow!("{e:?}"))?
                        .label(s.label.as_str())
                        .legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                        });
                    chart
                        .draw_series(
                            pts.iter()
                                .map(|&(x, y)| Cross::new((x, y), 3, c.stroke_width(1))),
                        )
                        .map_err(|e| anyhow::anyhow!("{e:?}"))?;
                } else {
                    chart
                        .draw_series(LineSeries::new(pts.clone(), c.stroke_width(2)))
                        .map_err(|e| anyhow::anyhow!("{e:?}"))?
                        .label(s.label.as_str())
                        .legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                        });
                    chart
                        .draw_series(pts.iter().map(|&(x, y)| Circle::new((x, y), 3, c.filled())))
                        .map_err(|e| anyhow::anyhow!("{e:?}"))?;
                }
            }
            for m in &p.markers {
                let style = BLACK.stroke_width(2);
                if m.triangle {
                    chart
                        .draw_series(std::iter::once(TriangleMarker::new((m.x, m.y), 8, style)))
                        .map_err(|e| anyhow::anyhow!("{e:?}"))?;
                } else {
                    chart
                        .draw_series(std::iter::once(Circle::new((m.x, m.y), 8, style)))
                        .map_err(|e| anyhow::anyhow!("{e:?}"))?;
                }
                chart
                    .draw_series(std::iter::once(Text::new(
                        m.label.clone(),
                        (m.x, m.y),
                        ("sans-serif", 13).into_font().color(&BLACK),
                    )))
                    .map_err(|e| anyhow::anyhow!("{e:?}"))?;
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(RGBColor(180, 180, 180))
                .label_font(("sans-serif", 12))
                .position(SeriesLabelPosition::UpperRight)
                .draw()
                .map_err(|e| anyhow::anyhow!("{e:?}"))?;
        }};
    }
    let mut builder = ChartBuilder::on(area);
    builder
        .caption(p.title.as_str(), ("sans-serif", 16))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(60);
    let err = |e| anyhow::anyhow!("{e:?}");
    match (p.log_x, p.log_y) {
        (true, true) => body!(builder
            .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
            .map_err(err)?),
        (true, false) => body!(builder
            .build_cartesian_2d((x0..x1).log_scale(), y0..y1)
            .map_err(err)?),
        (false, true) => body!(builder
            .build_cartesian_2d(x0..x1, (y0..y1).log_scale())
            .map_err(err)?),
        (false, false) => body!(builder.build_cartesian_2d(x0..x1, y0..y1).map_err(err)?),
    }
    Ok(())
}

fn draw_all<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    panels: &[Panel],
    cols: usize,
) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(|e| anyhow::anyhow!("{e:?}"))?;
    let root = root
        .titled(title, ("sans-serif", 18))
        .map_err(|e| anyhow::anyhow!("{e:?}"))?;
    let rows = panels.len().div_ceil(cols.max(1));
    let areas = root.split_evenly((rows, cols.max(1)));
    for (area, p) in areas.iter().zip(panels) {
        draw_panel(area, p)?;
    }
    root.present().map_err(|e| anyhow::anyhow!("{e:?}"))?;
    Ok(())
}

/// Writes `stem.svg` and `stem.png`, panels laid out in `cols` columns of
/// 520x400 px each. Returns the files written.
pub fn write_figure(
    stem: &Path,
    title: &str,
    panels: &[Panel],
    cols: usize,
) -> anyhow::Result<Vec<PathBuf>> {
    let cols = cols.max(1).min(panels.len().max(1));
    let rows = panels.len().div_ceil(cols) as u32;
    let (w, h) = (520 * cols as u32, 400 * rows + 30);
    let mut written = Vec::new();
    // Both backends lay text out with the registered font.
    if !font_ready() {
        anyhow::bail!(
            "no TrueType font found for the chart text: set FURBAKE_STUDY_FONT to a .ttf"
        );
    }
    let svg = stem.with_extension("svg");
    {
        let root = SVGBackend::new(&svg, (w, h)).into_drawing_area();
        draw_all(root, title, panels, cols)
            .with_context(|| format!("drawing {}", svg.display()))?;
    }
    written.push(svg);
    let png = stem.with_extension("png");
    let mut buf = vec![0u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        draw_all(root, title, panels, cols)
            .with_context(|| format!("drawing {}", png.display()))?;
    }
    let img = image::RgbImage::from_raw(w, h, buf).expect("buffer size");
    img.save_with_format(&png, image::ImageFormat::Png)
        .with_context(|| format!("writing {}", png.display()))?;
    written.push(png);
    Ok(written)
}
