//! `furbake bake`: arguments → [`BakeParams`], then `pipeline::run` with a progress bar, then
//! `write::write` and the summary.

use std::path::Path;
use std::process::ExitCode;
use std::time::{Duration, Instant};

use furbake_core::bake::flip_chart;
use furbake_core::bake::quantize::bytes_per_vertex;
use furbake_core::budget;
use furbake_core::params::StrandWidth;
use furbake_core::params::{AutoTarget, FurOnScreen, MaskSource, Shells, UvMode};
use furbake_core::pipeline::{self, Input, Progress, Stage};
use furbake_core::{demo, write, BakeParams, Length};
use indicatif::{ProgressBar, ProgressStyle};

pub use crate::bake_args::BakeArgs;
use crate::bake_args::ShellsArg;

impl BakeArgs {
    /// The bake's parameters, checked before anything is loaded (masks are read last).
    fn params(&self, output: &Path) -> anyhow::Result<BakeParams> {
        let fur = match (self.target_px, self.view) {
            (Some(px), _) => Some(FurOnScreen::Pixels(px)),
            (None, Some(v)) => Some(FurOnScreen::View(v)),
            (None, None) => None,
        };
        let shells = match (self.shells, fur) {
            (ShellsArg::Fixed(n), _) => Shells::Fixed(n),
            (ShellsArg::Auto, Some(fur)) => Shells::Auto(AutoTarget { fur, max_gap_px: self.max_gap_px }),
            (ShellsArg::Auto, None) => anyhow::bail!("--shells auto needs --target-px P (the fur's on-screen length) or --view DISTANCE,FOV_DEG,HEIGHT_PX"),
        };
        // Strands unless asked, for every input: on real models `classic` reads as blotches, and
        // `furbake bake` and `furbake demo` bake one file (the demo's noise).
        let default_noise = demo::DEMO_NOISE;
        let mut params = BakeParams {
            shells,
            noise_kind: self.noise.unwrap_or(default_noise),
            fins: self.fins,
            lods: self.lods,
            // A budget bakes the leanest encoding.
            quantize: self.quantize || self.budget.is_some(),
            compress: self.compress || self.budget.is_some(),
            concave_shortening: !self.no_shortening,
            strand_width: match (
                self.input_uvs_for_fur,
                self.strand_width,
                self.strand_width_rel,
            ) {
                (true, _, _) => None,
                (false, Some(w), _) => Some(StrandWidth::Absolute(w)),
                (false, None, Some(r)) => Some(StrandWidth::Relative(r)),
                (false, None, None) => Some(StrandWidth::default()),
            },
            length: match (self.length, self.length_rel) {
                (Some(l), _) => Length::Absolute(l),
                (None, Some(r)) => Length::Relative(r),
                (None, None) => Length::default(),
            },
            density: self.density,
            reference_shells: self.reference_shells,
            seed: self.seed,
            noise_size: self.noise_size,
            noise_frequency: self.noise_frequency,
            clump: self.clump,
            uv: self.uv.unwrap_or(UvMode::Input),
            // OBJ: one object, by name.
            mesh_name: match self.mesh.as_slice() {
                [one] => Some(one.clone()),
                _ => None,
            },
            selection: furbake_core::params::Selection {
                meshes: self.mesh.clone(),
                materials: self.material.clone(),
                exclude: self.exclude.clone(),
            },
            fur_colour: self.fur_colour,
            allow_outside: self.allow_outside,
            max_output_bytes: self.max_output.saturating_mul(1 << 20),
            output: Some(output.to_path_buf()),
            ..BakeParams::default()
        };
        params.check()?;
        write::output_files(output)?; // an unknown extension is refused before the load
        let mask = |m: &Option<String>| -> anyhow::Result<Option<MaskSource>> {
            Ok(match m.as_deref() {
                None => None,
                Some("color") => Some(MaskSource::VertexColor),
                Some(path) => Some(MaskSource::from_image(Path::new(path))?),
            })
        };
        params.length_mask = mask(&self.length_mask)?;
        params.density_mask = mask(&self.density_mask)?;
        if let Some(source) = &self.comb {
            params.comb = Some(furbake_core::params::Comb {
                source: furbake_core::params::CombSource::parse(source)?,
                strength: self.comb_strength,
                label: source.clone(),
            });
            params.check()?;
        }
        Ok(params)
    }
}

/// The progress bar: a step per stage (its position counts the stages done), warnings and
/// notes printed above it.
struct Bar {
    bar: ProgressBar,
    source: String,
    quiet: bool,
}

impl Progress for Bar {
    fn stage(&mut self, stage: Stage) {
        if stage != Stage::Load {
            // --budget bakes a few times: the bar grows, keeping a step for the write.
            if self.bar.position() + 2 > self.bar.length().unwrap_or(0) {
                self.bar.inc_length(1);
            }
            self.bar.inc(1)
        }
        self.bar.set_message(stage.describe());
    }
    fn warning(&mut self, message: &str) {
        self.bar
            .suspend(|| eprintln!("warning: {}: {message}", self.source));
    }
    fn note(&mut self, message: &str) {
        if !self.quiet {
            self.bar.suspend(|| eprintln!("{message}"))
        }
    }
}

