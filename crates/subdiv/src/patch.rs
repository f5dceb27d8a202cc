//! Stencils evaluated on the hierarchy: new positions, limit positions and normals, and
//! bounding volumes of one triangle, from the fans of its corners at its level. This is
//! where the hierarchy meets the masks of [`crate::scheme`], as [`crate::star`] is for a
//! half-edge mesh.
//!
//! Everything here reads only the level-`k` fans of a triangle's three corners, which the
//! existence rule guarantees for every triangle that is split (ALGORITHM.md §4,
//! consequence 3): the limit position and normal of an edge point made at level `k + 1` come
//! from its *virtual* level-`k + 1` ring, computed from those fans, never from neighbours
//! that may not exist yet.

use glam::DVec3;

use crate::bounds::BoundingVolume;
use crate::hierarchy::{Fan, Hierarchy, Tri};
use crate::limit::loop_limit_normal;
use crate::scheme::butterfly_scheme::{self, ButterflyEdge, End};
use crate::scheme::loop_scheme;
use crate::scheme::{Scheme, VertexKind, VertexNeighbourhood};

/// The three corner fans of one triangle at its level, with positions.
#[derive(Clone, Debug, Default)]
pub struct Patch {
    /// The fans of corners 0, 1, 2.
    pub fans: [Fan; 3],
}

impl Patch {
    /// Walks the three fans of `t`. `false` if one is incomplete.
    pub fn gather(&mut self, h: &Hierarchy, t: u32) -> bool {
        (0..3).all(|c| h.fan(t, c, &mut self.fans[c]))
    }
}

fn positions(h: &Hierarchy, ids: &[u32]) -> Vec<DVec3> {
    ids.iter().map(|&lv| h.pos(lv)).collect()
}

/// The position one level finer of the centre of `fan`.
pub fn vertex_point(h: &Hierarchy, fan: &Fan) -> DVec3 {
    let center = h.pos(fan.center);
    match h.scheme {
        Scheme::Butterfly => center,
        Scheme::Loop => {
            if !fan.boundary && fan.crease.iter().filter(|&&c| c).count() < 2 {
                // Smooth interior vertex: (1 − nβ) v + β Σ v_j, without gathering.
                let n = fan.ring.len();
                let b = loop_scheme::beta(n);
                let sum: DVec3 = fan.ring.iter().map(|&lv| h.pos(lv)).sum();
                return (1.0 - n as f64 * b) * center + b * sum;
            }
            let nb = fan.neighbourhood(h.sharp_boundary_corners);
            loop_scheme::vertex_point(&nb).apply(center, &positions(h, &fan.ring))
        }
    }
}

/// Loop's edge point of the edge from `fan`'s centre to its ring neighbour `j`.
fn loop_edge_in_fan(h: &Hierarchy, fan: &Fan, j: usize) -> DVec3 {
    let (a, b) = (h.pos(fan.center), h.pos(fan.ring[j]));
    let m = loop_scheme::edge_point(fan.crease[j]);
    if fan.crease[j] {
        return m.ends * (a + b);
    }
    let n = fan.ring.len();
    let (c, d) = (fan.ring[(j + n - 1) % n], fan.ring[(j + 1) % n]);
    m.ends * (a + b) + m.opposite * (h.pos(c) + h.pos(d))
}

fn rotated(ring: &[u32], start: usize) -> Vec<u32> {
    ring[start..]
        .iter()
        .chain(&ring[..start])
        .copied()
        .collect()
}

/// The edge point (position one level finer) of edge `j` of triangle `tri`, whose corner
/// fans are in `patch`.
///
/// # Panics
///
/// If the fans are not those of `tri`'s corners (a bug).
pub fn edge_point(h: &Hierarchy, tri: &Tri, patch: &Patch, j: usize) -> DVec3 {
    let (fa, fb) = (&patch.fans[j], &patch.fans[(j + 1) % 3]);
    let (a, b) = (tri.v[j], tri.v[(j + 1) % 3]);
    let ja = fa.position_of(b).expect("b is in a's ring");
    match h.scheme {
        Scheme::Loop => loop_edge_in_fan(h, fa, ja),
        Scheme::Butterfly => {
            let (nba, nbb) = (
                fa.neighbourhood(h.sharp_boundary_corners),
                fb.neighbourhood(h.sharp_boundary_corners),
            );
            let (pa, pb) = (h.pos(a), h.pos(b));
            if tri.is_crease(j) {
                let (oa, ob) = (
                    nba.kind.other_crease_neighbour(&fa.ring, b),
                    nbb.kind.other_crease_neighbour(&fb.ring, a),
                );
                let mask = butterfly_scheme::edge_point(&ButterflyEdge::Crease {
                    a_continues: oa.is_some(),
                    b_continues: ob.is_some(),
                });
                let mut p = mask.a * pa + mask.b * pb;
                if let Some(oa) = oa {
                    p += mask.a_outer * h.pos(oa);
                }
                if let Some(ob) = ob {
                    p += mask.b_outer * h.pos(ob);
                }
                return p;
            }
            let end = |f: &Fan, nb: &VertexNeighbourhood| End {
                valence: f.ring.len(),
                smooth: !f.boundary && nb.kind == VertexKind::Smooth,
            };
            let mask = butterfly_scheme::edge_point(&ButterflyEdge::Interior {
                a: end(fa, &nba),
                b: end(fb, &nbb),
            });
            let n = fa.ring.len();
            let c = fa.ring[(ja + 1) % n];
            let d = fa.ring[(ja + n - 1) % n];
            let mut p = mask.a * pa + mask.b * pb + mask.c * h.pos(c) + mask.d * h.pos(d);
            if !mask.a_ring.is_empty() {
                for (lv, w) in rotated(&fa.ring, ja).iter().zip(&mask.a_ring) {
                    p += *w * h.pos(*lv);
                }
            }
            if !mask.b_ring.is_empty() {
                let jb = fb.position_of(a).expect("a is in b's ring");
                for (lv, w) in rotated(&fb.ring, jb).iter().zip(&mask.b_ring) {
                    p += *w * h.pos(*lv);
                }
            }
            p
        }
    }
}

