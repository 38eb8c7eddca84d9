//! Dual quaternion skinning of a rigid palette, eight vertices per AVX2 register.
//!
//! Each lane does exactly the operations of the 4-lane blend in `dual_quat.rs` and of
//! `RigidDq::point` / `RigidDq::normal`, in the same order and without fused multiply-adds, so the
//! output has the bits of the baseline (SSE2) build. What changes is the data movement: the
//! quaternions of eight vertices go into lanes with one 4×4 transpose per register half, and
//! positions and normals are read and written in lanes (three blends and a permute per
//! coordinate), so no per-vertex matrix is ever assembled. The arithmetic on the lanes
//! (`Motion`, `skin_groups`) is the template's (`lanes.rs`), shared with `dual_quat_avx512`.

use std::arch::x86_64::*;

use super::deform::{block, Block};
use super::dual_quat::RigidDq;
use super::lanes_avx2::{deinterleave_xyz, load_xyz, skin_groups, transpose4, Motion};
use crate::math::DualQuat;

/// Skins one block with a rigid dual quaternion palette; `W` is the influence width (0: only
/// known at run time). Blocks of fewer than eight vertices take the 4-lane path, which gives the
/// same bits.
#[target_feature(enable = "avx2,fma")]
pub(super) fn rigid_block<const W: usize>(kernel: &RigidDq<'_>, b: Block<'_>) {
    if b.positions.len() < 8 {
        return block::<RigidDq<'_>, W>(kernel, b);
    }
    let dq = kernel.dq;
    match small_palette(dq) {
        Some(table) => rigid_lanes::<W, true>(dq, &table, b),
        None => rigid_lanes::<W, false>(dq, &[_mm256_setzero_ps(); 8], b),
    }
}

/// A palette of at most eight joints as eight registers, one per component (real x, y, z, w,
/// dual x, y, z, w), lane `j` holding joint `j`'s: then one permute per component puts the
/// quaternions of eight vertices' influences in lanes, instead of two loads per vertex and a
/// transpose per part.
#[inline]
#[target_feature(enable = "avx2,fma")]
fn small_palette(dq: &[DualQuat]) -> Option<[__m256; 8]> {
    if dq.len() > 8 {
        return None;
    }
    let mut table = [[0.0f32; 8]; 8];
    for (j, q) in dq.iter().enumerate() {
        for (c, v) in q
            .real
            .to_array()
            .into_iter()
            .chain(q.dual.to_array())
            .enumerate()
        {
            table[c][j] = v;
        }
    }
    // SAFETY: each row is eight floats.
    Some(table.map(|c| unsafe { _mm256_loadu_ps(c.as_ptr()) }))
}

/// [`rigid_block`] for a block of at least eight vertices; `TABLE`: the quaternions come from
/// [`small_palette`]'s registers.
#[inline]
#[target_feature(enable = "avx2,fma")]
fn rigid_lanes<const W: usize, const TABLE: bool>(
    dq: &[DualQuat],
    table: &[__m256; 8],
    b: Block<'_>,
) {
    let width = if W == 0 { b.width } else { W };
    let (js, ws) = (b.joints, b.weights);
    skin_groups(
        b,
        |v| {
            let r = v * width..(v + 8) * width;
            blend8::<W, TABLE>(dq, table, &js[r.clone()], &ws[r], width)
        },
        |m, p| m.point(p),
        |m, n| m.vector(n),
    );
}

/// Influence `k` of eight vertices in lanes (the real and dual parts, components in lanes, and
/// the weights), blended by [`Motion::blend`]. `joints` and `weights` hold `8 * width` entries.
#[inline]
#[target_feature(enable = "avx2,fma")]
fn blend8<const W: usize, const TABLE: bool>(
    dq: &[DualQuat],
    table: &[__m256; 8],
    joints: &[u16],
    weights: &[f32],
    width: usize,
) -> Motion {
    // With a table, the joint indices of influence `k` in lanes: for width 3 read as packed
    // points are (the weights below likewise), else one by one.
    let packed = if TABLE && W == 3 {
        let wide = |i: usize| {
            let eight = &joints[8 * i..][..8];
            // SAFETY: `eight` is eight `u16`s, the 16 bytes loaded.
            let j = unsafe { _mm_loadu_si128(eight.as_ptr() as *const __m128i) };
            _mm256_castsi256_ps(_mm256_cvtepu16_epi32(j))
        };
        let [a, b, c] = deinterleave_xyz(wide(0), wide(1), wide(2));
        [a, b, c].map(|v| _mm256_castps_si256(v))
    } else {
        [_mm256_setzero_si256(); 3]
    };
    let quats = |k: usize| {
        if TABLE {
            let idx = if W == 3 {
                packed[k]
            } else {
                let j = |i: usize| joints[i * width + k] as i32;
                _mm256_setr_epi32(j(0), j(1), j(2), j(3), j(4), j(5), j(6), j(7))
            };
            let c = |c: usize| _mm256_permutevar8x32_ps(table[c], idx);
            return ([c(0), c(1), c(2), c(3)], [c(4), c(5), c(6), c(7)]);
        }
        let q = |i: usize| &dq[joints[i * width + k] as usize];
        // Vertices `i` and `i + 4` in the two halves of a register.
        let pair = |lo: &glam::Quat, hi: &glam::Quat| {
            // SAFETY: a `Quat` is 16 bytes holding x, y, z, w (glam's layout), the floats loaded.
            let (lo, hi) = unsafe {
                (
                    _mm_loadu_ps(lo as *const _ as *const f32),
                    _mm_loadu_ps(hi as *const _ as *const f32),
                )
            };
            _mm256_insertf128_ps::<1>(_mm256_castps128_ps256(lo), hi)
        };
        let real = |i: usize| pair(&q(i).real, &q(i + 4).real);
        let dual = |i: usize| pair(&q(i).dual, &q(i + 4).dual);
        (
            transpose4(real(0), real(1), real(2), real(3)),
            transpose4(dual(0), dual(1), dual(2), dual(3)),
        )
    };
    // Weights of influence `k` in lanes: for widths 4 and 8 by transposes (eight rows of four
    // consecutive weights), for width 3 as packed points are read, else one by one.
    let mut by_transpose = [_mm256_setzero_ps(); 8];
    if W == 3 {
        let packed = &weights[..24];
        // SAFETY: `packed` is the 24 floats `load_xyz` reads.
        by_transpose[..3].copy_from_slice(&unsafe { load_xyz(packed.as_ptr()) });
    }
    if W == 4 || W == 8 {
        for c in 0..W / 4 {
            let row = |i: usize| {
                let (lo, hi) = (
                    &weights[i * W + 4 * c..][..4],
                    &weights[(i + 4) * W + 4 * c..][..4],
                );
                // SAFETY: `lo` and `hi` are four floats each, the floats loaded.
                let (lo, hi) = unsafe { (_mm_loadu_ps(lo.as_ptr()), _mm_loadu_ps(hi.as_ptr())) };
                _mm256_insertf128_ps::<1>(_mm256_castps128_ps256(lo), hi)
            };
            let t = transpose4(row(0), row(1), row(2), row(3));
            by_transpose[4 * c..4 * c + 4].copy_from_slice(&t);
        }
    }
    let weight = |k: usize| {
        if W == 3 || W == 4 || W == 8 {
            by_transpose[k]
        } else {
            let w = |i: usize| weights[i * width + k];
            _mm256_setr_ps(w(0), w(1), w(2), w(3), w(4), w(5), w(6), w(7))
        }
    };
    Motion::blend::<W>(width, |k| {
        let (real, dual) = quats(k);
        (real, dual, weight(k))
    })
}
