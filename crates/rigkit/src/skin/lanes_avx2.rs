//! Eight vertices in AVX2 lanes: [`Lanes`] for `__m256`, and the loads, stores and transposes
//! shared by the 8-lane skinning kernels (`dual_quat_avx2`, `linear_avx2`).

use std::arch::x86_64::*;

use super::lanes::Lanes;

impl Lanes for __m256 {
    const LANES: usize = 8;

    /// # Safety
    /// The CPU has AVX2 (the trait's contract).
    #[inline(always)]
    unsafe fn splat(x: f32) -> Self {
        // SAFETY: the CPU has AVX2 (the trait's # Safety); likewise in every method below.
        unsafe { _mm256_set1_ps(x) }
    }

    /// # Safety
    /// The CPU has AVX2 (the trait's contract).
    #[inline(always)]
    unsafe fn add(self, b: Self) -> Self {
        // SAFETY: see `splat`.
        unsafe { _mm256_add_ps(self, b) }
    }

    /// # Safety
    /// The CPU has AVX2 (the trait's contract).
    #[inline(always)]
    unsafe fn sub(self, b: Self) -> Self {
        // SAFETY: see `splat`.
        unsafe { _mm256_sub_ps(self, b) }
    }

    /// # Safety
    /// The CPU has AVX2 (the trait's contract).
    #[inline(always)]
    unsafe fn mul(self, b: Self) -> Self {
        // SAFETY: see `splat`.
        unsafe { _mm256_mul_ps(self, b) }
    }

    /// # Safety
    /// The CPU has AVX2 (the trait's contract).
    #[inline(always)]
    unsafe fn div(self, b: Self) -> Self {
        // SAFETY: see `splat`.
        unsafe { _mm256_div_ps(self, b) }
    }

    /// # Safety
    /// The CPU has AVX2 (the trait's contract).
    #[inline(always)]
    unsafe fn sqrt(self) -> Self {
        // SAFETY: see `splat`.
        unsafe { _mm256_sqrt_ps(self) }
    }

    /// The sign bit of `sign`, the other bits of `self`.
    ///
    /// # Safety
    /// The CPU has AVX2 (the trait's contract).
    #[inline(always)]
    unsafe fn copysign(self, sign: Self) -> Self {
        // SAFETY: see `splat`.
        unsafe {
            let bit = _mm256_set1_ps(-0.0);
            _mm256_or_ps(_mm256_and_ps(sign, bit), _mm256_andnot_ps(bit, self))
        }
    }

    /// # Safety
    /// The CPU has AVX2 (the trait's contract).
    #[inline(always)]
    unsafe fn scale_or_zero(v: [Self; 3], rcp: Self) -> [Self; 3] {
        // SAFETY: see `splat`.
        unsafe {
            let ok = _mm256_and_ps(
                _mm256_cmp_ps::<_CMP_LT_OQ>(rcp, _mm256_set1_ps(f32::INFINITY)),
                _mm256_cmp_ps::<_CMP_GT_OQ>(rcp, _mm256_setzero_ps()),
            );
            v.map(|c| _mm256_and_ps(_mm256_mul_ps(c, rcp), ok))
        }
    }

    /// # Safety
    /// The CPU has AVX2; `p` is valid for reading 24 floats.
    #[inline(always)]
    unsafe fn load_xyz(p: *const f32) -> [Self; 3] {
        // SAFETY: see `splat`; `p` holds 24 floats (the trait's # Safety).
        unsafe { load_xyz(p) }
    }

    /// # Safety
    /// The CPU has AVX2; `p` is valid for writing 24 floats.
    #[inline(always)]
    unsafe fn store_xyz(p: *mut f32, v: [Self; 3]) {
        // SAFETY: see `splat`; `p` holds 24 floats (the trait's # Safety).
        unsafe { store_xyz(p, v) }
    }
}

