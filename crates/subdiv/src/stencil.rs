//! The one stencil path: the schemes' masks applied to the values a
//! [`crate::neighbourhood`] trait reads. Uniform refinement (over a half-edge mesh) and
//! adaptive refinement (over the hierarchy's fans) both call these, so a vertex made either
//! way gets the same arithmetic, and the same value to the last bit.

use std::sync::OnceLock;

use glam::DVec3;
use rustc_hash::FxHashMap;

use crate::attribute::Attribute;
use crate::neighbourhood::{EdgeNeighbours, EdgeRings, VertexNeighbours};
use crate::scheme::butterfly_scheme::{self, ButterflyEdge, ButterflyMask, End};
use crate::scheme::loop_scheme::{self, TangentMasks};
use crate::scheme::{Scheme, VertexKind, VertexNeighbourhood};

/// `f(n)` from `table`, made once for valences below 64 (each value takes a cosine).
fn tabulated(table: &'static OnceLock<[f64; 64]>, f: fn(usize) -> f64, n: usize) -> f64 {
    let t = table.get_or_init(|| std::array::from_fn(|n| if n == 0 { 0.0 } else { f(n) }));
    t.get(n).copied().unwrap_or_else(|| f(n))
}

/// Loop's `beta(n)`, tabulated for the valences meshes have.
fn beta(n: usize) -> f64 {
    static TABLE: OnceLock<[f64; 64]> = OnceLock::new();
    tabulated(&TABLE, loop_scheme::beta, n)
}

/// Loop's limit weight `chi(n)`, tabulated as [`beta`] is.
fn chi(n: usize) -> f64 {
    static TABLE: OnceLock<[f64; 64]> = OnceLock::new();
    tabulated(&TABLE, loop_scheme::chi, n)
}

/// [`loop_scheme::limit_position`] of `nb`, its smooth weight from the table.
fn limit_position_of(nb: &VertexNeighbourhood) -> crate::scheme::VertexMask {
    match nb.kind {
        VertexKind::Smooth if nb.valence > 0 => {
            loop_scheme::smooth_limit_position(nb.valence, chi(nb.valence))
        }
        _ => loop_scheme::limit_position(nb),
    }
}

/// Butterfly edge masks, made once per kind of edge (masks with ring weights allocate).
#[derive(Clone, Debug, Default)]
pub struct ButterflyMasks {
    masks: FxHashMap<ButterflyEdge, ButterflyMask>,
}

impl ButterflyMasks {
    /// The mask of `edge`.
    pub fn get(&mut self, edge: ButterflyEdge) -> &ButterflyMask {
        self.masks
            .entry(edge)
            .or_insert_with(|| butterfly_scheme::edge_point(&edge))
    }
}

/// The position one level finer of the vertex `n` (its *vertex point*): Loop's vertex
/// masks, or the vertex itself for the interpolating butterfly. `scratch` holds the ring
/// when a mask needs it gathered.
pub fn vertex_point<A: Attribute>(
    scheme: Scheme,
    n: &impl VertexNeighbours<A>,
    scratch: &mut Vec<A>,
) -> A {
    let centre = n.centre();
    match scheme {
        Scheme::Butterfly => centre,
        Scheme::Loop => {
            if n.is_smooth_interior() {
                // (1 − nβ) v + β Σ v_j, without gathering the ring; the sum in the ring's
                // fixed order, the same from every walk.
                let (sum, count) = n.ring_fixed().fold((A::zero(), 0usize), |(s, k), r| {
                    (s.add_scaled(r, 1.0), k + 1)
                });
                let b = beta(count);
                return A::zero()
                    .add_scaled(centre, 1.0 - count as f64 * b)
                    .add_scaled(sum, b);
            }
            scratch.clear();
            scratch.extend(n.ring());
            if scratch.is_empty() {
                return centre; // an isolated vertex
            }
            loop_scheme::vertex_point(&n.description()).apply(centre, scratch)
        }
    }
}

