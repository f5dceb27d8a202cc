//! The watertight ray/triangle test of Woop, Benthin and Wald (2013), with barycentrics.
//!
//! The ray is sheared and scaled so that it runs along +z from the origin; the triangle's
//! vertices are transformed the same way and the test becomes a 2D edge-function test whose
//! results are consistent for the two triangles that share an edge, so no ray passes
//! between them. Edge functions that come out exactly zero in f32 are recomputed in f64, as
//! the paper prescribes.

use glam::{Vec3, Vec4};

/// A ray prepared for the watertight test: the permutation and shear of its direction.
#[derive(Clone, Copy, Debug)]
pub struct PreparedRay {
    /// Origin.
    pub origin: Vec3,
    /// Direction (not necessarily unit).
    pub dir: Vec3,
    pub(crate) kx: usize,
    pub(crate) ky: usize,
    pub(crate) kz: usize,
    pub(crate) sx: f32,
    pub(crate) sy: f32,
    pub(crate) sz: f32,
}

/// Where a ray hits a triangle: `p = (1 − u − v) v0 + u v1 + v v2`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriangleHit {
    /// Ray parameter.
    pub t: f32,
    /// Barycentric weight of `v1`.
    pub u: f32,
    /// Barycentric weight of `v2`.
    pub v: f32,
}

impl PreparedRay {
    /// Prepares `origin + t·dir`.
    #[inline]
    pub fn new(origin: Vec3, dir: Vec3) -> Self {
        let d = dir.to_array();
        let a = dir.abs();
        let kz = if a.x >= a.y && a.x >= a.z {
            0
        } else if a.y >= a.z {
            1
        } else {
            2
        };
        let mut kx = if kz == 2 { 0 } else { kz + 1 };
        let mut ky = if kx == 2 { 0 } else { kx + 1 };
        if d[kz] < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        // The three divisions at once: each lane is the same IEEE division as on its own.
        let s = Vec4::new(d[kx], d[ky], 1.0, 1.0) / Vec4::splat(d[kz]);
        Self {
            origin,
            dir,
            kx,
            ky,
            kz,
            sx: s.x,
            sy: s.y,
            sz: s.z,
        }
    }

