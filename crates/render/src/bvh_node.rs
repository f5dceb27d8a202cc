//! The BVH's wide node: the boxes of up to [`WIDTH`] children side by side (structure of
//! arrays), and the ray's slab test against all of them at once, conservative in f32, in
//! two glam [`Vec4`]s of four lanes.

use glam::{Vec3, Vec4};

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
    /// `[min x, min y, min z, max x, max y, max z][half]`: children `4·half..4·half + 4`.
    bounds: [[Vec4; 2]; 6],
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
                [Vec4::INFINITY; 2],
                [Vec4::INFINITY; 2],
                [Vec4::INFINITY; 2],
                [Vec4::NEG_INFINITY; 2],
                [Vec4::NEG_INFINITY; 2],
                [Vec4::NEG_INFINITY; 2],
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
            self.bounds[axis][lane / 4][lane % 4] = lo[axis];
            self.bounds[3 + axis][lane / 4][lane % 4] = hi[axis];
        }
        self.child[lane] = child;
    }

    /// The box of child `lane`.
    #[cfg(test)]
    pub(crate) fn lane_box(&self, lane: usize) -> (Vec3, Vec3) {
        let row = |r: usize| Vec3::from_array([r, r + 1, r + 2].map(|r| self.bound(r, lane)));
        (row(0), row(3))
    }

    /// Row `r` of [`WideNode::bounds`] for child `lane`.
    #[cfg(test)]
    fn bound(&self, r: usize, lane: usize) -> f32 {
        self.bounds[r][lane / 4][lane % 4]
    }

    /// Fills the children's order for every octant, once all children are set.
    pub(crate) fn order_children(&mut self) {
        // Each child's key for every octant: its centre (times two) along the octant's
        // diagonal, `±x ± y ± z` summed in that order (octant bit `a` set: axis `a`
        // negated). Octant `7 − o` negates every term of octant `o`, so its key is the
        // negation of `o`'s, to the bit. Empty lanes sort last.
        let mut keys = [[0f32; WIDTH]; 8];
        for half in 0..2 {
            let c = |axis: usize| self.bounds[axis][half] + self.bounds[3 + axis][half];
            let (x, y, z) = (c(0), c(1), c(2));
            for octant in 0..4 {
                let sx = if octant & 1 == 0 { x } else { -x };
                let sy = if octant & 2 == 0 { y } else { -y };
                let k = sx + sy + z;
                keys[octant][4 * half..4 * half + 4].copy_from_slice(&k.to_array());
                keys[7 - octant][4 * half..4 * half + 4].copy_from_slice(&(-k).to_array());
            }
        }
        for (octant, keys) in keys.iter().enumerate() {
            // By key, then lane: each pair packed into one integer in that order, sorted by
            // a network of compare-exchanges (`sort_unstable_by` on the pairs took 0.54 s
            // of the bunny's 12.9 M-triangle build at 1080p on one thread).
            let mut lanes: [u64; WIDTH] = std::array::from_fn(|lane| {
                let key = if self.child[lane] == EMPTY {
                    f32::INFINITY
                } else {
                    keys[lane]
                };
                (u64::from(total_order_bits(key)) << 3) | lane as u64
            });
            sort8(&mut lanes);
            let mut order = 0;
            for (j, &packed) in lanes.iter().enumerate() {
                order |= ((packed & 7) as u32) << (3 * j);
            }
            self.order[octant] = order;
        }
    }

    /// Lane of the `j`-th child, nearest first, for rays of `octant`.
    #[inline(always)]
    pub(crate) fn nth(&self, octant: usize, j: usize) -> usize {
        (self.order[octant] >> (3 * j) & 7) as usize
    }

    /// The children whose boxes the ray enters after `t_min` and within reach of `t_max`
    /// (see [`REACH`]): a bit mask, and each child's entry distance. `OCTANT` is the ray's
    /// ([`RayBoxes::octant`]): which of a box's planes the ray enters through is then known
    /// when this is compiled.
    #[inline(always)]
    pub(crate) fn enter<const OCTANT: usize>(
        &self,
        r: &RayBoxes,
        t_min: f32,
        t_max: f32,
    ) -> (u32, [f32; WIDTH]) {
        let [nx, ny, nz] = near_rows(OCTANT);
        let [fx, fy, fz] = near_rows(OCTANT).map(|row| (row + 3) % 6);
        let (t_min, reach) = (Vec4::splat(t_min), Vec4::splat(t_max * REACH));
        let mut entry = [0.0f32; WIDTH];
        let mut mask = 0u32;
        for half in 0..2 {
            let x0 = (self.bounds[nx][half] - r.origin[0]) * r.inv[0];
            let y0 = (self.bounds[ny][half] - r.origin[1]) * r.inv[1];
            let z0 = (self.bounds[nz][half] - r.origin[2]) * r.inv[2];
            let x1 = (self.bounds[fx][half] - r.origin[0]) * r.inv[0];
            let y1 = (self.bounds[fy][half] - r.origin[1]) * r.inv[1];
            let z1 = (self.bounds[fz][half] - r.origin[2]) * r.inv[2];
            // A NaN (`0 · ∞`: the ray runs in a slab's plane) is ignored, as if inside
            // the slab: glam's `max` and `min` take their second argument when the first
            // is NaN (x86's `maxps`, and the same on every backend).
            let t0 = x0.max(y0.max(z0.max(t_min)));
            let t1 = (x1.min(y1.min(z1.min(Vec4::INFINITY))) * EXIT_SCALE).min(reach);
            entry[4 * half..4 * half + 4].copy_from_slice(&t0.to_array());
            mask |= t0.cmple(t1).bitmask() << (4 * half);
        }
        (mask, entry)
    }
}

