//! The rings of the last few complete fans a task of the predicate gathered, by centre: the
//! four children of a split share six corners among their twelve, and are evaluated one
//! after the other, so Loop's volume of a leaf ([`crate::bounds::loop_volume_recalling`])
//! reads a ring a sibling gathered instead of walking its fan again.
//!
//! A level vertex's fan, once complete, never changes while the predicate runs (it reads
//! the hierarchy, which only the splits after it change), and its ring holds the same level
//! vertices whichever triangle of the fan the walk started from. The volume bounds a set of
//! points, not a sequence, so a recalled ring gives the volume a walked one gives, to the
//! bit: which rings are found changes the work, never the result.

/// Rings held (a power of two, replaced in turn).
const SLOTS: usize = 8;
/// The longest ring held: fans of higher valence are walked each time.
const LONGEST: usize = 15;
/// An empty slot's key (no level vertex has this id: it is `NONE`).
const EMPTY: u32 = u32::MAX;

/// The rings of recent complete fans, by centre (level vertex).
#[derive(Clone, Debug)]
pub(crate) struct RecentRings {
    centres: [u32; SLOTS],
    lens: [u8; SLOTS],
    rings: [[u32; LONGEST]; SLOTS],
    next: usize,
}

impl Default for RecentRings {
    fn default() -> Self {
        Self {
            centres: [EMPTY; SLOTS],
            lens: [0; SLOTS],
            rings: [[0; LONGEST]; SLOTS],
            next: 0,
        }
    }
}

impl RecentRings {
    /// The ring of level vertex `centre`'s fan, if it is held.
    #[inline]
    pub(crate) fn ring(&self, centre: u32) -> Option<&[u32]> {
        let i = self.centres.iter().position(|&c| c == centre)?;
        Some(&self.rings[i][..usize::from(self.lens[i])])
    }

    /// Holds `ring` as the ring of level vertex `centre`'s complete fan, in place of the
    /// oldest held (not if it is longer than [`LONGEST`]).
    #[inline]
    pub(crate) fn keep(&mut self, centre: u32, ring: &[u32]) {
        if ring.len() > LONGEST {
            return;
        }
        let i = self.next;
        self.next = (i + 1) % SLOTS;
        self.centres[i] = centre;
        self.lens[i] = ring.len() as u8;
        self.rings[i][..ring.len()].copy_from_slice(ring);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_ring_is_found_by_its_centre_until_the_eighth_after_it_replaces_it() {
        let mut r = RecentRings::default();
        assert_eq!(r.ring(3), None);
        r.keep(3, &[1, 2, 4, 5]);
        r.keep(7, &[8, 9, 10]);
        assert_eq!(r.ring(3), Some(&[1, 2, 4, 5][..]));
        assert_eq!(r.ring(7), Some(&[8, 9, 10][..]));
        for c in 20..26 {
            r.keep(c, &[c + 1]);
        }
        assert_eq!(
            r.ring(3),
            Some(&[1, 2, 4, 5][..]),
            "eight slots: 3 is still held"
        );
        r.keep(26, &[27]);
        assert_eq!(r.ring(3), None, "the ninth ring replaced the first");
        assert_eq!(r.ring(7), Some(&[8, 9, 10][..]));
        assert_eq!(r.ring(26), Some(&[27][..]));
        let long: Vec<u32> = (0..16).collect();
        r.keep(40, &long);
        assert_eq!(r.ring(40), None, "a ring above fifteen is not held");
        r.keep(41, &long[..15]);
        assert_eq!(r.ring(41), Some(&long[..15]));
    }
}
