//! Scenes shared by the render tests and the reference-image example.
#![allow(dead_code)] // each test binary uses its own part

use glam::DVec3;
use subtrace_mesh::{BuildOptions, HalfEdgeMesh};
use subtrace_render::{Camera, Light, Material, Projection, RenderMesh, World};
use subtrace_subdiv::{AdaptiveOptions, AdaptiveRefiner, Creases, Scheme};

fn dv(p: &[[f64; 3]]) -> Vec<DVec3> {
    p.iter().map(|&q| DVec3::from_array(q)).collect()
}

/// A square floor `[-s, s]²` at height `y`.
pub fn floor(s: f64, y: f64, material: usize) -> RenderMesh {
    let p = [[-s, y, -s], [s, y, -s], [s, y, s], [-s, y, s]];
    RenderMesh::plain(&dv(&p), &[[0, 2, 1], [0, 3, 2]], material)
}

/// The cube `[-1, 1]³` moved up by `lift`, flat.
pub fn cube(lift: f64, material: usize) -> RenderMesh {
    let c = subtrace_fixtures::cube();
    let p: Vec<[f64; 3]> = c
        .positions
        .iter()
        .map(|q| [q[0], q[1] + lift, q[2]])
        .collect();
    RenderMesh::plain(&dv(&p), &c.triangles, material)
}

/// The small reference scene: the Loop limit of a cube (adaptive for its camera) on a floor,
/// a directional and a point light, a mirror floor.
pub fn blob_scene(width: u32, height: u32) -> (World, Camera) {
    let camera = Camera::new(
        DVec3::new(3.0, 3.5, 5.0),
        DVec3::new(0.0, 0.6, 0.0),
        DVec3::Y,
        Projection::Pinhole { fov_y_deg: 40.0 },
        width,
        height,
    )
    .unwrap();
    let c = subtrace_fixtures::cube();
    let (mesh, _) =
        HalfEdgeMesh::build(&c.positions, &c.triangles, &BuildOptions::default()).unwrap();
    let mut moved = mesh.clone();
    moved.set_positions(
        mesh.positions()
            .iter()
            .map(|p| *p + DVec3::new(0.0, 1.0, 0.0))
            .collect(),
    );
    let mut r = AdaptiveRefiner::new(
        &moved,
        Scheme::Loop,
        &Creases::none(),
        AdaptiveOptions::default(),
    );
    r.refine(&&camera);
    let blob = RenderMesh::from_tessellation(&r.tessellate(), 0);
    let world = World {
        meshes: vec![blob, floor(4.0, 0.0, 1)],
        materials: vec![
            Material {
                diffuse: [0.8, 0.3, 0.2],
                specular: [0.3; 3],
                shininess: 80.0,
                mirror: 0.0,
            },
            Material {
                diffuse: [0.6, 0.6, 0.6],
                specular: [0.0; 3],
                shininess: 1.0,
                mirror: 0.3,
            },
        ],
        lights: vec![
            Light::Directional {
                direction: DVec3::new(-0.4, -1.0, -0.3),
                color: [1.0, 0.95, 0.9],
                intensity: 2.5,
            },
            Light::Point {
                position: DVec3::new(-2.0, 3.0, 2.0),
                color: [0.4, 0.5, 1.0],
                intensity: 6.0,
            },
        ],
        ambient: [0.08; 3],
        background: [0.1, 0.12, 0.15],
        max_depth: 2,
    };
    (world, camera)
}

/// A pinhole camera (40° field of view) at a seeded random direction from `mesh`'s centre,
/// `distance` times its box's diagonal away, looking at the centre.
pub fn camera_around(
    mesh: &HalfEdgeMesh,
    seed: u64,
    distance: f64,
    width: u32,
    height: u32,
) -> Camera {
    let (lo, hi) = mesh.bounding_box().unwrap();
    let (c, d) = ((lo + hi) / 2.0, (hi - lo).length());
    let mut rng = subtrace_fixtures::Rng::new(seed);
    let dir = DVec3::new(
        rng.range(-1.0, 1.0),
        rng.range(-1.0, 1.0),
        rng.range(-1.0, 1.0),
    )
    .normalize_or(DVec3::Z);
    let up = if dir.cross(DVec3::Y).length() > 0.1 {
        DVec3::Y
    } else {
        DVec3::X
    };
    let projection = Projection::Pinhole { fov_y_deg: 40.0 };
    Camera::new(c + distance * d * dir, c, up, projection, width, height).unwrap()
}