/// Loop's edge point of `e`: `3/8 (a + b) + 1/8 (c + d)`, or `1/2 (a + b)` on creases and
/// boundaries.
pub fn loop_edge_point<A: Attribute>(e: &impl EdgeNeighbours<A>) -> A {
    let (a, b) = e.ends();
    let crease = e.is_crease();
    let m = loop_scheme::edge_point(crease);
    let ab = A::zero().add_scaled(a, 1.0).add_scaled(b, 1.0);
    match e.opposite() {
        Some((c, d)) if !crease => {
            let cd = A::zero().add_scaled(c, 1.0).add_scaled(d, 1.0);
            A::zero().add_scaled(ab, m.ends).add_scaled(cd, m.opposite)
        }
        _ => A::zero().add_scaled(ab, m.ends),
    }
}

/// The butterfly's end description of a vertex.
fn end(nb: &VertexNeighbourhood) -> End {
    End {
        valence: nb.valence,
        smooth: !nb.boundary && nb.kind == VertexKind::Smooth,
    }
}

/// The modified butterfly's edge point of `e` (masks from `masks`).
pub fn butterfly_edge_point<A: Attribute>(e: &impl EdgeRings<A>, masks: &mut ButterflyMasks) -> A {
    let (a, b) = e.ends();
    if e.is_crease() {
        let (oa, ob) = e.outer();
        let mask = masks.get(ButterflyEdge::Crease {
            a_continues: oa.is_some(),
            b_continues: ob.is_some(),
        });
        let mut acc = A::zero().add_scaled(a, mask.a).add_scaled(b, mask.b);
        if let Some(oa) = oa {
            acc = acc.add_scaled(oa, mask.a_outer);
        }
        if let Some(ob) = ob {
            acc = acc.add_scaled(ob, mask.b_outer);
        }
        return acc;
    }
    let (nba, nbb) = e.end_descriptions();
    let mask = masks.get(ButterflyEdge::Interior {
        a: end(&nba),
        b: end(&nbb),
    });
    let mut acc = A::zero().add_scaled(a, mask.a).add_scaled(b, mask.b);
    if let Some((c, d)) = e.opposite() {
        acc = acc.add_scaled(c, mask.c).add_scaled(d, mask.d);
    }
    if !mask.a_ring.is_empty() {
        for (r, w) in e.a_ring().zip(&mask.a_ring) {
            acc = acc.add_scaled(r, *w);
        }
    }
    if !mask.b_ring.is_empty() {
        for (r, w) in e.b_ring().zip(&mask.b_ring) {
            acc = acc.add_scaled(r, *w);
        }
    }
    acc
}

/// The edge point (position one level finer) of `e` under `scheme`.
pub fn edge_point<A: Attribute>(
    scheme: Scheme,
    e: &impl EdgeRings<A>,
    masks: &mut ButterflyMasks,
) -> A {
    match scheme {
        Scheme::Loop => loop_edge_point(e),
        Scheme::Butterfly => butterfly_edge_point(e, masks),
    }
}

/// The description of `n` with its gathered ring's length as the valence.
fn described<A: Attribute>(n: &impl VertexNeighbours<A>, ring_len: usize) -> VertexNeighbourhood {
    if n.is_smooth_interior() {
        VertexNeighbourhood::smooth(ring_len)
    } else {
        n.description()
    }
}

/// Loop's limit position of the vertex `n`; `scratch` holds its ring.
pub fn loop_limit_position<A: Attribute>(n: &impl VertexNeighbours<A>, scratch: &mut Vec<A>) -> A {
    scratch.clear();
    scratch.extend(n.ring());
    if scratch.is_empty() {
        return n.centre();
    }
    limit_position_mask(n, scratch.len()).apply(n.centre(), scratch)
}

/// The limit position mask of `n`, whose ring has `ring_len` values: a dart's own, or the
/// one its description gives.
fn limit_position_mask<A: Attribute>(
    n: &impl VertexNeighbours<A>,
    ring_len: usize,
) -> crate::scheme::VertexMask {
    match n.dart() {
        Some(at) => loop_scheme::dart_limit_position(ring_len, at),
        None => limit_position_of(&described(n, ring_len)),
    }
}

/// Loop's unit limit normal of the vertex `n`; `scratch` holds its ring. See
/// [`loop_limit_normal_of_ring`].
pub fn loop_limit_normal(n: &impl VertexNeighbours<DVec3>, scratch: &mut Vec<DVec3>) -> DVec3 {
    scratch.clear();
    scratch.extend(n.ring());
    limit_normal(n, n.centre(), scratch)
}

