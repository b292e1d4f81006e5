//! Checking a baked file against FORMAT.md: one function per rule, each returning the breaches
//! it finds ([`RULES`]); [`check`] reads a file and runs them all into a [`Report`].

use std::path::Path;

use glam::Vec3;
use serde::Serialize;

use super::read::{read_baked, BakedFile};
use crate::error::Result;
use crate::format::{lod_level_shells, Attribute, FIN_INDICES, FIN_VERTICES};

/// What `furbake inspect` prints.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    pub file: String,
    pub format_version: u32,
    pub shells: u32,
    pub base_vertices: usize,
    pub vertices: usize,
    pub triangles: usize,
    pub fur_triangles: usize,
    pub bytes: u64,
    pub layer_min: f32,
    pub layer_max: f32,
    pub length: f32,
    pub noise_kind: String,
    pub noise_size: u32,
    pub attributes: Vec<String>,
    /// Bytes per attribute and index list, and bytes per vertex over all attributes.
    pub size_budget: Vec<(String, u64)>,
    pub bytes_per_vertex: f64,
    pub quantized: bool,
    /// Breaches of the format contract; empty for a good file.
    pub problems: Vec<String>,
}

/// The vertex numbering FORMAT.md defines, from the extras: `V` base vertices per shell,
/// `N + 1` shells, then 4 vertices per fin.
struct Shape {
    n: usize,
    v: usize,
    count: usize,
    fins: usize,
    shell_vertices: usize,
    /// Fin indices at the end of the fur index list (and of each LOD's).
    fin_indices: usize,
}

impl Shape {
    fn of(f: &BakedFile) -> Shape {
        let e = &f.extras;
        let (n, v) = (e.shells as usize, e.base_vertex_count as usize);
        let fins = e.fins.as_ref().map_or(0, |fi| fi.edges as usize);
        Shape {
            n,
            v,
            count: f.positions.len(),
            fins,
            shell_vertices: v * (n + 1),
            fin_indices: fins * FIN_INDICES,
        }
    }
    /// Whether the buffer holds exactly the vertices the numbering needs (the per-vertex rules
    /// below assume it).
    fn numbered(&self) -> bool {
        self.v > 0 && self.count == self.shell_vertices + FIN_VERTICES * self.fins
    }
    fn shell_of(&self, i: u32) -> usize {
        i as usize / self.v
    }
    /// The fur index list split into its shell part and its fin part.
    fn split<'a>(&self, f: &'a BakedFile) -> (&'a [u32], &'a [u32]) {
        f.fur_indices
            .split_at(f.fur_indices.len().saturating_sub(self.fin_indices))
    }
    /// Indices of one shell: the base triangles that grow fur.
    fn per_shell(&self, f: &BakedFile) -> usize {
        f.extras
            .fur_base_triangles
            .map_or(f.skin_indices.len(), |t| 3 * t as usize)
    }
}

type Rule = fn(&BakedFile, &Shape) -> Vec<String>;

/// Every rule, in the order FORMAT.md states them.
const RULES: [Rule; 13] = [
    vertex_count,
    required_attributes,
    fin_vertices,
    shell_layers,
    extrusion_line,
    fur_directions,
    skin_indices_in_shell_0,
    fur_indices_in_their_shells,
    shell_index_count,
    no_bald_fur_triangles,
    lod_levels,
    draw_order,
    position_bounds,
];

/// "The vertex buffer holds N + 1 copies of the base mesh", plus 4 vertices per fin.
fn vertex_count(f: &BakedFile, s: &Shape) -> Vec<String> {
    if s.numbered() && f.extras.vertex_count as usize == s.count {
        return Vec::new();
    }
    vec![format!(
        "{} vertices, expected (shells + 1) × base + 4 × fins = {} × {} + 4 × {}",
        s.count,
        s.n + 1,
        s.v,
        s.fins
    )]
}

/// "Vertex attributes": every attribute but the optional ones is present.
fn required_attributes(f: &BakedFile, _: &Shape) -> Vec<String> {
    Attribute::REQUIRED
        .iter()
        .map(|a| a.name())
        .filter(|name| !f.attribute_names.iter().any(|a| a == name))
        .map(|name| format!("attribute {name} missing"))
        .collect()
}

