//! Property tests of the half-edge build over random closed and open meshes.

use std::collections::HashSet;

use proptest::prelude::*;
use subtrace_fixtures::{self as fx, Soup, proptest_config};
use subtrace_mesh::{BuildOptions, HalfEdgeMesh, VertexId};

/// A random closed or open mesh, with its expected Euler characteristic.
fn random_mesh() -> impl Strategy<Value = (Soup, i64)> {
    prop_oneof![
        (0u32..3, any::<u64>()).prop_map(|(l, s)| (fx::perturbed(fx::icosphere(l), s, 0.05), 2)),
        (3u32..12, 3u32..9).prop_map(|(n, m)| (fx::torus(n, m), 0)),
        (5usize..200, any::<u64>()).prop_map(|(n, s)| (fx::delaunay_disc(n, s), 1)),
        (0u32..2, 3u32..8, any::<u64>())
            .prop_map(|(l, n, s)| (glued(fx::icosphere(l), fx::torus(n, 4), s), 2)),
    ]
}

/// Two shapes side by side (disjoint), shuffled face order and random windings.
fn glued(a: Soup, b: Soup, seed: u64) -> Soup {
    let off = a.positions.len() as u32;
    let mut positions = a.positions;
    positions.extend(b.positions.iter().map(|p| [p[0] + 5.0, p[1], p[2]]));
    let mut triangles = a.triangles;
    triangles.extend(b.triangles.iter().map(|t| t.map(|i| i + off)));
    let mut rng = fx::Rng::new(seed);
    for i in (1..triangles.len()).rev() {
        let j = (rng.next_u64() % (i as u64 + 1)) as usize;
        triangles.swap(i, j);
    }
    Soup {
        positions,
        triangles,
    }
}

fn build(s: &Soup) -> HalfEdgeMesh {
    HalfEdgeMesh::build(&s.positions, &s.triangles, &BuildOptions::default())
        .expect("builds")
        .0
}

proptest! {
    #![proptest_config(proptest_config(64))]

    #[test]
    fn built_meshes_are_valid_with_the_right_euler_characteristic((soup, chi) in random_mesh()) {
        let m = build(&soup);
        prop_assert_eq!(m.validate(), Ok(()));
        prop_assert_eq!(m.euler_characteristic(), m.components().iter().map(|c| c.euler_characteristic()).sum::<i64>());
        // Disjoint union of an icosphere and a torus: 2 + 0.
        prop_assert_eq!(m.euler_characteristic(), chi);
        for c in m.components() {
            prop_assert_eq!(c.euler_characteristic(), 2 - 2 * c.genus() - c.boundary_loops as i64);
        }
    }

    #[test]
    fn one_ring_visits_each_neighbour_once_in_winding_order((soup, _) in random_mesh()) {
        let m = build(&soup);
        let faces: HashSet<[u32; 3]> = m.triangles().flat_map(|[a, b, c]| [[a, b, c], [b, c, a], [c, a, b]]).collect();
        for v in m.vertices() {
            let ring: Vec<VertexId> = m.one_ring(v).collect();
            let distinct: HashSet<VertexId> = ring.iter().copied().collect();
            prop_assert_eq!(distinct.len(), ring.len(), "a neighbour repeats around {:?}", v);
            prop_assert_eq!(ring.len(), m.valence(v));
            let closed = !m.is_boundary_vertex(v);
            let pairs = if closed { ring.len() } else { ring.len() - 1 };
            for i in 0..pairs {
                let (a, b) = (ring[i], ring[(i + 1) % ring.len()]);
                prop_assert!(faces.contains(&[v.0, a.0, b.0]), "({:?},{:?},{:?}) is not a face", v, a, b);
            }
            // Every neighbour by edges appears in the ring.
            let by_edges = m.edges().filter_map(|e| {
                let (a, b) = m.edge_vertices(e);
                if a == v { Some(b) } else if b == v { Some(a) } else { None }
            }).collect::<HashSet<_>>();
            prop_assert_eq!(by_edges, distinct);
        }
    }

    #[test]
    fn rebuilding_from_the_output_gives_the_same_mesh((soup, _) in random_mesh()) {
        let m = build(&soup);
        let p: Vec<[f64; 3]> = m.positions().iter().map(|p| p.to_array()).collect();
        let t: Vec<[u32; 3]> = m.triangles().collect();
        let (again, report) = HalfEdgeMesh::build(&p, &t, &BuildOptions::default()).unwrap();
        prop_assert!(report.is_clean());
        prop_assert_eq!(again, m);
    }

    #[test]
    fn random_windings_are_repaired((soup, _) in random_mesh(), seed in any::<u64>()) {
        let mut flipped = soup.clone();
        let mut rng = fx::Rng::new(seed);
        let mut count = 0;
        for t in &mut flipped.triangles {
            if rng.unit() < 0.3 {
                t.swap(1, 2);
                count += 1;
            }
        }
        let (m, r) = HalfEdgeMesh::build(&flipped.positions, &flipped.triangles, &BuildOptions::default()).unwrap();
        prop_assert_eq!(m.validate(), Ok(()));
        prop_assert!(count == 0 || r.flipped_faces > 0);
        // Within each component, every face has the original winding, or every face the
        // reversed one.
        let same_cycle = |t: [u32; 3], o: [u32; 3]| (0..3).any(|k| [t[k], t[(k + 1) % 3], t[(k + 2) % 3]] == o);
        for c in m.components() {
            let agree: Vec<bool> = c.faces.iter().map(|&f| {
                let t = m.face_vertices(f).map(|v| v.0);
                same_cycle(t, soup.triangles[r.face_map[f.idx()] as usize])
            }).collect();
            prop_assert!(agree.iter().all(|&a| a) || agree.iter().all(|&a| !a));
        }
        let reference = build(&soup);
        prop_assert_eq!(m.num_edges(), reference.num_edges());
        prop_assert_eq!(m.boundary_loops().len(), reference.boundary_loops().len());
    }

    #[test]
    fn arbitrary_index_lists_never_panic(n in 1usize..20, tris in proptest::collection::vec([0u32..24, 0u32..24, 0u32..24], 0..60)) {
        let p: Vec<[f64; 3]> = (0..n).map(|i| [i as f64, (i * i % 7) as f64, (i % 3) as f64]).collect();
        if let Ok((m, _)) = HalfEdgeMesh::build(&p, &tris, &BuildOptions::default()) {
            prop_assert_eq!(m.validate(), Ok(()));
        }
    }
}
