//! furbake's viewer: previews a baked fur file with the technique's runtime shader
//! (docs/technique.md), headless (`--screenshot`) or in a window. It takes a plain
//! [`ViewOptions`]; the command line that fills it lives in the binary (src/view_cmd.rs).
//!
//! Each part is one plain draw call in its own material ([`render`]): the skin parts opaque
//! first, in their base colour (factor × texture), then each fur primitive's shells, whose
//! colour is its material's base colour at the strand's root. The shader (the core's WGSL
//! prelude + fur_functions.wgsl + render/fur.wgsl) reproduces the technique's alpha fit,
//! motion and lighting, and the tests check it against the CPU reference to 1e-5.

pub mod camera;
pub mod error;
pub mod gpu;
pub mod headless;
pub mod mesh;
pub mod motion;
pub mod options;
pub mod params;
/// The CPU reference of every shader function: the technique crate's.
pub use furbake_technique::reference;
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

/// Renders `--screenshot` (and `--turntable`) offscreen. Returns the files written. The mesh
/// is freed as it goes to the GPU ([`Offscreen::with_owned_mesh`]): a large file's arrays are
/// not held twice, nor through the renders.
pub fn screenshot(
    opts: &ViewOptions,
    mesh: ViewMesh,
    out: &std::path::Path,
) -> Result<Vec<std::path::PathBuf>> {
    let settings = opts.settings(&mesh)?;
    let mut motion = opts.motion_state(&mesh);
    motion.advance_to(opts.time.max(0.0));
    let mut skin = opts.skin_motion(&mesh)?;
    let gpu = Gpu::headless()?;
    let (w, h) = opts.size;
    let mut off = Offscreen::with_owned_mesh(gpu, mesh, w, h, opts.blend)?;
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
            let written = screenshot(opts, mesh, out)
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
