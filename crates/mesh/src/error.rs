//! The errors of building a mesh from a triangle soup.

use thiserror::Error;

/// Why [`crate::HalfEdgeMesh::build`] refused its input. Every variant names the offending
/// vertex or face by its 0-based index in the input.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MeshError {
    /// A coordinate is NaN or infinite.
    #[error("vertex {vertex} has a non-finite coordinate ({value})")]
    NonFiniteCoordinate {
        /// The input vertex.
        vertex: usize,
        /// The offending coordinate.
        value: f64,
    },
    /// A face refers to a vertex that does not exist.
    #[error("face {face} refers to vertex {index}, but there are only {vertex_count} vertices")]
    IndexOutOfRange {
        /// The input face.
        face: usize,
        /// The index it uses (0-based).
        index: u64,
        /// How many vertices there are.
        vertex_count: usize,
    },
    /// A connected component cannot be oriented consistently (a Möbius strip, say).
    #[error(
        "the mesh is not orientable: face {face} closes a loop that reverses orientation (a Möbius strip or similar)"
    )]
    NonOrientable {
        /// An input face where the contradiction was found.
        face: usize,
    },
    /// More vertices or faces than 32-bit indices can address.
    #[error("the mesh is too large for 32-bit indices ({vertices} vertices, {faces} faces)")]
    TooLarge {
        /// Input vertices.
        vertices: usize,
        /// Input faces.
        faces: usize,
    },
}
