//! Limit evaluation, through the stencils of [`crate::stencil`]: Loop's limit positions and
//! normals of every vertex of a uniform level, of a hierarchy vertex from its fan, and of a
//! new edge point from its virtual ring; and the Gouraud (area-weighted) normals used for
//! the butterfly scheme.

use glam::DVec3;
use subtrace_mesh::HalfEdgeMesh;

use crate::attribute::Attribute;
use crate::fan::{Fan, FanEdge, FanVertex, ring_next, ring_prev};
use crate::hierarchy::{Hierarchy, Sides, Tri, map3};
use crate::level::Level;
use crate::neighbourhood::{EdgeValues, RingValues};
use crate::recent_points::{Forget, Recall};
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

/// The sides of a base-mesh vertex whose crease edges part its fan `fan` into two or more
/// sectors: the side of each of the fan's triangles (level 0: base triangles) and, for Loop,
/// each side's unit limit normal. `None` for one sector.
pub fn vertex_sides(h: &Hierarchy, fan: &Fan, scratch: &mut Vec<DVec3>) -> Option<Sides> {
    let creases = fan.sides()?;
    let normals = match h.scheme {
        Scheme::Loop => {
            let ring: Vec<DVec3> = fan.ring.iter().map(|&r| h.pos(r)).collect();
            stencil::loop_sector_normals(h.pos(fan.center), &ring, fan.boundary, &creases, scratch);
            scratch.clone()
        }
        Scheme::Butterfly => Vec::new(),
    };
    let of_base = fan
        .tris
        .iter()
        .enumerate()
        .map(|(j, &(t, _))| (t, stencil::sector_of_face(&creases, j) as u8))
        .collect();
    Some(Sides { of_base, normals })
}

/// Loop's level-`k + 1` points of leaf `tri` from its corner fans `fans`: the vertex points
/// of its corners, the edge points of its edges, and for each edge `need`ed the limit
/// position and normal of its edge point, from the edge point's virtual ring `[b', bc, ca,
/// a', ad, bd]` (`[b', bc, ca, a']` on the boundary), and on a tagged crease inside the
/// mesh the normals of its two sides (`stencil::loop_sector_normals`).
///
/// An edge point is the same value, bit for bit, whichever of its two triangles makes it
/// ([`crate::stencil::loop_edge_point`]: its sums `a + b` and `c + d` do not depend on the
/// order of their terms), and so is a vertex point, whichever fan of its vertex it is made
/// from (the smooth rule sums the ring in its fixed order,
/// [`crate::neighbourhood::VertexNeighbours::ring_fixed`]; the crease rule adds its two
/// ring terms before the centre, and the corner rule has none). So a split reads the points
/// its split neighbours made: the edge points of their shared edges and the vertex points
/// of corners whose finer vertex exists, and makes only the others. Which split makes a
/// point does not change its value; a new edge point's limit is made by the split that
/// makes the point, and the splits' order is fixed, so the hierarchy is the same for any
/// number of threads.
#[derive(Clone, Copy, Debug, Default)]
pub struct NextLevel {
    /// The vertex points of corners 0, 1, 2.
    pub corners: [DVec3; 3],
    /// The edge points of edges 0, 1, 2 (edge `j` from corner `j` to `j + 1`).
    pub edges: [DVec3; 3],
    /// Per needed edge, its edge point's limit position and unit normal.
    pub limits: [Option<(DVec3, DVec3)>; 3],
    /// Per needed edge on a tagged crease inside the mesh, its sides' normals: `[tri's side,
    /// the other side]`.
    pub sides: [Option<[DVec3; 2]>; 3],
}

impl NextLevel {
    /// The level-`k + 1` points of `tri` (Loop) and the limits of the edges in `need`. An
    /// edge point in `made` (a split neighbour's, the same value: see above) is read, not
    /// made again.
    ///
    /// # Panics
    ///
    /// If the fans are not those of `tri`'s corners (a bug).
    pub fn of(
        h: &Hierarchy,
        tri: &Tri,
        fans: &[Fan; 3],
        need: [bool; 3],
        made: [Option<DVec3>; 3],
        scratch: &mut Vec<DVec3>,
    ) -> Self {
        Self::of_recalling(h, tri, fans, need, made, &mut Forget, scratch)
    }

