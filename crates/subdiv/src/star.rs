//! The half-edge side of [`crate::neighbourhood`]: a vertex's star gathered from a
//! half-edge mesh (its ring in order, the edges to it, its [`VertexNeighbourhood`]), and the
//! mesh's vertices and edges as the neighbourhoods the stencils read. This is where mesh
//! meets mask.

use subtrace_mesh::{EdgeId, HalfEdgeId, HalfEdgeMesh, VertexId};

use crate::attribute::Attribute;
use crate::creases::Creases;
use crate::neighbourhood::{EdgeNeighbours, EdgeRings, VertexNeighbours};
use crate::scheme::VertexNeighbourhood;

/// Reusable buffers for one vertex's ring and ring edges.
#[derive(Clone, Debug, Default)]
pub struct Star {
    /// Neighbours counter-clockwise (open ring on the boundary: boundary neighbours first
    /// and last).
    pub ring: Vec<VertexId>,
    /// The edge from the vertex to each ring neighbour.
    pub edges: Vec<EdgeId>,
    /// Ring positions whose edge is a crease.
    pub creases: Vec<usize>,
    /// Whether the vertex is on the boundary.
    pub boundary: bool,
    /// Whether a boundary vertex of valence 2 counts as a corner.
    pub sharp_boundary_corners: bool,
}

impl Star {
    /// Gathers the star of `v`.
    pub fn gather(&mut self, mesh: &HalfEdgeMesh, creases: &Creases, v: VertexId) {
        self.ring.clear();
        self.edges.clear();
        self.creases.clear();
        self.boundary = mesh.is_boundary_vertex(v);
        self.sharp_boundary_corners = creases.sharp_boundary_corners();
        let mut last = None;
        for h in mesh.outgoing_ccw(v) {
            self.ring.push(mesh.dest(h));
            self.edges.push(mesh.edge(h));
            last = Some(h);
        }
        if self.boundary
            && let Some(h) = last
        {
            let incoming = mesh.prev(h);
            self.ring.push(mesh.origin(incoming));
            self.edges.push(mesh.edge(incoming));
        }
        for (j, &e) in self.edges.iter().enumerate() {
            if creases.is_crease(mesh, e) {
                self.creases.push(j);
            }
        }
    }

    /// The neighbourhood description of the gathered vertex.
    pub fn neighbourhood(&self) -> VertexNeighbourhood {
        VertexNeighbourhood::classify(
            self.ring.len(),
            self.boundary,
            &self.creases,
            self.sharp_boundary_corners,
        )
    }
}

/// A smooth interior vertex of a mesh with no tagged edge: its ring read straight from the
/// half-edges, without gathering (the fast path of uniform refinement).
#[derive(Clone, Copy, Debug)]
pub struct SmoothVertex<'a, A> {
    /// The mesh.
    pub mesh: &'a HalfEdgeMesh,
    /// The vertex (interior).
    pub v: VertexId,
    /// One value per mesh vertex.
    pub values: &'a [A],
}

impl<A: Attribute> VertexNeighbours<A> for SmoothVertex<'_, A> {
    fn description(&self) -> VertexNeighbourhood {
        VertexNeighbourhood::smooth(self.mesh.valence(self.v))
    }
    fn is_smooth_interior(&self) -> bool {
        true
    }
    fn centre(&self) -> A {
        self.values[self.v.idx()]
    }
    fn ring(&self) -> impl Iterator<Item = A> {
        self.mesh
            .outgoing_ccw(self.v)
            .map(|h| self.values[self.mesh.dest(h).idx()])
    }
}

/// A vertex with its gathered [`Star`].
#[derive(Clone, Copy, Debug)]
pub struct StarVertex<'a, A> {
    /// The star of `v`.
    pub star: &'a Star,
    /// The vertex.
    pub v: VertexId,
    /// One value per mesh vertex.
    pub values: &'a [A],
}

impl<A: Attribute> VertexNeighbours<A> for StarVertex<'_, A> {
    fn description(&self) -> VertexNeighbourhood {
        self.star.neighbourhood()
    }
    fn dart(&self) -> Option<usize> {
        match self.star.creases.as_slice() {
            [j] if !self.star.boundary => Some(*j),
            _ => None,
        }
    }
    fn centre(&self) -> A {
        self.values[self.v.idx()]
    }
    fn ring(&self) -> impl Iterator<Item = A> {
        self.star.ring.iter().map(|r| self.values[r.idx()])
    }
}

/// An edge of a mesh, from its representative half-edge `h` (`a → b`).
#[derive(Clone, Copy, Debug)]
pub struct MeshEdge<'a, A> {
    /// The mesh.
    pub mesh: &'a HalfEdgeMesh,
    /// The tagged creases of the mesh.
    pub creases: &'a Creases,
    /// The half-edge from `a` to `b`.
    pub h: HalfEdgeId,
    /// One value per mesh vertex.
    pub values: &'a [A],
    /// The description of every mesh vertex, if made beforehand (butterfly); otherwise the
    /// ends' stars are gathered when asked.
    pub descriptions: Option<&'a [VertexNeighbourhood]>,
}

impl<A: Attribute> MeshEdge<'_, A> {
    fn ends_ids(&self) -> (VertexId, VertexId) {
        (self.mesh.origin(self.h), self.mesh.dest(self.h))
    }

    fn description_of(&self, v: VertexId) -> VertexNeighbourhood {
        match self.descriptions {
            Some(d) => d[v.idx()],
            None => {
                let mut star = Star::default();
                star.gather(self.mesh, self.creases, v);
                star.neighbourhood()
            }
        }
    }

    /// `v`'s other crease neighbour than `other`, if the crease curve continues through `v`.
    fn continuation(&self, v: VertexId, other: VertexId) -> Option<A> {
        let mut star = Star::default();
        star.gather(self.mesh, self.creases, v);
        self.description_of(v)
            .kind
            .other_crease_neighbour(&star.ring, other)
            .map(|o| self.values[o.idx()])
    }
}

impl<A: Attribute> EdgeNeighbours<A> for MeshEdge<'_, A> {
    fn is_crease(&self) -> bool {
        self.creases.is_crease(self.mesh, self.mesh.edge(self.h))
    }
    fn ends(&self) -> (A, A) {
        let (a, b) = self.ends_ids();
        (self.values[a.idx()], self.values[b.idx()])
    }
    fn opposite(&self) -> Option<(A, A)> {
        let t = self.mesh.twin(self.h)?;
        let c = self.mesh.origin(self.mesh.prev(self.h));
        let d = self.mesh.origin(self.mesh.prev(t));
        Some((self.values[c.idx()], self.values[d.idx()]))
    }
}

impl<A: Attribute> EdgeRings<A> for MeshEdge<'_, A> {
    fn end_descriptions(&self) -> (VertexNeighbourhood, VertexNeighbourhood) {
        let (a, b) = self.ends_ids();
        (self.description_of(a), self.description_of(b))
    }
    fn a_ring(&self) -> impl Iterator<Item = A> {
        self.mesh
            .outgoing_ccw_from(self.h)
            .map(|g| self.values[self.mesh.dest(g).idx()])
    }
    fn b_ring(&self) -> impl Iterator<Item = A> {
        let t = self.mesh.twin(self.h);
        t.into_iter()
            .flat_map(|t| self.mesh.outgoing_ccw_from(t))
            .map(|g| self.values[self.mesh.dest(g).idx()])
    }
    fn outer(&self) -> (Option<A>, Option<A>) {
        let (a, b) = self.ends_ids();
        (self.continuation(a, b), self.continuation(b, a))
    }
}
