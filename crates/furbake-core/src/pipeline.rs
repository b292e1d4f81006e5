//! The whole bake, in one function: [`run`] checks the parameters, then loads, prepares,
//! generates the noise, bakes the shells and (with `quantize`) quantises. Every caller (the
//! CLI, the viewer's re-bake, the study, the benches, the fuzz targets) goes through it; none
//! chains the stages itself. Writing is [`crate::write::write`].

use std::path::PathBuf;

use crate::{
    bake::{self, BakedAsset},
    demo,
    error::Result,
    load,
    mesh::Mesh,
    noise,
    params::BakeParams,
    prepare,
};

/// What to bake.
#[derive(Debug, Clone)]
pub enum Input {
    /// The built-in demo sphere ([`demo::default_demo`]).
    Demo,
    /// A GLB, glTF or OBJ file.
    File(PathBuf),
    /// A file's bytes already in memory; the path picks the format, names the input and
    /// anchors relative URIs (the fuzz targets).
    Bytes { path: PathBuf, bytes: Vec<u8> },
    /// A mesh already in memory.
    Mesh(Mesh),
}

/// The pipeline's stages, in order, as [`Progress::stage`] announces them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    Load,
    Prepare,
    Noise,
    /// The shell stage, with the resolved shell count.
    Shells(u32),
    Quantize,
}

impl Stage {
    /// How many stages [`run`] announces at most (for a progress bar's length).
    pub const COUNT: u64 = 5;

    pub fn describe(self) -> String {
        match self {
            Stage::Load => "loading".into(),
            Stage::Prepare => "preparing the base mesh (normals, UVs, meshopt, weld)".into(),
            Stage::Noise => "generating the noise texture".into(),
            Stage::Shells(n) => format!("baking {n} shells"),
            Stage::Quantize => "quantizing (KHR_mesh_quantization)".into(),
        }
    }
}

/// Told what the pipeline does while it runs. Every method has an empty default.
pub trait Progress {
    /// A stage starts.
    fn stage(&mut self, _stage: Stage) {}
    /// Something the user must know about the input or the result (also in [`Baked::warnings`]).
    fn warning(&mut self, _message: &str) {}
    /// What the pipeline chose or did (also in [`Baked::notes`]).
    fn note(&mut self, _message: &str) {}
}

/// A [`Progress`] that ignores everything.
pub struct Silent;
impl Progress for Silent {}

/// What [`run`] returns.
#[derive(Debug, Clone)]
pub struct Baked {
    /// The baked asset; `asset.inputs` lists every file the bake read.
    pub asset: BakedAsset,
    /// Dropped or questionable input, and folding fur (each already told to the progress).
    pub warnings: Vec<String>,
    /// What the pipeline chose: `--shells auto`'s count, quantisation's bytes per vertex.
    pub notes: Vec<String>,
    /// The input and every file it pulled in (external buffers): never to be written.
    pub files: Vec<PathBuf>,
    /// `--shells auto`'s note, when the count was chosen.
    pub shells_auto: Option<String>,
    /// Bytes per shell vertex before quantisation (equal to the asset's without it).
    pub float_bytes_per_vertex: usize,
}

/// The source name recorded in extras and used in messages.
fn source_name(input: &Input, params: &BakeParams) -> String {
    if !params.source.is_empty() {
        return params.source.clone();
    }
    match input {
        Input::Demo => demo::DEMO_SOURCE.into(),
        Input::File(p) | Input::Bytes { path: p, .. } => p.display().to_string(),
        Input::Mesh(_) => String::new(),
    }
}

