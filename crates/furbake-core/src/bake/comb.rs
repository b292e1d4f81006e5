//! Combing (`--comb`): the fur direction bent towards a comb direction at bake time, so
//! `_FUR` and the shells' `POSITION` carry it and every reader, stock viewers included, shows
//! combed fur (FORMAT.md "Combing").
//!
//! Per welded position (so the shells stay crack-free, like the direction itself): the comb
//! vectors of its vertices are averaged, projected onto the plane across the upright fur
//! direction `n`, and `n` is turned towards that projection by `strength × |projection| ×`
//! [`COMB_MAX_LEAN_DEG`]: a flow map's magnitude and an object-space direction's angle to the
//! surface both weaken the lean, so the comb fades out where it points along `n` instead of
//! flipping. The lean then stops where the direction would come closer than
//! [`COMB_MIN_ELEVATION_DEG`] to any triangle around the vertex (never under the skin). Folds
//! between vertices are left to the concave shortening and the inverted-area measure, which run
//! on the combed directions.
//!
//! Sources: one direction in the scene's space (carried into each surface's mesh space by its
//! transform); a morph target whose displacements point where the fur should (blend-shape
//! styling, as ShellFurGodot's: strength 1 turns the fur onto them, within the bounds); or a
//! tangent-space flow map, R towards +U and G towards the top of the image
//! (−V in glTF's UVs), 0.5 neutral: an image sampled at the mesh's UVs, or COLOR_0. Its frame is
//! the input's TANGENT, or MikkTSpace's (prepare/tangents.rs).

use glam::{Mat3, Vec3};
use rayon::prelude::*;

use crate::{
    error::{Error, Result},
    format::{COMB_MAX_LEAN_DEG, COMB_MIN_ELEVATION_DEG, COMB_NEUTRAL_BAND},
    params::{Comb, CombSource},
    prepare::{tangents, PreparedMesh},
};

/// What a comb did to one surface.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Combed {
    /// Welded positions whose direction changed.
    pub bent: usize,
    /// Welded positions whose lean stopped short at [`COMB_MIN_ELEVATION_DEG`] above a triangle.
    pub limited: usize,
    /// Vertices with a non-neutral flow but no tangent frame (degenerate UVs): not combed.
    pub without_frame: usize,
}

/// A flow map channel in [0, 1] as a signed component, 0 in the neutral band.
fn flow_component(c: f32) -> f32 {
    let s = c - 0.5;
    if s.abs() <= COMB_NEUTRAL_BAND {
        0.0
    } else {
        2.0 * s
    }
}

/// Comb `prepared`'s directions in place. `to_local`: scene space to this mesh's space (for a
/// direction source); `input` names the surface in errors.
pub fn apply(
    prepared: &mut PreparedMesh,
    comb: &Comb,
    to_local: Mat3,
    input: &str,
) -> Result<Combed> {
    let mesh = &prepared.mesh;
    let mut without_frame = 0;
    let vectors: Vec<Vec3> = match &comb.source {
        CombSource::Direction(d) => {
            let local = (to_local * Vec3::from(*d)).try_normalize().ok_or_else(|| {
                Error::input(
                    input,
                    "the comb direction has no length in this mesh's space (its node's transform is degenerate)",
                )
            })?;
            vec![local; mesh.vertex_count()]
        }
        CombSource::MorphTarget(k) => {
            let target = mesh.morph_targets.get(*k).ok_or_else(|| {
                Error::input(
                    input,
                    format!(
                        "--comb morph:{k}: mesh '{}' has {} morph targets",
                        mesh.name,
                        mesh.morph_targets.len()
                    ),
                )
            })?;
            // Across the upright direction, as long as the share of the largest lean that
            // turns the fur onto the displacement: strength 1 points it there.
            target
                .positions
                .iter()
                .zip(&prepared.directions)
                .map(|(&displacement, &n)| {
                    let Some(d) = displacement.try_normalize() else {
                        return Vec3::ZERO;
                    };
                    let across = (d - n * d.dot(n)).normalize_or_zero();
                    across * (d.angle_between(n) / COMB_MAX_LEAN_DEG.to_radians()).min(1.0)
                })
                .collect()
        }
        flow => {
            let uvs = mesh.uvs.as_deref().ok_or_else(|| {
                Error::input(
                    input,
                    format!(
                        "the comb's flow map is in tangent space, which needs the mesh's UVs, but mesh '{}' has none (pass --uv box or --uv sphere, or comb with a direction)",
                        mesh.name
                    ),
                )
            })?;
            let rg: Vec<[f32; 2]> = match flow {
                CombSource::Texture {
                    width,
                    height,
                    red,
                    green,
                } => uvs
                    .iter()
                    .map(|uv| {
                        let at = |plane: &[f32]| {
                            super::masks::sample(*width, *height, plane, uv.to_array())
                        };
                        [at(red), at(green)]
                    })
                    .collect(),
                _ => {
                    let colors = mesh.colors.as_deref().ok_or_else(|| {
                        Error::input(
                            input,
                            format!(
                                "the comb comes from COLOR_0, but mesh '{}' has no COLOR_0",
                                mesh.name
                            ),
                        )
                    })?;
                    colors
                        .iter()
                        .map(|c| [c[0].clamp(0.0, 1.0), c[1].clamp(0.0, 1.0)])
                        .collect()
                }
            };
            let flows: Vec<[f32; 2]> = rg.iter().map(|c| c.map(flow_component)).collect();
            // Tangent frames only when some flow is not neutral (a flat map costs nothing).
            if flows.iter().all(|f| *f == [0.0, 0.0]) {
                vec![Vec3::ZERO; mesh.vertex_count()]
            } else {
                let frames = tangents::frames(mesh, uvs);
                flows
                    .iter()
                    .zip(&frames)
                    .map(|(&[x, y], frame)| {
                        if [x, y] == [0.0, 0.0] {
                            return Vec3::ZERO;
                        }
                        let Some(f) = frame else {
                            without_frame += 1;
                            return Vec3::ZERO;
                        };
                        // G points to the top of the image: against V.
                        let magnitude = (x * x + y * y).sqrt().min(1.0);
                        (f.u * x - f.v * y).normalize_or_zero() * magnitude
                    })
                    .collect()
            }
        }
    };
    let mut combed = bend(prepared, &vectors, comb.strength);
    combed.without_frame = without_frame;
    Ok(combed)
}

