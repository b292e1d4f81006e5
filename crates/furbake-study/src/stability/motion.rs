//! 3. Extreme motion: tip penetration and strand stretch under huge velocity, gravity and frame
//!    times (the viewer's bounded offset and spring-damper), and a GPU render of the bound.

use furbake_core::demo;
use furbake_viewer::{
    motion::SpringDamper, reference, BlendMode, FrameMotion, FurDraw, Gpu, Offscreen,
};
use glam::Vec3;

use super::{Context, SweepOutput};
use crate::csv::{Record, Table};
use crate::metrics;
use crate::plot::{Figure, Panel, Series};
use crate::scene;

pub const SPEEDS: [f32; 9] = [0.0, 0.1, 0.3, 1.0, 3.0, 10.0, 100.0, 1e4, 1e8];
pub const GRAVITIES: [f32; 5] = [0.0, 0.3, 3.0, 30.0, 1e6];
pub const FRAME_DTS: [f32; 4] = [1.0 / 60.0, 0.5, 60.0, 1e7];
/// The probe sphere's fur length (its radius is 1).
pub const LENGTH: f32 = 0.1;
/// The GPU check's speed and gravity (over the fur length): the sweep's extremes.
pub const RENDER_SPEED: f32 = 1e8;
pub const RENDER_GRAVITY: f32 = 1e6;

#[derive(Debug, Clone)]
pub struct MotionRow {
    pub speed: f32,
    pub gravity_over_length: f32,
    pub frame_dt: f32,
    pub preserve: bool,
    /// Smallest `(p - root) . dir / height` over every direction and layer: the tip's height
    /// above the skin as a fraction of its rest height (negative: through the skin).
    pub min_height_fraction: f32,
    /// Largest `|p - root| / height`: 1 is the rest length.
    pub max_stretch: f32,
    pub all_finite: bool,
}

impl Record for MotionRow {
    const COLUMNS: &'static [&'static str] = &[
        "speed",
        "gravity_over_length",
        "frame_dt",
        "preserve_length",
        "min_height_fraction",
        "max_stretch",
        "all_finite",
    ];
    fn fields(&self) -> Vec<String> {
        vec![
            self.speed.to_string(),
            self.gravity_over_length.to_string(),
            self.frame_dt.to_string(),
            self.preserve.to_string(),
            format!("{:.6}", self.min_height_fraction),
            format!("{:.6}", self.max_stretch),
            self.all_finite.to_string(),
        ]
    }
}

/// Fur directions of a unit sphere, and the layers of 32 shells.
fn motion_probe() -> (Vec<Vec3>, Vec<f32>) {
    let dirs: Vec<Vec3> = demo::sphere(1.0, 24, 12)
        .positions
        .iter()
        .map(|p| p.normalize())
        .collect();
    let layers: Vec<f32> = (1..=32).map(|k| k as f32 / 32.0).collect();
    (dirs, layers)
}

/// One point of the motion sweep: the object moves at `speed` (mesh units / s, along a fixed
/// oblique axis) after rest; the spring-damper takes one frame of `dt` (and then two more);
/// the shader's offset (gravity + movement, bounded) is applied to every probe vertex.
pub fn motion_point(
    length: f32,
    speed: f32,
    gravity_over_length: f32,
    dt: f32,
    preserve: bool,
) -> MotionRow {
    let (dirs, layers) = motion_probe();
    let mut spring = SpringDamper::default();
    let target = Vec3::new(1.0, -0.6, 0.3).normalize() * speed;
    for _ in 0..3 {
        spring.step(target, dt);
    }
    let scale = 0.5 * length; // the bake's default movement_scale
    let g = gravity_over_length * length;
    let m = reference::movement_offset(spring.value, scale, Vec3::ONE);
    let mut min_h = f32::INFINITY;
    let mut max_s: f32 = 0.0;
    let mut finite = spring.value.is_finite();
    for &d in &dirs {
        for &l in &layers {
            let offset = furbake_core::technique::gravity(l, -Vec3::Y, g)
                + furbake_core::technique::movement(l, m);
            let root = d; // unit sphere
            let h = length * l;
            let pos = root + d * h;
            let p = reference::displace(pos, d, length, l, offset, preserve);
            finite &= p.is_finite();
            min_h = min_h.min((p - root).dot(d) / h);
            max_s = max_s.max((p - root).length() / h);
        }
    }
    MotionRow {
        speed,
        gravity_over_length,
        frame_dt: dt,
        preserve,
        min_height_fraction: min_h,
        max_stretch: max_s,
        all_finite: finite,
    }
}

pub fn motion_sweep(length: f32) -> Vec<MotionRow> {
    let mut rows = Vec::new();
    for preserve in [false, true] {
        for &dt in &FRAME_DTS {
            for &g in &GRAVITIES {
                for &v in &SPEEDS {
                    rows.push(motion_point(length, v, g, dt, preserve));
                }
            }
        }
    }
    rows
}

