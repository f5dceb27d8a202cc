//! Sharp creases: tagged interior edges that the schemes treat like boundaries. Boundary
//! edges are always creases and need no tag.

use subtrace_mesh::{EdgeId, HalfEdgeMesh};

/// The set of tagged crease edges of one mesh (boundary edges are implicit creases), and
/// the rule for boundary vertices of valence 2.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Creases {
    /// Per edge, whether it is tagged; empty when nothing is tagged.
    tagged: Vec<bool>,
    /// Whether a boundary vertex of valence 2 is a corner (stays put). Default: `true`.
    sharp_boundary_corners: bool,
}

impl Default for Creases {
    fn default() -> Self {
        Self {
            tagged: Vec::new(),
            sharp_boundary_corners: true,
        }
    }
}

impl Creases {
    /// No tagged edge (boundaries are still creases; valence-2 boundary vertices corners).
    pub fn none() -> Self {
        Self::default()
    }

    /// Treats boundary vertices of valence 2 with the boundary curve rule like any other
    /// boundary vertex, instead of as corners. This is the convention of MeshLab and of the
    /// shared reference files (OpenSubdiv calls it `VTX_BOUNDARY_EDGE_ONLY`); the default
    /// (`EDGE_AND_CORNER` there) keeps such corners in place.
    pub fn with_smooth_boundary_corners(mut self) -> Self {
        self.sharp_boundary_corners = false;
        self
    }

    /// Whether boundary vertices of valence 2 are corners.
    pub fn sharp_boundary_corners(&self) -> bool {
        self.sharp_boundary_corners
    }

    /// The given edges of `mesh`, tagged.
    ///
    /// # Panics
    ///
    /// If an edge id is out of range for `mesh`.
    pub fn from_edges(mesh: &HalfEdgeMesh, edges: impl IntoIterator<Item = EdgeId>) -> Self {
        let mut tagged = vec![false; mesh.num_edges()];
        for e in edges {
            tagged[e.idx()] = true;
        }
        Self::from_flags(tagged)
    }

    /// From one flag per edge.
    pub fn from_flags(tagged: Vec<bool>) -> Self {
        let tagged = if tagged.iter().any(|&t| t) {
            tagged
        } else {
            Vec::new()
        };
        Self {
            tagged,
            ..Self::default()
        }
    }

    /// The same corner rule with other tagged edges (for the next level of a refinement).
    pub fn with_flags(&self, tagged: Vec<bool>) -> Self {
        Self {
            sharp_boundary_corners: self.sharp_boundary_corners,
            ..Self::from_flags(tagged)
        }
    }

    /// Tags every interior edge whose dihedral angle (the angle between its two face
    /// normals) exceeds `crease_angle_deg`. Faces of zero area never make a crease.
    pub fn by_dihedral_angle(mesh: &HalfEdgeMesh, crease_angle_deg: f64) -> Self {
        let cos_limit = crease_angle_deg.to_radians().cos();
        let tagged = mesh
            .edges()
            .map(|e| {
                let h = mesh.edge_half_edge(e);
                let Some(t) = mesh.twin(h) else {
                    return false;
                };
                let (n1, n2) = (
                    mesh.face_normal(mesh.face(h)),
                    mesh.face_normal(mesh.face(t)),
                );
                match (n1.try_normalize(), n2.try_normalize()) {
                    (Some(a), Some(b)) => a.dot(b) < cos_limit,
                    _ => false,
                }
            })
            .collect();
        Self::from_flags(tagged)
    }

    /// Whether `e` is tagged (boundary edges are not tagged, but are creases).
    #[inline]
    pub fn is_tagged(&self, e: EdgeId) -> bool {
        self.tagged.get(e.idx()).copied().unwrap_or(false)
    }

    /// Whether `e` is a crease: tagged or on the boundary.
    #[inline]
    pub fn is_crease(&self, mesh: &HalfEdgeMesh, e: EdgeId) -> bool {
        self.is_tagged(e) || mesh.is_boundary_edge(e)
    }

    /// Whether no edge is tagged.
    pub fn is_empty(&self) -> bool {
        self.tagged.is_empty()
    }

    /// How many edges are tagged.
    pub fn count(&self) -> usize {
        self.tagged.iter().filter(|&&t| t).count()
    }

    /// The tagged edges.
    pub fn edges(&self) -> impl Iterator<Item = EdgeId> + '_ {
        self.tagged
            .iter()
            .enumerate()
            .filter(|(_, t)| **t)
            .map(|(e, _)| EdgeId::new(e))
    }
}
