//! [`super::blend::blend`] with AVX2: two joints per 256-bit register (joint j in the low 128
//! bits, j + 1 in the high), four joints per step with every layer's sums kept in registers (two
//! independent pairs, so that the out-of-order core overlaps their dot → flip → sum chains).
//! Per lane, the operations and their order are those of the 4-lane blend (no fused
//! multiply-adds; the four joints' square roots and divides are gathered into one `sqrt` and one
//! divide, which are exact per lane), so the output has the bits of the baseline build.

use std::arch::x86_64::*;

use super::blend::{Layer, TS};
use crate::math::Transform;

/// `f32`s per `Transform` (48 bytes), and the offsets of `[tx ty tz sx]` and `[tz sx sy sz]`.
const STRIDE: usize = std::mem::size_of::<Transform>() / 4;
const TS4: usize = TS / 4;
const ZS4: usize = TS4 + 2;
const _: () = assert!(STRIDE == 12);

/// Blends as [`super::blend::blend`] does, for `rest.len() >= 4`; the caller has checked every
/// length and weight.
///
/// # Safety
/// The CPU must have AVX2; `out` and every layer's pose and mask have `rest.len()` elements, at
/// least four.
#[target_feature(enable = "avx2")]
pub(super) unsafe fn blend(
    rest: &[Transform],
    layers: &[Layer],
    threshold: f32,
    out: &mut [Transform],
) {
    let n = rest.len();
    debug_assert!(n >= 4 && out.len() == n);
    let threshold = _mm256_set1_ps(threshold);
    // Groups of four joints; when the count is not a multiple of four, the last group is the last
    // four joints (recomputing up to three, with the same result).
    let last = (!n.is_multiple_of(4)).then_some(n - 4);
    for j in (0..n / 4).map(|g| 4 * g).chain(last) {
        // SAFETY: j + 3 < n, and every slice has n elements.
        unsafe { group(rest, layers, threshold, out.as_mut_ptr(), j) };
    }
}

/// Weighted sums of two joints' transforms (`Sum` of the 4-lane blend, twice).
#[derive(Clone, Copy)]
struct Pair {
    q: __m256,
    ts: __m256,
    zs: __m256,
    total: __m256,
}

/// Joints `j..j + 4` of every layer into `out`.
///
/// # Safety
/// The CPU must have AVX2; `j + 3 < rest.len()`, every layer's pose and mask and `out` have
/// `rest.len()` elements.
#[inline]
#[target_feature(enable = "avx2")]
unsafe fn group(
    rest: &[Transform],
    layers: &[Layer],
    threshold: __m256,
    out: *mut Transform,
    j: usize,
) {
    let zero = _mm256_setzero_ps();
    let (mut a, mut b) = match layers.first() {
        None => {
            let z = Pair {
                q: zero,
                ts: zero,
                zs: zero,
                total: zero,
            };
            (z, z)
        }
        // SAFETY: joints j..j + 4 of the layer's pose and mask exist (the caller's promise).
        Some(l) => unsafe {
            let p = l.pose.as_ptr().add(j);
            (
                Pair::first(p, weights(l, j)),
                Pair::first(p.add(2), weights(l, j + 2)),
            )
        },
    };
    for l in layers.iter().skip(1) {
        // SAFETY: as above, for every layer.
        unsafe {
            let p = l.pose.as_ptr().add(j);
            a.add(p, weights(l, j));
            b.add(p.add(2), weights(l, j + 2));
        }
    }
    // SAFETY: joints j..j + 4 of `rest` and `out` exist (the caller's promise).
    unsafe {
        let r = rest.as_ptr().add(j);
        a.fill_rest(r, threshold);
        b.fill_rest(r.add(2), threshold);
        normalise(&a, &b, r, out.add(j));
    }
}

/// Layer `l`'s weights of joints `j` and `j + 1`, each in four lanes: `max(weight · mask, 0)`.
///
/// # Safety
/// The CPU must have AVX2; the mask, if any, has elements `j` and `j + 1`.
#[inline]
#[target_feature(enable = "avx2")]
unsafe fn weights(l: &Layer, j: usize) -> __m256 {
    let w = match l.mask {
        None => _mm256_set1_ps(l.weight),
        Some(m) => {
            // SAFETY: elements j and j + 1 exist (the caller's promise).
            let (mj, mk) = unsafe {
                let m = m.as_ptr().add(j);
                (*m, *m.add(1))
            };
            let lo = _mm_set1_ps(l.weight * mj);
            let hi = _mm_set1_ps(l.weight * mk);
            _mm256_insertf128_ps::<1>(_mm256_castps128_ps256(lo), hi)
        }
    };
    _mm256_max_ps(w, _mm256_setzero_ps())
}

