//! Uniform refinement: every triangle split 1-to-4 per level. Topology is refined by index
//! arithmetic (no hashing); any per-vertex attribute is then interpolated with the scheme's
//! masks (as OpenSubdiv's `TopologyRefiner` and `PrimvarRefiner`).
//!
//! # Canonical numbering
//!
//! At each level, the child of a mesh with `V` vertices and `E` edges has vertices
//! `0..V` (the even vertices, in parent order) followed by one edge point per parent edge,
//! `V + e` for edge `e` (edges are numbered in `(min, max)` order of their ends). The four
//! children of parent face `f = (a, b, c)`, with edge points `ab`, `bc`, `ca`, are faces
//! `4f .. 4f + 3`: `(a, ab, ca)`, `(ab, b, bc)`, `(ca, bc, c)`, `(ab, bc, ca)`.

use glam::DVec3;
use subtrace_mesh::{HalfEdgeId, HalfEdgeMesh};

use crate::attribute::Attribute;
use crate::creases::Creases;
use crate::level::Level;
use crate::limit;
use crate::scheme::{Scheme, VertexNeighbourhood};
use crate::star::{MeshEdge, SmoothVertex, Star, StarVertex};
use crate::stencil::{self, ButterflyMasks};
use crate::tessellation::Tessellation;

/// The result of [`refine_uniform`]: every level from the base mesh to the finest.
#[derive(Clone, Debug)]
pub struct UniformSubdivision {
    scheme: Scheme,
    levels: Vec<Level>,
}

/// Refines `mesh` uniformly `levels` times with `scheme`, positions in f64.
///
/// ```
/// use subtrace_subdiv::{Creases, Scheme, refine_uniform};
/// use subtrace_mesh::{BuildOptions, HalfEdgeMesh};
/// let p = [[1.0, 1.0, 1.0], [1.0, -1.0, -1.0], [-1.0, 1.0, -1.0], [-1.0, -1.0, 1.0]];
/// let t = [[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]];
/// let (mesh, _) = HalfEdgeMesh::build(&p, &t, &BuildOptions::default()).unwrap();
/// let s = refine_uniform(&mesh, Scheme::Loop, 3, &Creases::none());
/// assert_eq!(s.finest().mesh.num_faces(), 4 * 64);
/// ```
pub fn refine_uniform(
    mesh: &HalfEdgeMesh,
    scheme: Scheme,
    levels: usize,
    creases: &Creases,
) -> UniformSubdivision {
    let mut all = Vec::with_capacity(levels + 1);
    all.push(Level {
        mesh: mesh.clone(),
        creases: creases.clone(),
    });
    for _ in 0..levels {
        let parent = all.last().expect("level 0 exists");
        let child = refine_level(parent, scheme);
        all.push(child);
    }
    UniformSubdivision {
        scheme,
        levels: all,
    }
}

/// One level of refinement: topology, positions and creases of the child.
pub fn refine_level(parent: &Level, scheme: Scheme) -> Level {
    let topology = refine_topology(&parent.mesh);
    let positions = subdivide_values(parent, scheme, parent.mesh.positions());
    let mesh = topology.into_mesh(positions);
    let creases = child_creases(parent, &mesh);
    Level { mesh, creases }
}

impl UniformSubdivision {
    /// The scheme.
    pub fn scheme(&self) -> Scheme {
        self.scheme
    }

    /// Every level, `0` being the base mesh.
    pub fn levels(&self) -> &[Level] {
        &self.levels
    }

    /// The finest level.
    pub fn finest(&self) -> &Level {
        self.levels.last().expect("at least the base level")
    }

    /// Interpolates a per-vertex attribute of the base mesh to the finest level with the
    /// scheme's masks.
    ///
    /// # Panics
    ///
    /// If `base.len()` is not the base mesh's vertex count.
    pub fn interpolate<A: Attribute>(&self, base: &[A]) -> Vec<A> {
        assert_eq!(
            base.len(),
            self.levels[0].mesh.num_vertices(),
            "one value per base vertex"
        );
        let mut values = base.to_vec();
        for level in &self.levels[..self.levels.len() - 1] {
            values = subdivide_values(level, self.scheme, &values);
        }
        values
    }

