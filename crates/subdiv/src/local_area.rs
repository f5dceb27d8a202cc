//! The local area `D(t)` and the existence rule's closure (`docs/algorithm.md`, "The local
//! subdivision area D" and "The existence rule"): a selected leaf is split together with
//! every leaf that shares a vertex with it, and a triangle may be split only when every
//! triangle sharing a vertex with it exists at its level; where one is missing, the coarser
//! leaf that holds it is split first, recursively.

use crate::fan::Fan;
use crate::hierarchy::{Hierarchy, NONE};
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
    let tri = h.tris[t as usize];
    if tri.parent == NONE {
        return;
    }
    let p = tri.parent;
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
            for &q in &missing {
                if !self.hierarchy.tris[q as usize].is_leaf() {
                    continue;
                }
                if self.ensure_fans(q, closure) || self.split_gathered(q) {
                    return true;
                }
                *closure += 1;
            }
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
        for &t in selected {
            // Make D(t) exist, then gather its leaves from t's fans.
            if self.ensure_fans(t, &mut counts.closure) {
                self.unmark(&q);
                return (counts, true);
            }
            if !local_areas {
                // Its children's fans are made by the closure if one of them is selected.
                self.hierarchy.tris[t as usize].marked = true;
                q.push(t);
                continue;
            }
            for fan in &self.splitter.patch.fans {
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
        counts.split = q.len();
        for &u in &q {
            if self.hierarchy.tris[u as usize].is_leaf()
                && (self.ensure_fans(u, &mut counts.closure) || self.split_gathered(u))
            {
                return (counts, true);
            }
        }
        (counts, false)
    }

    fn unmark(&mut self, q: &[u32]) {
        for &u in q {
            self.hierarchy.tris[u as usize].marked = false;
        }
    }
}