/// Bake `input` with `params`: the one way to bake.
pub fn run(input: Input, params: &BakeParams, progress: &mut dyn Progress) -> Result<Baked> {
    params.check()?;
    if let (Input::File(path), Some(output)) = (&input, &params.output) {
        // Before the load: a bake that could never be written is refused at once.
        crate::write::refuse_overwriting_inputs(std::slice::from_ref(path), output)?;
    }
    let source = source_name(&input, params);
    let params = &BakeParams {
        source: source.clone(),
        ..params.clone()
    };
    // Messages name the input; an unnamed in-memory mesh is "input".
    let named = if source.is_empty() { "input" } else { &source };

    progress.stage(Stage::Load);
    let mut warnings = Vec::new();
    let mut files = Vec::new();
    let options = load::LoadOptions {
        mesh_name: params.mesh_name.clone(),
        allow_outside: params.allow_outside,
        max_bytes: params.max_output_bytes,
    };
    let loaded = |l: load::Loaded, files: &mut Vec<PathBuf>, warnings: &mut Vec<String>| {
        files.extend(l.external_files);
        warnings.extend(l.warnings);
        l.mesh
    };
    let mesh = match input {
        Input::Demo => demo::default_demo(),
        Input::Mesh(mesh) => mesh,
        Input::File(path) => {
            let l = load::load(&path, &options)?;
            files.push(path);
            loaded(l, &mut files, &mut warnings)
        }
        Input::Bytes { path, bytes } => {
            let l = load::load_bytes(&path, &bytes, &options)?;
            loaded(l, &mut files, &mut warnings)
        }
    };
    if let Some(output) = &params.output {
        crate::write::refuse_overwriting_inputs(&files, output)?;
    }
    for w in &warnings {
        progress.warning(w);
    }

    progress.stage(Stage::Prepare);
    let prepared = prepare::prepare(mesh, params.uv, named)?;
    let length = bake::resolve_length(params.length, &prepared.mesh)?;
    let (shells, shells_auto) = bake::auto::resolve(params.shells, length);
    let mut notes = Vec::new();
    if let Some(note) = &shells_auto {
        progress.note(note);
        notes.push(note.clone());
    }
    // Fur longer than a concave radius folds the shells: say where and how much.
    if let Some(w) = bake::curvature::fold_report(&prepared, length, shells).warning() {
        progress.warning(&w);
        warnings.push(w);
    }

    progress.stage(Stage::Noise);
    let texture = noise::generate(
        params.noise_kind,
        params.noise_size,
        params.noise_frequency,
        params.seed,
    )?;

    progress.stage(Stage::Shells(shells));
    let mut asset = bake::bake_prepared(&prepared, length, shells, texture, params)?;
    asset.inputs = files.clone();
    let float_bytes_per_vertex = bake::quantize::bytes_per_vertex(&asset.layout);
    if params.quantize {
        progress.stage(Stage::Quantize);
        asset = bake::quantize::quantize(&asset);
        let note = format!(
            "quantized: {} bytes per shell vertex (float: {float_bytes_per_vertex})",
            bake::quantize::bytes_per_vertex(&asset.layout)
        );
        progress.note(&note);
        notes.push(note);
    }
    Ok(Baked {
        asset,
        warnings,
        notes,
        files,
        shells_auto,
        float_bytes_per_vertex,
    })
}

/// Bake a mesh in memory, quietly: [`run`] on [`Input::Mesh`], the asset only.
pub fn bake(mesh: &Mesh, params: &BakeParams) -> Result<BakedAsset> {
    run(Input::Mesh(mesh.clone()), params, &mut Silent).map(|b| b.asset)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Shells;

    /// Records what the pipeline tells its progress.
    #[derive(Default)]
    struct Log(Vec<Stage>, Vec<String>);
    impl Progress for Log {
        fn stage(&mut self, s: Stage) {
            self.0.push(s);
        }
        fn note(&mut self, n: &str) {
            self.1.push(n.into());
        }
    }

    fn small() -> BakeParams {
        BakeParams {
            shells: Shells::Fixed(4),
            noise_size: 64,
            noise_frequency: 8.0,
            ..BakeParams::default()
        }
    }

    #[test]
    fn stages_run_in_order_and_the_demo_is_named() {
        let mut log = Log::default();
        let params = BakeParams {
            quantize: true,
            ..small()
        };
        let baked = run(Input::Demo, &params, &mut log).unwrap();
        assert_eq!(
            log.0,
            [
                Stage::Load,
                Stage::Prepare,
                Stage::Noise,
                Stage::Shells(4),
                Stage::Quantize
            ]
        );
        assert_eq!(baked.asset.extras.source, demo::DEMO_SOURCE);
        assert!(baked.asset.quantization.is_some());
        assert_eq!(log.1, baked.notes);
        assert!(
            baked.float_bytes_per_vertex
                > crate::bake::quantize::bytes_per_vertex(&baked.asset.layout)
        );
    }

    #[test]
    fn bad_parameters_are_refused_before_the_load() {
        // The file does not exist: a refusal that names --shells proves nothing was loaded.
        let params = BakeParams {
            shells: Shells::Fixed(0),
            ..small()
        };
        let mut log = Log::default();
        let e = run(Input::File("/nonexistent/x.glb".into()), &params, &mut log).unwrap_err();
        assert!(e.to_string().contains("--shells"), "{e}");
        assert!(log.0.is_empty());
    }

    #[test]
    fn a_size_refusal_names_the_output() {
        let params = BakeParams {
            max_output_bytes: 1000,
            output: Some("out/fur.glb".into()),
            ..small()
        };
        let e = run(Input::Demo, &params, &mut Silent)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("out/fur.glb") && e.contains("--max-output"),
            "{e}"
        );
    }

    #[test]
    fn auto_shells_are_resolved_from_the_fur_on_screen() {
        let params = BakeParams {
            shells: Shells::Auto(crate::params::AutoTarget {
                fur: crate::params::FurOnScreen::Pixels(40.0),
                max_gap_px: 1.0,
            }),
            ..small()
        };
        let baked = run(Input::Demo, &params, &mut Silent).unwrap();
        assert_eq!(baked.asset.extras.shells, 40);
        assert!(baked.shells_auto.unwrap().contains("chose 40"));
    }
}
