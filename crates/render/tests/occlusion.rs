//! Visibility culling's occlusion bounds against the surfaces they bound: for meshes refined
//! a few passes, no pixel's bound is nearer than the first hit on a later tessellation of
//! the same leaves (uniform subdivision two levels below the deepest leaf, at the limit, and
//! the same refinement run to its end), and the bound is not the current hit in disguise.

mod common;

use glam::{DVec3, Vec3};
use subtrace_fixtures as fx;
use subtrace_mesh::{BuildOptions, HalfEdgeMesh};
use subtrace_render::{Bvh, Camera, Change, DepthBounds, Occluder, Projection};
use subtrace_subdiv::bounds::BoundingVolume;
use subtrace_subdiv::{
    AdaptiveOptions, AdaptiveRefiner, Creases, Scheme, Tessellation, refine_uniform,
};

fn build(s: &fx::Soup) -> HalfEdgeMesh {
    HalfEdgeMesh::build(&s.positions, &s.triangles, &BuildOptions::default())
        .unwrap()
        .0
}

/// A camera at a seeded random direction from the mesh, `samples × samples` per pixel.
fn camera(mesh: &HalfEdgeMesh, seed: u64, samples: u32) -> Camera {
    let mut cam = common::camera_around(mesh, seed, 1.1, 48, 36);
    cam.samples = samples;
    cam.seed = seed;
    cam
}

/// The first hit of each sample ray of each pixel on `t` (in the frame around the eye, as
/// the bounds trace), the farthest of a pixel's.
fn farthest_first_hits(cam: &Camera, t: &Tessellation) -> Vec<f32> {
    let p: Vec<Vec3> = t
        .positions
        .iter()
        .map(|p| (*p - cam.eye).as_vec3())
        .collect();
    let bvh = Bvh::new(&p, &t.triangles);
    let mut out = Vec::new();
    for y in 0..cam.height {
        for x in 0..cam.width {
            let far = cam
                .sample_offsets(x, y)
                .map(|(dx, dy)| {
                    let (_, d) = cam.ray(f64::from(x) + dx, f64::from(y) + dy);
                    bvh.closest_hit(Vec3::ZERO, d.as_vec3(), 0.0, f32::INFINITY)
                        .map_or(f32::INFINITY, |h| h.at.t)
                })
                .fold(0f32, f32::max);
            out.push(far);
        }
    }
    out
}

#[test]
fn no_later_tessellation_is_seen_beyond_a_pixels_bound() {
    let meshes = [
        fx::perturbed(fx::torus(10, 6), 7, 0.15),
        fx::perturbed(fx::icosphere(1), 3, 0.25),
        fx::perturbed(fx::torus(8, 5), 11, 0.1),
    ];
    let (mut finite, mut covered, mut beyond_now) = (0, 0, 0);
    for (k, soup) in meshes.iter().enumerate() {
        let mesh = build(soup);
        assert!(mesh.is_closed());
        for seed in 0..3u64 {
            let cam = camera(&mesh, 100 * k as u64 + seed, 1 + (seed as u32 % 2));
            let options = AdaptiveOptions {
                max_level: 5,
                ..Default::default()
            };
            let mut r = AdaptiveRefiner::new(&mesh, Scheme::Loop, &Creases::none(), options);
            r.refine_passes(&&cam, 2, |_, _| {});
            let now = r.enclosure();
            let depth = DepthBounds::new(
                &cam,
                &[Occluder {
                    positions: &now.tessellation.positions,
                    triangles: &now.tessellation.triangles,
                    change: Change::Within {
                        volumes: &now.volumes,
                        volume_of: &now.volume_of,
                    },
                }],
            )
            .unwrap();
            // Two later tessellations: uniform subdivision below every leaf, at the limit,
            // and the refinement run to its end.
            let deepest = now.tessellation.levels.iter().copied().max().unwrap();
            let u = refine_uniform(
                &mesh,
                Scheme::Loop,
                usize::from(deepest) + 2,
                &Creases::none(),
            );
            let uniform = Tessellation {
                positions: u.limit_positions(),
                triangles: u.finest().mesh.triangles().collect(),
                ..Tessellation::default()
            };
            r.refine(&&cam);
            let end = r.tessellate();
            let current = farthest_first_hits(&cam, &now.tessellation);
            for later in [&uniform, &end] {
                let hits = farthest_first_hits(&cam, later);
                for y in 0..cam.height {
                    for x in 0..cam.width {
                        let i = (y * cam.width + x) as usize;
                        let bound = depth.pixel(x, y);
                        assert!(
                            f64::from(hits[i]) <= bound,
                            "mesh {k} seed {seed} pixel ({x}, {y}): seen at {} beyond its bound {bound}",
                            hits[i]
                        );
                        if hits[i].is_finite() {
                            covered += 1;
                            finite += usize::from(bound.is_finite());
                            beyond_now += usize::from(hits[i] > current[i]);
                        }
                    }
                }
            }
        }
    }
    // Not vacuous: most covered pixels are bounded, and the later surfaces lie beyond the
    // current one in places (so the current hit alone would not be a bound).
    assert!(finite * 2 > covered, "{finite} of {covered} pixels bounded");
    assert!(
        beyond_now > 100,
        "later surfaces beyond the current hit at {beyond_now} pixels"
    );
}

