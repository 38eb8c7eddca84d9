//! Linear blend skinning with AVX2: a palette matrix is two 256-bit halves (columns x|y and
//! z|translation, as `Affine3A` lays them out), so the blend takes two multiplies and two adds
//! per influence instead of four of each; the blended matrices of eight vertices are then
//! transposed into lanes for the transform and the normal (`Affine`, `skin_groups`: the
//! template's, `lanes.rs`, shared with `linear_avx512`). The per-lane operations and their order
//! are those of `Linear::blend`, `Linear::point` and `Linear::normal` (no fused multiply-adds), so
//! the output has the bits of the baseline build.

use std::arch::x86_64::*;

use glam::Affine3A;

use super::deform::Block;
use super::lanes_avx2::{skin_groups, transpose4, Affine};
use super::linear::Linear;

/// Skins one block; `W` is the influence width (0: only known at run time). Eight vertices at a
/// time: their blended matrices are transposed into lanes, so that the transform and the
/// normal's square root and division run eight-wide. Blocks of fewer than eight vertices take
/// the 4-lane path, which gives the same bits.
#[target_feature(enable = "avx2,fma")]
pub(super) fn block<const W: usize>(palette: &[Affine3A], b: Block<'_>) {
    let width = if W == 0 { b.width } else { W };
    if b.positions.len() < 8 {
        return super::deform::block::<Linear<'_>, W>(&Linear { palette }, b);
    }
    let (js, ws) = (b.joints, b.weights);
    skin_groups(
        b,
        |v| {
            let halves: [(__m256, __m256); 8] = std::array::from_fn(|i| {
                let r = (v + i) * width..(v + i + 1) * width;
                blend::<W>(palette, &js[r.clone()], &ws[r])
            });
            // Column c of the eight matrices, its components in lanes: vertices i and i + 4
            // share a row of the transpose, as in `dual_quat_avx2`.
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
                let [x, y, z, _] = transpose4(row(0), row(1), row(2), row(3));
                [x, y, z]
            };
            Affine {
                x: column(0),
                y: column(1),
                z: column(2),
                t: column(3),
            }
        },
        |m, p| m.point(p),
        |m, n| m.normal(n),
    );
}

/// The weighted sum of a vertex's palette matrices as two halves, columns x|y and
/// z|translation.
#[inline]
#[target_feature(enable = "avx2,fma")]
fn blend<const W: usize>(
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
    let halves = |j: u16| {
        let m = &palette[j as usize] as *const Affine3A as *const f32;
        // SAFETY: `Affine3A` is `repr(C)`, four 16-byte columns x, y, z, translation: the 16
        // floats from `m` are the matrix's.
        unsafe { (_mm256_loadu_ps(m), _mm256_loadu_ps(m.add(8))) }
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
