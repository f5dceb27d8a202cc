//! Property tests of the schemes and uniform refinement (proptest, fixed seed), and the
//! limit facts of Loop's scheme.

use glam::{DMat3, DVec3};
use proptest::prelude::*;
use subtrace_fixtures::{self as fx, Soup, proptest_config};
use subtrace_mesh::{BuildOptions, HalfEdgeMesh, VertexId};
use subtrace_subdiv::limit::{loop_limit_normals, loop_limit_values};
use subtrace_subdiv::{Creases, Scheme, refine_uniform};

fn build(s: &Soup) -> HalfEdgeMesh {
    HalfEdgeMesh::build(&s.positions, &s.triangles, &BuildOptions::default())
        .unwrap()
        .0
}

fn random_mesh() -> impl Strategy<Value = Soup> {
    prop_oneof![
        (0u32..2, any::<u64>()).prop_map(|(l, s)| fx::perturbed(fx::icosphere(l), s, 0.1)),
        (3u32..7, 3u32..6, any::<u64>()).prop_map(|(n, m, s)| fx::perturbed(
            fx::torus(n, m),
            s,
            0.05
        )),
        (5usize..40, any::<u64>()).prop_map(|(n, s)| fx::delaunay_disc(n, s)),
        Just(fx::cube()),
        Just(fx::tetrahedron()),
    ]
}

fn scheme() -> impl Strategy<Value = Scheme> {
    prop_oneof![Just(Scheme::Loop), Just(Scheme::Butterfly)]
}

fn affine() -> impl Strategy<Value = (DMat3, DVec3)> {
    (
        proptest::array::uniform9(-2.0f64..2.0),
        proptest::array::uniform3(-5.0f64..5.0),
    )
        .prop_map(|(m, t)| {
            let mut mat = DMat3::from_cols_array(&m);
            if mat.determinant().abs() < 0.1 {
                mat += DMat3::IDENTITY;
            }
            (mat, DVec3::from_array(t))
        })
}

fn creases_for(mesh: &HalfEdgeMesh, seed: u64) -> Creases {
    // Sometimes tag a few random interior edges, to exercise the crease rules too.
    let mut rng = fx::Rng::new(seed);
    if rng.unit() < 0.5 {
        return Creases::none();
    }
    Creases::from_edges(mesh, mesh.edges().filter(|_| rng.unit() < 0.15))
}

