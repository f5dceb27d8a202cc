//! Adaptive subdivision against uniform subdivision, and its invariants: every vertex it
//! makes is uniform subdivision's vertex, refined everywhere it is uniform subdivision
//! pushed to the limit, its tessellation is watertight, no leaf is left satisfying `P`,
//! and the hierarchy validates (the existence rule).

use glam::DVec3;
use subtrace_fixtures::{self as fx, data_meshes_dir};
use subtrace_mesh::{BuildOptions, HalfEdgeMesh, io};
use subtrace_render::{Camera, Projection};
use subtrace_subdiv::predicate::{angular_size, leaf_volume};
use subtrace_subdiv::{
    AdaptiveOptions, AdaptiveRefiner, Creases, EverythingView, RaySet, Scheme, StopReason, View,
    refine_uniform,
};

const MESHES: &[&str] = &[
    "tetrahedron",
    "octahedron",
    "icosahedron",
    "cube",
    "grid4x4",
    "bunny",
    "knot1",
    "fandisk",
    "mech-holes-shark",
    "teapot",
];

fn load(name: &str) -> HalfEdgeMesh {
    let soup = io::read_mesh(&data_meshes_dir().join(format!("{name}.obj"))).unwrap();
    soup.build(&BuildOptions::default()).unwrap().0
}

fn bbox(m: &HalfEdgeMesh) -> (DVec3, f64) {
    let (lo, hi) = m.bounding_box().unwrap();
    ((lo + hi) / 2.0, (hi - lo).length())
}

/// A random camera around the mesh, looking near its centre.
fn random_view(m: &HalfEdgeMesh, seed: u64, size: u32) -> Camera {
    let (c, d) = bbox(m);
    let mut rng = fx::Rng::new(seed);
    let dir = DVec3::new(
        rng.range(-1.0, 1.0),
        rng.range(-1.0, 1.0),
        rng.range(-1.0, 1.0),
    )
    .normalize_or(DVec3::Z);
    let dist = rng.range(0.6, 2.0) * d;
    let target = c + 0.15
        * d
        * DVec3::new(
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
        );
    let up = if dir.cross(DVec3::Y).length() > 0.1 {
        DVec3::Y
    } else {
        DVec3::X
    };
    let projection = Projection::Pinhole {
        fov_y_deg: rng.range(20.0, 60.0),
    };
    Camera::new(c + dist * dir, target, up, projection, size, size * 3 / 4).unwrap()
}

/// A refiner of `mesh` without creases, with the default options but `max_level`.
fn refiner(mesh: &HalfEdgeMesh, scheme: Scheme, max_level: u8) -> AdaptiveRefiner {
    AdaptiveRefiner::new(
        mesh,
        scheme,
        &Creases::none(),
        AdaptiveOptions {
            max_level,
            ..Default::default()
        },
    )
}

fn max_level_for(m: &HalfEdgeMesh) -> u8 {
    if m.num_faces() > 5000 {
        3
    } else if m.num_faces() > 500 {
        4
    } else {
        6
    }
}

/// Checks that every corner of every triangle of `r`'s hierarchy has the position uniform
/// subdivision gives it at its level (to 1e-12 of the mesh size); returns the number checked.
fn assert_vertices_are_uniforms(
    name: &str,
    mesh: &HalfEdgeMesh,
    scheme: Scheme,
    r: &AdaptiveRefiner,
    deepest: u8,
) -> usize {
    let h = r.hierarchy();
    h.validate().unwrap_or_else(|e| panic!("{name}: {e}"));
    let u = refine_uniform(mesh, scheme, usize::from(deepest), &Creases::none());
    let scale = bbox(mesh).1;
    let mut checked = 0;
    for (t, tri) in h.tris() {
        let level = &u.levels()[usize::from(tri.level())].mesh;
        let f = h.canonical_index(t);
        let want = level.face_vertices(subtrace_mesh::FaceId(f as u32));
        for (&lv, &w) in tri.corners().iter().zip(&want) {
            let got = h.position(lv).unwrap();
            let exp = level.position(w);
            assert!(
                (got - exp).length() <= 1e-12 * scale,
                "{name} {scheme:?} tri {t} level {}: {got} vs {exp}",
                tri.level()
            );
            checked += 1;
        }
    }
    checked
}