/// Transposes four rows of `[a | b]` 4-vectors into the components: lane `i` of result `c` is
/// row `i`'s component `c` (lanes 0–3 from the `a` halves, 4–7 from the `b` halves).
#[inline]
#[target_feature(enable = "avx2,fma,popcnt")]
pub(super) fn transpose4(r0: __m256, r1: __m256, r2: __m256, r3: __m256) -> [__m256; 4] {
    let (t0, t1) = (_mm256_unpacklo_ps(r0, r1), _mm256_unpackhi_ps(r0, r1));
    let (t2, t3) = (_mm256_unpacklo_ps(r2, r3), _mm256_unpackhi_ps(r2, r3));
    [
        _mm256_shuffle_ps::<0x44>(t0, t2),
        _mm256_shuffle_ps::<0xEE>(t0, t2),
        _mm256_shuffle_ps::<0x44>(t1, t3),
        _mm256_shuffle_ps::<0xEE>(t1, t3),
    ]
}

// Eight packed `[x, y, z]` are three registers a, b, c. Coordinate x of vertex l is float 3l: it
// sits at positions 0, 3, 6 of a, 1, 4, 7 of b and 2, 5 of c, so one blend of the three gathers
// every x, and one permute puts them in vertex order; likewise y and z with shifted masks.
const AT_147: i32 = 0b1001_0010;
const AT_25: i32 = 0b0010_0100;
const AT_036: i32 = 0b0100_1001;

/// Loads eight packed points as x, y, z in lanes.
///
/// # Safety
/// The CPU has AVX2; `p` is valid for reading 24 floats.
#[inline]
#[target_feature(enable = "avx2,fma,popcnt")]
pub(super) unsafe fn load_xyz(p: *const f32) -> [__m256; 3] {
    // SAFETY: the caller upholds this function's `# Safety` contract, which is all the body relies on.
    unsafe {
        deinterleave_xyz(
            _mm256_loadu_ps(p),
            _mm256_loadu_ps(p.add(8)),
            _mm256_loadu_ps(p.add(16)),
        )
    }
}

/// Eight packed `[x, y, z]` in three registers as x, y, z in lanes.
#[inline]
#[target_feature(enable = "avx2,fma,popcnt")]
pub(super) fn deinterleave_xyz(a: __m256, b: __m256, c: __m256) -> [__m256; 3] {
    let x = _mm256_blend_ps::<AT_25>(_mm256_blend_ps::<AT_147>(a, b), c);
    let y = _mm256_blend_ps::<AT_036>(_mm256_blend_ps::<AT_25>(a, b), c);
    let z = _mm256_blend_ps::<AT_147>(_mm256_blend_ps::<AT_036>(a, b), c);
    [
        _mm256_permutevar8x32_ps(x, _mm256_setr_epi32(0, 3, 6, 1, 4, 7, 2, 5)),
        _mm256_permutevar8x32_ps(y, _mm256_setr_epi32(1, 4, 7, 2, 5, 0, 3, 6)),
        _mm256_permutevar8x32_ps(z, _mm256_setr_epi32(2, 5, 0, 3, 6, 1, 4, 7)),
    ]
}

/// Stores x, y, z in lanes as eight packed points (the inverse of [`load_xyz`]).
///
/// # Safety
/// The CPU has AVX2; `p` is valid for writing 24 floats.
#[inline]
#[target_feature(enable = "avx2,fma,popcnt")]
pub(super) unsafe fn store_xyz(p: *mut f32, [x, y, z]: [__m256; 3]) {
    // SAFETY: the caller upholds this function's `# Safety` contract, which is all the body relies on.
    unsafe {
        let x = _mm256_permutevar8x32_ps(x, _mm256_setr_epi32(0, 3, 6, 1, 4, 7, 2, 5));
        let y = _mm256_permutevar8x32_ps(y, _mm256_setr_epi32(5, 0, 3, 6, 1, 4, 7, 2));
        let z = _mm256_permutevar8x32_ps(z, _mm256_setr_epi32(2, 5, 0, 3, 6, 1, 4, 7));
        _mm256_storeu_ps(
            p,
            _mm256_blend_ps::<AT_25>(_mm256_blend_ps::<AT_147>(x, y), z),
        );
        _mm256_storeu_ps(
            p.add(8),
            _mm256_blend_ps::<AT_25>(_mm256_blend_ps::<AT_147>(z, x), y),
        );
        _mm256_storeu_ps(
            p.add(16),
            _mm256_blend_ps::<AT_25>(_mm256_blend_ps::<AT_147>(y, z), x),
        );
    }
}
