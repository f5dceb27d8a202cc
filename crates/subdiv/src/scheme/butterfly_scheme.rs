//! The modified butterfly scheme (Zorin, Schröder, Sweldens 1996), interpolating: old
//! vertices keep their positions; every edge gets an edge point from a mask that depends on
//! its ends. Pure functions; they never see a mesh.
//!
//! # Points of an edge mask
//!
//! For the edge `(a, b)` with the face `(a, b, c)` on its left and `(b, a, d)` on its right:
//! `a`, `b`, `c`, `d`; `a`'s ring counter-clockwise *starting at `b`* (so `c` is at position
//! 1 and `d` at position `K_a − 1`), `b`'s ring starting at `a` (`d` at 1, `c` at `K_b − 1`);
//! and on creases each end's other crease neighbour (`a_outer`, `b_outer`).
//!
//! # Rules
//!
//! Interior edges whose both ends are *smooth* (interior, at most one crease edge):
//! - both of valence 6: the ten-point stencil `1/2 (a + b) + 1/8 (c + d) − 1/16 (wings)`;
//! - one of valence `K ≠ 6`: `3/4 v + Σ w_j s_j` over that end's ring, `K = 3: 5/12, −1/12,
//!   −1/12`; `K = 4: 3/8, 0, −1/8, 0`; `K ≥ 5: w_j = (1/K)(1/4 + cos(2πj/K) + 1/2 cos(4πj/K))`;
//! - both extraordinary: the average of the two.
//!
//! Boundary and crease edges: the four-point rule `−1/16, 9/16, 9/16, −1/16` along the
//! crease curve. Where the curve ends at `a` (a corner, or a dart's single crease edge) the
//! missing point is extrapolated as `2a − b`, which keeps the rule exact on straight lines.
//!
//! Near boundaries and creases (our choice, after Zorin's thesis, which also switches to
//! one-sided rules there): an interior edge with one smooth end uses that end's `K`-rule
//! alone (its ring is complete); an interior edge with neither end smooth uses
//! `3/8 (a + b) + 1/8 (c + d)`. All masks are affine (weights sum to one), old vertices never
//! move, and every edge point depends only on the edge's neighbourhood, so the surface stays
//! interpolating and continuous; `tests/butterfly_boundary.rs` checks continuity numerically.

use std::f64::consts::TAU;

/// One end of an interior edge.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct End {
    /// Its valence.
    pub valence: usize,
    /// Interior with at most one crease edge, so its whole ring takes part.
    pub smooth: bool,
}

/// What a butterfly edge mask needs to know of an edge.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ButterflyEdge {
    /// An interior (non-crease) edge.
    Interior {
        /// The end `a`.
        a: End,
        /// The end `b`.
        b: End,
    },
    /// A boundary or crease edge.
    Crease {
        /// Whether `a` has another crease edge that continues the curve.
        a_continues: bool,
        /// Whether `b` does.
        b_continues: bool,
    },
}

/// Weights of a butterfly edge point over the points named in the module docs.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ButterflyMask {
    /// Weight on `a`.
    pub a: f64,
    /// Weight on `b`.
    pub b: f64,
    /// Weight on `c`.
    pub c: f64,
    /// Weight on `d`.
    pub d: f64,
    /// Weights on `a`'s ring from `b` (empty: unused).
    pub a_ring: Vec<f64>,
    /// Weights on `b`'s ring from `a` (empty: unused).
    pub b_ring: Vec<f64>,
    /// Weight on `a`'s other crease neighbour.
    pub a_outer: f64,
    /// Weight on `b`'s other crease neighbour.
    pub b_outer: f64,
}

impl ButterflyMask {
    /// The sum of all weights (one, for an affine mask).
    pub fn weight_sum(&self) -> f64 {
        self.a
            + self.b
            + self.c
            + self.d
            + self.a_ring.iter().sum::<f64>()
            + self.b_ring.iter().sum::<f64>()
            + self.a_outer
            + self.b_outer
    }

    fn scaled_sum(mut self, other: Self, s: f64) -> Self {
        let add = |x: &mut Vec<f64>, y: Vec<f64>| {
            if x.is_empty() {
                *x = vec![0.0; y.len()];
            }
            for (a, b) in x.iter_mut().zip(y) {
                *a += b;
            }
        };
        self.a += other.a;
        self.b += other.b;
        self.c += other.c;
        self.d += other.d;
        add(&mut self.a_ring, other.a_ring);
        add(&mut self.b_ring, other.b_ring);
        self.a_outer += other.a_outer;
        self.b_outer += other.b_outer;
        self.a *= s;
        self.b *= s;
        self.c *= s;
        self.d *= s;
        self.a_ring
            .iter_mut()
            .chain(self.b_ring.iter_mut())
            .for_each(|w| *w *= s);
        self.a_outer *= s;
        self.b_outer *= s;
        self
    }
}

/// The ring weights `w_j` of the one-sided rule at an end of valence `k`, `j = 0` at the
/// other end of the edge. The end itself has weight `3/4`.
pub fn one_sided_weights(k: usize) -> Vec<f64> {
    match k {
        3 => vec![5.0 / 12.0, -1.0 / 12.0, -1.0 / 12.0],
        4 => vec![3.0 / 8.0, 0.0, -1.0 / 8.0, 0.0],
        _ => {
            let kf = k as f64;
            (0..k)
                .map(|j| {
                    let t = TAU * j as f64 / kf;
                    (0.25 + t.cos() + 0.5 * (2.0 * t).cos()) / kf
                })
                .collect()
        }
    }
}