#[test]
fn every_vertex_the_hierarchy_makes_is_uniform_subdivisions_vertex() {
    for scheme in [Scheme::Loop, Scheme::Butterfly] {
        for name in MESHES {
            let mesh = load(name);
            let max_level = max_level_for(&mesh);
            let view = random_view(&mesh, 7, 96);
            let mut r = refiner(&mesh, scheme, max_level);
            let stats = r.refine(&&view);
            let checked =
                assert_vertices_are_uniforms(name, &mesh, scheme, &r, stats.deepest_level);
            assert!(
                checked > 3 * mesh.num_faces(),
                "{name}: it refined something"
            );
        }
    }
}

#[test]
fn without_local_areas_the_closure_alone_keeps_every_invariant_with_fewer_triangles() {
    // Selected leaves split alone: their neighbours are split only when the existence rule
    // needs them, for a child selected in turn.
    for scheme in [Scheme::Loop, Scheme::Butterfly] {
        for name in ["bunny", "cube", "teapot", "mech-holes-shark"] {
            let mesh = load(name);
            let view = random_view(&mesh, 11, 96);
            let run = |local_areas| {
                let options = AdaptiveOptions {
                    max_level: max_level_for(&mesh),
                    local_areas,
                    ..AdaptiveOptions::default()
                };
                let mut r = AdaptiveRefiner::new(&mesh, scheme, &Creases::none(), options);
                let stats = r.refine(&&view);
                (r, stats)
            };
            let (with, _) = run(true);
            let (without, stats) = run(false);
            assert_vertices_are_uniforms(name, &mesh, scheme, &without, stats.deepest_level);
            assert!(
                stats.iterations.iter().all(|it| it.redundancy == 0)
                    && without.leaf_count() < with.leaf_count(),
                "{name} {scheme:?}: {} leaves without local areas, {} with",
                without.leaf_count(),
                with.leaf_count()
            );
            let defects = without.tessellate().edge_defects();
            assert!(
                defects.1 == 0 && (!mesh.is_closed() || defects.0 == 0),
                "{name} {scheme:?}: {defects:?}"
            );
        }
    }
}

#[test]
fn refined_everywhere_it_is_uniform_subdivision_pushed_to_the_limit() {
    for scheme in [Scheme::Loop, Scheme::Butterfly] {
        for name in ["icosahedron", "cube", "grid4x4", "teapot"] {
            let mesh = load(name);
            let levels = 3u8;
            let mut r = refiner(&mesh, scheme, levels);
            let stats = r.refine(&EverythingView {
                eye: DVec3::new(100.0, 0.0, 0.0),
                epsilon: 0.0,
            });
            assert_eq!(stats.stop, StopReason::MaxLevel);
            let tess = r.tessellate();
            let u = refine_uniform(&mesh, scheme, usize::from(levels), &Creases::none());
            let limit = u.limit_positions();
            // Loop: limit normals; butterfly: Gouraud normals of the same triangles.
            let normals = u.normals();
            let fine = &u.finest().mesh;
            assert_eq!(tess.triangles.len(), fine.num_faces(), "{name}");
            // Leaves are in hierarchy order; map each to its canonical face.
            let h = r.hierarchy();
            let leaves: Vec<u32> = h.leaves().map(|(t, _)| t).collect();
            let scale = bbox(&mesh).1;
            for (k, &t) in leaves.iter().enumerate() {
                let f = h.canonical_index(t) as u32;
                let want = fine.face_vertices(subtrace_mesh::FaceId(f));
                for i in 0..3 {
                    let got = tess.positions[tess.triangles[k][i] as usize];
                    let exp = limit[want[i].idx()];
                    assert!(
                        (got - exp).length() <= 1e-12 * scale,
                        "{name} {scheme:?}: {got} vs {exp}"
                    );
                    let n = tess.normals[tess.triangles[k][i] as usize];
                    let want_n = normals[want[i].idx()];
                    assert!(
                        (n - want_n).length() <= 1e-9,
                        "{name} {scheme:?}: normal {n} vs {want_n}"
                    );
                }
                assert_eq!(tess.levels[k], levels);
            }
            assert_eq!(
                tess.edge_defects(),
                if fine.is_closed() {
                    (0, 0)
                } else {
                    (
                        fine.edges().filter(|&e| fine.is_boundary_edge(e)).count(),
                        0,
                    )
                }
            );
        }
    }
}

