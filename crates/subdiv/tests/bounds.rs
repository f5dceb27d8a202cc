//! Bounding volumes against deep uniform subdivision: for random meshes and triangles at
//! levels 0..3, every vertex of uniform subdivision five levels deeper that descends from
//! `t` lies inside `B(t)`. Zero violations over at least 10^5 checks, per scheme; the same on
//! the shipped meshes (valence up to 16) and for leaves whose volume comes from an ancestor's
//! 1-ring. The error criterion's bounds the same way: `G(t)`, the silhouette test, and the
//! shading error against uniform subdivision's limit points and normals. And the ray
//! interval of a volume against points sampled along the ray.

use glam::DVec3;
use proptest::prelude::*;
use subtrace_fixtures::{self as fx, Soup, proptest_config};
use subtrace_mesh::{BuildOptions, FaceId, HalfEdgeMesh, VertexId};
use subtrace_subdiv::bounds::BoundingVolume;
use subtrace_subdiv::predicate::{self, leaf_volume};
use subtrace_subdiv::{
    AdaptiveOptions, AdaptiveRefiner, Creases, EverythingView, Hierarchy, Scheme,
    UniformSubdivision, refine_uniform,
};

fn build(s: &Soup) -> HalfEdgeMesh {
    HalfEdgeMesh::build(&s.positions, &s.triangles, &BuildOptions::default())
        .unwrap()
        .0
}

fn random_mesh() -> impl Strategy<Value = Soup> {
    prop_oneof![
        (0u32..2, any::<u64>()).prop_map(|(l, s)| fx::perturbed(fx::icosphere(l), s, 0.15)),
        any::<u64>().prop_map(|s| fx::perturbed(fx::cube(), s, 0.3)),
        any::<u64>().prop_map(|s| fx::perturbed(fx::tetrahedron(), s, 0.3)),
        (3u32..6, 3u32..5, any::<u64>()).prop_map(|(n, m, s)| fx::perturbed(
            fx::torus(n, m),
            s,
            0.1
        )),
        (5usize..25, any::<u64>()).prop_map(|(n, s)| fx::delaunay_disc(n, s)),
        (0.2f64..1.0, any::<u64>()).prop_map(|(a, s)| bumpy_grid(a, s)),
    ]
}

/// An axis-aligned grid with bumps: its triangles' boxes are thin in z, so a volume that
/// ignored the later displacements would miss the bulges.
fn bumpy_grid(amplitude: f64, seed: u64) -> Soup {
    let mut g = fx::perturbed(fx::grid(5, 5), seed, 0.05);
    for p in &mut g.positions {
        p[2] = amplitude * (1.3 * p[0]).sin() * (0.9 * p[1]).cos();
    }
    g
}

/// Checks every triangle at `level` of an everywhere-refined hierarchy against uniform
/// subdivision five levels deeper; returns the number of checks.
fn check(
    mesh: &HalfEdgeMesh,
    scheme: Scheme,
    creases: &Creases,
    level: u8,
) -> Result<usize, TestCaseError> {
    check_deeper(mesh, scheme, creases, level, 5)
}

/// `mesh` refined everywhere to `level` (every leaf at that level).
fn refined_everywhere(
    mesh: &HalfEdgeMesh,
    scheme: Scheme,
    creases: &Creases,
    level: u8,
) -> AdaptiveRefiner {
    let options = AdaptiveOptions {
        max_level: level,
        ..Default::default()
    };
    let mut r = AdaptiveRefiner::new(mesh, scheme, creases, options);
    r.refine(&EverythingView {
        eye: DVec3::splat(1e3),
        epsilon: 0.0,
    });
    r
}

/// Uniform subdivision of `mesh` `deeper` levels below the deepest leaf of `r`, with that
/// leaf's level.
fn deeper_than_every_leaf(
    mesh: &HalfEdgeMesh,
    scheme: Scheme,
    creases: &Creases,
    r: &AdaptiveRefiner,
    deeper: u8,
) -> (UniformSubdivision, u8) {
    let deepest = r
        .hierarchy()
        .leaves()
        .map(|(_, t)| t.level())
        .max()
        .unwrap();
    let u = refine_uniform(mesh, scheme, usize::from(deepest + deeper), creases);
    (u, deepest)
}

