//! Linear blend skinning of palettes of at most 32 joints, sixteen vertices per AVX-512 register,
//! for influence widths 3 and 4 (the lane machinery: `lanes_avx512`).
//!
//! Each lane does the operations of `Linear::blend` and, through `linear_lanes`, of
//! `Linear::point` and `Linear::normal` in their order and without fused multiply-adds, so the
//! output has the bits of the baseline build. A palette matrix is twelve table components (three
//! columns and the translation), looked up for sixteen vertices at once.

use std::arch::x86_64::*;

use glam::Affine3A;

use super::deform::Block;
use super::lanes::{skin_groups, Lanes};
use super::lanes_avx512::{fits as lanes_fit, lookup, quarters, table, Influences16, Table};
use super::linear_lanes::Affine;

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
    // SAFETY: the caller upholds this function's `# Safety` contract, which is all the body relies on.
    unsafe {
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
}

/// [`block`] for influence width `W`, with the first `Q` registers of each component's table.
///
/// # Safety
/// [`fits`] holds for the block.
#[inline]
#[target_feature(enable = "avx512f")]
unsafe fn lanes<const W: usize, const Q: usize>(table: &Table<12>, b: Block<'_>) {
    let (js, ws) = (b.joints, b.weights);
    // SAFETY (of every unsafe call in `matrices`): the CPU has AVX-512F (`fits`), and the slices
    // hold sixteen vertices' `W` influences each.
    let matrices = |v: usize| unsafe {
        let inf = Influences16::<W>::load(&js[v * W..(v + 16) * W], &ws[v * W..(v + 16) * W]);
        let (idx, high, w) = inf.get::<Q>(0);
        let mut m: [__m512; 12] = std::array::from_fn(|c| lookup::<Q>(&table[c], idx, high).mul(w));
        for k in 1..W {
            let (idx, high, w) = inf.get::<Q>(k);
            for (c, m) in m.iter_mut().enumerate() {
                *m = m.add(lookup::<Q>(&table[c], idx, high).mul(w));
            }
        }
        let part = |i: usize| [m[i], m[i + 1], m[i + 2]];
        Affine {
            x: part(0),
            y: part(3),
            z: part(6),
            t: part(9),
        }
    };
    // SAFETY: the CPU has AVX-512F and the block sixteen vertices or more (`fits`).
    unsafe { skin_groups::<__m512, _>(b, matrices) }
}