/// GPU check of the bound: the demo sphere at a huge speed and gravity, rendered from the side;
/// returns the largest distance of a covered pixel from the image centre over the bound's
/// radius in pixels (`<= 1`: no fur outside `radius + (1 + BEND_CAP) * length`), and how many
/// pixels show anything at all.
pub fn motion_render_check(
    gpu: Gpu,
    size: u32,
    speed: f32,
    gravity_over_length: f32,
) -> anyhow::Result<(f32, usize)> {
    let sc = scene::sphere_scene();
    let b = scene::bake_scene(&sc, 16, false)?;
    let mut s = furbake_viewer::ViewSettings::for_mesh(&b.view);
    s.camera.azimuth_deg = 0.0;
    s.camera.elevation_deg = 0.0;
    let len = b.view.extras.length;
    s.params.gravity_force = gravity_over_length * len;
    let motion = FrameMotion {
        time: 0.0,
        object_position: Vec3::ZERO,
        fur_velocity: Vec3::new(1.0, -0.6, 0.3).normalize() * speed,
    };
    let mut off = Offscreen::new(gpu, &b.view, size, size, BlendMode::Blend)?;
    let (img, _) = off.render(&s, &motion, FurDraw::Merged)?;
    let bg = metrics::background_srgb(s.clear_colour);
    // Projected radius of a sphere of radius R at distance D, fov f: screen half-height
    // covers D tan(f/2), and a sphere's silhouette is at R / sqrt(D^2 - R^2) in tan units.
    let bound = 1.0 + (1.0 + reference::BEND_CAP) * len;
    let d = s.camera.distance;
    let tan_half = (s.camera.fov_y_deg.to_radians() * 0.5).tan();
    let r_px = bound / (d * d - bound * bound).sqrt() / tan_half * size as f32 * 0.5;
    let c = size as f32 * 0.5;
    let mut worst: f32 = 0.0;
    let mut covered = 0;
    for (x, y, p) in img.enumerate_pixels() {
        let diff: i32 = (0..3).map(|k| (p[k] as i32 - bg[k] as i32).abs()).sum();
        if diff > 6 {
            covered += 1;
            let r = ((x as f32 + 0.5 - c).powi(2) + (y as f32 + 0.5 - c).powi(2)).sqrt();
            worst = worst.max(r / r_px);
        }
    }
    Ok((worst, covered))
}

/// Per strand mode, the tip height and the stretch against speed, worst over frame times.
pub fn figure(rows: &[MotionRow]) -> Figure {
    let mut panels = Vec::new();
    for (preserve, mode) in [(false, "stretch (technique)"), (true, "length-preserving")] {
        for (height, what, y_label) in [
            (true, "height", "min tip height / rest height"),
            (false, "stretch", "max strand length / rest length"),
        ] {
            let mut p = Panel {
                title: format!("{mode}: {what}, every frame time"),
                x_label: "object speed + 1 (mesh units / s)".into(),
                y_label: y_label.into(),
                log_x: true,
                ..Panel::default()
            };
            for (gi, &g) in GRAVITIES.iter().enumerate() {
                let points = SPEEDS
                    .iter()
                    .map(|&v| {
                        let sel = rows.iter().filter(|r| {
                            r.preserve == preserve && r.gravity_over_length == g && r.speed == v
                        });
                        let y = if height {
                            sel.map(|r| r.min_height_fraction as f64)
                                .fold(f64::INFINITY, f64::min)
                        } else {
                            sel.map(|r| r.max_stretch as f64).fold(0.0, f64::max)
                        };
                        (v as f64 + 1.0, y)
                    })
                    .collect();
                p.series.push(Series {
                    label: format!("gravity {g} × length"),
                    points,
                    colour: gi,
                    dashed: false,
                });
            }
            panels.push(p);
        }
    }
    let dts: Vec<String> = FRAME_DTS
        .iter()
        .map(|&dt| {
            if dt < 1.0 / 59.0 {
                "1/60".to_string()
            } else {
                dt.to_string()
            }
        })
        .collect();
    Figure {
        title: format!(
            "3. Extreme motion: bounded offset (floor {}, cap {} × height), worst over dt ∈ {{{}}} s",
            reference::MIN_HEIGHT_FRACTION,
            reference::BEND_CAP,
            dts.join(", ")
        ),
        panels,
        cols: 2,
    }
}

pub fn run(ctx: &Context) -> anyhow::Result<SweepOutput> {
    let rows = motion_sweep(LENGTH);
    let (worst, covered) = motion_render_check(
        Gpu::headless()?,
        ctx.size.min(160),
        RENDER_SPEED,
        RENDER_GRAVITY,
    )?;
    Ok(SweepOutput {
        stem: "stability_motion",
        table: Table::of(&rows),
        figure: Some(figure(&rows)),
        markdown: None,
        note: Some(format!(
            "GPU render at speed {RENDER_SPEED:e}, gravity {RENDER_GRAVITY:e} x length: fur reaches {worst:.3} of the bound radius ({covered} pixels covered)"
        )),
    })
}
