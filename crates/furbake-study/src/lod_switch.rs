//! LOD switches: how visible the viewer's switch between two adjacent levels of detail is. A
//! bake with `--lods` is viewed from the distance where the viewer's size rule
//! (`furbake_viewer::render::lod`) switches from one level to the next, once shrinking and once
//! growing (the hysteresis puts them on either side of the threshold), and the two levels' renders
//! at that distance are compared with FLIP.

use furbake_core::{BakeParams, Shells};
use furbake_viewer::render::lod;
use furbake_viewer::{BlendMode, FrameMotion, FurDraw, Gpu, Offscreen, ViewSettings};

use crate::csv::Record;
use crate::metrics::{self, ImageError};
use crate::scene::{self, Scene};

/// One switch between level `finer` and level `finer + 1`.
#[derive(Debug, Clone)]
pub struct Switch {
    pub scene: String,
    /// "shrinking" (finer to coarser) or "growing" (coarser to finer).
    pub direction: &'static str,
    pub finer_shells: u32,
    pub coarser_shells: u32,
    /// The bounding sphere's height on screen at the switch, and the viewport's height.
    pub sphere_px: f32,
    pub viewport_px: u32,
    /// The fur's on-screen length there (seen side-on), pixels.
    pub fur_px: f32,
    /// The coarser level's render against the finer one's.
    pub error: ImageError,
}

impl Record for Switch {
    const COLUMNS: &'static [&'static str] = &[
        "scene",
        "direction",
        "finer_shells",
        "coarser_shells",
        "sphere_px",
        "viewport_px",
        "fur_px",
        "flip",
        "dssim",
        "rmse",
    ];
    fn fields(&self) -> Vec<String> {
        vec![
            self.scene.clone(),
            self.direction.to_string(),
            self.finer_shells.to_string(),
            self.coarser_shells.to_string(),
            format!("{:.1}", self.sphere_px),
            self.viewport_px.to_string(),
            format!("{:.2}", self.fur_px),
            format!("{:.6}", self.error.flip),
            format!("{:.6}", self.error.dssim),
            format!("{:.6}", self.error.rmse),
        ]
    }
}

/// Every switch of `scene` baked with `shells` shells and `--lods`, in a `size`-px viewport,
/// the images supersampled by `supersample` per axis (as the chart's, `ChartConfig::supersample`).
pub fn switches(
    gpu: Gpu,
    sc: &Scene,
    shells: u32,
    size: u32,
    supersample: u32,
) -> anyhow::Result<Vec<Switch>> {
    let params = BakeParams {
        shells: Shells::Fixed(shells),
        lods: true,
        ..sc.params.clone()
    };
    let baked = scene::bake_mesh(&sc.mesh, &params)?;
    let m = &baked.view;
    anyhow::ensure!(
        m.lods.len() > 1,
        "{}: the bake has no levels of detail",
        sc.name
    );
    let ss = supersample.max(1);
    let mut off = Offscreen::new(gpu, m, size * ss, size * ss, BlendMode::Blend)?;
    let (centre, radius) = (off.mesh.centre, off.mesh.radius);
    let thresholds = off.mesh.lod_thresholds_px();
    let base = scene::settings(m, ViewSettings::for_mesh(m).camera);
    let still = FrameMotion::default();
    let mut out = Vec::new();
    for k in 0..m.lods.len() - 1 {
        let [shrinking, growing] = lod::switch_points_px(thresholds[k + 1]);
        for (direction, px) in [("shrinking", shrinking), ("growing", growing)] {
            let mut s = base.clone();
            s.camera.target = centre;
            s.camera.distance = lod::distance_for_sphere_px(s.camera.fov_y_deg, radius, size, px);
            let mut render = |level: u32| -> anyhow::Result<image::RgbaImage> {
                let mut s = s.clone();
                s.lod = Some(level);
                let (img, stats) = off.render(&s, &still, FurDraw::Merged)?;
                anyhow::ensure!(stats.lod == level, "drew level {} for {level}", stats.lod);
                Ok(metrics::downsample(&img, ss))
            };
            let finer = render(m.lods[k].level)?;
            let coarser = render(m.lods[k + 1].level)?;
            let bg = metrics::background_srgb(s.clear_colour);
            out.push(Switch {
                scene: sc.name.clone(),
                direction,
                finer_shells: m.lods[k].shells,
                coarser_shells: m.lods[k + 1].shells,
                sphere_px: px,
                viewport_px: size,
                fur_px: px * m.extras.length / (2.0 * radius),
                error: metrics::compare(&coarser, &finer, bg),
            });
        }
    }
    Ok(out)
}