/// As [`check`], `deeper` levels deeper.
fn check_deeper(
    mesh: &HalfEdgeMesh,
    scheme: Scheme,
    creases: &Creases,
    level: u8,
    deeper: u8,
) -> Result<usize, TestCaseError> {
    let r = refined_everywhere(mesh, scheme, creases, level);
    let h = r.hierarchy();
    let u = refine_uniform(mesh, scheme, usize::from(level + deeper), creases);
    let fine = &u.finest().mesh;
    let limit = if scheme == Scheme::Loop {
        u.limit_positions()
    } else {
        Vec::new()
    };
    let mut checks = 0;
    for (t, tri) in h.tris() {
        if tri.level() != level {
            continue;
        }
        let vol = leaf_volume(h, t);
        for v in descendants(h, t, fine, deeper) {
            let p = fine.position(v);
            prop_assert!(
                vol.contains(p, 1e-12),
                "{scheme:?} level {level} triangle {t}: {p} outside {vol:?}"
            );
            checks += 1;
        }
        if scheme == Scheme::Loop {
            // The limit points too (Loop's limit patch lies in the hull of the 1-ring).
            for v in descendants(h, t, fine, deeper).step_by(21) {
                prop_assert!(vol.contains(limit[v.idx()], 1e-12));
                checks += 1;
            }
        }
    }
    Ok(checks)
}

/// The vertices of `fine`, uniform subdivision `down` levels below triangle `t` of `h`,
/// that descend from `t` (canonical numbering).
fn descendants<'a>(
    h: &Hierarchy,
    t: u32,
    fine: &'a HalfEdgeMesh,
    down: u8,
) -> impl Iterator<Item = VertexId> + 'a {
    let f = h.canonical_index(t);
    let span = 1u64 << (2 * down);
    (f * span..(f + 1) * span).flat_map(move |g| fine.face_vertices(FaceId(g as u32)))
}

fn creases_for(mesh: &HalfEdgeMesh, seed: u64) -> Creases {
    let mut rng = fx::Rng::new(seed);
    if rng.unit() < 0.6 {
        return Creases::none();
    }
    Creases::from_edges(mesh, mesh.edges().filter(|_| rng.unit() < 0.2))
}

proptest! {
    #![proptest_config(proptest_config(12))]

    #[test]
    fn loop_volumes_hold_five_levels_deeper(soup in random_mesh(), level in 0u8..3, seed in any::<u64>()) {
        let mesh = build(&soup);
        check(&mesh, Scheme::Loop, &creases_for(&mesh, seed), level)?;
    }

    #[test]
    fn butterfly_volumes_hold_five_levels_deeper(soup in random_mesh(), level in 0u8..3, seed in any::<u64>()) {
        let mesh = build(&soup);
        check(&mesh, Scheme::Butterfly, &creases_for(&mesh, seed), level)?;
    }
}

#[test]
fn at_least_ten_to_the_five_checks_per_scheme_with_zero_violations() {
    for scheme in [Scheme::Loop, Scheme::Butterfly] {
        let mut total = 0;
        for (i, soup) in [
            fx::perturbed(fx::icosphere(1), 1, 0.15),
            fx::delaunay_disc(20, 4),
            fx::perturbed(fx::cube(), 2, 0.3),
            bumpy_grid(0.8, 5),
        ]
        .iter()
        .enumerate()
        {
            let mesh = build(soup);
            for level in 0..=3u8 {
                if level == 3 && mesh.num_faces() > 40 {
                    continue;
                }
                total += check(&mesh, scheme, &creases_for(&mesh, i as u64), level).unwrap();
            }
        }
        assert!(total >= 100_000, "{scheme:?}: {total} checks");
    }
}

fn shipped(name: &str) -> HalfEdgeMesh {
    let path = fx::data_meshes_dir().join(format!("{name}.obj"));
    subtrace_mesh::io::read_mesh(&path)
        .unwrap()
        .build(&BuildOptions::default())
        .unwrap()
        .0
}

