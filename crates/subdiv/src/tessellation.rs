//! The watertight tessellation of the hierarchy's leaves: corners at their limit positions
//! (one position per vertex, whatever level uses it), one normal per vertex, and every leaf
//! with a finer edge neighbour triangulated through the hanging vertices on its edges
//! (1 hanging vertex: 2 triangles, 2: 3, 3: 4). Each output triangle knows its level and
//! its base triangle. `subtrace_mesh::io::write_tessellation` writes one (its levels and base
//! triangles as face properties).

use glam::DVec3;

use std::sync::atomic::{AtomicU32, Ordering};

use rayon::prelude::*;
use rustc_hash::FxHashMap;

use crate::hierarchy::{Hierarchy, NONE, Tri, map3};
use crate::limit::gouraud_normals_of;
use crate::scheme::Scheme;

/// Triangles ready for a ray tracer.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Tessellation {
    /// Vertex positions (on the limit surface).
    pub positions: Vec<DVec3>,
    /// Unit normals: one per vertex (`normals[v]` for vertex `v`), then, where
    /// [`Tessellation::normal_indices`] is not empty, the normals of the sides of crease
    /// vertices and corners.
    pub normals: Vec<DVec3>,
    /// Triangles, counter-clockwise.
    pub triangles: Vec<[u32; 3]>,
    /// Per triangle, the indices into `normals` of its corners' normals; empty when every
    /// corner takes its vertex's normal. A vertex on a crease has one tangent plane per
    /// side, so the triangles on each side name that side's normal there
    /// (`Hierarchy::sides`).
    pub normal_indices: Vec<[u32; 3]>,
    /// The level of the leaf each triangle comes from.
    pub levels: Vec<u8>,
    /// The base triangle each triangle descends from.
    pub base: Vec<u32>,
}

/// Leaves per chunk of the parallel pass.
const CHUNK: usize = 1 << 14;

/// One chunk of leaves, in terms of the hierarchy's vertex ids: the vertices in the order
/// the leaves name them (corners, then hanging vertices), and the triangles.
#[derive(Default)]
struct Chunk {
    named: Vec<u32>,
    triangles: Vec<[u32; 3]>,
    levels: Vec<u8>,
    base: Vec<u32>,
    leaves: Vec<u32>,
}

impl Tessellation {
    /// The tessellation of `h`'s leaves, in leaf order; vertices are numbered in the order
    /// the leaves first name them. The leaves are triangulated in parallel chunks, the
    /// numbering is one pass in order, so the result does not depend on the threads.
    pub fn of(h: &Hierarchy) -> Self {
        Self::build(h, false).0
    }

    /// [`Tessellation::of`] with, per triangle, the hierarchy id of the leaf it comes from.
    pub fn with_leaves(h: &Hierarchy) -> (Self, Vec<u32>) {
        Self::build(h, true)
    }

    /// The tessellation and, if `keep_leaves` (else an empty list), each triangle's leaf.
    fn build(h: &Hierarchy, keep_leaves: bool) -> (Self, Vec<u32>) {
        let chunks: Vec<Chunk> = h
            .tris
            .par_chunks(CHUNK)
            .enumerate()
            .map(|(k, tris)| triangulate(h, k * CHUNK, tris, keep_leaves))
            .collect();
        let (order, number) = number_vertices(h, &chunks);
        let (positions, normals) = order
            .par_iter()
            .map(|&v| {
                let v = &h.vertices[v as usize];
                (v.limit, v.normal)
            })
            .unzip();
        let mut out = Tessellation {
            positions,
            normals,
            ..Tessellation::default()
        };
        // Per output vertex, its identity if it has sides (NONE otherwise), where any has.
        let identity: Vec<u32> = if h.has_sides() {
            order
                .par_iter()
                .map(|&v| if h.sides.contains_key(&v) { v } else { NONE })
                .collect()
        } else {
            Vec::new()
        };
        drop(order);
        // The chunks' lists, concatenated in parallel into lists allocated zeroed (their
        // pages are touched as they are written, each chunk freed once copied), the
        // triangles renumbered on the way.
        let lens: Vec<usize> = chunks.iter().map(|c| c.triangles.len()).collect();
        let total = lens.iter().sum();
        out.triangles = vec![[0; 3]; total];
        out.levels = vec![0; total];
        out.base = vec![0; total];
        // The render asks for no leaves: their lists would be 8 bytes a triangle of fresh
        // pages.
        let leaf_lens = if keep_leaves {
            lens.clone()
        } else {
            vec![0; lens.len()]
        };
        let mut leaves = vec![0; leaf_lens.iter().sum()];
        let parts: Vec<_> = parts_of(&mut out.triangles, &lens)
            .zip(parts_of(&mut out.levels, &lens))
            .zip(parts_of(&mut out.base, &lens))
            .zip(parts_of(&mut leaves, &leaf_lens))
            .collect();
        chunks
            .into_par_iter()
            .zip(parts)
            .for_each(|(chunk, (((tris, levels), base), leaves))| {
                for (t, c) in tris.iter_mut().zip(&chunk.triangles) {
                    *t = c.map(|v| number[v as usize].load(Ordering::Relaxed));
                }
                levels.copy_from_slice(&chunk.levels);
                base.copy_from_slice(&chunk.base);
                leaves.copy_from_slice(&chunk.leaves);
            });
        if h.scheme == Scheme::Butterfly {
            out.normals = gouraud_normals_of(&out.positions, &out.triangles);
        }
        if h.has_sides() {
            out.normal_indices = side_normal_indices(h, &mut out, &identity);
        }
        (out, leaves)
    }