proptest! {
    #![proptest_config(proptest_config(24))]

    #[test]
    fn subdivision_commutes_with_affine_maps(soup in random_mesh(), scheme in scheme(), (m, t) in affine(), seed in any::<u64>()) {
        let mesh = build(&soup);
        let creases = creases_for(&mesh, seed);
        let s = refine_uniform(&mesh, scheme, 2, &creases);
        let mut moved = mesh.clone();
        moved.set_positions(mesh.positions().iter().map(|&p| m * p + t).collect());
        let sm = refine_uniform(&moved, scheme, 2, &creases);
        let scale = 1.0 + moved.positions().iter().map(|p| p.abs().max_element()).fold(0.0, f64::max);
        for (a, b) in s.finest().mesh.positions().iter().zip(sm.finest().mesh.positions()) {
            prop_assert!((m * *a + t - *b).abs().max_element() < 1e-12 * scale * 16.0);
        }
        if scheme == Scheme::Loop {
            let la = s.limit_positions();
            let lb = sm.limit_positions();
            for (a, b) in la.iter().zip(&lb) {
                prop_assert!((m * *a + t - *b).abs().max_element() < 1e-12 * scale * 16.0);
            }
        }
    }

    #[test]
    fn a_planar_mesh_stays_planar(n in 5usize..60, seed in any::<u64>(), scheme in scheme(), (a, b, c) in (-1.0f64..1.0, -1.0f64..1.0, -3.0f64..3.0)) {
        let mut soup = fx::delaunay_disc(n, seed);
        for p in &mut soup.positions {
            p[2] = a * p[0] + b * p[1] + c;
        }
        let mesh = build(&soup);
        let s = refine_uniform(&mesh, scheme, 3, &creases_for(&mesh, seed));
        for p in s.finest().mesh.positions() {
            prop_assert!((p.z - (a * p.x + b * p.y + c)).abs() < 1e-12);
        }
    }

    #[test]
    fn loop_points_lie_in_the_convex_hull_of_their_stencil(soup in random_mesh(), seed in any::<u64>()) {
        // Every Loop weight is non-negative, so along any direction a new point projects
        // between its stencil points' projections. The stencil of a new vertex is within
        // its parent's 1-ring (the even vertex's ring, or the edge's two faces).
        let mesh = build(&soup);
        let creases = creases_for(&mesh, seed);
        let s = refine_uniform(&mesh, Scheme::Loop, 1, &creases);
        let child = &s.finest().mesh;
        let mut rng = fx::Rng::new(seed);
        let dirs: Vec<DVec3> = (0..6).map(|_| DVec3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0))).collect();
        let nv = mesh.num_vertices();
        for v in mesh.vertices() {
            let mut pts: Vec<DVec3> = mesh.one_ring(v).map(|r| mesh.position(r)).collect();
            pts.push(mesh.position(v));
            let q = child.position(v);
            for d in &dirs {
                let (lo, hi) = pts.iter().fold((f64::MAX, f64::MIN), |(lo, hi), p| (lo.min(p.dot(*d)), hi.max(p.dot(*d))));
                prop_assert!(q.dot(*d) >= lo - 1e-12 && q.dot(*d) <= hi + 1e-12);
            }
        }
        for e in mesh.edges() {
            let h = mesh.edge_half_edge(e);
            let mut pts = vec![mesh.position(mesh.origin(h)), mesh.position(mesh.dest(h)), mesh.position(mesh.origin(mesh.prev(h)))];
            if let Some(t) = mesh.twin(h) {
                pts.push(mesh.position(mesh.origin(mesh.prev(t))));
            }
            let q = child.position(VertexId::new(nv + e.idx()));
            for d in &dirs {
                let (lo, hi) = pts.iter().fold((f64::MAX, f64::MIN), |(lo, hi), p| (lo.min(p.dot(*d)), hi.max(p.dot(*d))));
                prop_assert!(q.dot(*d) >= lo - 1e-12 && q.dot(*d) <= hi + 1e-12);
            }
        }
    }

    #[test]
    fn butterfly_keeps_old_vertices_at_every_level(soup in random_mesh(), seed in any::<u64>()) {
        let mesh = build(&soup);
        let s = refine_uniform(&mesh, Scheme::Butterfly, 3, &creases_for(&mesh, seed));
        for w in s.levels().windows(2) {
            let (parent, child) = (&w[0].mesh, &w[1].mesh);
            prop_assert_eq!(&child.positions()[..parent.num_vertices()], parent.positions());
        }
    }

    #[test]
    fn loop_limit_positions_do_not_depend_on_the_level(soup in random_mesh(), seed in any::<u64>()) {
        // With tagged edges half the time: crease vertices, corners and darts (one crease
        // edge, whose limit is its 1-ring matrix's eigenvector), and boundaries.
        let mesh = build(&soup);
        let creases = creases_for(&mesh, seed);
        let s = refine_uniform(&mesh, Scheme::Loop, 3, &creases);
        let l0 = loop_limit_values(&s.levels()[0], mesh.positions());
        for level in &s.levels()[1..] {
            let lk = loop_limit_values(level, level.mesh.positions());
            for v in 0..mesh.num_vertices() {
                prop_assert!((lk[v] - l0[v]).length() < 1e-12 * (1.0 + l0[v].length()), "vertex {}: {} vs {}", v, lk[v], l0[v]);
            }
        }
    }

    #[test]
    fn euler_characteristic_is_kept_and_every_level_validates(soup in random_mesh(), scheme in scheme()) {
        let mesh = build(&soup);
        let s = refine_uniform(&mesh, scheme, 3, &Creases::none());
        for level in s.levels() {
            prop_assert_eq!(level.mesh.validate(), Ok(()));
            prop_assert_eq!(level.mesh.euler_characteristic(), mesh.euler_characteristic());
            prop_assert_eq!(level.mesh.boundary_loops().len(), mesh.boundary_loops().len());
        }
    }
}

#[test]
fn loop_limit_positions_are_exact_along_a_closed_crease_loop() {
    // A torus with one meridian tagged: every crease vertex has exactly two crease edges.
    let (n, m) = (8u32, 6u32);
    let mesh = build(&fx::perturbed(fx::torus(n, m), 5, 0.05));
    let meridian = |v: VertexId| v.0 < m; // vertices (0, j)
    let creases = Creases::from_edges(
        &mesh,
        mesh.edges().filter(|&e| {
            let (a, b) = mesh.edge_vertices(e);
            meridian(a) && meridian(b)
        }),
    );
    assert_eq!(creases.count(), m as usize);
    let s = refine_uniform(&mesh, Scheme::Loop, 3, &creases);
    let l0 = loop_limit_values(&s.levels()[0], mesh.positions());
    for level in &s.levels()[1..] {
        let lk = loop_limit_values(level, level.mesh.positions());
        for v in 0..mesh.num_vertices() {
            assert!((lk[v] - l0[v]).length() < 1e-12, "vertex {v}");
        }
    }
}