/// Four consecutive `f32`s at `a` in the low half, at `a + STRIDE` in the high half.
///
/// # Safety
/// The CPU must have AVX2; `a..a + 4` and `a + STRIDE..a + STRIDE + 4` are readable.
#[inline]
#[target_feature(enable = "avx2")]
unsafe fn load2(a: *const f32) -> __m256 {
    // SAFETY: both four-float runs are readable (the caller's promise); loadu needs no alignment.
    unsafe {
        _mm256_insertf128_ps::<1>(
            _mm256_castps128_ps256(_mm_loadu_ps(a)),
            _mm_loadu_ps(a.add(STRIDE)),
        )
    }
}

/// Rotation, `[tx ty tz sx]` and `[tz sx sy sz]` of joints `p` and `p + 1` (see `load_ts` of the
/// 4-lane blend).
///
/// # Safety
/// The CPU must have AVX2; `p` and `p + 1` are readable transforms.
#[inline]
#[target_feature(enable = "avx2")]
unsafe fn load(p: *const Transform) -> [__m256; 3] {
    // f32s 0..4, 4..8 and 6..10 of two `repr(C)` transforms: rotation, translation and scale,
    // never the padding (f32s 10 and 11), as `load_ts` of the 4-lane blend reads them.
    let f = p.cast::<f32>();
    // SAFETY: every run read lies within the two transforms (the caller's promise).
    unsafe { [load2(f), load2(f.add(TS4)), load2(f.add(ZS4))] }
}

/// `a · b` in every lane of each half, with the shuffles and adds of the 4-lane `dot`.
#[inline]
#[target_feature(enable = "avx2")]
fn dot(a: __m256, b: __m256) -> __m256 {
    let m = _mm256_mul_ps(a, b);
    let m = _mm256_add_ps(m, _mm256_permute_ps::<0b01_00_11_10>(m)); // + zwxy
    _mm256_add_ps(m, _mm256_permute_ps::<0b10_11_00_01>(m)) // + yxwz
}

/// Lane-wise `if mask { t } else { f }`, as glam's `select`.
#[inline]
#[target_feature(enable = "avx2")]
fn select(mask: __m256, t: __m256, f: __m256) -> __m256 {
    _mm256_or_ps(_mm256_andnot_ps(mask, f), _mm256_and_ps(t, mask))
}

impl Pair {
    /// The sums of `p`'s two joints alone, with weights `w`.
    ///
    /// # Safety
    /// As [`load`].
    #[inline]
    #[target_feature(enable = "avx2")]
    unsafe fn first(p: *const Transform, w: __m256) -> Pair {
        // SAFETY: the caller's promise.
        let [q, ts, zs] = unsafe { load(p) };
        Pair {
            q: _mm256_mul_ps(q, w),
            ts: _mm256_mul_ps(ts, w),
            zs: _mm256_mul_ps(zs, w),
            total: w,
        }
    }

    /// Adds `p`'s two joints with weights `w`, each rotation flipped onto its sum's hemisphere
    /// (`-w` is `w` with its sign bit flipped, as glam negates).
    ///
    /// # Safety
    /// As [`load`].
    #[inline]
    #[target_feature(enable = "avx2")]
    unsafe fn add(&mut self, p: *const Transform, w: __m256) {
        // SAFETY: the caller's promise.
        let [q, ts, zs] = unsafe { load(p) };
        let flip = _mm256_cmp_ps::<_CMP_LT_OQ>(dot(self.q, q), _mm256_setzero_ps());
        let wq = _mm256_xor_ps(w, _mm256_and_ps(flip, _mm256_set1_ps(-0.0)));
        self.q = _mm256_add_ps(self.q, _mm256_mul_ps(q, wq));
        self.ts = _mm256_add_ps(self.ts, _mm256_mul_ps(ts, w));
        self.zs = _mm256_add_ps(self.zs, _mm256_mul_ps(zs, w));
        self.total = _mm256_add_ps(self.total, w);
    }

    /// Adds the rest pose `r` with weight `threshold - total` where that is positive; one
    /// well-predicted branch for the common case of both totals at or above the threshold.
    ///
    /// # Safety
    /// As [`load`], for `r`.
    #[inline]
    #[target_feature(enable = "avx2")]
    unsafe fn fill_rest(&mut self, r: *const Transform, threshold: __m256) {
        let w = _mm256_max_ps(_mm256_sub_ps(threshold, self.total), _mm256_setzero_ps());
        let some = _mm256_cmp_ps::<_CMP_GT_OQ>(w, _mm256_setzero_ps());
        if _mm256_movemask_ps(some) == 0 {
            return;
        }
        let old = *self;
        // SAFETY: the caller's promise.
        unsafe { self.add(r, w) };
        self.q = select(some, self.q, old.q);
        self.ts = select(some, self.ts, old.ts);
        self.zs = select(some, self.zs, old.zs);
    }