/// The limit position and unit normal of a vertex whose fan is complete at its level
/// (Loop), or its position and zero (butterfly: normals come from the tessellation).
pub fn vertex_limit(h: &Hierarchy, fan: &Fan) -> (DVec3, DVec3) {
    let center = h.pos(fan.center);
    match h.scheme {
        Scheme::Butterfly => (center, DVec3::ZERO),
        Scheme::Loop => {
            let nb = fan.neighbourhood(h.sharp_boundary_corners);
            let ring = positions(h, &fan.ring);
            (
                loop_scheme::limit_position(&nb).apply(center, &ring),
                loop_limit_normal(center, &ring, &nb),
            )
        }
    }
}

/// The limit position and normal of the edge point `m` of edge `j` of `tri` (position
/// `m_pos`), from its virtual level-`k + 1` ring `[b', bc, ca, a', ad, bd]` (or
/// `[b', bc, ca, a']` on the boundary), computed from the level-`k` fans in `patch`.
pub fn edge_point_limit(
    h: &Hierarchy,
    tri: &Tri,
    patch: &Patch,
    j: usize,
    m_pos: DVec3,
) -> (DVec3, DVec3) {
    if h.scheme == Scheme::Butterfly {
        return (m_pos, DVec3::ZERO);
    }
    let (fa, fb) = (&patch.fans[j], &patch.fans[(j + 1) % 3]);
    let (a, b, c) = (tri.v[j], tri.v[(j + 1) % 3], tri.v[(j + 2) % 3]);
    let ja = fa.position_of(b).expect("b in a's ring");
    let jb = fb.position_of(a).expect("a in b's ring");
    let na = fa.ring.len();
    let nbn = fb.ring.len();
    let a1 = vertex_point(h, fa);
    let b1 = vertex_point(h, fb);
    let bc = loop_edge_in_fan(h, fb, fb.position_of(c).expect("c in b's ring"));
    let ca = loop_edge_in_fan(h, fa, fa.position_of(c).expect("c in a's ring"));
    let boundary = tri.boundary & (1 << j) != 0;
    let mut ring = [b1, bc, ca, a1, DVec3::ZERO, DVec3::ZERO];
    let len = if boundary {
        4
    } else {
        // d: across the edge, before b in a's ring (and after a in b's).
        let d_in_a = (ja + na - 1) % na;
        let d_in_b = (jb + 1) % nbn;
        ring[4] = loop_edge_in_fan(h, fa, d_in_a);
        ring[5] = loop_edge_in_fan(h, fb, d_in_b);
        6
    };
    let ring = &ring[..len];
    let creases: &[usize] = if tri.is_crease(j) { &[0, 3] } else { &[] };
    let nb = VertexNeighbourhood::classify(len, boundary, creases, h.sharp_boundary_corners);
    (
        loop_scheme::limit_position(&nb).apply(m_pos, ring),
        loop_limit_normal(m_pos, ring, &nb),
    )
}

/// `B(t)` of a triangle whose corner fans are complete (see [`crate::bounds`]).
pub fn bounding_volume(h: &Hierarchy, tri: &Tri, patch: &Patch) -> BoundingVolume {
    let corners = tri.v.map(|lv| h.pos(lv));
    match h.scheme {
        Scheme::Loop => {
            let points = || {
                corners.iter().copied().chain(
                    patch
                        .fans
                        .iter()
                        .flat_map(|f| f.ring.iter().map(|&lv| h.pos(lv))),
                )
            };
            let vol = BoundingVolume::of_points(points()).expect("three corners");
            match (corners[1] - corners[0])
                .cross(corners[2] - corners[0])
                .try_normalize()
            {
                Some(n) => vol.with_slab(n, points()),
                None => vol,
            }
        }
        Scheme::Butterfly => {
            let mut detail: f64 = 0.0;
            let mut pts = corners.to_vec();
            for j in 0..3 {
                let e = edge_point(h, tri, patch, j);
                detail = detail.max((e - 0.5 * (corners[j] + corners[(j + 1) % 3])).length());
                pts.push(e);
            }
            // δ* = 2 × the largest detail; the later details sum to at most δ* ρ/(1 − ρ)
            // with ρ = 1/2 (module docs of `bounds`).
            BoundingVolume::of_points(pts)
                .expect("six points")
                .grown(2.0 * detail)
        }
    }
}
