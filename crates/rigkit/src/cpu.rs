//! The CPU features the SIMD paths need, detected once per process.
//!
//! Two levels above the portable build: AVX2 (with FMA and POPCNT, which every AVX2 CPU has; the
//! 8-lane skinning, blending and crowd kernels) and AVX-512 (AVX-512F on top; the 16-lane
//! skinning kernels). Every SIMD path gives the bits of the portable one, so the level changes
//! speed, never output. [`simd_level`] says which level this process runs; code built on rigkit
//! (the Python bindings) asks it rather than detecting features itself. `RIGKIT_SIMD=avx2` or
//! `RIGKIT_SIMD=portable` in the environment caps the level (to time the lower paths on a CPU
//! that has more; it never raises it).

use std::sync::atomic::{AtomicU8, Ordering};

/// 0: not detected yet; else 1 + the level (0 none, 1 AVX2, 2 AVX-512).
static LEVEL: AtomicU8 = AtomicU8::new(0);

#[cfg(target_arch = "x86_64")]
fn detect() -> u8 {
    use std::arch::is_x86_feature_detected as has;
    if !(has!("avx2") && has!("fma") && has!("popcnt")) {
        0
    } else if has!("avx512f") {
        2
    } else {
        1
    }
}

#[cfg(not(target_arch = "x86_64"))]
fn detect() -> u8 {
    0
}

#[inline]
fn level() -> u8 {
    match LEVEL.load(Ordering::Relaxed) {
        0 => {
            let cap = match std::env::var("RIGKIT_SIMD").as_deref() {
                Ok("portable") => 0,
                Ok("avx2") => 1,
                _ => 2,
            };
            let l = detect().min(cap);
            LEVEL.store(l + 1, Ordering::Relaxed);
            l
        }
        l => l - 1,
    }
}

/// A level of SIMD kernels, from the portable build up; ordered, so `level >= SimdLevel::Avx2`
/// asks for AVX2 or more.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum SimdLevel {
    /// The build's own target (SSE2 on x86-64), no run-time detected features.
    Portable,
    /// AVX2 with FMA and POPCNT.
    Avx2,
    /// AVX2's features and AVX-512F.
    Avx512,
}

/// The SIMD level this CPU runs rigkit's kernels at, detected once per process (always
/// [`SimdLevel::Portable`] off x86-64).
#[inline]
pub fn simd_level() -> SimdLevel {
    match level() {
        0 => SimdLevel::Portable,
        1 => SimdLevel::Avx2,
        _ => SimdLevel::Avx512,
    }
}

/// The CPU has AVX2, FMA and POPCNT (always false off x86-64).
#[inline]
pub(crate) fn avx2() -> bool {
    level() >= 1
}

/// The CPU has [`avx2`]'s features and AVX-512F (always false off x86-64).
#[inline]
#[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))] // its callers are x86-64 kernels
pub(crate) fn avx512() -> bool {
    level() >= 2
}

/// For tests of a SIMD path: whether it can run here; if not, prints a `SKIP:` line naming the
/// test and the missing level (`make test` counts those lines).
#[cfg(test)]
pub(crate) fn or_skip(have: bool, test: &str, level: &str) -> bool {
    if !have {
        eprintln!("SKIP: {test}: this CPU lacks {level}");
    }
    have
}
