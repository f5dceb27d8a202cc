//! Shading normals at a crease: a triangle's corners name their side's normal through
//! `RenderMesh::normal_indices`, so a hit beside the crease is shaded with its own side's
//! normal, not the average the shared vertices carry.

use glam::{DVec3, Vec3};
use subtrace_render::{RenderMesh, TracedWorld, World};

/// Two triangles folded 90° along the edge from (0, 0, 0) to (0, 1, 0): one in the plane
/// z = 0 (x > 0), one in the plane x = 0 (z > 0), both facing out of the fold's convex side.
fn fold(sided: bool) -> TracedWorld {
    let positions = vec![
        Vec3::ZERO,
        Vec3::Y,
        Vec3::new(1.0, 0.0, 0.0),
        Vec3::new(0.0, 0.0, 1.0),
    ];
    let average = Vec3::new(-1.0, 0.0, -1.0).normalize();
    let mut mesh = RenderMesh {
        positions,
        // The edge's vertices carry the average; the outer ones their face's normal.
        normals: vec![average, average, -Vec3::Z, -Vec3::X, -Vec3::Z, -Vec3::X],
        triangles: vec![[0, 2, 1], [0, 1, 3]],
        ..RenderMesh::default()
    };
    if sided {
        // Normals 4 and 5: the two sides' normals at the edge's vertices.
        mesh.normal_indices = vec![[4, 2, 4], [5, 5, 3]];
    } else {
        mesh.normals.truncate(4);
    }
    TracedWorld::new(World {
        meshes: vec![mesh],
        ..World::default()
    })
}

#[test]
fn each_side_of_a_crease_is_shaded_with_its_own_normal() {
    for sided in [false, true] {
        let w = fold(sided);
        // Straight at each face, a hundredth of a unit from the shared edge.
        for (origin, dir, face) in [
            (DVec3::new(0.01, 0.5, -1.0), Vec3::Z, -Vec3::Z),
            (DVec3::new(-1.0, 0.5, 0.01), Vec3::X, -Vec3::X),
        ] {
            let o = w.to_local(origin);
            let hit = w
                .intersect(o, dir, 0.0, f32::INFINITY)
                .expect("the fold is hit");
            let off = hit.normal.angle_between(face);
            if sided {
                assert!(off < 1e-4, "sided: {off} rad off the face");
            } else {
                // The shared vertices' average shows beside the edge.
                assert!(off > 0.7, "shared: {off} rad off the face");
            }
        }
    }
}
