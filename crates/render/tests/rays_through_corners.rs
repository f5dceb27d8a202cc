//! The paper's `P` answered without a leaf's volume where a camera ray passes through its
//! limit corners' triangle (`RaySet::passes_through`), the leaf's ray subset made only if a
//! child asks for it, refines exactly as `P` answered from every leaf's volume: the
//! camera's rays against the same rays with `passes_through` left at its default, for
//! pinhole and orthographic cameras.

mod common;

use std::sync::atomic::{AtomicUsize, Ordering};

use glam::DVec3;
use subtrace_fixtures as fx;
use subtrace_mesh::{BuildOptions, HalfEdgeMesh};
use subtrace_render::{Camera, Projection};
use subtrace_subdiv::bounds::BoundingVolume;
use subtrace_subdiv::{
    AdaptiveOptions, AdaptiveRefiner, Creases, RaySet, Scheme, Tessellation, View,
};

/// The camera's rays.
type CameraRays<'a> = <&'a Camera as View>::Rays;

/// The camera's rays that never answer `passes_through` (every leaf's volume is made), or
/// that count how often they answer yes.
#[derive(Clone, Copy)]
struct Rays<'a> {
    rays: CameraRays<'a>,
    /// `None`: never answer; `Some`: answer as the camera does, counting the yeses.
    yes: Option<&'a AtomicUsize>,
}

impl RaySet for Rays<'_> {
    fn restrict(&self, volume: &BoundingVolume) -> Option<Self> {
        Some(Self {
            rays: self.rays.restrict(volume)?,
            yes: self.yes,
        })
    }
    fn passes_through(&self, corners: [DVec3; 3]) -> bool {
        let Some(yes) = self.yes else {
            return false;
        };
        let through = self.rays.passes_through(corners);
        if through {
            yes.fetch_add(1, Ordering::Relaxed);
        }
        through
    }
}

/// The camera as a view with [`Rays`].
struct Cam<'a> {
    camera: &'a Camera,
    yes: Option<&'a AtomicUsize>,
}

impl<'a> View for Cam<'a> {
    type Rays = Rays<'a>;
    fn eye(&self) -> DVec3 {
        View::eye(&self.camera)
    }
    fn angular_resolution(&self) -> f64 {
        View::angular_resolution(&self.camera)
    }
    fn pixel_size(&self, volume: &BoundingVolume) -> f64 {
        View::pixel_size(&self.camera, volume)
    }
    fn sight(&self, p: DVec3) -> DVec3 {
        View::sight(&self.camera, p)
    }
    fn rays(&self) -> Rays<'a> {
        Rays {
            rays: View::rays(&self.camera),
            yes: self.yes,
        }
    }
}

fn refined(mesh: &HalfEdgeMesh, scheme: Scheme, view: &Cam<'_>) -> (Tessellation, usize) {
    let options = AdaptiveOptions {
        max_level: 7,
        ..Default::default()
    };
    let mut r = AdaptiveRefiner::new(mesh, scheme, &Creases::none(), options);
    let stats = r.refine(view);
    (r.tessellate(), stats.iterations.len())
}

#[test]
fn leaves_a_ray_passes_through_refine_as_their_volumes_say() {
    let soups = [
        fx::perturbed(fx::torus(10, 6), 7, 0.15),
        fx::perturbed(fx::icosphere(1), 3, 0.25),
        fx::grid(5, 4),
    ];
    let mut through = 0;
    for (k, soup) in soups.iter().enumerate() {
        let mesh = HalfEdgeMesh::build(&soup.positions, &soup.triangles, &BuildOptions::default())
            .unwrap()
            .0;
        for (seed, scheme) in [
            (0u64, Scheme::Loop),
            (1, Scheme::Butterfly),
            (2, Scheme::Loop),
            (3, Scheme::Loop),
        ] {
            // Near cameras see part of the mesh only; the third has 2 × 2 samples a pixel,
            // the fourth is orthographic and sees about half of the mesh's width.
            let distance = [1.1, 0.45, 0.7, 1.1][seed as usize];
            let mut camera = common::camera_around(&mesh, 10 * k as u64 + seed, distance, 96, 72);
            camera.samples = 1 + u32::from(seed == 2);
            if seed == 3 {
                let (lo, hi) = mesh.bounding_box().unwrap();
                let (c, size) = ((lo + hi) / 2.0, (hi - lo).length());
                let sight = camera.eye - c;
                let up = if sight.cross(DVec3::Y).length() > 0.1 * sight.length() {
                    DVec3::Y
                } else {
                    DVec3::X
                };
                let projection = Projection::Orthographic { height: 0.5 * size };
                camera = Camera::new(camera.eye, c, up, projection, 96, 72).unwrap();
            }
            let yes = AtomicUsize::new(0);
            let with = Cam {
                camera: &camera,
                yes: Some(&yes),
            };
            let without = Cam {
                camera: &camera,
                yes: None,
            };
            let (a, passes) = refined(&mesh, scheme, &with);
            let (b, _) = refined(&mesh, scheme, &without);
            assert!(passes > 2, "mesh {k}, seed {seed}: {passes} passes");
            assert_eq!(a.triangles, b.triangles, "mesh {k}, seed {seed}");
            assert_eq!(a.positions, b.positions, "mesh {k}, seed {seed}");
            assert_eq!(a.normals, b.normals, "mesh {k}, seed {seed}");
            through += yes.load(Ordering::Relaxed);
        }
    }
    assert!(through > 1000, "only {through} leaves were passed through");
}