#[test]
fn volumes_hold_on_the_shipped_meshes_up_to_valence_sixteen() {
    // The teapot has valence 16 (and boundaries, and a pinch split apart); the mechanical
    // part has boundaries with "ear" triangles; fandisk has valences 3 to 9.
    for name in ["teapot", "mech-holes-shark", "fandisk"] {
        let mesh = shipped(name);
        let max_valence = mesh.vertices().map(|v| mesh.valence(v)).max().unwrap();
        if name == "teapot" {
            assert!(max_valence >= 16, "teapot valence {max_valence}");
        }
        // Fandisk's sharp features make the butterfly's details large beside flat
        // triangles: the volume's growth must come from the whole 1-ring's edges.
        let creases = [Creases::none(), Creases::by_dihedral_angle(&mesh, 40.0)];
        for scheme in [Scheme::Loop, Scheme::Butterfly] {
            for c in &creases[..if name == "fandisk" { 2 } else { 1 }] {
                let checks = check_deeper(&mesh, scheme, c, 0, 3).unwrap();
                assert!(checks > 100_000, "{name} {scheme:?}: {checks}");
            }
        }
    }
}

#[test]
fn volumes_from_the_parents_ring_hold_for_leaves_whose_own_ring_is_incomplete() {
    // Random splits leave leaves beside coarser neighbours: their own 1-ring does not exist
    // at their level, so their volume comes from an ancestor's ring.
    for (soup, scheme) in [
        (fx::perturbed(fx::icosphere(1), 3, 0.15), Scheme::Loop),
        (fx::perturbed(fx::cube(), 4, 0.3), Scheme::Butterfly),
        (bumpy_grid(0.8, 6), Scheme::Loop),
        (fx::delaunay_disc(20, 7), Scheme::Butterfly),
    ] {
        let mesh = build(&soup);
        let mut r =
            AdaptiveRefiner::new(&mesh, scheme, &Creases::none(), AdaptiveOptions::default());
        let mut rng = fx::Rng::new(9);
        for _ in 0..40 {
            let n = r.hierarchy().num_tris() as u64;
            let pick = (n - 1 - rng.next_u64() % n.min(24)) as u32;
            let tri = *r.hierarchy().tri(pick).unwrap();
            if tri.is_leaf() && tri.level() < 3 {
                r.split_leaf(pick).unwrap();
            }
        }
        let h = r.hierarchy();
        let deeper = 4;
        let deepest = h.tris().map(|(_, t)| t.level()).max().unwrap();
        let u = refine_uniform(
            &mesh,
            scheme,
            usize::from(deepest + deeper),
            &Creases::none(),
        );
        let fine = &u.finest().mesh;
        let (mut fallback, mut checks) = (0, 0);
        for (t, tri) in h.leaves() {
            // A missing interior neighbour means an incomplete ring at this level.
            let incomplete = (0..3).any(|j| tri.neighbour(j).is_none() && !tri.is_boundary(j));
            fallback += usize::from(incomplete);
            let vol = leaf_volume(h, t);
            for v in descendants(h, t, fine, deepest + deeper - tri.level()) {
                let p = fine.position(v);
                assert!(
                    vol.contains(p, 1e-12),
                    "{scheme:?} leaf {t}: {p} outside {vol:?}"
                );
                checks += 1;
            }
        }
        assert!(
            fallback > 0 && checks > 10_000,
            "{scheme:?}: {fallback} fallbacks, {checks} checks"
        );
    }
}

