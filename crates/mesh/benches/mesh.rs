//! Criterion benchmarks of subtrace-mesh: building the half-edge mesh of a 1M-triangle soup,
//! and reading a 1M-triangle binary PLY from memory. Run: `cargo bench -p subtrace-mesh`.

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use glam::DVec3;
use subtrace_mesh::{BuildOptions, HalfEdgeMesh, io};

fn one_million_triangles() -> subtrace_fixtures::Soup {
    // 1000 × 500 quads, two triangles each, perturbed so welding sees distinct positions.
    subtrace_fixtures::perturbed(subtrace_fixtures::torus(1000, 500), 7, 1e-4)
}

fn bench_build(c: &mut Criterion) {
    let soup = one_million_triangles();
    assert_eq!(soup.triangles.len(), 1_000_000);
    let mut g = c.benchmark_group("build");
    g.sample_size(10);
    // Throughput in triangles, read by `cargo xtask bench`.
    g.throughput(Throughput::Elements(soup.triangles.len() as u64));
    g.bench_function("half_edge_1M_triangles", |b| {
        b.iter(|| {
            HalfEdgeMesh::build(
                black_box(&soup.positions),
                black_box(&soup.triangles),
                &BuildOptions::default(),
            )
            .unwrap()
        })
    });
    g.finish();
}

fn bench_ply(c: &mut Criterion) {
    let soup = one_million_triangles();
    let positions: Vec<DVec3> = soup
        .positions
        .iter()
        .map(|p| DVec3::from_array(*p))
        .collect();
    let mut bytes = Vec::new();
    io::write_ply(&mut bytes, &positions, &soup.triangles, &[], "bench").unwrap();
    let mut g = c.benchmark_group("ply");
    g.sample_size(10);
    g.throughput(Throughput::Elements(soup.triangles.len() as u64));
    g.bench_function("read_binary_1M_triangles", |b| {
        b.iter(|| io::parse_ply(black_box(&bytes), Path::new("bench.ply")).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench_build, bench_ply);
criterion_main!(benches);
