//! The selection predicate `P` (`docs/algorithm.md`, "The selection predicate P"):
//! `P(t) = 1` iff `ε(t) > ε_d` — the largest angle at the eye between two of `t`'s corners
//! (on the limit surface for Loop, at their positions for the butterfly) exceeds the angular
//! resolution — and some ray of the frame hits the leaf's bounding volume `B(t)`. With the
//! error criterion ([`crate::image_error`], beyond the paper) the first half becomes "the
//! image would show an error above the tolerances".
//!
//! Each leaf keeps the subset of the frame's rays that hit its volume, restricted from its
//! parent's (`RaySubsets`), so the ray work grows with rays × depth. A leaf's `P` depends
//! only on the leaf, so evaluating it once, in the pass after the leaf was made, is the same
//! as evaluating every leaf in every pass.

use glam::DVec3;
use rayon::prelude::*;
use rustc_hash::FxHashMap;

use crate::bounds::{BoundingVolume, loop_volume_recalling, patch_volume};
use crate::fan::{Fan, Patch, ring_next};
use crate::hierarchy::{Hierarchy, NONE, Tri, map3};
use crate::image_error::{
    Criterion, ErrorCriterion, NormalCone, geometric_bound, midpoint_normal_error,
    shading_sensitivity,
};
use crate::recent_rings::RecentRings;
use crate::scheme::Scheme;
use crate::view::{RaySet, View};

/// `ε(t)`: the largest angle at the eye between the directions to two of `t`'s corners
/// (limit positions). [`exceeds_angle`] is the same test against `ε_d` without the inverse
/// trigonometry.
pub fn angular_size(h: &Hierarchy, tri: &Tri, eye: DVec3) -> f64 {
    widest_angle(map3(tri.v, |lv| h.limit_of(lv) - eye))
}

/// The largest angle between two of the directions `d` (0 between a zero vector and any
/// other).
fn widest_angle(d: [DVec3; 3]) -> f64 {
    let d = d.map(DVec3::normalize_or_zero);
    let angle = |a: DVec3, b: DVec3| {
        // atan2 of |a×b| and a·b is accurate for small angles too.
        a.cross(b).length().atan2(a.dot(b))
    };
    angle(d[0], d[1])
        .max(angle(d[1], d[2]))
        .max(angle(d[2], d[0]))
}

/// Whether `ε(t) > ε_d`, given `cos ε_d`: some pair of corner directions is further apart.
/// A corner at the eye has no direction and counts as apart from every other.
pub fn exceeds_angle(h: &Hierarchy, tri: &Tri, eye: DVec3, cos_eps: f64) -> bool {
    apart(map3(tri.v, |lv| h.limit_of(lv) - eye), cos_eps)
}

/// Whether some two of the directions `d` are more than `acos(cos_eps)` apart, a zero
/// vector being apart from every other (a corner at the eye: split).
fn apart(d: [DVec3; 3], cos_eps: f64) -> bool {
    if cos_eps < 0.0 {
        let u = d.map(DVec3::normalize_or_zero);
        return u[0].dot(u[1]) < cos_eps || u[1].dot(u[2]) < cos_eps || u[2].dot(u[0]) < cos_eps;
    }
    // `a·b < cos ε_d |a| |b|`, squared where both sides are non-negative: no square root
    // and no division. Against the unit directions' dot products, the bunny's predicate at
    // 1080p (paper criterion, one thread, four alternating runs) took 2.75–3.03 s instead of
    // 3.22–3.40 s.
    let cos2 = cos_eps * cos_eps;
    let len2 = map3(d, DVec3::length_squared);
    let pair = |i: usize, j: usize| {
        let (dot, lens) = (d[i].dot(d[j]), len2[i] * len2[j]);
        dot < 0.0 || lens == 0.0 || dot * dot < cos2 * lens
    };
    pair(0, 1) || pair(1, 2) || pair(2, 0)
}

/// `B(t)` of leaf `t`: from its own 1-ring when its fans are complete (for the butterfly,
/// the fans of its 1-ring's edges too), otherwise from its nearest ancestor's whose are
/// (its parent's corner fans always are, by the existence rule): a sub-patch lies in its
/// parent's patch.
///
/// # Panics
///
/// If `t` is not a triangle of `h`.
pub fn leaf_volume(h: &Hierarchy, t: u32) -> BoundingVolume {
    leaf_volume_with(h, t, &mut Patch::default())
}

/// [`leaf_volume`] with reusable buffers; `patch` holds the fans the volume came from.
pub(crate) fn leaf_volume_with(h: &Hierarchy, t: u32, patch: &mut Patch) -> BoundingVolume {
    volume_and_source(h, t, patch).0
}

/// [`leaf_volume`] and the triangle (`t` or an ancestor) whose fans it came from, which
/// `patch` then holds.
fn volume_and_source(h: &Hierarchy, t: u32, patch: &mut Patch) -> (BoundingVolume, u32) {
    let mut t = t;
    loop {
        let tri = &h.tris[t as usize];
        if patch.gather(h, t)
            && let Some(v) = patch_volume(h, tri, patch)
        {
            return (v, t);
        }
        // Level 0 is the whole base mesh: every fan there exists.
        t = h.parent(t).expect("a base triangle's volume exists");
    }
}