#[test]
fn icosahedron_contracts_to_its_limit_by_0_204534_per_level() {
    // The shipped icosahedron (the reference README's figures are for it).
    let soup =
        subtrace_mesh::io::read_mesh(&fx::data_meshes_dir().join("icosahedron.obj")).unwrap();
    let mesh = soup.build(&BuildOptions::default()).unwrap().0;
    let s = refine_uniform(&mesh, Scheme::Loop, 6, &Creases::none());
    let limit = loop_limit_values(&s.levels()[0], mesh.positions());
    // The README's figures are the largest coordinate difference (L∞) for vertex 0; the
    // Euclidean distance is 0.2921909 at level 0, and the ratio is the same in any norm.
    let dist = |k: usize| {
        (s.levels()[k].mesh.position(VertexId(0)) - limit[0])
            .abs()
            .max_element()
    };
    assert!((dist(0) - 0.2485524).abs() < 1e-7, "{}", dist(0));
    assert!((dist(6) - 1.819742e-05).abs() < 1e-11, "{}", dist(6));
    for k in 1..=6 {
        for v in 0..12 {
            let d =
                |k: usize| (s.levels()[k].mesh.position(VertexId(v)) - limit[v as usize]).length();
            assert!(
                (d(k) / d(k - 1) - 0.204534).abs() < 1e-6,
                "level {k} vertex {v}: {}",
                d(k) / d(k - 1)
            );
        }
    }
}

/// The angle between the limit normal at each base vertex and the area-weighted normal of
/// the level-8 faces around it.
fn max_normal_error(
    mesh: &HalfEdgeMesh,
    creases: &Creases,
    pick: impl Fn(VertexId) -> bool,
) -> f64 {
    let s = refine_uniform(mesh, Scheme::Loop, 8, creases);
    let normals = loop_limit_normals(&s.levels()[0]);
    let fine = &s.finest().mesh;
    let mut worst: f64 = 0.0;
    for v in mesh.vertices().filter(|&v| pick(v)) {
        let fan: DVec3 = fine
            .outgoing_ccw(v)
            .map(|h| fine.face_normal(fine.face(h)))
            .sum();
        worst = worst.max(fan.normalize().angle_between(normals[v.idx()]));
    }
    worst
}

#[test]
fn limit_normals_match_the_level_8_faces_at_interior_vertices() {
    let mesh = build(&fx::perturbed(fx::icosahedron(), 3, 0.15));
    let e = max_normal_error(&mesh, &Creases::none(), |_| true);
    assert!(e < 1e-3, "{e}");
    let cube = build(&fx::cube());
    let e = max_normal_error(&cube, &Creases::none(), |_| true);
    assert!(e < 1e-3, "{e}");
}

#[test]
fn limit_normals_match_the_level_8_faces_at_boundary_vertices() {
    let mut soup = fx::grid(4, 4);
    for p in &mut soup.positions {
        p[2] = 0.1 * ((p[0] - 2.0).powi(2) - (p[1] - 2.0).powi(2));
    }
    let mesh = build(&soup);
    let boundary_non_corner = |v: VertexId| mesh.is_boundary_vertex(v) && mesh.valence(v) > 2;
    let e = max_normal_error(&mesh, &Creases::none(), boundary_non_corner);
    assert!(e < 1e-3, "{e}");
    let disc = build(&fx::delaunay_disc(30, 11));
    let e = max_normal_error(&disc, &Creases::none(), |v| disc.valence(v) > 2);
    assert!(e < 1e-3, "{e}");
}