#[test]
fn refined_everywhere_with_creases_each_side_of_a_crease_has_uniforms_normal() {
    // The cube's edges (corners of three sides), fandisk's sharp edges (crease vertices and
    // corners), and the mechanical part's; Loop's limit normals of the sides, and the
    // butterfly's averages of each side's faces.
    let cases = [
        ("cube", 30.0),
        ("fandisk", 40.0),
        ("mech-holes-shark", 40.0),
    ];
    for ((name, angle), scheme) in cases
        .into_iter()
        .flat_map(|c| [(c, Scheme::Loop), (c, Scheme::Butterfly)])
    {
        let mesh = load(name);
        let creases = Creases::by_dihedral_angle(&mesh, angle);
        let levels = 2u8;
        let mut r = AdaptiveRefiner::new(
            &mesh,
            scheme,
            &creases,
            AdaptiveOptions {
                max_level: levels,
                ..Default::default()
            },
        );
        r.refine(&EverythingView {
            eye: DVec3::new(100.0, 0.0, 0.0),
            epsilon: 0.0,
        });
        let tess = r.tessellate();
        let u = refine_uniform(&mesh, scheme, usize::from(levels), &creases).tessellation();
        assert!(!tess.normal_indices.is_empty() && !u.normal_indices.is_empty());
        let h = r.hierarchy();
        let scale = bbox(&mesh).1;
        let (mut sided, mut parted) = (0, 0);
        for (k, (t, _)) in h.leaves().enumerate() {
            let f = h.canonical_index(t) as usize;
            let (got, want) = (tess.corner_normals(k), u.corner_normals(f));
            for i in 0..3 {
                let (v, uv) = (tess.triangles[k][i] as usize, u.triangles[f][i] as usize);
                // Every limit position, darts and corners included, made at the vertex's
                // own level here and at level 2 there.
                let (p, q) = (tess.positions[v], u.positions[uv]);
                assert!(
                    (p - q).length() <= 1e-12 * scale,
                    "{name} {scheme:?}: leaf {t} corner {i}: limit {p} vs {q}"
                );
                let stand_in = got[i] == tess.normals[v];
                assert_eq!(
                    tess.normal_indices[k][i] as usize == v,
                    u.normal_indices[f][i] as usize == uv,
                    "{name} {scheme:?}: leaf {t} corner {i} sided one way only"
                );
                if tess.normal_indices[k][i] as usize == v || stand_in {
                    // One side, or a corner's wide side, which keeps the corner's normal:
                    // the area-weighted normal of its faces, which depends on the level it
                    // is made at (the hierarchy makes it earlier).
                    continue;
                }
                sided += 1;
                assert!(
                    (got[i] - want[i]).length() <= 1e-9,
                    "{name} {scheme:?}: leaf {t} corner {i}: {} vs {}",
                    got[i],
                    want[i]
                );
                if got[i].angle_between(tess.normals[v]) > 0.05 {
                    parted += 1;
                }
            }
        }
        assert!(
            parted > 0 && sided >= parted,
            "{name} {scheme:?}: {sided} sided, {parted} parted"
        );
    }
}