/// `G(t)` of leaf `t` in world units: a bound on the distance between its limit patch and
/// the plane of its flat triangle (through its limit corners), from its own 1-ring or its
/// nearest ancestor's (`crate::image_error`). `None` for a degenerate flat triangle.
///
/// # Panics
///
/// If `t` is not a triangle of `h`.
pub fn geometric_error(h: &Hierarchy, t: u32) -> Option<f64> {
    let mut patch = Patch::default();
    let (_, at) = volume_and_source(h, t, &mut patch);
    geometric_bound(h, t, at, &mut patch, &mut Vec::new(), 0.0)
}

/// The error criterion's shading error of leaf `t` seen from `eye` (pinhole): the largest
/// angle between the normal the leaf shows (its corner normals interpolated) and the limit
/// normal, at the limit points of its three edge points, each compared where the line of
/// sight through it meets the flat triangle. `None` unless the scheme is Loop and the leaf's
/// own fans are complete (the criterion then falls back on the normals' spread).
///
/// # Panics
///
/// If `t` is not a triangle of `h`.
pub fn shading_error(h: &Hierarchy, t: u32, eye: DVec3) -> Option<f64> {
    let mut patch = Patch::default();
    if !patch.gather(h, t) {
        return None;
    }
    let sight = |q: DVec3| (q - eye).normalize_or_zero();
    midpoint_normal_error(h, &h.tris[t as usize], &mut patch, sight, &mut Vec::new())
}

/// Whether the error criterion holds leaf `t` to its silhouette tolerance for the eye at
/// `eye` (pinhole): its normal cone ([`crate::image_error`], the corner normals and the
/// flat triangle's, widened by a quarter of their spread) meets the lines of sight to its
/// corners, or it has a crease or boundary edge. `None` when the cone cannot be made (a
/// degenerate flat triangle or normal): the criterion then splits.
///
/// # Panics
///
/// If `t` is not a triangle of `h`.
pub fn may_be_on_silhouette(h: &Hierarchy, t: u32, eye: DVec3) -> Option<bool> {
    let mut patch = Patch::default();
    let (_, at) = volume_and_source(h, t, &mut patch);
    let tri = &h.tris[t as usize];
    let cone = NormalCone::of(h, tri, &h.tris[at as usize], &mut patch)?;
    let sight = cone.corners.map(|p| (p - eye).normalize_or_zero());
    Some(on_silhouette(tri, &cone, sight))
}

/// Whether leaf `t`, whose normal cone is `cone`, may draw a silhouette seen along `sight`
/// (one line of sight per corner): the cone turns edge-on to them, or the leaf has a crease
/// or boundary edge, which can be a silhouette whatever the normals beside it say.
fn on_silhouette(t: &Tri, cone: &NormalCone, sight: [DVec3; 3]) -> bool {
    (0..3).any(|j| t.is_crease(j) || t.is_boundary(j)) || cone.edge_on(sight)
}

/// Whether leaf `t`, whose normal cone is `cone`, shows an error above `c`'s tolerances, one
/// pixel being `pixel` world units at its volume's nearest point; `at` is the triangle whose
/// fans `patch` holds
/// (`crate::image_error`, `docs/algorithm.md`, "The error criterion"):
///
/// - `G(t)` above `silhouette_pixels` where the leaf may turn edge-on to the frame's rays
///   or has a crease or boundary edge, above `geometry_pixels` elsewhere;
/// - for a Loop leaf longer than a pixel that a light may reach (any leaf, when no lights
///   are given) and whose own fans are complete, a shown normal off the limit normal at its
///   edge points by more than `shading_degrees` (weighted by the shading's sensitivity,
///   [`shading_sensitivity`]), or a spread above [`SPREAD_CAP_DEGREES`]; for other such
///   leaves, a normal spread above `normal_degrees` (growing below `shading_pixels`);
/// - for a leaf that may turn edge-on to a light, a size above `terminator_pixels` or `G(t)`
///   above `silhouette_pixels`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn shows_error<V: View>(
    h: &Hierarchy,
    leaf: u32,
    source: u32,
    cone: &NormalCone,
    patch: &mut Patch,
    c: &ErrorCriterion,
    view: &V,
    pixel: f64,
    scratch: &mut Vec<DVec3>,
) -> bool {
    let t = &h.tris[leaf as usize];
    let tolerance = if on_silhouette(t, cone, cone.corners.map(|p| view.sight(p))) {
        c.silhouette_pixels
    } else {
        c.geometry_pixels
    };
    let on_terminator = cone.on_terminator(&c.lights);
    let least = if on_terminator {
        tolerance.min(c.silhouette_pixels)
    } else {
        tolerance
    };
    let Some(g) = geometric_bound(h, leaf, source, patch, scratch, least * pixel) else {
        return true;
    };
    if g > tolerance * pixel {
        return true;
    }
    let size = cone.longest_edge();
    let lit = c.lights.is_empty() || c.lights.iter().any(|l| cone.faces(cone.towards(l)));
    // The spread allowed grows as the leaf shrinks below `shading_pixels`: an interpolated
    // normal errs over fewer pixels. Not for the butterfly, whose normals the tessellation
    // averages from its flat triangles (they err by about the spread at every corner).
    let growth = match h.scheme {
        Scheme::Loop => (c.shading_pixels * pixel / size).max(1.0),
        Scheme::Butterfly => BUTTERFLY_SPREAD,
    };
    if lit && size > pixel {
        if h.scheme == Scheme::Loop && leaf == source {
            // The normals shown against the limit's, where the leaf's own fans give its edge
            // points, weighted by how much a normal's error shows under the lights; the
            // spread only as a cap, for features between the edge points.
            if cone.spread > SPREAD_CAP_DEGREES.to_radians() {
                return true;
            }
            let weight = if c.lights.is_empty() {
                1.0
            } else {
                shading_sensitivity(cone, &c.lights)
            };
            let error = midpoint_normal_error(h, t, patch, |q| view.sight(q), scratch);
            if error.is_none_or(|e| e * INTERIOR * weight > c.shading_degrees.to_radians()) {
                return true;
            }
        } else if cone.spread > c.normal_degrees.to_radians() * growth {
            return true;
        }
    }
    // On a light's terminator the leaf draws the shading's edge and casts a shadow's edge.
    on_terminator && (size > c.terminator_pixels * pixel || g > c.silhouette_pixels * pixel)
}

