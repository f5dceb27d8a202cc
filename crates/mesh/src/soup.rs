//! The triangle soup a reader produces: positions and corner triples, before any topology.

/// Triangles as read from a file: what [`crate::HalfEdgeMesh::build`] takes.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriangleSoup {
    /// Vertex positions, in file order.
    pub positions: Vec<[f64; 3]>,
    /// Triangles as 0-based indices into `positions`.
    pub triangles: Vec<[u32; 3]>,
    /// For every triangle, the 0-based index of the file's face (polygon) it came from.
    pub source_faces: Vec<u32>,
    /// Faces of the file, before n-gons were triangulated.
    pub file_faces: usize,
    /// Faces with more than three corners (triangulated by constrained Delaunay
    /// triangulation in the polygon's Newell plane).
    pub polygons_triangulated: usize,
    /// Polygons that could not be triangulated that way (self-intersecting, or with coincident
    /// corners in projection) and were fanned from their first corner instead.
    pub polygons_fanned: usize,
}

impl TriangleSoup {
    /// Builds the half-edge mesh of this soup.
    ///
    /// # Errors
    ///
    /// As [`crate::HalfEdgeMesh::build`].
    pub fn build(
        &self,
        options: &crate::BuildOptions,
    ) -> Result<(crate::HalfEdgeMesh, crate::BuildReport), crate::MeshError> {
        crate::HalfEdgeMesh::build(&self.positions, &self.triangles, options)
    }
}