/// "Fins": a fin vertex has `_LAYER` 0 at the root, 1 at the tip, `TEXCOORD_1 = (layer, 1)`.
fn fin_vertices(f: &BakedFile, s: &Shape) -> Vec<String> {
    if !s.numbered() {
        return Vec::new();
    }
    let vertices = f.layers.iter().zip(&f.texcoord1).enumerate();
    for (i, (&l, t1)) in vertices.skip(s.shell_vertices) {
        let corner = (i - s.shell_vertices) % FIN_VERTICES;
        let expected = if corner < 2 { 0.0 } else { 1.0 };
        if t1[1] != 1.0 || l != expected || (t1[0] - l).abs() > 1.0 / 65535.0 {
            return vec![format!(
                "fin vertex {i}: layer {l} / TEXCOORD_1 {t1:?}, expected ({expected}, 1)"
            )];
        }
    }
    Vec::new()
}

/// "`_LAYER` = k / N", with its copy in `TEXCOORD_1.x` (within 1/65535 when quantised) and
/// `TEXCOORD_1.y = 0` on shell vertices.
fn shell_layers(f: &BakedFile, s: &Shape) -> Vec<String> {
    if !s.numbered() {
        return Vec::new();
    }
    let vertices = f.layers.iter().zip(&f.texcoord1).enumerate();
    for (i, (&l, t1)) in vertices.take(s.shell_vertices) {
        let expected = (i / s.v) as f32 / s.n as f32;
        let copy_ok = if f.quantized {
            (t1[0] - l).abs() <= 1.0 / 65535.0
        } else {
            t1[0] == l
        };
        if l != expected || !copy_ok || t1[1] != 0.0 {
            return vec![format!(
                "vertex {i}: layer {l} / TEXCOORD_1.x {}, expected {expected}",
                t1[0]
            )];
        }
    }
    Vec::new()
}

/// "The root of a shell vertex is `POSITION - _FUR_DIRECTION * length * _LAYER`" (times
/// `_FUR_MASK.x` with masks): every shell vertex sits on its base vertex's extrusion line.
fn extrusion_line(f: &BakedFile, s: &Shape) -> Vec<String> {
    if !s.numbered() {
        return Vec::new();
    }
    let e = &f.extras;
    let extent = f.position_min_max.map_or(1.0, |(lo, hi)| {
        (0..3)
            .map(|i| hi[i].abs().max(lo[i].abs()))
            .fold(0.0, f32::max)
    });
    // Quantised files: 16-bit positions and 8-bit directions move the extrusion line a little.
    let tolerance = if f.quantized {
        0.02 * e.length + 4.0 * extent / 32767.0
    } else {
        1e-4 * e.length.max(f32::MIN_POSITIVE) + 1e-5 * extent
    };
    let worst = (0..s.shell_vertices)
        .map(|i| {
            let d = Vec3::from(f.directions[i]);
            let mask = f.masks.as_ref().map_or(1.0, |m| m[i][0]);
            let root = Vec3::from(f.positions[i]) - d * e.length * f.layers[i] * mask;
            root.distance(Vec3::from(f.positions[i % s.v]))
        })
        .fold(0.0f32, f32::max);
    if worst > tolerance {
        return vec![format!(
            "shell vertices leave their extrusion line by up to {worst}"
        )];
    }
    Vec::new()
}

/// "`_FUR_DIRECTION`: unit, identical on every shell".
fn fur_directions(f: &BakedFile, s: &Shape) -> Vec<String> {
    if !s.numbered() {
        return Vec::new();
    }
    let unit_tolerance = if f.quantized { 0.02 } else { 1e-4 };
    let bad = (0..s.shell_vertices).find(|&i| {
        let d = Vec3::from(f.directions[i]);
        f.directions[i] != f.directions[i % s.v] || (d.length() - 1.0).abs() > unit_tolerance
    });
    bad.map(|i| format!("vertex {i}: _FUR_DIRECTION differs from its base vertex or is not unit"))
        .into_iter()
        .collect()
}

/// "The skin primitive's indices point into shell 0 only".
fn skin_indices_in_shell_0(f: &BakedFile, s: &Shape) -> Vec<String> {
    if !s.numbered() {
        return Vec::new();
    }
    let bad = f.skin_indices.iter().find(|&&i| i as usize >= s.v);
    bad.map(|i| format!("skin index {i} is outside shell 0"))
        .into_iter()
        .collect()
}

