//! Dual quaternion skinning of a rigid palette of at most 64 joints, sixteen vertices per
//! AVX-512 register, for influence widths 3 and 4 (the lane machinery: `lanes_avx512`).
//!
//! The arithmetic is `dual_quat_lanes`' (that of the 4-lane blend in `dual_quat.rs`, in its
//! order and without fused multiply-adds), so the output has the bits of the baseline build. Twice the lanes per instruction is most of the
//! gain over AVX2, the rest is the register table instead of per-vertex loads and transposes.

use std::arch::x86_64::*;

use super::deform::Block;
use super::dual_quat_lanes::Motion;
use super::lanes::skin_groups;
use super::lanes_avx512::{
    fits as lanes_fit, lookup, quarters, table, Influences16, Table, MAX_JOINTS,
};
use crate::math::DualQuat;

/// Whether [`rigid_block`] takes this block (`lanes_avx512::fits`; up to 64 joints, where the
/// two-permute lookups still beat the AVX2 kernel's per-vertex loads and transposes).
#[inline(always)]
pub(super) fn fits(dq: &[DualQuat], b: &Block<'_>) -> bool {
    lanes_fit(dq.len(), MAX_JOINTS, b)
}

/// Skins one block with a rigid dual quaternion palette.
///
/// # Safety
/// [`fits`] must hold for the block. Joint indices below `dq.len()` (checked by `deform`; a
/// larger one would read another joint's lane or a zero, never memory).
#[target_feature(enable = "avx512f")]
pub(super) unsafe fn rigid_block(dq: &[DualQuat], b: Block<'_>) {
    // SAFETY: the caller upholds this function's `# Safety` contract, which is all the body relies on.
    unsafe {
        // Components real x, y, z, w, dual x, y, z, w.
        let t = table::<8>(dq.len(), |j| {
            let (r, d) = (dq[j].real, dq[j].dual);
            [r.x, r.y, r.z, r.w, d.x, d.y, d.z, d.w]
        });
        match (b.width == 3, quarters(dq.len())) {
            (true, 1) => rigid_lanes::<3, 1>(&t, b),
            (true, 2) => rigid_lanes::<3, 2>(&t, b),
            (true, _) => rigid_lanes::<3, 4>(&t, b),
            (false, 1) => rigid_lanes::<4, 1>(&t, b),
            (false, 2) => rigid_lanes::<4, 2>(&t, b),
            (false, _) => rigid_lanes::<4, 4>(&t, b),
        }
    }
}

/// [`rigid_block`] for influence width `W`, with the first `Q` registers of each component's table.
///
/// # Safety
/// [`fits`] holds for the block.
#[inline]
#[target_feature(enable = "avx512f")]
unsafe fn rigid_lanes<const W: usize, const Q: usize>(table: &Table<8>, b: Block<'_>) {
    let (js, ws) = (b.joints, b.weights);
    // SAFETY (of every unsafe call in `motion`): the CPU has AVX-512F (`fits`), and the slices
    // hold sixteen vertices' `W` influences each.
    let motion = |v: usize| unsafe {
        let inf = Influences16::<W>::load(&js[v * W..(v + 16) * W], &ws[v * W..(v + 16) * W]);
        let influence = |k: usize| {
            let (idx, high, w) = inf.get::<Q>(k);
            let c = |c: usize| lookup::<Q>(&table[c], idx, high);
            ([c(0), c(1), c(2), c(3)], [c(4), c(5), c(6), c(7)], w)
        };
        Motion::blend(W, influence)
    };
    // SAFETY: the CPU has AVX-512F and the block sixteen vertices or more (`fits`).
    unsafe { skin_groups::<__m512, _>(b, motion) }
}