fn one_sided_at_a(k: usize) -> ButterflyMask {
    ButterflyMask {
        a: 0.75,
        a_ring: one_sided_weights(k),
        ..ButterflyMask::default()
    }
}

fn one_sided_at_b(k: usize) -> ButterflyMask {
    ButterflyMask {
        b: 0.75,
        b_ring: one_sided_weights(k),
        ..ButterflyMask::default()
    }
}

/// The ten-point stencil of an edge between two regular (valence 6) vertices.
fn ten_point() -> ButterflyMask {
    let wings = vec![0.0, 0.0, -1.0 / 16.0, 0.0, -1.0 / 16.0, 0.0];
    ButterflyMask {
        a: 0.5,
        b: 0.5,
        c: 0.125,
        d: 0.125,
        a_ring: wings.clone(),
        b_ring: wings,
        ..ButterflyMask::default()
    }
}

/// The edge-point mask of an edge.
pub fn edge_point(edge: &ButterflyEdge) -> ButterflyMask {
    match *edge {
        ButterflyEdge::Interior { a, b } => match (a.smooth, b.smooth) {
            (true, true) => match (a.valence == 6, b.valence == 6) {
                (true, true) => ten_point(),
                (false, true) => one_sided_at_a(a.valence),
                (true, false) => one_sided_at_b(b.valence),
                (false, false) => {
                    one_sided_at_a(a.valence).scaled_sum(one_sided_at_b(b.valence), 0.5)
                }
            },
            (true, false) => one_sided_at_a(a.valence),
            (false, true) => one_sided_at_b(b.valence),
            (false, false) => ButterflyMask {
                a: 0.375,
                b: 0.375,
                c: 0.125,
                d: 0.125,
                ..ButterflyMask::default()
            },
        },
        ButterflyEdge::Crease {
            a_continues,
            b_continues,
        } => {
            let mut m = ButterflyMask {
                a: 9.0 / 16.0,
                b: 9.0 / 16.0,
                ..ButterflyMask::default()
            };
            // Missing outer point at an end e: −1/16 (2e − other).
            if a_continues {
                m.a_outer = -1.0 / 16.0;
            } else {
                m.a -= 2.0 / 16.0;
                m.b += 1.0 / 16.0;
            }
            if b_continues {
                m.b_outer = -1.0 / 16.0;
            } else {
                m.b -= 2.0 / 16.0;
                m.a += 1.0 / 16.0;
            }
            m
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn end(valence: usize, smooth: bool) -> End {
        End { valence, smooth }
    }

    #[test]
    fn masks_sum_to_one_for_every_case() {
        for ka in 3..=32 {
            assert!(
                (0.75 + one_sided_weights(ka).iter().sum::<f64>() - 1.0).abs() < 1e-12,
                "K={ka}"
            );
            for kb in 3..=32 {
                for sa in [true, false] {
                    for sb in [true, false] {
                        let m = edge_point(&ButterflyEdge::Interior {
                            a: end(ka, sa),
                            b: end(kb, sb),
                        });
                        assert!((m.weight_sum() - 1.0).abs() < 1e-12, "{ka} {kb} {sa} {sb}");
                    }
                }
            }
        }
        for ac in [true, false] {
            for bc in [true, false] {
                let m = edge_point(&ButterflyEdge::Crease {
                    a_continues: ac,
                    b_continues: bc,
                });
                assert!((m.weight_sum() - 1.0).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn regular_values() {
        assert_eq!(
            edge_point(&ButterflyEdge::Interior {
                a: end(6, true),
                b: end(6, true)
            }),
            ten_point()
        );
        // The K-formula at K = 6 reproduces the regular butterfly's weights on one ring:
        // 3/4 on the end, 7/24 on the other end, 1/12 on c and d, −1/12 and −1/24 beyond.
        let w = one_sided_weights(6);
        let want = [
            7.0 / 24.0,
            1.0 / 12.0,
            -1.0 / 12.0,
            -1.0 / 24.0,
            -1.0 / 12.0,
            1.0 / 12.0,
        ];
        for (a, b) in w.iter().zip(want) {
            assert!((a - b).abs() < 1e-12);
        }
        let m = edge_point(&ButterflyEdge::Crease {
            a_continues: true,
            b_continues: true,
        });
        assert_eq!(
            (m.a, m.b, m.a_outer, m.b_outer),
            (9.0 / 16.0, 9.0 / 16.0, -1.0 / 16.0, -1.0 / 16.0)
        );
    }

    #[test]
    fn swapping_the_ends_swaps_the_mask() {
        for ka in 3..=12 {
            for kb in 3..=12 {
                let m = edge_point(&ButterflyEdge::Interior {
                    a: end(ka, true),
                    b: end(kb, true),
                });
                let n = edge_point(&ButterflyEdge::Interior {
                    a: end(kb, true),
                    b: end(ka, true),
                });
                assert_eq!((m.a, m.c, &m.a_ring), (n.b, n.d, &n.b_ring));
            }
        }
        // The one-sided weights are symmetric under reflection j -> K - j.
        for k in 3..=32 {
            let w = one_sided_weights(k);
            for j in 1..k {
                assert!((w[j] - w[k - j]).abs() < 1e-12);
            }
        }
    }
}
