//! The shell stage: lay out and fill the merged shell buffer of a prepared mesh (FORMAT.md).
//! Entry point: [`bake_prepared`]; `crate::pipeline::run` runs it after the load, the
//! preparation and the noise.

pub mod auto;
pub(crate) mod colour;
pub(crate) mod comb;
pub mod compress;
pub(crate) mod concave;
pub mod curvature;
pub(crate) mod fins;
pub mod flip_chart;
pub(crate) mod layout;
pub(crate) mod lod;
pub(crate) mod masks;
pub mod quantize;
pub mod scene;
mod shells;

use std::sync::{Arc, OnceLock};

use glam::Vec3;

use crate::{
    error::{Error, Result},
    format::{FinInfo, FurExtras, LodLevel, NoiseKind, Primitives, FIN_INDICES, FORMAT_VERSION},
    mesh::Mesh,
    noise::NoiseTexture,
    params::{check_shells, BakeParams, Length},
    prepare::PreparedMesh,
    technique,
};
use layout::{Attribute, Layout};
use shells::ShellConstants;

pub use crate::format::{ALPHA_CUTOFF, STOCK_ALPHA_THRESHOLD};
pub use concave::MAX_INVERTED_AREA;

/// One baked fur primitive: its data's layout and everything the writer needs to describe it.
///
/// The data is filled once, where it lives: the writer fills it piece by piece into the output
/// file ([`BakedAsset::segments`]); [`BakedAsset::bin`] fills it in memory on first use, for
/// callers that want the bytes themselves.
#[derive(Debug, Clone)]
pub struct BakedAsset {
    pub name: String,
    pub layout: Layout,
    /// How to fill the data (`None` when it was built filled, e.g. by `--quantize`).
    plan: Option<Arc<shells::Fill>>,
    /// The data in memory once filled, as `u32` so every 4-aligned range can be viewed as any
    /// 4-byte type.
    words: OnceLock<Vec<u32>>,
    pub position_bounds: (Vec3, Vec3),
    /// The file's record with this primitive's counts, fins, LODs and length (mesh units).
    pub extras: FurExtras,
    /// Set by `--quantize` (bake/quantize.rs).
    pub quantization: Option<crate::format::Quantization>,
    /// Set by `--compress` (bake/compress.rs): the data is then numbered base vertex by base
    /// vertex, and these are its encoded streams.
    pub compression: Option<Arc<layout::Compression>>,
    /// One per morph target of the skin: the displacement of every fur vertex (its base
    /// vertex's, on every shell and fin), so the fur follows the blend shapes.
    pub morph_targets: Vec<FurMorphTarget>,
}

/// A morph target of a fur primitive.
#[derive(Debug, Clone, PartialEq)]
pub struct FurMorphTarget {
    pub positions: Vec<[f32; 3]>,
    pub normals: Option<Vec<[f32; 3]>>,
}

/// Every fur vertex's displacement in each of the base mesh's morph targets: shell after
/// shell, then the fins' corners (root a, root b, tip b, tip a).
fn fur_morph_targets(base: &Mesh, shells: usize, fins: &[fins::FinEdge]) -> Vec<FurMorphTarget> {
    fn spread(values: &[Vec3], shells: usize, fins: &[fins::FinEdge]) -> Vec<[f32; 3]> {
        let mut out = Vec::with_capacity(values.len() * shells + fins.len() * 4);
        for _ in 0..shells {
            out.extend(values.iter().map(|v| v.to_array()));
        }
        for f in fins {
            let (a, b) = (
                values[f.a as usize].to_array(),
                values[f.b as usize].to_array(),
            );
            out.extend([a, b, b, a]);
        }
        out
    }
    base.morph_targets
        .iter()
        .map(|t| FurMorphTarget {
            positions: spread(&t.positions, shells, fins),
            normals: t.normals.as_deref().map(|n| spread(n, shells, fins)),
        })
        .collect()
}