#[test]
fn tessellations_of_closed_meshes_are_watertight_for_random_views() {
    for name in MESHES {
        let mesh = load(name);
        if !mesh.is_closed() {
            continue;
        }
        let max_level = max_level_for(&mesh);
        for seed in 0..20 {
            let scheme = if seed % 2 == 0 {
                Scheme::Loop
            } else {
                Scheme::Butterfly
            };
            let view = random_view(&mesh, 100 + seed, 64);
            let mut r = refiner(&mesh, scheme, max_level);
            r.refine(&&view);
            let t = r.tessellate();
            assert_eq!(t.edge_defects(), (0, 0), "{name} view {seed}");
            assert!(
                t.normals.iter().all(|n| (n.length() - 1.0).abs() < 1e-9),
                "{name}: unit normals"
            );
        }
    }
}

#[test]
fn after_refinement_no_leaf_satisfies_p_unless_a_budget_stopped_it() {
    for name in ["bunny", "cube", "mech-holes-shark"] {
        let mesh = load(name);
        for (seed, max_level, max_triangles) in [
            (1u64, 8u8, 60_000usize),
            (2, 2, 1_000_000),
            (3, 10, 1_000_000),
        ] {
            let view = random_view(&mesh, seed, 80);
            let options = AdaptiveOptions {
                max_level,
                max_triangles,
                ..AdaptiveOptions::default()
            };
            let mut r = AdaptiveRefiner::new(&mesh, Scheme::Loop, &Creases::none(), options);
            let stats = r.refine(&&view);
            let h = r.hierarchy();
            h.validate().unwrap();
            let (eye, eps) = ((&view).eye(), (&view).angular_resolution());
            let mut unsatisfied = 0;
            for (t, tri) in h.tris() {
                if !tri.is_leaf() {
                    continue;
                }
                let vol = leaf_volume(h, t);
                if angular_size(h, tri, eye) > eps && (&view).rays().restrict(&vol).is_some() {
                    unsatisfied += 1;
                    assert!(
                        stats.stop != StopReason::Converged,
                        "{name}: leaf {t} satisfies P after convergence"
                    );
                    if stats.stop == StopReason::MaxLevel {
                        assert_eq!(
                            tri.level(),
                            max_level,
                            "{name}: only max-level leaves may satisfy P"
                        );
                    }
                }
            }
            if stats.stop == StopReason::MaxTriangles {
                assert!(
                    stats.leaves + 3 > max_triangles && unsatisfied > 0,
                    "{name}: {stats:?}"
                );
            }
            assert_eq!(stats.leaves, h.leaves().count());
            // Statistics add up.
            for it in &stats.iterations {
                assert_eq!(it.redundancy, it.split - it.selected);
            }
        }
    }
}

/// Rays that hit only volumes holding one of a few target points: deep, local refinement
/// that exercises the closure of the existence rule.
#[derive(Clone, Debug)]
struct Targets(std::sync::Arc<Vec<DVec3>>);

impl RaySet for Targets {
    fn restrict(&self, volume: &subtrace_subdiv::bounds::BoundingVolume) -> Option<Self> {
        let inside: Vec<DVec3> = self
            .0
            .iter()
            .copied()
            .filter(|&p| volume.contains(p, 1e-9))
            .collect();
        (!inside.is_empty()).then(|| Targets(std::sync::Arc::new(inside)))
    }
}

struct TargetView {
    targets: Vec<DVec3>,
    eps: f64,
}

impl View for TargetView {
    type Rays = Targets;
    fn eye(&self) -> DVec3 {
        DVec3::new(0.0, 0.0, 50.0)
    }
    fn angular_resolution(&self) -> f64 {
        self.eps
    }
    fn rays(&self) -> Targets {
        Targets(std::sync::Arc::new(self.targets.clone()))
    }
}

