//! Inputs the fuzz targets (`fuzz/`) found crashing, each a named regression: they run
//! through the same code as their target, every time the tests run.

use std::path::Path;

fn each(dir: &str, mut f: impl FnMut(&Path, &[u8])) -> usize {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/fuzz")
        .join(dir);
    let mut n = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        f(&p, &std::fs::read(&p).unwrap());
        n += 1;
    }
    n
}

#[test]
fn obj_inputs_read_and_build_without_panicking() {
    // detached_face_ring_repeats_a_neighbour.obj: a face detached at a non-manifold edge
    // whose fan closes round to that edge again, so two distinct edges join the same two
    // vertices; `validate()` required unique (min, max) keys and failed in debug builds.
    let n = each("obj", |p, data| {
        if let Ok(soup) = subtrace_mesh::io::parse_obj(data, p)
            && let Ok((mesh, _)) = soup.build(&Default::default())
        {
            mesh.validate()
                .unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            // And it subdivides.
            let s = subtrace_subdiv::refine_uniform(
                &mesh,
                subtrace_subdiv::Scheme::Loop,
                2,
                &Default::default(),
            );
            s.finest().mesh.validate().unwrap();
        }
    });
    assert!(n >= 1);
}
