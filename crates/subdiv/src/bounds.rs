//! Bounding volumes `B(t)`: regions guaranteed to hold the piece of the limit surface a
//! triangle turns into. A volume is an axis-aligned box, optionally cut by a slab along a
//! direction, so that rays can be tested against it cheaply.
//!
//! - **Loop**: every Loop weight is non-negative and they sum to one, so every descendant
//!   of `t` and its limit patch are convex combinations of the control points of `t`'s
//!   1-ring at its level (the vertices of the triangles that share a vertex with `t`). The
//!   volume is the box of those points intersected with the slab along `t`'s unit normal
//!   between their smallest and largest signed distances to `t`'s plane: both contain the
//!   convex hull, so their intersection does.
//! - **Butterfly**: the weights are not all positive, so there is no convex hull. Write the
//!   surface over `t` as the piecewise-linear interpolant `L_{k+1}` of its level-`k+1`
//!   vertices (`t`'s corners and its three edge points) plus the later corrections
//!   `L_{j+1} − L_j`, `j > k`. Each correction is the interpolant of the *details* of level
//!   `j + 1` (edge point minus edge midpoint), so every descendant vertex lies in the box of
//!   those six points grown by `Σ_{j>k} δ_j`, where `δ_j` bounds the details at level `j+1`
//!   inside `t`. The stencils of those details reach beyond `t` (the ten-point stencil's
//!   wings, the `K`-rules' whole rings), so `δ*` is twice the largest detail over every edge
//!   of `t`'s 1-ring at level `k + 1`, not of `t`'s own three edges: a flat triangle beside a
//!   sharp feature has small details of its own and large ones coming. The butterfly
//!   reproduces polynomials up to degree three on regular meshes, so its details contract
//!   like `4^{-j}` there, and more slowly (yet, for C¹ valences, below `1/2`) near
//!   extraordinary vertices. We take `δ_{k+i} ≤ ρ^i δ*` with `ρ = 1/2` and grow the box by
//!   `δ* ρ/(1 − ρ) = δ*`. This contraction is an assumption about the scheme, not a theorem
//!   for every valence; `tests/bounds.rs` checks the volume against uniform subdivision
//!   several levels deeper on random meshes with extraordinary vertices, boundaries and
//!   creases, and on the shipped meshes (valences up to 16, fandisk's sharp features, which
//!   broke a volume grown by `t`'s own details alone: 190 of its 12946 triangles, by up to
//!   1.7 % of the box).
//!
//! [`patch_volume`] makes `B(t)` of a triangle from its corner fans by these rules;
//! `docs/algorithm.md` ("Bounding volumes") gives the arguments.

use glam::DVec3;

use crate::fan::{Fan, Patch, PatchEdge};
use crate::hierarchy::{Hierarchy, Tri, map3, next3, prev3};
use crate::recent_rings::RecentRings;
use crate::scheme::Scheme;
use crate::stencil;

/// `B(t)` of a triangle `tri` of `h` whose corner fans `patch` holds (complete at its
/// level), by the rule of its scheme (module docs). `None` when the butterfly's rule needs a
/// fan that does not exist at this level (the caller then takes an ancestor's volume).
pub fn patch_volume(h: &Hierarchy, tri: &Tri, patch: &mut Patch) -> Option<BoundingVolume> {
    let corners = map3(tri.v, |lv| h.pos(lv));
    match h.scheme {
        // The corners and the rings, read once for the box and the slab.
        Scheme::Loop => Some(loop_volume(h, corners, patch)),
        Scheme::Butterfly => {
            let mut pts = corners.to_vec();
            pts.extend(patch.butterfly_edge_points(h, tri));
            // δ* = 2 × the largest detail of the 1-ring's edges; the later details sum to at
            // most δ* ρ/(1 − ρ) with ρ = 1/2 (module docs).
            let detail = ring_detail(h, patch)?;
            Some(
                BoundingVolume::of_points(pts)
                    .expect("six points")
                    .grown(2.0 * detail),
            )
        }
    }
}

/// What [`loop_volume`] bounds its points by besides their box.
#[derive(Clone, Copy)]
enum Cut {
    /// The box alone (a degenerate triangle has no normal).
    BoxOnly,
    /// The box and the slab along this unit normal.
    Slab(DVec3),
}

/// Loop's `B(t)` as its points come: their box, and their slab along the normal of `cut`.
/// A minimum or maximum does not depend on the order of its terms, so any order of the
/// same points gives the same volume, to the bit, as [`BoundingVolume::of_points`] and
/// [`BoundingVolume::with_slab`] over a list of them.
struct LoopVolume {
    cut: Cut,
    min: DVec3,
    max: DVec3,
    lo: f64,
    hi: f64,
}