    /// The normals of triangle `t`'s corners.
    pub fn corner_normals(&self, t: usize) -> [DVec3; 3] {
        let n = self.normal_indices.get(t).unwrap_or(&self.triangles[t]);
        n.map(|i| self.normals[i as usize])
    }

    /// Edges used by other than exactly two triangles, and edges used twice in the same
    /// direction (for watertightness checks): `(bad edges, misoriented edges)`.
    pub fn edge_defects(&self) -> (usize, usize) {
        let mut edges: Vec<(u32, u32, bool)> = Vec::with_capacity(3 * self.triangles.len());
        for t in &self.triangles {
            for i in 0..3 {
                let (a, b) = (t[i], t[(i + 1) % 3]);
                edges.push((a.min(b), a.max(b), a < b));
            }
        }
        edges.sort_unstable();
        let (mut bad, mut misoriented) = (0, 0);
        let mut i = 0;
        while i < edges.len() {
            let mut j = i;
            while j < edges.len() && (edges[j].0, edges[j].1) == (edges[i].0, edges[i].1) {
                j += 1;
            }
            if j - i != 2 {
                bad += 1;
            } else if edges[i].2 == edges[i + 1].2 {
                misoriented += 1;
            }
            i = j;
        }
        (bad, misoriented)
    }
}

/// Numbers the vertices `chunks` name in the order they are first named (chunk by chunk,
/// each in its order): returns the vertex ids in number order and, per vertex id, its
/// number. On one thread in one pass; on more, in parallel with the numbers that pass
/// gives: each vertex goes to the first chunk that names it (an atomic minimum), each chunk
/// lists the vertices it is first to name, and a prefix sum over the chunks places each
/// list. (The parallel way reads the names three times, and on one thread is slower.)
fn number_vertices(h: &Hierarchy, chunks: &[Chunk]) -> (Vec<u32>, Vec<AtomicU32>) {
    // Per vertex: its number; in the parallel way, first the first chunk naming it, then
    // (once that chunk has listed it) the chunk's mark.
    let slot: Vec<AtomicU32> = (0..h.vertices.len())
        .into_par_iter()
        .map(|_| AtomicU32::new(NONE))
        .collect();
    if rayon::current_num_threads() == 1 {
        let mut order = Vec::new();
        for &v in chunks.iter().flat_map(|c| &c.named) {
            let s = &slot[v as usize];
            if s.load(Ordering::Relaxed) == NONE {
                s.store(order.len() as u32, Ordering::Relaxed);
                order.push(v);
            }
        }
        return (order, slot);
    }
    chunks.par_iter().enumerate().for_each(|(k, c)| {
        let k = k as u32;
        for &v in &c.named {
            // Most names are not a vertex's first: a load tells, without a locked write.
            let s = &slot[v as usize];
            if s.load(Ordering::Relaxed) > k {
                s.fetch_min(k, Ordering::Relaxed);
            }
        }
    });
    // A chunk marks what it lists, so a vertex it names twice is listed once; no other
    // chunk takes a vertex it is first to name for its own.
    const LISTED: u32 = 1 << 31;
    assert!(
        chunks.len() < LISTED as usize,
        "chunk ids fit below the mark"
    );
    let firsts: Vec<Vec<u32>> = chunks
        .par_iter()
        .enumerate()
        .map(|(k, c)| {
            let k = k as u32;
            let mut list = Vec::new();
            for &v in &c.named {
                if slot[v as usize].load(Ordering::Relaxed) == k {
                    slot[v as usize].store(k | LISTED, Ordering::Relaxed);
                    list.push(v);
                }
            }
            list
        })
        .collect();
    let mut offsets = Vec::with_capacity(firsts.len());
    let mut next = 0u32;
    for list in &firsts {
        offsets.push(next);
        next += list.len() as u32;
    }
    firsts.par_iter().zip(&offsets).for_each(|(list, &o)| {
        for (i, &v) in list.iter().enumerate() {
            slot[v as usize].store(o + i as u32, Ordering::Relaxed);
        }
    });
    (firsts.concat(), slot)
}

