//! subtrace-mesh: half-edge triangle meshes for subdivision: building from a triangle soup
//! with repairs, navigation, validation, topology, and OBJ/PLY I/O.
//!
//! # The map
//!
//! | module | owns |
//! |---|---|
//! | [`ids`] | index newtypes and the invalid-index policy |
//! | [`half_edge`] | [`HalfEdgeMesh`]: the private arrays and navigation (next, prev, twin, origin, face, one-ring in order, valence, boundary flags, edges) |
//! | [`build`] | [`HalfEdgeMesh::build`] from a triangle soup: welding, degenerate and duplicate faces, non-manifold splits, orientation, with a [`BuildReport`] |
//! | [`validate`] | [`HalfEdgeMesh::validate`]: every half-edge invariant |
//! | [`topology`] | boundary loops, connected components, Euler characteristic, genus |
//! | [`soup`] | [`TriangleSoup`], what readers produce |
//! | [`io`] | OBJ and PLY readers and writers; n-gon triangulation |
//! | [`error`] | [`MeshError`] |
//!
//! Data flows file → [`io::read_mesh`] → [`TriangleSoup`] → [`HalfEdgeMesh::build`] →
//! [`HalfEdgeMesh`] (+ [`BuildReport`]).
//!
//! # Example
//!
//! ```
//! use subtrace_mesh::{BuildOptions, HalfEdgeMesh, VertexId};
//! // A tetrahedron.
//! let p = [[1.0, 1.0, 1.0], [1.0, -1.0, -1.0], [-1.0, 1.0, -1.0], [-1.0, -1.0, 1.0]];
//! let t = [[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]];
//! let (mesh, report) = HalfEdgeMesh::build(&p, &t, &BuildOptions::default())?;
//! assert!(report.is_clean());
//! mesh.validate().expect("every built mesh is valid");
//! assert_eq!(mesh.num_edges(), 6);
//! let ring: Vec<VertexId> = mesh.one_ring(VertexId(0)).collect();
//! assert_eq!(ring.len(), 3);
//! let c = &mesh.components()[0];
//! assert_eq!((c.euler_characteristic(), c.genus()), (2, 0));
//! # Ok::<(), subtrace_mesh::MeshError>(())
//! ```
#![warn(missing_docs)]

pub mod build;
pub mod error;
pub mod half_edge;
pub mod ids;
pub mod io;
pub mod soup;
pub mod topology;
pub mod validate;

pub use build::{BuildOptions, BuildReport};
pub use error::MeshError;
pub use half_edge::HalfEdgeMesh;
pub use ids::{EdgeId, FaceId, HalfEdgeId, VertexId};
pub use soup::TriangleSoup;
pub use topology::Component;
pub use validate::ValidationError;

#[cfg(test)]
pub(crate) mod fixtures {
    //! Unit-test helpers over the shared fixtures crate.
    use crate::{BuildOptions, HalfEdgeMesh};

    pub fn build(p: &[[f64; 3]], t: &[[u32; 3]]) -> HalfEdgeMesh {
        HalfEdgeMesh::build(p, t, &BuildOptions::default())
            .expect("fixture builds")
            .0
    }

    pub fn tetrahedron() -> HalfEdgeMesh {
        let s = subtrace_fixtures::tetrahedron();
        build(&s.positions, &s.triangles)
    }
}
