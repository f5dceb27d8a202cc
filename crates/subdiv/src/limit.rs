//! Limit evaluation, through the stencils of [`crate::stencil`]: Loop's limit positions and
//! normals of every vertex of a uniform level, of a hierarchy vertex from its fan, and of a
//! new edge point from its virtual ring; and the Gouraud (area-weighted) normals used for
//! the butterfly scheme.

use glam::DVec3;
use subtrace_mesh::HalfEdgeMesh;

use crate::attribute::Attribute;
use crate::fan::{Fan, FanEdge, FanVertex};
use crate::hierarchy::{Hierarchy, Sides, Tri};
use crate::level::Level;
use crate::neighbourhood::RingValues;
use crate::scheme::{Scheme, VertexNeighbourhood};
use crate::star::{SmoothVertex, Star, StarVertex};
use crate::stencil;

/// The limit position and unit normal of a hierarchy vertex whose fan is complete at its
/// level (Loop), or its position and zero (butterfly: normals come from the tessellation).
pub fn vertex_limit(h: &Hierarchy, fan: &Fan, scratch: &mut Vec<DVec3>) -> (DVec3, DVec3) {
    let n = FanVertex { h, fan };
    match h.scheme {
        Scheme::Butterfly => (h.pos(fan.center), DVec3::ZERO),
        Scheme::Loop => stencil::loop_limit(&n, scratch),
    }
}

/// The limit position and normal of the edge point `m` of edge `j` of `tri` (at position
/// `m_pos`), from its virtual level-`k + 1` ring `[b', bc, ca, a', ad, bd]` (or
/// `[b', bc, ca, a']` on the boundary), computed from the level-`k` corner fans `fans`
/// of `tri`, never from neighbours that may not exist yet (`docs/algorithm.md`, "The
/// existence rule", consequence 3).
///
/// # Panics
///
/// If the fans are not those of `tri`'s corners (a bug).
pub fn edge_point_limit(
    h: &Hierarchy,
    tri: &Tri,
    fans: &[Fan; 3],
    j: usize,
    m_pos: DVec3,
    scratch: &mut Vec<DVec3>,
) -> (DVec3, DVec3) {
    if h.scheme == Scheme::Butterfly {
        return (m_pos, DVec3::ZERO);
    }
    let (ring, len) = virtual_ring(h, tri, fans, j, scratch);
    let boundary = tri.is_boundary(j);
    let creases: &[usize] = if tri.is_crease(j) { &[0, 3] } else { &[] };
    let n = RingValues {
        centre: m_pos,
        ring: &ring[..len],
        description: VertexNeighbourhood::classify(
            len,
            boundary,
            creases,
            h.sharp_boundary_corners,
        ),
    };
    stencil::loop_limit(&n, scratch)
}

/// The unit limit normals on the two sides of the edge point of edge `j` of `tri` (at
/// `m_pos`) when that edge lies on a tagged crease inside the mesh (Loop): `[tri's side, the
/// other side]`, from the same virtual ring as [`edge_point_limit`]. `None` for any other
/// edge, and for the butterfly.
///
/// # Panics
///
/// If the fans are not those of `tri`'s corners (a bug).
pub fn edge_point_sides(
    h: &Hierarchy,
    tri: &Tri,
    fans: &[Fan; 3],
    j: usize,
    m_pos: DVec3,
    scratch: &mut Vec<DVec3>,
) -> Option<[DVec3; 2]> {
    if h.scheme == Scheme::Butterfly || !tri.is_crease(j) || tri.is_boundary(j) {
        return None;
    }
    let (ring, len) = virtual_ring(h, tri, fans, j, scratch);
    stencil::loop_sector_normals(m_pos, &ring[..len], false, &[0, 3], scratch);
    Some([scratch[0], scratch[1]])
}

/// The unit limit normal of each side of a base-mesh vertex whose crease edges part its fan
/// `fan` into two or more sectors, paired with the fan's triangles: one `(triangle, normal)`
/// per triangle of the fan (Loop; empty for one sector and for the butterfly).
pub fn vertex_sides(h: &Hierarchy, fan: &Fan, scratch: &mut Vec<DVec3>) -> Sides {
    if h.scheme == Scheme::Butterfly {
        return Vec::new();
    }
    let creases: Vec<usize> = (0..fan.ring.len()).filter(|&j| fan.crease[j]).collect();
    let ring: Vec<DVec3> = fan.ring.iter().map(|&r| h.pos(r)).collect();
    stencil::loop_sector_normals(h.pos(fan.center), &ring, fan.boundary, &creases, scratch);
    if scratch.is_empty() {
        return Vec::new();
    }
    let last = creases.len() - 1;
    fan.tris
        .iter()
        .enumerate()
        .map(|(j, &(t, _))| {
            // Face j lies in the sector that starts at the last crease at or before j.
            let s = creases.iter().rposition(|&c| c <= j).unwrap_or(last);
            (t, scratch[s])
        })
        .collect()
}

/// The virtual level-`k + 1` ring of the edge point of edge `j` of `tri` and its length
/// (6 inside, 4 on the boundary).
fn virtual_ring(
    h: &Hierarchy,
    tri: &Tri,
    fans: &[Fan; 3],
    j: usize,
    scratch: &mut Vec<DVec3>,
) -> ([DVec3; 6], usize) {
    let (fa, fb) = (&fans[j], &fans[(j + 1) % 3]);
    let (a, b, c) = (tri.v[j], tri.v[(j + 1) % 3], tri.v[(j + 2) % 3]);
    let ja = fa.position_of(b).expect("b in a's ring");
    let jb = fb.position_of(a).expect("a in b's ring");
    let (na, nbn) = (fa.ring.len(), fb.ring.len());
    let a1 = stencil::vertex_point(Scheme::Loop, &FanVertex { h, fan: fa }, scratch);
    let b1 = stencil::vertex_point(Scheme::Loop, &FanVertex { h, fan: fb }, scratch);
    let edge = |fan: &Fan, j: usize| stencil::loop_edge_point(&FanEdge { h, fan, j });
    let bc = edge(fb, fb.position_of(c).expect("c in b's ring"));
    let ca = edge(fa, fa.position_of(c).expect("c in a's ring"));
    let mut ring = [b1, bc, ca, a1, DVec3::ZERO, DVec3::ZERO];
    if tri.is_boundary(j) {
        return (ring, 4);
    }
    // d: across the edge, before b in a's ring (and after a in b's).
    ring[4] = edge(fa, (ja + na - 1) % na);
    ring[5] = edge(fb, (jb + 1) % nbn);
    (ring, 6)
}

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
    let mut scratch: Vec<A> = Vec::new();
    mesh.vertices()
        .map(|v| {
            if no_tags && !mesh.is_boundary_vertex(v) {
                return stencil::loop_limit_position(
                    &SmoothVertex { mesh, v, values },
                    &mut scratch,
                );
            }
            star.gather(mesh, &level.creases, v);
            let n = StarVertex {
                star: &star,
                v,
                values,
            };
            stencil::loop_limit_position(&n, &mut scratch)
        })
        .collect()
}

/// Unit Loop limit normals of every vertex of `level`, oriented with the faces.
pub fn loop_limit_normals(level: &Level) -> Vec<DVec3> {
    let mesh = &level.mesh;
    let values = mesh.positions();
    let mut star = Star::default();
    let mut scratch = Vec::new();
    mesh.vertices()
        .map(|v| {
            star.gather(mesh, &level.creases, v);
            let n = StarVertex {
                star: &star,
                v,
                values,
            };
            stencil::loop_limit_normal(&n, &mut scratch)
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