/// The share of `normal_degrees` a butterfly leaf may spread: its normals are averaged from
/// the flat triangles of the tessellation, so each errs by about the spread of its corner's
/// triangles (measured on the knot at 1920×1080: 3° leaves 0.108 % of the pixels over 1/255
/// from the paper criterion's image, 1° 0.0042 %; on the butterfly cube of `cube-blob`, 1°
/// leaves 0.052 %, 0.5° 0.0051 %).
const BUTTERFLY_SPREAD: f64 = 1.0 / 6.0;

/// A Loop leaf whose corner normals spread wider than this is split whatever its edge points
/// say: three samples could miss a bump between them.
const SPREAD_CAP_DEGREES: f64 = 20.0;

/// The largest error of a linearly interpolated quadratic field over a triangle is at most
/// 4/3 of its largest error at the edge midpoints (at the centroid when the three are
/// equal): the factor from the edge points' error to the leaf's.
const INTERIOR: f64 = 4.0 / 3.0;

/// Whether the leaf whose volume is `volume`, whose source triangle's fans `patch` holds and
/// whose normal cone is `cone` (if it could be made) faces wholly away from the eye of
/// `view`: by the cone of its control faces ([`faces_away`]), or by its normal cone (the
/// limit normals at its corners and its flat normal, widened by a quarter of their spread,
/// as the silhouette test reads them), every normal turned away along the lines of sight to
/// its corners. The
/// second is the silhouette test's estimate: a leaf it does not find edge-on has limit
/// normals of one sign against the lines of sight (`tests/bounds.rs`), and here that sign is
/// away; it culls the many coarse leaves whose control cone is too wide to decide. `scratch`
/// is [`faces_away`]'s.
fn back_facing<V: View>(
    h: &Hierarchy,
    patch: &Patch,
    cone: Option<&NormalCone>,
    volume: &BoundingVolume,
    view: &V,
    scratch: &mut Vec<DVec3>,
) -> bool {
    faces_away(h, patch, volume, view.eye(), scratch)
        || cone.is_some_and(|cone| cone.turned_away(cone.corners.map(|p| view.sight(p))))
}

/// Whether the patch whose corner fans `patch` holds faces wholly away from `eye`: the cone
/// of the unit normals of the control faces around its corners (axis `a`, half-angle `θ`)
/// and the cone of directions from the eye to its volume (axis `v`, half-angle `φ`) satisfy
/// `∠(a, v) + θ + φ < 90°`, so every normal points away from every line of sight.
///
/// The control faces' normal cone is the usual estimate of the limit patch's normals, not a
/// proven bound; the test widens it by a quarter, and refuses (returns `false`) when the
/// cone is wider than 60° or the eye is inside the volume's bounding sphere. `normals` is
/// scratch (the face normals), so that no call allocates.
pub(crate) fn faces_away(
    h: &Hierarchy,
    patch: &Patch,
    volume: &BoundingVolume,
    eye: DVec3,
    normals: &mut Vec<DVec3>,
) -> bool {
    normals.clear();
    for fan in &patch.fans {
        let c = h.pos(fan.center);
        let n = fan.ring.len();
        let faces = if fan.boundary { n.saturating_sub(1) } else { n };
        for j in 0..faces {
            let (a, b) = (h.pos(fan.ring[j]), h.pos(fan.ring[ring_next(j, n)]));
            match (a - c).cross(b - c).try_normalize() {
                Some(f) => normals.push(f),
                None => return false,
            }
        }
    }
    let Some(axis) = normals.iter().copied().sum::<DVec3>().try_normalize() else {
        return false;
    };
    // The widest normal is the one with the smallest cosine (one `acos`, not one each).
    let cos_widest = normals
        .iter()
        .map(|n| n.dot(axis))
        .fold(1.0f64, f64::min)
        .clamp(-1.0, 1.0);
    let theta = 1.25 * cos_widest.acos();
    if theta > 60f64.to_radians() {
        return false;
    }
    let centre = (volume.min + volume.max) / 2.0;
    let radius = (volume.max - volume.min).length() / 2.0;
    let to = centre - eye;
    let dist = to.length();
    if dist <= radius {
        return false;
    }
    let phi = (radius / dist).asin();
    axis.angle_between(to) + theta + phi < std::f64::consts::FRAC_PI_2
}