/// Every side of every vertex with two or more sides: the side normal the tessellation gives
/// the base faces' corners there ([`subtrace_subdiv::Tessellation::normal_indices`]), the
/// vertex's normal (the sides' average), the normalised sum of the level-`deep` face normals
/// at the vertex on that side (face `f` of level 0 has its corner-`i` descendant at level
/// `k` at `4^k f + i (4^k − 1)/3` in the canonical numbering), and the side's face count.
fn sides_against_deep_faces(
    mesh: &HalfEdgeMesh,
    creases: &Creases,
    deep: u32,
) -> Vec<(DVec3, DVec3, DVec3, usize)> {
    let base = refine_uniform(mesh, Scheme::Loop, 0, creases).tessellation();
    let fine = refine_uniform(mesh, Scheme::Loop, deep as usize, creases);
    let fine = &fine.finest().mesh;
    let k = 4u32.pow(deep);
    let mut sides: std::collections::BTreeMap<u32, (DVec3, DVec3, usize)> = Default::default();
    for (f, names) in base.normal_indices.iter().enumerate() {
        for (i, &n) in names.iter().enumerate() {
            if (n as usize) >= base.positions.len() {
                let corner = subtrace_mesh::FaceId(f as u32 * k + i as u32 * (k - 1) / 3);
                let vertex = base.normals[base.triangles[f][i] as usize];
                let side = sides.entry(n).or_insert((vertex, DVec3::ZERO, 0));
                side.1 += fine.face_normal(corner);
                side.2 += 1;
                if std::env::var_os("DBG").is_some() && side.2 == 1 {
                    let v = subtrace_mesh::VertexId(base.triangles[f][i]);
                    eprintln!(
                        "side {n} vertex {} creases {:?} valence {} pos {:?}",
                        v.idx(),
                        mesh.outgoing_ccw(v)
                            .filter(|&h| creases.is_crease(mesh, mesh.edge(h)))
                            .map(|h| mesh.dest(h).idx())
                            .collect::<Vec<_>>(),
                        mesh.valence(v),
                        mesh.outgoing_ccw(v)
                            .map(|h| creases.is_crease(mesh, mesh.edge(h)))
                            .collect::<Vec<_>>()
                    );
                }
            }
        }
    }
    sides
        .into_iter()
        .map(|(n, (vertex, faces, count))| {
            (base.normals[n as usize], vertex, faces.normalize(), count)
        })
        .collect()
}

/// Checks each side normal against the faces on its side at levels 5 and 7: the faces
/// converge to it (under these crease rules at a rate set by the side's width: about 1/2
/// per level for three faces, 0.75 for four, 0.9 for five), so their angle to it shrinks by
/// at least 0.85 over the two levels, and, where the sides part by more than 3°, it is at
/// most half the angle to the vertex's average normal (below it for the slow sides of four
/// or more faces), so swapped or averaged sides fail. A
/// corner's sides of three or more faces keep the corner's normal
/// (`stencil::loop_sector_normals`) and are not compared. Returns the number of sides
/// compared and the largest angle at level 7.
fn check_sides(mesh: &HalfEdgeMesh, creases: &Creases, what: &str) -> (usize, f64) {
    let deep = sides_against_deep_faces(mesh, creases, 7);
    let coarse = sides_against_deep_faces(mesh, creases, 5);
    let (mut compared, mut worst) = (0, 0.0f64);
    for (&(side, vertex, faces, count), &(_, _, faces5, _)) in deep.iter().zip(&coarse) {
        if side == vertex {
            continue;
        }
        compared += 1;
        let (e7, e5) = (side.angle_between(faces), side.angle_between(faces5));
        worst = worst.max(e7);
        assert!(e7 <= 0.85 * e5 + 1e-6, "{what}: {count} faces, {e5} → {e7}");
        if side.angle_between(vertex) > 0.05 {
            let averaged = vertex.angle_between(faces);
            let share = if count <= 3 { 0.5 } else { 1.0 };
            assert!(e7 < share * averaged, "{what}: {e7} against {averaged}");
        }
    }
    (compared, worst)
}

#[test]
fn side_normals_match_the_deep_faces_on_each_side_of_creases_and_corners() {
    // The cube's twelve edges: every vertex a corner of three sides (flat, so exact).
    let cube = build(&fx::cube());
    let creases = Creases::by_dihedral_angle(&cube, 30.0);
    let (n, worst) = check_sides(&cube, &creases, "cube");
    assert!(n == 24 && worst < 1e-9, "{n} {worst}");
    // A closed loop of creases round a torus: two sides at each of its eight vertices.
    let torus = build(&fx::perturbed(fx::torus(8, 5), 4, 0.03));
    let ring = torus.edges().filter(|&e| {
        let (a, b) = torus.edge_vertices(e);
        a.idx() % 5 == 0 && b.idx() % 5 == 0
    });
    let creases = Creases::from_edges(&torus, ring);
    let (n, worst) = check_sides(&torus, &creases, "torus");
    assert!(n == 16 && worst < 0.002, "{n} {worst}");
    // Creases on perturbed icospheres: crease vertices, darts and corners mixed.
    let mut total = 0;
    for seed in 0..6 {
        let ico = build(&fx::perturbed(fx::icosphere(1), seed, 0.1));
        let edges = ico.edges().filter(|e| e.idx() % 7 == seed as usize);
        let creases = Creases::from_edges(&ico, edges);
        total += check_sides(&ico, &creases, &format!("icosphere {seed}")).0;
    }
    assert!(total > 40, "{total} sides");
}

