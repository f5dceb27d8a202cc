//! The heap high-water mark of one render: a global allocator that forwards every call to
//! the system allocator and counts the bytes live, so a render's peak is its own even when
//! several run in one process (the resident-set peak is not: the C allocator keeps freed
//! memory mapped, so a small scene after a large one would inherit its footprint).
//!
//! Hand-written rather than taken from a crate: `peak_alloc` 0.3 implements `realloc` as
//! allocate + copy and `alloc_zeroed` by writing zeros, which would distort the timings the
//! suite reports; `cap` 0.1 has no way to reset its peak.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

/// The counting allocator (installed as the global allocator in `main.rs`).
#[derive(Debug)]
pub struct Counting;

fn grew(by: usize) {
    let now = LIVE.fetch_add(by, Ordering::Relaxed) + by;
    PEAK.fetch_max(now, Ordering::Relaxed);
}

fn shrank(by: usize) {
    LIVE.fetch_sub(by, Ordering::Relaxed);
}

// SAFETY: every method forwards to `System` with the caller's arguments unchanged and only
// updates counters, so `System`'s guarantees carry over.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: forwarded unchanged.
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            grew(layout.size());
        }
        p
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        // SAFETY: forwarded unchanged.
        let p = unsafe { System.alloc_zeroed(layout) };
        if !p.is_null() {
            grew(layout.size());
        }
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded unchanged.
        unsafe { System.dealloc(ptr, layout) };
        shrank(layout.size());
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // SAFETY: forwarded unchanged.
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if !p.is_null() {
            if new_size >= layout.size() {
                grew(new_size - layout.size());
            } else {
                shrank(layout.size() - new_size);
            }
        }
        p
    }
}

/// A mark from which [`Mark::peak_above`] measures.
#[derive(Clone, Copy, Debug)]
pub struct Mark {
    base: usize,
}

/// Starts a measurement: the peak is reset to what is live now.
pub fn mark() -> Mark {
    let live = LIVE.load(Ordering::Relaxed);
    PEAK.store(live, Ordering::Relaxed);
    Mark { base: live }
}

impl Mark {
    /// The most bytes live at once since the mark, above what was live at it.
    pub fn peak_above(self) -> u64 {
        PEAK.load(Ordering::Relaxed).saturating_sub(self.base) as u64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_peak_is_counted_from_its_mark() {
        // Other tests allocate and free concurrently, so only bounds hold here, with 8 MiB
        // of slack for what they free between the mark and the peak (a run once fell 241
        // bytes short of an exact bound).
        let m = mark();
        let v = vec![1u8; 64 << 20];
        let w = vec![0u8; 32 << 20];
        drop(v);
        drop(w);
        let peak = m.peak_above();
        assert!(peak >= (96 - 8) << 20, "{peak}");
        let m = mark();
        let mut g: Vec<u8> = Vec::with_capacity(1 << 20);
        g.resize(32 << 20, 7);
        assert!(m.peak_above() >= (32 - 8) << 20);
    }
}