/// `list` cut into consecutive parts of lengths `lens` (which sum to its length).
fn parts_of<'a, T>(mut list: &'a mut [T], lens: &[usize]) -> impl Iterator<Item = &'a mut [T]> {
    lens.iter().map(move |&n| {
        let (part, rest) = std::mem::take(&mut list).split_at_mut(n);
        list = rest;
        part
    })
}

/// [`Tessellation::normal_indices`] of `t`'s triangles (`identity`: per vertex, its vertex
/// identity if it has sides, else `NONE`; `t.base` the base triangle of each triangle),
/// appending each side normal they use to `t.normals` once: Loop's limit normal of the side
/// ([`Hierarchy::sides`]), or for the butterfly the area-weighted normal of the side's
/// triangles at the vertex (Gouraud's, one side at a time).
fn side_normal_indices(h: &Hierarchy, t: &mut Tessellation, identity: &[u32]) -> Vec<[u32; 3]> {
    let mut slot: FxHashMap<(u32, u8), u32> = FxHashMap::default();
    let first = t.normals.len();
    let mut out = Vec::with_capacity(t.triangles.len());
    for (k, tri) in t.triangles.iter().enumerate() {
        let mut corners = *tri;
        for (i, &v) in tri.iter().enumerate() {
            let id = identity[v as usize];
            let Some(sides) = (id != NONE).then(|| h.sides(id)).flatten() else {
                continue;
            };
            let Some(side) = sides.side_of(t.base[k]) else {
                continue;
            };
            let n = *slot.entry((id, side)).or_insert_with(|| {
                t.normals.push(match h.scheme {
                    Scheme::Loop => sides.normals[usize::from(side)],
                    Scheme::Butterfly => DVec3::ZERO,
                });
                (t.normals.len() - 1) as u32
            });
            if h.scheme == Scheme::Butterfly {
                let [a, b, c] = tri.map(|v| t.positions[v as usize]);
                t.normals[n as usize] += (b - a).cross(c - a);
            }
            corners[i] = n;
        }
        out.push(corners);
    }
    if h.scheme == Scheme::Butterfly {
        for n in &mut t.normals[first..] {
            *n = n.normalize_or_zero();
        }
    }
    out
}

