//! Length and density masks: per-vertex factors in [0, 1] from a greyscale texture sampled at
//! the mesh UVs, or from the input's COLOR_0. Averaged over welded positions (like the fur
//! direction), so a seam never gets two different lengths and the shells stay crack-free.
//! Triangles whose three corners have zero length grow no fur at all.

use crate::{
    error::{Error, Result},
    prepare::PreparedMesh,
};

pub use crate::params::MaskSource;

/// Per-vertex mask factors.
#[derive(Debug, Clone, PartialEq)]
pub struct Masks {
    pub length: Vec<f32>,
    pub density: Vec<f32>,
}

pub(crate) fn sample(width: u32, height: u32, values: &[f32], uv: [f32; 2]) -> f32 {
    let (w, h) = (width as i64, height as i64);
    let x = uv[0] * width as f32 - 0.5;
    let y = uv[1] * height as f32 - 0.5;
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (x - x0, y - y0);
    let at = |xi: i64, yi: i64| values[(yi.rem_euclid(h) * w + xi.rem_euclid(w)) as usize];
    let (x0, y0) = (x0 as i64, y0 as i64);
    let top = at(x0, y0) * (1.0 - fx) + at(x0 + 1, y0) * fx;
    let bottom = at(x0, y0 + 1) * (1.0 - fx) + at(x0 + 1, y0 + 1) * fx;
    (top * (1.0 - fy) + bottom * fy).clamp(0.0, 1.0)
}

fn factors(
    prepared: &PreparedMesh,
    source: &MaskSource,
    what: &str,
    input: &str,
) -> Result<Vec<f32>> {
    let mesh = &prepared.mesh;
    let raw: Vec<f32> = match source {
        MaskSource::Texture {
            width,
            height,
            values,
        } => {
            // A mask is painted in the input's UV layout, not on the fur's own UVs.
            let uvs = mesh.uvs.as_ref().ok_or_else(|| {
                Error::input(
                    input,
                    format!(
                        "the {what} mask image is sampled at the mesh's UVs, but mesh '{}' has none \
                         (pass --uv box or --uv sphere, or use `color`)",
                        mesh.name
                    ),
                )
            })?;
            uvs.iter()
                .map(|uv| sample(*width, *height, values, uv.to_array()))
                .collect()
        }
        MaskSource::VertexColor => {
            let colors = mesh.colors.as_ref().ok_or_else(|| {
                Error::input(
                    input,
                    format!(
                        "the {what} mask comes from COLOR_0, but mesh '{}' has no COLOR_0",
                        mesh.name
                    ),
                )
            })?;
            colors
                .iter()
                .map(|c| ((0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]) * c[3]).clamp(0.0, 1.0))
                .collect()
        }
    };
    // Equal on every vertex that shares a position.
    Ok(weld(prepared, &raw))
}

pub fn vertex_masks(
    prepared: &PreparedMesh,
    length: Option<&MaskSource>,
    density: Option<&MaskSource>,
    input: &str,
) -> Result<Option<Masks>> {
    if length.is_none() && density.is_none() {
        return Ok(None);
    }
    let n = prepared.mesh.vertex_count();
    let length = match length {
        Some(s) => factors(prepared, s, "length", input)?,
        None => vec![1.0; n],
    };
    let density = match density {
        Some(s) => factors(prepared, s, "density", input)?,
        None => vec![1.0; n],
    };
    Ok(Some(Masks { length, density }))
}

/// `masks` (or none) with the surface's per-vertex `alpha` factors ([`super::colour::surface_alpha`])
/// multiplied in, welded like every mask: under MASK into the length (a cut-out grows no fur),
/// under BLEND into the density.
pub fn with_alpha(
    prepared: &PreparedMesh,
    masks: Option<Masks>,
    alpha: &[f32],
    mode: crate::mesh::AlphaMode,
) -> Masks {
    let n = prepared.mesh.vertex_count();
    let mut m = masks.unwrap_or_else(|| Masks {
        length: vec![1.0; n],
        density: vec![1.0; n],
    });
    let welded = weld(prepared, alpha);
    let target = match mode {
        crate::mesh::AlphaMode::Mask(_) => &mut m.length,
        _ => &mut m.density,
    };
    for (t, a) in target.iter_mut().zip(welded) {
        *t *= a;
    }
    m
}

/// Per-vertex values averaged over the vertices that share a position.
fn weld(prepared: &PreparedMesh, raw: &[f32]) -> Vec<f32> {
    let (groups, count) = (&prepared.groups, prepared.group_count);
    let mut sum = vec![(0.0f32, 0u32); count];
    for (&g, &m) in groups.iter().zip(raw) {
        sum[g as usize].0 += m;
        sum[g as usize].1 += 1;
    }
    groups
        .iter()
        .map(|&g| {
            let (s, n) = sum[g as usize];
            s / n as f32
        })
        .collect()
}

/// The base triangles that grow fur: at least one corner with a non-zero length.
pub fn furry_indices(indices: &[u32], masks: Option<&Masks>) -> Vec<u32> {
    match masks {
        None => indices.to_vec(),
        Some(m) => indices
            .chunks_exact(3)
            .filter(|t| t.iter().any(|&i| m.length[i as usize] > 0.0))
            .flatten()
            .copied()
            .collect(),
    }
}
