//! Limit evaluation at vertices: Loop's limit positions and limit normals, and the Gouraud
//! (area-weighted) normals used for the butterfly scheme.

use glam::DVec3;
use subtrace_mesh::HalfEdgeMesh;

use crate::attribute::Attribute;
use crate::scheme::loop_scheme::{self, TangentMasks};
use crate::scheme::{VertexKind, VertexNeighbourhood};
use crate::star::{Star, ValenceTable, ring_sum};
use crate::uniform::Level;

/// Loop limit values (positions or any attribute) of every vertex of `level`.
///
/// # Panics
///
/// If `values.len()` is not the level's vertex count.
pub fn loop_limit_values<A: Attribute>(level: &Level, values: &[A]) -> Vec<A> {
    let mesh = &level.mesh;
    assert_eq!(values.len(), mesh.num_vertices());
    let no_tags = level.creases.is_empty();
    let mut star = Star::default();
    let mut ring: Vec<A> = Vec::new();
    let mut chis = ValenceTable::new(loop_scheme::chi);
    mesh.vertices()
        .map(|v| {
            if no_tags && !mesh.is_boundary_vertex(v) {
                // Fast path: smooth interior vertex, (1 − nχ) v + χ Σ v_j.
                let (sum, n) = ring_sum(mesh, v, values);
                let chi = chis.get(n);
                return A::zero()
                    .add_scaled(values[v.idx()], 1.0 - n as f64 * chi)
                    .add_scaled(sum, chi);
            }
            star.gather(mesh, &level.creases, v);
            if star.ring.is_empty() {
                return values[v.idx()];
            }
            ring.clear();
            ring.extend(star.ring.iter().map(|r| values[r.idx()]));
            loop_scheme::limit_position(&star.neighbourhood()).apply(values[v.idx()], &ring)
        })
        .collect()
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
pub fn loop_limit_normal(center: DVec3, ring: &[DVec3], nb: &VertexNeighbourhood) -> DVec3 {
    let n = match nb.kind {
        VertexKind::Smooth if !nb.boundary => interior_normal(ring),
        VertexKind::Crease { a, b } if nb.boundary => {
            debug_assert_eq!((a, b), (0, ring.len() - 1));
            sector_normal(center, ring)
        }
        VertexKind::Crease { a, b } => {
            let first: Vec<DVec3> = ring[a..=b].to_vec();
            let second: Vec<DVec3> = ring[b..].iter().chain(&ring[..=a]).copied().collect();
            sector_normal(center, &first).normalize_or_zero()
                + sector_normal(center, &second).normalize_or_zero()
        }
        _ => DVec3::ZERO,
    };
    n.try_normalize()
        .unwrap_or_else(|| ring_fan_normal(center, ring, nb.boundary).normalize_or_zero())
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

/// Unit Loop limit normals of every vertex of `level`, oriented with the faces.
pub fn loop_limit_normals(level: &Level) -> Vec<DVec3> {
    let mut star = Star::default();
    level
        .mesh
        .vertices()
        .map(|v| {
            star.gather(&level.mesh, &level.creases, v);
            let ring: Vec<DVec3> = star.ring.iter().map(|r| level.mesh.position(*r)).collect();
            loop_limit_normal(level.mesh.position(v), &ring, &star.neighbourhood())
        })
        .collect()
}

/// Unit Gouraud normals: the area-weighted average of the face normals around each vertex.
pub fn gouraud_normals(mesh: &HalfEdgeMesh) -> Vec<DVec3> {
    let tris: Vec<[u32; 3]> = mesh.triangles().collect();
    gouraud_normals_of(mesh.positions(), &tris)
}

/// Unit Gouraud normals of a triangle list: the area-weighted average of the face normals
/// around each vertex (zero for a vertex no triangle uses).
pub fn gouraud_normals_of(positions: &[DVec3], triangles: &[[u32; 3]]) -> Vec<DVec3> {
    let mut n = vec![DVec3::ZERO; positions.len()];
    for t in triangles {
        let [a, b, c] = t.map(|i| positions[i as usize]);
        let fn_ = (b - a).cross(c - a);
        for &i in t {
            n[i as usize] += fn_;
        }
    }
    n.into_iter().map(|x| x.normalize_or_zero()).collect()
}