pub fn run(args: &BakeArgs) -> anyhow::Result<ExitCode> {
    let started = Instant::now();
    let output = args.output_path();
    let params = args.params(&output)?;
    let input = args.input.clone().map_or(Input::Demo, Input::File);
    let bar = if args.quiet || args.json {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(
            Stage::COUNT + 1 - u64::from(!params.quantize) - u64::from(!params.compress),
        )
        // the stages and the write
    };
    bar.set_style(
        ProgressStyle::with_template("{spinner} [{pos}/{len}] {msg} ({elapsed})")
            .expect("valid template"),
    );
    bar.enable_steady_tick(Duration::from_millis(120));
    let source = args.input.as_ref().map(|p| p.display().to_string());
    let source = source.unwrap_or(demo::DEMO_SOURCE.into());
    let quiet = args.quiet;
    let mut progress = Bar { bar, source, quiet };
    let (baked, choice) = match args.budget {
        None => (pipeline::run(input, &params, &mut progress)?, None),
        Some(limit) => {
            let prepared = pipeline::prepare(input, &params, &mut progress)?;
            let c = budget::fit(&prepared, limit, &output, &mut progress)?;
            let report = c.describe(limit);
            let json = serde_json::json!({
                "limit": limit, "shells": c.shells, "encoding": budget::encoding(&params),
                "bytes": c.bytes, "measured": c.measured, "flip": flip_json(c.shells, params.fins),
            });
            (c.baked, Some((report, json)))
        }
    };
    progress.bar.inc(1);
    progress
        .bar
        .set_message(format!("writing {}", output.display()));
    let written = write::write(&output, &baked.scene)?;
    progress.bar.finish_and_clear();

    let scene = &baked.scene;
    let first = &scene.furs[0].asset;
    let bytes: u64 = written
        .iter()
        .filter_map(|p| std::fs::metadata(p).ok())
        .map(|m| m.len())
        .sum();
    let (shells, seconds) = (scene.extras.shells, started.elapsed().as_secs_f64());
    if args.json {
        let spreads: Vec<_> = baked
            .spreads
            .iter()
            .map(|(label, s)| serde_json::json!({"surface": label, "cv": s.cv, "no_uv_area": s.degenerate_area}))
            .collect();
        let summary = serde_json::json!({
            "output": written.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
            "source": scene.extras.source, "shells": shells, "length": scene.extras.length,
            "fur_primitives": scene.furs.len(),
            "base_vertices": scene.base_vertex_count(), "vertices": scene.fur_vertex_count(),
            "triangles": scene.fur_triangle_count(), "bytes": bytes, "warnings": baked.warnings,
            "shells_auto": baked.shells_auto, "fins": first.layout.fins,
            "bytes_per_vertex": bytes_per_vertex(&first.layout),
            "float_bytes_per_vertex": baked.float_bytes_per_vertex,
            "lods": first.extras.lods.len(), "seconds": seconds,
            "strand_width": scene.extras.strand_width,
            "fur_uv_spread": baked.asset_spread.map(|s| s.cv), "fur_uv_spread_per_surface": spreads,
            "inverted_fraction": baked.inverted_fraction,
            "mean_length_factor": baked.mean_length_factor,
            "budget": choice.as_ref().map(|c| &c.1),
        });
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else if !args.quiet {
        if let Some((report, _)) = &choice {
            eprintln!("{report}");
        }
        eprintln!(
            "baked {shells} shells on {} surface{} × {} vertices = {} fur vertices, {} fur triangles, {bytes} bytes → {} ({seconds:.2} s)",
            scene.furs.len(), if scene.furs.len() == 1 { "" } else { "s" },
            scene.base_vertex_count(), scene.fur_vertex_count(), scene.fur_triangle_count(), output.display(),
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// `--json`'s figure for what `shells` cost: the study's FLIP at it and at the default count.
fn flip_json(shells: u32, fins: bool) -> serde_json::Value {
    let default = furbake_core::format::DEFAULT_SHELLS;
    let [front, grazing] = flip_chart::flips(shells, fins);
    let [front_d, grazing_d] = flip_chart::flips(default, fins);
    let charted = match front.place {
        flip_chart::Place::Within => "within",
        flip_chart::Place::Below(_) => "below the chart's fewest shells (the fewest's figure)",
        flip_chart::Place::Above(_) => "above the chart's most shells (the most's figure)",
    };
    serde_json::json!({
        "scene": flip_chart::SCENE, "fins": fins, "source": flip_chart::SOURCE,
        flip_chart::VIEWS[0]: front.value, flip_chart::VIEWS[1]: grazing.value,
        "charted": charted, "default_shells": default,
        "at_default": { flip_chart::VIEWS[0]: front_d.value, flip_chart::VIEWS[1]: grazing_d.value },
    })
}
