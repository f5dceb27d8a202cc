//! The BVH's wide node: the boxes of up to [`WIDTH`] children side by side (structure of
//! arrays), and the ray's slab test against all of them at once, conservative in f32.

use glam::Vec3;

/// Children per node.
pub(crate) const WIDTH: usize = 8;

/// A child reference with this bit set is a leaf: the rest is a [`TriangleBlock`] index.
/// Otherwise it is a node index.
///
/// [`TriangleBlock`]: crate::triangle_block::TriangleBlock
pub(crate) const LEAF: u32 = 1 << 31;

/// The reference of a lane with no child (its box is empty, so no ray enters it).
pub(crate) const EMPTY: u32 = u32::MAX;

/// `1 + 2γ₃` with `γ₃ = 3ε / (1 − 3ε)`, ε = 2⁻²⁴: scaling a box's exit distance by it makes
/// the f32 slab test conservative (Pharr, Jakob, Humphreys, *pbrt*, 4th ed., §6.8.2), so a
/// box is never missed where the exact test would enter it. Without it, a ray grazing a
/// triangle's corner could skip the box that the watertight test would have hit.
const EXIT_SCALE: f32 = 1.0 + 2.0 * (3.0 * f32::EPSILON / 2.0) / (1.0 - 3.0 * f32::EPSILON / 2.0);

/// How far past the ray's `t_max` a box may begin and still be entered: `1 + 2⁻¹⁸`. The
/// watertight test's distance of a hit on a box's face (a triangle's corner, say) and the
/// slab test's distance to that face round differently; without the slack, a triangle hit
/// at exactly the best distance so far could sit in a box whose entry rounds just past it,
/// and the tie between the two would be settled by the order of the tree.
const REACH: f32 = 1.0 + 1.0 / (1 << 18) as f32;

/// Whether a child entered at `entry` may hold a hit at or before `t_max`.
#[inline(always)]
pub(crate) fn within_reach(entry: f32, t_max: f32) -> bool {
    entry <= t_max * REACH
}

/// An inner node: the children's boxes and references.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
pub(crate) struct WideNode {
    /// `[min x, min y, min z, max x, max y, max z][child]`.
    bounds: [[f32; WIDTH]; 6],
    /// Each child: a node index, `LEAF | block`, or [`EMPTY`].
    pub(crate) child: [u32; WIDTH],
    /// For each ray octant ([`RayBoxes::octant`]), the children nearest first by their
    /// centres along the octant's diagonal: the `j`-th is lane `(order >> 3j) & 7`.
    order: [u32; 8],
}

impl Default for WideNode {
    fn default() -> Self {
        Self {
            bounds: [
                [f32::INFINITY; WIDTH],
                [f32::INFINITY; WIDTH],
                [f32::INFINITY; WIDTH],
                [f32::NEG_INFINITY; WIDTH],
                [f32::NEG_INFINITY; WIDTH],
                [f32::NEG_INFINITY; WIDTH],
            ],
            child: [EMPTY; WIDTH],
            order: [0; 8],
        }
    }
}

impl WideNode {
    /// Sets child `lane` to `child` with box `lo..hi`.
    pub(crate) fn set(&mut self, lane: usize, child: u32, lo: Vec3, hi: Vec3) {
        for axis in 0..3 {
            self.bounds[axis][lane] = lo[axis];
            self.bounds[3 + axis][lane] = hi[axis];
        }
        self.child[lane] = child;
    }

    /// The box of child `lane`.
    #[cfg(test)]
    pub(crate) fn lane_box(&self, lane: usize) -> (Vec3, Vec3) {
        let row = |r: usize| {
            Vec3::new(
                self.bounds[r][lane],
                self.bounds[r + 1][lane],
                self.bounds[r + 2][lane],
            )
        };
        (row(0), row(3))
    }