impl LoopVolume {
    /// The volume of `corners` so far, cut along their triangle's normal if it has one.
    #[inline(always)]
    fn of_corners(corners: [DVec3; 3]) -> Self {
        let normal = (corners[1] - corners[0])
            .cross(corners[2] - corners[0])
            .try_normalize();
        let mut v = Self {
            cut: normal.map_or(Cut::BoxOnly, Cut::Slab),
            min: corners[0],
            max: corners[0],
            lo: f64::INFINITY,
            hi: f64::NEG_INFINITY,
        };
        corners.into_iter().for_each(|p| v.add(p));
        v
    }

    #[inline(always)]
    fn add(&mut self, p: DVec3) {
        self.min = self.min.min(p);
        self.max = self.max.max(p);
        if let Cut::Slab(n) = self.cut {
            let d = n.dot(p);
            self.lo = self.lo.min(d);
            self.hi = self.hi.max(d);
        }
    }

    fn volume(&self) -> BoundingVolume {
        let slab = match self.cut {
            Cut::Slab(n) if self.lo <= self.hi => Some((n, self.lo, self.hi)),
            _ => None,
        };
        BoundingVolume {
            min: self.min,
            max: self.max,
            slab,
        }
    }
}

/// Loop's `B(t)`: the box of `corners` and the rings of `patch`'s fans, cut by their slab
/// along the triangle's normal, in one pass over the points with no list of them.
#[inline(always)]
fn loop_volume(h: &Hierarchy, corners: [DVec3; 3], patch: &Patch) -> BoundingVolume {
    let mut v = LoopVolume::of_corners(corners);
    for f in &patch.fans {
        f.ring.iter().for_each(|&lv| v.add(h.pos(lv)));
    }
    v.volume()
}

/// Loop's `B(t)` of triangle `t` of a Loop hierarchy ([`patch_volume`]'s), each corner's
/// ring recalled from `rings` where a fan gathered before had it, else walked with `fan`
/// (and kept): the same volume, to the bit (`recent_rings.rs`). `None` if a fan is
/// incomplete (the caller takes an ancestor's volume).
pub(crate) fn loop_volume_recalling(
    h: &Hierarchy,
    t: u32,
    fan: &mut Fan,
    rings: &mut RecentRings,
) -> Option<BoundingVolume> {
    debug_assert_eq!(h.scheme, Scheme::Loop);
    let tri = &h.tris[t as usize];
    let mut v = LoopVolume::of_corners(map3(tri.v, |lv| h.pos(lv)));
    for (c, &centre) in tri.v.iter().enumerate() {
        let ring = match rings.ring(centre) {
            Some(ring) => ring,
            None => {
                if !fan.gather(h, t, c) {
                    return None;
                }
                rings.keep(centre, &fan.ring);
                &fan.ring
            }
        };
        // The ring holds the two other corners, added already.
        let (a, b) = (tri.v[next3(c)], tri.v[prev3(c)]);
        ring.iter()
            .filter(|&&lv| lv != a && lv != b)
            .for_each(|&lv| v.add(h.pos(lv)));
    }
    Some(v.volume())
}

/// The largest butterfly detail (edge point minus edge midpoint) over every edge of the
/// triangles of `patch`'s fans (a triangle's 1-ring), or `None` if the fans of an edge's
/// ends do not exist at this level. Made once per gather of the patch; the patch's fan
/// cache holds the ring's fans, each gathered once.
pub(crate) fn ring_detail(h: &Hierarchy, patch: &mut Patch) -> Option<f64> {
    if let Some(d) = patch.memo.detail {
        return d;
    }
    let d = detail_of_ring(h, patch);
    patch.memo.detail = Some(d);
    d
}

fn detail_of_ring(h: &Hierarchy, patch: &mut Patch) -> Option<f64> {
    let Patch {
        fans,
        masks,
        scratch: cache,
        ..
    } = patch;
    cache.clear();
    let mut detail: f64 = 0.0;
    for fan in fans.iter() {
        for &(ft, _) in &fan.tris {
            let ring_tri = &h.tris[ft as usize];
            for j in 0..3 {
                let (a, b) = (ring_tri.v[j], ring_tri.v[(j + 1) % 3]);
                let key = (a.min(b), a.max(b));
                if cache.seen.contains(&key) {
                    continue;
                }
                cache.seen.push(key);
                let ia = cache.gather(h, ft, j)?;
                let ib = cache.gather(h, ft, (j + 1) % 3)?;
                let edge = PatchEdge::between(h, ring_tri, j, cache.fan(ia), cache.fan(ib));
                let e: DVec3 = stencil::butterfly_edge_point(&edge, masks);
                detail = detail.max((e - 0.5 * (h.pos(a) + h.pos(b))).length());
            }
        }
    }
    Some(detail)
}

