//! Checking a baked file against FORMAT.md: one function per rule, each returning the breaches
//! it finds ([`RULES`]); [`check`] reads a file and runs them all into a [`Report`].

use std::path::Path;

use glam::Vec3;
use serde::Serialize;

use super::read::{BakedFile, FurView};
use super::version::read_baked;
use crate::error::Result;
use crate::format::{lod_level_shells, Attribute, FIN_INDICES, FIN_VERTICES};

/// What `furbake inspect` prints.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    pub file: String,
    /// The input the file records (`extras.furbake.source`).
    pub source: String,
    pub format_version: u32,
    pub shells: u32,
    pub base_vertices: usize,
    pub vertices: usize,
    pub triangles: usize,
    /// Vertices and triangles of the fur primitives alone.
    pub fur_vertices: usize,
    pub fur_triangles: usize,
    pub bytes: u64,
    pub layer_min: f32,
    pub layer_max: f32,
    pub length: f32,
    pub noise_kind: String,
    pub noise_size: u32,
    /// `extras.furbake.clump`: how far the strands were drawn into clumps (0: none).
    #[serde(default, skip_serializing_if = "crate::format::is_zero")]
    pub clump: f32,
    pub attributes: Vec<String>,
    /// Bytes per attribute and index list, and bytes per vertex over all attributes.
    pub size_budget: Vec<(String, u64)>,
    pub bytes_per_vertex: f64,
    pub quantized: bool,
    /// The comb the file was baked with (`extras.furbake.comb`).
    pub comb: Option<crate::format::CombRecord>,
    /// The mean angle between `_FUR` and `NORMAL` over the fur vertices, in degrees: how far
    /// the fur leans from upright (combed, or at creases the weld averages).
    pub mean_lean_deg: f32,
    /// Breaches of the format contract; empty for a good file.
    pub problems: Vec<String>,
}

/// The vertex numbering FORMAT.md defines for one fur primitive, from its record: `V` base
/// vertices per shell, shells `1..=N` from `base` in the merged view, then 4 vertices per fin.
pub struct Shape<'a> {
    view: &'a FurView,
    n: usize,
    v: usize,
    /// First vertex of the fur primitive in the merged view.
    base: usize,
    /// Its vertices, as its record counts them.
    count: usize,
    fins: usize,
    /// Vertices of its shells (`N × V`).
    shell_vertices: usize,
    /// Fin indices at the end of its index list (and of each LOD's).
    fin_indices: usize,
}

impl<'a> Shape<'a> {
    fn of(f: &BakedFile, view: &'a FurView) -> Shape<'a> {
        let r = &view.record;
        let (n, v) = (f.extras.shells as usize, r.base_vertex_count as usize);
        let fins = r.fins.as_ref().map_or(0, |fi| fi.edges as usize);
        Shape {
            view,
            n,
            v,
            base: view.first_vertex,
            count: r.vertex_count as usize,
            fins,
            shell_vertices: v * n,
            fin_indices: fins * FIN_INDICES,
        }
    }
    /// Whether the record's counts follow the numbering and the merged view holds them all
    /// (the per-vertex rules below assume it).
    fn numbered(&self, f: &BakedFile) -> bool {
        self.v > 0
            && self.count == self.shell_vertices + FIN_VERTICES * self.fins
            && self.base + self.count <= f.positions.len()
    }
    /// The fur primitive's own vertex number of merged vertex `i`.
    fn local(&self, i: u32) -> usize {
        (i as usize).wrapping_sub(self.base)
    }
    /// The shell (1-based) of merged vertex `i`.
    fn shell_of(&self, i: u32) -> usize {
        self.local(i) / self.v + 1
    }
    /// The merged vertices of shells 1..=N.
    fn shell_range(&self) -> std::ops::Range<usize> {
        self.base..self.base + self.shell_vertices
    }
    /// Its index list, split into its shell part and its fin part.
    fn split<'f>(&self, f: &'f BakedFile) -> (&'f [u32], &'f [u32]) {
        let list = f
            .fur_indices
            .get(self.view.indices.clone())
            .unwrap_or_default();
        list.split_at(list.len().saturating_sub(self.fin_indices))
    }
    /// Indices of one shell: the base triangles that grow fur.
    fn per_shell(&self, f: &BakedFile) -> usize {
        let (shells, _) = self.split(f);
        self.view
            .record
            .fur_base_triangles
            .map_or(shells.len() / self.n.max(1), |t| 3 * t as usize)
    }
}