impl BakedAsset {
    pub fn from_parts(
        template: &BakedAsset,
        layout: Layout,
        words: Vec<u32>,
        quantization: crate::format::Quantization,
    ) -> BakedAsset {
        BakedAsset {
            name: template.name.clone(),
            layout,
            plan: None,
            words: OnceLock::from(words),
            position_bounds: template.position_bounds,
            extras: template.extras.clone(),
            quantization: Some(quantization),
            compression: None,
            morph_targets: template.morph_targets.clone(),
        }
    }
    /// How the data numbers its shell vertices.
    pub fn vertex_order(&self) -> crate::format::VertexOrder {
        match self.compression {
            Some(_) => crate::format::VertexOrder::ByVertex,
            None => crate::format::VertexOrder::ByShell,
        }
    }
    /// The bytes the data takes in the file: compressed, or `layout.total`.
    pub fn compressed_len(&self) -> usize {
        self.compression
            .as_ref()
            .map_or(self.layout.total, |c| c.bytes.len())
    }
    /// The fur primitive's data, `layout.total` bytes (filled in memory on the first call).
    pub fn bin(&self) -> &[u8] {
        let words = self.words.get_or_init(|| {
            let mut words = vec![0u32; self.layout.total.div_ceil(4)];
            let bytes = &mut bytemuck::cast_slice_mut(&mut words)[..self.layout.total];
            let segments = shells::segments(&self.layout, self.fill_plan(), 0);
            crate::segments::fill_all(&segments, bytes);
            words
        });
        &bytemuck::cast_slice(words)[..self.layout.total]
    }

    /// Write the data into `out` (`layout.total` bytes). `out` must be 4-aligned and zero (a
    /// fresh file or allocation): the padding between ranges is not written.
    pub fn write_bin(&self, out: &mut [u8]) {
        assert_eq!(out.len(), self.layout.total, "write_bin: wrong length");
        crate::segments::fill_all(&self.segments(0), out);
    }

    /// The data as segments at `at` (its offset in the file), for the writer to fill where it
    /// lives (segments.rs).
    pub fn segments(&self, at: usize) -> Vec<crate::segments::Segment<'_>> {
        match self.words.get() {
            Some(_) => vec![crate::segments::Segment::bytes(at, self.bin())],
            None => shells::segments(&self.layout, self.fill_plan(), at),
        }
    }

    fn fill_plan(&self) -> &shells::Fill {
        self.plan
            .as_ref()
            .expect("an asset without a fill plan is built filled")
    }
    pub fn triangle_count(&self) -> usize {
        self.layout.fur_index_count / 3
    }
}

/// The per-vertex masks the bake applies: the user's length and density masks, the surface's
/// alpha (MASK: length, BLEND: density; not with `--fur-colour`), then the concave shortening (through the length factor) when it is on. The pipeline computes them
/// once per surface and hands them to [`fold_stats`], [`fold_warning`] and
/// [`bake_prepared`].
pub fn baked_masks(
    prepared: &PreparedMesh,
    length: f32,
    params: &BakeParams,
) -> Result<Option<masks::Masks>> {
    Ok(baked_masks_measured(prepared, length, params)?.0)
}

/// [`baked_masks`], and the inverted fraction of the fur they bake when the concave shortening
/// measured it (its last measure is of these factors): [`fold_stats_measured`] takes it
/// instead of a pass over the triangles of its own.
pub fn baked_masks_measured(
    prepared: &PreparedMesh,
    length: f32,
    params: &BakeParams,
) -> Result<(Option<masks::Masks>, Option<f32>)> {
    let source = if params.source.is_empty() {
        "input"
    } else {
        params.source.as_str()
    };
    let mut masks = masks::vertex_masks(
        prepared,
        params.length_mask.as_ref(),
        params.density_mask.as_ref(),
        source,
    )?;
    // The surface's alpha (FORMAT.md "Colour"): MASK cuts the length, BLEND the density.
    if params.fur_colour.is_none() {
        if let Some(alpha) = colour::surface_alpha(&prepared.mesh) {
            masks = Some(masks::with_alpha(
                prepared,
                masks,
                &alpha,
                prepared.mesh.alpha_mode,
            ));
        }
    }
    Ok(if params.concave_shortening {
        let (masks, s) = concave::apply(prepared, length, masks);
        (masks, Some(s.inverted_after))
    } else {
        (masks, None)
    })
}

