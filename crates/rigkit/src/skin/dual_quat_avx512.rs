//! Dual quaternion skinning of a rigid palette of at most 64 joints, sixteen vertices per
//! AVX-512 register, for influence widths 3 and 4 (the lane machinery: `lanes_avx512`).
//!
//! Each lane does the operations of `dual_quat_avx2`'s eight-lane blend (itself those of the
//! 4-lane blend in `dual_quat.rs`), in the same order and without fused multiply-adds, so the
//! output has the bits of the baseline build. Twice the lanes per instruction is most of the
//! gain over AVX2, the rest is the register table instead of per-vertex loads and transposes.
// Issue 17: the generic lane kernels were reverted (4x slower: the lane methods did not inline
// into the target_feature kernels); until these kernels wrap their unsafe ops in SAFETY blocks:
#![allow(unsafe_op_in_unsafe_fn)]

use std::arch::x86_64::*;

use super::deform::{group_starts, Block};
use super::lanes_avx512::{
    fits as lanes_fit, load_xyz, lookup, quarters, store_xyz, table, Influences16, Table,
    MAX_JOINTS,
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

/// [`rigid_block`] for influence width `W`, with the first `Q` registers of each component's table.
#[inline]
#[target_feature(enable = "avx512f")]
unsafe fn rigid_lanes<const W: usize, const Q: usize>(table: &Table<8>, b: Block<'_>) {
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
        let m = blend16::<W, Q>(
            table,
            &b.joints[v * W..(v + 16) * W],
            &b.weights[v * W..(v + 16) * W],
        );
        // SAFETY: `v + 16 <= n`, and every buffer holds `n` vertices of three floats.
        let [px, py, pz] = load_xyz(ps.add(3 * v));
        store_xyz(out.add(3 * v), m.point(px, py, pz));
        if normals {
            let [nx, ny, nz] = load_xyz(ns.add(3 * v));
            store_xyz(out_n.add(3 * v), m.vector(nx, ny, nz));
        }
    }
}

/// Sixteen blended dual quaternions `r + ε d` (`r = (u, w)`, `d = (d, dw)`), one per lane, and
/// `s = 2 / |r|²`: `dual_quat::Blended` in lanes, with its operations in its order.
struct Motion16 {
    u: [__m512; 3],
    w: __m512,
    d: [__m512; 3],
    dw: __m512,
    s: __m512,
}

/// `a × b` as glam's `Vec3A::cross` computes each component: `a.y b.z - a.z b.y`, ...
#[inline(always)]
unsafe fn cross(a: &[__m512; 3], b: &[__m512; 3]) -> [__m512; 3] {
    let (mul, sub) = (|a, b| _mm512_mul_ps(a, b), |a, b| _mm512_sub_ps(a, b));
    [
        sub(mul(a[1], b[2]), mul(a[2], b[1])),
        sub(mul(a[2], b[0]), mul(a[0], b[2])),
        sub(mul(a[0], b[1]), mul(a[1], b[0])),
    ]
}

impl Motion16 {
    /// `p + s (w c + u × c - dw u)` with `c = u × p + d`.
    #[inline]
    #[target_feature(enable = "avx512f")]
    unsafe fn point(&self, x: __m512, y: __m512, z: __m512) -> [__m512; 3] {
        let (mul, add, sub) = (
            |a, b| _mm512_mul_ps(a, b),
            |a, b| _mm512_add_ps(a, b),
            |a, b| _mm512_sub_ps(a, b),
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
    #[target_feature(enable = "avx512f")]
    unsafe fn vector(&self, x: __m512, y: __m512, z: __m512) -> [__m512; 3] {
        let (mul, add) = (|a, b| _mm512_mul_ps(a, b), |a, b| _mm512_add_ps(a, b));
        let v = [x, y, z];
        let c = cross(&self.u, &v);
        let uc = cross(&self.u, &c);
        [0, 1, 2].map(|i| add(v[i], mul(add(mul(c[i], self.w), uc[i]), self.s)))
    }
}

/// The running-sum blend and its `s` (`dual_quat_avx2::blend8`), for sixteen vertices; `joints`
/// and `weights` hold `16 * W` entries.
#[inline]
#[target_feature(enable = "avx512f")]
unsafe fn blend16<const W: usize, const Q: usize>(
    table: &Table<8>,
    joints: &[u16],
    weights: &[f32],
) -> Motion16 {
    let inf = Influences16::<W>::load(joints, weights);
    let quats = |k: usize| {
        let (idx, high, w) = inf.get::<Q>(k);
        let c = |c: usize| lookup::<Q>(&table[c], idx, high);
        ([c(0), c(1), c(2), c(3)], [c(4), c(5), c(6), c(7)], w)
    };
    let (mul, add) = (|a, b| _mm512_mul_ps(a, b), |a, b| _mm512_add_ps(a, b));

    let ([qx, qy, qz, qw], [ex, ey, ez, ew], w) = quats(0);
    let [mut rx, mut ry, mut rz, mut rw] = [mul(qx, w), mul(qy, w), mul(qz, w), mul(qw, w)];
    let [mut dx, mut dy, mut dz, mut dw] = [mul(ex, w), mul(ey, w), mul(ez, w), mul(ew, w)];
    let sign = _mm512_set1_epi32(i32::MIN);
    for k in 1..W {
        let ([qx, qy, qz, qw], [ex, ey, ez, ew], wk) = quats(k);
        let dot = add(add(mul(rx, qx), mul(ry, qy)), add(mul(rz, qz), mul(rw, qw)));
        // copysign(weight, dot), as glam's Vec4::copysign: the sign bit of `dot`, the rest of the
        // weight (0xCA: bitwise `sign ? dot : weight`).
        let (dot, wk) = (_mm512_castps_si512(dot), _mm512_castps_si512(wk));
        let w = _mm512_castsi512_ps(_mm512_ternarylogic_epi32::<0xCA>(sign, dot, wk));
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
    let s = _mm512_div_ps(
        _mm512_set1_ps(2.0),
        add(add(mul(rx, rx), mul(ry, ry)), add(mul(rz, rz), mul(rw, rw))),
    );
    Motion16 {
        u: [rx, ry, rz],
        w: rw,
        d: [dx, dy, dz],
        dw,
        s,
    }
}
