//! The bunny filling a pinhole view, refined adaptively with Loop; prints the statistics.
//! Usage: `adaptive_bunny [WIDTH HEIGHT [DISTANCE_FACTOR]]` (default 1920 1080 1).

use std::time::Instant;

use glam::DVec3;
use subtrace_mesh::{BuildOptions, io};
use subtrace_render::{Camera, Projection};
use subtrace_subdiv::predicate::angular_size;
use subtrace_subdiv::{AdaptiveOptions, AdaptiveRefiner, Creases, Scheme};

fn main() {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let (w, h) = (
        args.first().copied().unwrap_or(1920.0) as u32,
        args.get(1).copied().unwrap_or(1080.0) as u32,
    );
    let near = args.get(2).copied().unwrap_or(1.0);
    let threads = std::env::var("THREADS")
        .ok()
        .and_then(|t| t.parse().ok())
        .unwrap_or(0);
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build_global()
        .unwrap();
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/meshes/bunny.obj");
    let (mesh, _) = io::read_mesh(&path)
        .unwrap()
        .build(&BuildOptions::default())
        .unwrap();
    let (lo, hi) = mesh.bounding_box().unwrap();
    let centre = (lo + hi) / 2.0;
    // Vertical fov 30°: the bunny's height (about 9.7) fills the frame at this distance.
    let dist = (hi.y - lo.y) / 2.0 / (15f64.to_radians()).tan() * 1.05 / near;
    let view = Camera::new(
        centre + DVec3::new(0.0, 0.0, dist),
        centre,
        DVec3::Y,
        Projection::Pinhole { fov_y_deg: 30.0 },
        w,
        h,
    )
    .expect("a valid camera");
    let t0 = Instant::now();
    let cull = std::env::var("CULL").is_ok_and(|v| v == "1");
    let options = AdaptiveOptions {
        cull_back_facing: cull,
        ..AdaptiveOptions::default()
    };
    let mut r = AdaptiveRefiner::new(&mesh, Scheme::Loop, &Creases::none(), options);
    let stats = r.refine(&&view);
    let t1 = Instant::now();
    let tess = r.tessellate();
    let t2 = Instant::now();
    for (k, it) in stats.iterations.iter().enumerate() {
        println!(
            "pass {k}: leaves {} selected {} split {} redundancy {} closure {}",
            it.leaves, it.selected, it.split, it.redundancy, it.closure
        );
    }
    // Covered pixels: rays through pixel centres whose ray hits the tessellation's bounding
    // sphere is too crude; count pixels covered by projected triangles instead.
    let mut covered = vec![false; (w * h) as usize];
    for t in &tess.triangles {
        let p: Vec<(f64, f64)> = t
            .iter()
            .filter_map(|&i| view.project(tess.positions[i as usize]))
            .collect();
        if p.len() < 3 {
            continue;
        }
        let (x0, x1) = (
            p.iter().map(|q| q.0).fold(f64::MAX, f64::min),
            p.iter().map(|q| q.0).fold(f64::MIN, f64::max),
        );
        let (y0, y1) = (
            p.iter().map(|q| q.1).fold(f64::MAX, f64::min),
            p.iter().map(|q| q.1).fold(f64::MIN, f64::max),
        );
        for y in (y0 - 0.5).ceil().max(0.0) as u32
            ..((y1 - 0.5).floor() + 1.0).clamp(0.0, f64::from(h)) as u32
        {
            for x in (x0 - 0.5).ceil().max(0.0) as u32
                ..((x1 - 0.5).floor() + 1.0).clamp(0.0, f64::from(w)) as u32
            {
                let (px, py) = (f64::from(x) + 0.5, f64::from(y) + 0.5);
                let e = |a: (f64, f64), b: (f64, f64)| {
                    (b.0 - a.0) * (py - a.1) - (b.1 - a.1) * (px - a.0)
                };
                let (e0, e1, e2) = (e(p[0], p[1]), e(p[1], p[2]), e(p[2], p[0]));
                if (e0 >= 0.0 && e1 >= 0.0 && e2 >= 0.0) || (e0 <= 0.0 && e1 <= 0.0 && e2 <= 0.0) {
                    covered[(y * w + x) as usize] = true;
                }
            }
        }
    }
    let cov = covered.iter().filter(|&&c| c).count();
    println!(
        "stop {:?}; leaves {}; output triangles {}; deepest level {}; uniform at that level {}; covered pixels {}; triangles per covered pixel {:.2}",
        stats.stop,
        stats.leaves,
        tess.triangles.len(),
        stats.deepest_level,
        stats.uniform_triangles_at_deepest(),
        cov,
        tess.triangles.len() as f64 / cov as f64
    );
    println!(
        "refine {:.3} s (predicate {:.3} s, split {:.3} s), tessellate {:.3} s; {:.2} M output triangles/s; hierarchy {:.1} MB = {:.0} bytes per output triangle",
        (t1 - t0).as_secs_f64(),
        stats.time_predicate.as_secs_f64(),
        stats.time_split.as_secs_f64(),
        (t2 - t1).as_secs_f64(),
        tess.triangles.len() as f64 / (t2 - t0).as_secs_f64() / 1e6,
        stats.bytes as f64 / 1e6,
        stats.bytes as f64 / tess.triangles.len() as f64
    );
    let mut by_level = std::collections::BTreeMap::new();
    for l in &tess.levels {
        *by_level.entry(*l).or_insert(0usize) += 1;
    }
    println!(
        "triangles by level: {by_level:?}; watertight defects {:?}",
        tess.edge_defects()
    );
    // Distribution of eps(t) / eps_d over the leaves.
    let hier = r.hierarchy();
    let eps = 30f64.to_radians() / f64::from(h);
    let mut hist = [0usize; 8];
    for (_, tri) in hier.leaves() {
        let e = angular_size(hier, tri, view.eye) / eps;
        hist[((e * 4.0) as usize).min(7)] += 1;
    }
    println!("leaves by eps/eps_d in quarters [0,.25) .. [1.75,inf): {hist:?}");
}
