//! The butterfly's boundary and crease rules (our documented choice) keep the surface
//! continuous and interpolating: old vertices never move, and the longest edge shrinks
//! geometrically level after level, near boundaries and creases as well as inside.

use subtrace_fixtures as fx;
use subtrace_mesh::{BuildOptions, HalfEdgeMesh};
use subtrace_subdiv::{Creases, Scheme, refine_uniform};

fn build(s: &fx::Soup) -> HalfEdgeMesh {
    HalfEdgeMesh::build(&s.positions, &s.triangles, &BuildOptions::default())
        .unwrap()
        .0
}

/// The longest edge of a mesh, over edges touching the boundary or a crease, and over all.
fn longest(mesh: &HalfEdgeMesh, creases: &Creases) -> (f64, f64) {
    let near = |v| mesh.is_boundary_vertex(v);
    mesh.edges().fold((0.0f64, 0.0f64), |(nb, all), e| {
        let (a, b) = mesh.edge_vertices(e);
        let l = (mesh.position(a) - mesh.position(b)).length();
        let special = near(a) || near(b) || creases.is_crease(mesh, e);
        (if special { nb.max(l) } else { nb }, all.max(l))
    })
}

fn check(mesh: &HalfEdgeMesh, creases: &Creases, name: &str) {
    let s = refine_uniform(mesh, Scheme::Butterfly, 6, creases);
    let mut prev = longest(mesh, creases);
    for (k, level) in s.levels().iter().enumerate().skip(1) {
        let (parent, child) = (&s.levels()[k - 1].mesh, &level.mesh);
        assert_eq!(
            &child.positions()[..parent.num_vertices()],
            parent.positions(),
            "{name}: interpolating"
        );
        let now = longest(child, &level.creases);
        // Each level at least a quarter shorter: no edge stays long, so the limit has no gap.
        assert!(
            now.0 <= 0.75 * prev.0 && now.1 <= 0.75 * prev.1,
            "{name} level {k}: {now:?} after {prev:?}"
        );
        prev = now;
    }
}

#[test]
fn open_meshes_stay_continuous_near_their_boundary() {
    let mut grid = fx::grid(4, 4);
    for p in &mut grid.positions {
        p[2] = 0.1 * ((p[0] - 2.0).powi(2) - (p[1] - 2.0).powi(2));
    }
    check(&build(&grid), &Creases::none(), "grid");
    for seed in 0..4 {
        check(
            &build(&fx::delaunay_disc(40, seed)),
            &Creases::none(),
            "disc",
        );
    }
    let shark =
        subtrace_mesh::io::read_mesh(&fx::data_meshes_dir().join("mech-holes-shark.obj")).unwrap();
    let shark = shark.build(&BuildOptions::default()).unwrap().0;
    let s = refine_uniform(&shark, Scheme::Butterfly, 2, &Creases::none());
    assert!(s.finest().mesh.validate().is_ok());
}

#[test]
fn tagged_creases_stay_continuous() {
    let cube = build(&fx::cube());
    check(
        &cube,
        &Creases::by_dihedral_angle(&cube, 30.0),
        "cube with creases",
    );
    let ico = build(&fx::perturbed(fx::icosphere(1), 9, 0.1));
    let mut rng = fx::Rng::new(4);
    let creases = Creases::from_edges(&ico, ico.edges().filter(|_| rng.unit() < 0.2));
    check(&ico, &creases, "random creases");
}
