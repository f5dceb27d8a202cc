//! Adaptive refinement of random meshes under random cameras: the hierarchy validates and
//! the tessellation of a closed mesh is watertight.
#![no_main]
use glam::DVec3;
use libfuzzer_sys::fuzz_target;
use subtrace_fixtures as fx;
use subtrace_render::{Camera, Projection};
use subtrace_subdiv::{AdaptiveOptions, AdaptiveRefiner, Creases, Scheme};

fuzz_target!(|data: &[u8]| {
    if data.len() < 12 {
        return;
    }
    let seed = u64::from_le_bytes(data[..8].try_into().unwrap());
    let soup = match data[8] % 5 {
        0 => fx::perturbed(fx::icosphere(u32::from(data[9] % 2)), seed, 0.2),
        1 => fx::perturbed(fx::torus(3 + u32::from(data[9] % 5), 3 + u32::from(data[10] % 4)), seed, 0.1),
        2 => fx::delaunay_disc(5 + usize::from(data[9] % 30), seed),
        3 => fx::perturbed(fx::cube(), seed, 0.3),
        _ => fx::perturbed(fx::grid(1 + u32::from(data[9] % 4), 1 + u32::from(data[10] % 4)), seed, 0.2),
    };
    let Ok((mesh, _)) = subtrace_mesh::HalfEdgeMesh::build(&soup.positions, &soup.triangles, &Default::default()) else {
        return;
    };
    let mut rng = fx::Rng::new(seed ^ 0x5eed);
    let eye = DVec3::new(rng.range(-4.0, 4.0), rng.range(-4.0, 4.0), rng.range(-4.0, 4.0));
    let target = DVec3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0));
    if (target - eye).length() < 1e-3 || (target - eye).normalize().cross(DVec3::Y).length() < 1e-3 {
        return;
    }
    let projection = Projection::Pinhole { fov_y_deg: rng.range(10.0, 120.0) };
    let Ok(view) = Camera::new(eye, target, DVec3::Y, projection, 16 + u32::from(data[11] % 48), 16 + u32::from(data[11] % 32)) else {
        return;
    };
    let scheme = if data[10] % 2 == 0 { Scheme::Loop } else { Scheme::Butterfly };
    let creases = if data[9] % 3 == 0 { Creases::by_dihedral_angle(&mesh, 30.0) } else { Creases::none() };
    let options = AdaptiveOptions { max_level: 5, max_triangles: 30_000, cull_back_facing: data[11] % 2 == 0, ..Default::default() };
    let mut r = AdaptiveRefiner::new(&mesh, scheme, &creases, options);
    r.refine(&&view);
    r.hierarchy().validate().expect("the hierarchy validates");
    let t = r.tessellate();
    if mesh.is_closed() {
        assert_eq!(t.edge_defects(), (0, 0), "watertight");
    }
});
