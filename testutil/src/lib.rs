//! Test helpers shared by the pathsnap crates.
//!
//! [`CountingAllocator`] wraps the system allocator and counts allocations made by the current
//! thread, so a test can prove a hot path allocates nothing while the test harness's other
//! threads go on allocating:
//!
//! ```ignore
//! #[global_allocator]
//! static ALLOC: pathsnap_testutil::CountingAllocator = pathsnap_testutil::CountingAllocator;
//! let n = pathsnap_testutil::allocations_during(|| hot_path());
//! assert_eq!(n, 0);
//! ```
#![deny(missing_docs)]
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

thread_local! {
    static COUNT: Cell<u64> = const { Cell::new(0) };
}

/// The system allocator, counting `alloc`/`realloc` calls per thread.
pub struct CountingAllocator;

// SAFETY: every call is forwarded unchanged to `System`; the thread-local counter neither
// allocates nor unwinds (const-initialised `Cell`, `try_with` tolerates thread teardown).
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = COUNT.try_with(|c| c.set(c.get() + 1));
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        let _ = COUNT.try_with(|c| c.set(c.get() + 1));
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = COUNT.try_with(|c| c.set(c.get() + 1));
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
}

/// Allocations made by the current thread so far.
pub fn allocation_count() -> u64 {
    COUNT.with(|c| c.get())
}

/// Runs `f` and returns how many allocations the current thread made meanwhile.
pub fn allocations_during<R>(f: impl FnOnce() -> R) -> u64 {
    let before = allocation_count();
    let r = f();
    let n = allocation_count() - before;
    std::hint::black_box(r);
    n
}
