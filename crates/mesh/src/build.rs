//! Building a [`HalfEdgeMesh`] from a triangle soup: welding, dropping degenerate and duplicate
//! faces, making the mesh manifold and consistently oriented, with a report of every repair.
//!
//! The steps, each linear in the input (counting sorts and one hash map for welding):
//!
//! 1. check the input: finite coordinates, indices in range, fewer than `u32::MAX`
//!    half-edges;
//! 2. weld vertices with bit-identical positions (`-0.0` equals `0.0`), if asked;
//! 3. drop faces with a repeated corner, and (if asked) faces of zero area;
//! 4. drop faces over the same three vertices as an earlier face (either winding);
//! 5. remove vertices no face uses, keeping the order of the others;
//! 6. pair faces across edges; at an edge with more than two faces, the first two (in face
//!    order) stay joined and every further face is detached there (the edge is a boundary
//!    for it);
//! 7. orient each connected component consistently by flipping faces (the smaller set of
//!    faces is flipped); a component that cannot be oriented is an error;
//! 8. split every vertex whose faces form more than one fan (a bow-tie): the first fan keeps
//!    the vertex, every further fan gets a copy of it.

use std::collections::HashMap;

use glam::DVec3;

use crate::error::MeshError;
use crate::half_edge::{HalfEdgeMesh, next_he, prev_he};
use crate::ids::INVALID;

/// Options of [`HalfEdgeMesh::build`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct BuildOptions {
    /// Merge vertices whose positions are bit-identical. Default: `true`.
    pub weld: bool,
    /// Drop triangles of exactly zero area (three collinear corners). Default: `false`:
    /// such triangles are valid topology and subdivision smooths them away.
    pub drop_zero_area: bool,
}

impl Default for BuildOptions {
    fn default() -> Self {
        Self {
            weld: true,
            drop_zero_area: false,
        }
    }
}

/// What [`HalfEdgeMesh::build`] changed, and how input maps to output.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct BuildReport {
    /// Vertices in the input.
    pub input_vertices: usize,
    /// Triangles in the input.
    pub input_faces: usize,
    /// Input vertices merged into an earlier vertex at the same position.
    pub welded_vertices: usize,
    /// Input vertices that no kept face uses (removed).
    pub unreferenced_vertices: usize,
    /// Faces dropped for a repeated corner (after welding).
    pub degenerate_faces: usize,
    /// Faces dropped for zero area (only with [`BuildOptions::drop_zero_area`]).
    pub zero_area_faces: usize,
    /// Faces dropped because an earlier face has the same three vertices.
    pub duplicate_faces: usize,
    /// Edges that had more than two faces.
    pub non_manifold_edges: usize,
    /// Face sides detached at non-manifold edges (faces beyond the second).
    pub detached_face_sides: usize,
    /// Faces whose winding was reversed to make their component consistent.
    pub flipped_faces: usize,
    /// Vertices that were split because their faces formed several fans.
    pub split_vertices: usize,
    /// Vertex copies made by those splits (each fan beyond the first).
    pub vertices_added_by_splits: usize,
    /// For every input vertex, the output vertex it became (`None` if removed).
    pub vertex_map: Vec<Option<u32>>,
    /// For every output face, the input face it came from.
    pub face_map: Vec<u32>,
}

impl BuildReport {
    /// Whether the build changed nothing but the representation.
    pub fn is_clean(&self) -> bool {
        self.welded_vertices == 0
            && self.unreferenced_vertices == 0
            && self.degenerate_faces == 0
            && self.zero_area_faces == 0
            && self.duplicate_faces == 0
            && self.non_manifold_edges == 0
            && self.flipped_faces == 0
            && self.split_vertices == 0
    }

    /// The repairs as `(name, count)` pairs, in pipeline order, for printing.
    pub fn repairs(&self) -> [(&'static str, usize); 9] {
        [
            ("welded vertices", self.welded_vertices),
            ("unreferenced vertices removed", self.unreferenced_vertices),
            ("degenerate faces dropped", self.degenerate_faces),
            ("zero-area faces dropped", self.zero_area_faces),
            ("duplicate faces dropped", self.duplicate_faces),
            ("non-manifold edges", self.non_manifold_edges),
            ("face sides detached", self.detached_face_sides),
            ("faces flipped", self.flipped_faces),
            ("non-manifold vertices split", self.split_vertices),
        ]
    }
}

/// Compressed buckets of `u32` items by key: a counting sort.
struct Buckets {
    start: Vec<u32>,
    items: Vec<u32>,
}

impl Buckets {
    fn new(num_keys: usize, len: usize, key: impl Fn(usize) -> Option<u32>) -> Self {
        let mut start = vec![0u32; num_keys + 1];
        for i in 0..len {
            if let Some(k) = key(i) {
                start[k as usize + 1] += 1;
            }
        }
        for k in 0..num_keys {
            start[k + 1] += start[k];
        }
        let mut fill = start[..num_keys].to_vec();
        let mut items = vec![0u32; start[num_keys] as usize];
        for i in 0..len {
            if let Some(k) = key(i) {
                items[fill[k as usize] as usize] = i as u32;
                fill[k as usize] += 1;
            }
        }
        Self { start, items }
    }