    /// Fills the children's order for every octant, once all children are set.
    pub(crate) fn order_children(&mut self) {
        // The centre (times two) of every child; empty lanes sort last.
        let centre: [[f32; 3]; WIDTH] = std::array::from_fn(|lane| {
            std::array::from_fn(|axis| self.bounds[axis][lane] + self.bounds[3 + axis][lane])
        });
        for octant in 0..8 {
            let key = |lane: usize| {
                if self.child[lane] == EMPTY {
                    return f32::INFINITY;
                }
                let c = centre[lane];
                let s = |axis: usize| if octant >> axis & 1 == 0 { 1.0 } else { -1.0 };
                s(0) * c[0] + s(1) * c[1] + s(2) * c[2]
            };
            let mut lanes: [(f32, usize); WIDTH] = std::array::from_fn(|i| (key(i), i));
            lanes.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            self.order[octant] = lanes
                .iter()
                .enumerate()
                .map(|(j, &(_, lane))| (lane as u32) << (3 * j))
                .sum();
        }
    }

    /// Lane of the `j`-th child, nearest first, for rays of `octant`.
    #[inline(always)]
    pub(crate) fn nth(&self, octant: usize, j: usize) -> usize {
        (self.order[octant] >> (3 * j) & 7) as usize
    }

    /// The children whose boxes the ray enters after `t_min` and within reach of `t_max`
    /// (see [`REACH`]): a bit mask, and each child's entry distance.
    #[inline(always)]
    pub(crate) fn enter(&self, r: &RayBoxes, t_min: f32, t_max: f32) -> (u32, [f32; WIDTH]) {
        let ([nx, ny, nz], [fx, fy, fz]) = (r.near, r.far);
        let (bx0, by0, bz0) = (&self.bounds[nx], &self.bounds[ny], &self.bounds[nz]);
        let (bx1, by1, bz1) = (&self.bounds[fx], &self.bounds[fy], &self.bounds[fz]);
        let mut entry = [0.0f32; WIDTH];
        let mut mask = 0u32;
        for i in 0..WIDTH {
            let x0 = (bx0[i] - r.origin[0]) * r.inv[0];
            let y0 = (by0[i] - r.origin[1]) * r.inv[1];
            let z0 = (bz0[i] - r.origin[2]) * r.inv[2];
            let x1 = (bx1[i] - r.origin[0]) * r.inv[0];
            let y1 = (by1[i] - r.origin[1]) * r.inv[1];
            let z1 = (bz1[i] - r.origin[2]) * r.inv[2];
            // A NaN (`0 · ∞`: the ray runs in a slab's plane) is ignored, as if inside
            // the slab: `max` and `min` take their second argument when the first is NaN.
            let t0 = max(x0, max(y0, max(z0, t_min)));
            let t1 = min(
                min(x1, min(y1, min(z1, f32::INFINITY))) * EXIT_SCALE,
                t_max * REACH,
            );
            entry[i] = t0;
            mask |= u32::from(t0 <= t1) << i;
        }
        (mask, entry)
    }
}

/// `a` if greater, else `b` (also when either is NaN: x86's `maxps`).
#[inline(always)]
fn max(a: f32, b: f32) -> f32 {
    if a > b { a } else { b }
}

/// `a` if less, else `b` (also when either is NaN: x86's `minps`).
#[inline(always)]
fn min(a: f32, b: f32) -> f32 {
    if a < b { a } else { b }
}

/// A ray prepared for slab tests: its origin, the inverse of its direction, and for each
/// axis the rows of the planes it enters and leaves a box through.
#[derive(Clone, Copy, Debug)]
pub(crate) struct RayBoxes {
    origin: [f32; 3],
    inv: [f32; 3],
    near: [usize; 3],
    far: [usize; 3],
    /// The direction's octant: bit `a` set where its component on axis `a` is negative.
    pub(crate) octant: usize,
}

