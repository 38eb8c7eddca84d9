//! Eight vertices in AVX2 lanes: the AVX2 copy of the shared lane arithmetic (`lanes.rs`), and
//! the loads, stores and transposes of the 8-lane skinning kernels (`dual_quat_avx2`,
//! `linear_avx2`). Every function here is compiled for the AVX2 level of `crate::cpu` (AVX2 with
//! FMA; no fused multiply-add is ever emitted, so the bits are the baseline's).

use std::arch::x86_64::*;

super::lanes::lane_kernels! {
    features: "avx2,fma",
    register: __m256,
    lanes: 8,
    add: _mm256_add_ps,
    sub: _mm256_sub_ps,
    mul: _mm256_mul_ps,
    fma: _mm256_fmadd_ps,
    fms: _mm256_fmsub_ps,
    div: _mm256_div_ps,
    sqrt: _mm256_sqrt_ps,
    splat: _mm256_set1_ps,
    copysign: copysign,
    div_if_positive: div_if_positive,
    scale_or_zero: scale_or_zero,
    load_xyz: load_xyz,
    store_xyz: store_xyz,
}

/// `magnitude`'s magnitude with `sign`'s sign bit, per lane (glam's `Vec4::copysign`).
#[inline]
#[target_feature(enable = "avx2,fma")]
fn copysign(magnitude: __m256, sign: __m256) -> __m256 {
    let bit = _mm256_set1_ps(-0.0);
    _mm256_or_ps(_mm256_and_ps(sign, bit), _mm256_andnot_ps(bit, magnitude))
}

/// `num / den` in the lanes where `den > 0`, `+0` in the others (and where `den` is NaN).
#[inline]
#[target_feature(enable = "avx2,fma")]
fn div_if_positive(num: __m256, den: __m256) -> __m256 {
    let positive = _mm256_cmp_ps::<_CMP_GT_OQ>(den, _mm256_setzero_ps());
    _mm256_and_ps(_mm256_div_ps(num, den), positive)
}

/// Each of `v` times `rcp` in the lanes where `0 < rcp < ∞`, `+0` in the others (the last step of
/// glam's `normalize_or_zero`).
#[inline]
#[target_feature(enable = "avx2,fma")]
fn scale_or_zero(v: [__m256; 3], rcp: __m256) -> [__m256; 3] {
    let ok = _mm256_and_ps(
        _mm256_cmp_ps::<_CMP_LT_OQ>(rcp, _mm256_set1_ps(f32::INFINITY)),
        _mm256_cmp_ps::<_CMP_GT_OQ>(rcp, _mm256_setzero_ps()),
    );
    v.map(|c| _mm256_and_ps(_mm256_mul_ps(c, rcp), ok))
}

/// Transposes four rows of `[a | b]` 4-vectors into the components: lane `i` of result `c` is
/// row `i`'s component `c` (lanes 0–3 from the `a` halves, 4–7 from the `b` halves).
#[inline]
#[target_feature(enable = "avx2,fma")]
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
/// `p` is valid for reading 24 floats.
#[inline]
#[target_feature(enable = "avx2,fma")]
pub(super) unsafe fn load_xyz(p: *const f32) -> [__m256; 3] {
    // SAFETY: the 24 floats from `p` are readable (# Safety).
    let (a, b, c) = unsafe {
        (
            _mm256_loadu_ps(p),
            _mm256_loadu_ps(p.add(8)),
            _mm256_loadu_ps(p.add(16)),
        )
    };
    deinterleave_xyz(a, b, c)
}

/// Eight packed `[x, y, z]` in three registers as x, y, z in lanes.
#[inline]
#[target_feature(enable = "avx2,fma")]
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
/// `p` is valid for writing 24 floats.
#[inline]
#[target_feature(enable = "avx2,fma")]
pub(super) unsafe fn store_xyz(p: *mut f32, [x, y, z]: [__m256; 3]) {
    let x = _mm256_permutevar8x32_ps(x, _mm256_setr_epi32(0, 3, 6, 1, 4, 7, 2, 5));
    let y = _mm256_permutevar8x32_ps(y, _mm256_setr_epi32(5, 0, 3, 6, 1, 4, 7, 2));
    let z = _mm256_permutevar8x32_ps(z, _mm256_setr_epi32(2, 5, 0, 3, 6, 1, 4, 7));
    let a = _mm256_blend_ps::<AT_25>(_mm256_blend_ps::<AT_147>(x, y), z);
    let b = _mm256_blend_ps::<AT_25>(_mm256_blend_ps::<AT_147>(z, x), y);
    let c = _mm256_blend_ps::<AT_25>(_mm256_blend_ps::<AT_147>(y, z), x);
    // SAFETY: the 24 floats from `p` are writable (# Safety).
    unsafe {
        _mm256_storeu_ps(p, a);
        _mm256_storeu_ps(p.add(8), b);
        _mm256_storeu_ps(p.add(16), c);
    }
}