#[test]
fn local_refinement_around_targets_keeps_every_invariant() {
    for (name, scheme) in [
        ("icosahedron", Scheme::Loop),
        ("grid4x4", Scheme::Loop),
        ("cube", Scheme::Butterfly),
        ("bunny", Scheme::Loop),
    ] {
        let mesh = load(name);
        let mut rng = fx::Rng::new(42);
        // Targets on the limit surface, anywhere: limit points of random level-3 vertices.
        let u = refine_uniform(&mesh, scheme, 3, &Creases::none());
        let limit = u.limit_positions();
        let targets: Vec<DVec3> = (0..3)
            .map(|_| limit[(rng.next_u64() % limit.len() as u64) as usize])
            .collect();
        let view = TargetView { targets, eps: 1e-6 };
        let max_level = if mesh.num_faces() > 1000 { 6 } else { 9 };
        let mut r = refiner(&mesh, scheme, max_level);
        let stats = r.refine(&view);
        r.hierarchy()
            .validate()
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(stats.deepest_level, max_level, "{name}");
        let levels: std::collections::BTreeSet<u8> =
            r.hierarchy().leaves().map(|(_, t)| t.level()).collect();
        assert!(levels.len() >= 3, "{name}: mixed levels {levels:?}");
        let t = r.tessellate();
        let closed = mesh.is_closed();
        if closed {
            assert_eq!(t.edge_defects(), (0, 0), "{name}");
        } else {
            assert_eq!(t.edge_defects().1, 0, "{name}");
        }
    }
    // Ray-driven selection is nearly nested (a child's volume lies in its parent's box and a
    // child is hit only if its parent was), so the closure is rare here: the random splits
    // below exercise it.
}

#[test]
fn random_splits_need_the_closure_and_it_keeps_every_invariant() {
    // The prototype's test of the existence rule (docs/algorithm.md): split random leaves;
    // each split must first make its neighbourhood exist.
    let mut closure = 0;
    for (name, scheme) in [
        ("icosahedron", Scheme::Loop),
        ("grid4x4", Scheme::Butterfly),
        ("cube", Scheme::Loop),
        ("teapot", Scheme::Loop),
        ("mech-holes-shark", Scheme::Butterfly),
    ] {
        let mesh = load(name);
        for seed in 0..4 {
            let mut rng = fx::Rng::new(seed);
            let cap = if mesh.num_faces() <= 32 {
                7
            } else if mesh.num_faces() <= 1000 {
                5
            } else {
                3
            };
            let mut r = refiner(&mesh, scheme, AdaptiveOptions::default().max_level);
            for _ in 0..60 {
                // A random leaf, biased to the deepest ones so the hierarchy gets deep.
                let h = r.hierarchy();
                let n = h.num_tris() as u64;
                let pick = n - 1 - (rng.next_u64() % n.min(64));
                let tri = h.tri(pick as u32).expect("a triangle");
                if tri.is_leaf() && tri.level() < cap {
                    closure += r.split_leaf(pick as u32).expect("a leaf within budget");
                }
            }
            let h = r.hierarchy();
            h.validate()
                .unwrap_or_else(|e| panic!("{name} {seed}: {e}"));
            let t = r.tessellate();
            if mesh.is_closed() {
                assert_eq!(t.edge_defects(), (0, 0), "{name} {seed}");
            } else {
                assert_eq!(t.edge_defects().1, 0, "{name} {seed}");
            }
            let deepest = h.tris().map(|(_, t)| t.level()).max().unwrap();
            let u = refine_uniform(&mesh, scheme, usize::from(deepest), &Creases::none());
            for (ti, tri) in h.tris() {
                let level = &u.levels()[usize::from(tri.level())].mesh;
                let want = level.face_vertices(subtrace_mesh::FaceId(h.canonical_index(ti) as u32));
                for (&lv, &w) in tri.corners().iter().zip(&want) {
                    assert!(
                        (h.position(lv).unwrap() - level.position(w)).length()
                            < 1e-12 * bbox(&mesh).1,
                        "{name}"
                    );
                }
            }
        }
    }
    eprintln!("closure splits: {closure}");
    assert!(closure > 50, "random splits needed the closure: {closure}");
}

