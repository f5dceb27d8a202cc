//! Four triangles in one record, laid out for the watertight test on all four at once:
//! the BVH's leaves. The test is [`PreparedRay::intersect`]'s, lane by lane, with the same
//! operations in the same order, so every lane's answer is bit-identical to the scalar
//! test's; the compiler runs the lanes in SIMD registers.

use glam::Vec3;

use crate::triangle::{PreparedRay, TriangleHit};

/// Triangles per block.
pub(crate) const LANES: usize = 4;

/// Up to [`LANES`] triangles: corner, axis, lane. Lanes past the block's own triangles
/// repeat its last one, so they can only give the same answer again.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(16))]
pub(crate) struct TriangleBlock {
    v: [[[f32; LANES]; 3]; 3],
    /// Each lane's triangle: its index in the list the BVH was built from.
    id: [u32; LANES],
}

/// The nearest hit found so far, ordered by `(t, triangle)`: a triangle hit at the same
/// distance as the best one replaces it only if its index is smaller, so the answer does
/// not depend on the order the BVH visits its leaves in.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Nearest {
    /// The distance to beat (the ray's `t_max` until something is hit).
    pub(crate) t: f32,
    /// The triangle; `0` until something is hit, so that nothing at `t_max` is taken.
    pub(crate) triangle: u32,
    /// The hit, if any.
    pub(crate) hit: Option<TriangleHit>,
}

impl Nearest {
    /// Nothing found yet on a ray that ends at `t_max` (exclusive).
    pub(crate) fn new(t_max: f32) -> Self {
        Self {
            t: t_max,
            triangle: 0,
            hit: None,
        }
    }

    #[inline]
    fn offer(&mut self, triangle: u32, h: TriangleHit) {
        if h.t < self.t || (h.t == self.t && triangle < self.triangle) {
            *self = Self {
                t: h.t,
                triangle,
                hit: Some(h),
            };
        }
    }
}

/// A corner of every lane in the ray's sheared frame: x, y, and z scaled.
type Sheared = ([f32; LANES], [f32; LANES], [f32; LANES]);

/// A ray against every lane: the edge functions, `1 / det`, the distance, and two masks
/// (bit `i` for lane `i`): the lanes hit at some distance (inside, `det ≠ 0`), and those
/// with an edge function exactly zero, which the scalar test recomputes in f64.
struct Lanes {
    v: [f32; LANES],
    w: [f32; LANES],
    inv: [f32; LANES],
    t: [f32; LANES],
    inside: u32,
    exact: u32,
}

impl TriangleBlock {
    /// The block of `tris` (one to [`LANES`] of them), each with its index.
    ///
    /// # Panics
    ///
    /// If `tris` is empty or longer than [`LANES`].
    pub(crate) fn new(tris: &[([Vec3; 3], u32)]) -> Self {
        assert!(
            !tris.is_empty() && tris.len() <= LANES,
            "1 to {LANES} triangles"
        );
        let mut b = Self {
            v: [[[0.0; LANES]; 3]; 3],
            id: [0; LANES],
        };
        for lane in 0..LANES {
            let (corners, id) = tris[lane.min(tris.len() - 1)];
            for (k, c) in corners.iter().enumerate() {
                for axis in 0..3 {
                    b.v[k][axis][lane] = c[axis];
                }
            }
            b.id[lane] = id;
        }
        b
    }

    /// Each lane's triangle (lanes past the block's own repeat its last).
    #[cfg(test)]
    pub(crate) fn ids(&self) -> &[u32; LANES] {
        &self.id
    }

    /// The corners of the triangle in `lane`.
    pub(crate) fn corners(&self, lane: usize) -> [Vec3; 3] {
        std::array::from_fn(|k| {
            Vec3::new(self.v[k][0][lane], self.v[k][1][lane], self.v[k][2][lane])
        })
    }

    /// Corner `k` of every lane relative to the ray's origin, sheared and scaled.
    #[inline(always)]
    fn sheared(&self, r: &PreparedRay, k: usize) -> Sheared {
        let (x, y, z) = (&self.v[k][r.kx], &self.v[k][r.ky], &self.v[k][r.kz]);
        let (ox, oy, oz) = (r.origin[r.kx], r.origin[r.ky], r.origin[r.kz]);
        let mut sx = [0.0; LANES];
        let mut sy = [0.0; LANES];
        let mut sz = [0.0; LANES];
        for i in 0..LANES {
            let (ax, ay, az) = (x[i] - ox, y[i] - oy, z[i] - oz);
            sx[i] = ax - r.sx * az;
            sy[i] = ay - r.sy * az;
            sz[i] = r.sz * az;
        }
        (sx, sy, sz)
    }