/// The fold warning for the fur as [`bake_prepared`] bakes it, given the surface's masks
/// ([`baked_masks`]) and its [`fold_stats`], or `None` when nothing folds (or, with the concave
/// shortening, only a trace does).
pub fn fold_warning(
    prepared: &PreparedMesh,
    masks: Option<&masks::Masks>,
    stats: &FoldStats,
    length: f32,
    shells: u32,
    params: &BakeParams,
) -> Option<String> {
    let factors = masks.map(|m| m.length.as_slice());
    let report = concave::fold_report_of_baked(prepared, factors, length, shells);
    // Concave shortening leaves at most a trace of folds: only more is worth a warning.
    let area = stats.inverted_fraction;
    if params.concave_shortening
        && area < concave::MAX_INVERTED_AREA
        && report.tip_fraction() < concave::MAX_INVERTED_AREA
    {
        return None;
    }
    report.warning()
}

/// How the fur as baked folds and how long it stays: the fraction of the outermost shell's
/// area that is inverted, the area-weighted mean length factor (1 = the requested length
/// everywhere), and the base surface's area (in mesh units, to pool surfaces by).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FoldStats {
    pub inverted_fraction: f32,
    pub mean_length_factor: f32,
    pub area: f32,
}

/// How the fur folds and how long it stays, with the surface's masks ([`baked_masks`]).
pub fn fold_stats(prepared: &PreparedMesh, masks: Option<&masks::Masks>, length: f32) -> FoldStats {
    fold_stats_measured(prepared, masks, length, None)
}

/// [`fold_stats`], with the inverted fraction [`baked_masks_measured`] gave with the
/// masks, when it gave one (`None`: measured here).
pub fn fold_stats_measured(
    prepared: &PreparedMesh,
    masks: Option<&masks::Masks>,
    length: f32,
    inverted: Option<f32>,
) -> FoldStats {
    let factors = masks.map(|m| m.length.as_slice());
    let m = &prepared.mesh;
    let inverted_fraction = inverted.unwrap_or_else(|| {
        concave::inverted_area(
            &m.positions,
            &prepared.directions,
            &m.indices,
            factors,
            length,
        )
    });
    // Each triangle's (area, mean factor) in parallel, summed in triangle order.
    let (mut area, mut weighted) = (0.0f64, 0.0f64);
    crate::prepare::in_order::for_each(
        &m.indices,
        3,
        |t| {
            let p = [0, 1, 2].map(|k| m.positions[t[k] as usize]);
            let a = 0.5 * (p[1] - p[0]).cross(p[2] - p[0]).length() as f64;
            let f = factors.map_or(1.0, |f| {
                (f[t[0] as usize] + f[t[1] as usize] + f[t[2] as usize]) as f64 / 3.0
            });
            (a, f)
        },
        |(a, f)| {
            area += a;
            weighted += a * f;
        },
    );
    FoldStats {
        inverted_fraction,
        mean_length_factor: if area > 0.0 {
            (weighted / area) as f32
        } else {
            1.0
        },
        area: area as f32,
    }
}

/// Resolve the fur length in mesh units.
pub fn resolve_length(length: Length, mesh: &Mesh) -> Result<f32> {
    resolve_length_in(length, mesh.diagonal())
}

