//! The watertight tessellation of the hierarchy's leaves: corners at their limit positions
//! (one position per vertex, whatever level uses it), one normal per vertex, and every leaf
//! with a finer edge neighbour triangulated through the hanging vertices on its edges
//! (1 hanging vertex: 2 triangles, 2: 3, 3: 4). Each output triangle knows its level and
//! its base triangle. `subtrace_mesh::io::write_tessellation` writes one (its levels and base
//! triangles as face properties).

use glam::DVec3;

use rayon::prelude::*;
use rustc_hash::FxHashMap;

use crate::hierarchy::{Hierarchy, NONE, Tri};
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
        Self::with_leaves(h).0
    }

    /// [`Tessellation::of`] with, per triangle, the hierarchy id of the leaf it comes from.
    pub fn with_leaves(h: &Hierarchy) -> (Self, Vec<u32>) {
        let chunks: Vec<Chunk> = h
            .tris
            .par_chunks(CHUNK)
            .enumerate()
            .map(|(k, tris)| triangulate(h, k * CHUNK, tris))
            .collect();
        let mut out = Tessellation::default();
        let mut index = vec![NONE; h.vertices.len()];
        // Per output vertex, its identity if it has sides (NONE otherwise), where any has.
        let mut sided = Vec::new();
        if h.has_sides() {
            sided.resize(h.vertices.len(), false);
            for &v in h.sides.keys() {
                sided[v as usize] = true;
            }
        }
        let mut identity = Vec::new();
        for chunk in &chunks {
            for &v in &chunk.named {
                if index[v as usize] == NONE {
                    index[v as usize] = out.positions.len() as u32;
                    out.positions.push(h.vertices[v as usize].limit);
                    out.normals.push(h.vertices[v as usize].normal);
                    if !sided.is_empty() {
                        identity.push(if sided[v as usize] { v } else { NONE });
                    }
                }
            }
        }
        let total: usize = chunks.iter().map(|c| c.triangles.len()).sum();
        out.triangles.reserve_exact(total);
        out.levels.reserve_exact(total);
        out.base.reserve_exact(total);
        let mut leaves = Vec::with_capacity(total);
        for chunk in chunks {
            leaves.extend(chunk.leaves);
            out.triangles
                .extend(chunk.triangles.iter().map(|t| t.map(|v| index[v as usize])));
            out.levels.extend(chunk.levels);
            out.base.extend(chunk.base);
        }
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
/// hanging vertices on their edges (1: 2 triangles, 2: 3, 3: 4), in vertex ids.
fn triangulate(h: &Hierarchy, first: usize, tris: &[Tri]) -> Chunk {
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
        leaves: Vec::with_capacity(made),
    };
    for (i, tri) in tris.iter().enumerate() {
        if !tri.is_leaf() {
            continue;
        }
        let t = (first + i) as u32;
        let vertex = |lv: u32| h.level_vertices[lv as usize].vertex;
        let c = tri.v.map(vertex);
        let m: [Option<u32>; 3] = [0, 1, 2].map(|j| h.shared_midpoint(t, j).map(vertex));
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
        out.leaves.extend(std::iter::repeat_n(t, added));
    }
    out
}