/// The unit limit normal of `n`, whose ring values `ring` holds: a dart's own tangents, or
/// [`loop_limit_normal_of_ring`].
fn limit_normal(n: &impl VertexNeighbours<DVec3>, centre: DVec3, ring: &[DVec3]) -> DVec3 {
    if let Some(at) = n.dart() {
        let t = loop_scheme::dart_tangents(ring.len(), at);
        if let Some(normal) = apply_tangents(&t, centre, ring).try_normalize() {
            return normal;
        }
    }
    loop_limit_normal_of_ring(centre, ring, &described(n, ring.len()))
}

/// Loop's limit position and unit limit normal of the vertex `n`, its ring gathered once
/// into `scratch` (the same values as [`loop_limit_position`] and [`loop_limit_normal`]).
pub fn loop_limit(n: &impl VertexNeighbours<DVec3>, scratch: &mut Vec<DVec3>) -> (DVec3, DVec3) {
    scratch.clear();
    scratch.extend(n.ring());
    let centre = n.centre();
    let position = if scratch.is_empty() {
        centre
    } else {
        limit_position_mask(n, scratch.len()).apply(centre, scratch)
    };
    (position, limit_normal(n, centre, scratch))
}

/// [`loop_limit`] of a smooth inside vertex of valence 6 with no crease edge (every new
/// Loop edge point inside a smooth region), from its value and its ring's six: the same
/// masks and the same operations in the same order, so the same values to the bit, with
/// no description, mask or ring list made per vertex.
#[inline]
pub(crate) fn loop_limit_regular(centre: DVec3, ring: &[DVec3; 6]) -> (DVec3, DVec3) {
    let position = loop_scheme::smooth_limit_position(6, chi(6)).apply(centre, ring);
    let normal = interior_normal(ring)
        .try_normalize()
        .unwrap_or_else(|| ring_fan_normal(centre, ring, false).normalize_or_zero());
    (position, normal)
}

fn apply_tangents(t: &TangentMasks, center: DVec3, ring: &[DVec3]) -> DVec3 {
    let first: DVec3 = t.first.apply(center, ring);
    let second: DVec3 = t.second.apply(center, ring);
    first.cross(second)
}

/// The unit Loop limit normal at a vertex, from its position, its ring's positions (in
/// ring order) and its neighbourhood description. Smooth interior vertices use the interior
/// tangents; boundary and crease vertices the sector tangents of each fan between crease
/// edges (summed as unit vectors); corners (where the limit normal is not unique) the
/// area-weighted normal of the faces `(v, r_j, r_{j+1})` of the ring. Zero only for a fully
/// degenerate ring.
pub fn loop_limit_normal_of_ring(center: DVec3, ring: &[DVec3], nb: &VertexNeighbourhood) -> DVec3 {
    let n = match nb.kind {
        VertexKind::Smooth if !nb.boundary => interior_normal(ring),
        VertexKind::Crease { a, b } if nb.boundary => {
            debug_assert_eq!((a, b), (0, ring.len() - 1));
            sector_normal(center, ring)
        }
        VertexKind::Crease { a, b } => {
            let mut sides = Vec::with_capacity(2);
            loop_sector_normals(center, ring, false, &[a, b], &mut sides);
            sides.iter().sum()
        }
        _ => DVec3::ZERO,
    };
    n.try_normalize()
        .unwrap_or_else(|| ring_fan_normal(center, ring, nb.boundary).normalize_or_zero())
}

