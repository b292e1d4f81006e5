//! Welding: which vertices share a position (within a tolerance relative to the bounding box),
//! and the fur direction that all of them extrude along. Extruding along split normals would
//! tear the shells apart at hard edges, UV seams and in triangle soups.

use std::collections::HashMap;

use foldhash::fast::FixedState;

use glam::Vec3;
use rayon::prelude::*;

use crate::mesh::Mesh;

/// Relative weld tolerance: positions closer than this times the bounding-box diagonal weld.
pub const WELD_TOLERANCE: f32 = 1e-5;

/// A group id per vertex: vertices with the same id share a position. Ids are dense,
/// `0..group_count`, numbered in order of first appearance (so the result is deterministic).
///
/// The rule: each position is given a cell of the grid of side `eps` (the tolerance), and
/// joins the first group, in the order of the 27 cells around its own (z, then y, then x, from
/// -1 to +1) and within a cell in order of creation, whose first position is within `eps`;
/// with none, it makes a new group.
///
/// The search runs on a grid twice as coarse (cells of 2 × 2 × 2 fine cells): the 27 fine
/// cells around any fine cell lie in 8 coarse ones, 8 lookups instead of 27, and the groups
/// found there are ranked by the rule's order (cell offset, then creation), so the result is
/// the rule's exactly.
pub fn position_groups(positions: &[Vec3], diagonal: f32) -> (Vec<u32>, usize) {
    let w = weld(positions, diagonal);
    (w.groups, w.count)
}

/// [`position_groups`] with what it found about the positions: which groups could come out
/// differently with the positions in another order.
#[derive(Debug, Clone)]
pub struct Weld {
    pub groups: Vec<u32>,
    pub count: usize,
    /// The tolerance it welded with.
    eps: f32,
    /// Per group: it is one exact position (bit for bit) with no other position in the cells
    /// around it. Such a group is the same group whatever the order of the positions, and the
    /// positions of the other groups never see it ([`Weld::carried`]).
    alone: Vec<bool>,
}

/// The tolerance of a weld over a bounding box of this diagonal.
fn tolerance(diagonal: f32) -> f32 {
    (diagonal * WELD_TOLERANCE).max(f32::MIN_POSITIVE)
}

/// [`position_groups`], with [`Weld`]'s record of the groups that are alone.
pub fn weld(positions: &[Vec3], diagonal: f32) -> Weld {
    weld_with(positions, tolerance(diagonal))
}

/// One listed position of a coarse cell: a group's first position, or another position of a
/// group (listed once per exact value, to tell which groups are alone).
#[derive(Clone, Copy)]
struct Listed {
    position: Vec3,
    cell: [i64; 3],
    group: u32,
    first: bool,
    next: u32,
}

/// The fine cell (of side `eps`) that holds `p`.
fn cell(p: Vec3, eps: f32) -> [i64; 3] {
    (p / eps).floor().to_array().map(|c| c as i64)
}

fn weld_with(positions: &[Vec3], eps: f32) -> Weld {
    // The coarse cells as one u64 (21 bits an axis, from a corner one cell below the lowest):
    // half the map's bytes and a cheaper hash than three i64s. Only where every coarse cell
    // looked up (one beyond the positions' on each side) fits, so no two cells share a key;
    // elsewhere (a mesh far wider than the tolerance, non-finite positions) the i64 cells.
    let (mut lo, mut hi) = ([i64::MAX; 3], [i64::MIN; 3]);
    for &p in positions {
        let c = cell(p, eps).map(|c| c.div_euclid(2));
        for k in 0..3 {
            lo[k] = lo[k].min(c[k]);
            hi[k] = hi[k].max(c[k]);
        }
    }
    const AXIS_BITS: u32 = 21;
    // (Cells far from zero are left to the i64 keys: a position over the tolerance beyond
    // 2^62 saturates its cell. No positions: no span.)
    let packable = !positions.is_empty()
        && positions.iter().all(|p| p.is_finite())
        && (0..3).all(|k| {
            lo[k] > i64::MIN / 4 && hi[k] < i64::MAX / 4 && hi[k] - lo[k] < (1 << AXIS_BITS) - 3
        });
    if packable {
        let base = lo.map(|l| l - 1);
        weld_keyed::<u64, BlockState>(positions, eps, |c: [i64; 3]| {
            (0..3).fold(0u64, |key, k| {
                key << AXIS_BITS | c[k].wrapping_sub(base[k]) as u64
            })
        })
    } else {
        weld_keyed::<_, FixedState>(positions, eps, |c: [i64; 3]| (c[0], c[1], c[2]))
    }
}