    /// The hit with triangle `(v0, v1, v2)` in `(t_min, t_max)`, either side.
    #[inline]
    pub fn intersect(
        &self,
        v0: Vec3,
        v1: Vec3,
        v2: Vec3,
        t_min: f32,
        t_max: f32,
    ) -> Option<TriangleHit> {
        let (kx, ky, kz) = (self.kx, self.ky, self.kz);
        let a = v0 - self.origin;
        let b = v1 - self.origin;
        let c = v2 - self.origin;
        let ax = a[kx] - self.sx * a[kz];
        let ay = a[ky] - self.sy * a[kz];
        let bx = b[kx] - self.sx * b[kz];
        let by = b[ky] - self.sy * b[kz];
        let cx = c[kx] - self.sx * c[kz];
        let cy = c[ky] - self.sy * c[kz];
        let mut u = cx * by - cy * bx;
        let mut v = ax * cy - ay * cx;
        let mut w = bx * ay - by * ax;
        if u == 0.0 || v == 0.0 || w == 0.0 {
            let (ax, ay, bx, by, cx, cy) = (
                f64::from(ax),
                f64::from(ay),
                f64::from(bx),
                f64::from(by),
                f64::from(cx),
                f64::from(cy),
            );
            u = (cx * by - cy * bx) as f32;
            v = (ax * cy - ay * cx) as f32;
            w = (bx * ay - by * ax) as f32;
        }
        if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
            return None;
        }
        let det = u + v + w;
        if det == 0.0 {
            return None;
        }
        let az = self.sz * a[kz];
        let bz = self.sz * b[kz];
        let cz = self.sz * c[kz];
        let t_scaled = u * az + v * bz + w * cz;
        let inv = 1.0 / det;
        let t = t_scaled * inv;
        if !(t > t_min && t < t_max) {
            return None;
        }
        Some(TriangleHit {
            t,
            u: v * inv,
            v: w * inv,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hits_inside_misses_outside_with_barycentrics() {
        let (a, b, c) = (Vec3::ZERO, Vec3::X, Vec3::Y);
        let r = PreparedRay::new(Vec3::new(0.25, 0.5, 1.0), Vec3::new(0.0, 0.0, -1.0));
        let h = r.intersect(a, b, c, 0.0, f32::INFINITY).unwrap();
        assert!((h.t - 1.0).abs() < 1e-6 && (h.u - 0.25).abs() < 1e-6 && (h.v - 0.5).abs() < 1e-6);
        // From behind too.
        let back = PreparedRay::new(Vec3::new(0.25, 0.5, -1.0), Vec3::Z);
        assert!(back.intersect(a, b, c, 0.0, f32::INFINITY).is_some());
        let miss = PreparedRay::new(Vec3::new(0.75, 0.75, 1.0), Vec3::new(0.0, 0.0, -1.0));
        assert!(miss.intersect(a, b, c, 0.0, f32::INFINITY).is_none());
        assert!(r.intersect(a, b, c, 0.0, 0.5).is_none(), "beyond t_max");
    }

    /// `x` and the `n` f32 values either side of it.
    fn ulps_around(x: f32, n: u32) -> Vec<f32> {
        let (mut lo, mut hi) = (x, x);
        let mut out = vec![x];
        for _ in 0..n {
            lo = lo.next_down();
            hi = hi.next_up();
            out.extend([lo, hi]);
        }
        out
    }

    /// The hits of ray `r` on `tris`: none may be missing where the union is hit, and every
    /// hit of the same ray must be at the same distance (to rounding).
    fn hits(r: &PreparedRay, tris: &[[Vec3; 3]]) -> Vec<f32> {
        tris.iter()
            .filter_map(|[a, b, c]| r.intersect(*a, *b, *c, 0.0, f32::INFINITY))
            .map(|h| h.t)
            .collect()
    }

    fn assert_one_or_both_at_the_same_t(r: &PreparedRay, tris: &[[Vec3; 3]], what: &str) {
        let t = hits(r, tris);
        assert!(!t.is_empty(), "{what}: the ray escaped ({r:?})");
        let (lo, hi) = t.iter().fold((f32::INFINITY, 0.0f32), |(lo, hi), &t| {
            (lo.min(t), hi.max(t))
        });
        assert!(hi - lo <= 4.0 * f32::EPSILON * hi, "{what}: hits at {t:?}");
    }

    #[test]
    fn a_ray_through_a_shared_edge_hits_one_or_both_at_the_same_t_never_neither() {
        // Two triangles sharing the diagonal (0,0)-(1,1) of the unit square, folded a little
        // so they are not coplanar; rays aimed exactly at points of the diagonal and a few
        // ULPs either side of it, straight down and obliquely.
        let (p0, p1, p2, p3) = (
            Vec3::ZERO,
            Vec3::new(1.0, 0.0, 0.1),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(0.0, 1.0, -0.05),
        );
        let tris = [[p0, p1, p2], [p0, p2, p3]];
        let mut rays = 0;
        for i in 1..200 {
            let s = i as f32 / 200.0;
            for x in ulps_around(s, 3) {
                for y in ulps_around(s, 3) {
                    // On the edge: z = 0 there (both triangles contain it).
                    let on = Vec3::new(x, y, 0.0);
                    let down = PreparedRay::new(on + Vec3::Z * 2.0, -Vec3::Z);
                    assert_one_or_both_at_the_same_t(&down, &tris, "straight down");
                    for origin in [Vec3::new(-0.7, 2.1, 3.0), Vec3::new(1.9, -0.4, -2.5)] {
                        let r = PreparedRay::new(origin, on - origin);
                        assert_one_or_both_at_the_same_t(&r, &tris, "oblique");
                    }
                    rays += 3;
                }
            }
        }
        assert!(rays > 25_000);
    }

    #[test]
    fn a_ray_through_a_shared_vertex_hits_one_of_its_triangles_never_none() {
        // Six triangles around an interior vertex, not at the origin and not coplanar; rays
        // aimed exactly at the vertex and a few ULPs around it.
        let c = Vec3::new(0.1, -0.2, 0.05);
        let ring: Vec<Vec3> = (0..6)
            .map(|k| {
                let a = std::f32::consts::TAU * k as f32 / 6.0 + 0.3;
                c + Vec3::new(a.cos(), a.sin(), 0.2 * (k % 2) as f32 - 0.1)
            })
            .collect();
        let tris: Vec<[Vec3; 3]> = (0..6).map(|k| [c, ring[k], ring[(k + 1) % 6]]).collect();
        for x in ulps_around(c.x, 4) {
            for y in ulps_around(c.y, 4) {
                let at = Vec3::new(x, y, c.z);
                for origin in [
                    at + Vec3::Z,
                    Vec3::new(0.9, 1.3, 2.0),
                    Vec3::new(-1.1, 0.4, -1.7),
                    Vec3::new(0.1, -0.2, 3.0),
                ] {
                    let r = PreparedRay::new(origin, at - origin);
                    assert_one_or_both_at_the_same_t(&r, &tris, "at the vertex");
                }
            }
        }
    }
}