    /// Every lane as [`PreparedRay::intersect`] computes it, up to the range of `t`.
    #[inline(always)]
    fn lanes(&self, r: &PreparedRay) -> Lanes {
        let (ax, ay, az) = self.sheared(r, 0);
        let (bx, by, bz) = self.sheared(r, 1);
        let (cx, cy, cz) = self.sheared(r, 2);
        let mut l = Lanes {
            v: [0.0; LANES],
            w: [0.0; LANES],
            inv: [0.0; LANES],
            t: [0.0; LANES],
            inside: 0,
            exact: 0,
        };
        for i in 0..LANES {
            let u = cx[i] * by[i] - cy[i] * bx[i];
            let v = ax[i] * cy[i] - ay[i] * cx[i];
            let w = bx[i] * ay[i] - by[i] * ax[i];
            let t_scaled = u * az[i] + v * bz[i] + w * cz[i];
            // `|` and `&`, not `||` and `&&`: no branches, so the lanes run in SIMD.
            let outside = ((u < 0.0) | (v < 0.0) | (w < 0.0)) & ((u > 0.0) | (v > 0.0) | (w > 0.0));
            let det = u + v + w;
            l.v[i] = v;
            l.w[i] = w;
            l.inv[i] = 1.0 / det;
            l.t[i] = t_scaled * l.inv[i];
            l.inside |= u32::from(!outside & (det != 0.0)) << i;
            l.exact |= u32::from((u == 0.0) | (v == 0.0) | (w == 0.0)) << i;
        }
        l
    }

    /// Offers every lane's hit with `t > t_min` to `nearest`.
    #[inline]
    pub(crate) fn nearest(&self, r: &PreparedRay, t_min: f32, nearest: &mut Nearest) {
        let l = self.lanes(r);
        let mut within = 0u32;
        for i in 0..LANES {
            within |= u32::from((l.t[i] > t_min) & (l.t[i] <= nearest.t)) << i;
        }
        // An edge function exactly zero: the scalar test recomputes the lane in f64.
        let mut m = l.exact;
        while m != 0 {
            let i = m.trailing_zeros() as usize;
            m &= m - 1;
            let [a, b, c] = self.corners(i);
            if let Some(h) = r.intersect(a, b, c, t_min, f32::INFINITY) {
                nearest.offer(self.id[i], h);
            }
        }
        let mut m = l.inside & within & !l.exact;
        while m != 0 {
            let i = m.trailing_zeros() as usize;
            m &= m - 1;
            nearest.offer(
                self.id[i],
                TriangleHit {
                    t: l.t[i],
                    u: l.v[i] * l.inv[i],
                    v: l.w[i] * l.inv[i],
                },
            );
        }
    }

    /// Whether any lane is hit with `t` in `(t_min, t_max)`.
    #[inline]
    pub(crate) fn any(&self, r: &PreparedRay, t_min: f32, t_max: f32) -> bool {
        let l = self.lanes(r);
        let mut within = 0u32;
        for i in 0..LANES {
            within |= u32::from((l.t[i] > t_min) & (l.t[i] < t_max)) << i;
        }
        if l.inside & within & !l.exact != 0 {
            return true;
        }
        let mut m = l.exact;
        while m != 0 {
            let i = m.trailing_zeros() as usize;
            m &= m - 1;
            let [a, b, c] = self.corners(i);
            if r.intersect(a, b, c, t_min, t_max).is_some() {
                return true;
            }
        }
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every lane's answer equals the scalar test's, bit for bit, on random triangles and
    /// rays, including rays through shared corners (exact zeros) and degenerate triangles.
    #[test]
    fn every_lane_answers_as_the_scalar_test_does() {
        let mut s = 0x2545_f491_4f6c_dd1du64;
        let mut next = move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 40) as f32 / (1u64 << 24) as f32 * 2.0 - 1.0
        };
        let mut hits = 0;
        for case in 0..20_000 {
            let mut tris: Vec<([Vec3; 3], u32)> = (0..1 + case % LANES)
                .map(|k| {
                    let c = [(); 3].map(|_| Vec3::new(next(), next(), next()));
                    (c, (case * 7 + k) as u32 % 13)
                })
                .collect();
            if case % 5 == 0 {
                // A degenerate triangle (two equal corners).
                tris[0].0[1] = tris[0].0[0];
            }
            let block = TriangleBlock::new(&tris);
            let origin = Vec3::new(next(), next(), next()) * 3.0;
            // Aim at a corner now and then: an edge function comes out exactly zero.
            let target = if case % 3 == 0 {
                tris[tris.len() - 1].0[case % 3]
            } else {
                Vec3::new(next(), next(), next()) * 0.5
            };
            let r = PreparedRay::new(origin, target - origin);
            let t_max = if case % 4 == 0 { 0.7 } else { f32::INFINITY };
            let mut want = Nearest::new(t_max);
            let mut any = false;
            for &(c, id) in &tris {
                if let Some(h) = r.intersect(c[0], c[1], c[2], 0.0, t_max) {
                    want.offer(id, h);
                    any = true;
                }
            }
            let mut got = Nearest::new(t_max);
            block.nearest(&r, 0.0, &mut got);
            assert_eq!(
                (
                    got.t.to_bits(),
                    got.triangle,
                    got.hit.map(|h| (h.u.to_bits(), h.v.to_bits()))
                ),
                (
                    want.t.to_bits(),
                    want.triangle,
                    want.hit.map(|h| (h.u.to_bits(), h.v.to_bits()))
                ),
                "case {case}"
            );
            assert_eq!(block.any(&r, 0.0, t_max), any, "case {case}");
            hits += usize::from(any);
        }
        assert!(hits > 3000, "{hits} of 20000 cases hit");
    }
}