type Rule = fn(&BakedFile, &Shape) -> Vec<String>;
type FileRule = fn(&BakedFile) -> Vec<String>;

/// Every rule about one fur primitive, in the order FORMAT.md states them.
const RULES: [Rule; 12] = [
    vertex_count,
    fin_vertices,
    shell_layers,
    extrusion_line,
    fur_directions,
    fur_indices_in_their_shells,
    shell_index_count,
    no_bald_fur_triangles,
    lod_levels,
    draw_order,
    position_bounds,
    colour,
];

/// Every rule about the whole file.
const FILE_RULES: [FileRule; 4] = [
    required_attributes,
    one_custom_attribute,
    skin_indices_outside_the_fur,
    images_decode,
];

/// "Images are carried byte for byte": every image's header reads as a PNG or JPEG.
fn images_decode(f: &BakedFile) -> Vec<String> {
    f.images
        .iter()
        .filter_map(|(label, header)| {
            header
                .as_ref()
                .err()
                .map(|e| format!("{label} does not decode: {e}"))
        })
        .collect()
}

/// "The fur primitive's vertex buffer holds N copies of its base surface", plus 4 per fin.
fn vertex_count(f: &BakedFile, s: &Shape) -> Vec<String> {
    if s.numbered(f) {
        return Vec::new();
    }
    vec![format!(
        "{} vertices, expected shells × base + 4 × fins = {} × {} + 4 × {}",
        s.count, s.n, s.v, s.fins
    )]
}

/// "Fur vertex attributes": every attribute but the optional ones is present (version 1:
/// its own list).
fn required_attributes(f: &BakedFile) -> Vec<String> {
    let v1 = [
        Attribute::Position.name(),
        Attribute::Normal.name(),
        Attribute::Texcoord0.name(),
        Attribute::Texcoord1.name(),
        crate::format::v1::LAYER,
        crate::format::v1::FUR_DIRECTION,
        Attribute::Color0.name(),
    ];
    let required: Vec<&str> = if f.extras.format_version == 1 {
        v1.to_vec()
    } else {
        Attribute::REQUIRED.iter().map(|a| a.name()).collect()
    };
    required
        .into_iter()
        .filter(|name| !f.attribute_names.iter().any(|a| a == name))
        .map(|name| format!("attribute {name} missing"))
        .collect()
}

/// "A version-2 or -3 file has exactly one attribute whose name starts with `_`" (Blender).
fn one_custom_attribute(f: &BakedFile) -> Vec<String> {
    if f.extras.format_version == 1 {
        return Vec::new();
    }
    let custom: Vec<&String> = f
        .attribute_names
        .iter()
        .filter(|a| a.starts_with('_'))
        .collect();
    if custom.len() == 1 && custom[0] == Attribute::Fur.name() {
        return Vec::new();
    }
    vec![format!(
        "custom attributes {custom:?}, expected exactly [\"{}\"]",
        Attribute::Fur.name()
    )]
}

/// "Fins": a fin vertex has layer 0 at the root, 1 at the tip, `TEXCOORD_1 = (layer, 1)`.
fn fin_vertices(f: &BakedFile, s: &Shape) -> Vec<String> {
    if !s.numbered(f) {
        return Vec::new();
    }
    for i in s.base + s.shell_vertices..s.base + s.count {
        let (l, t1) = (f.layers[i], f.texcoord1[i]);
        let corner = (i - s.base - s.shell_vertices) % FIN_VERTICES;
        let expected = if corner < 2 { 0.0 } else { 1.0 };
        if t1[1] != 1.0 || l != expected || (t1[0] - l).abs() > 1.0 / 65535.0 {
            return vec![format!(
                "fin vertex {i}: layer {l} / TEXCOORD_1 {t1:?}, expected ({expected}, 1)"
            )];
        }
    }
    Vec::new()
}

