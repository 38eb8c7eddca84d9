//! Dual quaternion skinning of a rigid palette of at most 64 joints, sixteen vertices per
//! AVX-512 register, for influence widths 3 and 4 (the lane machinery: `lanes_avx512`).
//!
//! Each lane does the operations of `dual_quat_avx2`'s eight-lane blend (itself those of the
//! 4-lane blend in `dual_quat.rs`), in the same order and without fused multiply-adds, so the
//! output has the bits of the baseline build. Twice the lanes per instruction is most of the
//! gain over AVX2, the rest is the register table instead of per-vertex loads and transposes. The
//! arithmetic on the lanes (`Motion`, `skin_groups`) is the template's (`lanes.rs`), shared with
//! `dual_quat_avx2`.

use super::deform::Block;
use super::lanes_avx512::{
    fits as lanes_fit, lookup, quarters, skin_groups, table, Influences16, Motion, Table,
    MAX_JOINTS,
};
use crate::math::DualQuat;

/// Whether [`rigid_block`] takes this block (`lanes_avx512::fits`; up to 64 joints, where the
/// two-permute lookups still beat the AVX2 kernel's per-vertex loads and transposes).
#[inline(always)]
pub(super) fn fits(dq: &[DualQuat], b: &Block<'_>) -> bool {
    lanes_fit(dq.len(), MAX_JOINTS, b)
}

/// Skins one block with a rigid dual quaternion palette. For the blocks [`fits`] takes: on
/// others the output is wrong (a width other than 3 is read as 4, joints beyond the table are
/// zeros), though every read stays in bounds.
#[target_feature(enable = "avx512f")]
pub(super) fn rigid_block(dq: &[DualQuat], b: Block<'_>) {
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

/// [`rigid_block`] for influence width `W`, with the first `Q` registers of each component's
/// table: influence `k` of sixteen vertices is a lookup per component, blended by
/// [`Motion::blend`].
#[inline]
#[target_feature(enable = "avx512f")]
fn rigid_lanes<const W: usize, const Q: usize>(table: &Table<8>, b: Block<'_>) {
    let (js, ws) = (b.joints, b.weights);
    skin_groups(
        b,
        |v| {
            let inf = Influences16::<W>::load(&js[v * W..(v + 16) * W], &ws[v * W..(v + 16) * W]);
            Motion::blend::<W>(W, |k| {
                let (idx, high, w) = inf.get::<Q>(k);
                let c = |c: usize| lookup::<Q>(&table[c], idx, high);
                ([c(0), c(1), c(2), c(3)], [c(4), c(5), c(6), c(7)], w)
            })
        },
        |m, p| m.point(p),
        |m, n| m.vector(n),
    );
}