#[test]
fn final_meshes_bound_by_their_hit_and_open_ones_bound_nothing() {
    let soup = fx::icosphere(2);
    let mesh = build(&soup);
    let cam = camera(&mesh, 5, 1);
    let positions = mesh.positions().to_vec();
    let triangles: Vec<[u32; 3]> = mesh.triangles().collect();
    let bounds = |change| {
        DepthBounds::new(
            &cam,
            &[Occluder {
                positions: &positions,
                triangles: &triangles,
                change,
            }],
        )
        .unwrap()
    };
    let (fixed, open) = (bounds(Change::Final), bounds(Change::Open));
    let t = Tessellation {
        positions: positions.clone(),
        triangles: triangles.clone(),
        ..Tessellation::default()
    };
    let hits = farthest_first_hits(&cam, &t);
    let mut seen = 0;
    for y in 0..cam.height {
        for x in 0..cam.width {
            let h = f64::from(hits[(y * cam.width + x) as usize]);
            let b = fixed.pixel(x, y);
            assert!(
                h <= b && (h.is_infinite() || b - h < 1e-3 * h),
                "({x}, {y}): {h} {b}"
            );
            assert!(open.pixel(x, y).is_infinite());
            seen += usize::from(h.is_finite());
        }
    }
    assert!(seen > 100);
    let ortho = Camera::new(
        DVec3::new(0.0, 0.0, 5.0),
        DVec3::ZERO,
        DVec3::Y,
        Projection::Orthographic { height: 3.0 },
        8,
        8,
    )
    .unwrap();
    let none = DepthBounds::new(
        &ortho,
        &[Occluder {
            positions: &positions,
            triangles: &triangles,
            change: Change::Final,
        }],
    );
    assert!(none.is_none(), "an orthographic camera has no one eye");
}

/// A box `[-1, 1]² × [z0, z1]` (outward triangles) and, per triangle, the box of its corners
/// grown by `r`, as a mesh refinement would bound it.
fn slab_box(z0: f64, z1: f64, r: f64) -> (Vec<DVec3>, Vec<[u32; 3]>, Vec<BoundingVolume>) {
    let s = fx::cube();
    let p: Vec<DVec3> = s
        .positions
        .iter()
        .map(|q| DVec3::new(q[0], q[1], z0 + (q[2] + 1.0) / 2.0 * (z1 - z0)))
        .collect();
    let volumes = s
        .triangles
        .iter()
        .map(|t| {
            BoundingVolume::of_points(t.iter().map(|&v| p[v as usize]))
                .unwrap()
                .grown(r)
        })
        .collect();
    (p, s.triangles, volumes)
}

/// The bound of the centre pixel of a camera at `(0.3, 0.2, 5)` looking down −z (its ray
/// meets the box's top face at t = 5, away from the face's edges).
fn centre_bound(p: &[DVec3], t: &[[u32; 3]], volumes: &[BoundingVolume], eye_z: f64) -> f64 {
    let cam = Camera::new(
        DVec3::new(0.3, 0.2, eye_z),
        DVec3::new(0.3, 0.2, 0.0),
        DVec3::Y,
        Projection::Pinhole { fov_y_deg: 10.0 },
        3,
        3,
    )
    .unwrap();
    let volume_of: Vec<u32> = (0..t.len() as u32).collect();
    let depth = DepthBounds::new(
        &cam,
        &[Occluder {
            positions: p,
            triangles: t,
            change: Change::Within {
                volumes,
                volume_of: &volume_of,
            },
        }],
    )
    .unwrap();
    depth.pixel(1, 1)
}

#[test]
fn a_bound_lies_past_every_volume_that_holds_the_ray_beyond_its_hit() {
    // A deep box, top face at z = 0; a further volume below the top face's holds the ray
    // from z = −0.02 to z = −3 (refinement could still put surface there), so the bound is
    // its exit, at t = 8, not the top face's volume's, at t = 5.05.
    let (p, t, mut volumes) = slab_box(-10.0, 0.0, 0.05);
    let extra =
        BoundingVolume::of_points([DVec3::new(-0.5, -0.5, -3.0), DVec3::new(0.5, 0.5, -0.02)]);
    volumes.push(extra.unwrap());
    let b = centre_bound(&p, &t, &volumes, 5.0);
    assert!((8.0..8.01).contains(&b), "{b}");
    volumes.pop();
    let b = centre_bound(&p, &t, &volumes, 5.0);
    assert!((5.05..5.06).contains(&b), "{b}");
}

#[test]
fn a_ray_that_crosses_the_mesh_again_within_the_volumes_or_starts_inside_them_has_no_bound() {
    // A plate 0.2 thick in volumes 0.5 thick: past the volumes the ray has left the mesh, so
    // the parity says nothing.
    let (p, t, _) = slab_box(-0.2, 0.0, 0.0);
    let all = BoundingVolume::of_points([DVec3::new(-1.5, -1.5, -0.5), DVec3::new(1.5, 1.5, 0.5)])
        .unwrap();
    let volumes = vec![all; t.len()];
    assert!(centre_bound(&p, &t, &volumes, 5.0).is_infinite());
    // Thin volumes bound it, past the top face's.
    let (_, _, thin) = slab_box(-0.2, 0.0, 0.01);
    let b = centre_bound(&p, &t, &thin, 5.0);
    assert!((5.01..5.02).contains(&b), "{b}");
    // The eye inside a volume: its side of the surface could change.
    let around_eye =
        BoundingVolume::of_points([DVec3::new(0.0, 0.0, 4.0), DVec3::new(1.0, 1.0, 6.0)]);
    let mut with_eye = thin.clone();
    with_eye.push(around_eye.unwrap());
    assert!(centre_bound(&p, &t, &with_eye, 5.0).is_infinite());
}