    /// [`NextLevel::of`], reading the vertex and edge points it needs from `recent` where
    /// they are held (made by other splits: the same values) and keeping there those it
    /// makes. Generic, so that [`Forget`] costs nothing.
    pub(crate) fn of_recalling(
        h: &Hierarchy,
        tri: &Tri,
        fans: &[Fan; 3],
        need: [bool; 3],
        made: [Option<DVec3>; 3],
        recent: &mut impl Recall,
        scratch: &mut Vec<DVec3>,
    ) -> Self {
        let mut out = NextLevel::default();
        for (i, fan) in fans.iter().enumerate() {
            // A corner whose finer vertex a neighbour's split made has its vertex point: the
            // one this fan would make, to the bit (the ring is summed in its fixed order).
            let lv = tri.v[i];
            out.corners[i] = match h.up(lv) {
                Some(up) => h.pos(up),
                None => recent.corner(lv).unwrap_or_else(|| {
                    let p = stencil::vertex_point(Scheme::Loop, &FanVertex { h, fan }, scratch);
                    recent.keep_corner(lv, p);
                    p
                }),
            };
        }
        // The edge point of the edge from `fan`'s centre to its ring neighbour `j`.
        let mut edge = |fan: &Fan, j: usize| {
            let (a, b) = (fan.center, fan.ring[j]);
            recent.edge(a, b).unwrap_or_else(|| {
                let p = stencil::loop_edge_point(&FanEdge { h, fan, j });
                recent.keep_edge(a, b, p);
                p
            })
        };
        let ring_pos = |j: usize| {
            let (fa, b) = (&fans[j], tri.v[(j + 1) % 3]);
            fa.position_of(b).expect("b in a's ring")
        };
        out.edges = map3([0, 1, 2], |j| {
            made[j].unwrap_or_else(|| edge(&fans[j], ring_pos(j)))
        });
        for j in (0..3).filter(|&j| need[j]) {
            let (fa, fb) = (&fans[j], &fans[(j + 1) % 3]);
            let (ja, jb) = (
                ring_pos(j),
                fb.position_of(tri.v[j]).expect("a in b's ring"),
            );
            let mut ring = [
                out.corners[(j + 1) % 3],
                out.edges[(j + 1) % 3],
                out.edges[(j + 2) % 3],
                out.corners[j],
                DVec3::ZERO,
                DVec3::ZERO,
            ];
            let boundary = tri.is_boundary(j);
            let len = if boundary {
                4
            } else {
                ring[4] = edge(fa, ring_prev(ja, fa.ring.len()));
                ring[5] = edge(fb, ring_next(jb, fb.ring.len()));
                6
            };
            let creases: &[usize] = if tri.is_crease(j) { &[0, 3] } else { &[] };
            let n = RingValues {
                centre: out.edges[j],
                ring: &ring[..len],
                description: VertexNeighbourhood::classify(
                    len,
                    boundary,
                    creases,
                    h.sharp_boundary_corners,
                ),
            };
            out.limits[j] = Some(stencil::loop_limit(&n, scratch));
            if tri.is_crease(j) && !boundary {
                stencil::loop_sector_normals(out.edges[j], &ring[..len], false, &[0, 3], scratch);
                out.sides[j] = Some([scratch[0], scratch[1]]);
            }
        }
        out
    }
}