/// Resolve the fur length for a scene whose bounding box has this diagonal.
pub fn resolve_length_in(length: Length, diagonal: f32) -> Result<f32> {
    let value = match length {
        Length::Absolute(l) => l,
        Length::Relative(r) => r * diagonal,
    };
    if !(value.is_finite() && value > 0.0) {
        return Err(Error::Param(format!(
            "fur length must be positive and finite, got {value} ({length:?})"
        )));
    }
    Ok(value)
}

/// The attributes a prepared mesh gets, in buffer order.
pub fn attributes_for(mesh: &Mesh) -> Vec<Attribute> {
    let mut a = Attribute::REQUIRED.to_vec();
    // The loader keeps JOINTS_0/WEIGHTS_0 only on a primitive its node skins.
    if mesh.joints.is_some() && mesh.weights.is_some() {
        a.extend([Attribute::Joints0, Attribute::Weights0]);
    }
    // The skin's base colour texture is sampled at the skin's own UVs.
    if mesh.colour_uvs().is_some() && mesh.base_colour_texture.is_some() {
        a.push(Attribute::ColourUv);
    }
    // The skin's vertex colour, which a renderer multiplies into what it samples per pixel.
    if mesh.colors.is_some() {
        a.push(Attribute::SkinColour);
    }
    a
}

