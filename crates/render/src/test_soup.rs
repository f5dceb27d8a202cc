//! A seeded soup of small triangles in the unit cube, and rays through it, for the BVH's
//! tests (its build and its queries).

use glam::Vec3;

/// Positions, triangles over them, and rays `(origin, direction)`.
pub(crate) type Soup = (Vec<Vec3>, Vec<[u32; 3]>, Vec<(Vec3, Vec3)>);

/// `n` triangles of size about 0.05 at random places in the unit cube, each with its own
/// three corners, and 3000 rays from around the cube through it.
pub(crate) fn soup(n: usize) -> Soup {
    let mut s = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 40) as f32 / (1u64 << 24) as f32
    };
    let mut p = Vec::new();
    for _ in 0..n {
        let c = Vec3::new(next(), next(), next());
        for _ in 0..3 {
            p.push(c + 0.05 * Vec3::new(next() - 0.5, next() - 0.5, next() - 0.5));
        }
    }
    let t = (0..n as u32)
        .map(|k| [3 * k, 3 * k + 1, 3 * k + 2])
        .collect();
    let rays = (0..3000)
        .map(|_| {
            let o = Vec3::new(next(), next(), next()) * 3.0 - Vec3::ONE;
            (o, Vec3::new(next(), next(), next()) - o)
        })
        .collect();
    (p, t, rays)
}
