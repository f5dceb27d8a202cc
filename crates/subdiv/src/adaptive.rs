//! Non-uniform subdivision, `T^{k+1} = F(Q(T^k))` (ALGORITHM.md §2–4): each pass evaluates
//! the predicate `P` on the leaves, gathers `T̂^k`, extends it by the local areas `D(t)` to
//! `Q(T^k)`, and splits `Q(T^k)` under the existence rule, whose recursive closure splits
//! coarser triangles first where a neighbour is missing.
//!
//! `P(t) = 1` iff `ε(t) > ε_d` (the largest angle at the eye between two of `t`'s corners,
//! taken on the limit surface for Loop, at their positions for the butterfly) and some ray
//! of the frame hits `B(t)`. Each leaf keeps the subset of the frame's rays that hit its
//! volume, restricted from its parent's, so the ray work grows with rays × depth.
//!
//! A leaf's `P` depends only on the leaf, so evaluating it once, in the pass after the leaf
//! was made, is the same as evaluating every leaf in every pass.

use std::time::{Duration, Instant};

use glam::DVec3;
use rayon::prelude::*;
use rustc_hash::FxHashMap;
use subtrace_mesh::HalfEdgeMesh;

use crate::bounds::BoundingVolume;
use crate::creases::Creases;
use crate::hierarchy::{Fan, Hierarchy, LevelVertex, NONE, Tri, Vertex};
use crate::patch::{self, Patch};
use crate::scheme::Scheme;
use crate::tessellation::Tessellation;
use crate::view::{RaySet, View};

/// Options of [`AdaptiveRefiner`].
#[derive(Clone, Debug, PartialEq)]
pub struct AdaptiveOptions {
    /// No triangle is split beyond this level. Default: 16.
    pub max_level: u8,
    /// Refinement stops once the leaves reach this many triangles. Default: 20 million
    /// (about 3.6 GB of hierarchy and tessellation at the measured ~180 bytes per triangle).
    pub max_triangles: usize,
    /// Beyond the paper: on a closed mesh, do not refine a leaf whose patch faces wholly
    /// away from the eye (see [`faces_away`]). Off by default: shadow and mirror rays still
    /// see the back of a surface.
    pub cull_back_facing: bool,
}

impl Default for AdaptiveOptions {
    fn default() -> Self {
        Self {
            max_level: 16,
            cull_back_facing: false,
            max_triangles: 20_000_000,
        }
    }
}

/// The figures of one pass.
#[derive(Clone, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct IterationStats {
    /// Leaves before the pass.
    pub leaves: usize,
    /// `|T̂^k|`: leaves with `P = 1`.
    pub selected: usize,
    /// `|Q(T^k)|`: selected leaves and their local areas.
    pub split: usize,
    /// `|Q(T^k)| − |T̂^k|`: split only for their neighbours' sake.
    pub redundancy: usize,
    /// Coarser triangles split first by the existence rule.
    pub closure: usize,
}

/// Why refinement stopped.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub enum StopReason {
    /// No leaf satisfies `P`.
    #[default]
    Converged,
    /// Leaves that satisfied `P` were at `max_level`.
    MaxLevel,
    /// The leaves reached `max_triangles`.
    MaxTriangles,
}

/// The figures of one refinement.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct RefineStats {
    /// One entry per pass.
    pub iterations: Vec<IterationStats>,
    /// Why it stopped.
    pub stop: StopReason,
    /// Leaves at the end.
    pub leaves: usize,
    /// The deepest level of a leaf.
    pub deepest_level: u8,
    /// Base triangles.
    pub base_triangles: usize,
    /// Leaves with `P = 1` left unsplit because of `max_level`.
    pub held_at_max_level: usize,
    /// Bytes held by the hierarchy.
    pub bytes: usize,
    /// Time spent evaluating `P` (bounding volumes, ray subsets, angles).
    #[serde(with = "secs")]
    pub time_predicate: Duration,
    /// Time spent splitting (with positions, limits and normals of new vertices).
    #[serde(with = "secs")]
    pub time_split: Duration,
}

impl RefineStats {
    /// `4^k · n0` at the deepest level: what uniform subdivision to that level makes.
    pub fn uniform_triangles_at_deepest(&self) -> u128 {
        (self.base_triangles as u128) << (2 * u32::from(self.deepest_level))
    }
}