    /// Positions on the limit surface of the finest level's vertices: Loop's limit masks, or
    /// the positions themselves for the interpolating butterfly.
    pub fn limit_positions(&self) -> Vec<DVec3> {
        let level = self.finest();
        match self.scheme {
            Scheme::Loop => limit::loop_limit_values(level, level.mesh.positions()),
            Scheme::Butterfly => level.mesh.positions().to_vec(),
        }
    }

    /// One unit normal per finest-level vertex: Loop's limit normals, or for the butterfly
    /// the area-weighted average of the face normals around each vertex (Gouraud).
    pub fn normals(&self) -> Vec<DVec3> {
        let level = self.finest();
        match self.scheme {
            Scheme::Loop => limit::loop_limit_normals(level),
            Scheme::Butterfly => limit::gouraud_normals(&level.mesh),
        }
    }

    /// The finest level as a tessellation ready to trace: limit positions and normals, every
    /// triangle at the finest level, and the base triangle each descends from (canonical
    /// numbering: face `f` of level `k` descends from base face `f >> 2k`).
    pub fn tessellation(&self) -> Tessellation {
        let fine = &self.finest().mesh;
        let levels = self.levels.len() - 1;
        let mut normals = self.normals();
        let normal_indices = side_normal_indices(self.finest(), self.scheme, &mut normals);
        Tessellation {
            positions: self.limit_positions(),
            normals,
            normal_indices,
            triangles: fine.triangles().collect(),
            levels: vec![levels as u8; fine.num_faces()],
            base: (0..fine.num_faces() as u64)
                .map(|f| (f >> (2 * levels)) as u32)
                .collect(),
        }
    }
}

/// [`Tessellation::normal_indices`] of `level`'s faces: at every vertex whose crease edges
/// part its faces into two or more sides, each face's corner names its side's normal,
/// appended to `normals` (one per vertex on entry): Loop's limit normal of the side, or for
/// the butterfly the area-weighted normal of the side's faces at the vertex. Empty when no
/// vertex has two sides.
fn side_normal_indices(level: &Level, scheme: Scheme, normals: &mut Vec<DVec3>) -> Vec<[u32; 3]> {
    let mesh = &level.mesh;
    let mut candidate = vec![false; mesh.num_vertices()];
    for e in level.creases.edges() {
        let (a, b) = mesh.edge_vertices(e);
        candidate[a.idx()] = true;
        candidate[b.idx()] = true;
    }
    let positions = mesh.positions();
    let mut star = Star::default();
    let (mut ring, mut sides) = (Vec::new(), Vec::new());
    let mut out: Vec<[u32; 3]> = Vec::new();
    for v in mesh.vertices().filter(|v| candidate[v.idx()]) {
        star.gather(mesh, &level.creases, v);
        let count = stencil::sector_count(star.boundary, &star.creases);
        if count < 2 {
            continue;
        }
        let centre = positions[v.idx()];
        match scheme {
            Scheme::Loop => {
                ring.clear();
                ring.extend(star.ring.iter().map(|r| positions[r.idx()]));
                stencil::loop_sector_normals(
                    centre,
                    &ring,
                    star.boundary,
                    &star.creases,
                    &mut sides,
                );
            }
            Scheme::Butterfly => {
                sides.clear();
                sides.resize(count, DVec3::ZERO);
                for (j, h) in mesh.outgoing_ccw(v).enumerate() {
                    let [a, b, c] = mesh.face_vertices(mesh.face(h)).map(|u| positions[u.idx()]);
                    sides[stencil::sector_of_face(&star.creases, j)] += (b - a).cross(c - a);
                }
                for n in &mut sides {
                    *n = n.normalize_or_zero();
                }
            }
        }
        if out.is_empty() {
            out = mesh.triangles().collect();
        }
        let first = normals.len() as u32;
        normals.extend_from_slice(&sides);
        for (j, h) in mesh.outgoing_ccw(v).enumerate() {
            // The face of the j-th outgoing half-edge is (v, r_j, r_{j+1}); v is its
            // corner h mod 3.
            let s = stencil::sector_of_face(&star.creases, j);
            out[mesh.face(h).idx()][h.idx() % 3] = first + s as u32;
        }
    }
    out
}

