//! The half-edge mesh: its private arrays and the navigation API over them.
//!
//! The layout is implicit in the faces: face `f` owns half-edges `3f`, `3f + 1`, `3f + 2`;
//! half-edge `3f + i` starts at corner `i` of the face and ends at corner `i + 1 (mod 3)`.
//! So `next`, `prev` and `face` are index arithmetic, and only the origin of each half-edge,
//! its twin (absent on the boundary), one outgoing half-edge per vertex and the edge numbering
//! are stored. Boundary half-edges are not stored: a half-edge without a twin lies on the
//! boundary, with its face on the left.

use glam::DVec3;

use crate::ids::{EdgeId, FaceId, HalfEdgeId, INVALID, VertexId};

/// A manifold, consistently oriented triangle mesh with half-edge connectivity.
///
/// Build one with [`HalfEdgeMesh::build`] from a triangle soup; it repairs what can be
/// repaired and reports it. Every mesh that leaves this crate passes [`HalfEdgeMesh::validate`].
#[derive(Clone, Debug, PartialEq)]
pub struct HalfEdgeMesh {
    pub(crate) positions: Vec<DVec3>,
    /// Origin vertex of every half-edge (three per face).
    pub(crate) corners: Vec<u32>,
    /// Twin of every half-edge, `INVALID` on the boundary.
    pub(crate) twins: Vec<u32>,
    /// One outgoing half-edge per vertex: the boundary one for boundary vertices,
    /// `INVALID` for an isolated vertex.
    pub(crate) outgoing: Vec<u32>,
    /// Edge of every half-edge.
    pub(crate) edge_of: Vec<u32>,
    /// Representative half-edge of every edge: the one without a twin on the boundary,
    /// else the lower-numbered of the pair.
    pub(crate) edges: Vec<u32>,
}

/// The next half-edge in the same face: index arithmetic of the layout.
#[inline]
pub(crate) fn next_he(h: usize) -> usize {
    if h % 3 == 2 { h - 2 } else { h + 1 }
}

/// The previous half-edge in the same face.
#[inline]
pub(crate) fn prev_he(h: usize) -> usize {
    if h.is_multiple_of(3) { h + 2 } else { h - 1 }
}

#[inline]
fn next_index(h: u32) -> u32 {
    next_he(h as usize) as u32
}

#[inline]
fn prev_index(h: u32) -> u32 {
    prev_he(h as usize) as u32
}

impl HalfEdgeMesh {
    /// Assembles a mesh from its flat corner array (corner `i` of face `f` at `3f + i`) and
    /// the twin of every half-edge, deriving the outgoing half-edges and the edge numbering.
    /// Linear time, no hashing.
    ///
    /// This is the constructor for code that makes connectivity by construction (a refinement
    /// step knows every twin by index arithmetic). A boundary half-edge's twin is
    /// [`HalfEdgeMesh::NO_TWIN`], the one place the stored sentinel is visible (see
    /// [`crate::ids`]). Nothing is repaired; the result is checked with
    /// [`HalfEdgeMesh::validate`] in debug builds. Call `validate` yourself on untrusted input.
    ///
    /// # Panics
    ///
    /// If `twins.len() != corners.len()`, `corners.len()` is not a multiple of 3, or a
    /// corner index is not below `positions.len()`.
    pub fn from_connectivity(positions: Vec<DVec3>, corners: Vec<u32>, twins: Vec<u32>) -> Self {
        assert_eq!(twins.len(), corners.len(), "one twin per half-edge");
        assert!(corners.len().is_multiple_of(3), "three corners per face");
        Self::from_raw(positions, corners, twins)
    }

