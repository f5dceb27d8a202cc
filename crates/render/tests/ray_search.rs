//! The ray search against independent checks: BVH closest hits equal a brute-force scan,
//! and rays from inside closed, adaptively tessellated meshes never escape.

mod common;

use glam::Vec3;
use subtrace_fixtures::{self as fx, data_meshes_dir};
use subtrace_mesh::{BuildOptions, HalfEdgeMesh, io};
use subtrace_render::Bvh;
use subtrace_render::triangle::PreparedRay;
use subtrace_subdiv::{AdaptiveOptions, AdaptiveRefiner, Creases, Scheme, Tessellation};

fn load(name: &str) -> HalfEdgeMesh {
    let soup = io::read_mesh(&data_meshes_dir().join(format!("{name}.obj"))).unwrap();
    soup.build(&BuildOptions::default()).unwrap().0
}

/// An adaptive tessellation seen from a random camera: mixed levels, hanging vertices.
fn tessellate(mesh: &HalfEdgeMesh, seed: u64, scheme: Scheme) -> Tessellation {
    let view = common::camera_around(mesh, seed, 1.2, 96, 72);
    let max_level = if mesh.num_faces() > 5000 { 3 } else { 5 };
    let mut r = AdaptiveRefiner::new(
        mesh,
        scheme,
        &Creases::none(),
        AdaptiveOptions {
            max_level,
            ..Default::default()
        },
    );
    r.refine(&&view);
    r.tessellate()
}

fn f32_positions(t: &Tessellation) -> Vec<Vec3> {
    t.positions.iter().map(|p| p.as_vec3()).collect()
}

fn random_unit(rng: &mut fx::Rng) -> Vec3 {
    loop {
        let v = Vec3::new(
            rng.range(-1.0, 1.0) as f32,
            rng.range(-1.0, 1.0) as f32,
            rng.range(-1.0, 1.0) as f32,
        );
        let l = v.length();
        if l > 0.05 && l <= 1.0 {
            return v / l;
        }
    }
}

/// The least `(t, triangle)` of every triangle the ray hits, by scanning them all.
fn brute_force(ray: &PreparedRay, p: &[Vec3], triangles: &[[u32; 3]]) -> Option<(u32, f32)> {
    let mut brute: Option<(u32, f32)> = None;
    for (i, tri) in triangles.iter().enumerate() {
        let [a, b, c] = tri.map(|k| p[k as usize]);
        // Strictly nearer only: of equal distances the first (smallest index) stays.
        if let Some(h) = ray.intersect(a, b, c, 0.0, brute.map_or(f32::INFINITY, |b| b.1)) {
            brute = Some((i as u32, h.t));
        }
    }
    brute
}

#[test]
fn closest_hits_equal_a_brute_force_scan() {
    let mesh = load("bunny");
    let t = tessellate(&mesh, 1, Scheme::Loop);
    let p = f32_positions(&t);
    let bvh = Bvh::new(&p, &t.triangles);
    assert_eq!(bvh.len(), t.triangles.len());
    let (lo, hi) = mesh.bounding_box().unwrap();
    let mut rng = fx::Rng::new(9);
    let mut hits = 0;
    for _ in 0..10_000 {
        // From a random point around the mesh towards a random point in its box.
        let target = Vec3::new(
            rng.range(lo.x, hi.x) as f32,
            rng.range(lo.y, hi.y) as f32,
            rng.range(lo.z, hi.z) as f32,
        );
        let origin = target + 12.0 * random_unit(&mut rng);
        let dir = (target - origin).normalize();
        let got = bvh.closest_hit(origin, dir, 0.0, f32::INFINITY);
        let ray = PreparedRay::new(origin, dir);
        let brute = brute_force(&ray, &p, &t.triangles);
        match (got, brute) {
            (None, None) => {}
            (Some(g), Some((i, tb))) => {
                hits += 1;
                // The least (t, triangle): the same triangle at the same distance, exactly.
                assert_eq!((g.triangle, g.at.t), (i, tb));
                assert!(
                    !bvh.any_hit(origin, dir, 0.0, g.at.t * 0.999) || g.at.t * 0.999 > tb,
                    "nothing nearer"
                );
                assert!(bvh.any_hit(origin, dir, 0.0, f32::INFINITY));
            }
            (g, b) => panic!("BVH {g:?} vs brute force {b:?}"),
        }
    }
    assert!(hits > 1000, "{hits} of 10^4 rays hit");
}

/// Rays aimed exactly at vertices of the tessellation, where boxes meet and an f32 slab
/// test that is not conservative would skip the box of the triangle the watertight test
/// hits: the BVH answers as the scan does, to the bit.
#[test]
fn rays_aimed_exactly_at_vertices_hit_as_a_brute_force_scan_does() {
    let mesh = load("bunny");
    let t = tessellate(&mesh, 3, Scheme::Loop);
    let p = f32_positions(&t);
    let bvh = Bvh::new(&p, &t.triangles);
    let mut rng = fx::Rng::new(41);
    for _ in 0..3000 {
        let target = p[(rng.next_u64() % p.len() as u64) as usize];
        let origin = target + 9.0 * random_unit(&mut rng);
        let dir = target - origin;
        let ray = PreparedRay::new(origin, dir);
        let got = bvh
            .closest_hit(origin, dir, 0.0, f32::INFINITY)
            .map(|h| (h.triangle, h.at.t));
        assert_eq!(got, brute_force(&ray, &p, &t.triangles), "ray at {target}");
        assert_eq!(bvh.any_hit(origin, dir, 0.0, f32::INFINITY), got.is_some());
    }
}

#[test]
fn a_million_rays_from_inside_each_closed_mesh_all_hit() {
    for (k, name) in [
        "tetrahedron",
        "octahedron",
        "icosahedron",
        "cube",
        "bunny",
        "knot1",
        "fandisk",
    ]
    .iter()
    .enumerate()
    {
        let mesh = load(name);
        let scheme = if k % 2 == 0 {
            Scheme::Loop
        } else {
            Scheme::Butterfly
        };
        let t = tessellate(&mesh, 20 + k as u64, scheme);
        assert_eq!(t.edge_defects(), (0, 0), "{name}: closed");
        let p = f32_positions(&t);
        let bvh = Bvh::new(&p, &t.triangles);
        let (lo, hi) = mesh.bounding_box().unwrap();
        let step = 1e-4 * (hi - lo).length();
        let mut rng = fx::Rng::new(77 + k as u64);
        let mut escaped = 0;
        let rays = 1_000_000;
        for i in 0..rays {
            // Just inside the surface: a random point of a random triangle, moved inwards
            // against the face normal (the tessellation is oriented outwards).
            let tri = t.triangles[(rng.next_u64() % t.triangles.len() as u64) as usize];
            let [a, b, c] = tri.map(|i| t.positions[i as usize]);
            let (mut u, mut v) = (rng.unit(), rng.unit());
            if u + v > 1.0 {
                (u, v) = (1.0 - u, 1.0 - v);
            }
            let n = (b - a).cross(c - a).normalize();
            let inside = a + u * (b - a) + v * (c - a) - step * n;
            let dir = random_unit(&mut rng);
            if bvh
                .closest_hit(inside.as_vec3(), dir, 0.0, f32::INFINITY)
                .is_none()
            {
                escaped += 1;
                assert!(
                    escaped < 1,
                    "{name}: ray {i} from {inside} along {dir} escaped"
                );
            }
        }
    }
}
