//! Scheme rules as pure mask functions over neighbourhood descriptions: they never see a
//! mesh (as OpenSubdiv's `sdc`). One file per scheme; this file holds what both share.
//!
//! A *ring* is the ordered list of a vertex's neighbours, counter-clockwise with the face
//! winding. An interior vertex's ring is cyclic; a boundary vertex's ring is open, running
//! from one boundary neighbour (position 0) to the other (position `valence - 1`).

pub mod butterfly_scheme;
pub mod loop_scheme;

use crate::attribute::Attribute;

/// The subdivision schemes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "lowercase")
)]
pub enum Scheme {
    /// Loop (1987), approximating, with Loop's original `beta`.
    Loop,
    /// The modified butterfly (Zorin, Schröder, Sweldens 1996), interpolating.
    Butterfly,
}

impl Scheme {
    /// Every scheme.
    pub const ALL: [Scheme; 2] = [Scheme::Loop, Scheme::Butterfly];

    /// The scheme's lowercase name (`loop`, `butterfly`).
    pub fn name(self) -> &'static str {
        match self {
            Scheme::Loop => "loop",
            Scheme::Butterfly => "butterfly",
        }
    }
}

/// Where a vertex sits with respect to creases. Boundary edges are creases.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VertexKind {
    /// No crease edge, or exactly one (a dart): the smooth rules.
    Smooth,
    /// Exactly two crease edges, to the ring neighbours at positions `a` and `b` (`a < b`).
    /// A boundary vertex of valence ≥ 3 is `Crease { a: 0, b: valence - 1 }`.
    Crease {
        /// Ring position of one crease neighbour.
        a: usize,
        /// Ring position of the other.
        b: usize,
    },
    /// Three or more crease edges, or a boundary vertex of valence 2: it stays put.
    Corner,
}

impl VertexKind {
    /// For a crease vertex whose ring is `ring`: the crease neighbour other than `other`, if
    /// `other` is one of its two crease neighbours (the crease curve continues through the
    /// vertex). `None` for smooth vertices and corners.
    pub fn other_crease_neighbour<T: Copy + PartialEq>(self, ring: &[T], other: T) -> Option<T> {
        match self {
            VertexKind::Crease { a, b } if ring[a] == other => Some(ring[b]),
            VertexKind::Crease { a, b } if ring[b] == other => Some(ring[a]),
            _ => None,
        }
    }
}

/// What a vertex mask needs to know of a vertex.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct VertexNeighbourhood {
    /// The number of ring neighbours.
    pub valence: usize,
    /// Whether the ring is open (the vertex lies on the boundary).
    pub boundary: bool,
    /// Crease classification.
    pub kind: VertexKind,
}

impl VertexNeighbourhood {
    /// An interior vertex without creases.
    pub fn smooth(valence: usize) -> Self {
        Self {
            valence,
            boundary: false,
            kind: VertexKind::Smooth,
        }
    }

    /// A boundary vertex without interior creases: a corner at valence 2, else a crease
    /// vertex between its two boundary neighbours.
    pub fn boundary(valence: usize) -> Self {
        let kind = if valence <= 2 {
            VertexKind::Corner
        } else {
            VertexKind::Crease {
                a: 0,
                b: valence - 1,
            }
        };
        Self {
            valence,
            boundary: true,
            kind,
        }
    }

    /// Classifies a vertex from its valence, whether it is on the boundary, and the ring
    /// positions of its crease edges (boundary edges included). With
    /// `sharp_boundary_corners`, a boundary vertex of valence 2 is a corner.
    pub fn classify(
        valence: usize,
        boundary: bool,
        crease_positions: &[usize],
        sharp_boundary_corners: bool,
    ) -> Self {
        let kind = match crease_positions {
            _ if boundary && valence <= 2 && sharp_boundary_corners => VertexKind::Corner,
            [] | [_] => VertexKind::Smooth,
            &[a, b] => VertexKind::Crease {
                a: a.min(b),
                b: a.max(b),
            },
            _ => VertexKind::Corner,
        };
        Self {
            valence,
            boundary,
            kind,
        }
    }
}

/// Weights on a ring, in the compact forms the schemes need.
#[derive(Clone, Debug, PartialEq)]
pub enum RingWeights {
    /// No ring term.
    None,
    /// The same weight on every neighbour.
    Uniform(f64),
    /// One weight on two neighbours (crease rules).
    Two {
        /// Ring position of the first.
        a: usize,
        /// Ring position of the second.
        b: usize,
        /// The weight on each.
        weight: f64,
    },
    /// One weight per neighbour.
    Dense(Vec<f64>),
}

/// A mask over a vertex and its ring: `center · v + Σ ring_j · v_j`.
#[derive(Clone, Debug, PartialEq)]
pub struct VertexMask {
    /// Weight on the vertex itself.
    pub center: f64,
    /// Weights on the ring.
    pub ring: RingWeights,
}

impl VertexMask {
    /// Applies the mask to a vertex value and its ring values (in ring order).
    #[inline]
    pub fn apply<A: Attribute>(&self, center: A, ring: &[A]) -> A {
        let acc = A::zero().add_scaled(center, self.center);
        match &self.ring {
            RingWeights::None => acc,
            RingWeights::Uniform(w) => ring.iter().fold(acc, |acc, &r| acc.add_scaled(r, *w)),
            // The two terms summed first: the same to the bit in either order, so whichever
            // of the two comes first in the ring (the hierarchy's fans of a crease vertex
            // start where their walk started).
            RingWeights::Two { a, b, weight } => acc.add_scaled(
                A::zero()
                    .add_scaled(ring[*a], *weight)
                    .add_scaled(ring[*b], *weight),
                1.0,
            ),
            RingWeights::Dense(w) => ring
                .iter()
                .zip(w)
                .fold(acc, |acc, (&r, &w)| acc.add_scaled(r, w)),
        }
    }

    /// The weights on the ring as a dense vector of `valence` entries.
    pub fn ring_weights(&self, valence: usize) -> Vec<f64> {
        match &self.ring {
            RingWeights::None => vec![0.0; valence],
            RingWeights::Uniform(w) => vec![*w; valence],
            RingWeights::Two { a, b, weight } => {
                let mut v = vec![0.0; valence];
                v[*a] += weight;
                v[*b] += weight;
                v
            }
            RingWeights::Dense(w) => w.clone(),
        }
    }

    /// The sum of all weights (one for a position mask, zero for a tangent mask).
    pub fn weight_sum(&self, valence: usize) -> f64 {
        self.center + self.ring_weights(valence).iter().sum::<f64>()
    }
}
