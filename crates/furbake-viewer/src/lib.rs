//! furbake's viewer: previews a baked fur file with the technique's runtime shader
//! (docs/technique.md), headless (`--screenshot`) or in a window. It takes a plain
//! [`ViewOptions`]; the command line that fills it lives in the binary (src/view_cmd.rs).
//!
//! The fur primitive is drawn in one plain draw call after the opaque skin ([`render`]); the
//! shader (the core's WGSL prelude + fur_functions.wgsl + render/fur.wgsl) reproduces the technique's alpha fit, motion and lighting,
//! and the tests check it against the CPU reference to 1e-5.

pub mod camera;
pub mod error;
pub mod gpu;
pub mod headless;
pub mod mesh;
pub mod motion;
pub mod options;
pub mod params;
pub mod reference;
pub mod render;
pub mod shader;
pub mod skeleton;
pub mod source;
pub mod testing;
pub mod window;

pub use error::{Result, ViewerError};
pub use gpu::Gpu;
pub use headless::Offscreen;
pub use mesh::ViewMesh;
pub use motion::{MotionMode, MotionState, SpringDamper};
pub use options::ViewOptions;
pub use params::FurParams;
pub use render::{BlendMode, FinMode, FrameMotion, FrameStats, FurDraw, JointGpu, ViewSettings};
pub use skeleton::{JointPose, Skeleton, SkinMotion};

use anyhow::Context;