#[test]
fn the_same_output_for_one_and_two_threads() {
    // On one thread each leaf is split as it comes; on two its fans are read and its points
    // made ahead, in parallel, for chunks of leaves. Both must make the same hierarchy, so
    // the same tessellation, vertex for vertex and bit for bit: with Loop and the
    // butterfly, on a closed mesh and one with boundaries, with tagged creases (the sides
    // of their edge points) and without, with local areas and without (the closure alone),
    // and stopped by the triangle budget in the middle of a pass.
    let all = AdaptiveOptions::default().max_triangles;
    let cases = [
        ("bunny", Scheme::Loop, None, true, all),
        ("bunny", Scheme::Loop, None, true, 30_001),
        ("bunny", Scheme::Butterfly, None, true, all),
        ("mech-holes-shark", Scheme::Loop, Some(40.0), true, all),
        (
            "mech-holes-shark",
            Scheme::Butterfly,
            Some(40.0),
            false,
            all,
        ),
        ("fandisk", Scheme::Loop, Some(40.0), false, all),
    ];
    for (name, scheme, crease_angle, local_areas, max_triangles) in cases {
        let mesh = load(name);
        let creases =
            crease_angle.map_or_else(Creases::none, |a| Creases::by_dihedral_angle(&mesh, a));
        let view = random_view(&mesh, 3, 160);
        let run = |threads| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| {
                    let options = AdaptiveOptions {
                        local_areas,
                        max_triangles,
                        ..AdaptiveOptions::default()
                    };
                    let mut r = AdaptiveRefiner::new(&mesh, scheme, &creases, options);
                    let stats = r.refine(&&view);
                    r.hierarchy().validate().unwrap();
                    let stopped = stats.stop == StopReason::MaxTriangles;
                    assert_eq!(
                        stopped,
                        max_triangles < all,
                        "{name} {scheme:?}: {:?}",
                        stats.stop
                    );
                    (stats.iterations, r.tessellate())
                })
        };
        let (a, b) = (run(1), run(2));
        assert_eq!(a.0, b.0, "{name} {scheme:?}: the passes");
        assert_eq!(a.1, b.1, "{name} {scheme:?}: the tessellation");
        assert!(
            a.1.triangles.len() > 10_000,
            "{name} {scheme:?}: {} triangles",
            a.1.triangles.len()
        );
    }
}