proptest! {
    #![proptest_config(proptest_config(64))]

    /// `ray_interval` against points sampled along the ray: every sampled point inside the
    /// volume lies in the interval, and the interval's ends are inside (to rounding).
    #[test]
    fn ray_intervals_are_where_the_ray_is_inside(
        pts in proptest::collection::vec((-2.0f64..2.0, -2.0f64..2.0, -2.0f64..2.0), 3..8),
        slab in (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0),
        origin in (-4.0f64..4.0, -4.0f64..4.0, -4.0f64..4.0),
        dir in (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0),
        t_max in 0.5f64..12.0,
    ) {
        let pts: Vec<DVec3> = pts.into_iter().map(|(x, y, z)| DVec3::new(x, y, z)).collect();
        let mut vol = BoundingVolume::of_points(pts.iter().copied()).unwrap();
        if let Some(n) = DVec3::new(slab.0, slab.1, slab.2).try_normalize() {
            vol = vol.with_slab(n, pts.iter().copied());
        }
        let o = DVec3::new(origin.0, origin.1, origin.2);
        let Some(d) = DVec3::new(dir.0, dir.1, dir.2).try_normalize() else {
            return Ok(());
        };
        let got = vol.ray_interval(o, d, t_max);
        let steps = 2000;
        for k in 0..=steps {
            let t = t_max * f64::from(k) / f64::from(steps);
            if vol.contains(o + t * d, 0.0) {
                let (t0, t1) = got.expect("a point inside, so an interval");
                prop_assert!(t >= t0 - 1e-9 && t <= t1 + 1e-9, "t {t} outside [{t0}, {t1}]");
            }
        }
        if let Some((t0, t1)) = got {
            prop_assert!(0.0 <= t0 && t0 <= t1 && t1 <= t_max);
            for t in [t0, (t0 + t1) / 2.0, t1] {
                prop_assert!(vol.contains(o + t * d, 1e-9), "interval point {t} outside");
            }
        }
    }
}

/// The error criterion's geometric bound `G(t)` against uniform subdivision `deeper` levels
/// below every leaf of `r`: every descendant vertex (on the limit surface for Loop) lies
/// within `G(t)` of the plane of the leaf's flat triangle. Returns the number of checks.
fn check_geometric_error(
    mesh: &HalfEdgeMesh,
    scheme: Scheme,
    creases: &Creases,
    r: &AdaptiveRefiner,
    deeper: u8,
) -> usize {
    let h = r.hierarchy();
    let (u, deepest) = deeper_than_every_leaf(mesh, scheme, creases, r, deeper);
    // On the limit surface for Loop; the butterfly's points are its limit points.
    let points = u.limit_positions();
    let fine = &u.finest().mesh;
    let mut checks = 0;
    for (t, tri) in h.leaves() {
        let corners = tri.corners().map(|lv| {
            h.vertex(h.level_vertex(lv).unwrap().vertex())
                .unwrap()
                .limit()
        });
        let Some(n) = (corners[1] - corners[0])
            .cross(corners[2] - corners[0])
            .try_normalize()
        else {
            continue;
        };
        let g = predicate::geometric_error(h, t).expect("a flat triangle");
        let size = (corners[1] - corners[0])
            .length()
            .max((corners[2] - corners[0]).length());
        for v in descendants(h, t, fine, deepest + deeper - tri.level()) {
            let d = n.dot(points[v.idx()] - corners[0]).abs();
            assert!(
                d <= g + 1e-12 * size,
                "{scheme:?} leaf {t} (level {}): a limit point {d:e} from the flat plane, G = {g:e}",
                tri.level()
            );
            checks += 1;
        }
    }
    checks
}

proptest! {
    #![proptest_config(proptest_config(12))]

    #[test]
    fn the_geometric_error_bound_holds_five_levels_deeper(
        soup in random_mesh(),
        level in 0u8..3,
        butterfly in any::<bool>(),
    ) {
        let scheme = if butterfly { Scheme::Butterfly } else { Scheme::Loop };
        let mesh = build(&soup);
        let r = refined_everywhere(&mesh, scheme, &Creases::none(), level);
        check_geometric_error(&mesh, scheme, &Creases::none(), &r, 5);
    }

    #[test]
    fn the_geometric_error_bound_holds_five_levels_deeper_with_creases(
        soup in random_mesh(),
        level in 0u8..3,
        butterfly in any::<bool>(),
        seed in any::<u64>(),
    ) {
        let scheme = if butterfly { Scheme::Butterfly } else { Scheme::Loop };
        let mesh = build(&soup);
        let creases = Creases::from_edges(&mesh, {
            let mut rng = fx::Rng::new(seed);
            mesh.edges().filter(move |_| rng.unit() < 0.2).collect::<Vec<_>>()
        });
        let r = refined_everywhere(&mesh, scheme, &creases, level);
        check_geometric_error(&mesh, scheme, &creases, &r, 5);
    }
}

