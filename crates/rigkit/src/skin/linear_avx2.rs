//! Linear blend skinning with AVX2: a palette matrix is two 256-bit halves (columns x|y and
//! z|translation, as `Affine3A` lays them out), so the blend takes two multiplies and two adds
//! per influence instead of four of each; the blended matrices of eight vertices are then
//! transposed into lanes for the transform and the normal (on a Zen 3 core, +25% on the
//! 65,536-vertex / 64-joint bench over one vertex at a time: 97 → 123 M vertices/s). The
//! per-lane operations and their order are those of `Linear::blend`, `Linear::point` and
//! `Linear::normal` (no fused multiply-adds), so the output has the bits of the baseline build.
// Issue 17: the generic lane kernels were reverted (4x slower: the lane methods did not inline
// into the target_feature kernels); until these kernels wrap their unsafe ops in SAFETY blocks:
#![allow(unsafe_op_in_unsafe_fn)]

use std::arch::x86_64::*;

use glam::Affine3A;

use super::deform::{group_starts, Block};
use super::lanes_avx2::{load_xyz, store_xyz, transpose4};
use super::linear::Linear;

/// Skins one block; `W` is the influence width (0: only known at run time). Eight vertices at a
/// time: their blended matrices are transposed into lanes, so that the transform and the
/// normal's square root and division run eight-wide. Blocks of fewer than eight vertices take
/// the 4-lane path, which gives the same bits.
///
/// # Safety
/// The CPU must have AVX2.
#[target_feature(enable = "avx2")]
pub(super) unsafe fn block<const W: usize>(palette: &[Affine3A], b: Block<'_>) {
    let width = if W == 0 { b.width } else { W };
    let n = b.positions.len();
    if n < 8 {
        return super::deform::block::<Linear<'_>, W>(&Linear { palette }, b);
    }
    let (ps, out) = (
        b.positions.as_ptr() as *const f32,
        b.out_positions.as_mut_ptr() as *mut f32,
    );
    let (ns, out_n) = (
        b.normals.as_ptr() as *const f32,
        b.out_normals.as_mut_ptr() as *mut f32,
    );
    let normals = !b.normals.is_empty();
    let (mul, add) = (|a, b| _mm256_mul_ps(a, b), |a, b| _mm256_add_ps(a, b));
    for v in group_starts(n, 8) {
        let halves: [(__m256, __m256); 8] = std::array::from_fn(|i| {
            let r = (v + i) * width..(v + i + 1) * width;
            blend::<W>(palette, &b.joints[r.clone()], &b.weights[r])
        });
        // Column c of the eight matrices, its components in lanes: vertices i and i + 4 share a
        // row of the transpose, as in `dual_quat_avx2`.
        let column = |c: usize| {
            let row = |i: usize| {
                let (a, b) = if c < 2 {
                    (halves[i].0, halves[i + 4].0)
                } else {
                    (halves[i].1, halves[i + 4].1)
                };
                if c.is_multiple_of(2) {
                    _mm256_permute2f128_ps::<0x20>(a, b)
                } else {
                    _mm256_permute2f128_ps::<0x31>(a, b)
                }
            };
            transpose4(row(0), row(1), row(2), row(3))
        };
        let (x, y, z, t) = (column(0), column(1), column(2), column(3));
        // `Mat3A * Vec3A` per row: `(x_axis x + y_axis y) + z_axis z`.
        let rotate = |[px, py, pz]: [__m256; 3]| {
            [0, 1, 2].map(|i| add(add(mul(x[i], px), mul(y[i], py)), mul(z[i], pz)))
        };
        // SAFETY: `v + 8 <= n`, and every buffer holds `n` vertices of three floats.
        let r = rotate(load_xyz(ps.add(3 * v)));
        store_xyz(out.add(3 * v), [0, 1, 2].map(|i| add(r[i], t[i])));
        if normals {
            store_xyz(
                out_n.add(3 * v),
                normalize_or_zero(rotate(load_xyz(ns.add(3 * v)))),
            );
        }
    }
}

/// glam's `Vec3A::normalize_or_zero` in lanes: `v / sqrt((x² + y²) + z²)` when that reciprocal
/// is finite and positive, else zero.
#[inline]
#[target_feature(enable = "avx2")]
unsafe fn normalize_or_zero([x, y, z]: [__m256; 3]) -> [__m256; 3] {
    let (mul, add) = (|a, b| _mm256_mul_ps(a, b), |a, b| _mm256_add_ps(a, b));
    let rcp = _mm256_div_ps(
        _mm256_set1_ps(1.0),
        _mm256_sqrt_ps(add(add(mul(x, x), mul(y, y)), mul(z, z))),
    );
    let ok = _mm256_and_ps(
        _mm256_cmp_ps::<_CMP_LT_OQ>(rcp, _mm256_set1_ps(f32::INFINITY)),
        _mm256_cmp_ps::<_CMP_GT_OQ>(rcp, _mm256_setzero_ps()),
    );
    [x, y, z].map(|c| _mm256_and_ps(mul(c, rcp), ok))
}

#[inline]
#[target_feature(enable = "avx2")]
unsafe fn blend<const W: usize>(
    palette: &[Affine3A],
    joints: &[u16],
    weights: &[f32],
) -> (__m256, __m256) {
    // A constant width lets the influence loop unroll.
    let (joints, weights) = if W == 0 {
        (joints, weights)
    } else {
        (&joints[..W], &weights[..W])
    };
    // SAFETY (of the loads): `Affine3A` is `repr(C)`, four 16-byte columns x, y, z, translation.
    let halves = |j: u16| {
        let m = &palette[j as usize] as *const Affine3A as *const f32;
        (_mm256_loadu_ps(m), _mm256_loadu_ps(m.add(8)))
    };
    let (xy, zt) = halves(joints[0]);
    let w = _mm256_set1_ps(weights[0]);
    let (mut xy, mut zt) = (_mm256_mul_ps(xy, w), _mm256_mul_ps(zt, w));
    for (&j, &w) in joints[1..].iter().zip(&weights[1..]) {
        let (mxy, mzt) = halves(j);
        let w = _mm256_set1_ps(w);
        xy = _mm256_add_ps(xy, _mm256_mul_ps(mxy, w));
        zt = _mm256_add_ps(zt, _mm256_mul_ps(mzt, w));
    }
    (xy, zt)
}
