//! Linear blend skinning with AVX2: a palette matrix is two 256-bit halves (columns x|y and
//! z|translation, as `Affine3A` lays them out), so the blend takes two multiplies and two adds
//! per influence instead of four of each. The per-lane operations and their order are those of
//! `Linear::blend` (no fused multiply-adds), so the output has the bits of the baseline build.

use std::arch::x86_64::*;

use glam::{Affine3A, Mat3A, Vec3A};

use super::deform::{Block, Kernel};
use super::linear::Linear;

/// Skins one block; `W` is the influence width (0: only known at run time).
///
/// # Safety
/// The CPU must have AVX2.
#[target_feature(enable = "avx2")]
pub(super) unsafe fn block<const W: usize>(palette: &[Affine3A], b: Block<'_>) {
    let width = if W == 0 { b.width } else { W };
    // Zipped iterators rather than indices: no per-vertex range checks in the loop.
    let vertices = b.joints.chunks_exact(width).zip(b.weights.chunks_exact(width)).zip(b.positions);
    if b.normals.is_empty() {
        for (((js, ws), p), out) in vertices.zip(b.out_positions.iter_mut()) {
            *out = Linear::point(&blend::<W>(palette, js, ws), Vec3A::from(*p)).into();
        }
    } else {
        let outs = b.out_positions.iter_mut().zip(b.normals).zip(b.out_normals.iter_mut());
        for (((js, ws), p), ((out, n), out_n)) in vertices.zip(outs) {
            let m = blend::<W>(palette, js, ws);
            *out = Linear::point(&m, Vec3A::from(*p)).into();
            *out_n = Linear::normal(&m, Vec3A::from(*n)).into();
        }
    }
}

#[inline]
#[target_feature(enable = "avx2")]
unsafe fn blend<const W: usize>(palette: &[Affine3A], joints: &[u16], weights: &[f32]) -> Affine3A {
    // A constant width lets the influence loop unroll.
    let (joints, weights) = if W == 0 { (joints, weights) } else { (&joints[..W], &weights[..W]) };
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
    let col = Vec3A::from;
    Affine3A {
        matrix3: Mat3A::from_cols(
            col(_mm256_castps256_ps128(xy)),
            col(_mm256_extractf128_ps::<1>(xy)),
            col(_mm256_castps256_ps128(zt)),
        ),
        translation: col(_mm256_extractf128_ps::<1>(zt)),
    }
}