/// The bake once the base mesh is prepared, its masks computed ([`baked_masks`]), the fur
/// `length` and the number of `shells` resolved and the noise generated (the pipeline's shell
/// stage, `crate::pipeline::run`).
pub fn bake_prepared(
    prepared: &PreparedMesh,
    masks: Option<masks::Masks>,
    length: f32,
    shells: u32,
    noise: &NoiseTexture,
    params: &BakeParams,
) -> Result<BakedAsset> {
    params.check()?;
    check_shells(shells)?;
    let shell_count = shells;
    let base = &prepared.mesh;
    let shells = shells as usize;
    // The refusal names the file that would have been written, and the input.
    let refuse = |message: String| Error::Refused {
        path: params.output.clone().unwrap_or_else(|| "output".into()),
        message: if params.source.is_empty() {
            message
        } else {
            format!("baking {}: {message}", params.source)
        },
    };
    let fur_base = masks::furry_indices(&base.indices, masks.as_ref());
    if fur_base.is_empty() {
        return Err(Error::Param(
            "the length mask is zero on every triangle: there is no fur to bake".into(),
        ));
    }
    let fins = if params.fins {
        // Fins only along edges of triangles that grow fur.
        let mut edges = fins::fin_edges(prepared, &fur_base);
        // A fin between two bald corners would have no height.
        if let Some(m) = &masks {
            edges.retain(|e| m.length[e.a as usize] > 0.0 || m.length[e.b as usize] > 0.0);
        }
        edges
    } else {
        Vec::new()
    };
    let attributes = attributes_for(base);
    let lod_levels: Vec<Vec<usize>> = if params.lods {
        (1..crate::format::lod_level_count(shells))
            .map(|k| crate::format::lod_level_shells(shells, k))
            .collect()
    } else {
        Vec::new()
    };
    let counts = layout::Counts {
        base_vertices: base.vertex_count(),
        fur_base_indices: fur_base.len(),
        shells,
        fins: fins.len(),
        lod_shells: lod_levels.iter().map(Vec::len).collect(),
    };
    let layout = Layout::new(&attributes, &counts).ok_or_else(|| {
        refuse(format!(
            "{} shells of {} vertices need {} vertices, more than 32-bit indices address",
            shells,
            base.vertex_count(),
            shells as u64 * base.vertex_count() as u64
        ))
    })?;
    let estimate = layout.total as u64 + 4096;
    if estimate > params.max_output_bytes {
        // Peak memory: the output's pages while they are filled, plus the base mesh.
        let peak = layout.total as u64 + (base.vertex_count() as u64) * 64;
        return Err(refuse(format!(
            "the output would be about {} MiB ({} bytes; the bake would peak at about {} MiB of memory), over the limit of {} MiB (--max-output)",
            estimate >> 20,
            estimate,
            peak >> 20,
            params.max_output_bytes >> 20
        )));
    }

    let fur_base_triangles = masks.as_ref().map(|_| (fur_base.len() / 3) as u32);
    let constants: Vec<ShellConstants> = (1..=shells)
        .map(|k| shell_constants(k, shells, params))
        .collect();
    // Nothing is filled here: the writer fills the data where it will live (BakedAsset).
    let plan = shells::Fill {
        base: prepared.clone(),
        length,
        shells: constants,
        fins: fins.clone(),
        fur_base,
        masks,
        fin_shades: [fur_shade(0.0, None, params), fur_shade(1.0, None, params)],
        colours: colour::fur_colours(base, params.fur_colour, params.shader.base_colour),
        fades: params
            .fur_colour
            .is_none()
            .then(|| colour::surface_alpha(base))
            .flatten(),
        index_lists: std::iter::once((1..=shells).collect())
            .chain(lod_levels.iter().cloned())
            .collect(),
    };
    let position_bounds = shells::position_bounds(&plan);
    let lods = std::iter::once((0, shells, params.density))
        .chain(lod_levels.iter().enumerate().map(|(i, l)| {
            (
                i as u32 + 1,
                l.len(),
                lod::matched_density(
                    params.noise_kind,
                    noise,
                    shells,
                    l,
                    params.density,
                    params.reference_shells,
                ),
            )
        }))
        .filter(|_| params.lods)
        // Accessor indices are the writer's to assign (write/document.rs fills them in).
        .map(|(level, shells, density)| LodLevel {
            level,
            shells: shells as u32,
            accessor: 0,
            density,
        })
        .collect();

    let extras = FurExtras {
        format_version: FORMAT_VERSION,
        primitives: Primitives::default(),
        shells: shell_count,
        reference_shells: params.reference_shells,
        length,
        shell_spacing: length / shell_count as f32,
        noise_kind: params.noise_kind.name().to_string(),
        // The texture the file carries (the default size resolved).
        noise_size: noise.size,
        noise_frequency: params.noise_frequency,
        noise_density: params.density,
        seed: params.seed,
        base_vertex_count: layout.base_vertices as u32,
        vertex_count: layout.vertex_count as u32,
        source: params.source.clone(),
        shader_defaults: shader_defaults(length, params),
        fins: params.fins.then(|| FinInfo {
            edges: fins.len() as u32,
            first_vertex: layout.first_fin_vertex() as u32,
            first_index: (layout.fur_index_count - fins.len() * FIN_INDICES) as u32,
        }),
        lods,
        fur_base_triangles,
        strand_width: None,
        fur_colour_override: params.fur_colour.is_some(),
        comb: params.comb.as_ref().map(|c| crate::format::CombRecord {
            source: c.label.clone(),
            strength: c.strength,
        }),
        clump: params.clump,
    };
    Ok(BakedAsset {
        name: if base.name.is_empty() {
            "fur".into()
        } else {
            base.name.clone()
        },
        layout,
        plan: Some(Arc::new(plan)),
        words: OnceLock::new(),
        position_bounds,
        extras,
        quantization: None,
        compression: None,
        morph_targets: fur_morph_targets(base, shells, &fins),
    })
}

/// The runtime parameters a file records for fur of `length` (scene units).
pub fn shader_defaults(length: f32, params: &BakeParams) -> crate::format::ShaderDefaults {
    let mut shader = params.shader;
    shader.density = params.density;
    use furbake_technique::params::{GRAVITY_PER_LENGTH, MOVEMENT_PER_LENGTH};
    shader.gravity_force = params.gravity_force.unwrap_or(GRAVITY_PER_LENGTH * length);
    shader.movement_scale = params
        .movement_scale
        .unwrap_or(MOVEMENT_PER_LENGTH * length);
    if let Some(c) = params.fur_colour {
        shader.base_colour = c;
    }
    shader
}