mod secs {
    pub fn serialize<S: serde::Serializer>(
        d: &std::time::Duration,
        s: S,
    ) -> Result<S::Ok, S::Error> {
        s.serialize_f64(d.as_secs_f64())
    }
}

/// Adaptive refinement of one mesh under one scheme.
#[derive(Clone, Debug)]
pub struct AdaptiveRefiner {
    hierarchy: Hierarchy,
    /// Whether the base mesh is closed (back-face culling applies only then).
    closed: bool,
    options: AdaptiveOptions,
    /// Leaves made since the last pass (to evaluate next).
    fresh: Vec<u32>,
    /// Number of leaves.
    leaves: usize,
}

impl AdaptiveRefiner {
    /// The level-0 hierarchy of `mesh` with limit positions and normals of its vertices.
    pub fn new(
        mesh: &HalfEdgeMesh,
        scheme: Scheme,
        creases: &Creases,
        options: AdaptiveOptions,
    ) -> Self {
        let mut hierarchy = Hierarchy::new(mesh, scheme, creases);
        // Limits of the base vertices, from their level-0 fans.
        let mut corner_of = vec![(NONE, 0u8); mesh.num_vertices()];
        for (t, tri) in hierarchy.tris.iter().enumerate() {
            for (c, &lv) in tri.v.iter().enumerate() {
                if corner_of[lv as usize].0 == NONE {
                    corner_of[lv as usize] = (t as u32, c as u8);
                }
            }
        }
        let h = &hierarchy;
        let limits: Vec<(DVec3, DVec3)> = corner_of
            .par_iter()
            .enumerate()
            .map_init(Fan::default, |fan, (v, &(t, c))| {
                if t == NONE || !h.fan(t, c as usize, fan) {
                    let p = h.pos(v as u32);
                    return (p, DVec3::ZERO);
                }
                patch::vertex_limit(h, fan)
            })
            .collect();
        for (v, (limit, normal)) in limits.into_iter().enumerate() {
            hierarchy.vertices[v].limit = limit;
            hierarchy.vertices[v].normal = normal;
        }
        let n = hierarchy.tris.len();
        Self {
            hierarchy,
            closed: mesh.is_closed(),
            options,
            fresh: (0..n as u32).collect(),
            leaves: n,
        }
    }

    /// The hierarchy.
    pub fn hierarchy(&self) -> &Hierarchy {
        &self.hierarchy
    }

    /// The number of leaves.
    pub fn leaf_count(&self) -> usize {
        self.leaves
    }

