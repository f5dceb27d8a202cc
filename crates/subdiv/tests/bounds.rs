//! Bounding volumes against deep uniform subdivision: for random meshes and triangles at
//! levels 0..3, every vertex of uniform subdivision five levels deeper that descends from
//! `t` lies inside `B(t)`. Zero violations over at least 10^5 checks, per scheme.

use glam::DVec3;
use proptest::prelude::*;
use subtrace_fixtures::{self as fx, Soup, proptest_config};
use subtrace_mesh::{BuildOptions, FaceId, HalfEdgeMesh};
use subtrace_subdiv::predicate::leaf_volume;
use subtrace_subdiv::{
    AdaptiveOptions, AdaptiveRefiner, Creases, EverythingView, Scheme, refine_uniform,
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

/// Checks every triangle at `level` of an everywhere-refined hierarchy; returns the number
/// of checks.
fn check(
    mesh: &HalfEdgeMesh,
    scheme: Scheme,
    creases: &Creases,
    level: u8,
) -> Result<usize, TestCaseError> {
    let deeper = 5;
    let mut r = AdaptiveRefiner::new(
        mesh,
        scheme,
        creases,
        AdaptiveOptions {
            max_level: level,
            ..Default::default()
        },
    );
    r.refine(&EverythingView {
        eye: DVec3::splat(1e3),
        epsilon: 0.0,
    });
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
        let f = h.canonical_index(t);
        let span = 1u64 << (2 * deeper);
        for g in f * span..(f + 1) * span {
            for v in fine.face_vertices(FaceId(g as u32)) {
                let p = fine.position(v);
                prop_assert!(
                    vol.contains(p, 1e-12),
                    "{scheme:?} level {level} triangle {t}: {p} outside {vol:?}"
                );
                checks += 1;
            }
        }
        if scheme == Scheme::Loop {
            // The limit points too (Loop's limit patch lies in the hull of the 1-ring).
            for g in (f * span..(f + 1) * span).step_by(7) {
                for v in fine.face_vertices(FaceId(g as u32)) {
                    prop_assert!(vol.contains(limit[v.idx()], 1e-12));
                    checks += 1;
                }
            }
        }
    }
    Ok(checks)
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