/// "layer = k / N" in `TEXCOORD_1.x` (the nearest 16-bit step when quantised; version 2: also
/// in `_FUR.w`, exact) and `TEXCOORD_1.y = 0` on shell vertices.
fn shell_layers(f: &BakedFile, s: &Shape) -> Vec<String> {
    if !s.numbered(f) {
        return Vec::new();
    }
    // Half a 16-bit step, and a float's rounding of the decoded value.
    let step = 0.5 / 65535.0 + 1e-7;
    for i in s.shell_range() {
        let (l, t1) = (f.layers[i], f.texcoord1[i]);
        let expected = ((i - s.base) / s.v + 1) as f32 / s.n as f32;
        let (layer_ok, copy_ok) = if f.quantized {
            (
                (l - expected).abs() <= step,
                (t1[0] - expected).abs() <= step,
            )
        } else {
            (l == expected, t1[0] == l)
        };
        if !layer_ok || !copy_ok || t1[1] != 0.0 {
            return vec![format!(
                "vertex {i}: layer {l} / TEXCOORD_1.x {}, expected {expected}",
                t1[0]
            )];
        }
    }
    Vec::new()
}

/// "The root of a fur vertex is `POSITION - direction * length * layer * length factor`":
/// every shell vertex's root is its base vertex's (the same on every shell).
fn extrusion_line(f: &BakedFile, s: &Shape) -> Vec<String> {
    if !s.numbered(f) {
        return Vec::new();
    }
    let length = s.view.record.length;
    let extent = f.positions[s.shell_range()]
        .iter()
        .flat_map(|p| p.iter().map(|c| c.abs()))
        .fold(0.0f32, f32::max);
    // Quantised files: 8-bit normals and 16-bit factors move the extrusion line a little.
    let tolerance = if f.quantized {
        0.02 * length + 4.0 * extent / 32767.0
    } else {
        1e-4 * length.max(f32::MIN_POSITIVE) + 1e-5 * extent
    };
    let root = |i: usize| {
        let d = Vec3::from(f.directions[i]);
        let mask = f.masks.as_ref().map_or(1.0, |m| m[i][0]);
        Vec3::from(f.positions[i]) - d * length * f.layers[i] * mask
    };
    let worst = s
        .shell_range()
        .map(|i| root(i).distance(root(s.base + (i - s.base) % s.v)))
        .fold(0.0f32, f32::max);
    if worst > tolerance {
        return vec![format!(
            "shell vertices leave their extrusion line by up to {worst}"
        )];
    }
    Vec::new()
}

/// "The fur direction: unit, identical on every shell".
fn fur_directions(f: &BakedFile, s: &Shape) -> Vec<String> {
    if !s.numbered(f) {
        return Vec::new();
    }
    let unit_tolerance = if f.quantized { 0.02 } else { 1e-4 };
    let bad = s.shell_range().find(|&i| {
        let d = Vec3::from(f.directions[i]);
        f.directions[i] != f.directions[s.base + (i - s.base) % s.v]
            || (d.length() - 1.0).abs() > unit_tolerance
    });
    bad.map(|i| {
        format!("vertex {i}: the fur direction differs from its base vertex or is not unit")
    })
    .into_iter()
    .collect()
}

/// "The skin is the input's primitive": no skin index points into a fur primitive.
fn skin_indices_outside_the_fur(f: &BakedFile) -> Vec<String> {
    let in_fur = |i: u32| {
        f.furs.iter().any(|v| {
            (v.first_vertex..v.first_vertex + v.record.vertex_count as usize)
                .contains(&(i as usize))
        })
    };
    let bad = f
        .skin_indices
        .iter()
        .find(|&&i| i as usize >= f.positions.len() || in_fur(i));
    bad.map(|i| format!("skin index {i} points into the fur or past the vertices"))
        .into_iter()
        .collect()
}