    fn get(&self, k: usize) -> &[u32] {
        &self.items[self.start[k] as usize..self.start[k + 1] as usize]
    }
}

impl HalfEdgeMesh {
    /// Builds a manifold, consistently oriented half-edge mesh from a triangle soup.
    ///
    /// See the [module docs](crate::build) for the steps. The mesh passes
    /// [`HalfEdgeMesh::validate`] (checked by `debug_assert!`).
    ///
    /// # Errors
    ///
    /// [`MeshError::NonFiniteCoordinate`], [`MeshError::IndexOutOfRange`],
    /// [`MeshError::NonOrientable`] and [`MeshError::TooLarge`]; each names the vertex or face.
    ///
    /// ```
    /// use subtrace_mesh::{BuildOptions, HalfEdgeMesh};
    /// let p = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 1.0, 0.0]];
    /// let (mesh, report) = HalfEdgeMesh::build(&p, &[[0, 1, 2], [1, 3, 2]], &BuildOptions::default())?;
    /// assert_eq!((mesh.num_vertices(), mesh.num_faces()), (3, 1));
    /// assert_eq!((report.welded_vertices, report.degenerate_faces), (1, 1));
    /// # Ok::<(), subtrace_mesh::MeshError>(())
    /// ```
    pub fn build(
        positions: &[[f64; 3]],
        triangles: &[[u32; 3]],
        options: &BuildOptions,
    ) -> Result<(HalfEdgeMesh, BuildReport), MeshError> {
        let mut report = BuildReport {
            input_vertices: positions.len(),
            input_faces: triangles.len(),
            ..BuildReport::default()
        };

        // 1. Check the input.
        if triangles.len() >= (u32::MAX / 3) as usize || positions.len() >= u32::MAX as usize {
            return Err(MeshError::TooLarge {
                vertices: positions.len(),
                faces: triangles.len(),
            });
        }
        for (v, p) in positions.iter().enumerate() {
            if let Some(&value) = p.iter().find(|c| !c.is_finite()) {
                return Err(MeshError::NonFiniteCoordinate { vertex: v, value });
            }
        }
        for (f, t) in triangles.iter().enumerate() {
            if let Some(&index) = t.iter().find(|&&i| i as usize >= positions.len()) {
                return Err(MeshError::IndexOutOfRange {
                    face: f,
                    index: index as u64,
                    vertex_count: positions.len(),
                });
            }
        }

        // 2. Weld.
        let mut canon: Vec<u32> = (0..positions.len() as u32).collect();
        if options.weld {
            let key = |p: &[f64; 3]| p.map(|c| if c == 0.0 { 0u64 } else { c.to_bits() });
            let mut seen: HashMap<[u64; 3], u32, FxBuild> =
                HashMap::with_capacity_and_hasher(positions.len(), FxBuild);
            for (v, p) in positions.iter().enumerate() {
                let first = *seen.entry(key(p)).or_insert(v as u32);
                if first != v as u32 {
                    canon[v] = first;
                    report.welded_vertices += 1;
                }
            }
        }

        // 3. Degenerate faces.
        let mut faces: Vec<[u32; 3]> = Vec::with_capacity(triangles.len());
        let mut face_map: Vec<u32> = Vec::with_capacity(triangles.len());
        for (f, t) in triangles.iter().enumerate() {
            let t = t.map(|i| canon[i as usize]);
            if t[0] == t[1] || t[1] == t[2] || t[2] == t[0] {
                report.degenerate_faces += 1;
                continue;
            }
            if options.drop_zero_area {
                let [a, b, c] = t.map(|i| DVec3::from_array(positions[i as usize]));
                if (b - a).cross(c - a) == DVec3::ZERO {
                    report.zero_area_faces += 1;
                    continue;
                }
            }
            faces.push(t);
            face_map.push(f as u32);
        }

        // 4. Duplicate faces: bucket by smallest corner, compare sorted triples.
        {
            let sorted = |t: [u32; 3]| {
                let mut s = t;
                s.sort_unstable();
                s
            };
            let by_min = Buckets::new(positions.len(), faces.len(), |f| {
                Some(*faces[f].iter().min().expect("three corners"))
            });
            let mut keep = vec![true; faces.len()];
            for v in 0..positions.len() {
                let bucket = by_min.get(v);
                for (i, &f) in bucket.iter().enumerate() {
                    let key = sorted(faces[f as usize]);
                    if bucket[..i]
                        .iter()
                        .any(|&g| keep[g as usize] && sorted(faces[g as usize]) == key)
                    {
                        keep[f as usize] = false;
                        report.duplicate_faces += 1;
                    }
                }
            }
            if report.duplicate_faces > 0 {
                let mut k = keep.iter();
                faces.retain(|_| *k.next().expect("same length"));
                let mut k = keep.iter();
                face_map.retain(|_| *k.next().expect("same length"));
            }
        }

        // 5. Compact unreferenced vertices, in input order.
        let mut used = vec![false; positions.len()];
        for t in &faces {
            for &i in t {
                used[i as usize] = true;
            }
        }
        let mut new_id = vec![INVALID; positions.len()];
        let mut out_positions = Vec::with_capacity(positions.len());
        for (v, p) in positions.iter().enumerate() {
            if used[v] {
                new_id[v] = out_positions.len() as u32;
                out_positions.push(DVec3::from_array(*p));
            }
        }
        report.unreferenced_vertices =
            positions.len() - report.welded_vertices - out_positions.len();
        report.vertex_map = canon
            .iter()
            .map(|&c| (new_id[c as usize] != INVALID).then_some(new_id[c as usize]))
            .collect();
        let mut corners: Vec<u32> = faces
            .iter()
            .flat_map(|t| t.map(|i| new_id[i as usize]))
            .collect();
        drop(faces);
        let n = out_positions.len();

        // 6. Pair faces across edges (undirected), detaching beyond the second face.
        let mut adj = pair_undirected(n, &corners, &mut report);

        // 7. Orient components.
        let flips = orient(&corners, &adj, &face_map)?;
        if let Some(flips) = flips {
            for (f, &flip) in flips.iter().enumerate() {
                if flip {
                    corners.swap(3 * f + 1, 3 * f + 2);
                    report.flipped_faces += 1;
                }
            }
            let mut scratch = BuildReport::default();
            adj = pair_undirected(n, &corners, &mut scratch);
        }
        let twins = adj;

        // 8. Split non-manifold vertices.
        split_fans(&mut out_positions, &mut corners, &twins, &mut report);

        report.face_map = face_map;
        let mesh = HalfEdgeMesh::from_raw(out_positions, corners, twins);
        Ok((mesh, report))
    }
}

/// Pairs half-edges over the same undirected edge. Returns the partner of every half-edge
/// (`INVALID` if none); counts non-manifold edges and detached sides in `report`.
fn pair_undirected(n: usize, corners: &[u32], report: &mut BuildReport) -> Vec<u32> {
    let lo = |h: usize| corners[h].min(corners[next_he(h)]);
    let hi = |h: usize| corners[h].max(corners[next_he(h)]);
    let by_lo = Buckets::new(n, corners.len(), |h| Some(lo(h)));
    let mut adj = vec![INVALID; corners.len()];
    let mut group: Vec<u32> = Vec::new();
    let mut done = vec![false; 0];
    for v in 0..n {
        let bucket = by_lo.get(v);
        done.clear();
        done.resize(bucket.len(), false);
        for i in 0..bucket.len() {
            if done[i] {
                continue;
            }
            let other = hi(bucket[i] as usize);
            group.clear();
            for j in i..bucket.len() {
                if !done[j] && hi(bucket[j] as usize) == other {
                    done[j] = true;
                    group.push(bucket[j]);
                }
            }
            if group.len() >= 2 {
                // Buckets are filled in half-edge order, so the group is in face order.
                adj[group[0] as usize] = group[1];
                adj[group[1] as usize] = group[0];
            }
            if group.len() > 2 {
                report.non_manifold_edges += 1;
                report.detached_face_sides += group.len() - 2;
            }
        }
    }
    adj
}

/// Finds face flips that make every component consistent: `None` if none is needed.
fn orient(corners: &[u32], adj: &[u32], face_map: &[u32]) -> Result<Option<Vec<bool>>, MeshError> {
    let nf = corners.len() / 3;
    let mut flip = vec![false; nf];
    let mut seen = vec![false; nf];
    let mut any = false;
    let mut stack = Vec::new();
    let mut component = Vec::new();
    for root in 0..nf {
        if seen[root] {
            continue;
        }
        seen[root] = true;
        stack.push(root);
        component.clear();
        while let Some(f) = stack.pop() {
            component.push(f);
            for h in 3 * f..3 * f + 3 {
                let t = adj[h];
                if t == INVALID {
                    continue;
                }
                let t = t as usize;
                let g = t / 3;
                // Same direction across the edge means opposite orientation.
                let same_dir = corners[h] == corners[t];
                let want = flip[f] ^ same_dir;
                if seen[g] {
                    if flip[g] != want {
                        return Err(MeshError::NonOrientable {
                            face: face_map[g] as usize,
                        });
                    }
                } else {
                    seen[g] = true;
                    flip[g] = want;
                    stack.push(g);
                }
            }
        }
        let flipped = component.iter().filter(|&&f| flip[f]).count();
        if 2 * flipped > component.len() {
            for &f in &component {
                flip[f] = !flip[f];
            }
        }
        any |= component.iter().any(|&f| flip[f]);
    }
    Ok(any.then_some(flip))
}

/// Gives every fan of faces around a vertex beyond the first its own copy of the vertex.
fn split_fans(
    positions: &mut Vec<DVec3>,
    corners: &mut [u32],
    twins: &[u32],
    report: &mut BuildReport,
) {
    let mut visited = vec![false; corners.len()];
    let mut owned = vec![false; positions.len()];
    let mut split = vec![false; positions.len()];
    let mut fan = Vec::new();
    for h0 in 0..corners.len() {
        if visited[h0] {
            continue;
        }
        let v = corners[h0] as usize;
        // Rotate clockwise to the start of the fan (or all the way round).
        let mut start = h0;
        loop {
            let t = twins[start];
            if t == INVALID {
                break;
            }
            let cw = next_he(t as usize);
            if cw == h0 {
                break;
            }
            start = cw;
        }
        // Sweep counter-clockwise from the start.
        fan.clear();
        let mut h = start;
        loop {
            fan.push(h);
            visited[h] = true;
            let t = twins[prev_he(h)];
            if t == INVALID || t as usize == start {
                break;
            }
            h = t as usize;
        }
        if owned[v] {
            let copy = positions.len() as u32;
            positions.push(positions[v]);
            for &h in &fan {
                corners[h] = copy;
            }
            report.vertices_added_by_splits += 1;
            if !split[v] {
                split[v] = true;
                report.split_vertices += 1;
            }
        } else {
            owned[v] = true;
        }
    }
}

/// A small, fast hasher for welding keys (FxHash's multiply-rotate).
#[derive(Clone, Copy, Default)]
struct FxBuild;

#[derive(Default)]
struct FxHasher(u64);

impl std::hash::BuildHasher for FxBuild {
    type Hasher = FxHasher;
    fn build_hasher(&self) -> FxHasher {
        FxHasher(0)
    }
}

impl std::hash::Hasher for FxHasher {
    fn write(&mut self, bytes: &[u8]) {
        for chunk in bytes.chunks(8) {
            let mut b = [0u8; 8];
            b[..chunk.len()].copy_from_slice(chunk);
            self.write_u64(u64::from_le_bytes(b));
        }
    }
    #[inline]
    fn write_u64(&mut self, x: u64) {
        self.0 = (self.0.rotate_left(5) ^ x).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
    #[inline]
    fn finish(&self) -> u64 {
        self.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ids::VertexId;
    use subtrace_fixtures as fx;

    fn build(s: &fx::Soup) -> (HalfEdgeMesh, BuildReport) {
        HalfEdgeMesh::build(&s.positions, &s.triangles, &BuildOptions::default()).expect("builds")
    }

    #[test]
    fn clean_meshes_build_unchanged() {
        for s in [
            fx::tetrahedron(),
            fx::cube(),
            fx::icosahedron(),
            fx::torus(8, 5),
            fx::grid(3, 2),
        ] {
            let (m, r) = build(&s);
            assert!(r.is_clean(), "{r:?}");
            assert_eq!(m.triangles().collect::<Vec<_>>(), s.triangles);
            m.validate().expect("valid");
        }
    }

    #[test]
    fn flipped_faces_are_reoriented_to_the_majority() {
        let mut s = fx::icosahedron();
        s.triangles[3].swap(0, 1);
        s.triangles[7].swap(1, 2);
        let (m, r) = build(&s);
        assert_eq!(r.flipped_faces, 2);
        assert_eq!(m.triangles().collect::<Vec<_>>().len(), 20);
        let orig = fx::icosahedron();
        for (t, o) in m.triangles().zip(&orig.triangles) {
            // Same cyclic order as the original.
            let rot = |t: [u32; 3], k: usize| [t[k % 3], t[(k + 1) % 3], t[(k + 2) % 3]];
            assert!((0..3).any(|k| rot(t, k) == *o), "{t:?} vs {o:?}");
        }
    }

    #[test]
    fn mobius_strip_is_an_error_naming_a_face() {
        let s = fx::mobius(10);
        let err =
            HalfEdgeMesh::build(&s.positions, &s.triangles, &BuildOptions::default()).unwrap_err();
        assert!(
            matches!(err, MeshError::NonOrientable { face } if face < 20),
            "{err}"
        );
    }

    #[test]
    fn bow_tie_vertex_is_split() {
        // Two triangles touching at vertex 0 only.
        let p = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [-1.0, 0.0, 0.0],
            [-1.0, -1.0, 0.0],
        ];
        let (m, r) =
            HalfEdgeMesh::build(&p, &[[0, 1, 2], [0, 3, 4]], &BuildOptions::default()).unwrap();
        assert_eq!((r.split_vertices, r.vertices_added_by_splits), (1, 1));
        assert_eq!(m.num_vertices(), 6);
        assert_eq!(m.position(VertexId(5)), DVec3::ZERO);
        m.validate().unwrap();
    }

    #[test]
    fn third_face_on_an_edge_is_detached() {
        let p = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.5, 1.0, 0.0],
            [0.5, -1.0, 0.0],
            [0.5, 0.0, 1.0],
        ];
        let t = [[0, 1, 2], [1, 0, 3], [0, 1, 4]];
        let (m, r) = HalfEdgeMesh::build(&p, &t, &BuildOptions::default()).unwrap();
        assert_eq!((r.non_manifold_edges, r.detached_face_sides), (1, 1));
        m.validate().unwrap();
        // The detached face still shares vertices 0 and 1 by a fan split of each.
        assert_eq!(m.num_faces(), 3);
    }

