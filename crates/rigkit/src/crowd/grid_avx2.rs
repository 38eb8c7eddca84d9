//! The grid's AVX2 scans: eight slots per register for [`Grid::scan_slots`] and the
//! [`Grid::k_nearest`] rows that leave out one index, and the rank placement of its sort four
//! keys at a time. Each gives the hits and the bits of the scalar path (the distances are
//! `(q - p).length_squared()` per lane, without fused multiply-adds). A child module of `grid`,
//! so it reads the grid's slots directly.

use std::arch::x86_64::*;
use std::cell::Cell;

use glam::Vec2;

use super::{unkey, Grid, Neighbour, LANES, SHORT};

/// For each 8-bit mask, the positions of its set bits in order, one per byte: the lane
/// permutation that packs the kept lanes of a group to its front ([`Grid::keep_avx2`]).
pub(in crate::crowd) const PACK: [u64; 256] = {
    let mut table = [0u64; 256];
    let mut mask = 0;
    while mask < 256 {
        let (mut bit, mut kept) = (0, 0);
        while bit < 8 {
            if mask >> bit & 1 == 1 {
                table[mask] |= (bit as u64) << (8 * kept);
                kept += 1;
            }
            bit += 1;
        }
        mask += 1;
    }
    table
};

/// The rank placement of `sort_neighbours`, the ranks counted four keys at a time (the keys
/// are below 2^63, so the signed compare orders them as unsigned; those past the list are
/// never below).
///
/// # Safety
/// The CPU has the AVX2 level (`crate::cpu::avx2`).
#[target_feature(enable = "avx2,fma,popcnt")]
pub(super) unsafe fn place_by_rank(out: &mut [Neighbour], keys: &[u64; SHORT]) {
    let groups = out.len().div_ceil(4);
    let mut lanes = [0u64; 4];
    for &key in &keys[..out.len()] {
        let k = _mm256_set1_epi64x(key as i64);
        let mut count = _mm256_setzero_si256();
        for group in keys.chunks_exact(4).take(groups) {
            // SAFETY: a chunk is four u64s.
            let g = unsafe { _mm256_loadu_si256(group.as_ptr() as *const __m256i) };
            // Lanes below `key` are -1.
            count = _mm256_sub_epi64(count, _mm256_cmpgt_epi64(k, g));
        }
        // SAFETY: four u64s.
        unsafe { _mm256_storeu_si256(lanes.as_mut_ptr() as *mut __m256i, count) };
        out[lanes.iter().sum::<u64>() as usize] = unkey(key);
    }
}

/// What a [`Grid::keep_avx2`] row scan keeps, and where: the points within `bound` of `p` but
/// index `me`, appended to `out`, which `trim` cuts down (and `bound` with it) whenever it
/// reaches `limit` pairs.
pub(super) struct Keep<'a, T: Fn(&mut Vec<Neighbour>)> {
    /// The query point.
    pub p: Vec2,
    /// The one index left out (the querying agent's own).
    pub me: u32,
    /// The squared search radius; `trim` shrinks it.
    pub bound: &'a Cell<f32>,
    /// The length of `out` at which `trim` runs.
    pub limit: usize,
    /// The (squared distance, index) pairs kept so far, unsorted.
    pub out: &'a mut Vec<Neighbour>,
    /// Sorts `out`, cuts it to the nearest and sets `bound` to the farthest kept.
    pub trim: &'a T,
}

impl Grid {
    /// The squared distances from (`px`, `py`) to the eight points of the slots from `base`,
    /// and which of those slots are below `e`: the one distance computation of the AVX2 scans.
    /// Each lane computes `(q - p).length_squared()` as the scalar path does (no fused
    /// multiply-add), so the distances are the same bits.
    ///
    /// # Safety
    /// The CPU has the AVX2 level, and `base < e <= self.len()` (`xs`/`ys` hold `LANES` entries
    /// past the last slot).
    #[target_feature(enable = "avx2,fma,popcnt")]
    #[inline]
    unsafe fn group_avx2(
        &self,
        px: __m256,
        py: __m256,
        base: usize,
        e: usize,
    ) -> (__m256, __m256i) {
        let lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
        let valid = _mm256_cmpgt_epi32(_mm256_set1_epi32((e - base) as i32), lane);
        // SAFETY: the caller's bounds.
        let (x, y) = unsafe {
            (
                _mm256_loadu_ps(self.xs.as_ptr().add(base)),
                _mm256_loadu_ps(self.ys.as_ptr().add(base)),
            )
        };
        let (dx, dy) = (_mm256_sub_ps(x, px), _mm256_sub_ps(y, py));
        (
            _mm256_add_ps(_mm256_mul_ps(dx, dx), _mm256_mul_ps(dy, dy)),
            valid,
        )
    }