/// "Shells `1..=N` only"; fin triangles into the fin vertices.
fn fur_indices_in_their_shells(f: &BakedFile, s: &Shape) -> Vec<String> {
    if !s.numbered(f) {
        return Vec::new();
    }
    let (shell_part, fin_part) = s.split(f);
    let mut problems = Vec::new();
    if shell_part.iter().any(|&i| s.local(i) >= s.shell_vertices) {
        problems.push("a fur index is outside shells 1..=N".into());
    }
    if fin_part
        .iter()
        .any(|&i| s.local(i) < s.shell_vertices || s.local(i) >= s.count)
    {
        problems.push("a fin index is outside the fin vertices".into());
    }
    problems
}

/// "Every shell with the same triangle order": N equal runs, each the first moved by a shell.
fn shell_index_count(f: &BakedFile, s: &Shape) -> Vec<String> {
    if !s.numbered(f) {
        return Vec::new();
    }
    let (shell_part, _) = s.split(f);
    let per_shell = s.per_shell(f);
    if shell_part.len() != per_shell * s.n || per_shell == 0 {
        return vec![format!(
            "{} shell indices, expected {per_shell} × {}",
            shell_part.len(),
            s.n
        )];
    }
    let first = &shell_part[..per_shell];
    for (k, run) in shell_part.chunks(per_shell).enumerate() {
        if run
            .iter()
            .zip(first)
            .any(|(&i, &j)| i as usize != j as usize + k * s.v)
        {
            return vec![format!(
                "shell {} repeats the first shell's triangles in another order",
                k + 1
            )];
        }
    }
    Vec::new()
}

/// "Masks": base triangles whose three corners have zero length grow no fur.
fn no_bald_fur_triangles(f: &BakedFile, s: &Shape) -> Vec<String> {
    let (Some(m), true) = (&f.masks, s.numbered(f)) else {
        return Vec::new();
    };
    let (shell_part, _) = s.split(f);
    if shell_part
        .chunks(3)
        .any(|t| t.iter().all(|&i| m[i as usize][0] == 0.0))
    {
        return vec!["a fur triangle has zero length at every corner (it should not exist)".into()];
    }
    Vec::new()
}

/// "Levels of detail": level k draws every 2^k-th shell, innermost first, plus the fins.
fn lod_levels(f: &BakedFile, s: &Shape) -> Vec<String> {
    if !s.numbered(f) {
        return Vec::new();
    }
    let (_, fin_part) = s.split(f);
    let per_shell = s.per_shell(f);
    let levels = s.view.record.lods.iter().filter(|l| l.level > 0);
    let mut problems = Vec::new();
    for ((lod, range), list) in levels.zip(&s.view.lod_ranges).zip(&f.lod_indices) {
        let list = list.get(range.clone()).unwrap_or_default();
        let expected = lod_level_shells(s.n, lod.level);
        let shells_part = &list[..list.len().saturating_sub(s.fin_indices)];
        let drawn: Vec<usize> = shells_part
            .chunks(per_shell.max(1))
            .map(|c| s.shell_of(c[0]))
            .collect();
        let fins_ok =
            list.len() >= s.fin_indices && list[list.len() - s.fin_indices..] == *fin_part;
        if drawn != expected || lod.shells as usize != expected.len() || !fins_ok {
            problems.push(format!(
                "LOD {} draws shells {drawn:?}, expected {expected:?} and the fins",
                lod.level
            ));
        }
    }
    problems
}

/// "Draw order": fur triangles shell by shell, innermost first, none spanning two shells.
fn draw_order(f: &BakedFile, s: &Shape) -> Vec<String> {
    if !s.numbered(f) {
        return Vec::new();
    }
    let (shell_part, _) = s.split(f);
    let mut last = 0;
    for t in shell_part.chunks(3) {
        let k = s.shell_of(t[0]);
        if t.iter().any(|&i| s.shell_of(i) != k) {
            return vec!["a fur triangle spans two shells".into()];
        }
        if k < last {
            return vec!["fur triangles are not ordered innermost shell first".into()];
        }
        last = k;
    }
    Vec::new()
}

