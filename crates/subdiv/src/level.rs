//! One level of a refinement: its mesh (with positions) and its tagged creases, the unit
//! that uniform refinement ([`crate::uniform`]) makes and limit evaluation
//! ([`crate::limit`]) reads.

use subtrace_mesh::HalfEdgeMesh;

use crate::creases::Creases;

/// One level of a refinement: its mesh (with positions) and its tagged creases.
#[derive(Clone, Debug)]
pub struct Level {
    /// The mesh of this level.
    pub mesh: HalfEdgeMesh,
    /// Tagged crease edges of this level (boundary edges are creases implicitly).
    pub creases: Creases,
}
