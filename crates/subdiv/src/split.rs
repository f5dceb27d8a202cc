//! The split of one leaf, `F` applied to a single triangle whose corner fans are complete at
//! its level: the level-`k + 1` positions of its corners (if not made yet by a neighbour's
//! split) and of its edge points (shared with a split neighbour, or new, with their limit
//! position and normal), its four children in the canonical layout, and their links.

use glam::DVec3;

use crate::fan::{FanVertex, Patch, PatchEdge};
use crate::hierarchy::{Hierarchy, LevelVertex, NONE, Sides, Tri, Vertex};
use crate::limit::NextLevel;
use crate::scheme::Scheme;
use crate::stencil;

/// The hierarchy as it grows: the leaves made since the predicate last saw them, the leaf
/// count, and the triangle budget every split is checked against.
#[derive(Debug)]
pub(crate) struct Growth {
    /// The hierarchy.
    pub(crate) hierarchy: Hierarchy,
    /// Leaves made since the last pass (for the predicate to evaluate next).
    pub(crate) fresh: Vec<u32>,
    /// The number of leaves.
    pub(crate) leaves: usize,
    /// No split may take the leaves beyond this many.
    pub(crate) max_triangles: usize,
    /// The buffers of one split.
    pub(crate) splitter: Splitter,
}

impl Growth {
    /// Every triangle of `hierarchy` is a fresh leaf.
    pub(crate) fn new(hierarchy: Hierarchy, max_triangles: usize) -> Self {
        let n = hierarchy.tris.len();
        Self {
            hierarchy,
            fresh: (0..n as u32).collect(),
            leaves: n,
            max_triangles,
            splitter: Splitter::default(),
        }
    }

    /// Splits leaf `t`, whose fans `self.splitter.patch` holds. Returns `true` (and splits
    /// nothing) if the split would take the leaves beyond `max_triangles`.
    pub(crate) fn split_gathered(&mut self, t: u32) -> bool {
        if self.leaves + 3 > self.max_triangles {
            return true;
        }
        self.splitter.split(&mut self.hierarchy, t);
        let c = self.hierarchy.tris[t as usize].child;
        self.fresh.extend(c..c + 4);
        self.leaves += 3;
        false
    }
}

/// Reusable buffers for splitting: the leaf's corner fans (filled by the caller through
/// [`Patch::gather`]) and the stencils' scratch.
#[derive(Debug, Default)]
pub(crate) struct Splitter {
    /// The corner fans of the leaf to split, and the butterfly masks made so far.
    pub(crate) patch: Patch,
    scratch: Vec<DVec3>,
}

impl Splitter {
    /// The 1-to-4 split of leaf `t`, whose complete fans `self.patch` holds.
    pub(crate) fn split(&mut self, h: &mut Hierarchy, t: u32) {
        let tri = h.tris[t as usize];
        debug_assert!(tri.is_leaf());
        debug_assert!(
            self.patch.fans[0].center == tri.v[0] && self.patch.fans[2].center == tri.v[2]
        );
        let shared: [Option<u32>; 3] = std::array::from_fn(|j| h.shared_midpoint(t, j));
        // Loop: every new point of the split, and the limits of the new edge points, made
        // once from the fans.
        let next = (h.scheme == Scheme::Loop).then(|| {
            let need = shared.map(|m| m.is_none());
            NextLevel::of(h, &tri, &self.patch.fans, need, &mut self.scratch)
        });
        let up = std::array::from_fn(|i| self.corner(h, &tri, i, next.as_ref()));
        let mid = std::array::from_fn(|j| match shared[j] {
            Some(m) => m,
            None => self.edge(h, &tri, j, next.as_ref()),
        });
        let first = h.tris.len() as u32;
        let child = |v: [u32; 3]| Tri {
            v,
            nbr: [NONE; 3],
            child: NONE,
            parent: t,
            base: tri.base,
            level: tri.level + 1,
            boundary: 0,
            crease: 0,
            marked: false,
        };
        let [a, b, c] = up;
        let [ab, bc, ca] = mid;
        h.tris.extend([
            child([a, ab, ca]),
            child([ab, b, bc]),
            child([ca, bc, c]),
            child([ab, bc, ca]),
        ]);
        h.tris[t as usize].child = first;
        h.link_children(t);
    }

    /// The level vertex one level finer of corner `i` of `tri`: its vertex point (from
    /// `next` for Loop), made now unless a neighbour's split made it.
    fn corner(&mut self, h: &mut Hierarchy, tri: &Tri, i: usize, next: Option<&NextLevel>) -> u32 {
        let lv = tri.v[i];
        if let Some(u) = h.up(lv) {
            return u;
        }
        let pos = match next {
            Some(n) => n.corners[i],
            None => {
                let fan = &self.patch.fans[i];
                stencil::vertex_point(h.scheme, &FanVertex { h, fan }, &mut self.scratch)
            }
        };
        let vertex = h.level_vertices[lv as usize].vertex;
        let id = h.level_vertices.len() as u32;
        h.level_vertices.push(LevelVertex {
            pos,
            vertex,
            up: NONE,
        });
        h.level_vertices[lv as usize].up = id;
        id
    }

    /// The new edge point of edge `j` of leaf `tri` (no split neighbour made it), with its
    /// limit position and normal (from `next` for Loop, with its sides' normals on a tagged
    /// crease).
    fn edge(&mut self, h: &mut Hierarchy, tri: &Tri, j: usize, next: Option<&NextLevel>) -> u32 {
        let vertex = h.vertices.len() as u32;
        // On a tagged crease inside the mesh, the edge point has a side in each base
        // triangle beside it.
        let other_base = (tri.crease & (1 << j) != 0 && !tri.is_boundary(j))
            .then(|| tri.neighbour(j))
            .flatten()
            .map(|(n, _)| h.tris[n as usize].base);
        let (pos, limit, normal) = match next {
            Some(n) => {
                let (limit, normal) = n.limits[j].expect("the limits of every new edge point");
                (n.edges[j], limit, normal)
            }
            None => {
                let Patch { fans, masks, .. } = &mut self.patch;
                let pos = stencil::edge_point(h.scheme, &PatchEdge::new(h, tri, fans, j), masks);
                // The butterfly interpolates; its normals come from the tessellation.
                (pos, pos, DVec3::ZERO)
            }
        };
        if let Some(other) = other_base {
            // Loop's sides' normals; the butterfly's tessellation averages each side's faces.
            let normals = next
                .and_then(|n| n.sides[j])
                .map_or_else(Vec::new, Vec::from);
            let of_base = vec![(tri.base, 0), (other, 1)];
            h.sides.insert(vertex, Sides { of_base, normals });
        }
        h.vertices.push(Vertex {
            level: tri.level + 1,
            limit,
            normal,
        });
        let id = h.level_vertices.len() as u32;
        h.level_vertices.push(LevelVertex {
            pos,
            vertex,
            up: NONE,
        });
        id
    }
}
