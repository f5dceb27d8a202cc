//! `validate()`: checks every invariant of the half-edge arrays and says what broke.

use crate::half_edge::{HalfEdgeMesh, next_he, prev_he};
use crate::ids::INVALID;

/// The first broken invariant [`HalfEdgeMesh::validate`] found.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ValidationError {
    /// The array lengths disagree.
    #[error("array sizes disagree: {0}")]
    Sizes(String),
    /// A corner refers to a vertex that does not exist.
    #[error("half-edge {half_edge} starts at vertex {vertex}, which does not exist")]
    CornerOutOfRange {
        /// The half-edge.
        half_edge: u32,
        /// Its stored origin.
        vertex: u32,
    },
    /// A face has a repeated corner.
    #[error("face {face} has a repeated corner")]
    DegenerateFace {
        /// The face.
        face: u32,
    },
    /// `twin(twin(h)) != h`, or the twin is out of range or in the same face.
    #[error(
        "half-edge {half_edge}: its twin {twin} does not point back (or lies in the same face)"
    )]
    TwinNotSymmetric {
        /// The half-edge.
        half_edge: u32,
        /// Its twin.
        twin: u32,
    },
    /// A half-edge and its twin do not run between the same two vertices in opposite
    /// directions.
    #[error(
        "half-edge {half_edge} and its twin {twin} do not join the same vertices in opposite directions"
    )]
    TwinEndsDisagree {
        /// The half-edge.
        half_edge: u32,
        /// Its twin.
        twin: u32,
    },
    /// The stored outgoing half-edge of a vertex does not start there, is missing, or is
    /// not the boundary one of a boundary vertex.
    #[error("vertex {vertex}: stored outgoing half-edge is wrong ({why})")]
    BadOutgoing {
        /// The vertex.
        vertex: u32,
        /// What is wrong.
        why: &'static str,
    },
    /// The faces around a vertex form more than one fan.
    #[error(
        "vertex {vertex} is not manifold: its fan from the outgoing half-edge reaches {reached} of its {total} half-edges"
    )]
    NonManifoldVertex {
        /// The vertex.
        vertex: u32,
        /// Half-edges reached by rotation.
        reached: usize,
        /// Half-edges that start there.
        total: usize,
    },
    /// The edge numbering is not consistent with the half-edges, or not in `(min, max)` order.
    #[error("edge {edge}: {why}")]
    BadEdge {
        /// The edge.
        edge: u32,
        /// What is wrong.
        why: &'static str,
    },
}