/// First and second child half-edge of parent half-edge `3f + j` (from its origin to the
/// edge point, and from the edge point on), in the canonical child face layout.
#[inline]
pub(crate) fn child_halves(h: usize) -> (usize, usize) {
    const FIRST: [usize; 3] = [0, 4, 8];
    const SECOND: [usize; 3] = [3, 7, 2];
    let (f, j) = (h / 3, h % 3);
    (12 * f + FIRST[j], 12 * f + SECOND[j])
}

/// The child connectivity of one 1-to-4 split of every face, every array of
/// [`HalfEdgeMesh::from_parts`], numbered canonically (module docs).
#[derive(Clone, Debug)]
pub(crate) struct ChildTopology {
    /// Origin of every child half-edge.
    pub(crate) corners: Vec<u32>,
    /// Twin of every child half-edge ([`HalfEdgeMesh::NO_TWIN`] on the boundary).
    pub(crate) twins: Vec<u32>,
    /// One outgoing half-edge per child vertex.
    outgoing: Vec<u32>,
    /// Edge of every child half-edge.
    edge_of: Vec<u32>,
    /// Representative half-edge of every child edge, in `(min, max)` order.
    edges: Vec<u32>,
}

impl ChildTopology {
    /// The child mesh with these arrays and `positions`.
    pub(crate) fn into_mesh(self, positions: Vec<DVec3>) -> HalfEdgeMesh {
        HalfEdgeMesh::from_parts(
            positions,
            self.corners,
            self.twins,
            self.outgoing,
            self.edge_of,
            self.edges,
        )
    }
}

