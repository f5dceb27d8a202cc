//! Four triangles in one record, laid out for the watertight test on all four at once:
//! the BVH's leaves. The test is [`PreparedRay::intersect`]'s, lane by lane, with the same
//! operations in the same order, so every lane's answer is bit-identical to the scalar
//! test's; the lanes are glam's [`Vec4`]s (SSE2 on x86-64, NEON on AArch64), so the four
//! triangles cost about what one does.

use glam::{BVec4A, Vec3, Vec4};

use crate::triangle::{PreparedRay, TriangleHit};

/// Triangles per block.
pub(crate) const LANES: usize = 4;

/// Up to [`LANES`] triangles: corner, axis, and the four lanes' values side by side. Lanes
/// past the block's own triangles repeat its last one, so they can only give the same
/// answer again.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(16))]
pub(crate) struct TriangleBlock {
    v: [[Vec4; 3]; 3],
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

/// A ray's values splatted across the lanes: its origin along the sheared frame's axes
/// (`kx`, `ky`, `kz`) and its shear `sx`, `sy`, `sz`. Made once per ray.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LaneRay {
    origin: [Vec4; 3],
    shear: [Vec4; 3],
}

impl LaneRay {
    /// The splats of `r`.
    #[inline]
    pub(crate) fn new(r: &PreparedRay) -> Self {
        let o = r.origin.to_array();
        Self {
            origin: [r.kx, r.ky, r.kz].map(|k| Vec4::splat(o[k])),
            shear: [r.sx, r.sy, r.sz].map(Vec4::splat),
        }
    }
}

/// A ray against every lane: the edge functions, `1 / det`, the distance, and two masks:
/// the lanes hit at some distance (inside, `det ≠ 0`), and those with an edge function
/// exactly zero, which the scalar test recomputes in f64.
struct Lanes {
    v: Vec4,
    w: Vec4,
    inv: Vec4,
    t: Vec4,
    inside: BVec4A,
    exact: BVec4A,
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
        let lane = |lane: usize| tris[lane.min(tris.len() - 1)];
        Self {
            v: std::array::from_fn(|k| {
                std::array::from_fn(|axis| {
                    Vec4::from_array([0, 1, 2, 3].map(|i| lane(i).0[k][axis]))
                })
            }),
            id: [0, 1, 2, 3].map(|i| lane(i).1),
        }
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

    /// Corner `k` of every lane relative to the ray's origin, sheared and scaled: x, y, z.
    #[inline(always)]
    fn sheared(&self, r: &PreparedRay, l: &LaneRay, k: usize) -> [Vec4; 3] {
        let ax = self.v[k][r.kx] - l.origin[0];
        let ay = self.v[k][r.ky] - l.origin[1];
        let az = self.v[k][r.kz] - l.origin[2];
        [ax - l.shear[0] * az, ay - l.shear[1] * az, l.shear[2] * az]
    }

    /// Every lane as [`PreparedRay::intersect`] computes it, up to the range of `t`.
    #[inline(always)]
    fn lanes(&self, r: &PreparedRay, l: &LaneRay) -> Lanes {
        let [ax, ay, az] = self.sheared(r, l, 0);
        let [bx, by, bz] = self.sheared(r, l, 1);
        let [cx, cy, cz] = self.sheared(r, l, 2);
        let u = cx * by - cy * bx;
        let v = ax * cy - ay * cx;
        let w = bx * ay - by * ax;
        let t_scaled = u * az + v * bz + w * cz;
        let zero = Vec4::ZERO;
        let outside = (u.cmplt(zero) | v.cmplt(zero) | w.cmplt(zero))
            & (u.cmpgt(zero) | v.cmpgt(zero) | w.cmpgt(zero));
        let det = u + v + w;
        let inv = Vec4::ONE / det;
        Lanes {
            v,
            w,
            inv,
            t: t_scaled * inv,
            inside: !outside & det.cmpne(zero),
            exact: u.cmpeq(zero) | v.cmpeq(zero) | w.cmpeq(zero),
        }
    }

    /// Offers every lane's hit with `t > t_min` to `nearest`.
    #[inline(always)]
    pub(crate) fn nearest(&self, r: &PreparedRay, l: &LaneRay, t_min: f32, nearest: &mut Nearest) {
        let s = self.lanes(r, l);
        let within = s.t.cmpgt(Vec4::splat(t_min)) & s.t.cmple(Vec4::splat(nearest.t));
        let exact = s.exact.bitmask();
        let mut m = (s.inside & within).bitmask() & !exact;
        if m | exact == 0 {
            return;
        }
        // An edge function exactly zero: the scalar test recomputes the lane in f64.
        let mut e = exact;
        while e != 0 {
            let i = e.trailing_zeros() as usize;
            e &= e - 1;
            let [a, b, c] = self.corners(i);
            if let Some(h) = r.intersect(a, b, c, t_min, f32::INFINITY) {
                nearest.offer(self.id[i], h);
            }
        }
        let (t, u, v) = (s.t, s.v * s.inv, s.w * s.inv);
        while m != 0 {
            let i = m.trailing_zeros() as usize;
            m &= m - 1;
            nearest.offer(
                self.id[i],
                TriangleHit {
                    t: t[i],
                    u: u[i],
                    v: v[i],
                },
            );
        }
    }

    /// Whether any lane is hit with `t` in `(t_min, t_max)`.
    #[inline]
    pub(crate) fn any(&self, r: &PreparedRay, l: &LaneRay, t_min: f32, t_max: f32) -> bool {
        let s = self.lanes(r, l);
        let within = s.t.cmpgt(Vec4::splat(t_min)) & s.t.cmplt(Vec4::splat(t_max));
        let exact = s.exact.bitmask();
        if (s.inside & within).bitmask() & !exact != 0 {
            return true;
        }
        let mut m = exact;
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
            let l = LaneRay::new(&r);
            block.nearest(&r, &l, 0.0, &mut got);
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
            assert_eq!(block.any(&r, &l, 0.0, t_max), any, "case {case}");
            hits += usize::from(any);
        }
        assert!(hits > 3000, "{hits} of 20000 cases hit");
    }
}
