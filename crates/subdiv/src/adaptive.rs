//! Non-uniform subdivision, `T^{k+1} = F(Q(T^k))` (`docs/algorithm.md`, "Notation" to
//! "The existence rule"): each pass evaluates the predicate `P` on the fresh leaves
//! ([`crate::predicate`]), gathers `T̂^k`, extends it by the local areas `D(t)` to
//! `Q(T^k)` and splits `Q(T^k)` under the existence rule (`local_area.rs`), one leaf
//! at a time (`split.rs`). This file keeps the loop, its options and its statistics.

use std::time::{Duration, Instant};

use glam::DVec3;
use rayon::prelude::*;
use subtrace_mesh::HalfEdgeMesh;

use crate::creases::Creases;
use crate::enclosure::Enclosure;
use crate::fan::Fan;
use crate::hierarchy::{Hierarchy, NONE, Sides};
use crate::image_error::Criterion;
use crate::limit::{vertex_limit, vertex_sides};
use crate::predicate::Predicate;
use crate::scheme::Scheme;
use crate::split::Growth;
use crate::tessellation::Tessellation;
use crate::view::View;

/// Options of [`AdaptiveRefiner`].
#[derive(Clone, Debug, PartialEq)]
pub struct AdaptiveOptions {
    /// No triangle is split beyond this level. Default: 12.
    pub max_level: u8,
    /// Refinement stops once the leaves reach this many triangles. Default: 20 million
    /// (about 3.6 GB of hierarchy and tessellation at the measured ~180 bytes per triangle).
    pub max_triangles: usize,
    /// Beyond the paper: on a closed mesh, do not refine a leaf whose patch faces wholly
    /// away from the eye (a normal-cone test, `docs/algorithm.md`, "Back-face culling").
    /// Off by default: shadow and mirror rays still see the back of a surface.
    pub cull_back_facing: bool,
    /// What `P` splits by: the paper's angular size (the default) or the image error.
    pub criterion: Criterion,
    /// Whether a selected leaf is split with its local area `D(t)`, as the paper's eq. 8
    /// does (the default), or alone, its neighbours split by the existence rule's closure
    /// only when a child of it is selected in turn (beyond the paper; `docs/algorithm.md`,
    /// "The local subdivision area D").
    pub local_areas: bool,
}

impl Default for AdaptiveOptions {
    fn default() -> Self {
        Self {
            max_level: 12,
            cull_back_facing: false,
            max_triangles: 20_000_000,
            criterion: Criterion::Paper,
            local_areas: true,
        }
    }
}

/// The figures of one pass.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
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
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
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
#[derive(Clone, Debug, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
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
    /// Bytes held by the hierarchy (and, on more than one thread, the splits' table of
    /// each triangle's place in the chunk of leaves whose points are made ahead).
    pub bytes: usize,
    /// Time spent evaluating `P` (bounding volumes, ray subsets, angles).
    #[cfg_attr(feature = "serde", serde(with = "secs"))]
    pub time_predicate: Duration,
    /// Time spent splitting (with positions, limits and normals of new vertices).
    #[cfg_attr(feature = "serde", serde(with = "secs"))]
    pub time_split: Duration,
}

impl RefineStats {
    /// `4^k · n0` at the deepest level: what uniform subdivision to that level makes.
    pub fn uniform_triangles_at_deepest(&self) -> u128 {
        (self.base_triangles as u128) << (2 * u32::from(self.deepest_level))
    }
}

#[cfg(feature = "serde")]
mod secs {
    pub fn serialize<S: serde::Serializer>(
        d: &std::time::Duration,
        s: S,
    ) -> Result<S::Ok, S::Error> {
        s.serialize_f64(d.as_secs_f64())
    }
}