/// Refines the connectivity of `parent` by index arithmetic: linear passes in face or edge
/// order, no hashing, no sort.
///
/// The child's edges in `(min, max)` order are: first, for every even vertex `v` in order,
/// the halves `(v, V + e)` of the parent edges `e` at `v`, by `e`; then the interior edges
/// `(V + e, V + e')` of the child faces, by `(e, e')`.
pub(crate) fn refine_topology(parent: &HalfEdgeMesh) -> ChildTopology {
    let nv = parent.num_vertices();
    let ne = parent.num_edges();
    let nf = parent.num_faces();
    let pc = parent.corner_indices();
    let none = HalfEdgeMesh::NO_TWIN;
    let mut corners = vec![0u32; 12 * nf];
    let mut twins = vec![none; 12 * nf];
    for f in 0..nf {
        let (a, b, c) = (pc[3 * f], pc[3 * f + 1], pc[3 * f + 2]);
        let he = |j: usize| HalfEdgeId::new(3 * f + j);
        let ab = nv as u32 + parent.edge(he(0)).0;
        let bc = nv as u32 + parent.edge(he(1)).0;
        let ca = nv as u32 + parent.edge(he(2)).0;
        let o = 12 * f;
        corners[o..o + 12].copy_from_slice(&[a, ab, ca, ab, b, bc, ca, bc, c, ab, bc, ca]);
        let o32 = o as u32;
        twins[o + 1] = o32 + 11;
        twins[o + 11] = o32 + 1;
        twins[o + 5] = o32 + 9;
        twins[o + 9] = o32 + 5;
        twins[o + 6] = o32 + 10;
        twins[o + 10] = o32 + 6;
        for j in 0..3 {
            if let Some(t) = parent.twin(he(j)) {
                let (first, second) = child_halves(3 * f + j);
                let (tf, ts) = child_halves(t.idx());
                twins[first] = ts as u32;
                twins[second] = tf as u32;
            }
        }
    }

    let mut edge_of = vec![none; 12 * nf];
    let mut edges = vec![u32::MAX; 2 * ne + 3 * nf];
    let pe = |h: usize| parent.edge(HalfEdgeId::new(h)).0 as usize;
    let next = |h: usize| if h % 3 == 2 { h - 2 } else { h + 1 };
    let prev = |h: usize| if h.is_multiple_of(3) { h + 2 } else { h - 1 };

    // Halves. The ends of every parent edge, written in half-edge order.
    let mut ends = vec![(0u32, 0u32); ne];
    for h in 0..3 * nf {
        let t = parent.twin(HalfEdgeId::new(h));
        if t.is_none_or(|t| h < t.idx()) {
            let (a, b) = (pc[h], pc[next(h)]);
            ends[pe(h)] = (a.min(b), a.max(b));
        }
    }
    // Per even vertex, its parent edges by id: offsets, then each edge's rank at both ends.
    let mut offset = vec![0u32; nv + 1];
    let mut as_max = vec![0u32; nv];
    for &(a, b) in &ends {
        offset[a as usize + 1] += 1;
        offset[b as usize + 1] += 1;
        as_max[b as usize] += 1;
    }
    for v in 0..nv {
        offset[v + 1] += offset[v];
    }
    let mut seen = vec![0u32; nv];
    let mut seen_min = as_max; // edges at v where v is the smaller end come after the others
    let mut half_ids = vec![(0u32, 0u32); ne]; // child edge ids of (lo, m) and (hi, m)
    for (e, &(a, b)) in ends.iter().enumerate() {
        let lo = offset[a as usize] + seen_min[a as usize];
        seen_min[a as usize] += 1;
        let hi = offset[b as usize] + seen[b as usize];
        seen[b as usize] += 1;
        half_ids[e] = (lo, hi);
    }
    drop(ends);
    for h in 0..3 * nf {
        let (lo, hi) = half_ids[pe(h)];
        let (first, second) = child_halves(h);
        // The half from h's origin to the edge point lies on the edge at h's origin.
        let (id_first, id_second) = if pc[h] < pc[next(h)] {
            (lo, hi)
        } else {
            (hi, lo)
        };
        edge_of[first] = id_first;
        edge_of[second] = id_second;
        edges[id_first as usize] = edges[id_first as usize].min(first as u32);
        edges[id_second as usize] = edges[id_second as usize].min(second as u32);
    }
    drop(half_ids);

    // Interior edges (V + x, V + y), x < y: after all halves, by x then y. The other interior
    // edges with smaller end x lie in the two faces at parent edge x.
    let first_interior = 2 * ne;
    // (rep child half-edge, its twin, parent half-edge of one end, of the other end) per
    // interior edge of face f: ab-ca, bc-ab, ca-bc.
    let interior = |f: usize| {
        let h = 3 * f;
        [
            (12 * f + 1, 12 * f + 11, h, h + 2),
            (12 * f + 5, 12 * f + 9, h + 1, h),
            (12 * f + 6, 12 * f + 10, h + 2, h + 1),
        ]
    };
    let mut count = vec![0u32; ne + 1];
    for f in 0..nf {
        for (_, _, hx, hy) in interior(f) {
            count[pe(hx).min(pe(hy)) + 1] += 1;
        }
    }
    for e in 0..ne {
        count[e + 1] += count[e];
    }
    for f in 0..nf {
        for (rep, twin, hx, hy) in interior(f) {
            let (ex, ey) = (pe(hx), pe(hy));
            let (x, y, hmin) = if ex < ey { (ex, ey, hx) } else { (ey, ex, hy) };
            // Interior edges (x, z) with x < z < y: in this face z is the third edge; across x
            // (if it has a twin face) the two other edges of that face.
            let third = pe(3 * f + (3 - (hx % 3) - (hy % 3)));
            let mut rank = u32::from(third > x && third < y);
            if let Some(t) = parent.twin(HalfEdgeId::new(hmin)) {
                let t = t.idx();
                for z in [pe(next(t)), pe(prev(t))] {
                    rank += u32::from(z > x && z < y);
                }
            }
            let id = first_interior + (count[x] + rank) as usize;
            edge_of[rep] = id as u32;
            edge_of[twin] = id as u32;
            edges[id] = rep as u32;
        }
    }

    let mut outgoing = vec![none; nv + ne];
    for v in parent.vertices() {
        if let Some(h) = parent.outgoing(v) {
            outgoing[v.idx()] = child_halves(h.idx()).0 as u32;
        }
    }
    for e in parent.edges() {
        outgoing[nv + e.idx()] = child_halves(parent.edge_half_edge(e).idx()).1 as u32;
    }
    ChildTopology {
        corners,
        twins,
        outgoing,
        edge_of,
        edges,
    }
}