impl RayBoxes {
    /// Prepares `origin + t·dir`.
    pub(crate) fn new(origin: Vec3, dir: Vec3) -> Self {
        // A zero component gives an infinite inverse of its sign: the slab is then all or
        // nothing, or NaN on its plane, which `enter` reads as inside.
        let inv = dir.to_array().map(|d| 1.0 / d);
        let near = [0, 1, 2].map(|axis| if inv[axis] >= 0.0 { axis } else { axis + 3 });
        Self {
            origin: origin.to_array(),
            inv,
            near,
            far: near.map(|row| (row + 3) % 6),
            octant: (0..3)
                .map(|axis| usize::from(inv[axis] < 0.0) << axis)
                .sum(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn children_are_ordered_nearest_first_for_every_octant() {
        let mut n = WideNode::default();
        // Five unit boxes along the diagonal, set in a scrambled order; three lanes empty.
        for (lane, k) in [3, 0, 4, 1, 2].into_iter().enumerate() {
            let lo = Vec3::splat(k as f32 * 2.0);
            n.set(lane, 10 + k, lo, lo + Vec3::ONE);
        }
        n.order_children();
        for octant in 0..8 {
            let lanes: Vec<usize> = (0..WIDTH).map(|j| n.nth(octant, j)).collect();
            let mut sorted = lanes.clone();
            sorted.sort();
            assert_eq!(sorted, (0..WIDTH).collect::<Vec<_>>(), "a permutation");
            let got: Vec<u32> = lanes[..5].iter().map(|&l| n.child[l]).collect();
            match octant {
                0 => assert_eq!(got, [10, 11, 12, 13, 14]),
                7 => assert_eq!(got, [14, 13, 12, 11, 10]),
                _ => {}
            }
            assert!(
                lanes[5..].iter().all(|&l| n.child[l] == EMPTY),
                "empty lanes last"
            );
        }
    }

    #[test]
    fn enters_the_boxes_a_ray_crosses_and_no_others() {
        let mut n = WideNode::default();
        n.set(0, 7, Vec3::new(-1.0, -1.0, 2.0), Vec3::new(1.0, 1.0, 3.0));
        n.set(1, 8, Vec3::new(5.0, 5.0, 2.0), Vec3::new(6.0, 6.0, 3.0));
        n.set(2, 9, Vec3::new(-1.0, -1.0, -3.0), Vec3::new(1.0, 1.0, -2.0));
        // Along +z from the origin: box 0 at t = 2, not box 1 (aside), box 2 (behind).
        let r = RayBoxes::new(Vec3::ZERO, Vec3::Z);
        let (mask, entry) = n.enter(&r, 0.0, f32::INFINITY);
        assert_eq!(mask, 0b0001);
        assert_eq!(entry[0], 2.0);
        // Along −z with a negative zero in x: box 2.
        let r = RayBoxes::new(Vec3::ZERO, Vec3::new(-0.0, 0.0, -1.0));
        assert_eq!(n.enter(&r, 0.0, f32::INFINITY).0, 0b0100);
        // t_max before the box: nothing.
        let r = RayBoxes::new(Vec3::ZERO, Vec3::Z);
        assert_eq!(n.enter(&r, 0.0, 1.5).0, 0);
        // A ray in a box's face plane, along the face: entered (flat boxes too), on
        // either face.
        let mut f = WideNode::default();
        f.set(0, 1, Vec3::new(0.0, 0.0, 1.0), Vec3::new(1.0, 1.0, 1.0));
        f.set(1, 2, Vec3::new(0.0, 0.0, 1.0), Vec3::new(1.0, 1.0, 2.0));
        for z in [1.0, 2.0] {
            let r = RayBoxes::new(Vec3::new(0.5, -1.0, z), Vec3::Y);
            let want = if z == 1.0 { 0b0011 } else { 0b0010 };
            assert_eq!(f.enter(&r, 0.0, f32::INFINITY).0, want, "z = {z}");
        }
        // Touching a box's corner exactly, obliquely: entered.
        let r = RayBoxes::new(Vec3::new(-1.0, -1.0, 0.0), Vec3::new(1.1, 1.3, 1.7));
        let mut c = WideNode::default();
        let corner = Vec3::new(-1.0, -1.0, 0.0) + 2.0 * Vec3::new(1.1, 1.3, 1.7);
        c.set(0, 1, corner, corner + Vec3::ONE);
        c.set(1, 2, corner - Vec3::ONE, corner);
        assert_eq!(c.enter(&r, 0.0, f32::INFINITY).0, 0b0011);
    }
}