/// Adaptive refinement of one mesh under one scheme.
#[derive(Debug)]
pub struct AdaptiveRefiner {
    pub(crate) growth: Growth,
    /// Whether the base mesh is closed (back-face culling applies only then).
    closed: bool,
    options: AdaptiveOptions,
    /// The figures of the passes so far.
    stats: RefineStats,
    /// Whether refinement has converged or been stopped by a budget.
    ended: bool,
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
        let limits: Vec<(DVec3, DVec3, Option<Sides>)> = corner_of
            .par_iter()
            .enumerate()
            .map_init(
                || (Fan::default(), Vec::new()),
                |(fan, scratch), (v, &(t, c))| {
                    if t == NONE || !fan.gather(h, t, c as usize) {
                        let p = h.pos(v as u32);
                        return (p, DVec3::ZERO, None);
                    }
                    let (limit, normal) = vertex_limit(h, fan, scratch);
                    // Level-0 triangles are the base triangles.
                    (limit, normal, vertex_sides(h, fan, scratch))
                },
            )
            .collect();
        for (v, (limit, normal, sides)) in limits.into_iter().enumerate() {
            hierarchy.vertices.limit[v] = limit;
            hierarchy.vertices.normal[v] = normal;
            if let Some(sides) = sides {
                hierarchy.sides.insert(v as u32, sides);
            }
        }
        Self {
            growth: Growth::new(hierarchy, options.max_triangles),
            closed: mesh.is_closed(),
            options,
            stats: RefineStats::default(),
            ended: false,
        }
    }

    /// The hierarchy.
    pub fn hierarchy(&self) -> &Hierarchy {
        &self.growth.hierarchy
    }

    /// The number of leaves.
    pub fn leaf_count(&self) -> usize {
        self.growth.leaves
    }

    /// Refines for one frame: passes of `T^{k+1} = F(Q(T^k))` until no leaf satisfies `P`
    /// or a budget stops it.
    ///
    /// Each leaf's `P` is evaluated once, in the pass after it is made; a second call with
    /// another view therefore refines nothing more. Use one refiner per frame.
    pub fn refine<V: View>(&mut self, view: &V) -> RefineStats {
        self.refine_observed(view, |_, _| {})
    }

    /// As [`AdaptiveRefiner::refine`], calling `after_pass` with each pass's figures and the
    /// number of leaves after it, as it ends (for progress reports).
    pub fn refine_observed<V: View>(
        &mut self,
        view: &V,
        after_pass: impl FnMut(&IterationStats, usize),
    ) -> RefineStats {
        self.refine_passes(view, usize::MAX, after_pass);
        self.stats()
    }

    /// Runs at most `passes` passes of [`AdaptiveRefiner::refine_observed`]; returns whether
    /// refinement has ended (no leaf satisfies `P`, or a budget stopped it). Until it has,
    /// a later call goes on where this one paused, with the leaves of its last pass still to
    /// be evaluated, possibly with another view of the same frame: one that knows more of
    /// what its rays can see ([`RaySet::occluded`](crate::RaySet::occluded)).
    pub fn refine_passes<V: View>(
        &mut self,
        view: &V,
        passes: usize,
        mut after_pass: impl FnMut(&IterationStats, usize),
    ) -> bool {
        if self.ended {
            return true;
        }
        let stats = &mut self.stats;
        let cull = self.options.cull_back_facing && self.closed;
        let mut predicate = Predicate::new(view, self.options.criterion.clone(), cull);
        for _ in 0..passes {
            let t0 = Instant::now();
            let fresh = self.growth.take_fresh();
            let selection =
                predicate.select(&self.growth.hierarchy, view, fresh, self.options.max_level);
            stats.held_at_max_level += selection.held_at_max_level;
            stats.time_predicate += t0.elapsed();
            let selected = selection.selected;
            if selected.is_empty() {
                stats.stop = if stats.held_at_max_level > 0 {
                    StopReason::MaxLevel
                } else {
                    StopReason::Converged
                };
                self.ended = true;
                break;
            }
            let t1 = Instant::now();
            let leaves = self.growth.leaves;
            let (counts, stopped) = self
                .growth
                .split_local_areas(&selected, self.options.local_areas);
            stats.time_split += t1.elapsed();
            let it = IterationStats {
                leaves,
                selected: selected.len(),
                split: counts.split,
                redundancy: counts.split.saturating_sub(selected.len()),
                closure: counts.closure,
            };
            after_pass(&it, self.growth.leaves);
            stats.iterations.push(it);
            if stopped {
                stats.stop = StopReason::MaxTriangles;
                self.ended = true;
                break;
            }
        }
        self.ended
    }

    /// Whether refinement has ended: no leaf satisfies `P`, or a budget stopped it.
    pub fn has_ended(&self) -> bool {
        self.ended
    }

    /// Lowers or raises `max_triangles` for the passes still to run (a caller sharing one
    /// memory budget among refiners paused by [`AdaptiveRefiner::refine_passes`]).
    pub fn set_max_triangles(&mut self, max_triangles: usize) {
        self.options.max_triangles = max_triangles;
        self.growth.max_triangles = max_triangles;
    }

    /// The figures of the passes run so far, with the leaves as they are now.
    pub fn stats(&self) -> RefineStats {
        let h = &self.growth.hierarchy;
        RefineStats {
            leaves: self.growth.leaves,
            deepest_level: h.deepest_level(),
            bytes: self.growth.bytes(),
            base_triangles: h.base_count(),
            ..self.stats.clone()
        }
    }

    /// The leaves as they are now and what later passes can make of them: their
    /// tessellation and each leaf's bounding volume (see [`Enclosure`]).
    pub fn enclosure(&self) -> Enclosure {
        Enclosure::of(&self.growth.hierarchy)
    }

    /// Splits one leaf under the existence rule, splitting coarser triangles first where a
    /// neighbour is missing (the closure), without `P` or local areas. Returns the number of
    /// closure splits, or `None` if `t` is not a leaf or `max_triangles` stopped it.
    pub fn split_leaf(&mut self, t: u32) -> Option<usize> {
        if !self.growth.hierarchy.tri(t)?.is_leaf() {
            return None;
        }
        let mut closure = 0;
        if self.growth.ensure_fans(t, &mut closure) || self.growth.split_gathered(t) {
            return None;
        }
        Some(closure)
    }

    /// The tessellation of the current leaves (see [`crate::tessellation`]).
    pub fn tessellate(&self) -> Tessellation {
        Tessellation::of(&self.growth.hierarchy)
    }

    /// [`AdaptiveRefiner::tessellate`], the refiner given up for it: the tessellation takes
    /// the hierarchy's limit positions and normals instead of copying them.
    pub fn into_tessellation(mut self) -> Tessellation {
        Tessellation::taking(&mut self.growth.hierarchy)
    }
}

