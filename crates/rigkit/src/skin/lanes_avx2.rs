//! Eight vertices in AVX2 lanes: the loads, stores and transposes shared by the 8-lane skinning
//! kernels (`dual_quat_avx2`, `linear_avx2`). Data movement only: no arithmetic, so no bits to
//! keep.
// Issue 17: the generic lane kernels were reverted (4x slower: the lane methods did not inline
// into the target_feature kernels); until these kernels wrap their unsafe ops in SAFETY blocks:
#![allow(unsafe_op_in_unsafe_fn)]

use std::arch::x86_64::*;

/// Transposes four rows of `[a | b]` 4-vectors into the components: lane `i` of result `c` is
/// row `i`'s component `c` (lanes 0–3 from the `a` halves, 4–7 from the `b` halves).
#[inline]
#[target_feature(enable = "avx2")]
pub(super) unsafe fn transpose4(r0: __m256, r1: __m256, r2: __m256, r3: __m256) -> [__m256; 4] {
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
#[inline]
#[target_feature(enable = "avx2")]
pub(super) unsafe fn load_xyz(p: *const f32) -> [__m256; 3] {
    deinterleave_xyz(
        _mm256_loadu_ps(p),
        _mm256_loadu_ps(p.add(8)),
        _mm256_loadu_ps(p.add(16)),
    )
}

/// Eight packed `[x, y, z]` in three registers as x, y, z in lanes.
#[inline]
#[target_feature(enable = "avx2")]
pub(super) unsafe fn deinterleave_xyz(a: __m256, b: __m256, c: __m256) -> [__m256; 3] {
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
#[inline]
#[target_feature(enable = "avx2")]
pub(super) unsafe fn store_xyz(p: *mut f32, [x, y, z]: [__m256; 3]) {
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
