//! The watertight tessellation of the hierarchy's leaves: corners at their limit positions
//! (one position per vertex, whatever level uses it), one normal per vertex, and every leaf
//! with a finer edge neighbour triangulated through the hanging vertices on its edges
//! (1 hanging vertex: 2 triangles, 2: 3, 3: 4). Each output triangle knows its level and
//! its base triangle. `subtrace_mesh::io::write_tessellation` writes one (its levels and base
//! triangles as face properties).

use glam::DVec3;

use rayon::prelude::*;
use rustc_hash::FxHashMap;

use crate::hierarchy::{Hierarchy, Tri, map3};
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

/// Where one chunk of leaves writes its triangles: its parts of the tessellation's lists,
/// and how many it has written.
struct Part<'a> {
    triangles: &'a mut [[u32; 3]],
    levels: &'a mut [u8],
    base: &'a mut [u32],
    /// Empty unless the leaves are kept.
    leaves: &'a mut [u32],
    written: usize,
}

impl Part<'_> {
    /// Writes triangle `tri` of leaf `leaf` (of level `level`, base triangle `base`).
    fn push(&mut self, tri: [u32; 3], level: u8, base: u32, leaf: u32) {
        let k = self.written;
        self.triangles[k] = tri;
        self.levels[k] = level;
        self.base[k] = base;
        if let Some(l) = self.leaves.get_mut(k) {
            *l = leaf;
        }
        self.written += 1;
    }
}

impl Tessellation {
    /// The tessellation of `h`'s leaves, in leaf order. Its vertices are the hierarchy's
    /// vertex identities, in their order (vertex `v` is [`Hierarchy::vertex`]`(v)`): every
    /// identity is a corner of some leaf, since a vertex stays a corner of its triangles'
    /// children. The leaves are triangulated in parallel chunks, so the result does not
    /// depend on the threads.
    pub fn of(h: &Hierarchy) -> Self {
        let (positions, normals) = (h.vertices.limit.clone(), h.vertices.normal.clone());
        Self::build(h, false, positions, normals).0
    }

    /// [`Tessellation::of`] with, per triangle, the hierarchy id of the leaf it comes from.
    pub fn with_leaves(h: &Hierarchy) -> (Self, Vec<u32>) {
        let (positions, normals) = (h.vertices.limit.clone(), h.vertices.normal.clone());
        Self::build(h, true, positions, normals)
    }

    /// [`Tessellation::of`], taking the hierarchy's limit positions and normals for its own
    /// instead of copying them; the hierarchy is left without them (to be dropped).
    pub(crate) fn taking(h: &mut Hierarchy) -> Self {
        let positions = std::mem::take(&mut h.vertices.limit);
        let normals = std::mem::take(&mut h.vertices.normal);
        Self::build(h, false, positions, normals).0
    }

