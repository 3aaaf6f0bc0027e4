//! The fuzzer's memory limit: a global allocator (in test builds only) that meters what the
//! thread running a fuzz input has live, so that an input a few bytes long that makes a reader
//! take hundreds of megabytes (a decompression or alias bomb) is a finding like a panic, and
//! one that would take gigabytes fails its allocation instead of taking the machine.
//!
//! This is the one `unsafe` outside the remap kernels: `GlobalAlloc` is an unsafe trait. Each
//! call forwards to the system allocator unchanged; only the thread-local counters are added.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

/// What a metered thread may have live at most: an allocation past it fails (and the test
/// process aborts with the size it asked for).
const HARD_LIMIT: usize = 2 << 30;

thread_local! {
    /// Whether this thread is metered, and what it has live and at most, in bytes.
    static METER: Cell<Option<(usize, usize)>> = const { Cell::new(None) };
}

/// The system allocator, metering the threads that ask for it.
pub struct Metered;

// SAFETY: every method forwards to `System` with the same arguments and returns its result
// unchanged (or null, which `GlobalAlloc` allows for a failed allocation); the counters are
// thread-local `Cell`s with a const initialiser, which neither allocate nor lock.
unsafe impl GlobalAlloc for Metered {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if !take(layout.size()) {
            return std::ptr::null_mut();
        }
        // SAFETY: the caller's contract for `alloc` is passed on unchanged.
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        if !take(layout.size()) {
            return std::ptr::null_mut();
        }
        // SAFETY: as for `alloc`.
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        give(layout.size());
        // SAFETY: `ptr` was allocated by `System` with `layout` (every allocation here is).
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if new_size > layout.size() && !take(new_size - layout.size()) {
            return std::ptr::null_mut();
        }
        // SAFETY: as for `dealloc`, and the caller's contract for `realloc` passed on.
        let moved = unsafe { System.realloc(ptr, layout, new_size) };
        if moved.is_null() && new_size > layout.size() {
            give(new_size - layout.size());
        } else if new_size < layout.size() {
            give(layout.size() - new_size);
        }
        moved
    }
}

#[global_allocator]
static ALLOCATOR: Metered = Metered;

/// Counts `bytes` more live on a metered thread; false if that passes [`HARD_LIMIT`].
fn take(bytes: usize) -> bool {
    METER
        .try_with(|m| match m.get() {
            Some((live, peak)) => {
                let live = live.saturating_add(bytes);
                if live > HARD_LIMIT {
                    return false;
                }
                m.set(Some((live, peak.max(live))));
                true
            }
            None => true,
        })
        .unwrap_or(true)
}

/// Counts `bytes` fewer live on a metered thread.
fn give(bytes: usize) {
    let _ = METER.try_with(|m| {
        if let Some((live, peak)) = m.get() {
            m.set(Some((live.saturating_sub(bytes), peak)));
        }
    });
}

/// Runs `f` metered on this thread; returns its result and the most it had live at once,
/// bytes (what it allocated and did not free yet, as seen from this thread).
pub fn metered<T>(f: impl FnOnce() -> T) -> (T, usize) {
    METER.with(|m| m.set(Some((0, 0))));
    let result = f();
    let peak = METER.with(|m| m.take()).map_or(0, |(_, peak)| peak);
    (result, peak)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_peak_is_what_was_live_at_once() {
        let ((), peak) = metered(|| {
            let a = vec![1u8; 3 << 20];
            drop(a);
            let b = vec![2u8; 5 << 20];
            let c = vec![3u8; 1 << 20];
            assert_eq!(b.len() + c.len(), 6 << 20);
        });
        assert!((6 << 20..(6 << 20) + 4096).contains(&peak), "{peak}");
        let (grown, peak) = metered(|| {
            let mut v = Vec::new();
            for i in 0..(1 << 20) {
                v.push(i as u8);
            }
            v.len()
        });
        assert_eq!(grown, 1 << 20);
        // A reallocation counts what it adds.
        assert!((1 << 20..(1 << 20) + 4096).contains(&peak), "{peak}");
    }

    #[test]
    fn an_allocation_past_the_hard_limit_fails_instead_of_being_made() {
        let (reserved, _) = metered(|| Vec::<u8>::new().try_reserve_exact(HARD_LIMIT + 1));
        assert!(reserved.is_err());
        // Unmetered threads are not limited by it.
        let mut v = Vec::<u8>::new();
        assert!(v.try_reserve_exact(HARD_LIMIT + 1).is_ok());
    }
}