/// How much larger than itself, relative to the size of the coordinates, a volume is when
/// rays are tested against it ([`BoundingVolume::ray_interval`]): about 10⁴ times the
/// rounding of `f64`.
pub const RAY_PAD: f64 = 1e-12;

/// A bounding volume: a box, optionally intersected with the slab
/// `lo ≤ dot(normal, p) ≤ hi`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoundingVolume {
    /// Box minimum.
    pub min: DVec3,
    /// Box maximum.
    pub max: DVec3,
    /// The slab: unit normal and the two offsets along it.
    pub slab: Option<(DVec3, f64, f64)>,
}

impl BoundingVolume {
    /// The box of `points`, with no slab. `None` for no points.
    pub fn of_points(points: impl IntoIterator<Item = DVec3>) -> Option<Self> {
        let mut it = points.into_iter();
        let first = it.next()?;
        let (min, max) = it.fold((first, first), |(lo, hi), p| (lo.min(p), hi.max(p)));
        Some(Self {
            min,
            max,
            slab: None,
        })
    }

    /// The box grown by `r` on every side.
    pub fn grown(mut self, r: f64) -> Self {
        self.min -= DVec3::splat(r);
        self.max += DVec3::splat(r);
        if let Some((n, lo, hi)) = self.slab {
            self.slab = Some((n, lo - r, hi + r));
        }
        self
    }