/// "`POSITION` … min/max exact" (of the fur primitive's own data, in its mesh's space).
fn position_bounds(_: &BakedFile, s: &Shape) -> Vec<String> {
    let Some((lo, hi)) = s.view.declared_bounds else {
        return vec!["POSITION has no min/max".into()];
    };
    let (alo, ahi) = s.view.data_bounds;
    if alo != lo || ahi != hi {
        return vec![format!(
            "POSITION min/max {lo:?}/{hi:?} differ from the data {alo:?}/{ahi:?}"
        )];
    }
    Vec::new()
}

/// "Colour": `COLOR_0.rgb` of a root vertex is the fur colour times the root shadow: never
/// brighter than the shadow's tint allows, and the same on every shell's vertex of a base
/// vertex up to the shadow ramp (checked: the tips are at least as bright as the roots).
fn colour(f: &BakedFile, s: &Shape) -> Vec<String> {
    if !s.numbered(f) || f.extras.format_version == 1 {
        return Vec::new();
    }
    let luminance = |c: [f32; 4]| c[0] + c[1] + c[2];
    let first = s.base;
    let last = s.base + (s.n - 1) * s.v;
    let darker =
        (0..s.v).find(|&i| luminance(f.colors[last + i]) + 1e-3 < luminance(f.colors[first + i]));
    darker
        .map(|i| format!("base vertex {i}: COLOR_0 is darker at the tips than at the roots"))
        .into_iter()
        .collect()
}

/// Every breach of FORMAT.md in a file already read.
pub fn check_baked(f: &BakedFile) -> Vec<String> {
    let mut problems: Vec<String> = FILE_RULES.iter().flat_map(|rule| rule(f)).collect();
    for (k, view) in f.furs.iter().enumerate() {
        let shape = Shape::of(f, view);
        for p in RULES.iter().flat_map(|rule| rule(f, &shape)) {
            problems.push(if f.furs.len() > 1 {
                format!("fur primitive {k}: {p}")
            } else {
                p
            });
        }
    }
    problems
}

/// Read `path` and check every rule of FORMAT.md that can be checked from the file alone.
pub fn check(path: &Path) -> Result<Report> {
    let f = read_baked(path)?;
    let problems = check_baked(&f);
    let e = &f.extras;
    let count = f.positions.len();
    let lean = mean_lean_deg(&f);
    let (layer_min, layer_max) = f
        .layers
        .iter()
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), &l| {
            (a.min(l), b.max(l))
        });
    Ok(Report {
        file: path.display().to_string(),
        source: e.source.clone(),
        format_version: e.format_version,
        shells: e.shells,
        base_vertices: f
            .furs
            .iter()
            .map(|v| v.record.base_vertex_count as usize)
            .sum(),
        vertices: count,
        triangles: (f.skin_indices.len() + f.fur_indices.len()) / 3,
        fur_vertices: f.furs.iter().map(|v| v.record.vertex_count as usize).sum(),
        fur_triangles: f.fur_indices.len() / 3,
        bytes: f.file_bytes,
        layer_min,
        layer_max,
        length: e.length,
        noise_kind: e.noise_kind.clone(),
        noise_size: e.noise_size,
        clump: e.clump,
        bytes_per_vertex: f
            .size_budget
            .iter()
            .filter(|(n, _)| !n.starts_with("indices") && !n.starts_with("noise"))
            .map(|(_, b)| *b as f64)
            .sum::<f64>()
            / count.max(1) as f64,
        size_budget: f.size_budget,
        quantized: f.quantized,
        comb: e.comb.clone(),
        mean_lean_deg: lean,
        attributes: f.attribute_names,
        problems,
    })
}

/// The mean angle between `_FUR` and `NORMAL` over the fur primitives' vertices, in degrees.
fn mean_lean_deg(f: &BakedFile) -> f32 {
    let (mut sum, mut n) = (0.0f64, 0usize);
    for v in &f.furs {
        let range = v.first_vertex..v.first_vertex + v.record.vertex_count as usize;
        for i in range {
            let (d, normal) = (
                glam::Vec3::from(f.directions[i]),
                glam::Vec3::from(f.normals[i]),
            );
            let a = d.angle_between(normal);
            if a.is_finite() {
                sum += a.to_degrees() as f64;
                n += 1;
            }
        }
    }
    if n == 0 {
        0.0
    } else {
        (sum / n as f64) as f32
    }
}

