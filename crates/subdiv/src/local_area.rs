//! The local area `D(t)` and the existence rule's closure (`docs/algorithm.md`, "The local
//! subdivision area D" and "The existence rule"): a selected leaf is split together with
//! every leaf that shares a vertex with it, and a triangle may be split only when every
//! triangle sharing a vertex with it exists at its level; where one is missing, the coarser
//! leaf that holds it is split first, recursively.

use crate::fan::Fan;
use crate::hierarchy::Hierarchy;
use crate::split::Growth;

/// The figures of one pass's local areas.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct LocalAreaCounts {
    /// `|Q(T^k)|`: the selected leaves and their local areas.
    pub(crate) split: usize,
    /// Coarser triangles split first by the closure.
    pub(crate) closure: usize,
}

/// The level-`k − 1` leaves that must be split before leaf `t` (level `k`) may be: those
/// holding a level-`k` triangle that shares a vertex with `t` and does not exist yet. Empty
/// when `t`'s fans are complete.
pub(crate) fn missing_for(h: &Hierarchy, t: u32, out: &mut Vec<u32>, fan: &mut Fan) {
    out.clear();
    let Some(p) = h.parent(t) else {
        return;
    };
    let index = t - h.tris[p as usize].child;
    for corner in 0..3 {
        if fan.gather(h, t, corner) {
            continue;
        }
        if index < 3 && corner == index as usize {
            // An even vertex: the parent's corner `index`. Every leaf of its fan at the
            // parent's level must be split.
            let complete = fan.gather(h, p, corner);
            debug_assert!(complete, "the parent's fan exists by the existence rule");
            for &(q, _) in &fan.tris {
                if h.tris[q as usize].is_leaf() {
                    out.push(q);
                }
            }
        } else {
            // An edge point of the parent: the neighbour across that edge must be split.
            let j = match (index, corner) {
                (0, 1) | (1, 0) | (3, 0) => 0,
                (1, 2) | (2, 1) | (3, 1) => 1,
                _ => 2,
            };
            if let Some((q, _)) = h.tris[p as usize].neighbour(j)
                && h.tris[q as usize].is_leaf()
            {
                out.push(q);
            }
        }
    }
    out.sort_unstable();
    out.dedup();
}

/// The triangles of a leaf's three corner fans, as [`Hierarchy::walk_fan`] lists them: all
/// the marking of `Q` needs (no ring, no crease bits, which [`Fan::gather`] makes too).
type Walks = [Vec<(u32, u8)>; 3];

/// Walks into `walks` the corner fans of `t` whose centres are not in `done` (leaving the
/// others' walks empty); `false` if one is incomplete.
fn walk_new_fans(h: &Hierarchy, t: u32, done: &Centres, walks: &mut Walks) -> bool {
    let v = h.tris[t as usize].v;
    (0..3).all(|c| {
        walks[c].clear();
        done.contains(v[c]) || h.walk_fan(t, c, &mut walks[c]).is_some()
    })
}

/// The level vertices whose complete fans the marking of a pass has read. Reading one again
/// adds no leaf to `Q`: its triangles all existed then (a fan's triangles are made only by
/// splits one level coarser, which a complete fan no longer waits for), every leaf among
/// them was marked, and a mark stays until its leaf is split. (Without local areas nothing
/// is read from a fan but whether it is complete, which it stays.)
#[derive(Debug, Default)]
struct Centres(Vec<u64>);

impl Centres {
    /// None yet, with room for `n` level vertices (more are made by the closure's splits).
    fn for_vertices(n: usize) -> Self {
        Self(Vec::with_capacity(n.div_ceil(64)))
    }

    fn contains(&self, lv: u32) -> bool {
        let (i, bit) = ((lv / 64) as usize, lv % 64);
        self.0.get(i).is_some_and(|w| w >> bit & 1 == 1)
    }

    fn insert(&mut self, lv: u32) {
        let (i, bit) = ((lv / 64) as usize, lv % 64);
        if i >= self.0.len() {
            self.0.resize(i + 1, 0);
        }
        self.0[i] |= 1 << bit;
    }
}