/// Loop's unit limit normal on each *side* of a vertex whose crease edges part its faces
/// into two or more sectors, where the limit surface has one tangent plane per sector
/// (`docs/algorithm.md`, "Limit evaluation"). `creases` are the ring positions whose edge
/// from the centre is a crease (boundary edges included), ascending; sector `s` holds the
/// faces `(centre, r_j, r_{j+1})` for `j` from `creases[s]` up to `creases[s + 1]`, and on an
/// interior vertex the last sector wraps round from the last crease to the first. `out` gets
/// one normal per sector, in that order; it is left empty when the faces form one sector
/// (no crease or a dart inside, a boundary vertex with no tagged edge).
///
/// - A crease vertex (two crease edges inside): each side's sector tangents
///   ([`loop_scheme::sector_tangents`]); [`loop_limit_normal_of_ring`] sums the two for its
///   vertex normal.
/// - A corner (three or more) keeps its position, and each crease curve leaves it along its
///   first control edge (the curve's end rule halves that edge at every level). A side of
///   one or two faces has no interior eigenvalue above the curves' 1/2, so its tangent plane
///   is spanned by its two crease edges `r_a − v` and `r_b − v` (where they are within about
///   3° of parallel, the side's area-weighted face normal stands in). A wider side has an
///   interior eigenvalue of 1/2 or more (`3/8 + 1/4 cos(π/m)` for `m` faces), where these
///   rules give no tangent plane the curves span (Biermann, Levin and Zorin 2000 change
///   the rules for that reason); it keeps the corner's own normal, as
///   [`loop_limit_normal_of_ring`] gives it.
pub fn loop_sector_normals(
    center: DVec3,
    ring: &[DVec3],
    boundary: bool,
    creases: &[usize],
    out: &mut Vec<DVec3>,
) {
    out.clear();
    let sectors = sector_count(boundary, creases);
    if sectors < 2 {
        return;
    }
    let n = ring.len();
    let corner = creases.len() > 2;
    let mut sector = Vec::with_capacity(n + 1);
    for s in 0..sectors {
        let (a, b) = (creases[s], creases[(s + 1) % creases.len()]);
        sector.clear();
        let mut j = a;
        loop {
            sector.push(ring[j]);
            if j == b && sector.len() > 1 {
                break;
            }
            j = (j + 1) % n;
        }
        let fan = || ring_fan_normal(center, &sector, true);
        let faces = sector.len() - 1;
        let normal = match (corner, faces) {
            (false, _) => sector_normal(center, &sector),
            (true, 3..) => {
                out.push(ring_fan_normal(center, ring, boundary).normalize_or_zero());
                continue;
            }
            (true, _) => {
                let (ea, eb) = (sector[0] - center, sector[faces] - center);
                let c = ea.cross(eb);
                if c.length() > 0.05 * ea.length() * eb.length() {
                    if c.dot(fan()) < 0.0 { -c } else { c }
                } else {
                    fan()
                }
            }
        };
        out.push(
            normal
                .try_normalize()
                .unwrap_or_else(|| fan().normalize_or_zero()),
        );
    }
}

/// The number of sectors the crease edges at ring positions `creases` (ascending, boundary
/// edges included) part a vertex's faces into: one fewer than the creases on the boundary
/// (the open ring does not wrap), as many inside; one for none or a single dart.
pub fn sector_count(boundary: bool, creases: &[usize]) -> usize {
    if boundary {
        creases.len().saturating_sub(1).max(1)
    } else {
        creases.len().max(1)
    }
}

/// The sector of face `j`, `(v, r_j, r_{j+1})`, among those of [`sector_count`]: sector `s`
/// starts at crease `creases[s]`, and on an interior vertex the faces before the first
/// crease belong to the last sector (it wraps round). 0 without creases.
pub fn sector_of_face(creases: &[usize], j: usize) -> usize {
    creases
        .iter()
        .rposition(|&c| c <= j)
        .unwrap_or(creases.len().saturating_sub(1))
}

/// `(Σ cos(2πj/n) v_j) × (Σ sin(2πj/n) v_j)`, as [`loop_scheme::interior_tangents`] gives,
/// without building the masks.
fn interior_normal(ring: &[DVec3]) -> DVec3 {
    let n = ring.len();
    let (mut t1, mut t2) = (DVec3::ZERO, DVec3::ZERO);
    if n == 6 {
        // The regular valence: cos and sin of multiples of 60°.
        const C: [f64; 6] = [1.0, 0.5, -0.5, -1.0, -0.5, 0.5];
        const S: f64 = 0.866_025_403_784_438_6;
        const SN: [f64; 6] = [0.0, S, S, 0.0, -S, -S];
        for j in 0..6 {
            t1 += C[j] * ring[j];
            t2 += SN[j] * ring[j];
        }
    } else {
        for (j, &r) in ring.iter().enumerate() {
            let (s, c) = (std::f64::consts::TAU * j as f64 / n as f64).sin_cos();
            t1 += c * r;
            t2 += s * r;
        }
    }
    t1.cross(t2)
}