    /// Assembles a mesh from every one of its arrays, for refinement code that derives them
    /// all by index arithmetic: the corners and twins as in
    /// [`HalfEdgeMesh::from_connectivity`], one outgoing half-edge per vertex (the boundary
    /// one on the boundary), the edge of every half-edge, and the representative half-edge of
    /// every edge (the only one on the boundary, else the lower-numbered), edges in
    /// `(min, max)` order. Nothing is derived or repaired; the result is checked with
    /// [`HalfEdgeMesh::validate`] in debug builds.
    pub fn from_parts(
        positions: Vec<DVec3>,
        corners: Vec<u32>,
        twins: Vec<u32>,
        outgoing: Vec<u32>,
        edge_of: Vec<u32>,
        edges: Vec<u32>,
    ) -> Self {
        let mesh = Self {
            positions,
            corners,
            twins,
            outgoing,
            edge_of,
            edges,
        };
        debug_assert!(mesh.validate().is_ok(), "from_parts: {:?}", mesh.validate());
        mesh
    }

    /// The twin value that marks a boundary half-edge in [`HalfEdgeMesh::from_connectivity`].
    pub const NO_TWIN: u32 = INVALID;

    /// As [`HalfEdgeMesh::from_connectivity`], on the flat arrays (`INVALID` for no twin).
    pub(crate) fn from_raw(positions: Vec<DVec3>, corners: Vec<u32>, twins: Vec<u32>) -> Self {
        let n = positions.len();
        assert!(
            corners.iter().all(|&v| (v as usize) < n),
            "corner out of range"
        );
        let mut outgoing = vec![INVALID; n];
        for (h, &v) in corners.iter().enumerate() {
            let slot = &mut outgoing[v as usize];
            if *slot == INVALID || twins[h] == INVALID {
                *slot = h as u32;
            }
        }
        let (edge_of, edges) = number_edges(n, &corners, &twins);
        Self::from_parts(positions, corners, twins, outgoing, edge_of, edges)
    }

    // ----- sizes -------------------------------------------------------------------------

    /// Number of vertices.
    #[inline]
    pub fn num_vertices(&self) -> usize {
        self.positions.len()
    }

    /// Number of triangles.
    #[inline]
    pub fn num_faces(&self) -> usize {
        self.corners.len() / 3
    }

    /// Number of half-edges (three per face; boundary half-edges are not stored).
    #[inline]
    pub fn num_half_edges(&self) -> usize {
        self.corners.len()
    }

    /// Number of undirected edges.
    #[inline]
    pub fn num_edges(&self) -> usize {
        self.edges.len()
    }

    // ----- geometry ----------------------------------------------------------------------

    /// Position of vertex `v`.
    #[inline]
    pub fn position(&self, v: VertexId) -> DVec3 {
        self.positions[v.idx()]
    }

    /// All vertex positions, indexed by vertex id.
    #[inline]
    pub fn positions(&self) -> &[DVec3] {
        &self.positions
    }

    /// Replaces the positions, keeping the connectivity.
    ///
    /// # Panics
    ///
    /// If the count differs from [`HalfEdgeMesh::num_vertices`].
    pub fn set_positions(&mut self, positions: Vec<DVec3>) {
        assert_eq!(
            positions.len(),
            self.positions.len(),
            "one position per vertex"
        );
        self.positions = positions;
    }

    /// The unnormalised normal of face `f` (twice its area, along the winding's normal).
    pub fn face_normal(&self, f: FaceId) -> DVec3 {
        let [a, b, c] = self.face_vertices(f).map(|v| self.position(v));
        (b - a).cross(c - a)
    }

    /// The axis-aligned bounding box `(min, max)` of the vertices, `None` for no vertices.
    pub fn bounding_box(&self) -> Option<(DVec3, DVec3)> {
        let first = *self.positions.first()?;
        Some(
            self.positions
                .iter()
                .fold((first, first), |(lo, hi), &p| (lo.min(p), hi.max(p))),
        )
    }

    // ----- half-edge navigation -----------------------------------------------------------

    /// The vertex half-edge `h` starts at.
    #[inline]
    pub fn origin(&self, h: HalfEdgeId) -> VertexId {
        VertexId(self.corners[h.idx()])
    }

    /// The vertex half-edge `h` ends at.
    #[inline]
    pub fn dest(&self, h: HalfEdgeId) -> VertexId {
        VertexId(self.corners[next_index(h.0) as usize])
    }