#[test]
fn at_a_crease_the_geometric_error_bound_reads_the_leafs_own_side() {
    // The cube with every edge creased is its own limit surface (flat faces, straight
    // edges): each face's patch is made from its own face's points and its edges', so G is
    // zero on every leaf, where the points across a crease would make it the cube's size.
    let cube = shipped("cube");
    let creases = Creases::by_dihedral_angle(&cube, 30.0);
    for level in 0..3u8 {
        let r = refined_everywhere(&cube, Scheme::Loop, &creases, level);
        let h = r.hierarchy();
        for (t, _) in h.leaves() {
            let g = predicate::geometric_error(h, t).expect("a flat triangle");
            assert!(g < 1e-12, "level {level} leaf {t}: G = {g}");
        }
    }
}

#[test]
fn the_geometric_error_bound_holds_on_shipped_meshes_and_mixed_levels() {
    let mut total = 0;
    for (name, scheme, crease_angle) in [
        ("teapot", Scheme::Loop, None),
        ("fandisk", Scheme::Loop, None),
        ("fandisk", Scheme::Loop, Some(40.0)),
        ("bunny", Scheme::Butterfly, None),
        ("cube", Scheme::Loop, None),
        ("cube", Scheme::Loop, Some(30.0)),
        ("mech-holes-shark", Scheme::Loop, Some(40.0)),
        ("icosahedron", Scheme::Butterfly, None),
    ] {
        let mesh = shipped(name);
        let creases =
            crease_angle.map_or_else(Creases::none, |a| Creases::by_dihedral_angle(&mesh, a));
        let mut r = AdaptiveRefiner::new(&mesh, scheme, &creases, AdaptiveOptions::default());
        // Random splits: leaves of mixed levels, some whose own ring is incomplete.
        let mut rng = fx::Rng::new(17);
        let cap = if mesh.num_faces() > 1000 { 1 } else { 3 };
        for _ in 0..40 {
            let n = r.hierarchy().num_tris() as u64;
            let pick = (rng.next_u64() % n) as u32;
            let tri = *r.hierarchy().tri(pick).unwrap();
            if tri.is_leaf() && tri.level() < cap {
                r.split_leaf(pick).unwrap();
            }
        }
        total += check_geometric_error(&mesh, scheme, &creases, &r, 3);
    }
    assert!(total > 100_000, "{total} checks");
}

/// The error criterion's silhouette test against uniform subdivision `deeper` levels below
/// every leaf of `r` (Loop): where the limit normals of a leaf's descendants, seen from
/// `eye`, take both signs against the lines of sight (the patch turns edge-on, so it draws
/// a silhouette), the criterion holds the leaf to its silhouette tolerance. Returns the
/// number of edge-on leaves checked and the number it missed.
fn check_silhouettes(
    mesh: &HalfEdgeMesh,
    r: &AdaptiveRefiner,
    eye: DVec3,
    deeper: u8,
) -> (usize, usize) {
    let h = r.hierarchy();
    let (u, deepest) = deeper_than_every_leaf(mesh, Scheme::Loop, &Creases::none(), r, deeper);
    let points = u.limit_positions();
    let normals = subtrace_subdiv::limit::loop_limit_normals(u.finest());
    let fine = &u.finest().mesh;
    let (mut edge_on, mut missed) = (0, 0);
    for (t, tri) in h.leaves() {
        let Some(held) = predicate::may_be_on_silhouette(h, t, eye) else {
            continue;
        };
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for v in descendants(h, t, fine, deepest + deeper - tri.level()) {
            let (Some(n), Some(d)) = (
                normals[v.idx()].try_normalize(),
                (points[v.idx()] - eye).try_normalize(),
            ) else {
                continue;
            };
            lo = lo.min(n.dot(d));
            hi = hi.max(n.dot(d));
        }
        // Clearly both signs: the patch turns edge-on to the eye.
        if lo < -1e-6 && hi > 1e-6 {
            edge_on += 1;
            if !held {
                missed += 1;
            }
        }
    }
    (edge_on, missed)
}