impl Growth {
    /// Makes every triangle that shares a vertex with `t` exist at `t`'s level by splitting,
    /// recursively and coarsest first, the leaves the existence rule names (the closure,
    /// counted in `closure`). On return (`false`), `self.splitter.patch` holds `t`'s fans.
    /// Returns `true` if `max_triangles` stopped it.
    pub(crate) fn ensure_fans(&mut self, t: u32, closure: &mut usize) -> bool {
        let mut missing = Vec::new();
        let mut fan = Fan::default();
        loop {
            if self.splitter.patch.gather(&self.hierarchy, t) {
                return false;
            }
            missing_for(&self.hierarchy, t, &mut missing, &mut fan);
            debug_assert!(
                !missing.is_empty(),
                "an incomplete fan names what is missing"
            );
            let before = *closure;
            for &q in &missing {
                if !self.hierarchy.tris[q as usize].is_leaf() {
                    continue;
                }
                if self.ensure_fans(q, closure) || self.split_gathered(q) {
                    return true;
                }
                *closure += 1;
            }
            // Splitting what the existence rule names completes the fans; if nothing was
            // left to split, a link is broken, and looping would not end.
            assert!(
                *closure > before,
                "the fans of {t} stay incomplete with nothing left to split"
            );
        }
    }

    /// `Q(T^k)`: splits the selected leaves with their local areas, `D(t)` made to exist
    /// first under the existence rule (without `local_areas`, the selected leaves alone,
    /// after the closure their own split needs). Returns the counts and whether
    /// `max_triangles` stopped it.
    pub(crate) fn split_local_areas(
        &mut self,
        selected: &[u32],
        local_areas: bool,
    ) -> (LocalAreaCounts, bool) {
        let mut counts = LocalAreaCounts::default();
        let mut q: Vec<u32> = Vec::new();
        let mut walks = Walks::default();
        let mut done = Centres::for_vertices(self.hierarchy.level_vertices.len());
        for &t in selected {
            // Make D(t) exist, then gather its leaves from t's fans: walked now if they are
            // complete (the triangles are all the marking reads; those read before add
            // nothing), else the closure first and the fans it leaves. (Listing the fans
            // ahead in parallel, as the points are made, was slower on two threads than
            // walking them here: `docs/algorithm.md`.)
            let walked = walk_new_fans(&self.hierarchy, t, &done, &mut walks);
            if !walked && self.ensure_fans(t, &mut counts.closure) {
                self.unmark(&q);
                return (counts, true);
            }
            for &lv in &self.hierarchy.tris[t as usize].v {
                done.insert(lv);
            }
            if !local_areas {
                // Its children's fans are made by the closure if one of them is selected.
                self.hierarchy.tris[t as usize].marked = true;
                q.push(t);
                continue;
            }
            let tris = &mut self.hierarchy.tris;
            let mut add = |u: u32| {
                let tri = &mut tris[u as usize];
                if !tri.marked && tri.is_leaf() {
                    tri.marked = true;
                    q.push(u);
                }
            };
            if walked {
                for walk in &walks {
                    walk.iter().for_each(|&(u, _)| add(u));
                }
            } else {
                for fan in &self.splitter.patch.fans {
                    fan.tris.iter().for_each(|&(u, _)| add(u));
                }
            }
        }
        // Q is in a deterministic order (selected leaves in order, their fans in order).
        // Its marks stay until its leaves are split: each split clears its leaf's
        // (`Hierarchy::adopt`), so no serial pass over Q unmarks them; a stop unmarks the
        // rest.
        counts.split = q.len();
        // Work ahead in parallel only where another thread can share it: on one, gathering
        // a leaf's fans just before its split finds them in cache, and is faster.
        let ahead = if rayon::current_num_threads() > 1 {
            self.prepare_chunk
        } else {
            0
        };
        let stopped = self.split_in_order(&q, ahead, &mut counts.closure);
        if stopped {
            self.unmark(&q);
        }
        debug_assert!(
            q.iter().all(|&u| !self.hierarchy.tris[u as usize].marked),
            "every leaf of Q is split, and so unmarked"
        );
        (counts, stopped)
    }