/// The hash of a packed coarse cell ([`weld_with`]): its block of 2 × 2 × 2 cells mixed
/// (splitmix64's finaliser), the cell's place in the block in the lowest 3 bits. A block's
/// cells take neighbouring slots of the map, so the 8 cells around a position are a few cache
/// lines, not 8 random ones; the blocks still spread over the whole map.
#[derive(Default, Clone, Copy)]
struct BlockState;

struct BlockHasher(u64);

impl std::hash::BuildHasher for BlockState {
    type Hasher = BlockHasher;
    fn build_hasher(&self) -> BlockHasher {
        BlockHasher(0)
    }
}

impl std::hash::Hasher for BlockHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, _: &[u8]) {
        unreachable!("only u64 keys are hashed")
    }
    fn write_u64(&mut self, key: u64) {
        // The lowest bit of each 21-bit axis: the place in the block.
        const LOW: u64 = 1 << 42 | 1 << 21 | 1;
        let place = (key >> 40 & 4) | (key >> 20 & 2) | (key & 1);
        let mut b = key & !LOW;
        b = (b ^ (b >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        b = (b ^ (b >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        b ^= b >> 31;
        self.0 = b << 3 | place;
    }
}

/// [`weld_with`], each coarse cell looked up by `key`: any key that tells the cells looked up
/// apart gives the same groups.
fn weld_keyed<K: std::hash::Hash + Eq + Copy, S: std::hash::BuildHasher + Default>(
    positions: &[Vec3],
    eps: f32,
    key: impl Fn([i64; 3]) -> K,
) -> Weld {
    const END: u32 = u32::MAX;
    let bits = |p: Vec3| p.to_array().map(f32::to_bits);
    // Each coarse cell holds its listed positions as a list threaded through `next` (first and
    // last), in order of listing: no allocation per cell. The hasher only speeds the lookups;
    // it cannot change the result. Sized for a cell per position (the usual mesh, whose
    // vertices lie further apart than the tolerance), so it never grows.
    let mut grid: HashMap<K, (u32, u32), S> =
        HashMap::with_capacity_and_hasher(positions.len(), S::default());
    let mut listed: Vec<Listed> = Vec::new();
    let mut alone: Vec<bool> = Vec::new();
    let mut groups = Vec::with_capacity(positions.len());
    for &p in positions {
        let c = cell(p, eps);
        let b = bits(p);
        // The two coarse cells per axis that hold fine cells c - 1 ..= c + 1.
        let lo = c.map(|c| c.saturating_sub(1).div_euclid(2));
        // (rank in the rule's order, group)
        let mut best: Option<(u32, u32)> = None;
        let mut seen = false;
        let mut neighbour = !p.is_finite();
        for z in [lo[2], lo[2].saturating_add(1)] {
            for y in [lo[1], lo[1].saturating_add(1)] {
                for x in [lo[0], lo[0].saturating_add(1)] {
                    let Some(&(head, _)) = grid.get(&key([x, y, z])) else {
                        continue;
                    };
                    let mut e = head;
                    while e != END {
                        let l = listed[e as usize];
                        e = l.next;
                        let near = (0..3).all(|k| l.cell[k].abs_diff(c[k]) <= 1);
                        if !near {
                            continue;
                        }
                        if bits(l.position) == b {
                            seen = true;
                        } else {
                            neighbour = true;
                            alone[l.group as usize] = false;
                        }
                        if l.first && l.position.distance(p) <= eps {
                            // 0..=2 per axis: the offset -1..=1 of the rule's loops.
                            let d = [0, 1, 2].map(|k| (l.cell[k].wrapping_sub(c[k]) + 1) as u32);
                            let rank = d[2] * 9 + d[1] * 3 + d[0];
                            if best.is_none_or(|b| (rank, l.group) < b) {
                                best = Some((rank, l.group));
                            }
                        }
                    }
                }
            }
        }
        let (g, first) = match best {
            Some((_, g)) => (g, false),
            None => {
                alone.push(true);
                ((alone.len() - 1) as u32, true)
            }
        };
        if neighbour {
            alone[g as usize] = false;
        }
        if first || !seen {
            let e = listed.len() as u32;
            listed.push(Listed {
                position: p,
                cell: c,
                group: g,
                first,
                next: END,
            });
            let coarse = c.map(|c| c.div_euclid(2));
            grid.entry(key(coarse))
                .and_modify(|(_, last)| {
                    listed[*last as usize].next = e;
                    *last = e;
                })
                .or_insert((e, e));
        }
        groups.push(g);
    }
    Weld {
        groups,
        count: alone.len(),
        eps,
        alone,
    }
}

impl Weld {
    /// [`position_groups`] of `positions`, copies of the welded ones (`origin[v]`: the welded
    /// vertex that vertex `v` copies, bit for bit) whose bounding box has `diagonal`, with
    /// little searching: a copy of a group that is alone is that group again, and only the
    /// copies of the other groups are welded anew, among themselves (they never see the
    /// groups that are alone). The groups are numbered by first appearance, as
    /// [`position_groups`] numbers them, so the result is its result exactly.
    pub fn carried(&self, positions: &[Vec3], origin: &[u32], diagonal: f32) -> (Vec<u32>, usize) {
        if tolerance(diagonal).to_bits() != self.eps.to_bits() {
            return position_groups(positions, diagonal);
        }
        // A class per vertex: its group, when alone; else its group in the new weld of the
        // others, after the welded groups.
        let old = |v: usize| self.groups[origin[v] as usize] as usize;
        let others: Vec<usize> = (0..positions.len())
            .filter(|&v| !self.alone[old(v)])
            .collect();
        let gathered: Vec<Vec3> = others.iter().map(|&v| positions[v]).collect();
        let rewelded = weld_with(&gathered, self.eps);
        let mut class: Vec<usize> = (0..positions.len()).map(old).collect();
        for (&v, &g) in others.iter().zip(&rewelded.groups) {
            class[v] = self.count + g as usize;
        }
        let mut renumbered = vec![u32::MAX; self.count + rewelded.count];
        let mut count = 0u32;
        let groups = class
            .iter()
            .map(|&c| {
                let r = &mut renumbered[c];
                if *r == u32::MAX {
                    *r = count;
                    count += 1;
                }
                *r
            })
            .collect();
        (groups, count as usize)
    }
}

/// Angle-weighted face normals summed per position group (unnormalised). Zero-area triangles
/// contribute nothing.
pub fn group_face_normals(mesh: &Mesh, groups: &[u32], group_count: usize) -> Vec<Vec3> {
    // Each corner's weighted normal in parallel (`None`: no area, or no angle), summed per
    // group in triangle order, so the sums are the sequential ones.
    let mut sum = vec![Vec3::ZERO; group_count];
    super::in_order::for_each(
        &mesh.indices,
        3,
        |t| {
            let p = [0, 1, 2].map(|i| mesh.positions[t[i] as usize]);
            let face = (p[1] - p[0]).cross(p[2] - p[0]);
            let corners = [t[0], t[1], t[2]];
            if !(face.length_squared() > 0.0) {
                return (corners, [None; 3]);
            }
            let face = face.normalize();
            let weighted = [0, 1, 2].map(|i| {
                let (e1, e2) = (p[(i + 1) % 3] - p[i], p[(i + 2) % 3] - p[i]);
                let angle = e1.angle_between(e2);
                angle.is_finite().then(|| face * angle)
            });
            (corners, weighted)
        },
        |(t, weighted)| {
            for i in 0..3 {
                if let Some(n) = weighted[i] {
                    sum[groups[t[i] as usize] as usize] += n;
                }
            }
        },
    );
    sum
}

/// The unit extrusion direction of every vertex: the shading normals of all vertices that
/// share its position, averaged. Where they cancel (a two-sided sheet), the angle-weighted face
/// normal of the group; where that vanishes too, +Y, so no direction is ever NaN. `groups`,
/// `count`: the mesh's [`position_groups`].
pub fn fur_directions(mesh: &Mesh, groups: &[u32], count: usize) -> Vec<Vec3> {
    let mut sum = vec![Vec3::ZERO; count];
    if let Some(normals) = &mesh.normals {
        for (&g, &n) in groups.iter().zip(normals) {
            if n.is_finite() {
                sum[g as usize] += n.normalize_or_zero();
            }
        }
    }
    let mut unit: Vec<Option<Vec3>> = sum.iter().map(|s| s.try_normalize()).collect();
    // The face normals only where the shading normals cancel (rare: they cost a pass over the
    // triangles).
    if unit.iter().any(Option::is_none) {
        let faces = group_face_normals(mesh, groups, count);
        for (u, f) in unit.iter_mut().zip(&faces) {
            if u.is_none() {
                *u = Some(f.try_normalize().unwrap_or(Vec3::Y));
            }
        }
    }
    groups
        .par_iter()
        .map(|&g| unit[g as usize].expect("every group has a direction"))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The rule of [`position_groups`] as it reads: 27 fine cells, first match wins.
    fn by_the_rule(positions: &[Vec3], diagonal: f32) -> Vec<u32> {
        let eps = (diagonal * WELD_TOLERANCE).max(f32::MIN_POSITIVE);
        let cell = |p: Vec3| -> [i64; 3] { (p / eps).floor().to_array().map(|c| c as i64) };
        let mut grid: HashMap<[i64; 3], Vec<u32>> = HashMap::new();
        let mut reps: Vec<Vec3> = Vec::new();
        let mut out = Vec::new();
        for &p in positions {
            let c = cell(p);
            let mut found = None;
            'search: for dz in -1..=1 {
                for dy in -1..=1 {
                    for dx in -1..=1 {
                        for &g in grid
                            .get(&[c[0] + dx, c[1] + dy, c[2] + dz])
                            .into_iter()
                            .flatten()
                        {
                            if reps[g as usize].distance(p) <= eps {
                                found = Some(g);
                                break 'search;
                            }
                        }
                    }
                }
            }
            let g = found.unwrap_or_else(|| {
                reps.push(p);
                grid.entry(c).or_default().push(reps.len() as u32 - 1);
                reps.len() as u32 - 1
            });
            out.push(g);
        }
        out
    }

    #[test]
    fn the_coarse_search_gives_the_rule_exactly() {
        // Clusters of points around and across the tolerance, where the first match depends
        // on the order of the cells: the ambiguous cases.
        let diagonal = 1.0;
        let eps = diagonal * WELD_TOLERANCE;
        let mut state = 0x2545_f491_u32;
        let mut rand = || {
            state ^= state << 13;
            state ^= state >> 17;
            state ^= state << 5;
            state as f32 / u32::MAX as f32
        };
        let mut positions = Vec::new();
        for cluster in 0..400 {
            let centre = Vec3::new(rand(), rand(), rand()) * 0.5 - 0.25;
            for _ in 0..(2 + cluster % 7) {
                let jitter = Vec3::new(rand(), rand(), rand()) * 2.0 - 1.0;
                positions.push(centre + jitter * eps * 1.6);
            }
            // Exact repeats too.
            positions.push(centre);
            positions.push(centre);
        }
        let (groups, count) = position_groups(&positions, diagonal);
        assert_eq!(groups, by_the_rule(&positions, diagonal));
        assert!(count < positions.len() && count > 400, "{count} groups");
        // The cells as one u64 and as three i64s (what a mesh far wider than its tolerance
        // gets) find the same groups.
        let packed = weld_with(&positions, eps);
        let wide = weld_keyed::<_, FixedState>(&positions, eps, |c| (c[0], c[1], c[2]));
        assert_eq!((&packed.groups, &packed.alone), (&wide.groups, &wide.alone));
        // A tolerance the u64 cannot span: the i64 cells, still the rule.
        let mut far = positions.clone();
        far.push(Vec3::splat(1e3));
        far.extend_from_slice(&positions[..50]);
        let tiny = 1e-3;
        assert_eq!(position_groups(&far, tiny).0, by_the_rule(&far, tiny));
        // Non-finite positions (the i64 cells), and none at all.
        let mut odd = positions[..40].to_vec();
        odd.extend([Vec3::NAN, Vec3::new(0.1, f32::NAN, 0.2), Vec3::NAN]);
        assert_eq!(
            position_groups(&odd, diagonal).0,
            by_the_rule(&odd, diagonal)
        );
        assert_eq!(position_groups(&[], diagonal), (Vec::new(), 0));
    }

    #[test]
    fn a_carried_weld_is_the_weld_of_the_copies() {
        // Clusters (groups that are not alone), isolated points, exact repeats and signed
        // zeros; then the positions copied in another order, some twice, some dropped, as the
        // fur UVs and meshopt do.
        let diagonal = 1.0;
        let eps = diagonal * WELD_TOLERANCE;
        let mut state = 0x9e37_79b9_u32;
        let mut rand = move || {
            state ^= state << 13;
            state ^= state >> 17;
            state ^= state << 5;
            state
        };
        let unit = |r: u32| r as f32 / u32::MAX as f32;
        let mut positions = Vec::new();
        for i in 0..3000 {
            let centre = Vec3::new(unit(rand()), unit(rand()), unit(rand())) * 0.5 - 0.25;
            positions.push(centre);
            match i % 5 {
                0 => {
                    for _ in 0..(1 + i % 4) {
                        let j = Vec3::new(unit(rand()), unit(rand()), unit(rand())) * 2.0 - 1.0;
                        positions.push(centre + j * eps * 1.6);
                    }
                }
                1 => positions.push(centre),
                2 => positions.push(Vec3::new(-0.0, 0.0, centre.z)),
                _ => {}
            }
        }
        let w = weld(&positions, diagonal);
        assert!(w.alone.iter().any(|&a| a) && w.alone.iter().any(|&a| !a));
        for round in 0..4 {
            let mut origin: Vec<u32> = Vec::new();
            for v in 0..positions.len() as u32 {
                match rand() % 10 {
                    0 => {}
                    1..=3 => origin.extend([v, v]),
                    _ => origin.push(v),
                }
            }
            for i in (1..origin.len()).rev() {
                if round > 0 {
                    origin.swap(i, rand() as usize % (i + 1));
                }
            }
            let copies: Vec<Vec3> = origin.iter().map(|&o| positions[o as usize]).collect();
            assert_eq!(
                w.carried(&copies, &origin, diagonal),
                position_groups(&copies, diagonal),
                "round {round}"
            );
        }
    }
}
