//! Dual quaternion skinning of a rigid palette, eight vertices per AVX2 register.
//!
//! Each lane does exactly the operations of the 4-lane blend in `dual_quat.rs` and of
//! `RigidDq::point` / `RigidDq::normal`, in the same order and without fused multiply-adds, so the
//! output has the bits of the baseline (SSE2) build. What changes is the data movement: the
//! quaternions of eight vertices go into lanes with one 4×4 transpose per register half, and
//! positions and normals are read and written in lanes (three blends and a permute per
//! coordinate), so no per-vertex matrix is ever assembled.
// Issue 17: the generic lane kernels were reverted (4x slower: the lane methods did not inline
// into the target_feature kernels); until these kernels wrap their unsafe ops in SAFETY blocks:
#![allow(unsafe_op_in_unsafe_fn)]

use std::arch::x86_64::*;

use super::deform::{block, group_starts, Block};
use super::dual_quat::RigidDq;
use super::lanes_avx2::{deinterleave_xyz, load_xyz, store_xyz, transpose4};
use crate::math::DualQuat;

/// Skins one block with a rigid dual quaternion palette; `W` is the influence width (0: only
/// known at run time). Blocks of fewer than eight vertices take the 4-lane path, which gives the
/// same bits.
///
/// # Safety
/// The CPU must have AVX2. Joint indices must be below `dq.len()` (they are bounds-checked
/// anyway).
#[target_feature(enable = "avx2")]
pub(super) unsafe fn rigid_block<const W: usize>(
    kernel: &RigidDq<'_>,
    dq: &[DualQuat],
    b: Block<'_>,
) {
    if b.positions.len() < 8 {
        return block::<RigidDq<'_>, W>(kernel, b);
    }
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
#[target_feature(enable = "avx2")]
unsafe fn small_palette(dq: &[DualQuat]) -> Option<[__m256; 8]> {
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
    Some(table.map(|c| _mm256_loadu_ps(c.as_ptr())))
}

/// [`rigid_block`] for a block of at least eight vertices; `TABLE`: the quaternions come from
/// [`small_palette`]'s registers.
#[inline]
#[target_feature(enable = "avx2")]
unsafe fn rigid_lanes<const W: usize, const TABLE: bool>(
    dq: &[DualQuat],
    table: &[__m256; 8],
    b: Block<'_>,
) {
    let width = if W == 0 { b.width } else { W };
    let n = b.positions.len();
    let (js, ws) = (b.joints, b.weights);
    let (ps, out) = (
        b.positions.as_ptr() as *const f32,
        b.out_positions.as_mut_ptr() as *mut f32,
    );
    let (ns, out_n) = (
        b.normals.as_ptr() as *const f32,
        b.out_normals.as_mut_ptr() as *mut f32,
    );
    let normals = !b.normals.is_empty();
    for v in group_starts(n, 8) {
        let (js, ws) = (
            &js[v * width..(v + 8) * width],
            &ws[v * width..(v + 8) * width],
        );
        let m = if TABLE {
            blend8::<W, true>(dq, table, js, ws, width)
        } else {
            blend8::<W, false>(dq, table, js, ws, width)
        };
        // SAFETY: `v + 8 <= n`, and every buffer holds `n` vertices of three floats.
        let [px, py, pz] = load_xyz(ps.add(3 * v));
        store_xyz(out.add(3 * v), m.point(px, py, pz));
        if normals {
            let [nx, ny, nz] = load_xyz(ns.add(3 * v));
            store_xyz(out_n.add(3 * v), m.vector(nx, ny, nz));
        }
    }
}

/// Eight blended dual quaternions `r + ε d` (`r = (u, w)`, `d = (d, dw)`), one per lane, and
/// `s = 2 / |r|²`: `dual_quat::Blended` in lanes, with its operations in its order.
struct Motion8 {
    u: [__m256; 3],
    w: __m256,
    d: [__m256; 3],
    dw: __m256,
    s: __m256,
}

/// `a × b` as glam's `Vec3A::cross` computes each component: `a.y b.z - a.z b.y`, ...
#[inline(always)]
unsafe fn cross(a: &[__m256; 3], b: &[__m256; 3]) -> [__m256; 3] {
    let (mul, sub) = (|a, b| _mm256_mul_ps(a, b), |a, b| _mm256_sub_ps(a, b));
    [
        sub(mul(a[1], b[2]), mul(a[2], b[1])),
        sub(mul(a[2], b[0]), mul(a[0], b[2])),
        sub(mul(a[0], b[1]), mul(a[1], b[0])),
    ]
}

impl Motion8 {
    /// `p + s (w c + u × c - dw u)` with `c = u × p + d`.
    #[inline]
    #[target_feature(enable = "avx2")]
    unsafe fn point(&self, x: __m256, y: __m256, z: __m256) -> [__m256; 3] {
        let (mul, add, sub) = (
            |a, b| _mm256_mul_ps(a, b),
            |a, b| _mm256_add_ps(a, b),
            |a, b| _mm256_sub_ps(a, b),
        );
        let p = [x, y, z];
        let up = cross(&self.u, &p);
        let c = [0, 1, 2].map(|i| add(up[i], self.d[i]));
        let uc = cross(&self.u, &c);
        [0, 1, 2].map(|i| {
            add(
                p[i],
                mul(
                    sub(add(mul(c[i], self.w), uc[i]), mul(self.u[i], self.dw)),
                    self.s,
                ),
            )
        })
    }

    /// `v + s (w c + u × c)` with `c = u × v`.
    #[inline]
    #[target_feature(enable = "avx2")]
    unsafe fn vector(&self, x: __m256, y: __m256, z: __m256) -> [__m256; 3] {
        let (mul, add) = (|a, b| _mm256_mul_ps(a, b), |a, b| _mm256_add_ps(a, b));
        let v = [x, y, z];
        let c = cross(&self.u, &v);
        let uc = cross(&self.u, &c);
        [0, 1, 2].map(|i| add(v[i], mul(add(mul(c[i], self.w), uc[i]), self.s)))
    }
}

/// The running-sum blend of `dual_quat::blend4` and its `s`, for eight vertices.
#[inline]
#[target_feature(enable = "avx2")]
unsafe fn blend8<const W: usize, const TABLE: bool>(
    dq: &[DualQuat],
    table: &[__m256; 8],
    joints: &[u16],
    weights: &[f32],
    width: usize,
) -> Motion8 {
    // Influence `k` of the eight vertices: real and dual parts with components in lanes.
    // With a table, the joint indices of influence `k` in lanes: for width 3 read as packed
    // points are (the weights below likewise), else one by one.
    let packed = if TABLE && W == 3 {
        let wide = |i: usize| {
            _mm256_castsi256_ps(_mm256_cvtepu16_epi32(_mm_loadu_si128(
                joints[8 * i..][..8].as_ptr() as *const __m128i,
            )))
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
        let real = |i: usize| {
            let (lo, hi) = (q(i), q(i + 4));
            _mm256_insertf128_ps::<1>(
                _mm256_castps128_ps256(_mm_loadu_ps(&lo.real as *const _ as *const f32)),
                _mm_loadu_ps(&hi.real as *const _ as *const f32),
            )
        };
        let dual = |i: usize| {
            let (lo, hi) = (q(i), q(i + 4));
            _mm256_insertf128_ps::<1>(
                _mm256_castps128_ps256(_mm_loadu_ps(&lo.dual as *const _ as *const f32)),
                _mm_loadu_ps(&hi.dual as *const _ as *const f32),
            )
        };
        (
            transpose4(real(0), real(1), real(2), real(3)),
            transpose4(dual(0), dual(1), dual(2), dual(3)),
        )
    };
    // Weights of influence `k` in lanes: for widths 4 and 8 by transposes (eight rows of four
    // consecutive weights), for width 3 as packed points are read, else one by one.
    let mut by_transpose = [_mm256_setzero_ps(); 8];
    if W == 3 {
        by_transpose[..3].copy_from_slice(&load_xyz(weights.as_ptr()));
    }
    if W == 4 || W == 8 {
        for c in 0..W / 4 {
            let row = |i: usize| {
                let (lo, hi) = (
                    &weights[i * W + 4 * c..][..4],
                    &weights[(i + 4) * W + 4 * c..][..4],
                );
                _mm256_insertf128_ps::<1>(
                    _mm256_castps128_ps256(_mm_loadu_ps(lo.as_ptr())),
                    _mm_loadu_ps(hi.as_ptr()),
                )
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
    let (mul, add) = (|a, b| _mm256_mul_ps(a, b), |a, b| _mm256_add_ps(a, b));

    let ([qx, qy, qz, qw], [ex, ey, ez, ew]) = quats(0);
    let w = weight(0);
    let [mut rx, mut ry, mut rz, mut rw] = [mul(qx, w), mul(qy, w), mul(qz, w), mul(qw, w)];
    let [mut dx, mut dy, mut dz, mut dw] = [mul(ex, w), mul(ey, w), mul(ez, w), mul(ew, w)];
    let sign = _mm256_set1_ps(-0.0);
    for k in 1..width {
        let ([qx, qy, qz, qw], [ex, ey, ez, ew]) = quats(k);
        let dot = add(add(mul(rx, qx), mul(ry, qy)), add(mul(rz, qz), mul(rw, qw)));
        // copysign(weight, dot), as glam's Vec4::copysign.
        let w = _mm256_or_ps(_mm256_and_ps(dot, sign), _mm256_andnot_ps(sign, weight(k)));
        (rx, ry, rz, rw) = (
            add(rx, mul(qx, w)),
            add(ry, mul(qy, w)),
            add(rz, mul(qz, w)),
            add(rw, mul(qw, w)),
        );
        (dx, dy, dz, dw) = (
            add(dx, mul(ex, w)),
            add(dy, mul(ey, w)),
            add(dz, mul(ez, w)),
            add(dw, mul(ew, w)),
        );
    }
    let s = _mm256_div_ps(
        _mm256_set1_ps(2.0),
        add(add(mul(rx, rx), mul(ry, ry)), add(mul(rz, rz), mul(rw, rw))),
    );
    Motion8 {
        u: [rx, ry, rz],
        w: rw,
        d: [dx, dy, dz],
        dw,
        s,
    }
}
