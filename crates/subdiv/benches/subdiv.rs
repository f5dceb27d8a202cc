//! Criterion benchmarks of subtrace-subdiv: uniform Loop of the bunny to level 5 (3.76M
//! triangles, f64 positions, one thread), its last step whole and its value pass alone (the
//! topology pass, crate-private, is the difference), and the butterfly to level 4. Run:
//! `cargo bench -p subtrace-subdiv`.

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use subtrace_mesh::{BuildOptions, HalfEdgeMesh, io};
use subtrace_subdiv::uniform::{refine_level, subdivide_values};
use subtrace_subdiv::{Creases, Level, Scheme, refine_uniform};

fn bunny() -> HalfEdgeMesh {
    let soup = io::read_mesh(&subtrace_fixtures::data_meshes_dir().join("bunny.obj")).unwrap();
    soup.build(&BuildOptions::default()).unwrap().0
}

fn bench_uniform(c: &mut Criterion) {
    let mesh = bunny();
    let mut g = c.benchmark_group("uniform");
    g.sample_size(10);
    // Throughput in output triangles (`4^L · n0`), read by `cargo xtask bench`.
    let n0 = mesh.num_faces() as u64;
    g.throughput(Throughput::Elements(n0 << 10));
    g.bench_function("loop_bunny_level5", |b| {
        b.iter(|| refine_uniform(black_box(&mesh), Scheme::Loop, 5, &Creases::none()))
    });
    g.throughput(Throughput::Elements(n0 << 4));
    g.bench_function("loop_bunny_level2", |b| {
        b.iter(|| refine_uniform(black_box(&mesh), Scheme::Loop, 2, &Creases::none()))
    });
    g.throughput(Throughput::Elements(n0 << 8));
    g.bench_function("butterfly_bunny_level4", |b| {
        b.iter(|| refine_uniform(black_box(&mesh), Scheme::Butterfly, 4, &Creases::none()))
    });
    // The last step alone (level 4 -> 5), split into its parts.
    let l4 = refine_uniform(&mesh, Scheme::Loop, 4, &Creases::none())
        .finest()
        .clone();
    g.throughput(Throughput::Elements(n0 << 10));
    g.bench_function("loop_step_4_to_5", |b| {
        b.iter(|| refine_level(black_box(&l4), Scheme::Loop))
    });
    g.bench_function("values_step_4_to_5", |b| {
        b.iter(|| subdivide_values(black_box(&l4), Scheme::Loop, l4.mesh.positions()))
    });
    let l5: Level = refine_level(&l4, Scheme::Loop);
    // Limit positions: throughput in vertices.
    g.throughput(Throughput::Elements(l5.mesh.num_vertices() as u64));
    g.bench_function("loop_limit_positions_level5", |b| {
        b.iter(|| subtrace_subdiv::limit::loop_limit_values(black_box(&l5), l5.mesh.positions()))
    });
    g.finish();
}

criterion_group!(benches, bench_uniform);
criterion_main!(benches);