/// Layer and stock-viewer shade of shell `k` of `n` (FORMAT.md).
fn shell_constants(k: usize, n: usize, params: &BakeParams) -> ShellConstants {
    let layer = k as f32 / n as f32;
    ShellConstants {
        layer,
        shade: fur_shade(layer, Some(n), params),
    }
}

/// Stock-viewer shade of fur at `layer`: the root shadow's tint in RGB (it multiplies the fur
/// colour), the fade in alpha. `shells`: the shell count of a shell's stack (its threshold is
/// its slab's, so a stock viewer's coverage holds as the count changes); `None` for a fin.
fn fur_shade(layer: f32, shells: Option<usize>, params: &BakeParams) -> [f32; 4] {
    let s = &params.shader;
    let t = (layer * s.shadow_range).clamp(0.0, 1.0);
    let rgb = s.shadow_colour.map(|c| c + (1.0 - c) * t);
    let reference = params.reference_shells as f32;
    let count = shells.map_or(reference, |n| n as f32);
    // The texel value a stock viewer must reach at this layer; alpha = cutoff / threshold.
    let threshold = match params.noise_kind {
        NoiseKind::Classic => technique::min_visible_noise(
            layer,
            params.density,
            technique::stock_threshold(STOCK_ALPHA_THRESHOLD, reference, count),
        ),
        // Strands are tested at the slab's floor, as the viewer does.
        NoiseKind::Strands => Some(match shells {
            Some(_) => technique::slab_floor(layer, count),
            None => layer,
        }),
    };
    let alpha = threshold.map_or(0.0, |t| (ALPHA_CUTOFF / t.max(ALPHA_CUTOFF)).min(1.0));
    [rgb[0], rgb[1], rgb[2], alpha]
}

/// A small demo sphere baked with LODs (64 px noise): the unit tests' asset for the passes
/// over a bake (`quantize.rs`, `compress.rs`).
#[cfg(test)]
pub(crate) fn small_sphere_asset(shells: u32) -> BakedAsset {
    let params = crate::params::BakeParams {
        shells: crate::params::Shells::Fixed(shells),
        noise_size: Some(64),
        noise_frequency: 16.0,
        lods: true,
        ..Default::default()
    };
    let mesh = crate::demo::sphere(1.0, 16, 8);
    let prepared = crate::prepare::prepare(mesh, Default::default(), Some(&|_| 1.0), "t").unwrap();
    let noise = crate::noise::generate(params.noise_kind, 64, 16.0, 1, 0.0).unwrap();
    bake_with_masks(&prepared, 0.1, shells, &noise, &params).unwrap()
}

/// [`bake_prepared`] with the masks the parameters give (the tests' one call).
#[cfg(test)]
pub(crate) fn bake_with_masks(
    prepared: &PreparedMesh,
    length: f32,
    shells: u32,
    noise: &NoiseTexture,
    params: &BakeParams,
) -> Result<BakedAsset> {
    let masks = baked_masks(prepared, length, params)?;
    bake_prepared(prepared, masks, length, shells, noise, params)
}

