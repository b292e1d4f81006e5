//! The byte layout of one fur primitive's data: one tightly packed buffer view per vertex
//! attribute (each holding shell 1, shell 2, … shell N back to back, then the fins;
//! `--compress` renumbers them by vertex, `compress.rs`), then the index views (the fur's,
//! then each level of detail's). Computed before anything is allocated, so the size is known
//! (and refused) up front.

pub use crate::format::{Attribute, Component, Format, FIN_INDICES};
use crate::format::{FIN_VERTICES, MAX_U16_INDEXED_VERTICES, MAX_VERTICES};

/// A contiguous range of the buffer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Range {
    pub offset: usize,
    pub len: usize,
}

/// The encoded streams of one fur primitive (`--compress`, `compress.rs`), back to back in
/// `bytes` (each 4-aligned).
#[derive(Debug)]
pub struct Compression {
    pub bytes: Vec<u8>,
    /// Each vertex attribute's stream, parallel to `layout.attributes`.
    pub attributes: Vec<Range>,
    pub fur_indices: Range,
    /// Each level of detail's index list, parallel to `layout.lod_indices`.
    pub lod_indices: Vec<Range>,
    /// Each vertex attribute's meshopt filter (the extension's `filter`), parallel to
    /// `layout.attributes`: `None` for NONE.
    pub filters: Vec<Option<&'static str>>,
}

/// The counts a layout is computed from.
#[derive(Debug, Clone, PartialEq)]
pub struct Counts {
    pub base_vertices: usize,
    /// Indices of the base triangles that grow fur (all of them without masks).
    pub fur_base_indices: usize,
    pub shells: usize,
    pub fins: usize,
    /// Shells drawn by each level of detail beyond 0.
    pub lod_shells: Vec<usize>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    pub base_vertices: usize,
    pub shells: usize,
    pub fins: usize,
    /// Shell vertices (`shells * base_vertices`) plus 4 per fin.
    pub vertex_count: usize,
    pub attributes: Vec<(Attribute, Range)>,
    /// Storage of each attribute, parallel to `attributes`.
    pub formats: Vec<Format>,
    pub index_component: Component,
    pub fur_index_count: usize,
    pub fur_indices: Range,
    /// Index lists of the levels of detail beyond 0: (shells drawn, count, range).
    pub lod_indices: Vec<(usize, usize, Range)>,
    /// Total length, a multiple of 4.
    pub total: usize,
}

fn align4(n: usize) -> usize {
    n.div_ceil(4) * 4
}

impl Layout {
    /// `None` when the vertex count does not fit `u32` indices.
    pub fn new(attributes: &[Attribute], c: &Counts) -> Option<Layout> {
        let vertex_count = c
            .base_vertices
            .checked_mul(c.shells)?
            .checked_add(c.fins.checked_mul(FIN_VERTICES)?)?;
        if vertex_count > MAX_VERTICES {
            return None;
        }
        // u16 while every index is below 65535 (kept free: it is the strip restart value).
        let index_component = if vertex_count <= MAX_U16_INDEXED_VERTICES {
            Component::U16
        } else {
            Component::U32
        };
        let mut offset = 0usize;
        let mut take = |len: usize| {
            let r = Range { offset, len };
            offset += align4(len);
            r
        };
        let attributes: Vec<(Attribute, Range)> = attributes
            .iter()
            .map(|&a| (a, take(a.element_size() * vertex_count)))
            .collect();
        let fin_indices = c.fins * FIN_INDICES;
        let fur_index_count = c.fur_base_indices.checked_mul(c.shells)? + fin_indices;
        let fur_indices = take(fur_index_count * index_component.size());
        let lod_indices = c
            .lod_shells
            .iter()
            .map(|&shells| {
                let count = c.fur_base_indices * shells + fin_indices;
                (shells, count, take(count * index_component.size()))
            })
            .collect();
        Some(Layout {
            base_vertices: c.base_vertices,
            shells: c.shells,
            fins: c.fins,
            vertex_count,
            formats: attributes
                .iter()
                .map(|(a, _): &(Attribute, Range)| a.format())
                .collect(),
            attributes,
            index_component,
            fur_index_count,
            fur_indices,
            lod_indices,
            total: offset,
        })
    }

    pub fn range(&self, attribute: Attribute) -> Option<Range> {
        self.attributes
            .iter()
            .find(|(a, _)| *a == attribute)
            .map(|(_, r)| *r)
    }

    /// First fin vertex.
    pub fn first_fin_vertex(&self) -> usize {
        self.base_vertices * self.shells
    }
    /// First vertex of shell `k` (1-based).
    pub fn first_shell_vertex(&self, k: usize) -> usize {
        (k - 1) * self.base_vertices
    }
}
