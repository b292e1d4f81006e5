//! The whole bake: [`run`] checks the parameters, then loads, prepares each surface that grows
//! fur, generates the noise, bakes each surface's shells and (with `quantize`, `compress`)
//! encodes them. Every caller (the CLI, the viewer's re-bake, the study, the benches, the fuzz
//! targets) goes through it; none chains the stages itself. [`run`] is [`prepare`] (what does
//! not depend on the shell count) then [`Prepared::bake`] (what does), so `--budget`
//! (budget.rs) can bake a few counts from one preparation. Writing is
//! [`crate::write::write`].

use std::path::PathBuf;

use crate::{
    bake::{
        self,
        scene::{BakedScene, SurfaceFur},
    },
    demo,
    error::Result,
    format::{FurExtras, Primitives, FORMAT_VERSION},
    load::{self, carry, Surface},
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
    Compress,
}

impl Stage {
    /// How many stages [`run`] announces at most (for a progress bar's length).
    pub const COUNT: u64 = 6;

    pub fn describe(self) -> String {
        match self {
            Stage::Load => "loading".into(),
            Stage::Prepare => "preparing the surfaces (normals, fur UVs, meshopt, weld)".into(),
            Stage::Noise => "generating the noise texture".into(),
            Stage::Shells(n) => format!("baking {n} shells"),
            Stage::Quantize => "quantizing (KHR_mesh_quantization)".into(),
            Stage::Compress => "compressing (EXT_meshopt_compression)".into(),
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
    /// The baked scene; `scene.inputs` lists every file the bake read.
    pub scene: BakedScene,
    /// Dropped or questionable input, and folding fur (each already told to the progress).
    pub warnings: Vec<String>,
    /// What the pipeline chose: `--shells auto`'s count, quantisation's bytes per vertex.
    pub notes: Vec<String>,
    /// The input and every file it pulled in (external buffers, images): never to be written.
    pub files: Vec<PathBuf>,
    /// `--shells auto`'s note, when the count was chosen.
    pub shells_auto: Option<String>,
    /// Bytes per fur vertex before quantisation (equal to the scene's without it).
    pub float_bytes_per_vertex: usize,
    /// Per surface: its label and the spread of its fur texel size (prepare/fur_uv.rs).
    pub spreads: Vec<(String, prepare::Spread)>,
    /// The spread over the whole asset, in scene units (`None` without fur UVs of its own).
    pub asset_spread: Option<prepare::Spread>,
    /// The fraction of the outermost shells' area that is inverted, over the whole asset.
    pub inverted_fraction: f32,
    /// The area-weighted mean length factor over the whole asset (1: the length asked for).
    pub mean_length_factor: f32,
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
    let prepared = prepare(input, params, progress)?;
    let shells = prepared.shells;
    prepared.bake(shells, progress)
}

/// Everything of a bake that does not depend on the shell count: the loaded input, its
/// prepared surfaces with their masks and fold statistics, and the noise. [`Prepared::bake`]
/// bakes it at any count, as often as asked.
pub struct Prepared {
    /// The parameters, with the source name filled in.
    params: BakeParams,
    /// The input's name in messages.
    named: String,
    files: Vec<PathBuf>,
    /// The load's warnings (already told to the progress).
    warnings: Vec<String>,
    /// The notes that do not depend on the shell count (already told).
    notes: Vec<String>,
    /// The count `params.shells` resolves to (`--shells auto`'s choice), and its note.
    pub shells: u32,
    shells_auto: Option<String>,
    surfaces: Vec<Surface>,
    prepared: Vec<prepare::PreparedMesh>,
    masks: Vec<Option<bake::masks::Masks>>,
    stats: Vec<bake::FoldStats>,
    texture: noise::NoiseTexture,
    noise_png: Vec<u8>,
    carried: carry::Carried,
    diagonal: f32,
    length: f32,
    spreads: Vec<SurfaceSpread>,
    asset_spread: Option<prepare::Spread>,
    inverted_fraction: f32,
    mean_length_factor: f32,
}

impl Prepared {
    /// The parameters the bake runs with.
    pub fn params(&self) -> &BakeParams {
        &self.params
    }
}

/// Load and prepare `input`: every stage before the shells ([`Stage::Load`], [`Stage::Prepare`],
/// [`Stage::Noise`]).
pub fn prepare(input: Input, params: &BakeParams, progress: &mut dyn Progress) -> Result<Prepared> {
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
    let (loaded, files) = load_input(input, params)?;
    // The noise depends on the parameters alone: it is made (and encoded) beside the
    // preparation, once the input has loaded (a bad input's error does not wait for it).
    let noise_job = NoiseJob::start(params);
    if let Some(output) = &params.output {
        crate::write::refuse_overwriting_inputs(&files, output)?;
    }
    let mut warnings = loaded.warnings.clone();
    for w in &warnings {
        progress.warning(w);
    }
    let carried = loaded.carried;
    let mut surfaces = if carried.is_none() {
        vec![surface_of_mesh(loaded.mesh, params, named)]
    } else {
        loaded.surfaces
    };

    progress.stage(Stage::Prepare);
    // Sizes are in scene units (the bounds of every surface where the scene puts it), and
    // each surface takes them in its own mesh's units.
    let diagonal = scene_diagonal(&surfaces);
    let (mut prepared, spreads) = prepare_surfaces(&mut surfaces, params, named, diagonal)?;
    // Combed before anything measures the directions (the folds, the shortening, the fill).
    let (bent, comb_note) = comb_surfaces(
        &surfaces,
        &mut prepared,
        params,
        named,
        progress,
        &mut warnings,
    )?;
    // A comb that bent nothing is not recorded: the file is the uncombed bake's.
    let params = &BakeParams {
        comb: params.comb.clone().filter(|_| bent),
        ..params.clone()
    };
    if !diagonal.is_finite() {
        return Err(crate::error::Error::input(
            std::path::Path::new(named),
            "the scene, with its node transforms, is wider than 32-bit floats measure",
        ));
    }
    let asset_spread = asset_spread(&surfaces, &prepared, &spreads);
    let length = bake::resolve_length_in(params.length, diagonal)?;
    let (shells, shells_auto) = bake::auto::resolve(params.shells, length);
    let mut notes: Vec<String> = comb_note.into_iter().collect();
    if let Some(note) = &shells_auto {
        progress.note(note);
        notes.push(note.clone());
    }
    if params.noise_size.is_none() {
        let note = noise::default_size_note(params.noise_frequency);
        progress.note(&note);
        notes.push(note);
    }
    let folds = measure_folds(&surfaces, &prepared, length, params)?;

    progress.stage(Stage::Noise);
    let (texture, noise_png) = noise_job.wait()?;
    // A mesh without a document is carried in one of its own, made from its prepared form.
    let carried = carried.unwrap_or_else(|| carry::of_mesh(&prepared[0].mesh));
    Ok(Prepared {
        params: params.clone(),
        named: named.to_string(),
        files,
        warnings,
        notes,
        shells,
        shells_auto,
        surfaces,
        prepared,
        masks: folds.masks,
        stats: folds.stats,
        texture,
        noise_png,
        carried,
        diagonal,
        length,
        spreads,
        asset_spread,
        inverted_fraction: folds.inverted_fraction,
        mean_length_factor: folds.mean_length_factor,
    })
}

/// [`Stage::Load`]: the input, and every file it read (the input's own path first).
fn load_input(input: Input, params: &BakeParams) -> Result<(load::Loaded, Vec<PathBuf>)> {
    let options = load::LoadOptions {
        mesh_name: params.mesh_name.clone(),
        selection: params.selection.clone(),
        allow_outside: params.allow_outside,
        max_bytes: params.max_output_bytes,
    };
    let mut files = Vec::new();
    let loaded = match input {
        Input::Demo => in_memory(demo::default_demo()),
        Input::Mesh(mesh) => in_memory(mesh),
        Input::File(path) => {
            let l = load::load(&path, &options)?;
            files.push(path);
            l
        }
        Input::Bytes { path, bytes } => load::load_bytes(&path, &bytes, &options)?,
    };
    files.extend(loaded.external_files.iter().cloned());
    Ok((loaded, files))
}

/// The one surface of a mesh that came without a document: its joints only with a rig, and a
/// material colour (a texture's white, or the technique's base colour).
fn surface_of_mesh(mut mesh: Mesh, params: &BakeParams, named: &str) -> Surface {
    if mesh.joints.is_some() && mesh.rig.is_none() {
        mesh.joints = None;
        mesh.weights = None;
    }
    if mesh.base_colour_factor.is_none() {
        // No material: a texture gives the colour; without one the skin and the fur take
        // the technique's base colour.
        let c = params.shader.base_colour;
        mesh.base_colour_factor = Some(match mesh.base_colour_texture {
            Some(_) => [1.0; 4],
            None => [c[0], c[1], c[2], 1.0],
        });
    }
    let name = if mesh.name.is_empty() {
        named
    } else {
        &mesh.name
    };
    Surface {
        mesh_index: 0,
        primitive_index: 0,
        material: Some(0),
        transform: glam::Mat4::IDENTITY,
        label: format!("mesh '{name}'"),
        mesh,
    }
}

/// A surface's label and the spread of its fur texel size.
type SurfaceSpread = (String, prepare::Spread);

/// [`Stage::Prepare`]: each surface's mesh, prepared (taken out of its surface), with the fur
/// UVs' spread of each surface that has them.
fn prepare_surfaces(
    surfaces: &mut [Surface],
    params: &BakeParams,
    named: &str,
    diagonal: f32,
) -> Result<(Vec<prepare::PreparedMesh>, Vec<SurfaceSpread>)> {
    // One repeat of the noise texture spans `noise_frequency` strands.
    let tile = params
        .strand_width
        .map(|w| w.resolve(diagonal) * params.noise_frequency);
    let mut prepared = Vec::with_capacity(surfaces.len());
    let mut spreads = Vec::new();
    for s in surfaces.iter_mut() {
        let scale = s.scale();
        let local_tile = tile.map(|t| move |_: f32| t / scale);
        let p = prepare::prepare(
            std::mem::take(&mut s.mesh),
            params.uv,
            local_tile.as_ref().map(|t| t as &dyn Fn(f32) -> f32),
            &format!("{named}: {}", s.label),
        )?;
        if let Some(uvs) = &p.mesh.fur_uvs {
            spreads.push((
                s.label.clone(),
                prepare::fur_uv::spread(&p.mesh.positions, &p.mesh.indices, uvs),
            ));
        }
        prepared.push(p);
    }
    Ok((prepared, spreads))
}

/// `--comb` on each surface's fur directions (bake/comb.rs), its direction carried into each
/// surface's mesh space; what it could not do is told as warnings, how far it held back as a
/// note (told, and returned). Whether it bent any direction.
fn comb_surfaces(
    surfaces: &[Surface],
    prepared: &mut [prepare::PreparedMesh],
    params: &BakeParams,
    named: &str,
    progress: &mut dyn Progress,
    warnings: &mut Vec<String>,
) -> Result<(bool, Option<String>)> {
    let Some(comb) = &params.comb else {
        return Ok((false, None));
    };
    let mut warn = |w: String| {
        progress.warning(&w);
        warnings.push(w);
    };
    if let crate::params::CombSource::MorphTarget(k) = comb.source {
        let most = prepared.iter().map(|p| p.mesh.morph_targets.len()).max();
        if most.is_none_or(|m| k >= m) {
            return Err(crate::error::Error::input(
                std::path::Path::new(named),
                format!(
                    "--comb morph:{k}: no surface has a morph target {k} (the most any has is {})",
                    most.unwrap_or(0)
                ),
            ));
        }
    }
    let (mut bent, mut limited) = (0usize, 0usize);
    for (s, p) in surfaces.iter().zip(prepared.iter_mut()) {
        if let crate::params::CombSource::MorphTarget(k) = comb.source {
            if k >= p.mesh.morph_targets.len() {
                warn(format!(
                    "--comb {}: {} has no morph target {k}, so its fur is not combed",
                    comb.label, s.label
                ));
                continue;
            }
        }
        let to_local = glam::Mat3::from_mat4(s.transform).inverse();
        let label = format!("{named}: {}", s.label);
        let c = bake::comb::apply(p, comb, to_local, &label)?;
        if c.without_frame > 0 {
            warn(format!(
                "--comb {}: {} vertices of {} have a flow but no tangent frame (their UVs are degenerate), so their fur is not combed",
                comb.label, c.without_frame, s.label
            ));
        }
        bent += c.bent;
        limited += c.limited;
    }
    let mut note = None;
    if bent == 0 {
        warn(format!(
            "--comb {} bent no fur direction (a neutral flow map, or a direction along the fur everywhere): the file is baked, and recorded, without a comb",
            comb.label
        ));
    } else if limited > 0 {
        let n = format!(
            "--comb {}: the lean stopped {}° above the skin at {limited} of the {bent} combed positions",
            comb.label,
            crate::format::COMB_MIN_ELEVATION_DEG
        );
        progress.note(&n);
        note = Some(n);
    }
    Ok((bent > 0, note))
}

/// The fur texel size's spread over the whole asset, in scene units (`None` without fur UVs).
fn asset_spread(
    surfaces: &[Surface],
    prepared: &[prepare::PreparedMesh],
    spreads: &[SurfaceSpread],
) -> Option<prepare::Spread> {
    let parts: Vec<prepare::SpreadPart> = surfaces
        .iter()
        .zip(prepared)
        .filter_map(|(s, p)| {
            let uvs = p.mesh.fur_uvs.as_deref()?;
            Some((
                p.mesh.positions.as_slice(),
                p.mesh.indices.as_slice(),
                uvs,
                s.scale(),
            ))
        })
        .collect();
    match (parts.as_slice(), spreads) {
        ([], _) => None,
        // One surface in its own units: the asset's spread is the surface's.
        ([(.., scale)], [(_, spread)]) if *scale == 1.0 => Some(*spread),
        _ => Some(prepare::spread_of(&parts)),
    }
}

/// Each surface's masks and fold statistics, computed once, and how much folds and how long
/// the fur stays over the whole asset (area-weighted in scene units).
struct Folds {
    masks: Vec<Option<bake::masks::Masks>>,
    stats: Vec<bake::FoldStats>,
    inverted_fraction: f32,
    mean_length_factor: f32,
}

fn measure_folds(
    surfaces: &[Surface],
    prepared: &[prepare::PreparedMesh],
    length: f32,
    params: &BakeParams,
) -> Result<Folds> {
    // With the inverted fraction the concave shortening measured on the masks, when it did.
    let (masks, measured): (Vec<Option<bake::masks::Masks>>, Vec<Option<f32>>) = surfaces
        .iter()
        .zip(prepared)
        .map(|(s, p)| bake::baked_masks_measured(p, length / s.scale(), params))
        .collect::<Result<Vec<_>>>()?
        .into_iter()
        .unzip();
    let (mut area, mut inverted, mut factor) = (0.0f64, 0.0f64, 0.0f64);
    let mut stats = Vec::with_capacity(surfaces.len());
    for (((s, p), m), measured) in surfaces.iter().zip(prepared).zip(&masks).zip(measured) {
        let f = bake::fold_stats_measured(p, m.as_ref(), length / s.scale(), measured);
        stats.push(f);
        let a = f.area as f64 * (s.scale() as f64).powi(2);
        area += a;
        inverted += a * f.inverted_fraction as f64;
        factor += a * f.mean_length_factor as f64;
    }
    let (inverted_fraction, mean_length_factor) = if area > 0.0 {
        ((inverted / area) as f32, (factor / area) as f32)
    } else {
        (0.0, 1.0)
    };
    Ok(Folds {
        masks,
        stats,
        inverted_fraction,
        mean_length_factor,
    })
}

impl Prepared {
    /// Bake the shell stage and what follows it ([`Stage::Shells`], [`Stage::Quantize`],
    /// [`Stage::Compress`]) at `shells` (1..=256).
    pub fn bake(&self, shells: u32, progress: &mut dyn Progress) -> Result<Baked> {
        crate::params::check_shells(shells)?;
        let mut warnings = self.warnings.clone();
        let mut notes = self.notes.clone();
        for w in self.fold_warnings(shells) {
            progress.warning(&w);
            warnings.push(w);
        }

        progress.stage(Stage::Shells(shells));
        let mut furs = self.bake_surfaces(shells, progress, &mut warnings)?;
        let float_bytes_per_vertex = bake::quantize::bytes_per_vertex(&furs[0].asset.layout);
        if self.params.quantize {
            progress.stage(Stage::Quantize);
            notes.push(quantize(&mut furs, float_bytes_per_vertex));
            progress.note(notes.last().unwrap());
        }
        if self.params.compress {
            progress.stage(Stage::Compress);
            notes.push(compress(&mut furs)?);
            progress.note(notes.last().unwrap());
        }
        let scene = BakedScene {
            carried: self.carried.clone(),
            extras: self.scene_extras(&furs, shells),
            furs,
            noise: self.texture.clone(),
            noise_png: self.noise_png.clone(),
            inputs: self.files.clone(),
        };
        self.refuse_oversized(&scene)?;
        Ok(Baked {
            scene,
            warnings,
            notes,
            files: self.files.clone(),
            shells_auto: self.shells_auto.clone().filter(|_| shells == self.shells),
            float_bytes_per_vertex,
            spreads: self.spreads.clone(),
            asset_spread: self.asset_spread,
            inverted_fraction: self.inverted_fraction,
            mean_length_factor: self.mean_length_factor,
        })
    }

    /// Where fur longer than a concave radius folds the shells, and how much, per surface.
    fn fold_warnings(&self, shells: u32) -> Vec<String> {
        let surfaces = self.surfaces.iter().zip(&self.prepared);
        surfaces
            .zip(&self.masks)
            .zip(&self.stats)
            .filter_map(|(((s, p), m), f)| {
                let length = self.length / s.scale();
                let w = bake::fold_warning(p, m.as_ref(), f, length, shells, &self.params)?;
                Some(if self.surfaces.len() > 1 {
                    format!("{}: {w}", s.label)
                } else {
                    w
                })
            })
            .collect()
    }

    /// [`Stage::Shells`]: each surface's fur, under the whole file's byte budget. A surface its
    /// material's alpha cuts out everywhere grows none (a warning says so); at least one must.
    fn bake_surfaces(
        &self,
        shells: u32,
        progress: &mut dyn Progress,
        warnings: &mut Vec<String>,
    ) -> Result<Vec<SurfaceFur>> {
        let params = &self.params;
        let mut furs = Vec::with_capacity(self.surfaces.len());
        let mut total_bytes = 0u64;
        let surfaces = self.surfaces.iter().zip(&self.prepared);
        for ((s, p), m) in surfaces.zip(&self.masks) {
            let local = BakeParams {
                // The budget is the whole file's.
                max_output_bytes: params.max_output_bytes.saturating_sub(total_bytes),
                ..params.clone()
            };
            let cut_out = m.as_ref().is_some_and(|m| {
                params.length_mask.is_none()
                    && params.fur_colour.is_none()
                    && matches!(p.mesh.alpha_mode, crate::mesh::AlphaMode::Mask(_))
                    && bake::masks::furry_indices(&p.mesh.indices, Some(m)).is_empty()
            });
            if cut_out {
                let w = format!(
                    "{}: its material's alpha is under the MASK cutoff everywhere: it grows no fur",
                    s.label
                );
                progress.warning(&w);
                warnings.push(w);
                continue;
            }
            let length = self.length / s.scale();
            let asset = bake::bake_prepared(p, m.clone(), length, shells, &self.texture, &local)?;
            total_bytes += asset.layout.total as u64;
            furs.push(SurfaceFur {
                mesh: s.mesh_index,
                skin_primitive: s.primitive_index,
                material: s.material,
                label: s.label.clone(),
                asset,
            });
        }
        if furs.is_empty() {
            return Err(crate::error::Error::Param(
                "every surface's material alpha is under its MASK cutoff: there is no fur to bake"
                    .into(),
            ));
        }
        Ok(furs)
    }

    /// The mesh-level `extras.furbake` of the bake at `shells` (each fur primitive's record is
    /// its own; the writer lists them).
    fn scene_extras(&self, furs: &[SurfaceFur], shells: u32) -> FurExtras {
        let (params, length) = (&self.params, self.length);
        FurExtras {
            format_version: FORMAT_VERSION,
            primitives: Primitives::default(),
            length,
            shell_spacing: length / shells as f32,
            shader_defaults: bake::shader_defaults(length, params),
            base_vertex_count: furs
                .iter()
                .map(|f| f.asset.layout.base_vertices as u32)
                .sum(),
            vertex_count: furs
                .iter()
                .map(|f| f.asset.layout.vertex_count as u32)
                .sum(),
            fins: None,
            lods: Vec::new(),
            fur_base_triangles: None,
            strand_width: params
                .strand_width
                .map(|w| w.resolve(self.diagonal))
                .filter(|_| !self.spreads.is_empty()),
            ..furs[0].asset.extras.clone()
        }
    }

    /// `--max-output`, on the whole scene as it would be written.
    fn refuse_oversized(&self, scene: &BakedScene) -> Result<()> {
        let (estimate, limit) = (scene.estimated_output_bytes(), self.params.max_output_bytes);
        if estimate <= limit {
            return Ok(());
        }
        Err(crate::error::Error::Refused {
            path: self.params.output.clone().unwrap_or_else(|| "output".into()),
            message: format!(
                "baking {}: the output would be about {} MiB ({estimate} bytes), over the limit of {} MiB (--max-output)",
                self.named,
                estimate >> 20,
                limit >> 20
            ),
        })
    }
}

/// [`Stage::Quantize`]: every fur primitive quantized; the note says the bytes per vertex.
fn quantize(furs: &mut [SurfaceFur], float_bytes_per_vertex: usize) -> String {
    for f in furs.iter_mut() {
        f.asset = bake::quantize::quantize(&f.asset);
    }
    format!(
        "quantized: {} bytes per fur vertex (float: {float_bytes_per_vertex})",
        bake::quantize::bytes_per_vertex(&furs[0].asset.layout)
    )
}

/// [`Stage::Compress`]: every fur primitive meshopt-encoded; the note says by how much.
fn compress(furs: &mut [SurfaceFur]) -> Result<String> {
    let (mut raw, mut packed) = (0usize, 0usize);
    for f in furs.iter_mut() {
        f.asset = bake::compress::compress(&f.asset).map_err(crate::error::Error::Param)?;
        raw += f.asset.layout.total;
        packed += f.asset.compressed_len();
    }
    Ok(format!(
        "compressed: the fur's {} MiB to {:.2} MiB (EXT_meshopt_compression)",
        raw >> 20,
        packed as f64 / (1 << 20) as f64
    ))
}

/// A mesh in memory, loaded: no document, no warnings.
/// The noise texture and its PNG, made on a thread of their own. Joined on every way out of
/// [`run`], an error's too: a bake leaves no work running behind it (a detached thread outliving
/// its caller is work for nothing, and a process that exits under it can crash).
struct NoiseJob(Option<std::thread::JoinHandle<Result<(noise::NoiseTexture, Vec<u8>)>>>);

impl NoiseJob {
    fn start(params: &BakeParams) -> NoiseJob {
        let (kind, size, frequency, seed, clump) = (
            params.noise_kind,
            params.noise_size(),
            params.noise_frequency,
            params.seed,
            params.clump,
        );
        NoiseJob(Some(std::thread::spawn(move || {
            noise::generate(kind, size, frequency, seed, clump).map(|t| {
                let png = t.to_png();
                (t, png)
            })
        })))
    }

    fn wait(mut self) -> Result<(noise::NoiseTexture, Vec<u8>)> {
        match self.0.take().expect("waited for once").join() {
            Ok(made) => made,
            Err(panic) => std::panic::resume_unwind(panic),
        }
    }
}

impl Drop for NoiseJob {
    fn drop(&mut self) {
        if let Some(job) = self.0.take() {
            let _ = job.join();
        }
    }
}

fn in_memory(mesh: Mesh) -> load::Loaded {
    load::Loaded {
        mesh,
        carried: None,
        surfaces: Vec::new(),
        warnings: Vec::new(),
        external_files: Vec::new(),
    }
}

/// The bounding-box diagonal of every surface where the scene puts it.
fn scene_diagonal(surfaces: &[Surface]) -> f32 {
    let mut lo = glam::Vec3::splat(f32::INFINITY);
    let mut hi = glam::Vec3::splat(f32::NEG_INFINITY);
    for s in surfaces {
        for &p in &s.mesh.positions {
            let q = s.transform.transform_point3(p);
            lo = lo.min(q);
            hi = hi.max(q);
        }
    }
    if lo.x > hi.x {
        return 0.0;
    }
    (hi - lo).length()
}

/// Bake a mesh in memory, quietly: [`run`] on [`Input::Mesh`], the scene only.
pub fn bake(mesh: &Mesh, params: &BakeParams) -> Result<BakedScene> {
    run(Input::Mesh(mesh.clone()), params, &mut Silent).map(|b| b.scene)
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
            noise_size: Some(64),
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
        assert_eq!(baked.scene.extras.source, demo::DEMO_SOURCE);
        assert!(baked.scene.furs[0].asset.quantization.is_some());
        assert_eq!(log.1, baked.notes);
        assert!(
            baked.float_bytes_per_vertex
                > crate::bake::quantize::bytes_per_vertex(&baked.scene.furs[0].asset.layout)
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
        assert_eq!(baked.scene.extras.shells, 40);
        assert!(baked.shells_auto.unwrap().contains("chose 40"));
    }
}