/// "The fur primitive's [indices point] into shells 1..=N only"; fin triangles into the fin
/// vertices.
fn fur_indices_in_their_shells(f: &BakedFile, s: &Shape) -> Vec<String> {
    if !s.numbered() {
        return Vec::new();
    }
    let (shell_part, fin_part) = s.split(f);
    let mut problems = Vec::new();
    if shell_part
        .iter()
        .any(|&i| i as usize >= s.shell_vertices || s.shell_of(i) == 0)
    {
        problems.push("a fur index is outside shells 1..=N".into());
    }
    if fin_part
        .iter()
        .any(|&i| (i as usize) < s.shell_vertices || i as usize >= s.count)
    {
        problems.push("a fin index is outside the fin vertices".into());
    }
    problems
}

/// "Every shell with the same triangle order: the skin's, or its furry subset with masks".
fn shell_index_count(f: &BakedFile, s: &Shape) -> Vec<String> {
    if !s.numbered() {
        return Vec::new();
    }
    let (shell_part, _) = s.split(f);
    let per_shell = s.per_shell(f);
    if shell_part.len() != per_shell * s.n {
        return vec![format!(
            "{} shell indices, expected {per_shell} × {}",
            shell_part.len(),
            s.n
        )];
    }
    Vec::new()
}