    /// Splits the leaves of `q` in its order, chunks of `ahead` at a time (all at once if
    /// 0), each chunk's points made ahead in parallel and each run of leaves that have them
    /// split at once (`split_run.rs`); where they were not made (its fans incomplete then),
    /// its closure and split as they come. Returns whether `max_triangles` stopped it.
    fn split_in_order(&mut self, q: &[u32], ahead: usize, closure: &mut usize) -> bool {
        let mut points = Vec::new();
        let size = if ahead > 0 { ahead } else { q.len().max(1) };
        for chunk in q.chunks(size) {
            if ahead > 0 {
                self.prepare(chunk, &mut points);
            }
            let mut run = Vec::new();
            for (k, &u) in chunk.iter().enumerate() {
                if !self.hierarchy.tris[u as usize].is_leaf() {
                    continue;
                }
                if let Some(Some(p)) = points.get(k) {
                    run.push((u, p));
                    continue;
                }
                // The run before it first, then its closure and split.
                if self.split_run(&run) {
                    return true;
                }
                run.clear();
                let stopped = match self.split_by_neighbours(u) {
                    Some(stopped) => stopped,
                    None => self.ensure_fans(u, closure) || self.split_gathered(u),
                };
                if stopped {
                    return true;
                }
            }
            if self.split_run(&run) {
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
}

#[cfg(test)]
mod tests {
    use glam::DVec3;
    use subtrace_fixtures as fx;
    use subtrace_mesh::{BuildOptions, HalfEdgeMesh};

    use crate::bounds::BoundingVolume;
    use crate::{AdaptiveOptions, AdaptiveRefiner, Creases, RaySet, Scheme, View};

    /// Rays that hit a pseudo-random two thirds of the volumes they are asked about (by a
    /// hash of the volume's box): a selection far from nested, which needs the closure.
    #[derive(Clone, Copy)]
    struct Speckle;

    impl RaySet for Speckle {
        fn restrict(&self, volume: &BoundingVolume) -> Option<Self> {
            let bits = volume.min.x.to_bits() ^ volume.max.y.to_bits().rotate_left(17);
            (!bits.wrapping_mul(0x9E37_79B9_7F4A_7C15).is_multiple_of(3)).then_some(Speckle)
        }
    }

    /// [`Speckle`] from `eye`, at `ε_d` = `epsilon`.
    struct SpeckleView {
        eye: DVec3,
        epsilon: f64,
    }

    impl View for SpeckleView {
        type Rays = Speckle;
        fn eye(&self) -> DVec3 {
            self.eye
        }
        fn angular_resolution(&self) -> f64 {
            self.epsilon
        }
        fn rays(&self) -> Speckle {
            Speckle
        }
    }

    #[test]
    fn leaves_prepared_ahead_and_split_in_runs_split_as_one_at_a_time() {
        // With chunks of three, most neighbours of a leaf are in another chunk (split
        // already, or not yet) or earlier in its own: every case of which edge points a
        // prepared split must make. Runs of prepared leaves split at once must give out the
        // same ids and links as the splits one at a time. An eye near the surface refines
        // to mixed levels, so the closure splits coarser leaves between prepared ones. Two
        // threads, or nothing is prepared ahead. The cube's edges are creases: their edge
        // points have sides.
        let soups = [
            ("torus", fx::perturbed(fx::torus(12, 8), 7, 0.1), None),
            ("grid", fx::perturbed(fx::grid(6, 6), 8, 0.1), None),
            (
                "creased cube",
                fx::perturbed(fx::cube(), 9, 0.05),
                Some(60.0),
            ),
        ];
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        let mut closures = 0;
        let mut sided = 0;
        let mut lean_splits = 0;
        for (name, soup, crease_angle) in soups {
            let (mesh, _) =
                HalfEdgeMesh::build(&soup.positions, &soup.triangles, &BuildOptions::default())
                    .unwrap();
            let creases =
                crease_angle.map_or_else(Creases::none, |a| Creases::by_dihedral_angle(&mesh, a));
            for (scheme, local_areas) in [
                (Scheme::Loop, true),
                (Scheme::Loop, false),
                (Scheme::Butterfly, true),
                (Scheme::Butterfly, false),
            ] {
                let run_with = |chunk, max_triangles, by_neighbours| {
                    pool.install(|| {
                        let options = AdaptiveOptions {
                            max_level: 5,
                            local_areas,
                            max_triangles,
                            ..AdaptiveOptions::default()
                        };
                        let mut r = AdaptiveRefiner::new(&mesh, scheme, &creases, options);
                        r.growth.prepare_chunk = chunk;
                        r.growth.by_neighbours = by_neighbours;
                        let stats = r.refine(&SpeckleView {
                            eye: DVec3::from(soup.positions[0]) + DVec3::splat(0.05),
                            epsilon: 0.05,
                        });
                        let h = r.hierarchy();
                        h.validate().unwrap();
                        let closure: usize = stats.iterations.iter().map(|i| i.closure).sum();
                        let levels: std::collections::BTreeSet<u8> =
                            h.leaves().map(|(_, t)| t.level()).collect();
                        let mut sides: Vec<_> =
                            h.sides.iter().map(|(&v, s)| (v, s.clone())).collect();
                        sides.sort_by_key(|&(v, _)| v);
                        let made = (
                            h.tris.clone(),
                            h.level_vertices.clone(),
                            h.vertices.clone(),
                            h.families.clone(),
                            sides,
                            stats.stop,
                            stats.leaves,
                        );
                        let lean = r.growth.split_by_neighbours;
                        (made, closure, levels.len(), lean)
                    })
                };
                let run = |chunk, max_triangles| run_with(chunk, max_triangles, true);
                let (serial, closure, levels, lean) = run(0, usize::MAX);
                // Split from their neighbours' points where they can be, or all from their
                // fans: the same hierarchy.
                let (from_fans, ..) = run_with(0, usize::MAX, false);
                assert!(
                    serial == from_fans,
                    "{name} {scheme:?}: the splits from neighbours' points differ"
                );
                lean_splits += lean;
                for chunk in [3, 4096] {
                    let (from_fans, ..) = run_with(chunk, usize::MAX, false);
                    assert!(
                        serial == from_fans,
                        "{name} {scheme:?}, chunks of {chunk}, all from fans: the hierarchies differ"
                    );
                }
                sided += serial.4.len();
                // A budget that stops a pass in the middle of a run.
                let budget = serial.6 * 2 / 3 + 1;
                let (stopped, ..) = run(0, budget);
                assert_eq!(stopped.5, crate::StopReason::MaxTriangles);
                assert!(stopped.6 + 3 > budget && stopped.6 <= budget);
                // Chunks of 3 leave runs of one or two; larger ones make long runs whose
                // leaves share edges and corners with each other.
                for chunk in [3, 64, 4096] {
                    let (prepared, ..) = run(chunk, usize::MAX);
                    assert!(
                        serial == prepared,
                        "{name} {scheme:?}, chunks of {chunk}: the hierarchies differ"
                    );
                    let (prepared, ..) = run(chunk, budget);
                    assert!(
                        stopped == prepared,
                        "{name} {scheme:?}, chunks of {chunk}, {budget} triangles at most: the hierarchies differ"
                    );
                }
                assert!(
                    serial.0.len() > 3_000 && levels >= 3,
                    "{name} {scheme:?}: {} triangles, {levels} levels",
                    serial.0.len()
                );
                closures += closure;
            }
        }
        assert!(closures > 100, "{closures} closure splits in all");
        assert!(sided > 100, "{sided} vertices with sides in all");
        assert!(
            lean_splits > 1000,
            "{lean_splits} splits from neighbours' points in all"
        );
    }

    #[test]
    fn every_triangle_sharing_a_vertex_with_a_selected_leaf_is_split() {
        // D(t), found by brute force: after Q's splits, every triangle of a selected leaf's
        // level with a corner (vertex identity) in common with it is split. Listed as the
        // marking walks the fans (one leaf at a time) and ahead (chunks of three, two
        // threads), on a hierarchy of mixed levels whose fans are often incomplete (the
        // closure comes first).
        let soup = fx::perturbed(fx::torus(10, 7), 3, 0.1);
        for chunk in [0, 3] {
            for seed in 1..4u64 {
                let mut r = crate::adaptive::randomly_split_refiner(&soup, 150, seed);
                let h = r.hierarchy();
                let mut rng = fx::Rng::new(seed + 10);
                let selected: Vec<u32> = h
                    .leaves()
                    .map(|(t, _)| t)
                    .filter(|_| rng.next_u64().is_multiple_of(7))
                    .collect();
                assert!(selected.len() > 20);
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(if chunk > 0 { 2 } else { 1 })
                    .build()
                    .unwrap();
                r.growth.prepare_chunk = chunk;
                let (counts, stopped) =
                    pool.install(|| r.growth.split_local_areas(&selected, true));
                assert!(!stopped);
                let h = r.hierarchy();
                h.validate().unwrap();
                let corners = |t: u32| {
                    h.tris[t as usize]
                        .v
                        .map(|lv| h.level_vertices[lv as usize].vertex)
                };
                for &t in &selected {
                    let (level, mine) = (h.tris[t as usize].level, corners(t));
                    for (u, tri) in h.tris.iter().enumerate() {
                        if tri.level == level && corners(u as u32).iter().any(|c| mine.contains(c))
                        {
                            assert!(
                                !tri.is_leaf(),
                                "chunks of {chunk}, seed {seed}: {u} shares a corner with selected {t} and is not split"
                            );
                        }
                    }
                }
                assert!(counts.split > selected.len(), "local areas add leaves");
            }
        }
    }
}