impl HalfEdgeMesh {
    /// Checks every invariant: array sizes, corners in range, no repeated corner in a face,
    /// `twin(twin(h)) == h` with the twin in another face and its ends reversed, every used
    /// vertex has an outgoing half-edge that starts there and is the boundary one if the
    /// vertex is on the boundary, the faces around every vertex form one fan, and the edge
    /// numbering covers every half-edge once per edge in non-decreasing `(min, max)`
    /// order. (`next` cycles have length 3 by construction of the layout.)
    ///
    /// # Errors
    ///
    /// The first [`ValidationError`] found.
    pub fn validate(&self) -> Result<(), ValidationError> {
        let nh = self.corners.len();
        let nv = self.positions.len();
        if !nh.is_multiple_of(3)
            || self.twins.len() != nh
            || self.edge_of.len() != nh
            || self.outgoing.len() != nv
        {
            return Err(ValidationError::Sizes(format!(
                "{} corners, {} twins, {} edge ids, {} outgoing for {} vertices",
                nh,
                self.twins.len(),
                self.edge_of.len(),
                self.outgoing.len(),
                nv
            )));
        }
        for (h, &v) in self.corners.iter().enumerate() {
            if v as usize >= nv {
                return Err(ValidationError::CornerOutOfRange {
                    half_edge: h as u32,
                    vertex: v,
                });
            }
        }
        for f in 0..nh / 3 {
            let c = &self.corners[3 * f..3 * f + 3];
            if c[0] == c[1] || c[1] == c[2] || c[2] == c[0] {
                return Err(ValidationError::DegenerateFace { face: f as u32 });
            }
        }
        let mut per_vertex = vec![0usize; nv];
        let mut boundary_out = vec![0usize; nv];
        for h in 0..nh {
            per_vertex[self.corners[h] as usize] += 1;
            let t = self.twins[h];
            if t == INVALID {
                boundary_out[self.corners[h] as usize] += 1;
                continue;
            }
            let tu = t as usize;
            if tu >= nh || self.twins[tu] != h as u32 || tu / 3 == h / 3 {
                return Err(ValidationError::TwinNotSymmetric {
                    half_edge: h as u32,
                    twin: t,
                });
            }
            if self.corners[tu] != self.corners[next_he(h)]
                || self.corners[next_he(tu)] != self.corners[h]
            {
                return Err(ValidationError::TwinEndsDisagree {
                    half_edge: h as u32,
                    twin: t,
                });
            }
        }
        for v in 0..nv {
            let o = self.outgoing[v];
            let bad = |why| {
                Err(ValidationError::BadOutgoing {
                    vertex: v as u32,
                    why,
                })
            };
            if o == INVALID {
                if per_vertex[v] > 0 {
                    return bad("missing on a used vertex");
                }
                continue;
            }
            if o as usize >= nh || self.corners[o as usize] != v as u32 {
                return bad("does not start at the vertex");
            }
            if boundary_out[v] > 1 {
                return Err(ValidationError::NonManifoldVertex {
                    vertex: v as u32,
                    reached: 0,
                    total: per_vertex[v],
                });
            }
            if boundary_out[v] == 1 && self.twins[o as usize] != INVALID {
                return bad("a boundary vertex must store its boundary half-edge");
            }
            // Rotate counter-clockwise and count.
            let mut reached = 0usize;
            let mut h = o as usize;
            loop {
                reached += 1;
                if reached > per_vertex[v] {
                    break;
                }
                let t = self.twins[prev_he(h)];
                if t == INVALID || t == o {
                    break;
                }
                h = t as usize;
            }
            if reached != per_vertex[v] {
                return Err(ValidationError::NonManifoldVertex {
                    vertex: v as u32,
                    reached,
                    total: per_vertex[v],
                });
            }
        }
        let mut last: Option<(u32, u32)> = None;
        for (e, &h) in self.edges.iter().enumerate() {
            let bad = |why| {
                Err(ValidationError::BadEdge {
                    edge: e as u32,
                    why,
                })
            };
            let hu = h as usize;
            if hu >= nh {
                return bad("representative half-edge out of range");
            }
            if self.edge_of[hu] != e as u32 {
                return bad("its representative half-edge belongs to another edge");
            }
            let t = self.twins[hu];
            if t != INVALID && (t < h || self.edge_of[t as usize] != e as u32) {
                return bad("the twin of its representative is not the higher-numbered half of it");
            }
            let (a, b) = (self.corners[hu], self.corners[next_he(hu)]);
            let key = (a.min(b), a.max(b));
            // Non-decreasing: two distinct edges may join the same two vertices (a face
            // detached at a non-manifold edge whose fan closes round to the edge again).
            if last.is_some_and(|l| l > key) {
                return bad("edges are not in (min, max) order");
            }
            last = Some(key);
        }
        for h in 0..nh {
            let e = self.edge_of[h];
            if e as usize >= self.edges.len() {
                return Err(ValidationError::BadEdge {
                    edge: e,
                    why: "a half-edge has no edge",
                });
            }
            let rep = self.edges[e as usize];
            if rep != h as u32 && self.twins[rep as usize] != h as u32 {
                return Err(ValidationError::BadEdge {
                    edge: e,
                    why: "a half-edge is numbered with an edge it is not part of",
                });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::BuildOptions;
    use subtrace_fixtures as fx;

    fn cube() -> HalfEdgeMesh {
        let s = fx::cube();
        HalfEdgeMesh::build(&s.positions, &s.triangles, &BuildOptions::default())
            .unwrap()
            .0
    }

    #[test]
    fn each_broken_invariant_is_reported() {
        let m = cube();
        assert_eq!(m.validate(), Ok(()));

        let mut b = m.clone();
        b.twins[0] = b.twins[1];
        assert!(matches!(
            b.validate(),
            Err(ValidationError::TwinNotSymmetric { .. })
        ));

        let mut b = m.clone();
        b.corners[0] = b.corners[1];
        assert!(matches!(
            b.validate(),
            Err(ValidationError::DegenerateFace { face: 0 })
        ));

        let mut b = m.clone();
        b.outgoing[3] = b.outgoing[4];
        assert!(matches!(
            b.validate(),
            Err(ValidationError::BadOutgoing { vertex: 3, .. })
        ));

        let mut b = m.clone();
        b.edges.swap(0, 1);
        assert!(matches!(b.validate(), Err(ValidationError::BadEdge { .. })));

        let mut b = m.clone();
        b.corners[0] = 99;
        assert!(matches!(
            b.validate(),
            Err(ValidationError::CornerOutOfRange { .. })
        ));

        let mut b = m.clone();
        // Swap the twins of two pairs so ends disagree but symmetry holds.
        let (h0, h1) = (0usize, 1usize);
        let (t0, t1) = (b.twins[h0], b.twins[h1]);
        b.twins[h0] = t1;
        b.twins[t1 as usize] = h0 as u32;
        b.twins[h1] = t0;
        b.twins[t0 as usize] = h1 as u32;
        assert!(b.validate().is_err());

        let mut b = m.clone();
        b.outgoing.pop();
        assert!(matches!(b.validate(), Err(ValidationError::Sizes(_))));
    }
}