/// The bit of a place in [`RaySubsets`]'s table that says the subset there is untested:
/// the parent's rays, of which one passes through the leaf's limit corners' triangle
/// ([`RaySet::passes_through`]), so `P`'s rays half is 1 without the volume. The subset is
/// made from them only if a child of the leaf needs it ([`RaySubsets::make_untested`]). A
/// bit, not an enum beside each subset: that would make every evaluated leaf's entry
/// larger.
const UNTESTED: u32 = 1 << 31;

/// Ids per block of [`RaySubsets`]'s table filled as one task.
const PLACE_BLOCK: usize = 1 << 16;

/// The ray subsets of the triangles whose children may still need them: the selected
/// leaves of the last pass, and the ancestors recomputed on demand.
///
/// The selected leaves' subsets stay where the last pass evaluated them, in a list in the
/// order of the evaluated leaves' ids, found through a table over the ids from the first
/// to the last: no hashing for the millions a large pass keeps, on one thread whatever the
/// pool. Against a map of them all, the bunny's predicate at 1080p (paper criterion) took
/// 3.66–3.82 s instead of 4.12–4.57 s on one thread, 2.10–2.34 s instead of 2.51–2.75 s on
/// two (three alternating runs each). The ancestors, few, are in a map.
#[derive(Debug)]
pub(crate) struct RaySubsets<R> {
    root: R,
    /// The first evaluated leaf's id.
    first: u32,
    /// For each id from `first` on, its place in `kept` if it is kept (with [`UNTESTED`]
    /// set if the subset there is the parent's rays), or [`NONE`].
    place: Vec<u32>,
    /// The evaluated leaves' subsets, of which those `place` names are kept.
    kept: Vec<Option<R>>,
    /// The ancestors' subsets, `None` where no ray reaches them.
    ancestors: FxHashMap<u32, Option<R>>,
}

impl<R: RaySet> RaySubsets<R> {
    fn new(root: R) -> Self {
        Self {
            root,
            first: 0,
            place: Vec::new(),
            kept: Vec::new(),
            ancestors: FxHashMap::default(),
        }
    }

    /// The subset kept for `t`: `Some(None)` where no ray reaches it, `None` if none is
    /// kept.
    fn get(&self, t: u32) -> Option<Option<&R>> {
        match self.place_of(t) {
            Some(p) if p & UNTESTED != 0 => {
                debug_assert!(false, "the subset of {t} was asked before it was made");
                None
            }
            Some(p) => Some(self.kept[p as usize].as_ref()),
            None => self.ancestors.get(&t).map(Option::as_ref),
        }
    }

    /// `t`'s entry in the table (a place in `kept`, perhaps with [`UNTESTED`]), if it is
    /// kept there.
    fn place_of(&self, t: u32) -> Option<u32> {
        let k = t.checked_sub(self.first)?;
        self.place.get(k as usize).copied().filter(|&p| p != NONE)
    }

    /// Makes the untested subsets ([`UNTESTED`]) among those of `parents`, in parallel,
    /// from the rays kept with them: what evaluating their volumes would have made.
    fn make_untested(&mut self, h: &Hierarchy, parents: &[u32]) {
        let untested: Vec<(u32, u32)> = parents
            .iter()
            .filter_map(|&p| {
                let place = self.place_of(p)?;
                (place & UNTESTED != 0).then_some((p, place & !UNTESTED))
            })
            .collect();
        let kept = &self.kept;
        let made: Vec<Option<R>> = untested
            .par_iter()
            .map_init(Patch::default, |patch, &(p, at)| {
                let rays = kept[at as usize]
                    .as_ref()
                    .expect("an untested subset holds its parent's rays");
                rays.restrict(&leaf_volume_with(h, p, patch))
            })
            .collect();
        for (&(p, at), sub) in untested.iter().zip(made) {
            self.place[(p - self.first) as usize] = at;
            self.kept[at as usize] = sub;
        }
    }

