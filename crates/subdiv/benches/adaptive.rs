//! Criterion benchmarks of adaptive refinement: the bunny filling a 1920×1080 pinhole view
//! (vertical fov 30°) at ε_d = 1 pixel, Loop, refinement + tessellation; the same with the
//! camera ten times nearer; and a quarter-size view. Run: `cargo bench -p subtrace-subdiv
//! --bench adaptive`. Figures per run (triangles, per covered pixel, bytes) come from
//! `cargo run --release -p subtrace-subdiv --example adaptive_bunny`.

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use glam::DVec3;
use subtrace_mesh::{BuildOptions, HalfEdgeMesh, io};
use subtrace_render::{Camera, Projection};
use subtrace_subdiv::{AdaptiveOptions, AdaptiveRefiner, Creases, Scheme};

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

fn bench(c: &mut Criterion) {
    let mesh = bunny();
    let mut g = c.benchmark_group("adaptive");
    g.sample_size(10);
    for (name, w, h, nearer) in [
        ("bunny_960x540", 960, 540, 1.0),
        ("bunny_1920x1080", 1920, 1080, 1.0),
        ("bunny_closeup_1920x1080", 1920, 1080, 10.0),
    ] {
        let v = view(&mesh, w, h, nearer);
        let run = || {
            let mut r = AdaptiveRefiner::new(
                black_box(&mesh),
                Scheme::Loop,
                &Creases::none(),
                AdaptiveOptions::default(),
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