/// A Loop refiner of `soup` after `splits` draws of a random triangle (seeded by `seed`),
/// each one a leaf split with its closure (a test's hierarchy of mixed levels).
#[cfg(test)]
pub(crate) fn randomly_split_refiner(
    soup: &subtrace_fixtures::Soup,
    splits: usize,
    seed: u64,
) -> AdaptiveRefiner {
    randomly_split_refiner_with(soup, |_| Creases::none(), splits, seed)
}

/// [`randomly_split_refiner`] with the creases `creases` tags on the soup's mesh.
#[cfg(test)]
pub(crate) fn randomly_split_refiner_with(
    soup: &subtrace_fixtures::Soup,
    creases: impl Fn(&HalfEdgeMesh) -> Creases,
    splits: usize,
    seed: u64,
) -> AdaptiveRefiner {
    let (mesh, _) = HalfEdgeMesh::build(
        &soup.positions,
        &soup.triangles,
        &subtrace_mesh::BuildOptions::default(),
    )
    .unwrap();
    let mut r = AdaptiveRefiner::new(
        &mesh,
        Scheme::Loop,
        &creases(&mesh),
        AdaptiveOptions::default(),
    );
    let mut rng = subtrace_fixtures::Rng::new(seed);
    for _ in 0..splits {
        let pick = (rng.next_u64() % r.hierarchy().num_tris() as u64) as u32;
        if r.hierarchy().tris[pick as usize].is_leaf() {
            r.split_leaf(pick).expect("a leaf splits");
        }
    }
    r
}