    /// Keeps `subsets[i]` for triangle `ids[i]` where it is `Some` and `kept(ids[i])`, in
    /// place of every other subset, as untested where `untested[i]`; `ids` must ascend (as
    /// the fresh leaves do), so the table is filled in parallel. The subsets stay where they
    /// are: only the table is new.
    ///
    /// # Panics
    ///
    /// If `ids`, `subsets` and `untested` differ in length, or `ids` does not ascend.
    fn keep(
        &mut self,
        ids: &[u32],
        subsets: Vec<Option<R>>,
        untested: &[bool],
        kept: impl Fn(u32) -> bool + Sync,
    ) {
        assert_eq!(ids.len(), subsets.len(), "an id for each subset");
        assert_eq!(ids.len(), untested.len(), "an id for each flag");
        assert!(
            ids.len() < UNTESTED as usize,
            "places leave the untested bit free"
        );
        assert!(ids.is_sorted(), "the ids ascend");
        self.ancestors.clear();
        self.place = Vec::new();
        self.kept = Vec::new();
        let (Some(&first), Some(&last)) = (ids.first(), ids.last()) else {
            return;
        };
        self.first = first;
        // Each block of the table finds where its ids start in `ids` and walks them along.
        let mut place = vec![0u32; (last - first + 1) as usize];
        place
            .par_chunks_mut(PLACE_BLOCK)
            .enumerate()
            .for_each(|(b, block)| {
                let from = first + (b * PLACE_BLOCK) as u32;
                let mut i = ids.partition_point(|&t| t < from);
                for (id, slot) in (from..).zip(block) {
                    *slot = NONE;
                    if ids.get(i) == Some(&id) {
                        if subsets[i].is_some() && kept(id) {
                            *slot = i as u32 | if untested[i] { UNTESTED } else { 0 };
                        }
                        i += 1;
                    }
                }
            });
        self.place = place;
        self.kept = subsets;
    }

    /// The rays `t`'s volume is tested against: its parent's subset (the frame's rays for
    /// a base triangle), `None` if no ray reaches the parent.
    fn of_parent(&self, h: &Hierarchy, t: u32) -> Option<R> {
        match h.parent(t) {
            None => Some(self.root.clone()),
            Some(p) => self.get(p).flatten().cloned(),
        }
    }

    /// Computes (and keeps) the ray subset of `t` and of its ancestors as needed.
    fn ensure(&mut self, h: &Hierarchy, t: u32, patch: &mut Patch) {
        if self.get(t).is_some() {
            return;
        }
        if let Some(p) = h.parent(t) {
            self.ensure(h, p, patch);
        }
        let sub = self
            .of_parent(h, t)
            .and_then(|r| r.restrict(&leaf_volume_with(h, t, patch)));
        self.ancestors.insert(t, sub);
    }
}

/// `P` for one frame: the view's eye, `cos ε_d`, and the ray subsets carried from pass to
/// pass.
#[derive(Debug)]
pub(crate) struct Predicate<R> {
    eye: DVec3,
    cos_eps: f64,
    cull_back_facing: bool,
    criterion: Criterion,
    rays: RaySubsets<R>,
}

/// What one evaluation of `P` found.
#[derive(Debug, Default)]
pub(crate) struct Selection {
    /// `T̂^k` below the level cap, in the order of the fresh leaves.
    pub(crate) selected: Vec<u32>,
    /// Leaves with `P = 1` at the level cap.
    pub(crate) held_at_max_level: usize,
}

impl<R: RaySet> Predicate<R> {
    /// `P` for `view` by `criterion`; with `cull_back_facing`, leaves whose patch faces
    /// away from the eye are not selected (closed meshes only, the caller decides).
    pub(crate) fn new<V: View<Rays = R>>(
        view: &V,
        criterion: Criterion,
        cull_back_facing: bool,
    ) -> Self {
        Self {
            eye: view.eye(),
            cos_eps: view.angular_resolution().cos(),
            cull_back_facing,
            criterion,
            rays: RaySubsets::new(view.rays()),
        }
    }

