//! The cache prefetch hint: the step asks for a pair's second sphere ahead
//! of its use, which no hardware prefetcher can foresee (the engine's other
//! unsafe code, beside `pair_batch`'s).
#![allow(unsafe_code)]

/// Asks the CPU to bring `item`'s cache line into its caches (a hint: it
/// reads nothing and changes nothing; nothing at all where the build's CPU
/// has no such instruction).
#[inline(always)]
pub(super) fn prefetch<T>(item: &T) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: a prefetch of the address of a live reference: it never faults
    // and touches no value (SSE, which every x86-64 CPU has).
    unsafe {
        use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        _mm_prefetch::<_MM_HINT_T0>((item as *const T).cast::<i8>());
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = item;
}