#[test]
fn tessellations_export_to_obj_and_ply_with_levels() {
    let mesh = load("cube");
    let view = random_view(&mesh, 5, 64);
    let mut r = refiner(&mesh, Scheme::Loop, AdaptiveOptions::default().max_level);
    r.refine(&&view);
    let t = r.tessellate();
    let dir = std::env::temp_dir().join(format!("subtrace-tess-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for ext in ["obj", "ply"] {
        let path = dir.join(format!("t.{ext}"));
        io::write_tessellation(
            &path,
            &t.positions,
            &t.triangles,
            &t.levels,
            &t.base,
            "test",
        )
        .unwrap();
        let back = io::read_mesh(&path).unwrap();
        assert_eq!(back.triangles, t.triangles);
        assert_eq!(back.positions.len(), t.positions.len());
    }
    let ply = std::fs::read(dir.join("t.ply")).unwrap();
    let header = String::from_utf8_lossy(&ply[..400]);
    assert!(
        header.contains("property int level") && header.contains("property int base"),
        "{header}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn back_face_culling_refines_less_and_leaves_only_back_facing_surface_unrefined() {
    // The leaves culling leaves unrefined (P would hold: larger than a pixel, hit by a ray)
    // must really face away: every limit normal of uniform subdivision two levels below the
    // cap, on the part of the surface the leaf stands for, points away from the eye.
    for (name, cap) in [("icosahedron", 5u8), ("bunny", 3), ("knot1", 2)] {
        let mesh = load(name);
        let view = random_view(&mesh, 11, 120);
        let plain = {
            let mut r = refiner(&mesh, Scheme::Loop, cap);
            r.refine(&&view);
            r.leaf_count()
        };
        let options = AdaptiveOptions {
            max_level: cap,
            cull_back_facing: true,
            ..Default::default()
        };
        let mut r = AdaptiveRefiner::new(&mesh, Scheme::Loop, &Creases::none(), options);
        let stats = r.refine(&&view);
        assert!(
            r.leaf_count() < plain,
            "{name}: {} vs {plain}",
            r.leaf_count()
        );
        let h = r.hierarchy();
        h.validate().unwrap();
        assert_eq!(r.tessellate().edge_defects(), (0, 0), "{name}");
        let deep = cap + 2;
        let u = refine_uniform(&mesh, Scheme::Loop, usize::from(deep), &Creases::none());
        let (limit, normals) = (u.limit_positions(), u.normals());
        let fine = &u.finest().mesh;
        let (eye, eps) = ((&view).eye(), (&view).angular_resolution());
        let (mut culled, mut checked) = (0, 0);
        for (t, tri) in h.leaves() {
            if tri.level() >= cap || angular_size(h, tri, eye) <= eps {
                continue;
            }
            if (&view).rays().restrict(&leaf_volume(h, t)).is_none() {
                continue;
            }
            culled += 1;
            let span = 1u64 << (2 * (deep - tri.level()));
            let f = h.canonical_index(t);
            for g in f * span..(f + 1) * span {
                for v in fine.face_vertices(subtrace_mesh::FaceId(g as u32)) {
                    let (p, n) = (limit[v.idx()], normals[v.idx()]);
                    assert!(
                        n.dot(p - eye) > 0.0,
                        "{name}: leaf {t} (level {}) left unrefined, yet its surface faces the eye at {p} ({:?})",
                        tri.level(),
                        stats.stop
                    );
                    checked += 1;
                }
            }
        }
        assert!(
            culled > 0 && checked > 1000,
            "{name}: {culled} culled, {checked} checked"
        );
    }
}

#[test]
fn the_error_criterion_refines_less_than_the_papers_and_keeps_every_invariant() {
    use subtrace_subdiv::{Criterion, ErrorCriterion, LightSource};
    for name in ["bunny", "fandisk", "mech-holes-shark"] {
        let mesh = load(name);
        let view = random_view(&mesh, 21, 240);
        let paper = {
            let mut r = refiner(&mesh, Scheme::Loop, 6);
            r.refine(&&view);
            r.leaf_count()
        };
        let criterion = Criterion::Error(ErrorCriterion {
            lights: vec![LightSource::Directional {
                towards: DVec3::new(0.3, 1.0, 0.5).normalize(),
            }],
            ..ErrorCriterion::default()
        });
        let options = AdaptiveOptions {
            max_level: 6,
            criterion,
            ..AdaptiveOptions::default()
        };
        let mut r = AdaptiveRefiner::new(&mesh, Scheme::Loop, &Creases::none(), options);
        let stats = r.refine(&&view);
        r.hierarchy().validate().unwrap();
        assert!(
            r.leaf_count() < paper && !stats.iterations.is_empty(),
            "{name}: {} leaves against the paper's {paper}",
            r.leaf_count()
        );
        let t = r.tessellate();
        let defects = t.edge_defects();
        assert!(
            defects.1 == 0 && (!mesh.is_closed() || defects.0 == 0),
            "{name}"
        );
    }
}

#[test]
fn with_no_pixel_size_the_error_criterion_is_uniform_subdivision() {
    use subtrace_subdiv::{Criterion, ErrorCriterion};
    // A view whose pixels have no size makes every error too large: refinement goes to the
    // cap everywhere, as uniform subdivision does.
    let mesh = load("icosahedron");
    let options = AdaptiveOptions {
        max_level: 3,
        criterion: Criterion::Error(ErrorCriterion::default()),
        ..AdaptiveOptions::default()
    };
    for scheme in [Scheme::Loop, Scheme::Butterfly] {
        let mut r = AdaptiveRefiner::new(&mesh, scheme, &Creases::none(), options.clone());
        let stats = r.refine(&EverythingView {
            eye: DVec3::new(100.0, 0.0, 0.0),
            epsilon: 0.0,
        });
        assert_eq!(stats.stop, StopReason::MaxLevel);
        assert_eq!(r.leaf_count(), mesh.num_faces() * 64);
    }
}

#[test]
fn every_leaf_on_a_lights_terminator_is_held_to_its_tolerance_with_culling_or_without() {
    use subtrace_subdiv::predicate::geometric_error;
    use subtrace_subdiv::{Criterion, ErrorCriterion, LightSource};
    // The leaves on a light's terminator draw the shading's edge and cast the edges of
    // shadows, which the eye sees even where the leaf faces away: each such leaf that some
    // frame ray reaches ends within the silhouette tolerance of its limit patch, or, if it
    // faces away from the eye and back faces are culled, within the tolerance of a surface
    // facing the eye (it shows only as the edge of its shadow). Terminator leaves are found independently, by the
    // limit normals of uniform subdivision five levels below them.
    let towards = DVec3::new(0.3, 1.0, -0.6).normalize();
    let build = |s: fx::Soup| {
        HalfEdgeMesh::build(&s.positions, &s.triangles, &BuildOptions::default())
            .unwrap()
            .0
    };
    for (name, cull, seed) in [
        ("sphere", true, 3),
        ("sphere", false, 3),
        ("torus", true, 4),
    ] {
        let mesh = match name {
            "sphere" => build(fx::perturbed(fx::icosphere(1), seed, 0.2)),
            _ => build(fx::perturbed(fx::torus(8, 5), seed, 0.1)),
        };
        let view = random_view(&mesh, seed, 32);
        // Terminator leaves larger than a pixel are split anyway; a coarser size rule leaves
        // the distance rule to be checked.
        let c = ErrorCriterion {
            lights: vec![LightSource::Directional { towards }],
            terminator_pixels: 8.0,
            ..ErrorCriterion::default()
        };
        let max_level = 5;
        let options = AdaptiveOptions {
            max_level,
            cull_back_facing: cull,
            criterion: Criterion::Error(c.clone()),
            ..AdaptiveOptions::default()
        };
        let mut r = AdaptiveRefiner::new(&mesh, Scheme::Loop, &Creases::none(), options);
        r.refine(&&view);
        let h = r.hierarchy();
        let deep = max_level + 2;
        let u = refine_uniform(&mesh, Scheme::Loop, usize::from(deep), &Creases::none());
        let normals = subtrace_subdiv::limit::loop_limit_normals(u.finest());
        let fine = &u.finest().mesh;
        let (mut on_terminator, mut checked) = (0, 0);
        for (t, tri) in h.leaves() {
            if tri.level() >= max_level {
                continue;
            }
            let volume = leaf_volume(h, t);
            if (&view).rays().restrict(&volume).is_none() {
                continue;
            }
            let span = 1u64 << (2 * (deep - tri.level()));
            let f = h.canonical_index(t);
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            let mut seen = false;
            let eye = (&view).eye();
            for g in f * span..(f + 1) * span {
                for v in fine.face_vertices(subtrace_mesh::FaceId(g as u32)) {
                    let n = normals[v.idx()].normalize_or_zero();
                    let d = n.dot(towards);
                    lo = lo.min(d);
                    hi = hi.max(d);
                    seen |= n.dot(eye - fine.position(v)) > 0.0;
                }
            }
            checked += 1;
            if lo < -1e-6 && hi > 1e-6 {
                on_terminator += 1;
                let g = geometric_error(h, t).expect("a flat triangle");
                // A leaf the eye may see is held to the silhouette tolerance; one culled
                // (some deep normal faces the eye only if culling erred) casts the shadow's
                // edge alone, held to the tolerance of a surface facing the eye.
                let tolerance = if seen || !cull {
                    c.silhouette_pixels
                } else {
                    c.geometry_pixels
                };
                let allowed = tolerance * (&view).pixel_size(&volume);
                assert!(
                    g <= allowed,
                    "{name} (culling {cull}): leaf {t} (level {}) on the terminator with G = {g:e} > {allowed:e}",
                    tri.level()
                );
            }
        }
        assert!(
            on_terminator > 20,
            "{name}: {on_terminator} of {checked} leaves on the terminator"
        );
    }
}