/// Tagged creases of the child: both halves of every tagged parent edge.
fn child_creases(parent: &Level, child: &HalfEdgeMesh) -> Creases {
    if parent.creases.is_empty() {
        return parent.creases.clone();
    }
    let mut tagged = vec![false; child.num_edges()];
    for e in parent.creases.edges() {
        let h = parent.mesh.edge_half_edge(e);
        let (first, second) = child_halves(h.idx());
        tagged[child.edge(HalfEdgeId::new(first)).idx()] = true;
        tagged[child.edge(HalfEdgeId::new(second)).idx()] = true;
    }
    parent.creases.with_flags(tagged)
}

/// The child values of one level: even vertices, then one edge point per edge (canonical
/// numbering), from the parent's values with the scheme's masks.
///
/// # Panics
///
/// If `values.len()` is not the parent's vertex count.
pub fn subdivide_values<A: Attribute>(parent: &Level, scheme: Scheme, values: &[A]) -> Vec<A> {
    let mesh = &parent.mesh;
    assert_eq!(values.len(), mesh.num_vertices(), "one value per vertex");
    let mut out = Vec::with_capacity(mesh.num_vertices() + mesh.num_edges());
    match scheme {
        Scheme::Loop => {
            loop_even(parent, values, &mut out);
            loop_odd(parent, values, &mut out);
        }
        Scheme::Butterfly => {
            out.extend_from_slice(values);
            butterfly_odd(parent, values, &mut out);
        }
    }
    out
}

fn loop_even<A: Attribute>(parent: &Level, values: &[A], out: &mut Vec<A>) {
    let mesh = &parent.mesh;
    let no_tags = parent.creases.is_empty();
    let mut star = Star::default();
    let mut scratch: Vec<A> = Vec::new();
    for v in mesh.vertices() {
        let point = if no_tags && !mesh.is_boundary_vertex(v) {
            stencil::vertex_point(
                Scheme::Loop,
                &SmoothVertex { mesh, v, values },
                &mut scratch,
            )
        } else {
            star.gather(mesh, &parent.creases, v);
            let n = StarVertex {
                star: &star,
                v,
                values,
            };
            stencil::vertex_point(Scheme::Loop, &n, &mut scratch)
        };
        out.push(point);
    }
}

fn loop_odd<A: Attribute>(parent: &Level, values: &[A], out: &mut Vec<A>) {
    let mesh = &parent.mesh;
    for e in mesh.edges() {
        out.push(stencil::loop_edge_point(&MeshEdge {
            mesh,
            creases: &parent.creases,
            h: mesh.edge_half_edge(e),
            values,
            descriptions: None,
        }));
    }
}

