//! Criterion benchmarks of adaptive refinement: the bunny filling a 1920×1080 pinhole view
//! (vertical fov 30°) at ε_d = 1 pixel, Loop, refinement + tessellation; the same with the
//! camera ten times nearer; and a quarter-size view; each under the paper's criterion and
//! under the error criterion as the scenes run it (one directional light, back faces
//! culled; `error/…`). Run: `cargo bench -p subtrace-subdiv
//! --bench adaptive`. Figures per run (triangles, per covered pixel, bytes) come from
//! `cargo run --release -p subtrace-subdiv --example adaptive_bunny`.

use std::hint::black_box;

use criterion::{Throughput, criterion_group, criterion_main};
use glam::DVec3;
use subtrace_mesh::{BuildOptions, HalfEdgeMesh, io};
use subtrace_render::{Camera, Projection};
use subtrace_subdiv::{
    AdaptiveOptions, AdaptiveRefiner, Creases, Criterion, ErrorCriterion, LightSource, Scheme,
};

fn bunny() -> HalfEdgeMesh {
    let soup = io::read_mesh(&subtrace_fixtures::data_meshes_dir().join("bunny.obj")).unwrap();
    soup.build(&BuildOptions::default()).unwrap().0
}

fn view(mesh: &HalfEdgeMesh, w: u32, h: u32, nearer: f64) -> Camera {
    let (lo, hi) = mesh.bounding_box().unwrap();
    let centre = (lo + hi) / 2.0;
    let dist = (hi.y - lo.y) / 2.0 / 15f64.to_radians().tan() * 1.05 / nearer;
    Camera::new(
        centre + DVec3::new(0.0, 0.0, dist),
        centre,
        DVec3::Y,
        Projection::Pinhole { fov_y_deg: 30.0 },
        w,
        h,
    )
    .unwrap()
}

fn bench(c: &mut criterion::Criterion) {
    let mesh = bunny();
    let mut g = c.benchmark_group("adaptive");
    g.sample_size(10);
    let error = AdaptiveOptions {
        cull_back_facing: true,
        criterion: Criterion::Error(ErrorCriterion {
            lights: vec![LightSource::Directional {
                towards: DVec3::new(0.4, 0.8, 1.0).normalize(),
            }],
            ..ErrorCriterion::default()
        }),
        ..AdaptiveOptions::default()
    };
    for (name, w, h, nearer, options) in [
        ("bunny_960x540", 960, 540, 1.0, AdaptiveOptions::default()),
        (
            "bunny_1920x1080",
            1920,
            1080,
            1.0,
            AdaptiveOptions::default(),
        ),
        (
            "bunny_closeup_1920x1080",
            1920,
            1080,
            10.0,
            AdaptiveOptions::default(),
        ),
        ("error/bunny_1920x1080", 1920, 1080, 1.0, error.clone()),
        (
            "error/bunny_closeup_1920x1080",
            1920,
            1080,
            10.0,
            error.clone(),
        ),
    ] {
        let v = view(&mesh, w, h, nearer);
        let run = || {
            let mut r = AdaptiveRefiner::new(
                black_box(&mesh),
                Scheme::Loop,
                &Creases::none(),
                options.clone(),
            );
            r.refine(&&v);
            r.tessellate()
        };
        // Throughput in output triangles, read by `cargo xtask bench`.
        g.throughput(Throughput::Elements(run().triangles.len() as u64));
        g.bench_function(name, |b| b.iter(run));
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
