//! Linear blend skinning of palettes of at most 32 joints, sixteen vertices per AVX-512 register,
//! for influence widths 3 and 4 (the lane machinery: `lanes_avx512`).
//!
//! Each lane does the operations of `Linear::blend`, `Linear::point` and `Linear::normal` (glam's
//! `Mat3A * Vec3A`, `normalize_or_zero`) in their order and without fused multiply-adds, so the
//! output has the bits of the baseline build. A palette matrix is twelve table components (three
//! columns and the translation), looked up for sixteen vertices at once; the transform and the
//! group loop (`Affine`, `skin_groups`) are the template's (`lanes.rs`), shared with `linear_avx2`.

use std::arch::x86_64::*;

use glam::Affine3A;

use super::deform::Block;
use super::lanes_avx512::{
    fits as lanes_fit, lookup, quarters, skin_groups, table, Affine, Influences16, Table,
};

/// Whether [`block`] takes this block (`lanes_avx512::fits`). Up to 32 joints: a matrix is twelve
/// lookups, and with 64 joints (two permutes and a blend per lookup) the AVX2 kernel's two loads
/// per influence are faster (`docs/bench/skinning.md`).
#[inline(always)]
pub(super) fn fits(palette: &[Affine3A], b: &Block<'_>) -> bool {
    lanes_fit(palette.len(), 32, b)
}

/// Skins one block. For the blocks [`fits`] takes: on others the output is wrong (a width other
/// than 3 is read as 4, joints beyond the table are zeros), though every read stays in bounds.
#[target_feature(enable = "avx512f")]
pub(super) fn block(palette: &[Affine3A], b: Block<'_>) {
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

/// [`block`] for influence width `W`, with the first `Q` registers of each component's table:
/// the weighted sum of sixteen vertices' matrices, a lookup per component and influence.
#[inline]
#[target_feature(enable = "avx512f")]
fn lanes<const W: usize, const Q: usize>(table: &Table<12>, b: Block<'_>) {
    let (js, ws) = (b.joints, b.weights);
    skin_groups(
        b,
        |v| {
            let inf = Influences16::<W>::load(&js[v * W..(v + 16) * W], &ws[v * W..(v + 16) * W]);
            let (idx, high, w) = inf.get::<Q>(0);
            let mut m: [__m512; 12] =
                std::array::from_fn(|c| _mm512_mul_ps(lookup::<Q>(&table[c], idx, high), w));
            for k in 1..W {
                let (idx, high, w) = inf.get::<Q>(k);
                for (c, m) in m.iter_mut().enumerate() {
                    *m = _mm512_add_ps(*m, _mm512_mul_ps(lookup::<Q>(&table[c], idx, high), w));
                }
            }
            Affine {
                x: [m[0], m[1], m[2]],
                y: [m[3], m[4], m[5]],
                z: [m[6], m[7], m[8]],
                t: [m[9], m[10], m[11]],
            }
        },
        |m, p| m.point(p),
        |m, n| m.normal(n),
    );
}
