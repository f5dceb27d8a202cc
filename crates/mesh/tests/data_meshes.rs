//! Every shipped mesh reads, builds, validates and has the counts of the table in
//! `data/meshes/PROVENANCE.md` (copied from the shared mesh README).

use subtrace_fixtures::data_meshes_dir;
use subtrace_mesh::{BuildOptions, HalfEdgeMesh, io};

/// name, V, F, boundary loops, genus (None: not a single surface).
const TABLE: &[(&str, usize, usize, usize, Option<i64>)] = &[
    ("bunny", 1839, 3674, 0, Some(0)),
    ("knot1", 3200, 6400, 0, Some(1)),
    ("fandisk", 6475, 12946, 0, Some(0)),
    ("mech-holes-shark", 5246, 10192, 4, Some(0)),
    ("teapot", 529, 992, 6, None),
    ("icosahedron", 12, 20, 0, Some(0)),
    ("cube", 8, 12, 0, Some(0)),
    ("tetrahedron", 4, 4, 0, Some(0)),
    ("octahedron", 6, 8, 0, Some(0)),
    ("grid4x4", 25, 32, 1, Some(0)),
];

fn load(
    name: &str,
) -> (
    HalfEdgeMesh,
    subtrace_mesh::BuildReport,
    subtrace_mesh::TriangleSoup,
) {
    let soup = io::read_mesh(&data_meshes_dir().join(format!("{name}.obj"))).expect("reads");
    let (m, r) = soup.build(&BuildOptions::default()).expect("builds");
    (m, r, soup)
}

#[test]
fn every_shipped_mesh_matches_the_table() {
    for &(name, v, f, loops, genus) in TABLE {
        let (m, r, soup) = load(name);
        assert_eq!(
            (soup.positions.len(), soup.triangles.len()),
            (v, f),
            "{name}: file counts"
        );
        m.validate().unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(m.boundary_loops().len(), loops, "{name}: boundary loops");
        assert_eq!(m.num_faces(), f, "{name}: faces kept");
        assert_eq!(
            m.num_vertices(),
            v + r.vertices_added_by_splits,
            "{name}: vertices"
        );
        if let Some(g) = genus {
            let c = m.components();
            assert_eq!(c.len(), 1, "{name}: one component");
            assert_eq!(c[0].genus(), g, "{name}: genus");
            assert!(r.is_clean(), "{name}: {r:?}");
        }
    }
}

#[test]
fn teapot_has_three_components_and_its_pinch_vertex_is_split() {
    let (m, r, soup) = load("teapot");
    // The file: three pieces that share vertices (union-find over face corners).
    let mut parent: Vec<usize> = (0..soup.positions.len()).collect();
    fn root(p: &mut [usize], mut i: usize) -> usize {
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }
    for t in &soup.triangles {
        for k in 1..3 {
            let (a, b) = (
                root(&mut parent, t[0] as usize),
                root(&mut parent, t[k] as usize),
            );
            parent[a] = b;
        }
    }
    let pieces: std::collections::HashSet<usize> =
        (0..parent.len()).map(|i| root(&mut parent, i)).collect();
    assert_eq!(pieces.len(), 3);
    // The pinch vertex joins two surfaces at one point only: split, they are four.
    assert_eq!(m.components().len(), 4);
    assert_eq!(
        (r.split_vertices, r.vertices_added_by_splits),
        (1, 1),
        "{r:?}"
    );
    assert_eq!(r.non_manifold_edges, 0);
    assert_eq!(m.num_vertices(), 530);
}

#[test]
fn shipped_meshes_round_trip_through_obj_and_ply_bit_identically() {
    let dir = std::env::temp_dir().join(format!("subtrace-mesh-rt-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for &(name, ..) in TABLE {
        let (m, _, _) = load(name);
        let tris: Vec<[u32; 3]> = m.triangles().collect();
        for ext in ["obj", "ply"] {
            let path = dir.join(format!("{name}.{ext}"));
            io::write_mesh(&path, m.positions(), &tris, &[], "round trip").unwrap();
            let back = io::read_mesh(&path).unwrap();
            assert_eq!(back.triangles, tris, "{name}.{ext}");
            let same = back
                .positions
                .iter()
                .zip(m.positions())
                .all(|(a, b)| a.map(f64::to_bits) == b.to_array().map(f64::to_bits));
            assert!(
                same && back.positions.len() == m.num_vertices(),
                "{name}.{ext}: positions"
            );
            let (m2, _) = back.build(&BuildOptions::default()).unwrap();
            assert_eq!(m2, m, "{name}.{ext}: rebuilt mesh");
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}
