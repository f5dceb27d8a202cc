//! Loop's scheme (C. Loop, 1987) with Loop's original `beta`: edge and vertex points, limit
//! positions and limit tangents, interior and on boundaries and creases. Pure functions of a
//! [`VertexNeighbourhood`]; they never see a mesh.
//!
//! - Edge point, smooth edge `(a, b)` with opposite vertices `c, d`: `3/8 (a + b) + 1/8 (c + d)`;
//!   crease or boundary edge: `1/2 (a + b)`.
//! - Vertex point, smooth, valence `n`: `(1 − nβ) v + β Σ v_j`,
//!   `β = (1/n) (5/8 − (3/8 + 1/4 cos(2π/n))²)`; crease (two crease neighbours `a, b`):
//!   `3/4 v + 1/8 (a + b)` (the cubic B-spline curve rule); corner: `v`.
//! - Limit position, smooth: `(1 − nχ) v + χ Σ v_j`, `χ = 1 / (3/(8β) + n)`; crease:
//!   `(a + 4v + b) / 6`; corner: `v`; a dart (one crease edge), whose crease edge's point
//!   is its midpoint, the 1-ring matrix's left eigenvector ([`dart_limit_position`]).
//! - Limit tangents, smooth: `Σ cos(2πj/n) v_j` and `Σ sin(2πj/n) v_j`, whose cross product
//!   is the normal, oriented with the faces. Crease and boundary: per sector (the fan
//!   between two crease edges), along the crease and across it ([`sector_tangents`]).

use std::f64::consts::{PI, TAU};

use super::{RingWeights, VertexKind, VertexMask, VertexNeighbourhood};

/// Loop's `beta(n) = (1/n) (5/8 − (3/8 + 1/4 cos(2π/n))²)`.
pub fn beta(n: usize) -> f64 {
    let n = n as f64;
    let c = 3.0 / 8.0 + 0.25 * (TAU / n).cos();
    (5.0 / 8.0 - c * c) / n
}

/// The limit weight `chi(n) = 1 / (3/(8 beta(n)) + n)` of each ring neighbour of a smooth
/// vertex.
pub fn chi(n: usize) -> f64 {
    1.0 / (3.0 / (8.0 * beta(n)) + n as f64)
}

/// The weights of an edge point: on each end and on each opposite vertex.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EdgeMask {
    /// Weight on each end `a`, `b`.
    pub ends: f64,
    /// Weight on each opposite vertex `c`, `d` (zero on creases).
    pub opposite: f64,
}

/// The edge point of an edge; `crease` for boundary and tagged edges.
pub fn edge_point(crease: bool) -> EdgeMask {
    if crease {
        EdgeMask {
            ends: 0.5,
            opposite: 0.0,
        }
    } else {
        EdgeMask {
            ends: 3.0 / 8.0,
            opposite: 1.0 / 8.0,
        }
    }
}

/// The vertex point (new position of an old vertex).
pub fn vertex_point(nb: &VertexNeighbourhood) -> VertexMask {
    match nb.kind {
        VertexKind::Smooth => {
            let b = beta(nb.valence);
            VertexMask {
                center: 1.0 - nb.valence as f64 * b,
                ring: RingWeights::Uniform(b),
            }
        }
        VertexKind::Crease { a, b } => VertexMask {
            center: 0.75,
            ring: RingWeights::Two {
                a,
                b,
                weight: 0.125,
            },
        },
        VertexKind::Corner => VertexMask {
            center: 1.0,
            ring: RingWeights::None,
        },
    }
}

/// The limit position of a vertex.
pub fn limit_position(nb: &VertexNeighbourhood) -> VertexMask {
    match nb.kind {
        VertexKind::Smooth => smooth_limit_position(nb.valence, chi(nb.valence)),
        VertexKind::Crease { a, b } => VertexMask {
            center: 4.0 / 6.0,
            ring: RingWeights::Two {
                a,
                b,
                weight: 1.0 / 6.0,
            },
        },
        VertexKind::Corner => VertexMask {
            center: 1.0,
            ring: RingWeights::None,
        },
    }
}

