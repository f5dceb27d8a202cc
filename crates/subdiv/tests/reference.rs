//! The schemes against the independent reference results in `tests/data/reference/` (see its README): every
//! file reproduced vertex by vertex (canonical numbering) to 1e-12 of the bounding-box
//! diagonal, level by level from the level before and from the base mesh.

use std::path::Path;

use glam::DVec3;
use subtrace_fixtures::{data_meshes_dir, reference_dir};
use subtrace_mesh::{BuildOptions, HalfEdgeMesh, io};
use subtrace_subdiv::{Creases, Scheme, refine_uniform};

fn load(path: &Path) -> HalfEdgeMesh {
    let soup = io::read_mesh(path).unwrap_or_else(|e| panic!("{e}"));
    // No welding: the numbering must stay the file's.
    let (m, report) = soup
        .build(&BuildOptions {
            weld: false,
            ..BuildOptions::default()
        })
        .unwrap();
    assert!(report.is_clean(), "{}: {report:?}", path.display());
    m
}

fn diagonal(p: &[DVec3]) -> f64 {
    let (lo, hi) = p
        .iter()
        .fold((p[0], p[0]), |(lo, hi), &q| (lo.min(q), hi.max(q)));
    (hi - lo).length()
}

fn compare(name: &str, got: &HalfEdgeMesh, want: &HalfEdgeMesh) {
    assert_eq!(
        got.num_vertices(),
        want.num_vertices(),
        "{name}: vertex count"
    );
    assert_eq!(
        got.triangles().collect::<Vec<_>>(),
        want.triangles().collect::<Vec<_>>(),
        "{name}: faces (canonical numbering)"
    );
    let tol = 1e-12 * diagonal(want.positions());
    for (i, (a, b)) in got.positions().iter().zip(want.positions()).enumerate() {
        assert!(
            (*a - *b).abs().max_element() <= tol,
            "{name}: vertex {i}: {a} vs {b} (tol {tol:e})"
        );
    }
}

/// `(scheme dir, scheme)`: every `NAME.Lk.obj` there.
fn cases() -> Vec<(Scheme, String, usize)> {
    let mut out = Vec::new();
    for (dir, scheme) in [("loop", Scheme::Loop), ("butterfly", Scheme::Butterfly)] {
        for entry in
            std::fs::read_dir(reference_dir().join(dir)).expect("tests/data/reference exists")
        {
            let name = entry.unwrap().file_name().into_string().unwrap();
            let stem = name.strip_suffix(".obj").unwrap();
            let (mesh, level) = stem.rsplit_once(".L").unwrap();
            out.push((scheme, mesh.to_string(), level.parse().unwrap()));
        }
    }
    out.sort_by(|a, b| (a.0.name(), &a.1, a.2).cmp(&(b.0.name(), &b.1, b.2)));
    out
}

#[test]
fn every_reference_file_is_reproduced_from_the_level_before_and_from_the_base() {
    let cases = cases();
    assert!(cases.len() >= 30, "found {} reference files", cases.len());
    for (scheme, mesh, level) in cases {
        let dir = reference_dir().join(scheme.name());
        let want = load(&dir.join(format!("{mesh}.L{level}.obj")));
        let base = load(&data_meshes_dir().join(format!("{mesh}.obj")));
        // The reference tools move valence-2 boundary vertices with the curve rule.
        let rule = Creases::none().with_smooth_boundary_corners();
        let from_base = refine_uniform(&base, scheme, level, &rule);
        compare(
            &format!("{} {mesh} L{level} from base", scheme.name()),
            &from_base.finest().mesh,
            &want,
        );
        let before = if level == 1 {
            base
        } else {
            load(&dir.join(format!("{mesh}.L{}.obj", level - 1)))
        };
        let step = refine_uniform(&before, scheme, 1, &rule);
        compare(
            &format!("{} {mesh} L{level} from L{}", scheme.name(), level - 1),
            &step.finest().mesh,
            &want,
        );
    }
}