    /// The next half-edge around `h`'s face (counter-clockwise with the winding).
    #[inline]
    pub fn next(&self, h: HalfEdgeId) -> HalfEdgeId {
        debug_assert!(h.idx() < self.corners.len());
        HalfEdgeId(next_index(h.0))
    }

    /// The previous half-edge around `h`'s face.
    #[inline]
    pub fn prev(&self, h: HalfEdgeId) -> HalfEdgeId {
        debug_assert!(h.idx() < self.corners.len());
        HalfEdgeId(prev_index(h.0))
    }

    /// The opposite half-edge of the same edge, `None` if `h` lies on the boundary.
    #[inline]
    pub fn twin(&self, h: HalfEdgeId) -> Option<HalfEdgeId> {
        match self.twins[h.idx()] {
            INVALID => None,
            t => Some(HalfEdgeId(t)),
        }
    }

    /// The face `h` belongs to.
    #[inline]
    pub fn face(&self, h: HalfEdgeId) -> FaceId {
        FaceId(h.0 / 3)
    }

    /// Whether `h` has no twin, i.e. lies on the boundary.
    #[inline]
    pub fn is_boundary_half_edge(&self, h: HalfEdgeId) -> bool {
        self.twins[h.idx()] == INVALID
    }

    /// The edge `h` belongs to.
    #[inline]
    pub fn edge(&self, h: HalfEdgeId) -> EdgeId {
        EdgeId(self.edge_of[h.idx()])
    }

    // ----- faces ---------------------------------------------------------------------------

    /// The three half-edges of `f`, starting at its first corner.
    #[inline]
    pub fn face_half_edges(&self, f: FaceId) -> [HalfEdgeId; 3] {
        let h = 3 * f.0;
        [HalfEdgeId(h), HalfEdgeId(h + 1), HalfEdgeId(h + 2)]
    }

    /// The three corners of `f` in winding order.
    #[inline]
    pub fn face_vertices(&self, f: FaceId) -> [VertexId; 3] {
        let h = 3 * f.idx();
        [
            VertexId(self.corners[h]),
            VertexId(self.corners[h + 1]),
            VertexId(self.corners[h + 2]),
        ]
    }