    /// Evaluates `P` on the leaves among the triangles `fresh`, in parallel; keeps the ray
    /// subsets of the selected leaves for their children.
    pub(crate) fn select<V: View<Rays = R>>(
        &mut self,
        h: &Hierarchy,
        view: &V,
        fresh: std::ops::Range<u32>,
        max_level: u8,
    ) -> Selection {
        let (eye, cos_eps, cull) = (self.eye, self.cos_eps, self.cull_back_facing);
        let paper = self.criterion == Criterion::Paper;
        // The paper's cheap half of P first, ε(t) > ε_d: most fresh leaves are small enough.
        let big: Vec<u32> = fresh
            .into_par_iter()
            .filter(|&t| {
                let tri = &h.tris[t as usize];
                tri.is_leaf() && (!paper || exceeds_angle(h, tri, eye, cos_eps))
            })
            .collect();
        // The parents' ray subsets: those left untested, then those of parents that were
        // split without being evaluated (`big` ascends, so siblings are adjacent).
        let mut parents: Vec<u32> = big.iter().filter_map(|&t| h.parent(t)).collect();
        parents.dedup();
        self.rays.make_untested(h, &parents);
        let mut patch = Patch::default();
        for &p in &parents {
            self.rays.ensure(h, p, &mut patch);
        }
        drop(parents);
        let rays = &self.rays;
        let criterion = &self.criterion;
        // Only the leaves some ray reaches are kept: each one's ray subset, beside it in
        // `big` (collected to its exact length at once: growing per thread cost 5 % of a
        // large render, most of it the kernel's zeroing of the fresh pages).
        let mut evaluated: Vec<Option<R>> = Vec::new();
        let mut untested: Vec<bool> = Vec::new();
        // The paper's rays half of `P` holds without the volume where a ray of the parent's
        // passes through the leaf's limit corners' triangle: the triangle lies in the convex
        // hull of the limit patch, and so in every convex volume that holds the patch.
        let may_skip = paper && !cull;
        // Then only the volume reads the fans, and Loop's reads only their rings: a leaf
        // reads those its siblings gathered just before (`recent_rings.rs`).
        let recall_rings = may_skip && h.scheme == Scheme::Loop;
        big.par_iter()
            .map_init(
                || {
                    (
                        Patch::default(),
                        Vec::new(),
                        Fan::default(),
                        RecentRings::default(),
                    )
                },
                |(patch, scratch, fan, rings), &t| {
                    let tri = &h.tris[t as usize];
                    let Some(parent_rays) = rays.of_parent(h, t) else {
                        return (None, false);
                    };
                    if may_skip && parent_rays.passes_through(map3(tri.v, |lv| h.limit_of(lv))) {
                        return (Some(parent_rays), true);
                    }
                    let recalled = if recall_rings {
                        loop_volume_recalling(h, t, fan, rings)
                    } else {
                        None
                    };
                    let (volume, source) = match recalled {
                        Some(volume) => (volume, t),
                        None => volume_and_source(h, t, patch),
                    };
                    let at = &h.tris[source as usize];
                    // The paper's criterion culls by the control faces alone: culled, its
                    // leaves are not refined even where they cast a shadow's edge, and the
                    // normal cone would leave more of those coarse.
                    match criterion {
                        Criterion::Paper if cull && faces_away(h, patch, &volume, eye, scratch) => {
                            return (None, false);
                        }
                        Criterion::Paper => {}
                        Criterion::Error(c) => {
                            // The normal cone, made once: culling, the terminator and the
                            // error rules all read it.
                            let cone = NormalCone::of(h, tri, at, patch);
                            let hidden = cull
                                && back_facing(h, patch, cone.as_ref(), &volume, view, scratch);
                            let pixel = view.pixel_size(&volume);
                            // A leaf no frame ray sees, facing away from the eye or behind
                            // the first surface, is seen only through the edge of the
                            // shadow it casts, if it lies on a light's terminator: its
                            // distance from the limit surface moves that edge on the
                            // surface it falls on, which is held to the tolerance of a
                            // surface facing the eye.
                            let casts_shadow_edge =
                                |patch: &mut Patch, scratch: &mut Vec<DVec3>| {
                                    cone.as_ref()
                                        .is_none_or(|cone| cone.on_terminator(&c.lights))
                                        && geometric_bound(
                                            h,
                                            t,
                                            source,
                                            patch,
                                            scratch,
                                            c.geometry_pixels * pixel,
                                        )
                                        .is_none_or(|g| g > c.geometry_pixels * pixel)
                                };
                            // A leaf whose cone cannot be made is split.
                            let shows = if hidden {
                                casts_shadow_edge(patch, scratch)
                            } else {
                                cone.as_ref().is_none_or(|cone| {
                                    shows_error(h, t, source, cone, patch, c, view, pixel, scratch)
                                })
                            };
                            if !shows {
                                return (None, false);
                            }
                            let Some(sub) = parent_rays.restrict(&volume) else {
                                return (None, false);
                            };
                            if !hidden
                                && sub.occluded(&volume)
                                && !casts_shadow_edge(patch, scratch)
                            {
                                return (None, false);
                            }
                            return (Some(sub), false);
                        }
                    }
                    (parent_rays.restrict(&volume), false)
                },
            )
            .unzip_into_vecs(&mut evaluated, &mut untested);
        // The leaves some ray reaches and that are below `max_level` are selected; the
        // others some ray reaches are held there. Only the selected leaves' subsets are
        // needed again (by their children; the others are recomputed from the root if a
        // leaf is split later), and they stay in `evaluated`, found through `keep`'s table
        // (`big` ascends). Moved out into a list of their own (a parallel unzip), they had
        // cost the bunny's largest pass at 1080p 0.22 s on one thread, 0.15 s on two,
        // against 0.08 and 0.04 s so.
        let reached = evaluated.par_iter().filter(|sub| sub.is_some()).count();
        let below = |t: u32| h.tris[t as usize].level < max_level;
        let selected: Vec<u32> = big
            .par_iter()
            .zip(&evaluated)
            .filter(|&(&t, sub)| sub.is_some() && below(t))
            .map(|(&t, _)| t)
            .collect();
        self.rays.keep(&big, evaluated, &untested, below);
        Selection {
            held_at_max_level: reached - selected.len(),
            selected,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{AdaptiveOptions, AdaptiveRefiner, Creases, EverythingView, refine_uniform};
    use subtrace_fixtures as fx;
    use subtrace_mesh::{BuildOptions, FaceId, HalfEdgeMesh};

    /// A ray set that only carries a tag.
    #[derive(Clone, Debug, PartialEq)]
    struct Tag(u32);

    impl RaySet for Tag {
        fn restrict(&self, _: &BoundingVolume) -> Option<Self> {
            Some(self.clone())
        }
    }

    #[test]
    fn kept_subsets_are_found_by_id() {
        let mut r = RaySubsets::new(Tag(0));
        let all = |_| true;
        r.keep(
            &[7, 40, 1000],
            vec![Some(Tag(2)), Some(Tag(1)), Some(Tag(3))],
            &[false; 3],
            all,
        );
        assert_eq!(r.get(7), Some(Some(&Tag(2))));
        assert_eq!(r.get(40), Some(Some(&Tag(1))));
        assert_eq!(r.get(1000), Some(Some(&Tag(3))));
        for t in [0, 6, 8, 999, 1001, u32::MAX] {
            assert_eq!(r.get(t), None, "{t}");
        }
        // Ancestors beside them, with or without rays.
        r.ancestors.insert(5, None);
        r.ancestors.insert(41, Some(Tag(4)));
        assert_eq!(r.get(5), Some(None));
        assert_eq!(r.get(41), Some(Some(&Tag(4))));
        // Keeping anew forgets everything before.
        r.keep(&[3], vec![Some(Tag(5))], &[false], all);
        assert_eq!(r.get(3), Some(Some(&Tag(5))));
        for t in [5, 7, 41] {
            assert_eq!(r.get(t), None, "{t}");
        }
        r.keep(&[], Vec::new(), &[], all);
        assert_eq!(r.get(3), None);
        // Neither the leaves no ray reaches nor those the filter leaves out are kept.
        r.keep(
            &[2, 4, 6],
            vec![Some(Tag(2)), None, Some(Tag(6))],
            &[false; 3],
            |t| t != 6,
        );
        assert_eq!(r.get(2), Some(Some(&Tag(2))));
        assert_eq!(r.get(4), None);
        assert_eq!(r.get(6), None);
        // Ascending ids over several blocks of the table, filled in parallel; every third
        // one left out.
        let ids: Vec<u32> = (9..3 * PLACE_BLOCK as u32).step_by(7).collect();
        let tags = ids.iter().map(|&t| Some(Tag(t))).collect();
        r.keep(&ids, tags, &vec![false; ids.len()], |t| t % 3 != 0);
        for t in 0..3 * PLACE_BLOCK as u32 + 9 {
            let want = (t >= 9 && (t - 9) % 7 == 0 && t < 3 * PLACE_BLOCK as u32 && t % 3 != 0)
                .then_some(t);
            assert_eq!(r.get(t).map(|s| s.unwrap().0), want, "{t}");
        }
    }

    proptest::proptest! {
        #![proptest_config(fx::proptest_config(2000))]

        /// The squared test without square roots says what the angles say, away from the
        /// rounding at `ε_d` itself.
        #[test]
        fn corners_are_apart_where_their_widest_angle_exceeds_eps(
            c in proptest::array::uniform3(proptest::array::uniform3(-1e3f64..1e3)),
            scale in -12i32..12,
            at_eye in 0usize..6,
            eps in 1e-6f64..1.5,
        ) {
            let s = 2f64.powi(scale);
            let mut d = c.map(|p| DVec3::from_array(p) * s);
            if at_eye < 3 {
                d[at_eye] = DVec3::ZERO;
            }
            let got = apart(d, eps.cos());
            if at_eye < 3 {
                proptest::prop_assert!(got, "a corner at the eye");
            } else {
                let widest = widest_angle(d);
                if (widest - eps).abs() > 1e-9 * eps.max(1.0) {
                    proptest::prop_assert_eq!(got, widest > eps, "widest {} eps {}", widest, eps);
                }
            }
        }
    }

    #[test]
    fn directions_a_pixel_apart_are_told_from_those_just_inside() {
        // One pixel of a 1080-line, 40° view; corners far off, at an angle of 1.001 and
        // 0.999 pixels.
        let eps = 40f64.to_radians() / 1080.0;
        for (k, want) in [(1.001, true), (0.999, false)] {
            let a = DVec3::new(0.0, 0.0, 5e4);
            let b = DVec3::new((eps * k).tan() * 5e4, 0.0, 5e4);
            assert_eq!(apart([a, b, a], eps.cos()), want, "{k}");
        }
    }

    /// A ray set that remembers the volumes it was restricted by (their boxes' bits), after
    /// a tag.
    #[derive(Clone, Debug, PartialEq)]
    struct Trail(Vec<[u64; 6]>);

    fn bits(v: &BoundingVolume) -> [u64; 6] {
        let [a, b, c] = v.min.to_array().map(f64::to_bits);
        let [d, e, f] = v.max.to_array().map(f64::to_bits);
        [a, b, c, d, e, f]
    }

    impl RaySet for Trail {
        fn restrict(&self, volume: &BoundingVolume) -> Option<Self> {
            let mut trail = self.0.clone();
            trail.push(bits(volume));
            Some(Trail(trail))
        }
    }

    #[test]
    fn untested_subsets_are_made_from_their_rays_and_volume_when_a_child_asks() {
        let r =
            crate::adaptive::randomly_split_refiner(&fx::perturbed(fx::torus(6, 4), 2, 0.1), 60, 9);
        let h = r.hierarchy();
        let parents: Vec<u32> = (0..h.num_tris() as u32)
            .filter(|&t| !h.tris[t as usize].is_leaf())
            .collect();
        assert!(parents.len() > 40, "{} split", parents.len());
        // Each parent's rays tagged with its id; two of three left untested.
        let tag = |p: u32| [u64::from(p); 6];
        let untested: Vec<bool> = parents.iter().map(|&p| p % 3 != 0).collect();
        let mut subsets = RaySubsets::new(Trail(Vec::new()));
        subsets.keep(
            &parents,
            parents.iter().map(|&p| Some(Trail(vec![tag(p)]))).collect(),
            &untested,
            |_| true,
        );
        // The children of every parent but every fifth ask.
        let asks = |i: usize| i % 5 != 4;
        let asked: Vec<u32> = (0..parents.len())
            .filter(|&i| asks(i))
            .map(|i| parents[i])
            .collect();
        subsets.make_untested(h, &asked);
        for (i, &p) in parents.iter().enumerate() {
            if untested[i] && !asks(i) {
                let place = subsets.place[(p - subsets.first) as usize];
                assert!(
                    place & UNTESTED != 0,
                    "{p}: nobody asked, so still untested"
                );
                continue;
            }
            let mut want = vec![tag(p)];
            if untested[i] {
                want.push(bits(&leaf_volume(h, p)));
            }
            assert_eq!(subsets.get(p), Some(Some(&Trail(want))), "{p}");
        }
    }

    #[test]
    #[should_panic(expected = "the ids ascend")]
    fn subsets_are_kept_only_for_ascending_ids() {
        RaySubsets::new(Tag(0)).keep(
            &[40, 7],
            vec![Some(Tag(1)), Some(Tag(2))],
            &[false; 2],
            |_| true,
        );
    }

    #[test]
    fn a_leaf_found_back_facing_faces_away_three_levels_deeper() {
        // Every leaf of a mesh refined to level 2, seen from random eyes: where
        // `back_facing` says it faces away, every limit normal of uniform subdivision three
        // levels below it points away from the eye. Both of its tests are estimates; this
        // is their check, and the normal cone must cull leaves the control cone refuses.
        let soups = [
            fx::perturbed(fx::icosphere(1), 3, 0.2),
            fx::perturbed(fx::torus(8, 5), 4, 0.1),
        ];
        let (mut by_cone, mut checked) = (0, 0);
        for soup in soups {
            let (mesh, _) =
                HalfEdgeMesh::build(&soup.positions, &soup.triangles, &BuildOptions::default())
                    .unwrap();
            let level = 2u8;
            let mut r = AdaptiveRefiner::new(
                &mesh,
                Scheme::Loop,
                &Creases::none(),
                AdaptiveOptions {
                    max_level: level,
                    ..AdaptiveOptions::default()
                },
            );
            r.refine(&EverythingView {
                eye: DVec3::splat(1e3),
                epsilon: 0.0,
            });
            let h = r.hierarchy();
            let deep = 3u8;
            let u = refine_uniform(
                &mesh,
                Scheme::Loop,
                usize::from(level + deep),
                &Creases::none(),
            );
            let (limit, normals) = (u.limit_positions(), u.normals());
            let fine = &u.finest().mesh;
            let mut rng = fx::Rng::new(5);
            let mut patch = Patch::default();
            for _ in 0..6 {
                let dir = DVec3::new(rng.unit() - 0.5, rng.unit() - 0.5, rng.unit() - 0.5);
                let view = EverythingView {
                    eye: dir.normalize() * (3.0 + 6.0 * rng.unit()),
                    epsilon: 1e-3,
                };
                for (t, tri) in h.leaves() {
                    let (volume, source) = volume_and_source(h, t, &mut patch);
                    let at = &h.tris[source as usize];
                    let control = faces_away(h, &patch, &volume, view.eye, &mut Vec::new());
                    let cone = NormalCone::of(h, tri, at, &mut patch);
                    if !back_facing(h, &patch, cone.as_ref(), &volume, &view, &mut Vec::new()) {
                        continue;
                    }
                    by_cone += usize::from(!control);
                    let span = 1u64 << (2 * deep);
                    let f = h.canonical_index(t);
                    for g in f * span..(f + 1) * span {
                        for v in fine.face_vertices(FaceId(g as u32)) {
                            let (p, n) = (limit[v.idx()], normals[v.idx()]);
                            assert!(
                                n.dot(p - view.eye) > 0.0,
                                "leaf {t} found back-facing from {}, yet its surface faces the eye at {p}",
                                view.eye
                            );
                            checked += 1;
                        }
                    }
                }
            }
        }
        assert!(
            by_cone > 20 && checked > 10_000,
            "{by_cone} by the normal cone, {checked} checks"
        );
    }
}