fn sector_normal(center: DVec3, sector: &[DVec3]) -> DVec3 {
    match loop_scheme::sector_tangents(sector.len()) {
        Some(t) => apply_tangents(&t, center, sector),
        None => DVec3::ZERO,
    }
}

/// The area-weighted normal of the faces `(center, r_j, r_{j+1})` (unnormalised; the last
/// face wraps round unless the ring is open).
pub fn ring_fan_normal(center: DVec3, ring: &[DVec3], open: bool) -> DVec3 {
    let n = ring.len();
    let faces = if open { n.saturating_sub(1) } else { n };
    (0..faces)
        .map(|j| (ring[j] - center).cross(ring[(j + 1) % n] - center))
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::neighbourhood::RingValues;

    #[test]
    fn a_corners_sides_face_the_way_their_faces_do_even_past_half_a_turn() {
        // A corner in the plane z = 0 (a little raised at the corner), its ring at 0°, 170°,
        // 340° and 350°, creases at the first, third and fourth: one side of two faces
        // spanning 340°, whose crease edges' cross product points down, and two of one face.
        let ring: Vec<DVec3> = [0.0f64, 170.0, 340.0, 350.0]
            .iter()
            .map(|a| DVec3::new(a.to_radians().cos(), a.to_radians().sin(), 0.0))
            .collect();
        let centre = DVec3::new(0.0, 0.0, 0.05);
        let mut sides = Vec::new();
        loop_sector_normals(centre, &ring, false, &[0, 2, 3], &mut sides);
        assert_eq!(sides.len(), 3);
        for (s, n) in sides.iter().enumerate() {
            assert!(
                n.z > 0.9 && (n.length() - 1.0).abs() < 1e-12,
                "side {s}: {n}"
            );
        }
        // One side only: nothing to part.
        loop_sector_normals(centre, &ring, false, &[1], &mut sides);
        assert!(sides.is_empty());
        loop_sector_normals(centre, &ring, true, &[0, 3], &mut sides);
        assert!(sides.is_empty());
    }

    #[test]
    fn the_fast_paths_agree_with_the_masks() {
        for n in 3..=12 {
            let ring: Vec<DVec3> = (0..n)
                .map(|j| {
                    let a = std::f64::consts::TAU * j as f64 / n as f64;
                    DVec3::new(a.cos(), a.sin(), 0.1 * (j % 3) as f64)
                })
                .collect();
            let v = RingValues {
                centre: DVec3::new(0.1, -0.2, 0.3),
                ring: &ring,
                description: VertexNeighbourhood::smooth(n),
            };
            let mut scratch = Vec::new();
            let fast = vertex_point(Scheme::Loop, &v, &mut scratch);
            let mask =
                loop_scheme::vertex_point(&VertexNeighbourhood::smooth(n)).apply(v.centre, &ring);
            assert!((fast - mask).length() < 1e-15, "n = {n}");
            assert_eq!(vertex_point(Scheme::Butterfly, &v, &mut scratch), v.centre);
            assert!((beta(n) - loop_scheme::beta(n)).abs() == 0.0);
        }
        assert_eq!(beta(100), loop_scheme::beta(100));
    }

    #[test]
    fn tabulated_smooth_limit_masks_are_the_schemes_to_the_bit() {
        for n in 1..80 {
            let nb = VertexNeighbourhood::smooth(n);
            assert_eq!(
                limit_position_of(&nb),
                loop_scheme::limit_position(&nb),
                "n = {n}"
            );
            assert_eq!(chi(n).to_bits(), loop_scheme::chi(n).to_bits(), "n = {n}");
        }
        let crease = VertexNeighbourhood::classify(6, false, &[0, 3], false);
        assert_eq!(
            limit_position_of(&crease),
            loop_scheme::limit_position(&crease)
        );
    }
}