    /// All faces.
    pub fn faces(&self) -> impl ExactSizeIterator<Item = FaceId> + '_ {
        (0..self.num_faces() as u32).map(FaceId)
    }

    /// All triangles as corner index triples, in face order.
    pub fn triangles(&self) -> impl ExactSizeIterator<Item = [u32; 3]> + '_ {
        self.corners.chunks_exact(3).map(|c| [c[0], c[1], c[2]])
    }

    /// The flat corner array: corner `i` of face `f` at `3f + i`.
    #[inline]
    pub fn corner_indices(&self) -> &[u32] {
        &self.corners
    }

    // ----- vertices ------------------------------------------------------------------------

    /// All vertices.
    pub fn vertices(&self) -> impl ExactSizeIterator<Item = VertexId> + '_ {
        (0..self.num_vertices() as u32).map(VertexId)
    }

    /// The stored outgoing half-edge of `v`: for a boundary vertex the one on the boundary
    /// (it has no twin), so that [`HalfEdgeMesh::outgoing_ccw`] sweeps the whole fan.
    /// `None` for an isolated vertex.
    #[inline]
    pub fn outgoing(&self, v: VertexId) -> Option<HalfEdgeId> {
        match self.outgoing[v.idx()] {
            INVALID => None,
            h => Some(HalfEdgeId(h)),
        }
    }

    /// Whether `v` lies on the boundary (or is isolated).
    #[inline]
    pub fn is_boundary_vertex(&self, v: VertexId) -> bool {
        match self.outgoing[v.idx()] {
            INVALID => true,
            h => self.twins[h as usize] == INVALID,
        }
    }

    /// The outgoing half-edges of `v`, counter-clockwise with the winding, starting at
    /// [`HalfEdgeMesh::outgoing`]. One per face around `v`.
    pub fn outgoing_ccw(&self, v: VertexId) -> OutgoingCcw<'_> {
        let start = self.outgoing[v.idx()];
        OutgoingCcw {
            mesh: self,
            start,
            current: start,
        }
    }

    /// The outgoing half-edges of `h`'s origin, counter-clockwise, starting at `h` and
    /// stopping at the boundary (or when back at `h`). From the stored outgoing half-edge
    /// this is [`HalfEdgeMesh::outgoing_ccw`]; from any other, it sweeps the whole fan only
    /// for interior vertices.
    pub fn outgoing_ccw_from(&self, h: HalfEdgeId) -> OutgoingCcw<'_> {
        OutgoingCcw {
            mesh: self,
            start: h.0,
            current: h.0,
        }
    }

    /// The neighbours of `v` in counter-clockwise order: the destination of every outgoing
    /// half-edge and, for a boundary vertex, last, the origin of the incoming boundary
    /// half-edge. For a boundary vertex the first and last neighbours are its two boundary
    /// neighbours.
    pub fn one_ring(&self, v: VertexId) -> OneRing<'_> {
        OneRing {
            inner: self.outgoing_ccw(v),
            last: None,
            boundary: self.is_boundary_vertex(v) && self.outgoing(v).is_some(),
        }
    }

    /// The number of neighbours of `v` (faces around it, plus one on the boundary).
    pub fn valence(&self, v: VertexId) -> usize {
        let faces = self.outgoing_ccw(v).count();
        if faces > 0 && self.is_boundary_vertex(v) {
            faces + 1
        } else {
            faces
        }
    }

    // ----- edges ---------------------------------------------------------------------------

    /// All undirected edges, each once, in `(min, max)` vertex order.
    pub fn edges(&self) -> impl ExactSizeIterator<Item = EdgeId> + '_ {
        (0..self.num_edges() as u32).map(EdgeId)
    }

    /// The representative half-edge of `e`: on a boundary edge its only half-edge, otherwise
    /// the lower-numbered of the two.
    #[inline]
    pub fn edge_half_edge(&self, e: EdgeId) -> HalfEdgeId {
        HalfEdgeId(self.edges[e.idx()])
    }

    /// The end vertices of `e`, smaller id first.
    pub fn edge_vertices(&self, e: EdgeId) -> (VertexId, VertexId) {
        let h = self.edge_half_edge(e);
        let (a, b) = (self.origin(h), self.dest(h));
        (a.min(b), a.max(b))
    }

    /// Whether `e` has one face only.
    #[inline]
    pub fn is_boundary_edge(&self, e: EdgeId) -> bool {
        self.is_boundary_half_edge(self.edge_half_edge(e))
    }
}

/// Iterator of [`HalfEdgeMesh::outgoing_ccw`].
#[derive(Debug, Clone)]
pub struct OutgoingCcw<'a> {
    mesh: &'a HalfEdgeMesh,
    start: u32,
    current: u32,
}

impl Iterator for OutgoingCcw<'_> {
    type Item = HalfEdgeId;

    fn next(&mut self) -> Option<HalfEdgeId> {
        if self.current == INVALID {
            return None;
        }
        let h = self.current;
        let t = self.mesh.twins[prev_index(h) as usize];
        self.current = if t == self.start { INVALID } else { t };
        Some(HalfEdgeId(h))
    }
}

/// Iterator of [`HalfEdgeMesh::one_ring`].
#[derive(Debug, Clone)]
pub struct OneRing<'a> {
    inner: OutgoingCcw<'a>,
    last: Option<HalfEdgeId>,
    boundary: bool,
}

impl Iterator for OneRing<'_> {
    type Item = VertexId;

    fn next(&mut self) -> Option<VertexId> {
        let mesh = self.inner.mesh;
        match self.inner.next() {
            Some(h) => {
                self.last = Some(h);
                Some(mesh.dest(h))
            }
            None => {
                if !std::mem::take(&mut self.boundary) {
                    return None;
                }
                let h = self.last?;
                Some(mesh.origin(mesh.prev(h)))
            }
        }
    }
}