/// The rows of [`WideNode::bounds`] a ray of `octant` enters a box through, per axis: the
/// minimum's where it runs towards +, the maximum's where towards −.
#[inline(always)]
const fn near_rows(octant: usize) -> [usize; 3] {
    [
        if octant & 1 == 0 { 0 } else { 3 },
        if octant & 2 == 0 { 1 } else { 4 },
        if octant & 4 == 0 { 2 } else { 5 },
    ]
}

/// A ray prepared for slab tests: its origin and the inverse of its direction, splatted
/// for four lanes, and its octant.
#[derive(Clone, Copy, Debug)]
pub(crate) struct RayBoxes {
    /// The origin's coordinates, each splatted.
    origin: [Vec4; 3],
    /// The direction's inverse, each component splatted.
    inv: [Vec4; 3],
    /// The direction's octant: bit `a` set where its component on axis `a` is negative
    /// (its inverse, that is: `−0` counts as negative).
    pub(crate) octant: usize,
}

impl RayBoxes {
    /// Prepares `origin + t·dir`.
    #[inline]
    pub(crate) fn new(origin: Vec3, dir: Vec3) -> Self {
        // A zero component gives an infinite inverse of its sign: the slab is then all or
        // nothing, or NaN on its plane, which `enter` reads as inside.
        let inv = Vec4::ONE / dir.extend(1.0);
        Self {
            origin: origin.to_array().map(Vec4::splat),
            inv: [inv.x, inv.y, inv.z].map(Vec4::splat),
            octant: (inv.cmplt(Vec4::ZERO).bitmask() & 7) as usize,
        }
    }
}

/// `x`'s bits mapped so that unsigned order is [`f32::total_cmp`]'s: negative values have
/// every bit flipped, the others their sign bit set.
fn total_order_bits(x: f32) -> u32 {
    let b = x.to_bits();
    if b >> 31 == 1 { !b } else { b | 1 << 31 }
}

/// Sorts eight values ascending with Batcher's odd-even merge network (19
/// compare-exchanges in six layers, on locals the compiler keeps in registers: through the
/// array, each layer waited on the stores of the one before).
fn sort8(v: &mut [u64; WIDTH]) {
    let [mut a, mut b, mut c, mut d, mut e, mut f, mut g, mut h] = *v;
    macro_rules! exchange {
        ($($x:ident $y:ident),*) => {$(
            let (lo, hi) = ($x.min($y), $x.max($y));
            $x = lo;
            $y = hi;
        )*};
    }
    exchange!(a b, c d, e f, g h);
    exchange!(a c, b d, e g, f h);
    exchange!(b c, f g);
    exchange!(a e, b f, c g, d h);
    exchange!(c e, d f);
    exchange!(b c, d e, f g);
    *v = [a, b, c, d, e, f, g, h];
}

#[cfg(test)]
mod tests {
    use super::*;

    impl WideNode {
        /// [`WideNode::enter`] for the ray's own octant.
        fn enter_ray(&self, r: &RayBoxes, t_min: f32, t_max: f32) -> (u32, [f32; WIDTH]) {
            match r.octant {
                0 => self.enter::<0>(r, t_min, t_max),
                1 => self.enter::<1>(r, t_min, t_max),
                2 => self.enter::<2>(r, t_min, t_max),
                3 => self.enter::<3>(r, t_min, t_max),
                4 => self.enter::<4>(r, t_min, t_max),
                5 => self.enter::<5>(r, t_min, t_max),
                6 => self.enter::<6>(r, t_min, t_max),
                _ => self.enter::<7>(r, t_min, t_max),
            }
        }
    }