proptest! {
    #![proptest_config(proptest_config(12))]

    #[test]
    fn the_silhouette_test_finds_every_leaf_that_turns_edge_on(
        soup in random_mesh(),
        level in 0u8..3,
        seed in any::<u64>(),
    ) {
        let mesh = build(&soup);
        let r = refined_everywhere(&mesh, Scheme::Loop, &Creases::none(), level);
        let mut rng = fx::Rng::new(seed);
        let eye = DVec3::new(rng.unit() - 0.5, rng.unit() - 0.5, rng.unit() - 0.5).normalize() * 4.0;
        let (edge_on, missed) = check_silhouettes(&mesh, &r, eye, 5);
        prop_assert!(missed == 0, "{missed} of {edge_on} edge-on leaves missed from {eye}");
    }
}

/// The shading error the criterion reads (`predicate::shading_error`) against the same
/// quantity made from uniform subdivision one level deeper: the limit points and normals of
/// the level-`k + 1` vertices of each level-`k` leaf (its corners and edge points), the
/// corner normals interpolated where the line of sight through each edge point's limit
/// meets the flat triangle. Returns the number of leaves compared.
fn check_shading_error(mesh: &HalfEdgeMesh, level: u8, eye: DVec3) -> usize {
    let r = refined_everywhere(mesh, Scheme::Loop, &Creases::none(), level);
    let h = r.hierarchy();
    let u = refine_uniform(mesh, Scheme::Loop, usize::from(level + 1), &Creases::none());
    let fine = &u.finest().mesh;
    let (limit, normals) = (u.limit_positions(), u.normals());
    let mut checked = 0;
    for (t, tri) in h.leaves() {
        let Some(got) = predicate::shading_error(h, t, eye) else {
            continue;
        };
        // Children 0–2 hold the corners (canonical layout: [a, ab, ca], [ab, b, bc],
        // [ca, bc, c]); the edge points are ab, bc, ca.
        let f = 4 * h.canonical_index(t);
        let child = |i: u64| fine.face_vertices(FaceId((f + i) as u32));
        let (c0, c1, c2) = (child(0), child(1), child(2));
        let corners = [c0[0], c1[1], c2[2]].map(|v| v.idx());
        let edges = [c0[1], c1[2], c0[2]].map(|v| v.idx());
        let p = corners.map(|v| limit[v]);
        let n = (p[1] - p[0]).cross(p[2] - p[0]);
        let area2 = n.length();
        let n = n / area2;
        let mut want: f64 = 0.0;
        for &e in &edges {
            let (pe, ne) = (limit[e], normals[e]);
            let d = (pe - eye).normalize();
            // Edge-on, the limit point itself (as the criterion does).
            let q = if n.dot(d).abs() > 1e-3 {
                pe + d * (n.dot(p[0] - pe) / n.dot(d))
            } else {
                pe
            };
            let bary = |a: DVec3, b: DVec3| (b - a).cross(q - a).dot(n) / area2;
            let shown = (normals[corners[0]] * bary(p[1], p[2])
                + normals[corners[1]] * bary(p[2], p[0])
                + normals[corners[2]] * bary(p[0], p[1]))
            .normalize();
            want = want.max(shown.angle_between(ne));
        }
        assert!(
            (got - want).abs() <= 1e-7 * want.max(1e-3),
            "leaf {t} (level {}): the criterion reads {got:e}, uniform subdivision gives {want:e}",
            tri.level()
        );
        checked += 1;
    }
    checked
}

proptest! {
    #![proptest_config(proptest_config(16))]

    #[test]
    fn the_shading_error_is_uniform_subdivisions_one_level_deeper(
        soup in random_mesh(),
        level in 0u8..3,
        eye in (-6.0f64..6.0, -6.0f64..6.0, 3.0f64..8.0),
    ) {
        let mesh = build(&soup);
        check_shading_error(&mesh, level, DVec3::new(eye.0, eye.1, eye.2));
    }
}

#[test]
fn the_shading_error_is_compared_on_the_shipped_meshes() {
    let mut total = 0;
    for name in ["teapot", "cube", "icosahedron", "octahedron"] {
        total += check_shading_error(&shipped(name), 2, DVec3::new(3.0, 40.0, 70.0));
    }
    assert!(total > 1000, "{total} leaves compared");
}