    /// Refines for one frame: passes of `T^{k+1} = F(Q(T^k))` until no leaf satisfies `P`
    /// or a budget stops it.
    ///
    /// Each leaf's `P` is evaluated once, in the pass after it is made; a second call with
    /// another view therefore refines nothing more. Use one refiner per frame.
    pub fn refine<V: View>(&mut self, view: &V) -> RefineStats {
        let mut stats = RefineStats {
            base_triangles: self.hierarchy.base_count(),
            ..RefineStats::default()
        };
        let eye = view.eye();
        let eps = view.angular_resolution();
        let cos_eps = eps.cos();
        // Ray subsets of triangles that may still be needed by their children.
        let mut rays: FxHashMap<u32, Option<V::Rays>> = FxHashMap::default();
        let root = view.rays();
        loop {
            let t0 = Instant::now();
            // Fresh triangles split again in the same pass are not leaves any more.
            let mut fresh = std::mem::take(&mut self.fresh);
            fresh.retain(|&t| self.hierarchy.tris[t as usize].is_leaf());
            // The cheap half of P first, ε(t) > ε_d: most fresh leaves are small enough.
            let h = &self.hierarchy;
            let big: Vec<u32> = fresh
                .par_iter()
                .copied()
                .filter(|&t| exceeds_angle(h, &h.tris[t as usize], eye, cos_eps))
                .collect();
            // Ray subsets of parents that were split without being evaluated.
            let mut last = NONE;
            for &t in &big {
                let p = self.hierarchy.tris[t as usize].parent;
                if p != NONE && p != last {
                    self.ensure_rays(p, &root, &mut rays);
                    last = p;
                }
            }
            let h = &self.hierarchy;
            let cull = self.options.cull_back_facing && self.closed;
            // Only the leaves some ray reaches are kept.
            let evaluated: Vec<(u32, V::Rays)> = big
                .par_iter()
                .map_init(Patch::default, |patch, &t| {
                    let tri = &h.tris[t as usize];
                    let parent_rays = if tri.parent == NONE {
                        Some(root.clone())
                    } else {
                        rays.get(&tri.parent).cloned().flatten()
                    }?;
                    let volume = leaf_volume(h, t, patch);
                    if cull && faces_away(h, patch, &volume, eye) {
                        return None;
                    }
                    parent_rays.restrict(&volume).map(|sub| (t, sub))
                })
                .flatten()
                .collect();
            drop(big);
            // Only the selected leaves' subsets are needed again (by their children); the
            // others are recomputed from the root if a leaf is split later.
            rays.clear();
            let mut selected = Vec::new();
            for (t, sub) in evaluated {
                let sub = Some(sub);
                if self.hierarchy.tris[t as usize].level < self.options.max_level {
                    selected.push(t);
                    rays.insert(t, sub);
                } else {
                    stats.held_at_max_level += 1;
                }
            }
            stats.time_predicate += t0.elapsed();
            if selected.is_empty() {
                stats.stop = if stats.held_at_max_level > 0 {
                    StopReason::MaxLevel
                } else {
                    StopReason::Converged
                };
                break;
            }
            let t1 = Instant::now();
            let mut it = IterationStats {
                leaves: self.leaves,
                selected: selected.len(),
                ..IterationStats::default()
            };
            let stopped = self.pass(&selected, &mut it);
            stats.time_split += t1.elapsed();
            stats.iterations.push(it);
            if stopped {
                stats.stop = StopReason::MaxTriangles;
                break;
            }
        }
        stats.leaves = self.leaves;
        let h = &self.hierarchy;
        stats.deepest_level = h
            .tris
            .iter()
            .filter(|t| t.is_leaf())
            .map(|t| t.level)
            .max()
            .unwrap_or(0);
        stats.bytes = h.tris.capacity() * size_of::<Tri>()
            + h.level_vertices.capacity() * size_of::<LevelVertex>()
            + h.vertices.capacity() * size_of::<Vertex>();
        stats
    }

    /// Computes (and keeps) the ray subset of `t` and of its ancestors as needed.
    fn ensure_rays<R: RaySet>(&self, t: u32, root: &R, rays: &mut FxHashMap<u32, Option<R>>) {
        if rays.contains_key(&t) {
            return;
        }
        let h = &self.hierarchy;
        let p = h.tris[t as usize].parent;
        let parent_rays = if p == NONE {
            Some(root.clone())
        } else {
            self.ensure_rays(p, root, rays);
            rays.get(&p).cloned().flatten()
        };
        let mut patch = Patch::default();
        let sub = parent_rays.and_then(|r| r.restrict(&leaf_volume(h, t, &mut patch)));
        rays.insert(t, sub);
    }

    /// One pass: split `Q` of the selected leaves. Returns `true` if `max_triangles` stopped
    /// it.
    fn pass(&mut self, selected: &[u32], it: &mut IterationStats) -> bool {
        let mut q: Vec<u32> = Vec::new();
        let mut splitter = Splitter::default();
        for &t in selected {
            // Make D(t) exist, then gather its leaves from t's fans.
            if self.ensure_fans(t, &mut splitter, it) {
                self.unmark(&q);
                return true;
            }
            for fan in &splitter.patch.fans {
                for &(u, _) in &fan.tris {
                    let tri = &mut self.hierarchy.tris[u as usize];
                    if !tri.marked && tri.is_leaf() {
                        tri.marked = true;
                        q.push(u);
                    }
                }
            }
        }
        // Q is in a deterministic order (selected leaves in order, their fans in order).
        self.unmark(&q);
        it.split = q.len();
        it.redundancy = q.len() - it.selected;
        for &u in &q {
            if self.hierarchy.tris[u as usize].is_leaf()
                && (self.ensure_fans(u, &mut splitter, it) || self.split_gathered(u, &mut splitter))
            {
                return true;
            }
        }
        false
    }

