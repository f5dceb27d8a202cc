//! The Loop vertex and edge points that recent splits made, by level vertex and by edge,
//! in small direct-mapped tables: a split made ahead ([`crate::split::Growth::prepare`])
//! reads what a leaf before it in its task made, as the serial splits read it from the
//! hierarchy, instead of making it again.
//!
//! A point is the same value, bit for bit, whichever fan or triangle makes it (`limit.rs`,
//! [`crate::limit::NextLevel`]), so a hit returns what a miss would make: which points are
//! found changes the work, never the result. A slot holds the last point stored to it.

use glam::DVec3;

/// Slots for vertex points (a power of two).
const CORNER_SLOTS: usize = 128;
/// Slots for edge points (a power of two).
const EDGE_SLOTS: usize = 256;

/// An empty slot's key (no level vertex has this id: it is `NONE`).
const EMPTY: u64 = u64::MAX;

/// Recent vertex points by level vertex, and edge points by their edge's two level
/// vertices.
#[derive(Debug)]
pub(crate) struct RecentPoints {
    corners: Box<[(u64, DVec3)]>,
    edges: Box<[(u64, DVec3)]>,
}

impl Default for RecentPoints {
    fn default() -> Self {
        Self {
            corners: vec![(EMPTY, DVec3::ZERO); CORNER_SLOTS].into_boxed_slice(),
            edges: vec![(EMPTY, DVec3::ZERO); EDGE_SLOTS].into_boxed_slice(),
        }
    }
}

/// The slot of `key` among `slots` (a power of two): its top bits after a multiplicative
/// hash, as level vertex ids of neighbouring leaves are near but not consecutive.
fn slot(key: u64, slots: usize) -> usize {
    (key.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> (64 - slots.trailing_zeros())) as usize
}

/// The key of the edge between level vertices `a` and `b`, either way round.
fn edge_key(a: u32, b: u32) -> u64 {
    (u64::from(a.min(b)) << 32) | u64::from(a.max(b))
}

/// Where points made are kept and recalled: [`RecentPoints`], or [`Forget`].
pub(crate) trait Recall {
    /// The vertex point of level vertex `lv`, if it is held.
    fn corner(&self, lv: u32) -> Option<DVec3>;
    /// Holds `p` as the vertex point of level vertex `lv`.
    fn keep_corner(&mut self, lv: u32, p: DVec3);
    /// The edge point of the edge between level vertices `a` and `b`, if it is held.
    fn edge(&self, a: u32, b: u32) -> Option<DVec3>;
    /// Holds `p` as the edge point of the edge between level vertices `a` and `b`.
    fn keep_edge(&mut self, a: u32, b: u32, p: DVec3);
}

/// Keeps nothing: every point is made (the serial splits, which read the points made
/// before from the hierarchy).
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Forget;

impl Recall for Forget {
    fn corner(&self, _: u32) -> Option<DVec3> {
        None
    }
    fn keep_corner(&mut self, _: u32, _: DVec3) {}
    fn edge(&self, _: u32, _: u32) -> Option<DVec3> {
        None
    }
    fn keep_edge(&mut self, _: u32, _: u32, _: DVec3) {}
}

impl Recall for RecentPoints {
    fn corner(&self, lv: u32) -> Option<DVec3> {
        let (k, p) = self.corners[slot(u64::from(lv), CORNER_SLOTS)];
        (k == u64::from(lv)).then_some(p)
    }

    fn keep_corner(&mut self, lv: u32, p: DVec3) {
        self.corners[slot(u64::from(lv), CORNER_SLOTS)] = (u64::from(lv), p);
    }

    fn edge(&self, a: u32, b: u32) -> Option<DVec3> {
        let key = edge_key(a, b);
        let (k, p) = self.edges[slot(key, EDGE_SLOTS)];
        (k == key).then_some(p)
    }

    fn keep_edge(&mut self, a: u32, b: u32, p: DVec3) {
        let key = edge_key(a, b);
        self.edges[slot(key, EDGE_SLOTS)] = (key, p);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_point_is_found_by_its_key_until_another_takes_its_slot() {
        let mut r = RecentPoints::default();
        assert_eq!(r.corner(7), None);
        r.keep_corner(7, DVec3::X);
        assert_eq!(r.corner(7), Some(DVec3::X));
        assert_eq!(r.corner(8), None, "another vertex");
        r.keep_edge(3, 9, DVec3::Y);
        assert_eq!(r.edge(9, 3), Some(DVec3::Y), "either way round");
        assert_eq!(r.edge(3, 10), None);
        assert_eq!(r.corner(3), None, "edges and corners apart");
        let mut f = Forget;
        f.keep_corner(7, DVec3::X);
        assert_eq!(f.corner(7), None, "forgets");
        // A key sharing vertex 7's slot replaces it.
        let rival = (8u32..)
            .find(|&k| slot(u64::from(k), CORNER_SLOTS) == slot(7, CORNER_SLOTS))
            .unwrap();
        r.keep_corner(rival, DVec3::Z);
        assert_eq!(r.corner(7), None);
        assert_eq!(r.corner(rival), Some(DVec3::Z));
        // The slots spread: 1000 consecutive ids fill all of them.
        let used: std::collections::HashSet<usize> =
            (0..1000).map(|k| slot(k, CORNER_SLOTS)).collect();
        assert_eq!(used.len(), CORNER_SLOTS);
    }
}
