//! A vertex's star gathered from a half-edge mesh: its ring in order and the edges to it,
//! and the [`VertexNeighbourhood`] the masks take. This is where mesh meets mask.

use subtrace_mesh::{EdgeId, HalfEdgeMesh, VertexId};

use crate::attribute::Attribute;

use crate::creases::Creases;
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

/// The sum of the values of `v`'s ring neighbours and their number, without gathering the
/// ring: the fast path of smooth interior vertices.
#[inline]
pub fn ring_sum<A: Attribute>(mesh: &HalfEdgeMesh, v: VertexId, values: &[A]) -> (A, usize) {
    let mut sum = A::zero();
    let mut n = 0usize;
    for h in mesh.outgoing_ccw(v) {
        sum = sum.add_scaled(values[mesh.dest(h).idx()], 1.0);
        n += 1;
    }
    (sum, n)
}

/// A per-valence weight, computed once per valence seen (Loop's `beta`, `chi`).
#[derive(Debug)]
pub struct ValenceTable {
    weights: Vec<f64>,
    weight: fn(usize) -> f64,
}

impl ValenceTable {
    /// A table of `weight(n)`.
    pub fn new(weight: fn(usize) -> f64) -> Self {
        Self {
            weights: Vec::new(),
            weight,
        }
    }

    /// `weight(n)`.
    #[inline]
    pub fn get(&mut self, n: usize) -> f64 {
        if n >= self.weights.len() {
            let f = self.weight;
            self.weights.extend((self.weights.len()..=n).map(f));
        }
        self.weights[n]
    }
}