/// Turn each welded direction towards its vertices' mean comb vector (see the module's doc).
fn bend(prepared: &mut PreparedMesh, vectors: &[Vec3], strength: f32) -> Combed {
    let (groups, count) = (&prepared.groups, prepared.group_count);
    let mut sum = vec![(Vec3::ZERO, 0u32); count];
    let mut upright = vec![Vec3::ZERO; count];
    for (i, &g) in groups.iter().enumerate() {
        sum[g as usize].0 += vectors[i];
        sum[g as usize].1 += 1;
        upright[g as usize] = prepared.directions[i];
    }
    // The unit normals of the triangles around each welded position (CSR by group).
    let mesh = &prepared.mesh;
    let mut start = vec![0usize; count + 1];
    for &i in &mesh.indices {
        start[groups[i as usize] as usize + 1] += 1;
    }
    for g in 0..count {
        start[g + 1] += start[g];
    }
    let mut fill = start.clone();
    let mut faces = vec![Vec3::ZERO; mesh.indices.len()];
    for t in mesh.indices.chunks_exact(3) {
        let p = [0, 1, 2].map(|k| mesh.positions[t[k] as usize]);
        let n = (p[1] - p[0]).cross(p[2] - p[0]).normalize_or_zero();
        for &i in t {
            let g = groups[i as usize] as usize;
            faces[fill[g]] = n;
            fill[g] += 1;
        }
    }
    let max_lean = COMB_MAX_LEAN_DEG.to_radians();
    let floor = COMB_MIN_ELEVATION_DEG.to_radians().sin();
    // Per group: the combed direction (None: unchanged) and whether the elevation limited it.
    let bent: Vec<(Option<Vec3>, bool)> = (0..count)
        .into_par_iter()
        .map(|g| {
            let (s, k) = sum[g];
            let n = upright[g];
            let mean = s / k.max(1) as f32;
            let across = mean - n * mean.dot(n);
            let magnitude = across.length().min(1.0);
            let lean = strength * magnitude * max_lean;
            let Some(u) = across.try_normalize().filter(|_| lean > 0.0) else {
                return (None, false);
            };
            let around = &faces[start[g]..start[g + 1]];
            let direction = |a: f32| n * a.cos() + u * a.sin();
            // The largest lean, in 32 steps down from the one asked for, that keeps the
            // direction `floor` above every triangle around (or no lower than upright is).
            let ok = |a: f32| {
                around.iter().all(|f| {
                    let upright_height = n.dot(*f);
                    direction(a).dot(*f) >= floor.min(upright_height)
                })
            };
            const STEPS: u32 = 32;
            let chosen = (0..STEPS)
                .map(|i| lean * (STEPS - i) as f32 / STEPS as f32)
                .find(|&a| ok(a));
            match chosen {
                Some(a) => (direction(a).try_normalize(), a < lean),
                None => (None, true),
            }
        })
        .collect();
    let mut out = Combed::default();
    for (d, limited) in &bent {
        out.bent += d.is_some() as usize;
        out.limited += *limited as usize;
    }
    for (i, &g) in groups.iter().enumerate() {
        if let Some(d) = bent[g as usize].0 {
            prepared.directions[i] = d;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::demo;

    fn comb(source: CombSource, strength: f32) -> Comb {
        Comb {
            source,
            strength,
            label: "test".into(),
        }
    }

    fn prepared(mesh: crate::mesh::Mesh) -> PreparedMesh {
        crate::prepare::prepare(mesh, Default::default(), None, "t").unwrap()
    }

    #[test]
    fn a_direction_leans_the_fur_by_the_strength_and_never_under_the_skin() {
        let down = CombSource::Direction([0.0, -1.0, 0.0]);
        let upright = prepared(demo::sphere(1.0, 32, 16));
        for strength in [0.0, 0.3, 1.0] {
            let mut p = upright.clone();
            let c = apply(&mut p, &comb(down.clone(), strength), Mat3::IDENTITY, "t").unwrap();
            assert_eq!(c.without_frame, 0);
            for (i, (&d, &n)) in p.directions.iter().zip(&upright.directions).enumerate() {
                assert!((d.length() - 1.0).abs() < 1e-5);
                let lean = d.angle_between(n).to_degrees();
                // The comb's share of the direction across the surface.
                let across = (Vec3::NEG_Y - n * -n.y).length();
                let asked = strength * across * COMB_MAX_LEAN_DEG;
                assert!(lean <= asked + 1e-3, "vertex {i}: {lean}° > {asked}°");
                if strength > 0.0 && across > 0.2 {
                    // A downward lean, as asked; at full strength the sphere's facets (5.6°
                    // from the vertex normal at most) may stop it at the elevation floor.
                    let tolerance = if strength < 1.0 { 0.05 } else { 5.7 };
                    assert!(
                        (lean - asked).abs() < tolerance,
                        "vertex {i}: {lean}° for {asked}°"
                    );
                    assert!(d.y < n.y, "vertex {i} does not lean down");
                }
                // Above the skin: the direction keeps its height over the sphere's normal.
                let normal = p.mesh.positions[i].normalize();
                let height = d.dot(normal).clamp(-1.0, 1.0).asin().to_degrees();
                assert!(
                    height > 90.0 - COMB_MAX_LEAN_DEG - 2.0,
                    "vertex {i}: {height}°"
                );
            }
            assert_eq!(c.bent > 0, strength > 0.0);
            // Equal on every vertex that shares a position.
            for (i, &g) in p.groups.iter().enumerate() {
                let first = p.groups.iter().position(|&h| h == g).unwrap();
                assert_eq!(p.directions[i], p.directions[first]);
            }
        }
    }

    #[test]
    fn a_sharp_edge_keeps_the_fur_above_both_faces() {
        // A cube's corners: the upright direction is 55° from each face's normal already, so a
        // full lean would go under a face; it stops at the elevation floor.
        let mut p = prepared(demo::cube(1.0));
        let c = apply(
            &mut p,
            &comb(CombSource::Direction([1.0, -1.0, 0.2]), 1.0),
            Mat3::IDENTITY,
            "t",
        )
        .unwrap();
        assert!(c.limited > 0 && c.bent > 0, "{c:?}");
        let floor = COMB_MIN_ELEVATION_DEG.to_radians().sin() - 1e-4;
        for t in p.mesh.indices.chunks_exact(3) {
            let q = [0, 1, 2].map(|k| p.mesh.positions[t[k] as usize]);
            let f = (q[1] - q[0]).cross(q[2] - q[0]).normalize();
            for &i in t {
                assert!(p.directions[i as usize].dot(f) >= floor);
            }
        }
    }

    #[test]
    fn a_flat_flow_map_changes_nothing_and_needs_uvs() {
        let upright = prepared(demo::sphere(1.0, 16, 8));
        let mut p = upright.clone();
        // 127 and 128 of 255 are both neutral.
        let flat = CombSource::Texture {
            width: 2,
            height: 1,
            red: vec![128.0 / 255.0, 127.0 / 255.0],
            green: vec![127.0 / 255.0, 128.0 / 255.0],
        };
        let c = apply(&mut p, &comb(flat.clone(), 1.0), Mat3::IDENTITY, "t").unwrap();
        assert_eq!(c, Combed::default());
        assert_eq!(p.directions, upright.directions);
        let mut bare = prepared(demo::cube(1.0));
        bare.mesh.uvs = None;
        let e = apply(&mut bare, &comb(flat, 1.0), Mat3::IDENTITY, "in.glb").unwrap_err();
        assert!(e.to_string().contains("UVs"), "{e}");
        let e = apply(
            &mut bare,
            &comb(CombSource::VertexColor, 1.0),
            Mat3::IDENTITY,
            "in.glb",
        )
        .unwrap_err();
        assert!(e.to_string().contains("in.glb"), "{e}");
    }

    /// An `n` × `n` grid of the unit square in the XY plane facing +Z, U along +X, V along -Y
    /// (so the top of the image is +Y).
    fn grid(n: u32) -> crate::mesh::Mesh {
        let mut mesh = crate::mesh::Mesh::default();
        let mut uvs = Vec::new();
        for y in 0..=n {
            for x in 0..=n {
                let (u, v) = (x as f32 / n as f32, y as f32 / n as f32);
                mesh.positions.push(Vec3::new(u - 0.5, 0.5 - v, 0.0));
                uvs.push(glam::Vec2::new(u, v));
            }
        }
        let w = n + 1;
        for y in 0..n {
            for x in 0..n {
                let a = y * w + x;
                mesh.indices
                    .extend([a, a + w, a + 1, a + 1, a + w, a + w + 1]);
            }
        }
        mesh.normals = Some(vec![Vec3::Z; mesh.positions.len()]);
        mesh.uvs = Some(uvs);
        mesh
    }

    #[test]
    fn a_vertex_colour_flow_map_combs_in_tangent_space() {
        // Left half: R = 1 (towards +U, +X); right half: G = 0 (towards the bottom of the
        // image, -Y).
        let mut mesh = grid(8);
        mesh.colors = Some(
            mesh.positions
                .iter()
                .map(|p| match p.x < 0.0 {
                    true => [1.0, 0.5, 0.2, 1.0],
                    false => [0.5, 0.0, 0.9, 1.0],
                })
                .collect(),
        );
        let mut p = prepared(mesh);
        apply(
            &mut p,
            &comb(CombSource::VertexColor, 0.6),
            Mat3::IDENTITY,
            "t",
        )
        .unwrap();
        let lean = (0.6 * COMB_MAX_LEAN_DEG).to_radians();
        for (q, d) in p.mesh.positions.iter().zip(&p.directions) {
            let expected = match q.x < 0.0 {
                true => Vec3::new(lean.sin(), 0.0, lean.cos()),
                false => Vec3::new(0.0, -lean.sin(), lean.cos()),
            };
            assert!(d.distance(expected) < 1e-4, "at {q}: {d}, not {expected}");
        }
    }

    #[test]
    fn a_morph_target_styles_the_fur_onto_its_displacements() {
        // Displaced 45° from the normal towards +X on the left half, not at all on the right.
        let mut mesh = grid(8);
        mesh.morph_targets = vec![crate::mesh::MorphTarget {
            positions: mesh
                .positions
                .iter()
                .map(|p| match p.x < 0.0 {
                    true => Vec3::new(0.2, 0.0, 0.2),
                    false => Vec3::ZERO,
                })
                .collect(),
            normals: None,
        }];
        let upright = prepared(mesh);
        for strength in [1.0f32, 0.5] {
            let mut p = upright.clone();
            let c = comb(CombSource::MorphTarget(0), strength);
            apply(&mut p, &c, Mat3::IDENTITY, "t").unwrap();
            let lean = (strength * 45.0f32).to_radians();
            for (q, d) in p.mesh.positions.iter().zip(&p.directions) {
                let expected = match q.x < 0.0 {
                    true => Vec3::new(lean.sin(), 0.0, lean.cos()),
                    false => Vec3::Z,
                };
                assert!(d.distance(expected) < 1e-4, "at {q}: {d}, not {expected}");
            }
        }
        let e = apply(
            &mut upright.clone(),
            &comb(CombSource::MorphTarget(1), 1.0),
            Mat3::IDENTITY,
            "in.glb",
        )
        .unwrap_err();
        assert!(e.to_string().contains("1 morph targets"), "{e}");
    }

    #[test]
    fn comb_sources_parse_as_the_command_line_names_them() {
        assert_eq!(
            CombSource::parse("down").unwrap(),
            CombSource::Direction([0.0, -1.0, 0.0])
        );
        let CombSource::Direction(d) = CombSource::parse("0, -2, 0").unwrap() else {
            panic!("a direction");
        };
        assert_eq!(d, [0.0, -1.0, 0.0]);
        assert_eq!(CombSource::parse("color").unwrap(), CombSource::VertexColor);
        assert_eq!(
            CombSource::parse("morph:2").unwrap(),
            CombSource::MorphTarget(2)
        );
        for bad in ["morph:x", "1,2", "0,0,0", "1,nan,0", "no/such/flow.png"] {
            let e = CombSource::parse(bad).unwrap_err().to_string();
            assert!(e.contains(bad.split(',').next().unwrap()), "{bad}: {e}");
        }
    }
}