    fn unmark(&mut self, q: &[u32]) {
        for &u in q {
            self.hierarchy.tris[u as usize].marked = false;
        }
    }

    /// Makes every triangle that shares a vertex with `t` exist at `t`'s level by splitting,
    /// recursively and coarsest first, the leaves the existence rule names. On return
    /// (`false`), `splitter.patch` holds `t`'s fans. Returns `true` if `max_triangles`
    /// stopped it.
    fn ensure_fans(&mut self, t: u32, splitter: &mut Splitter, it: &mut IterationStats) -> bool {
        loop {
            if splitter.patch.gather(&self.hierarchy, t) {
                return false;
            }
            let mut missing = Vec::new();
            let mut fan = Fan::default();
            self.hierarchy.missing_for(t, &mut missing, &mut fan);
            debug_assert!(
                !missing.is_empty(),
                "an incomplete fan names what is missing"
            );
            for &q in &missing {
                if !self.hierarchy.tris[q as usize].is_leaf() {
                    continue;
                }
                if self.ensure_fans(q, splitter, it) || self.split_gathered(q, splitter) {
                    return true;
                }
                it.closure += 1;
            }
        }
    }

    /// Splits leaf `t`, whose fans `splitter.patch` holds. Returns `true` if
    /// `max_triangles` forbids it.
    fn split_gathered(&mut self, t: u32, splitter: &mut Splitter) -> bool {
        if self.leaves + 3 > self.options.max_triangles {
            return true;
        }
        splitter.split(&mut self.hierarchy, t);
        let c = self.hierarchy.tris[t as usize].child;
        self.fresh.extend(c..c + 4);
        self.leaves += 3;
        false
    }

    /// Splits one leaf under the existence rule, splitting coarser triangles first where a
    /// neighbour is missing (the closure), without `P` or local areas. Returns the number of
    /// closure splits, or `None` if `t` is not a leaf or `max_triangles` stopped it.
    pub fn split_leaf(&mut self, t: u32) -> Option<usize> {
        if !self.hierarchy.tris.get(t as usize)?.is_leaf() {
            return None;
        }
        let mut splitter = Splitter::default();
        let mut it = IterationStats::default();
        if self.ensure_fans(t, &mut splitter, &mut it) || self.split_gathered(t, &mut splitter) {
            return None;
        }
        Some(it.closure)
    }

    /// The tessellation of the current leaves (see [`crate::tessellation`]).
    pub fn tessellate(&self) -> Tessellation {
        Tessellation::of(&self.hierarchy)
    }
}

/// `B(t)` of a leaf: from its own 1-ring when its fans are complete, otherwise from its
/// parent's (whose fans are complete by the existence rule) — a sub-patch lies in its
/// parent's patch.
pub fn leaf_volume(h: &Hierarchy, t: u32, patch: &mut Patch) -> BoundingVolume {
    let mut t = t;
    loop {
        let tri = &h.tris[t as usize];
        if patch.gather(h, t) || tri.parent == NONE {
            return patch::bounding_volume(h, tri, patch);
        }
        t = tri.parent;
    }
}

/// `ε(t)`: the largest angle at the eye between the directions to two of `t`'s corners
/// (limit positions).
pub fn angular_size(h: &Hierarchy, tri: &Tri, eye: DVec3) -> f64 {
    let d = tri.v.map(|lv| {
        (h.vertices[h.level_vertices[lv as usize].vertex as usize].limit - eye).normalize_or_zero()
    });
    let angle = |a: DVec3, b: DVec3| {
        // atan2 of |a×b| and a·b is accurate for small angles too.
        a.cross(b).length().atan2(a.dot(b))
    };
    angle(d[0], d[1])
        .max(angle(d[1], d[2]))
        .max(angle(d[2], d[0]))
}