    #[test]
    fn duplicate_and_degenerate_faces_are_dropped() {
        let s = fx::tetrahedron();
        let mut t = s.triangles.clone();
        t.push([2, 1, 0]); // duplicate, other winding
        t.push([1, 1, 2]); // degenerate
        let (m, r) = HalfEdgeMesh::build(&s.positions, &t, &BuildOptions::default()).unwrap();
        assert_eq!(
            (r.duplicate_faces, r.degenerate_faces, m.num_faces()),
            (1, 1, 4)
        );
        assert_eq!(r.face_map, vec![0, 1, 2, 3]);
    }

    #[test]
    fn zero_area_faces_are_dropped_only_when_asked() {
        let p = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [2.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
        ];
        let t = [[0, 1, 2], [0, 1, 3]];
        let (m, _) = HalfEdgeMesh::build(&p, &t, &BuildOptions::default()).unwrap();
        assert_eq!(m.num_faces(), 2);
        let o = BuildOptions {
            drop_zero_area: true,
            ..BuildOptions::default()
        };
        let (m, r) = HalfEdgeMesh::build(&p, &t, &o).unwrap();
        assert_eq!(
            (m.num_faces(), r.zero_area_faces, r.unreferenced_vertices),
            (1, 1, 1)
        );
        assert_eq!(r.vertex_map, vec![Some(0), Some(1), None, Some(2)]);
    }

    #[test]
    fn bad_input_is_an_error_not_a_panic() {
        let p = [[0.0, 0.0, 0.0], [1.0, f64::NAN, 0.0], [0.0, 1.0, 0.0]];
        assert!(matches!(
            HalfEdgeMesh::build(&p, &[[0, 1, 2]], &BuildOptions::default()),
            Err(MeshError::NonFiniteCoordinate { vertex: 1, .. })
        ));
        let p = [[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        assert!(matches!(
            HalfEdgeMesh::build(&p, &[[0, 1, 2], [0, 1, 3]], &BuildOptions::default()),
            Err(MeshError::IndexOutOfRange {
                face: 1,
                index: 3,
                ..
            })
        ));
        let (m, _) = HalfEdgeMesh::build(&p, &[], &BuildOptions::default()).unwrap();
        assert_eq!((m.num_vertices(), m.num_faces()), (0, 0));
    }
}
