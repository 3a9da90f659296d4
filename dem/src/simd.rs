//! A kernel compiled for the widest vector unit this CPU has, picked when it
//! runs: the same Rust, inlined into one function per instruction set
//! (AVX-512F, AVX2, or the baseline x86-64 / other targets), so the build stays
//! portable and a machine with wider registers uses them. The kernels use
//! only correctly rounded IEEE-754 operations and no fused multiply–add
//! (which Rust never forms on its own), so every width gives bitwise the same
//! numbers.
// SAFETY: the only unsafe code is the call of a `#[target_feature]` function,
// each made right after `is_x86_feature_detected!` has found that feature.
#![allow(unsafe_code)]

/// Work to compile once per instruction set: `run` is inlined into each.
pub(crate) trait Kernel {
    /// Does the work (implementations are `#[inline(always)]`).
    fn run(self);
}

/// An instruction set a kernel can be compiled for.
#[cfg(test)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Width {
    /// What the target guarantees (SSE2 on x86-64).
    Baseline,
    /// 256-bit AVX2.
    #[cfg(target_arch = "x86_64")]
    Avx2,
    /// 512-bit AVX-512F.
    #[cfg(target_arch = "x86_64")]
    Avx512,
}

#[cfg(test)]
impl Width {
    /// The widths this CPU runs, narrowest first.
    pub fn available() -> Vec<Width> {
        let mut widths = vec![Width::Baseline];
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx2") {
                widths.push(Width::Avx2);
            }
            if std::arch::is_x86_feature_detected!("avx512f") {
                widths.push(Width::Avx512);
            }
        }
        widths
    }
}

/// Runs `kernel` compiled for the widest instruction set this CPU has.
#[inline(always)]
pub(crate) fn run(kernel: impl Kernel) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU has AVX-512F (checked on the line above).
            return unsafe { on_avx512(kernel) };
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2 (checked on the line above).
            return unsafe { on_avx2(kernel) };
        }
    }
    kernel.run()
}

/// Runs `kernel` compiled for `width`, which must be one of [`Width::available`]
/// (a width the CPU lacks runs the baseline).
#[cfg(test)]
pub(crate) fn run_at(width: Width, kernel: impl Kernel) {
    match width {
        Width::Baseline => kernel.run(),
        #[cfg(target_arch = "x86_64")]
        Width::Avx2 if std::arch::is_x86_feature_detected!("avx2") => {
            // SAFETY: the CPU has AVX2 (the guard above).
            unsafe { on_avx2(kernel) }
        }
        #[cfg(target_arch = "x86_64")]
        Width::Avx512 if std::arch::is_x86_feature_detected!("avx512f") => {
            // SAFETY: the CPU has AVX-512F (the guard above).
            unsafe { on_avx512(kernel) }
        }
        #[cfg(target_arch = "x86_64")]
        _ => kernel.run(),
    }
}

/// `kernel` compiled with AVX-512F.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn on_avx512(kernel: impl Kernel) {
    kernel.run()
}

/// `kernel` compiled with AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn on_avx2(kernel: impl Kernel) {
    kernel.run()
}