/// Numbers the undirected edges in `(min, max)` order by a counting sort on the smaller end
/// and an insertion sort of each (small) bucket on the larger end. Returns
/// `(edge_of, edges)`.
pub(crate) fn number_edges(
    num_vertices: usize,
    corners: &[u32],
    twins: &[u32],
) -> (Vec<u32>, Vec<u32>) {
    let nh = corners.len();
    // Pass 1: count representatives per smaller end.
    let mut start = vec![0u32; num_vertices + 1];
    for h in 0..nh {
        let t = twins[h];
        if t == INVALID || (h as u32) < t {
            let (a, b) = (corners[h], corners[next_he(h)]);
            start[a.min(b) as usize + 1] += 1;
        }
    }
    for i in 0..num_vertices {
        start[i + 1] += start[i];
    }
    let num_edges = start[num_vertices] as usize;
    // Pass 2: place (larger end, half-edge) pairs in their buckets.
    let mut slots: Vec<(u32, u32)> = vec![(0, 0); num_edges];
    let mut fill = start.clone();
    for h in 0..nh {
        let t = twins[h];
        if t == INVALID || (h as u32) < t {
            let (a, b) = (corners[h], corners[next_he(h)]);
            let slot = &mut fill[a.min(b) as usize];
            slots[*slot as usize] = (a.max(b), h as u32);
            *slot += 1;
        }
    }
    // Pass 3: order each bucket by the larger end.
    for v in 0..num_vertices {
        let bucket = &mut slots[start[v] as usize..start[v + 1] as usize];
        for i in 1..bucket.len() {
            let mut j = i;
            while j > 0 && bucket[j - 1].0 > bucket[j].0 {
                bucket.swap(j - 1, j);
                j -= 1;
            }
        }
    }
    let mut edge_of = vec![INVALID; nh];
    let edges: Vec<u32> = slots.iter().map(|&(_, h)| h).collect();
    for (e, &h) in edges.iter().enumerate() {
        edge_of[h as usize] = e as u32;
        let t = twins[h as usize];
        if t != INVALID {
            edge_of[t as usize] = e as u32;
        }
    }
    (edge_of, edges)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixtures;

    #[test]
    fn navigation_on_a_tetrahedron() {
        let m = fixtures::tetrahedron();
        assert_eq!((m.num_vertices(), m.num_faces(), m.num_edges()), (4, 4, 6));
        for h in (0..m.num_half_edges()).map(HalfEdgeId::new) {
            let t = m.twin(h).expect("closed");
            assert_eq!(m.twin(t), Some(h));
            assert_eq!(m.origin(t), m.dest(h));
            assert_eq!(m.next(m.prev(h)), h);
            assert_eq!(m.next(m.next(m.next(h))), h);
        }
        for v in m.vertices() {
            assert_eq!(m.valence(v), 3);
            assert!(!m.is_boundary_vertex(v));
        }
    }

    #[test]
    fn one_ring_of_a_boundary_vertex_starts_and_ends_on_the_boundary() {
        // Fan of two triangles around vertex 0: (0,1,2), (0,2,3).
        let m = fixtures::build(
            &[[0.0; 3], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]],
            &[[0, 1, 2], [0, 2, 3]],
        );
        let ring: Vec<u32> = m.one_ring(VertexId(0)).map(|v| v.0).collect();
        assert_eq!(ring, vec![1, 2, 3]);
        assert_eq!(m.valence(VertexId(0)), 3);
        assert!(m.is_boundary_vertex(VertexId(0)));
        let e = m
            .edges()
            .map(|e| m.edge_vertices(e))
            .map(|(a, b)| (a.0, b.0))
            .collect::<Vec<_>>();
        assert_eq!(e, vec![(0, 1), (0, 2), (0, 3), (1, 2), (2, 3)]);
        assert!(!m.is_boundary_edge(EdgeId(1)));
        assert!(m.is_boundary_edge(EdgeId(0)));
    }
}