impl NextLevel {
    /// [`NextLevel::of`] without the fans, from the leaf's neighbours and theirs, where
    /// that is the same to the bit: a Loop leaf whose corners' finer vertices exist (their
    /// vertex points are read), with no boundary or crease edge, nor one on a neighbour
    /// across an edge in `need`. Its own edge points take their far corners from its
    /// neighbours; a needed limit's ring takes the edge points of the neighbour's two other
    /// edges from the triangles across them. `None` where those do not hold (the caller
    /// gathers the fans).
    ///
    /// The fans it saves would be complete: a corner's finer vertex exists only once a
    /// triangle around it was split, which needed that corner's whole fan. A corner whose
    /// vertex point `recent` holds (made from a whole fan of it, by a split made ahead)
    /// counts as one whose finer vertex exists; the edge points are recalled from `recent`
    /// too, and kept there. Any other corner's fan is gathered into `fan` for its vertex
    /// point, and `None` returned if it is incomplete.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn of_neighbours(
        h: &Hierarchy,
        t: u32,
        tri: &Tri,
        need: [bool; 3],
        made: [Option<DVec3>; 3],
        recent: &mut impl Recall,
        fan: &mut Fan,
        scratch: &mut Vec<DVec3>,
    ) -> Option<Self> {
        if tri.boundary | tri.crease != 0 {
            return None;
        }
        let mut corners = [DVec3::ZERO; 3];
        for (i, &lv) in tri.v.iter().enumerate() {
            corners[i] = match h.up(lv).map(|u| h.pos(u)).or_else(|| recent.corner(lv)) {
                Some(p) => p,
                None => {
                    // Its fan alone, and only if it is complete (else the closure comes
                    // first, through the caller).
                    if !fan.gather(h, t, i) {
                        return None;
                    }
                    let p = stencil::vertex_point(Scheme::Loop, &FanVertex { h, fan }, scratch);
                    recent.keep_corner(lv, p);
                    p
                }
            };
        }
        // Per edge: the neighbour, its edge index, and the corner across from the edge.
        let mut across = [(0u32, 0usize, 0u32); 3];
        for (j, a) in across.iter_mut().enumerate() {
            let (n, jn) = tri.neighbour(j)?;
            let nt = &h.tris[n as usize];
            if need[j] && nt.boundary | nt.crease != 0 {
                return None;
            }
            *a = (n, jn, nt.v[(jn + 2) % 3]);
        }
        // The edge point of the edge `a`–`b` whose far corners are `c` and `d`.
        let mut edge_point = |a: u32, b: u32, c: u32, d: u32| {
            recent.edge(a, b).unwrap_or_else(|| {
                let p = stencil::loop_edge_point(&EdgeValues {
                    crease: false,
                    ends: (h.pos(a), h.pos(b)),
                    opposite: Some((h.pos(c), h.pos(d))),
                });
                recent.keep_edge(a, b, p);
                p
            })
        };
        // The corner across edge `e` of neighbour `n` from it, if that edge is no crease.
        let beyond = |n: u32, e: usize| -> Option<u32> {
            let (m, jm) = h.tris[n as usize].neighbour(e)?;
            let mt = &h.tris[m as usize];
            (!mt.is_crease(jm)).then_some(mt.v[(jm + 2) % 3])
        };
        let v = tri.v;
        let mut out = NextLevel {
            corners,
            ..NextLevel::default()
        };
        out.edges = map3([0, 1, 2], |j| {
            made[j].unwrap_or_else(|| edge_point(v[j], v[(j + 1) % 3], v[(j + 2) % 3], across[j].2))
        });
        for j in (0..3).filter(|&j| need[j]) {
            // The neighbour `(b, a, d)` across `a`–`b`: its edges `a`–`d` and `d`–`b`.
            let (a, b) = (v[j], v[(j + 1) % 3]);
            let (n, jn, d) = across[j];
            let ad = edge_point(a, d, b, beyond(n, (jn + 1) % 3)?);
            let bd = edge_point(b, d, a, beyond(n, (jn + 2) % 3)?);
            let ring = [
                out.corners[(j + 1) % 3],
                out.edges[(j + 1) % 3],
                out.edges[(j + 2) % 3],
                out.corners[j],
                ad,
                bd,
            ];
            // A smooth inside vertex of valence 6: no edge of the two triangles beside it is
            // a boundary or crease.
            out.limits[j] = Some(stencil::loop_limit_regular(out.edges[j], &ring));
        }
        Some(out)
    }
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
