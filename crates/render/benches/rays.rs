//! Criterion benchmark of the ray search: primary closest-hit rays, made beforehand, through
//! the pixel centres of a 1920×1080 view of the bunny (uniform Loop level 3 at the limit:
//! 235k triangles, the size Embree's figure in the issue is for), one and two threads.
//! Also the BVH build over the same triangles and over level 5 (3.76M), the cost that
//! dominates large renders.
//! Run: `cargo bench -p subtrace-render --bench rays`; rays/s = 2,073,600 / time.

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use glam::{DVec3, Vec3};
use rayon::prelude::*;
use subtrace_mesh::{BuildOptions, io};
use subtrace_render::{Bvh, Camera, Projection};
use subtrace_subdiv::{Creases, Scheme, refine_uniform};

fn bench(c: &mut Criterion) {
    let soup = io::read_mesh(&subtrace_fixtures::data_meshes_dir().join("bunny.obj")).unwrap();
    let (mesh, _) = soup.build(&BuildOptions::default()).unwrap();
    let s = refine_uniform(&mesh, Scheme::Loop, 3, &Creases::none());
    let positions: Vec<Vec3> = s.limit_positions().iter().map(|p| p.as_vec3()).collect();
    let triangles: Vec<[u32; 3]> = s.finest().mesh.triangles().collect();
    let bvh = Bvh::new(&positions, &triangles);
    let (lo, hi) = mesh.bounding_box().unwrap();
    let centre = (lo + hi) / 2.0;
    let dist = (hi.y - lo.y) / 2.0 / 15f64.to_radians().tan() * 1.05;
    let view = Camera::new(
        centre + DVec3::new(0.0, 0.0, dist),
        centre,
        DVec3::Y,
        Projection::Pinhole { fov_y_deg: 30.0 },
        1920,
        1080,
    )
    .unwrap();
    // The rays are made once, as `cargo xtask peer` makes them, so the search alone is timed.
    let rays = view.pixel_centre_rays();
    let trace_row = |row: &[(Vec3, Vec3)]| {
        row.iter()
            .filter(|(o, d)| bvh.closest_hit(*o, *d, 0.0, f32::INFINITY).is_some())
            .count()
    };
    let mut g = c.benchmark_group("rays");
    g.sample_size(10);
    // Throughput in rays (one per pixel), read by `cargo xtask bench`.
    g.throughput(Throughput::Elements(1920 * 1080));
    for threads in [1usize, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        g.bench_function(
            format!("primary_1920x1080_bunny235k_{threads}_threads"),
            |b| {
                b.iter(|| {
                    pool.install(|| black_box(rays.par_chunks(1920).map(trace_row).sum::<usize>()))
                })
            },
        );
    }
    g.finish();
}

fn bench_build(c: &mut Criterion) {
    let soup = io::read_mesh(&subtrace_fixtures::data_meshes_dir().join("bunny.obj")).unwrap();
    let (mesh, _) = soup.build(&BuildOptions::default()).unwrap();
    let mut g = c.benchmark_group("bvh");
    g.sample_size(10);
    for level in [3, 5] {
        let s = refine_uniform(&mesh, Scheme::Loop, level, &Creases::none());
        let positions: Vec<Vec3> = s.limit_positions().iter().map(|p| p.as_vec3()).collect();
        let triangles: Vec<[u32; 3]> = s.finest().mesh.triangles().collect();
        // Throughput in triangles, read by `cargo xtask bench`.
        g.throughput(Throughput::Elements(triangles.len() as u64));
        g.bench_function(format!("build_bunny_level{level}"), |b| {
            b.iter(|| Bvh::new(black_box(&positions), black_box(&triangles)))
        });
    }
    g.finish();
}

criterion_group!(benches, bench, bench_build);
criterion_main!(benches);