/// "Masks": base triangles whose three corners have zero length grow no fur.
fn no_bald_fur_triangles(f: &BakedFile, s: &Shape) -> Vec<String> {
    let (Some(m), true) = (&f.masks, s.numbered()) else {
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
    if !s.numbered() {
        return Vec::new();
    }
    let (_, fin_part) = s.split(f);
    let per_shell = s.per_shell(f);
    let levels = f.extras.lods.iter().filter(|l| l.level > 0);
    let mut problems = Vec::new();
    for (lod, list) in levels.zip(&f.lod_indices) {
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
    if !s.numbered() {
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

/// "`POSITION` … min/max exact".
fn position_bounds(f: &BakedFile, _: &Shape) -> Vec<String> {
    let Some((lo, hi)) = f.position_min_max else {
        return vec!["POSITION has no min/max".into()];
    };
    let mut alo = [f32::INFINITY; 3];
    let mut ahi = [f32::NEG_INFINITY; 3];
    for p in &f.positions {
        for i in 0..3 {
            alo[i] = alo[i].min(p[i]);
            ahi[i] = ahi[i].max(p[i]);
        }
    }
    if alo != lo || ahi != hi {
        return vec![format!(
            "POSITION min/max {lo:?}/{hi:?} differ from the data {alo:?}/{ahi:?}"
        )];
    }
    Vec::new()
}

/// Every breach of FORMAT.md in a file already read.
pub fn check_baked(f: &BakedFile) -> Vec<String> {
    let shape = Shape::of(f);
    RULES.iter().flat_map(|rule| rule(f, &shape)).collect()
}

/// Read `path` and check every rule of FORMAT.md that can be checked from the file alone.
pub fn check(path: &Path) -> Result<Report> {
    let f = read_baked(path)?;
    let problems = check_baked(&f);
    let e = &f.extras;
    let count = f.positions.len();
    let (layer_min, layer_max) = f
        .layers
        .iter()
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), &l| {
            (a.min(l), b.max(l))
        });
    Ok(Report {
        file: path.display().to_string(),
        format_version: e.format_version,
        shells: e.shells,
        base_vertices: e.base_vertex_count as usize,
        vertices: count,
        triangles: (f.skin_indices.len() + f.fur_indices.len()) / 3,
        fur_triangles: f.fur_indices.len() / 3,
        bytes: f.file_bytes,
        layer_min,
        layer_max,
        length: e.length,
        noise_kind: e.noise_kind.clone(),
        noise_size: e.noise_size,
        bytes_per_vertex: f
            .size_budget
            .iter()
            .filter(|(n, _)| !n.starts_with("indices") && !n.starts_with("noise"))
            .map(|(_, b)| *b as f64)
            .sum::<f64>()
            / count.max(1) as f64,
        size_budget: f.size_budget,
        quantized: f.quantized,
        attributes: f.attribute_names,
        problems,
    })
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
                noise_size: 64,
                noise_frequency: 8.0,
                length_mask: Some(MaskSource::VertexColor),
                ..BakeParams::default()
            };
            let baked = run(Input::Mesh(mesh), &params, &mut Silent).unwrap();
            let dir = tempfile::tempdir().unwrap();
            let path = dir.path().join("cube.glb");
            crate::write::write(&path, &baked.asset).unwrap();
            read_baked(&path).unwrap()
        })
    }

    /// The problems of `f` once `break_it` has changed it: exactly one, from `rule`.
    fn breaks(rule: Rule, break_it: impl FnOnce(&mut BakedFile)) -> String {
        let mut f = good().clone();
        break_it(&mut f);
        let found = rule(&f, &Shape::of(&f));
        assert_eq!(found.len(), 1, "{found:?}");
        found[0].clone()
    }

    #[test]
    fn a_good_file_breaks_no_rule() {
        let f = good();
        assert!(f.extras.fins.is_some() && f.lod_indices.len() == 1 && f.masks.is_some());
        assert_eq!(check_baked(f), Vec::<String>::new());
    }

    #[test]
    fn vertex_count() {
        let e = breaks(super::vertex_count, |f| f.extras.base_vertex_count += 1);
        assert!(e.contains("expected (shells + 1) × base + 4 × fins"), "{e}");
    }

    #[test]
    fn required_attributes() {
        let e = breaks(super::required_attributes, |f| {
            f.attribute_names.retain(|a| a != "_LAYER")
        });
        assert_eq!(e, "attribute _LAYER missing");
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
            let v = f.extras.base_vertex_count as usize;
            f.layers[v] = 0.5;
        });
        assert!(e.contains("expected 0.125"), "{e}");
    }

    #[test]
    fn extrusion_line() {
        let e = breaks(super::extrusion_line, |f| {
            let last = f.extras.base_vertex_count as usize * 9 - 1;
            f.positions[last][0] += 0.1;
        });
        assert!(e.contains("leave their extrusion line"), "{e}");
    }

    #[test]
    fn fur_directions() {
        let e = breaks(super::fur_directions, |f| {
            let v = f.extras.base_vertex_count as usize;
            f.directions[2 * v] = [0.0, 0.0, 2.0];
        });
        assert!(e.contains("_FUR_DIRECTION differs"), "{e}");
    }

    #[test]
    fn skin_indices_in_shell_0() {
        let e = breaks(super::skin_indices_in_shell_0, |f| {
            f.skin_indices[0] = f.extras.base_vertex_count
        });
        assert!(e.contains("outside shell 0"), "{e}");
    }

    #[test]
    fn fur_indices_in_their_shells() {
        let e = breaks(super::fur_indices_in_their_shells, |f| f.fur_indices[0] = 0);
        assert_eq!(e, "a fur index is outside shells 1..=N");
        let e = breaks(super::fur_indices_in_their_shells, |f| {
            *f.fur_indices.last_mut().unwrap() = 0
        });
        assert_eq!(e, "a fin index is outside the fin vertices");
    }

    #[test]
    fn shell_index_count() {
        let e = breaks(super::shell_index_count, |f| {
            f.extras.fur_base_triangles = f.extras.fur_base_triangles.map(|t| t - 1)
        });
        assert!(e.contains("shell indices, expected"), "{e}");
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
            f.lod_indices[0] = f.fur_indices.clone()
        });
        assert!(e.starts_with("LOD 1 draws shells [1, 2, 3"), "{e}");
    }

    #[test]
    fn draw_order() {
        let e = breaks(super::draw_order, |f| {
            let (a, b) = (f.fur_indices[0], f.fur_indices[1]);
            let v = f.extras.base_vertex_count;
            f.fur_indices[1] = a.max(b) + v;
        });
        assert_eq!(e, "a fur triangle spans two shells");
        let e = breaks(super::draw_order, |f| {
            let per_shell = 3 * f.extras.fur_base_triangles.unwrap() as usize;
            f.fur_indices[..2 * per_shell].rotate_left(per_shell);
        });
        assert_eq!(e, "fur triangles are not ordered innermost shell first");
    }

    #[test]
    fn position_bounds() {
        let e = breaks(super::position_bounds, |f| {
            f.position_min_max.as_mut().unwrap().1[1] += 1.0
        });
        assert!(e.contains("differ from the data"), "{e}");
        let e = breaks(super::position_bounds, |f| f.position_min_max = None);
        assert_eq!(e, "POSITION has no min/max");
    }
}