/// The limit position of a smooth vertex of valence `valence` whose limit weight is
/// `chi` ([`chi`]`(valence)`, passed in so that a caller may tabulate it).
pub fn smooth_limit_position(valence: usize, chi: f64) -> VertexMask {
    VertexMask {
        center: 1.0 - valence as f64 * chi,
        ring: RingWeights::Uniform(chi),
    }
}

/// The limit position of a *dart*: an interior vertex of valence `valence` with one crease
/// edge, to ring position `at`. The vertex follows the smooth rule but its crease edge's
/// point is the edge's midpoint, so the smooth limit mask does not hold; the limit is the
/// left eigenvector, for eigenvalue 1, of the 1-ring's subdivision matrix under these rules
/// (vertex: `1 − nβ, β, …`; the crease edge: `1/2, 1/2`; every other edge
/// `3/8, 3/8, 1/8, 1/8`), found by power iteration: its other eigenvalues are below 1 in
/// modulus (about 0.6 at most), and 400 steps take their share below 1e-80.
pub fn dart_limit_position(valence: usize, at: usize) -> VertexMask {
    let mut l = vec![0.0; valence + 1];
    l[0] = 1.0;
    let mut next = vec![0.0; valence + 1];
    for _ in 0..400 {
        dart_step(valence, at % valence, &l, &mut next);
        std::mem::swap(&mut l, &mut next);
    }
    let sum: f64 = l.iter().sum();
    VertexMask {
        center: l[0] / sum,
        ring: RingWeights::Dense(l[1..].iter().map(|w| w / sum).collect()),
    }
}

/// One step `next = l S` of a left vector `l = [centre, ring…]` through a dart's 1-ring
/// matrix `S` (valence `n`, crease edge to ring position `at`): row 0 of `S` is the vertex
/// point, row `1 + j` the edge point towards ring neighbour `j`.
fn dart_step(n: usize, at: usize, l: &[f64], next: &mut [f64]) {
    let b = beta(n);
    next.iter_mut().for_each(|x| *x = 0.0);
    next[0] += l[0] * (1.0 - n as f64 * b);
    for j in 0..n {
        next[1 + j] += l[0] * b;
        let w = l[1 + j];
        if j == at {
            next[0] += 0.5 * w;
            next[1 + j] += 0.5 * w;
        } else {
            next[0] += 0.375 * w;
            next[1 + j] += 0.375 * w;
            next[1 + (j + n - 1) % n] += 0.125 * w;
            next[1 + (j + 1) % n] += 0.125 * w;
        }
    }
}

/// The limit tangents of a dart (see [`dart_limit_position`]): the left eigenvectors of the
/// 1-ring matrix for its largest eigenvalues below 1, one mirror-symmetric about the crease
/// edge and one antisymmetric (the mirror through the crease maps the rules onto
/// themselves, so every eigenvector is one or the other), by power iteration from the
/// smooth tangents turned to the crease, `cos` and `sin` of `2π(j − at)/n`; their images'
/// cross product is the normal, oriented as the smooth tangents' is. Each iterate keeps a
/// zero sum, which removes eigenvalue 1's eigenvector (the limit position's mask) from it.
pub fn dart_tangents(valence: usize, at: usize) -> TangentMasks {
    let n = valence;
    let at = at % n;
    let mirror = |j: usize| (2 * at + n - j % n) % n;
    let angle = |j: usize| TAU * ((j + n - at) % n) as f64 / n as f64;
    let iterate = |start: Vec<f64>, sign: f64| {
        let mut l = start.clone();
        let mut next = vec![0.0; n + 1];
        for _ in 0..400 {
            dart_step(n, at, &l, &mut next);
            // Keep the symmetry class and a zero sum, which is no share of eigenvalue 1's
            // eigenvector (rounding would bring them in, and they would grow).
            for j in 0..n {
                l[1 + j] = 0.5 * (next[1 + j] + sign * next[1 + mirror(j)]);
            }
            l[0] = -l[1..].iter().sum::<f64>();
            let scale = l.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            l.iter_mut().for_each(|x| *x /= scale);
        }
        if l.iter().zip(&start).map(|(a, b)| a * b).sum::<f64>() < 0.0 {
            l.iter_mut().for_each(|x| *x = -*x);
        }
        VertexMask {
            center: l[0],
            ring: RingWeights::Dense(l[1..].to_vec()),
        }
    };
    let cos: Vec<f64> = (0..n).map(|j| angle(j).cos()).collect();
    let mut first = vec![-cos.iter().sum::<f64>()];
    first.extend(&cos);
    let mut second = vec![0.0];
    second.extend((0..n).map(|j| angle(j).sin()));
    TangentMasks {
        first: iterate(first, 1.0),
        second: iterate(second, -1.0),
    }
}

