//! An allocator for the fuzz targets: the system's, but it refuses any single
//! request above [`REQUEST_LIMIT`] (or the cap a thread set with
//! [`with_cap`]; the process then aborts with "memory allocation of N bytes
//! failed", which the fuzzer reports as a crash) and
//! remembers the largest request of each thread, so that a target can assert
//! that a reader sized nothing from an unchecked length. Without it an
//! overcommitting kernel would grant a 60 GB `Vec` and the bug would go unseen.
//!
//! A target installs it with
//! `#[global_allocator] static ALLOC: common::alloc::Bounded = common::alloc::Bounded;`.

// The one unsafe code of the fuzz crate: a `GlobalAlloc` is an unsafe trait.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

/// The largest single allocation any target may make: 1 GiB, four times the
/// recorder's record length limit (a `Vec` grown by doubling past a 256 MiB
/// record may reserve 512 MiB).
pub const REQUEST_LIMIT: usize = 1 << 30;

thread_local! {
    /// The largest request of this thread since [`largest_during`] began.
    static LARGEST: Cell<usize> = const { Cell::new(0) };
    /// The largest request this thread may make.
    static CAP: Cell<usize> = const { Cell::new(REQUEST_LIMIT) };
}

/// The system allocator, bounded per request (see the module docs).
pub struct Bounded;

fn note(size: usize) -> bool {
    // `try_with`: the thread-local is gone while a thread is torn down.
    let _ = LARGEST.try_with(|largest| largest.set(largest.get().max(size)));
    size <= CAP.try_with(Cell::get).unwrap_or(REQUEST_LIMIT)
}

// SAFETY: every method forwards to `System` with the caller's arguments (so
// the caller's guarantees are `System`'s), or returns null, which a
// `GlobalAlloc` may always do to report failure. `note` does not allocate: the
// thread-local is a const-initialised `Cell` without a destructor.
unsafe impl GlobalAlloc for Bounded {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if !note(layout.size()) {
            return std::ptr::null_mut();
        }
        // SAFETY: forwarded as received (see the impl's note).
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        if !note(layout.size()) {
            return std::ptr::null_mut();
        }
        // SAFETY: forwarded as received.
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if !note(new_size) {
            return std::ptr::null_mut();
        }
        // SAFETY: forwarded as received.
        unsafe { System.realloc(ptr, layout, new_size) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded as received.
        unsafe { System.dealloc(ptr, layout) }
    }
}

/// Runs `f` and returns its result with the largest single allocation this
/// thread requested meanwhile, in bytes.
pub fn largest_during<R>(f: impl FnOnce() -> R) -> (R, usize) {
    let before = LARGEST.with(|l| l.replace(0));
    let result = f();
    let largest = LARGEST.with(|l| l.replace(before.max(l.get())));
    (result, largest)
}

/// Runs `f` with this thread's requests capped at `cap` bytes instead of
/// [`REQUEST_LIMIT`] (a larger cap lets a test measure an allocation the
/// default cap would abort on).
pub fn with_cap<R>(cap: usize, f: impl FnOnce() -> R) -> R {
    /// Puts the cap back, also when `f` panics.
    struct Restore(usize);
    impl Drop for Restore {
        fn drop(&mut self) {
            CAP.with(|c| c.set(self.0));
        }
    }
    let _restore = Restore(CAP.with(|c| c.replace(cap)));
    f()
}