#[cfg(test)]
mod tests {
    use std::sync::OnceLock;

    use super::*;
    use crate::params::{BakeParams, MaskSource, Shells};
    use crate::pipeline::{run, Input, Silent};

    /// A good file read back: a cube with 4 shells, fins, LODs and a length mask that leaves
    /// the bottom bald (so every rule has something to check).
    fn good() -> &'static BakedFile {
        static FILE: OnceLock<BakedFile> = OnceLock::new();
        FILE.get_or_init(|| {
            let mut mesh = crate::demo::cube(1.0);
            let colors = mesh.positions.iter().map(|p| {
                let c = if p.y < 0.0 { 0.0 } else { 1.0 };
                [c, c, c, 1.0]
            });
            mesh.colors = Some(colors.collect());
            let params = BakeParams {
                shells: Shells::Fixed(8),
                fins: true,
                lods: true,
                noise_size: Some(64),
                noise_frequency: 8.0,
                length_mask: Some(MaskSource::VertexColor),
                ..BakeParams::default()
            };
            let baked = run(Input::Mesh(mesh), &params, &mut Silent).unwrap();
            let dir = tempfile::tempdir().unwrap();
            let path = dir.path().join("cube.glb");
            crate::write::write(&path, &baked.scene).unwrap();
            read_baked(&path).unwrap()
        })
    }

    /// The problems of `f` once `break_it` has changed it: exactly one, from `rule`.
    fn breaks(rule: Rule, break_it: impl FnOnce(&mut BakedFile)) -> String {
        let mut f = good().clone();
        break_it(&mut f);
        let view = f.furs[0].clone();
        let found = rule(&f, &Shape::of(&f, &view));
        assert_eq!(found.len(), 1, "{found:?}");
        found[0].clone()
    }

    fn breaks_file(rule: FileRule, break_it: impl FnOnce(&mut BakedFile)) -> String {
        let mut f = good().clone();
        break_it(&mut f);
        let found = rule(&f);
        assert_eq!(found.len(), 1, "{found:?}");
        found[0].clone()
    }

    /// The first fur vertex and the base vertex count.
    fn first_and_v(f: &BakedFile) -> (usize, usize) {
        (
            f.furs[0].first_vertex,
            f.furs[0].record.base_vertex_count as usize,
        )
    }

    #[test]
    fn a_good_file_breaks_no_rule() {
        let f = good();
        assert!(f.extras.fins.is_some() && f.lod_indices.len() == 1 && f.masks.is_some());
        assert_eq!(f.furs.len(), 1);
        assert_eq!(check_baked(f), Vec::<String>::new());
    }

    #[test]
    fn vertex_count() {
        let e = breaks(super::vertex_count, |f| {
            f.furs[0].record.base_vertex_count += 1
        });
        assert!(e.contains("expected shells × base + 4 × fins"), "{e}");
    }

    #[test]
    fn required_attributes() {
        let e = breaks_file(super::required_attributes, |f| {
            f.attribute_names.retain(|a| a != "_FUR")
        });
        assert_eq!(e, "attribute _FUR missing");
    }

    #[test]
    fn one_custom_attribute() {
        let e = breaks_file(super::one_custom_attribute, |f| {
            f.attribute_names.push("_LAYER".into())
        });
        assert!(e.contains("expected exactly [\"_FUR\"]"), "{e}");
    }

    #[test]
    fn fin_vertices() {
        let e = breaks(super::fin_vertices, |f| {
            let last = f.texcoord1.len() - 1;
            f.texcoord1[last][1] = 0.0;
        });
        assert!(e.starts_with("fin vertex"), "{e}");
    }

    #[test]
    fn shell_layers() {
        let e = breaks(super::shell_layers, |f| {
            let (first, v) = first_and_v(f);
            f.layers[first + v] = 0.5;
        });
        assert!(e.contains("expected 0.25"), "{e}");
    }

    #[test]
    fn extrusion_line() {
        let e = breaks(super::extrusion_line, |f| {
            let (first, v) = first_and_v(f);
            let last = first + v * 8 - 1;
            f.positions[last][0] += 0.1;
        });
        assert!(e.contains("leave their extrusion line"), "{e}");
    }

    #[test]
    fn fur_directions() {
        let e = breaks(super::fur_directions, |f| {
            let (first, v) = first_and_v(f);
            f.directions[first + 2 * v] = [0.0, 0.0, 2.0];
        });
        assert!(e.contains("the fur direction differs"), "{e}");
    }

    #[test]
    fn skin_indices_outside_the_fur() {
        let e = breaks_file(super::skin_indices_outside_the_fur, |f| {
            f.skin_indices[0] = f.furs[0].first_vertex as u32
        });
        assert!(e.contains("points into the fur"), "{e}");
    }

    #[test]
    fn fur_indices_in_their_shells() {
        let e = breaks(super::fur_indices_in_their_shells, |f| f.fur_indices[0] = 0);
        assert_eq!(e, "a fur index is outside shells 1..=N");
        let e = breaks(super::fur_indices_in_their_shells, |f| {
            *f.fur_indices.last_mut().unwrap() = f.furs[0].first_vertex as u32
        });
        assert_eq!(e, "a fin index is outside the fin vertices");
    }

    #[test]
    fn shell_index_count() {
        let e = breaks(super::shell_index_count, |f| {
            f.furs[0].record.fur_base_triangles = f.furs[0].record.fur_base_triangles.map(|t| t - 1)
        });
        assert!(e.contains("shell indices, expected"), "{e}");
        let e = breaks(super::shell_index_count, |f| {
            let per_shell = 3 * f.furs[0].record.fur_base_triangles.unwrap() as usize;
            f.fur_indices[per_shell..2 * per_shell].rotate_left(3);
        });
        assert!(e.contains("another order"), "{e}");
    }

    #[test]
    fn no_bald_fur_triangles() {
        let e = breaks(super::no_bald_fur_triangles, |f| {
            for m in f.masks.as_mut().unwrap() {
                m[0] = 0.0;
            }
        });
        assert!(e.contains("zero length at every corner"), "{e}");
    }

    #[test]
    fn lod_levels() {
        let e = breaks(super::lod_levels, |f| {
            f.lod_indices[0] = f.fur_indices.clone();
            f.furs[0].lod_ranges[0] = 0..f.fur_indices.len();
        });
        assert!(e.starts_with("LOD 1 draws shells [1, 2, 3"), "{e}");
    }

    #[test]
    fn draw_order() {
        let e = breaks(super::draw_order, |f| {
            let (a, b) = (f.fur_indices[0], f.fur_indices[1]);
            let (_, v) = first_and_v(f);
            f.fur_indices[1] = a.max(b) + v as u32;
        });
        assert_eq!(e, "a fur triangle spans two shells");
        let e = breaks(super::draw_order, |f| {
            let per_shell = 3 * f.furs[0].record.fur_base_triangles.unwrap() as usize;
            f.fur_indices[..2 * per_shell].rotate_left(per_shell);
        });
        assert_eq!(e, "fur triangles are not ordered innermost shell first");
    }

    #[test]
    fn position_bounds() {
        let e = breaks(super::position_bounds, |f| {
            f.furs[0].declared_bounds.as_mut().unwrap().1[1] += 1.0
        });
        assert!(e.contains("differ from the data"), "{e}");
        let e = breaks(super::position_bounds, |f| f.furs[0].declared_bounds = None);
        assert_eq!(e, "POSITION has no min/max");
    }

    #[test]
    fn colour() {
        let e = breaks(super::colour, |f| {
            let (first, _) = first_and_v(f);
            f.colors[first] = [1.0; 4];
        });
        assert!(e.contains("darker at the tips"), "{e}");
    }

    #[test]
    fn images_decode() {
        assert!(!good().images.is_empty(), "the noise image is read too");
        let e = breaks_file(super::images_decode, |f| {
            f.images[0].1 = Err("not a PNG or JPEG (unrecognised header)".into())
        });
        assert!(e.contains("does not decode: not a PNG"), "{e}");
    }
}