    /// Cuts the volume by the slab of `points` along the unit `normal`.
    pub fn with_slab(mut self, normal: DVec3, points: impl IntoIterator<Item = DVec3>) -> Self {
        let (lo, hi) = points
            .into_iter()
            .map(|p| normal.dot(p))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), d| {
                (lo.min(d), hi.max(d))
            });
        if lo <= hi {
            self.slab = Some((normal, lo, hi));
        }
        self
    }

    /// Whether `p` lies inside (with a relative tolerance `tol` of the box size, for
    /// rounding).
    pub fn contains(&self, p: DVec3, tol: f64) -> bool {
        let eps = tol * (self.max - self.min).max_element().max(1e-300);
        let in_box = p.cmpge(self.min - DVec3::splat(eps)).all()
            && p.cmple(self.max + DVec3::splat(eps)).all();
        in_box
            && self.slab.is_none_or(|(n, lo, hi)| {
                let d = n.dot(p);
                d >= lo - eps && d <= hi + eps
            })
    }

    /// The parametric interval `[t0, t1]` of the ray `origin + t·dir` inside the volume
    /// clipped to `[0, t_max]`, or `None` if the ray misses it.
    ///
    /// The volume is taken [`RAY_PAD`] times the size of the coordinates larger on every
    /// side, far more than the rounding of the parameters at which the ray meets its
    /// planes: a flat patch has a box and a slab of no width, which rays through it would
    /// otherwise miss where those parameters round apart (with no pad, 730 of 1824 pixel
    /// rays through a flat triangle at `z = 0` missed its box and slab:
    /// `a_ray_through_a_flat_patch_meets_its_volume`).
    pub fn ray_interval(&self, origin: DVec3, dir: DVec3, t_max: f64) -> Option<(f64, f64)> {
        let scale = self
            .min
            .abs()
            .max(self.max.abs())
            .max(origin.abs())
            .max_element();
        let pad = RAY_PAD * scale;
        let inv = dir.recip();
        let a = (self.min - DVec3::splat(pad) - origin) * inv;
        let b = (self.max + DVec3::splat(pad) - origin) * inv;
        let (lo, hi) = (a.min(b), a.max(b));
        // NaN (0 * inf) components come from rays parallel to a face through its plane;
        // treat them as unconstrained, which stays conservative.
        let pick = |x: f64, d: f64| if x.is_nan() { d } else { x };
        let mut t0 = pick(lo.x, 0.0)
            .max(pick(lo.y, 0.0))
            .max(pick(lo.z, 0.0))
            .max(0.0);
        let mut t1 = pick(hi.x, t_max)
            .min(pick(hi.y, t_max))
            .min(pick(hi.z, t_max))
            .min(t_max);
        if let Some((n, s0, s1)) = self.slab {
            let (s0, s1) = (s0 - pad, s1 + pad);
            let dn = n.dot(dir);
            let on = n.dot(origin);
            if dn.abs() < 1e-300 {
                if on < s0 || on > s1 {
                    return None;
                }
            } else {
                let (u, v) = ((s0 - on) / dn, (s1 - on) / dn);
                t0 = t0.max(u.min(v));
                t1 = t1.min(u.max(v));
            }
        }
        (t0 <= t1).then_some((t0, t1))
    }

    /// The distance from `p` to the box (zero inside it; the slab is not counted, so this
    /// is never more than the distance to the volume).
    pub fn distance_to(&self, p: DVec3) -> f64 {
        (self.min - p).max(p - self.max).max(DVec3::ZERO).length()
    }

    /// The eight corners of the box.
    pub fn corners(&self) -> [DVec3; 8] {
        let (a, b) = (self.min, self.max);
        [
            DVec3::new(a.x, a.y, a.z),
            DVec3::new(b.x, a.y, a.z),
            DVec3::new(a.x, b.y, a.z),
            DVec3::new(b.x, b.y, a.z),
            DVec3::new(a.x, a.y, b.z),
            DVec3::new(b.x, a.y, b.z),
            DVec3::new(a.x, b.y, b.z),
            DVec3::new(b.x, b.y, b.z),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rays_and_points_against_a_box_with_a_slab() {
        let pts = [
            DVec3::ZERO,
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::new(1.0, 0.0, 1.0),
        ];
        let n = DVec3::new(1.0, 0.0, 0.0);
        let v = BoundingVolume::of_points(pts)
            .unwrap()
            .with_slab(n, [DVec3::splat(0.2), DVec3::splat(0.4)]);
        assert!(v.contains(DVec3::new(0.3, 0.5, 0.5), 0.0));
        assert!(!v.contains(DVec3::new(0.5, 0.5, 0.5), 0.0));
        let hit = v
            .ray_interval(DVec3::new(-1.0, 0.5, 0.5), DVec3::X, 10.0)
            .unwrap();
        // To the pad (`RAY_PAD`).
        assert!((hit.0 - 1.2).abs() < 1e-10 && (hit.1 - 1.4).abs() < 1e-10);
        assert!(
            v.ray_interval(DVec3::new(-1.0, 2.0, 0.5), DVec3::X, 10.0)
                .is_none()
        );
        assert!(
            v.ray_interval(DVec3::new(-1.0, 0.5, 0.5), DVec3::X, 1.0)
                .is_none(),
            "too short"
        );
        // Axis-parallel ray inside the box's x-range but outside the slab.
        assert!(
            v.ray_interval(DVec3::new(0.8, 0.5, -1.0), DVec3::Z, 10.0)
                .is_none()
        );
        assert!(v.grown(0.5).contains(DVec3::new(0.8, 0.5, 0.5), 0.0));
    }

    #[test]
    fn a_ray_through_a_flat_patch_meets_its_volume() {
        // Flat triangles in axis planes and in a tilted one: their boxes and slabs have no
        // width. Every ray through a point inside meets the volume, from eyes all round.
        let mut rng = subtrace_fixtures::Rng::new(0x243f_6a88_85a3_08d3);
        let mut unit = || rng.unit();
        let flat = [
            [
                DVec3::new(0.1, 0.1, 0.0),
                DVec3::new(0.6, 0.1, 0.0),
                DVec3::new(0.1, 0.6, 0.0),
            ],
            [
                DVec3::new(0.3, -2.0, 0.1),
                DVec3::new(0.3, 1.0, 0.7),
                DVec3::new(0.3, 0.2, -1.3),
            ],
            [
                DVec3::new(0.0, 0.0, 0.0),
                DVec3::new(1.0, 1.0, 0.0),
                DVec3::new(0.0, 0.0, 1.0),
            ],
        ];
        let mut rays = 0;
        for tri in flat {
            let n = (tri[1] - tri[0]).cross(tri[2] - tri[0]).normalize();
            let boxed = BoundingVolume::of_points(tri).unwrap();
            for v in [boxed, boxed.with_slab(n, tri)] {
                for _ in 0..2000 {
                    let (u, w) = (unit(), unit());
                    let (u, w) = if u + w > 1.0 {
                        (1.0 - u, 1.0 - w)
                    } else {
                        (u, w)
                    };
                    let p = tri[0] + u * (tri[1] - tri[0]) + w * (tri[2] - tri[0]);
                    let eye = p + 4.0 * DVec3::new(unit() - 0.5, unit() - 0.5, unit() - 0.5);
                    let d = (p - eye).normalize();
                    let (t0, t1) = v
                        .ray_interval(eye, d, f64::INFINITY)
                        .unwrap_or_else(|| panic!("{eye} towards {p} misses {v:?}"));
                    let t = (p - eye).length();
                    assert!(t0 <= t * (1.0 + 1e-9) && t * (1.0 - 1e-9) <= t1);
                    rays += 1;
                }
            }
        }
        assert_eq!(rays, 12_000);
    }
}