    /// [`Grid::scan_slots`] eight points at a time, with [`Grid::group_avx2`]'s distances: the
    /// same hits and the same bits as the scalar path.
    ///
    /// # Safety
    /// The CPU has the AVX2 level; `s <= e <= self.len()`.
    #[target_feature(enable = "avx2,fma,popcnt")]
    pub(super) unsafe fn scan_avx2(
        &self,
        p: Vec2,
        s: usize,
        e: usize,
        sq: f32,
        visit: &mut impl FnMut(u32, Vec2, f32),
    ) {
        debug_assert!(e + LANES <= self.xs.len() && self.xs.len() == self.ys.len());
        let (px, py, bound) = (_mm256_set1_ps(p.x), _mm256_set1_ps(p.y), _mm256_set1_ps(sq));
        let mut d2s = [0.0f32; LANES];
        for base in (s..e).step_by(LANES) {
            // SAFETY: base < e, and the CPU has the AVX2 level (# Safety).
            let (d2, valid) = unsafe { self.group_avx2(px, py, base, e) };
            let inside = _mm256_cmp_ps::<_CMP_LE_OQ>(d2, bound);
            let mut bits =
                _mm256_movemask_ps(_mm256_and_ps(inside, _mm256_castsi256_ps(valid))) as u32;
            if bits == 0 {
                continue;
            }
            // SAFETY: `d2s` holds LANES floats.
            unsafe { _mm256_storeu_ps(d2s.as_mut_ptr(), d2) };
            while bits != 0 {
                let l = bits.trailing_zeros() as usize;
                bits &= bits - 1;
                let k = base + l;
                visit(self.index[k], self.point(k), d2s[l]);
            }
        }
    }

    /// The row scan of a [`Grid::k_nearest`] query that leaves out one index only: appends
    /// (squared distance, index) of every point of slots `s..e` that `keep` takes to
    /// `keep.out`, eight at a time, packed by a permutation (no branch per point), and trims
    /// when `keep.limit` is reached. The distances are [`Grid::group_avx2`]'s, the same bits as
    /// the scalar path's.
    ///
    /// # Safety
    /// The CPU has the AVX2 level; `s <= e <= self.len()`.
    #[target_feature(enable = "avx2,fma,popcnt")]
    pub(super) unsafe fn keep_avx2<T: Fn(&mut Vec<Neighbour>)>(
        &self,
        keep: &mut Keep<'_, T>,
        s: usize,
        e: usize,
    ) {
        let Keep {
            p,
            me,
            bound,
            limit,
            ref mut out,
            trim,
        } = *keep;
        debug_assert!(e + LANES <= self.xs.len() && e <= self.index.len());
        let (px, py) = (_mm256_set1_ps(p.x), _mm256_set1_ps(p.y));
        let me = _mm256_set1_epi32(me as i32);
        let mut sq = _mm256_set1_ps(bound.get());
        // At most one pair per slot, and a group stores a whole register: no reallocation
        // below, and the length stays in a register.
        out.reserve(e - s + LANES);
        let (mut dst, mut len) = (out.as_mut_ptr() as *mut f32, out.len());
        for base in (s..e).step_by(LANES) {
            // SAFETY: base < e, and the CPU has the AVX2 level (# Safety).
            let (d2, valid) = unsafe { self.group_avx2(px, py, base, e) };
            // SAFETY: the masked load reads only the `index` entries below e.
            let index = unsafe {
                _mm256_maskload_epi32(self.index.as_ptr().add(base) as *const i32, valid)
            };
            let kept = _mm256_andnot_si256(
                _mm256_cmpeq_epi32(index, me),
                _mm256_and_si256(
                    valid,
                    _mm256_castps_si256(_mm256_cmp_ps::<_CMP_LE_OQ>(d2, sq)),
                ),
            );
            let bits = _mm256_movemask_ps(_mm256_castsi256_ps(kept)) as usize;
            // The kept lanes to the front, as (distance, index) pairs.
            let order = _mm256_cvtepu8_epi32(_mm_cvtsi64_si128(PACK[bits] as i64));
            let d2 = _mm256_permutevar8x32_ps(d2, order);
            let index = _mm256_castsi256_ps(_mm256_permutevar8x32_epi32(index, order));
            let (lo, hi) = (_mm256_unpacklo_ps(d2, index), _mm256_unpackhi_ps(d2, index));
            // SAFETY: capacity for LANES more pairs (64 bytes) past `len`, reserved above; the
            // pairs are two f32-sized fields (checked at compile time in `grid`).
            unsafe {
                let at = dst.add(2 * len);
                _mm256_storeu_ps(at, _mm256_permute2f128_ps::<0x20>(lo, hi));
                _mm256_storeu_ps(at.add(LANES), _mm256_permute2f128_ps::<0x31>(lo, hi));
            }
            len += bits.count_ones() as usize;
            if len >= limit {
                // SAFETY: the first `len` pairs are written.
                unsafe { out.set_len(len) };
                trim(out);
                (dst, len) = (out.as_mut_ptr() as *mut f32, out.len());
                sq = _mm256_set1_ps(bound.get());
            }
        }
        // SAFETY: as above.
        unsafe { out.set_len(len) };
    }
}