/// Settings for a mesh from the options: file defaults, then `--set`, camera, light.
pub fn settings_from_options(mesh: &ViewMesh, opts: &ViewOptions) -> Result<ViewSettings> {
    let mut s = ViewSettings::for_mesh(mesh);
    for a in &opts.set {
        s.params.apply_assignment(a)?;
    }
    if let Some((az, el, dist)) = opts.camera {
        s.camera.azimuth_deg = az;
        s.camera.elevation_deg = el;
        if let Some(d) = dist {
            s.camera.distance = d;
        }
    }
    if let Some((az, el)) = opts.light {
        s.light.azimuth_deg = az;
        s.light.elevation_deg = el;
    }
    s.length_preserving = opts.preserve_length;
    s.exposure = opts.exposure;
    s.lod = opts.lod;
    s.fins = opts.fins;
    if !(opts.fin_power.is_finite() && opts.fin_power > 0.0) {
        return Err(ViewerError::BadValue {
            name: "fin-power".into(),
            message: format!("{} must be a positive number", opts.fin_power),
        });
    }
    s.fin_power = opts.fin_power;
    if let Some(k) = opts.lod {
        if !mesh.lods.iter().any(|l| l.level == k) {
            return Err(ViewerError::BadValue {
                name: "lod".into(),
                message: format!(
                    "{}: no level {k}; the file has levels {}",
                    opts.file.display(),
                    mesh.lods
                        .iter()
                        .map(|l| l.level.to_string())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            });
        }
    }
    Ok(s)
}

/// The skinned motion `--animation` asks for: None for an unskinned file (where
/// `--animation NAME` is an error naming the file), the rest pose for `--animation none`,
/// otherwise the named (or the first) animation.
pub fn skin_motion_for(mesh: &ViewMesh, opts: &ViewOptions) -> Result<Option<SkinMotion>> {
    let wanted = opts.animation.as_deref();
    let Some(skeleton) = mesh.skeleton.clone() else {
        return match wanted {
            None | Some("none") => Ok(None),
            Some(name) => Err(ViewerError::File {
                path: opts.file.clone(),
                message: format!("no animation `{name}`: the file is not skinned"),
            }),
        };
    };
    let animation = match wanted {
        Some("none") => None,
        Some(name) => Some(
            skeleton
                .find_animation(name)
                .map_err(|e| ViewerError::File {
                    path: opts.file.clone(),
                    message: e.to_string(),
                })?,
        ),
        None => skeleton.animations().into_iter().next(),
    };
    Ok(Some(SkinMotion::with_lag_unit(
        skeleton,
        animation,
        mesh.bounding_radius(),
    )))
}

/// One line about what a frame drew: level of detail and animation.
pub fn describe_frame(
    off: &Offscreen,
    settings: &ViewSettings,
    stats: &FrameStats,
    skin: Option<&SkinMotion>,
) -> String {
    let lods = off.mesh.lods();
    let lod = &lods[stats.lod as usize];
    let (_, h) = off.size();
    let px = render::projected_sphere_px(&settings.camera, off.mesh.centre, off.mesh.radius, h);
    let thresholds: Vec<String> = off
        .mesh
        .lod_thresholds_px()
        .iter()
        .map(|t| format!("{t:.0}"))
        .collect();
    let mut line = format!(
        "LOD {} ({} shells, {} fur indices; {}; sphere {px:.0} px, level thresholds {} px)",
        lod.level,
        lod.shells,
        stats.fur_indices(),
        if settings.lod.is_some() {
            "forced"
        } else {
            "auto"
        },
        thresholds.join(" / ")
    );
    if let Some(m) = skin {
        match &m.animation {
            Some(a) => line += &format!("; animation {} at {:.3} s", a.name, m.time),
            None => line += "; rest pose",
        }
    }
    line
}

/// Motion scale: paths are sized to the model's bounding radius.
pub fn motion_for(mesh: &ViewMesh, opts: &ViewOptions) -> MotionState {
    MotionState::new(opts.motion, mesh.bounding_radius(), opts.velocity)
}

/// Renders `--screenshot` (and `--turntable`) offscreen. Returns the files written.
pub fn screenshot(
    opts: &ViewOptions,
    mesh: &ViewMesh,
    out: &std::path::Path,
) -> Result<Vec<std::path::PathBuf>> {
    let settings = settings_from_options(mesh, opts)?;
    let mut motion = motion_for(mesh, opts);
    motion.advance_to(opts.time.max(0.0));
    let mut skin = skin_motion_for(mesh, opts)?;
    let gpu = Gpu::headless()?;
    let (w, h) = opts.size;
    let mut off = Offscreen::new(gpu, mesh, w, h, opts.blend)?;
    if let Some(skin) = skin.as_mut() {
        skin.advance_to(opts.time.max(0.0));
        off.set_joints(&skin.joints())?;
    }
    let mut written = Vec::new();
    match opts.turntable {
        None => {
            let (img, stats) =
                off.render(&settings, &headless::frame_motion(&motion), FurDraw::Merged)?;
            println!("{}", describe_frame(&off, &settings, &stats, skin.as_ref()));
            headless::save_png(&img, out)?;
            written.push(out.to_path_buf());
        }
        Some(0) => {
            return Err(ViewerError::BadValue {
                name: "turntable".into(),
                message: "needs at least 1 frame".into(),
            })
        }
        Some(k) => {
            for i in 0..k {
                let mut s = settings.clone();
                s.camera.azimuth_deg += 360.0 * i as f32 / k as f32;
                let (img, _) = off.render(&s, &headless::frame_motion(&motion), FurDraw::Merged)?;
                let path = headless::numbered_path(out, i, k);
                headless::save_png(&img, &path)?;
                written.push(path);
            }
        }
    }
    Ok(written)
}

/// `furbake view`: a screenshot when `--screenshot` is given, otherwise a window.
pub fn run(opts: &ViewOptions) -> anyhow::Result<()> {
    let mesh = source::load_source(&opts.file)?;
    match &opts.screenshot {
        Some(out) => {
            let written = screenshot(opts, &mesh, out)
                .with_context(|| format!("rendering {}", opts.file.display()))?;
            for p in written {
                println!("wrote {}", p.display());
            }
            Ok(())
        }
        None => {
            if opts.turntable.is_some() {
                anyhow::bail!("--turntable writes images: give it --screenshot NAME.png");
            }
            window::run_window(opts, mesh)?;
            Ok(())
        }
    }
}