/// Whether the patch whose corner fans `patch` holds faces wholly away from `eye`: the cone
/// of the unit normals of the control faces around its corners (axis `a`, half-angle `θ`)
/// and the cone of directions from the eye to its volume (axis `v`, half-angle `φ`) satisfy
/// `∠(a, v) + θ + φ < 90°`, so every normal points away from every line of sight.
///
/// The control faces' normal cone is the usual estimate of the limit patch's normals, not a
/// proven bound; the test widens it by a quarter, and refuses (returns `false`) when the
/// cone is wider than 60° or the eye is inside the volume's bounding sphere.
pub fn faces_away(h: &Hierarchy, patch: &Patch, volume: &BoundingVolume, eye: DVec3) -> bool {
    let mut normals = Vec::with_capacity(24);
    for fan in &patch.fans {
        let c = h.pos(fan.center);
        let n = fan.ring.len();
        let faces = if fan.boundary { n.saturating_sub(1) } else { n };
        for j in 0..faces {
            let (a, b) = (h.pos(fan.ring[j]), h.pos(fan.ring[(j + 1) % n]));
            match (a - c).cross(b - c).try_normalize() {
                Some(f) => normals.push(f),
                None => return false,
            }
        }
    }
    let Some(axis) = normals.iter().copied().sum::<DVec3>().try_normalize() else {
        return false;
    };
    let theta = 1.25
        * normals
            .iter()
            .map(|n| n.angle_between(axis))
            .fold(0.0f64, f64::max);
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

/// Whether `ε(t) > ε_d`, given `cos ε_d`: some pair of corner directions is further apart.
/// The same test as [`angular_size`]` > ε_d` without the inverse trigonometry.
pub fn exceeds_angle(h: &Hierarchy, tri: &Tri, eye: DVec3, cos_eps: f64) -> bool {
    let d = tri.v.map(|lv| {
        (h.vertices[h.level_vertices[lv as usize].vertex as usize].limit - eye).normalize_or_zero()
    });
    d[0].dot(d[1]) < cos_eps || d[1].dot(d[2]) < cos_eps || d[2].dot(d[0]) < cos_eps
}

/// Reusable buffers for splitting.
#[derive(Debug, Default)]
struct Splitter {
    patch: Patch,
}

impl Splitter {
    /// The 1-to-4 split of leaf `t`, whose complete fans `self.patch` holds: level-`k + 1`
    /// positions of its corners (if not made yet) and of its edge points (shared with a split neighbour, or new with their limit
    /// and normal), four children, links.
    fn split(&mut self, h: &mut Hierarchy, t: u32) {
        let tri = h.tris[t as usize];
        debug_assert!(tri.is_leaf());
        debug_assert!(
            self.patch.fans[0].center == tri.v[0] && self.patch.fans[2].center == tri.v[2]
        );
        let mut up = [0u32; 3];
        for (i, slot) in up.iter_mut().enumerate() {
            let lv = tri.v[i];
            *slot = match h.up(lv) {
                Some(u) => u,
                None => {
                    let pos = patch::vertex_point(h, &self.patch.fans[i]);
                    let vertex = h.level_vertices[lv as usize].vertex;
                    let id = h.level_vertices.len() as u32;
                    h.level_vertices.push(LevelVertex {
                        pos,
                        vertex,
                        up: NONE,
                    });
                    h.level_vertices[lv as usize].up = id;
                    id
                }
            };
        }
        let mut mid = [0u32; 3];
        for (j, slot) in mid.iter_mut().enumerate() {
            *slot = match h.shared_midpoint(t, j) {
                Some(m) => m,
                None => {
                    let pos = patch::edge_point(h, &tri, &self.patch, j);
                    let (limit, normal) = patch::edge_point_limit(h, &tri, &self.patch, j, pos);
                    let vertex = h.vertices.len() as u32;
                    h.vertices.push(Vertex {
                        level: tri.level + 1,
                        limit,
                        normal,
                    });
                    let id = h.level_vertices.len() as u32;
                    h.level_vertices.push(LevelVertex {
                        pos,
                        vertex,
                        up: NONE,
                    });
                    id
                }
            };
        }
        let first = h.tris.len() as u32;
        let child = |v: [u32; 3]| Tri {
            v,
            nbr: [NONE; 3],
            child: NONE,
            parent: t,
            base: tri.base,
            level: tri.level + 1,
            boundary: 0,
            crease: 0,
            marked: false,
        };
        let [a, b, c] = up;
        let [ab, bc, ca] = mid;
        h.tris.extend([
            child([a, ab, ca]),
            child([ab, b, bc]),
            child([ca, bc, c]),
            child([ab, bc, ca]),
        ]);
        h.tris[t as usize].child = first;
        h.link_children(t);
    }
}