    /// The rotations times `qinv`, translations and scales times `tinv`.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn scaled(&self, qinv: __m256, tinv: __m256) -> [__m256; 3] {
        [
            _mm256_mul_ps(self.q, qinv),
            _mm256_mul_ps(self.ts, tinv),
            _mm256_mul_ps(self.zs, tinv),
        ]
    }
}

/// Divides the sums of joints `j..j + 4` (pairs `a`, `b`) by their totals, normalises their
/// rotations and stores them at `out`; zero totals and cancelled rotations keep `rest`'s (see
/// `Sum::normalise` of the 4-lane blend).
///
/// # Safety
/// The CPU must have AVX2; `rest..rest + 4` are readable and `out..out + 4` writable transforms.
#[inline]
#[target_feature(enable = "avx2")]
unsafe fn normalise(a: &Pair, b: &Pair, rest: *const Transform, out: *mut Transform) {
    let (len_a, len_b) = (dot(a.q, a.q), dot(b.q, b.q));
    // [√l0 t0 √l2 t2 | √l1 t1 √l3 t3], one divide, then each reciprocal back across four lanes.
    let roots = _mm256_sqrt_ps(_mm256_shuffle_ps::<0>(len_a, len_b));
    let totals = _mm256_shuffle_ps::<0>(a.total, b.total);
    let inv = _mm256_div_ps(
        _mm256_set1_ps(1.0),
        _mm256_blend_ps::<0b1010_1010>(roots, totals),
    );
    let mut sa = a.scaled(
        _mm256_permute_ps::<0x00>(inv),
        _mm256_permute_ps::<0x55>(inv),
    );
    let mut sb = b.scaled(
        _mm256_permute_ps::<0xAA>(inv),
        _mm256_permute_ps::<0xFF>(inv),
    );
    let (zero, tiny) = (_mm256_setzero_ps(), _mm256_set1_ps(1e-12));
    let (some_a, some_b) = (
        _mm256_cmp_ps::<_CMP_GT_OQ>(a.total, zero),
        _mm256_cmp_ps::<_CMP_GT_OQ>(b.total, zero),
    );
    let turned_a = _mm256_and_ps(_mm256_cmp_ps::<_CMP_GT_OQ>(len_a, tiny), some_a);
    let turned_b = _mm256_and_ps(_mm256_cmp_ps::<_CMP_GT_OQ>(len_b, tiny), some_b);
    // `turned` implies `some`: when all eight lanes are turned, nothing falls back.
    if _mm256_movemask_ps(_mm256_and_ps(turned_a, turned_b)) != 0xff {
        for (s, turned, some, r) in [
            (&mut sa, turned_a, some_a, rest),
            // SAFETY: within the caller's four transforms.
            (&mut sb, turned_b, some_b, unsafe { rest.add(2) }),
        ] {
            // SAFETY: `r` is `rest` or `rest + 2`, within the caller's four transforms.
            let [q, ts, zs] = unsafe { load(r) };
            *s = [
                select(turned, s[0], q),
                select(some, s[1], ts),
                select(some, s[2], zs),
            ];
        }
    }
    // SAFETY: `out..out + 4` are writable (the caller's promise); each store2 writes within
    // two of them.
    unsafe {
        for (s, o) in [(sa, out), (sb, out.add(2))] {
            store2(o.cast::<f32>(), s[0]);
            store2(o.cast::<f32>().add(TS4), s[1]);
            store2(o.cast::<f32>().add(ZS4), s[2]);
        }
    }
}

/// Writes the halves of `v` as in [`load2`]. The `ts` and `zs` writes overlap in two lanes, where
/// they hold the same sums (as in the 4-lane `store_ts`).
///
/// # Safety
/// The CPU must have AVX2; `a..a + 4` and `a + STRIDE..a + STRIDE + 4` are writable.
#[inline]
#[target_feature(enable = "avx2")]
unsafe fn store2(a: *mut f32, v: __m256) {
    // SAFETY: both runs are writable (the caller's promise); storeu needs no alignment.
    unsafe {
        _mm_storeu_ps(a, _mm256_castps256_ps128(v));
        _mm_storeu_ps(a.add(STRIDE), _mm256_extractf128_ps::<1>(v));
    }
}
