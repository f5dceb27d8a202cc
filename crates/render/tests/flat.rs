//! Axis-aligned flat geometry and rays along the axes, with negative zeros: the cases a
//! floor plane and a camera looking straight down produce.

use glam::Vec3;
use subtrace_render::Bvh;

#[test]
fn flat_axis_aligned_triangles_are_found_by_axis_rays_with_negative_zeros() {
    let p = [Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::new(1.0, 1.0, 0.0)];
    let bvh = Bvh::new(&p, &[[0, 1, 2], [1, 3, 2]]);
    for (o, d, tri) in [
        (Vec3::new(0.8, 0.7, 1.0), -Vec3::Z, 1),
        (Vec3::new(0.2, 0.1, 1.0), -Vec3::Z, 0),
        (Vec3::new(0.8, 0.7, -1.0), Vec3::Z, 1),
        (Vec3::new(0.2, 0.1, 1.0), Vec3::new(-0.0, 0.0, -1.0), 0),
    ] {
        let h = bvh
            .closest_hit(o, d, 0.0, f32::INFINITY)
            .unwrap_or_else(|| panic!("{o} {d} missed"));
        assert_eq!(h.triangle, tri);
        assert!((h.at.t - 1.0).abs() < 1e-6);
        assert!(bvh.any_hit(o, d, 0.0, 2.0) && !bvh.any_hit(o, d, 0.0, 0.5));
    }
    assert!(
        bvh.closest_hit(Vec3::new(2.0, 0.5, 1.0), -Vec3::Z, 0.0, f32::INFINITY)
            .is_none()
    );
    assert!(
        Bvh::new(&p, &[])
            .closest_hit(Vec3::ZERO, Vec3::X, 0.0, 1.0)
            .is_none()
    );
}