/// The triangles of the leaves among `tris` (triangles `first..` of `h`), through the
/// hanging vertices on their edges (1: 2 triangles, 2: 3, 3: 4), in vertex ids; each one's
/// leaf if `keep_leaves`.
fn triangulate(h: &Hierarchy, first: usize, tris: &[Tri], keep_leaves: bool) -> Chunk {
    // Room for what most chunks make, so the lists seldom grow by copying: a leaf names its
    // three corners and its hanging vertices, one triangle more for each (bunny and
    // `default` at 1080p, paper criterion: 3.005 names and 1.005 triangles a leaf).
    let leaves = tris.iter().filter(|t| t.is_leaf()).count();
    let made = leaves + leaves / 8;
    let mut out = Chunk {
        named: Vec::with_capacity(3 * leaves + leaves / 4),
        triangles: Vec::with_capacity(made),
        levels: Vec::with_capacity(made),
        base: Vec::with_capacity(made),
        leaves: Vec::with_capacity(if keep_leaves { made } else { 0 }),
    };
    for (i, tri) in tris.iter().enumerate() {
        if !tri.is_leaf() {
            continue;
        }
        let t = (first + i) as u32;
        let vertex = |lv: u32| h.level_vertices[lv as usize].vertex;
        let c = map3(tri.v, vertex);
        let m: [Option<u32>; 3] = map3([0, 1, 2], |j| h.shared_midpoint(t, j).map(vertex));
        out.named.extend(c);
        out.named.extend(m.iter().flatten());
        let p = |v: u32| h.vertices[v as usize].limit;
        let before = out.triangles.len();
        match m.iter().filter(|x| x.is_some()).count() {
            0 => out.triangles.push(c),
            1 => {
                let j = m.iter().position(Option::is_some).expect("one");
                let mj = m[j].expect("one");
                let (a, b, d) = (c[j], c[(j + 1) % 3], c[(j + 2) % 3]);
                out.triangles.push([a, mj, d]);
                out.triangles.push([mj, b, d]);
            }
            2 => {
                // Edges j and j+1 are split, edge j+2 is not.
                let j = (0..3)
                    .find(|&j| m[j].is_some() && m[(j + 1) % 3].is_some())
                    .expect("two adjacent");
                let (mj, mk) = (m[j].expect("j"), m[(j + 1) % 3].expect("j+1"));
                let (a, b, d) = (c[j], c[(j + 1) % 3], c[(j + 2) % 3]);
                out.triangles.push([mj, b, mk]);
                // The quad (a, mj, mk, d) along its shorter diagonal.
                if (p(a) - p(mk)).length_squared() <= (p(mj) - p(d)).length_squared() {
                    out.triangles.push([a, mj, mk]);
                    out.triangles.push([a, mk, d]);
                } else {
                    out.triangles.push([a, mj, d]);
                    out.triangles.push([mj, mk, d]);
                }
            }
            _ => {
                let [ab, bc, ca] = m.map(|x| x.expect("three"));
                let [a, b, d] = c;
                out.triangles
                    .extend([[a, ab, ca], [ab, b, bc], [ca, bc, d], [ab, bc, ca]]);
            }
        }
        let added = out.triangles.len() - before;
        out.levels.extend(std::iter::repeat_n(tri.level, added));
        out.base.extend(std::iter::repeat_n(h.base(t), added));
        if keep_leaves {
            out.leaves.extend(std::iter::repeat_n(t, added));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use subtrace_fixtures as fx;

    use super::*;
    use crate::adaptive::randomly_split_refiner;

    #[test]
    fn the_leaves_of_the_triangles_are_the_leaves_they_come_from() {
        // With the leaves or without, the same tessellation; each triangle's leaf has its
        // level and base triangle, and lies within the triangles' run of that leaf.
        let r = randomly_split_refiner(&fx::perturbed(fx::torus(10, 6), 3, 0.1), 400, 7);
        let h = r.hierarchy();
        let (t, leaves) = Tessellation::with_leaves(h);
        assert_eq!(Tessellation::of(h), t);
        assert_eq!(leaves.len(), t.triangles.len());
        assert!(leaves.is_sorted(), "in leaf order");
        let mut counted = 0;
        for (k, &leaf) in leaves.iter().enumerate() {
            let tri = &h.tris[leaf as usize];
            assert!(tri.is_leaf());
            assert_eq!((t.levels[k], t.base[k]), (tri.level, h.base(leaf)));
            let made = 1
                + (0..3)
                    .filter(|&j| h.shared_midpoint(leaf, j).is_some())
                    .count();
            if k == 0 || leaves[k - 1] != leaf {
                assert_eq!(leaves[k..].iter().take_while(|&&l| l == leaf).count(), made);
                counted += 1;
            }
        }
        assert_eq!(counted, h.leaves().count());
    }

    #[test]
    fn vertices_are_numbered_as_a_serial_pass_first_names_them() {
        // A hierarchy of mixed levels, triangulated in small chunks so that many chunks
        // name the same vertices; on one thread and on two (where the chunks race).
        let r = randomly_split_refiner(&fx::perturbed(fx::torus(10, 6), 3, 0.1), 900, 5);
        let h = r.hierarchy();
        let chunks: Vec<Chunk> = (h.tris.chunks(37).enumerate())
            .map(|(k, tris)| triangulate(h, k * 37, tris, false))
            .collect();
        assert!(chunks.len() > 50, "{} chunks", chunks.len());
        let mut number = vec![NONE; h.vertices.len()];
        let mut order = Vec::new();
        for &v in chunks.iter().flat_map(|c| &c.named) {
            if number[v as usize] == NONE {
                number[v as usize] = order.len() as u32;
                order.push(v);
            }
        }
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let (numbered, numbers) = pool.install(|| number_vertices(h, &chunks));
            assert_eq!(numbered, order, "{threads} threads");
            let numbers: Vec<u32> = numbers.into_iter().map(AtomicU32::into_inner).collect();
            for &v in &order {
                assert_eq!(numbers[v as usize], number[v as usize], "{threads} threads");
            }
        }
    }
}