/// [`fold_warning`] with the masks and stats the parameters give (the tests' one call).
#[cfg(test)]
pub(crate) fn fold_warning_with_masks(
    prepared: &PreparedMesh,
    length: f32,
    shells: u32,
    params: &BakeParams,
) -> Result<Option<String>> {
    let masks = baked_masks(prepared, length, params)?;
    let stats = fold_stats(prepared, masks.as_ref(), length);
    Ok(fold_warning(
        prepared,
        masks.as_ref(),
        &stats,
        length,
        shells,
        params,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{demo, params::Shells, pipeline::bake, write};

    /// The exact bounds of the POSITION values in the filled data.
    fn filled_bounds(asset: &BakedAsset) -> (Vec3, Vec3) {
        let r = asset.layout.range(Attribute::Position).unwrap();
        let p: &[[f32; 3]] = bytemuck::cast_slice(&asset.bin()[r.offset..r.offset + r.len]);
        p.iter().fold(
            (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
            |(lo, hi), &q| (lo.min(q.into()), hi.max(q.into())),
        )
    }

    fn cases() -> Vec<(&'static str, Mesh, BakeParams)> {
        let masked = BakeParams {
            shells: Shells::Fixed(7),
            fins: true,
            length_mask: Some(masks::MaskSource::Texture {
                width: 3,
                height: 2,
                values: vec![0.0, 0.3, 1.0, 0.77, 0.5, 0.1],
            }),
            ..BakeParams::default()
        };
        vec![
            ("sphere", demo::sphere(1.3, 24, 12), BakeParams::default()),
            (
                "cube with fins",
                demo::cube(0.7),
                BakeParams {
                    shells: Shells::Fixed(13),
                    fins: true,
                    ..BakeParams::default()
                },
            ),
            ("masked torus", demo::torus(1.0, 0.3, 20, 9), masked),
        ]
    }

    #[test]
    fn bounds_computed_before_the_fill_are_the_filled_bounds() {
        for (label, mesh, params) in cases() {
            let scene = bake(&mesh, &params).unwrap();
            let asset = &scene.furs[0].asset;
            assert_eq!(asset.position_bounds, filled_bounds(asset), "{label}");
        }
    }

    #[test]
    fn the_file_filled_in_place_is_the_in_memory_glb() {
        let dir = tempfile::tempdir().unwrap();
        for (label, mesh, params) in cases() {
            let path = dir.path().join("a.glb");
            // Filled straight into the file, before any in-memory fill.
            let scene = bake(&mesh, &params).unwrap();
            write::write_glb(&scene, &path).unwrap();
            let in_place = std::fs::read(&path).unwrap();
            // The in-memory buffer, then the file again from it.
            assert!(in_place == write::glb_bytes(&scene), "{label}");
            write::write_glb(&scene, &path).unwrap();
            assert!(in_place == std::fs::read(&path).unwrap(), "{label}");
        }
    }

    #[test]
    fn the_shortening_measures_the_inverted_fraction_the_fold_stats_would() {
        // Convex (nothing shortened), concave (the torus's hole shortened), and masked.
        let long = BakeParams {
            length: crate::params::Length::Absolute(0.9),
            ..BakeParams::default()
        };
        let mut with_cases = cases();
        with_cases.push(("long torus", demo::torus(1.0, 0.3, 24, 12), long));
        for (label, mesh, params) in with_cases {
            let p = crate::prepare::prepare(mesh, params.uv, None, label).unwrap();
            let length = resolve_length(params.length, &p.mesh).unwrap();
            let (masks, inverted) = baked_masks_measured(&p, length, &params).unwrap();
            assert!(inverted.is_some(), "{label}");
            assert_eq!(
                fold_stats_measured(&p, masks.as_ref(), length, inverted),
                fold_stats(&p, masks.as_ref(), length),
                "{label}"
            );
        }
    }

    #[test]
    fn morph_targets_are_repeated_on_every_shell_and_fin() {
        let mut mesh = demo::cube(1.0);
        let up = vec![glam::Vec3::Y; mesh.vertex_count()];
        mesh.morph_targets = vec![crate::mesh::MorphTarget {
            positions: up,
            normals: None,
        }];
        let params = BakeParams {
            shells: Shells::Fixed(3),
            fins: true,
            ..BakeParams::default()
        };
        let scene = bake(&mesh, &params).unwrap();
        let asset = &scene.furs[0].asset;
        assert_eq!(asset.morph_targets.len(), 1);
        let t = &asset.morph_targets[0];
        assert_eq!(t.positions.len(), asset.layout.vertex_count);
        assert!(t.positions.iter().all(|p| *p == [0.0, 1.0, 0.0]));
    }
}
