//! Linear blend skinning of palettes of at most 32 joints, sixteen vertices per AVX-512 register,
//! for influence widths 3 and 4 (the lane machinery: `lanes_avx512`).
//!
//! Each lane does the operations of `Linear::blend`, `Linear::point` and `Linear::normal` (glam's
//! `Mat3A * Vec3A`, `normalize_or_zero`) in their order and without fused multiply-adds, so the
//! output has the bits of the baseline build. A palette matrix is twelve table components (three
//! columns and the translation), looked up for sixteen vertices at once.
// Issue 17: the generic lane kernels were reverted (4x slower: the lane methods did not inline
// into the target_feature kernels); until these kernels wrap their unsafe ops in SAFETY blocks:
#![allow(unsafe_op_in_unsafe_fn)]

use std::arch::x86_64::*;

use glam::Affine3A;

use super::deform::{group_starts, Block};
use super::lanes_avx512::{
    fits as lanes_fit, load_xyz, lookup, quarters, store_xyz, table, Influences16, Table,
};

/// Whether [`block`] takes this block (`lanes_avx512::fits`). Up to 32 joints: a matrix is twelve
/// lookups, and the 64-joint lookups (two permutes and a blend each) made the 65,536-vertex /
/// 64-joint LBS slower than the AVX2 kernel's two loads per influence (Python, one thread:
/// 312–435 µs against 243–315).
#[inline(always)]
pub(super) fn fits(palette: &[Affine3A], b: &Block<'_>) -> bool {
    lanes_fit(palette.len(), 32, b)
}

/// Skins one block.
///
/// # Safety
/// [`fits`] must hold for the block. Joint indices below `palette.len()` (checked by
/// `deform`; a larger one would read another joint's lane or a zero, never memory).
#[target_feature(enable = "avx512f")]
pub(super) unsafe fn block(palette: &[Affine3A], b: Block<'_>) {
    // Components: the columns x, y, z and the translation, three coordinates each.
    let t = table::<12>(palette.len(), |j| {
        let m = &palette[j];
        let (x, y, z, t) = (
            m.matrix3.x_axis,
            m.matrix3.y_axis,
            m.matrix3.z_axis,
            m.translation,
        );
        [x.x, x.y, x.z, y.x, y.y, y.z, z.x, z.y, z.z, t.x, t.y, t.z]
    });
    // At most 32 joints ([`fits`]): one or two registers per component.
    match (b.width == 3, quarters(palette.len()) == 1) {
        (true, true) => lanes::<3, 1>(&t, b),
        (true, false) => lanes::<3, 2>(&t, b),
        (false, true) => lanes::<4, 1>(&t, b),
        (false, false) => lanes::<4, 2>(&t, b),
    }
}

/// [`block`] for influence width `W`, with the first `Q` registers of each component's table.
#[inline]
#[target_feature(enable = "avx512f")]
unsafe fn lanes<const W: usize, const Q: usize>(table: &Table<12>, b: Block<'_>) {
    let (mul, add) = (|a, b| _mm512_mul_ps(a, b), |a, b| _mm512_add_ps(a, b));
    let n = b.positions.len();
    let (ps, out) = (
        b.positions.as_ptr() as *const f32,
        b.out_positions.as_mut_ptr() as *mut f32,
    );
    let (ns, out_n) = (
        b.normals.as_ptr() as *const f32,
        b.out_normals.as_mut_ptr() as *mut f32,
    );
    let normals = !b.normals.is_empty();
    for v in group_starts(n, 16) {
        let inf = Influences16::<W>::load(
            &b.joints[v * W..(v + 16) * W],
            &b.weights[v * W..(v + 16) * W],
        );
        let (idx, high, w) = inf.get::<Q>(0);
        let mut m: [__m512; 12] =
            std::array::from_fn(|c| mul(lookup::<Q>(&table[c], idx, high), w));
        for k in 1..W {
            let (idx, high, w) = inf.get::<Q>(k);
            for (c, m) in m.iter_mut().enumerate() {
                *m = add(*m, mul(lookup::<Q>(&table[c], idx, high), w));
            }
        }
        // `Mat3A * Vec3A` per row: `(x_axis x + y_axis y) + z_axis z`.
        let rotate = |[x, y, z]: [__m512; 3]| {
            [0, 1, 2].map(|i| add(add(mul(m[i], x), mul(m[3 + i], y)), mul(m[6 + i], z)))
        };
        // SAFETY: `v + 16 <= n`, and every buffer holds `n` vertices of three floats.
        let r = rotate(load_xyz(ps.add(3 * v)));
        store_xyz(out.add(3 * v), [0, 1, 2].map(|i| add(r[i], m[9 + i])));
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
#[target_feature(enable = "avx512f")]
unsafe fn normalize_or_zero([x, y, z]: [__m512; 3]) -> [__m512; 3] {
    let (mul, add) = (|a, b| _mm512_mul_ps(a, b), |a, b| _mm512_add_ps(a, b));
    let rcp = _mm512_div_ps(
        _mm512_set1_ps(1.0),
        _mm512_sqrt_ps(add(add(mul(x, x), mul(y, y)), mul(z, z))),
    );
    let ok = _mm512_cmp_ps_mask::<_CMP_LT_OQ>(rcp, _mm512_set1_ps(f32::INFINITY))
        & _mm512_cmp_ps_mask::<_CMP_GT_OQ>(rcp, _mm512_setzero_ps());
    [x, y, z].map(|c| _mm512_maskz_mul_ps(ok, c, rcp))
}