    #[test]
    fn the_network_sorts_every_sequence_of_zeros_and_ones() {
        // The zero-one principle: a comparator network that sorts all 2^8 sequences of
        // zeros and ones sorts every sequence.
        for bits in 0u32..256 {
            let mut v: [u64; WIDTH] = std::array::from_fn(|i| u64::from(bits >> i & 1));
            sort8(&mut v);
            assert!(v.windows(2).all(|w| w[0] <= w[1]), "{bits:08b}: {v:?}");
        }
    }

    #[test]
    fn total_order_bits_order_as_total_cmp() {
        let xs = [
            f32::NEG_INFINITY,
            -3.5,
            -1e-30,
            -0.0,
            0.0,
            1e-30,
            2.0,
            f32::MAX,
            f32::INFINITY,
            f32::NAN,
            -f32::NAN,
        ];
        for a in xs {
            for b in xs {
                assert_eq!(
                    total_order_bits(a).cmp(&total_order_bits(b)),
                    a.total_cmp(&b),
                    "{a} {b}"
                );
            }
        }
    }

    #[test]
    fn children_are_ordered_as_by_sorting_each_octant_by_centre_then_lane() {
        // Random nodes, some lanes empty, centres often tied (on a coarse grid, and boxes
        // repeated): the order of every octant as sorting the (key, lane) pairs gives it.
        let mut rng = subtrace_fixtures::Rng::new(5);
        for _ in 0..2000 {
            let mut n = WideNode::default();
            let used = 1 + (rng.next_u64() % WIDTH as u64) as usize;
            for lane in 0..used {
                if rng.next_u64().is_multiple_of(5) {
                    continue;
                }
                let p = |rng: &mut subtrace_fixtures::Rng| (rng.next_u64() % 3) as f32 - 1.0;
                let lo = Vec3::new(p(&mut rng), p(&mut rng), p(&mut rng));
                n.set(lane, lane as u32, lo, lo + Vec3::splat(0.5));
            }
            n.order_children();
            for octant in 0..8 {
                let key = |lane: usize| {
                    if n.child[lane] == EMPTY {
                        return f32::INFINITY;
                    }
                    let (lo, hi) = n.lane_box(lane);
                    let c = lo + hi;
                    let s = |axis: usize| if octant >> axis & 1 == 0 { 1.0 } else { -1.0 };
                    s(0) * c[0] + s(1) * c[1] + s(2) * c[2]
                };
                let mut want: Vec<(f32, usize)> = (0..WIDTH).map(|l| (key(l), l)).collect();
                want.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                let got: Vec<usize> = (0..WIDTH).map(|j| n.nth(octant, j)).collect();
                let want: Vec<usize> = want.iter().map(|&(_, l)| l).collect();
                assert_eq!(got, want, "octant {octant}");
            }
        }
    }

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
        let (mask, entry) = n.enter_ray(&r, 0.0, f32::INFINITY);
        assert_eq!(mask, 0b0001);
        assert_eq!(entry[0], 2.0);
        // Along −z with a negative zero in x: box 2.
        let r = RayBoxes::new(Vec3::ZERO, Vec3::new(-0.0, 0.0, -1.0));
        assert_eq!(n.enter_ray(&r, 0.0, f32::INFINITY).0, 0b0100);
        // t_max before the box: nothing.
        let r = RayBoxes::new(Vec3::ZERO, Vec3::Z);
        assert_eq!(n.enter_ray(&r, 0.0, 1.5).0, 0);
        // A ray in a box's face plane, along the face: entered (flat boxes too), on
        // either face.
        let mut f = WideNode::default();
        f.set(0, 1, Vec3::new(0.0, 0.0, 1.0), Vec3::new(1.0, 1.0, 1.0));
        f.set(1, 2, Vec3::new(0.0, 0.0, 1.0), Vec3::new(1.0, 1.0, 2.0));
        for z in [1.0, 2.0] {
            let r = RayBoxes::new(Vec3::new(0.5, -1.0, z), Vec3::Y);
            let want = if z == 1.0 { 0b0011 } else { 0b0010 };
            assert_eq!(f.enter_ray(&r, 0.0, f32::INFINITY).0, want, "z = {z}");
        }
        // Touching a box's corner exactly, obliquely: entered.
        let r = RayBoxes::new(Vec3::new(-1.0, -1.0, 0.0), Vec3::new(1.1, 1.3, 1.7));
        let mut c = WideNode::default();
        let corner = Vec3::new(-1.0, -1.0, 0.0) + 2.0 * Vec3::new(1.1, 1.3, 1.7);
        c.set(0, 1, corner, corner + Vec3::ONE);
        c.set(1, 2, corner - Vec3::ONE, corner);
        assert_eq!(c.enter_ray(&r, 0.0, f32::INFINITY).0, 0b0011);
    }
}
