//! Index newtypes for vertices, half-edges, edges and faces, and the invalid-index policy.
//!
//! # Invalid-index policy
//!
//! Every id is a `u32` index into one of the mesh's arrays. Ids are only ever *made* by the
//! mesh (iteration, navigation) or by the caller from a number it knows to be in range.
//!
//! - A relation that may not exist is returned as `Option`: the twin of a boundary half-edge,
//!   the outgoing half-edge of an isolated vertex. Navigation never returns a sentinel.
//! - Passing an id that is out of range for the mesh is a bug in the caller and panics, exactly
//!   as slice indexing does. Input that comes from files or users is checked when the mesh is
//!   built ([`crate::HalfEdgeMesh::build`]), so it never reaches navigation unchecked.
//! - Inside the arrays, the absent relation is stored as `u32::MAX`. It is visible in one
//!   place only: [`crate::HalfEdgeMesh::from_connectivity`] takes flat twin arrays with
//!   [`crate::HalfEdgeMesh::NO_TWIN`] for boundary half-edges, for refinement code that builds
//!   millions of twins by arithmetic. A mesh therefore holds fewer than `u32::MAX`
//!   half-edges; `build` reports larger inputs as an error.

use std::fmt;

/// The stored value of an absent relation (see the module docs).
pub(crate) const INVALID: u32 = u32::MAX;

macro_rules! id_type {
    ($(#[$doc:meta])* $name:ident, $prefix:literal) => {
        $(#[$doc])*
        #[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
        pub struct $name(pub u32);

        impl $name {
            /// The id as a `usize`, for indexing.
            #[inline]
            pub const fn idx(self) -> usize {
                self.0 as usize
            }

            /// The id of the `i`-th element. Panics if `i` does not fit in `u32`.
            #[inline]
            pub fn new(i: usize) -> Self {
                Self(u32::try_from(i).expect("index does not fit in u32"))
            }
        }

        impl fmt::Debug for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                write!(f, concat!($prefix, "{}"), self.0)
            }
        }

        impl fmt::Display for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                write!(f, "{}", self.0)
            }
        }
    };
}

id_type!(
    /// A vertex of a [`crate::HalfEdgeMesh`].
    VertexId,
    "v"
);
id_type!(
    /// A half-edge. Half-edge `h` belongs to face `h / 3`; its origin is corner `h % 3` of
    /// that face, and it runs to the next corner.
    HalfEdgeId,
    "h"
);
id_type!(
    /// An undirected edge. Edges are numbered in lexicographic order of
    /// `(min(a, b), max(a, b))` of their end vertices (ties, which a repaired non-manifold
    /// input can leave, by half-edge).
    EdgeId,
    "e"
);
id_type!(
    /// A triangle.
    FaceId,
    "f"
);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_print_with_prefix_in_debug_and_plain_in_display() {
        assert_eq!(format!("{:?}", VertexId(3)), "v3");
        assert_eq!(format!("{}", HalfEdgeId(7)), "7");
        assert_eq!(FaceId::new(5).idx(), 5);
    }
}