/// The largest angle, over the base vertices `pick` keeps, between the limit normal made at
/// level 0 and the one made at each level to `levels`.
fn normal_level_drift(
    mesh: &HalfEdgeMesh,
    creases: &Creases,
    levels: usize,
    pick: impl Fn(VertexId) -> bool,
) -> f64 {
    let s = refine_uniform(mesh, Scheme::Loop, levels, creases);
    let n0 = loop_limit_normals(&s.levels()[0]);
    let mut worst: f64 = 0.0;
    for level in &s.levels()[1..] {
        let nk = loop_limit_normals(level);
        for v in mesh.vertices().filter(|&v| pick(v)) {
            worst = worst.max(nk[v.idx()].angle_between(n0[v.idx()]));
        }
    }
    worst
}

/// Per base vertex `pick` keeps: the angle between its limit normal (made at level 0) and
/// the normalised sum of the level-`deep` face normals around it.
fn normal_against_faces(
    mesh: &HalfEdgeMesh,
    creases: &Creases,
    deep: usize,
    pick: impl Fn(VertexId) -> bool,
) -> Vec<f64> {
    let s = refine_uniform(mesh, Scheme::Loop, deep, creases);
    let normals = loop_limit_normals(&s.levels()[0]);
    let fine = &s.finest().mesh;
    mesh.vertices()
        .filter(|&v| pick(v))
        .map(|v| {
            let fan: DVec3 = fine
                .outgoing_ccw(v)
                .map(|h| fine.face_normal(fine.face(h)))
                .sum();
            fan.normalize().angle_between(normals[v.idx()])
        })
        .collect()
}

#[test]
fn a_darts_limit_normal_does_not_depend_on_the_level_and_the_deep_faces_converge_to_it() {
    // Darts (one crease edge) of valences 5 to 7 on a perturbed icosphere and torus. The
    // normal made from the 1-ring's eigenvectors is the same at every level (to 2e-8 rad at
    // one valence-5 dart; the smooth formula drifted by 0.13 rad on these meshes),
    // and the faces round each dart turn towards it level by level (at about 0.68 per
    // level: 0.025, 0.017, 0.012, 0.008 rad at levels 5 to 8 for the slowest): their angle
    // to it at level 7 is under 0.6 of level 5's, where a wrong normal would hold them off.
    let meshes = [
        build(&fx::perturbed(fx::icosphere(1), 5, 0.1)),
        build(&fx::perturbed(fx::torus(7, 5), 6, 0.05)),
    ];
    let mut darts = 0;
    for mesh in &meshes {
        // One crease edge at every third vertex: from it to its first ring neighbour.
        let edges: Vec<_> = mesh
            .vertices()
            .filter(|v| v.idx() % 3 == 0)
            .filter_map(|v| mesh.outgoing(v).map(|h| mesh.edge(h)))
            .collect();
        let creases = Creases::from_edges(mesh, edges);
        let crease_count = |v: VertexId| {
            mesh.outgoing_ccw(v)
                .filter(|&h| creases.is_crease(mesh, mesh.edge(h)))
                .count()
        };
        let is_dart = |v: VertexId| !mesh.is_boundary_vertex(v) && crease_count(v) == 1;
        darts += mesh.vertices().filter(|&v| is_dart(v)).count();
        let drift = normal_level_drift(mesh, &creases, 4, is_dart);
        assert!(drift < 1e-6, "dart normals drift {drift} rad over levels");
        let coarse = normal_against_faces(mesh, &creases, 5, is_dart);
        let deep = normal_against_faces(mesh, &creases, 7, is_dart);
        for (e5, e7) in coarse.iter().zip(&deep) {
            assert!(*e7 <= 0.6 * e5 + 1e-9, "a dart's faces: {e5} -> {e7} rad");
        }
    }
    assert!(darts > 10, "{darts} darts");
}