    /// The tessellation of `h` with the identities' `positions` and `normals` and, if
    /// `keep_leaves` (else an empty list), each triangle's leaf. Reads no limit position or
    /// normal of `h`'s.
    fn build(
        h: &Hierarchy,
        keep_leaves: bool,
        positions: Vec<DVec3>,
        normals: Vec<DVec3>,
    ) -> (Self, Vec<u32>) {
        // The identities in their order, not in the order the leaves name them (the bunny
        // at 1080p, paper criterion, one thread, two runs: numbering the vertices in that
        // order and gathering them took 0.82–1.06 s of a 2.61–2.79 s tessellation).
        let mut out = Tessellation {
            positions,
            normals,
            ..Tessellation::default()
        };
        // Each chunk of leaves counts its triangles, then writes them in place into lists
        // allocated zeroed (their pages are touched as they are written): no list per
        // chunk to be copied.
        // The count also notes each leaf's edges with a hanging vertex, so that the writing
        // reads the neighbours again only across those (most leaves have none).
        let (lens, hanging): (Vec<usize>, Vec<Vec<u8>>) = h
            .tris
            .par_chunks(CHUNK)
            .enumerate()
            .map(|(k, tris)| triangles_made(h, k * CHUNK, tris))
            .unzip();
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
        let parts: Vec<Part> = parts_of(&mut out.triangles, &lens)
            .zip(parts_of(&mut out.levels, &lens))
            .zip(parts_of(&mut out.base, &lens))
            .zip(parts_of(&mut leaves, &leaf_lens))
            .map(|(((triangles, levels), base), leaves)| Part {
                triangles,
                levels,
                base,
                leaves,
                written: 0,
            })
            .collect();
        let positions_of = &out.positions;
        h.tris
            .par_chunks(CHUNK)
            .zip(parts)
            .zip(hanging)
            .enumerate()
            .for_each(|(k, ((tris, mut part), hanging))| {
                triangulate(h, positions_of, k * CHUNK, tris, &hanging, &mut part);
                assert_eq!(part.written, part.triangles.len(), "the triangles counted");
            });
        if h.scheme == Scheme::Butterfly {
            out.normals = gouraud_normals_of(&out.positions, &out.triangles);
        }
        if h.has_sides() {
            out.normal_indices = side_normal_indices(h, &mut out);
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

/// `list` cut into consecutive parts of lengths `lens` (which sum to its length).
fn parts_of<'a, T>(mut list: &'a mut [T], lens: &[usize]) -> impl Iterator<Item = &'a mut [T]> {
    lens.iter().map(move |&n| {
        let (part, rest) = std::mem::take(&mut list).split_at_mut(n);
        list = rest;
        part
    })
}

/// [`Tessellation::normal_indices`] of `t`'s triangles (`t.base` the base triangle of each
/// triangle), appending each side normal they use to `t.normals` once: Loop's limit normal
/// of the side ([`Hierarchy::sides`]), or for the butterfly the area-weighted normal of the
/// side's triangles at the vertex (Gouraud's, one side at a time).
fn side_normal_indices(h: &Hierarchy, t: &mut Tessellation) -> Vec<[u32; 3]> {
    let mut slot: FxHashMap<(u32, u8), u32> = FxHashMap::default();
    let first = t.normals.len();
    let mut out = Vec::with_capacity(t.triangles.len());
    for (k, tri) in t.triangles.iter().enumerate() {
        let mut corners = *tri;
        for (i, &v) in tri.iter().enumerate() {
            let Some(sides) = h.sides(v) else {
                continue;
            };
            let Some(side) = sides.side_of(t.base[k]) else {
                continue;
            };
            let n = *slot.entry((v, side)).or_insert_with(|| {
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

/// How many triangles the leaves among `tris` (triangles `first..` of `h`) make: one each,
/// and one more for each hanging vertex on their edges; and per triangle of `tris`, the
/// edges (bit `j` for edge `j`) with a hanging vertex (0 for a triangle that is no leaf).
fn triangles_made(h: &Hierarchy, first: usize, tris: &[Tri]) -> (usize, Vec<u8>) {
    let mut made = 0;
    let hanging = tris
        .iter()
        .enumerate()
        .map(|(i, tri)| {
            if !tri.is_leaf() {
                return 0;
            }
            let t = (first + i) as u32;
            let bits = (0..3)
                .filter(|&j| h.has_shared_midpoint(t, j))
                .fold(0u8, |b, j| b | 1 << j);
            made += 1 + bits.count_ones() as usize;
            bits
        })
        .collect();
    (made, hanging)
}

/// The triangles of the leaves among `tris` (triangles `first..` of `h`), through the
/// hanging vertices on their edges (1: 2 triangles, 2: 3, 3: 4), in vertex ids, written to
/// `out` with their leaves' levels, base triangles and ids (`positions`: the identities';
/// `hanging`: each triangle's edges with a hanging vertex, from [`triangles_made`]).
fn triangulate(
    h: &Hierarchy,
    positions: &[DVec3],
    first: usize,
    tris: &[Tri],
    hanging: &[u8],
    out: &mut Part,
) {
    for (i, (tri, &bits)) in tris.iter().zip(hanging).enumerate() {
        if !tri.is_leaf() {
            continue;
        }
        let t = (first + i) as u32;
        let (level, base) = (tri.level, h.base(t));
        let mut push = |corners: [u32; 3]| out.push(corners, level, base, t);
        let vertex = |lv: u32| h.level_vertices[lv as usize].vertex;
        let c = map3(tri.v, vertex);
        let m: [Option<u32>; 3] = map3([0, 1, 2], |j| {
            if bits & 1 << j == 0 {
                return None;
            }
            h.shared_midpoint(t, j).map(vertex)
        });
        let p = |v: u32| positions[v as usize];
        match m.iter().filter(|x| x.is_some()).count() {
            0 => push(c),
            1 => {
                let j = m.iter().position(Option::is_some).expect("one");
                let mj = m[j].expect("one");
                let (a, b, d) = (c[j], c[(j + 1) % 3], c[(j + 2) % 3]);
                push([a, mj, d]);
                push([mj, b, d]);
            }
            2 => {
                // Edges j and j+1 are split, edge j+2 is not.
                let j = (0..3)
                    .find(|&j| m[j].is_some() && m[(j + 1) % 3].is_some())
                    .expect("two adjacent");
                let (mj, mk) = (m[j].expect("j"), m[(j + 1) % 3].expect("j+1"));
                let (a, b, d) = (c[j], c[(j + 1) % 3], c[(j + 2) % 3]);
                push([mj, b, mk]);
                // The quad (a, mj, mk, d) along its shorter diagonal.
                if (p(a) - p(mk)).length_squared() <= (p(mj) - p(d)).length_squared() {
                    push([a, mj, mk]);
                    push([a, mk, d]);
                } else {
                    push([a, mj, d]);
                    push([mj, mk, d]);
                }
            }
            _ => {
                let [ab, bc, ca] = m.map(|x| x.expect("three"));
                let [a, b, d] = c;
                for corners in [[a, ab, ca], [ab, b, bc], [ca, bc, d], [ab, bc, ca]] {
                    push(corners);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use subtrace_fixtures as fx;

    use subtrace_mesh::HalfEdgeMesh;

    use super::*;
    use crate::Creases;
    use crate::adaptive::{randomly_split_refiner, randomly_split_refiner_with};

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
    fn the_vertices_are_the_hierarchys_identities_each_named_by_a_triangle() {
        // Hierarchies of mixed levels, closed, open (a vertex on the boundary, and one of a
        // corner, stay corners of leaves too) and with tagged creases (side normals), on
        // one thread and on two, and with the positions and normals taken.
        let creased = |m: &HalfEdgeMesh| Creases::by_dihedral_angle(m, 40.0);
        for (soup, splits, closed, creases) in [
            (fx::perturbed(fx::torus(10, 6), 3, 0.1), 900, true, None),
            (fx::perturbed(fx::grid(6, 5), 4, 0.1), 300, false, None),
            (fx::perturbed(fx::cube(), 3, 0.02), 200, true, Some(creased)),
        ] {
            let r = match creases {
                None => randomly_split_refiner(&soup, splits, 5),
                Some(c) => randomly_split_refiner_with(&soup, c, splits, 5),
            };
            let h = r.hierarchy();
            assert_eq!(h.has_sides(), creases.is_some());
            let t = Tessellation::of(h);
            assert_eq!(t.positions.len(), h.num_vertices());
            for (v, (&p, &n)) in t.positions.iter().zip(&t.normals).enumerate() {
                let id = h.vertex(v as u32).expect("an identity");
                assert_eq!((p, n), (id.limit(), id.normal()));
            }
            let mut named = vec![false; h.num_vertices()];
            for &v in t.triangles.iter().flatten() {
                named[v as usize] = true;
            }
            let unnamed = named.iter().filter(|&&n| !n).count();
            assert_eq!(unnamed, 0, "vertices no triangle names");
            if closed {
                assert_eq!(t.edge_defects(), (0, 0), "watertight");
            }
            let two = rayon::ThreadPoolBuilder::new()
                .num_threads(2)
                .build()
                .unwrap();
            assert_eq!(two.install(|| Tessellation::of(h)), t, "two threads");
            assert_eq!(Tessellation::taking(&mut h.clone()), t, "taken");
            assert_eq!(r.into_tessellation(), t, "the refiner given up");
        }
    }
}