/// Two tangent masks whose images' cross product `first × second` is the limit normal,
/// oriented with the faces (weights sum to zero).
#[derive(Clone, Debug, PartialEq)]
pub struct TangentMasks {
    /// The first tangent.
    pub first: VertexMask,
    /// The second tangent.
    pub second: VertexMask,
}

/// The limit tangents of a smooth interior vertex of valence `n`.
pub fn interior_tangents(n: usize) -> TangentMasks {
    let angle = |j: usize| TAU * j as f64 / n as f64;
    TangentMasks {
        first: VertexMask {
            center: 0.0,
            ring: RingWeights::Dense((0..n).map(|j| angle(j).cos()).collect()),
        },
        second: VertexMask {
            center: 0.0,
            ring: RingWeights::Dense((0..n).map(|j| angle(j).sin()).collect()),
        },
    }
}

/// The limit tangents of a *sector*: a fan whose ring (positions `0..k`, counter-clockwise)
/// starts and ends on crease edges, as at a boundary vertex with `k` neighbours. `None`
/// for `k < 2`.
///
/// Along the crease: `r_0 − r_{k−1}` (the curve's tangent, eigenvalue 1/2). Across it: the
/// left eigenvector of the sector's subdivision matrix under *these* rules (crease vertex
/// `3/4, 1/8, 1/8`, crease edges `1/2, 1/2`, smooth edges `3/8, 3/8, 1/8, 1/8`) for the
/// eigenvalue `λ = 3/8 + 1/4 cos θ`, `θ = π/(k − 1)`: weight `sin(iθ)` on the interior
/// neighbour `i`, and on the vertex and on each crease neighbour the solution of the two
/// equations its columns give, `(λ − 1/2) l_0 − l_v/8 = sin θ / 8` and
/// `−l_0 + (λ − 3/4) l_v = 3/8 Σ sin(iθ)` (`docs/algorithm.md`, "Limit evaluation").
/// Hoppe et al.'s published mask (pbrt-v3 uses it) belongs to their modified boundary rules
/// and agrees with this one only for `k = 3, 4`. For `k = 2` (a corner, when corners are not
/// kept sharp) the across mask is `r_0 + r_1 − 2v`.
pub fn sector_tangents(k: usize) -> Option<TangentMasks> {
    if k < 2 {
        return None;
    }
    let mut along = vec![0.0; k];
    along[0] += 1.0;
    along[k - 1] -= 1.0;
    let (across_center, across) = if k == 2 {
        (-2.0, vec![1.0, 1.0])
    } else {
        let theta = PI / (k - 1) as f64;
        let lambda = 3.0 / 8.0 + 0.25 * theta.cos();
        let s: f64 = (1..k - 1).map(|i| (i as f64 * theta).sin()).sum();
        let det = (lambda - 0.5) * (lambda - 0.75) - 0.125;
        let l0 = (theta.sin() / 8.0 * (lambda - 0.75) + 0.125 * 0.375 * s) / det;
        let lv = ((lambda - 0.5) * 0.375 * s + theta.sin() / 8.0) / det;
        let mut w: Vec<f64> = (0..k).map(|i| (i as f64 * theta).sin()).collect();
        w[0] = l0;
        w[k - 1] = l0;
        (lv, w)
    };
    Some(TangentMasks {
        first: VertexMask {
            center: 0.0,
            ring: RingWeights::Dense(along),
        },
        second: VertexMask {
            center: across_center,
            ring: RingWeights::Dense(across),
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-12
    }

    #[test]
    fn position_masks_sum_to_one_for_every_valence_and_case() {
        for n in 3..=32 {
            let nb = VertexNeighbourhood::smooth(n);
            assert!(close(vertex_point(&nb).weight_sum(n), 1.0), "n={n}");
            assert!(close(limit_position(&nb).weight_sum(n), 1.0), "n={n}");
        }
        for n in 2..=32 {
            let nb = VertexNeighbourhood::boundary(n);
            assert!(close(vertex_point(&nb).weight_sum(n), 1.0));
            assert!(close(limit_position(&nb).weight_sum(n), 1.0));
        }
        let crease = VertexNeighbourhood::classify(7, false, &[1, 4], true);
        assert_eq!(crease.kind, VertexKind::Crease { a: 1, b: 4 });
        assert!(close(vertex_point(&crease).weight_sum(7), 1.0));
        let corner = VertexNeighbourhood::classify(7, false, &[1, 3, 5], true);
        assert_eq!(
            vertex_point(&corner),
            VertexMask {
                center: 1.0,
                ring: RingWeights::None
            }
        );
        for crease in [true, false] {
            let e = edge_point(crease);
            assert!(close(2.0 * e.ends + 2.0 * e.opposite, 1.0));
        }
    }

    #[test]
    fn regular_values() {
        // Valence 6: beta = 1/16, so the vertex point is 5/8 v + 1/16 Σ.
        assert!(close(beta(6), 1.0 / 16.0));
        let m = vertex_point(&VertexNeighbourhood::smooth(6));
        assert!(close(m.center, 10.0 / 16.0));
        // Valence 6 limit: chi = 1/12, center 1/2.
        let l = limit_position(&VertexNeighbourhood::smooth(6));
        assert!(close(l.center, 0.5));
        // Valence 3: Loop's beta(3) = 3/16.
        assert!(close(beta(3), 3.0 / 16.0));
        // The icosahedron's per-level contraction 5/8 − nβ at n = 5.
        assert!((5.0 / 8.0 - 5.0 * beta(5) - 0.204534).abs() < 1e-6);
        let b = vertex_point(&VertexNeighbourhood::boundary(4));
        assert_eq!(
            b.ring,
            RingWeights::Two {
                a: 0,
                b: 3,
                weight: 0.125
            }
        );
    }

    #[test]
    fn tangent_masks_sum_to_zero_and_are_rotation_symmetric() {
        for n in 3..=32 {
            let t = interior_tangents(n);
            assert!(t.first.weight_sum(n).abs() < 1e-12 && t.second.weight_sum(n).abs() < 1e-12);
            // Rotating the ring by one position rotates (first, second) by 2π/n.
            let (f, s) = (t.first.ring_weights(n), t.second.ring_weights(n));
            let a = TAU / n as f64;
            for j in 0..n {
                let jn = (j + 1) % n;
                assert!((f[jn] - (f[j] * a.cos() - s[j] * a.sin())).abs() < 1e-12);
            }
        }
        for k in 2..=32 {
            let t = sector_tangents(k).unwrap();
            assert!(t.first.weight_sum(k).abs() < 1e-12, "k={k}");
            assert!(t.second.weight_sum(k).abs() < 1e-12, "k={k}");
            // Mirror symmetry of the across mask.
            let w = t.second.ring_weights(k);
            for i in 0..k {
                assert!(close(w[i], w[k - 1 - i]));
            }
        }
        // k = 3 and k = 4 agree with Hoppe et al.'s masks (up to scale).
        let t3 = sector_tangents(3).unwrap().second;
        assert!(
            close(t3.center, -1.0)
                && t3
                    .ring_weights(3)
                    .iter()
                    .zip([0.0, 1.0, 0.0])
                    .all(|(a, b)| close(*a, b))
        );
        let t4 = sector_tangents(4).unwrap().second;
        let scale = 2.0 / t4.ring_weights(4)[1];
        assert!(close(t4.center * scale, -2.0));
        assert!(
            t4.ring_weights(4)
                .iter()
                .zip([-1.0, 2.0, 2.0, -1.0])
                .all(|(a, b)| close(a * scale, b))
        );
        // Symmetric masks: every smooth ring weight is the same, whatever the rotation.
        for n in 3..=32 {
            let w = vertex_point(&VertexNeighbourhood::smooth(n)).ring_weights(n);
            assert!(w.iter().all(|&x| close(x, w[0])));
        }
    }
}
