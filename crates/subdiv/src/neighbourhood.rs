//! How masks read a neighbourhood, whatever topology holds it: the two traits between the
//! scheme rules of [`crate::scheme`] and the topologies that store the points, a half-edge
//! mesh (`star.rs`) and the adaptive hierarchy's fans (`fan.rs`). The masks
//! are applied once, in [`crate::stencil`], over these traits, so uniform and adaptive
//! refinement run the same code (as OpenSubdiv keeps its `sdc` rules apart from its `vtr`
//! topology).

use crate::attribute::Attribute;
use crate::scheme::VertexNeighbourhood;

/// A vertex and its 1-ring, as a vertex mask reads them.
pub trait VertexNeighbours<A: Attribute> {
    /// Valence, boundary and crease classification of the vertex.
    fn description(&self) -> VertexNeighbourhood;
    /// Whether the smooth interior rules apply (interior, at most one crease edge): the
    /// masks' fast path, which needs neither the valence first nor the ring gathered.
    fn is_smooth_interior(&self) -> bool {
        let d = self.description();
        !d.boundary && d.kind == crate::scheme::VertexKind::Smooth
    }
    /// The ring position of the vertex's one crease edge, if it is a *dart* (an interior
    /// vertex with exactly one crease edge: the smooth rules, but not the smooth limit).
    fn dart(&self) -> Option<usize> {
        None
    }
    /// The vertex's own value.
    fn centre(&self) -> A;
    /// The ring's values counter-clockwise with the face winding; on the boundary from one
    /// boundary neighbour (position 0) to the other (position `valence − 1`).
    fn ring(&self) -> impl Iterator<Item = A>;
    /// The ring's values in an order fixed by the vertex alone, not by where the walk that
    /// listed it started: the smooth vertex point sums its ring in this order, so that it
    /// comes out the same to the bit from every walk (the hierarchy reads a vertex point
    /// made by one split in the place of another's). The ring order unless the topology
    /// says otherwise.
    fn ring_fixed(&self) -> impl Iterator<Item = A> {
        self.ring()
    }
}

/// An edge `(a, b)` and its two faces, as Loop's edge mask reads them: `c` is the third
/// vertex of the face on the left of `a → b`, `d` that of the face on the right (the names
/// of [`crate::scheme::butterfly_scheme`]'s module docs).
pub trait EdgeNeighbours<A: Attribute> {
    /// Whether the edge is a crease (boundary or tagged).
    fn is_crease(&self) -> bool;
    /// The values at `a` and `b`.
    fn ends(&self) -> (A, A);
    /// The values at `c` and `d`, or `None` on a boundary edge.
    fn opposite(&self) -> Option<(A, A)>;
}

/// An edge with its two ends' whole rings, as the butterfly's edge masks read them.
pub trait EdgeRings<A: Attribute>: EdgeNeighbours<A> {
    /// The descriptions of `a` and `b`.
    fn end_descriptions(&self) -> (VertexNeighbourhood, VertexNeighbourhood);
    /// `a`'s ring counter-clockwise starting at `b` (interior edges only).
    fn a_ring(&self) -> impl Iterator<Item = A>;
    /// `b`'s ring counter-clockwise starting at `a` (interior edges only).
    fn b_ring(&self) -> impl Iterator<Item = A>;
    /// On a crease: the other crease neighbour of `a` (of `b`) where the crease curve
    /// continues through it.
    fn outer(&self) -> (Option<A>, Option<A>);
}

/// A vertex whose ring values are already at hand, in ring order (the virtual rings of new
/// vertices in the hierarchy, tests).
#[derive(Clone, Copy, Debug)]
pub struct RingValues<'a, A> {
    /// The vertex's value.
    pub centre: A,
    /// Its ring's values in ring order.
    pub ring: &'a [A],
    /// Its description (valence = `ring.len()`).
    pub description: VertexNeighbourhood,
}

impl<A: Attribute> VertexNeighbours<A> for RingValues<'_, A> {
    fn description(&self) -> VertexNeighbourhood {
        self.description
    }
    fn centre(&self) -> A {
        self.centre
    }
    fn ring(&self) -> impl Iterator<Item = A> {
        self.ring.iter().copied()
    }
}

/// An edge whose values are at hand (the edges of a level computed locally, tests).
#[derive(Clone, Copy, Debug)]
pub struct EdgeValues<A> {
    /// Whether the edge is a crease.
    pub crease: bool,
    /// The values at `a` and `b`.
    pub ends: (A, A),
    /// The values at `c` and `d`, `None` on a boundary edge.
    pub opposite: Option<(A, A)>,
}

impl<A: Attribute> EdgeNeighbours<A> for EdgeValues<A> {
    fn is_crease(&self) -> bool {
        self.crease
    }
    fn ends(&self) -> (A, A) {
        self.ends
    }
    fn opposite(&self) -> Option<(A, A)> {
        self.opposite
    }
}