fn butterfly_odd<A: Attribute>(parent: &Level, values: &[A], out: &mut Vec<A>) {
    let mesh = &parent.mesh;
    let mut star = Star::default();
    let descriptions: Vec<VertexNeighbourhood> = mesh
        .vertices()
        .map(|v| {
            star.gather(mesh, &parent.creases, v);
            star.neighbourhood()
        })
        .collect();
    let mut masks = ButterflyMasks::default();
    for e in mesh.edges() {
        let edge = MeshEdge {
            mesh,
            creases: &parent.creases,
            h: mesh.edge_half_edge(e),
            values,
            descriptions: Some(&descriptions),
        };
        out.push(stencil::butterfly_edge_point(&edge, &mut masks));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use subtrace_fixtures as fx;
    use subtrace_mesh::BuildOptions;

    fn mesh(s: &fx::Soup) -> HalfEdgeMesh {
        HalfEdgeMesh::build(&s.positions, &s.triangles, &BuildOptions::default())
            .unwrap()
            .0
    }

    #[test]
    fn topology_is_canonical_and_valid() {
        let m = mesh(&fx::tetrahedron());
        let s = refine_uniform(&m, Scheme::Loop, 2, &Creases::none());
        let l1 = &s.levels()[1].mesh;
        l1.validate().unwrap();
        assert_eq!(
            (l1.num_vertices(), l1.num_faces(), l1.num_edges()),
            (10, 16, 24)
        );
        // Face 0 of the tetrahedron is (0, 1, 2); edges in (min, max) order: 01 02 03 12 13 23.
        let tris: Vec<[u32; 3]> = l1.triangles().take(4).collect();
        assert_eq!(tris, vec![[0, 4, 5], [4, 1, 7], [5, 7, 2], [4, 7, 5]]);
        assert!(s.finest().mesh.is_closed());
    }

    #[test]
    fn arithmetic_edges_equal_the_generic_numbering() {
        for soup in [
            fx::icosphere(1),
            fx::grid(3, 4),
            fx::delaunay_disc(40, 3),
            fx::torus(5, 4),
        ] {
            let m = mesh(&soup);
            let t = refine_topology(&m);
            let positions = vec![DVec3::ZERO; m.num_vertices() + m.num_edges()];
            let generic = HalfEdgeMesh::from_connectivity(
                positions.clone(),
                t.corners.clone(),
                t.twins.clone(),
            );
            let fast = t.into_mesh(positions);
            fast.validate().unwrap();
            assert_eq!(fast.num_edges(), generic.num_edges());
            for e in generic.edges() {
                assert_eq!(fast.edge_half_edge(e), generic.edge_half_edge(e));
            }
            for h in 0..generic.num_half_edges() {
                assert_eq!(
                    fast.edge(HalfEdgeId::new(h)),
                    generic.edge(HalfEdgeId::new(h))
                );
            }
            for v in generic.vertices() {
                assert_eq!(fast.is_boundary_vertex(v), generic.is_boundary_vertex(v));
            }
        }
    }

    #[test]
    fn butterfly_keeps_old_vertices_and_loop_smooths_them() {
        let m = mesh(&fx::octahedron());
        let b = refine_uniform(&m, Scheme::Butterfly, 1, &Creases::none());
        assert_eq!(&b.finest().mesh.positions()[..6], m.positions());
        let l = refine_uniform(&m, Scheme::Loop, 1, &Creases::none());
        assert_ne!(&l.finest().mesh.positions()[..6], m.positions());
    }

    #[test]
    fn interpolate_matches_positions_for_f64_and_f32() {
        let m = mesh(&fx::icosahedron());
        for scheme in [Scheme::Loop, Scheme::Butterfly] {
            let s = refine_uniform(&m, scheme, 3, &Creases::none());
            let p = s.interpolate(m.positions());
            assert_eq!(p, s.finest().mesh.positions());
            let base32: Vec<glam::Vec3> = m.positions().iter().map(|p| p.as_vec3()).collect();
            let p32 = s.interpolate(&base32);
            for (a, b) in p32.iter().zip(&p) {
                assert!((a.as_dvec3() - *b).length() < 1e-5);
            }
            // A constant colour stays constant (weights sum to one).
            let col = s.interpolate(&[[0.25f32, 0.5, 1.0]; 12]);
            assert!(
                col.iter()
                    .all(|c| (c[0] - 0.25).abs() < 1e-6 && (c[2] - 1.0).abs() < 1e-6)
            );
        }
    }
}
