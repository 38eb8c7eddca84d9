//! Dual quaternion skinning of a rigid palette of at most 64 joints, sixteen vertices per
//! AVX-512 register, for influence widths 3 and 4.
//!
//! Each lane does the operations of `dual_quat_avx2`'s eight-lane blend (itself those of the
//! 4-lane blend in `dual_quat.rs`), in the same order and without fused multiply-adds, so the
//! output has the bits of the baseline build. Twice the lanes per instruction is most of the
//! gain; the rest is data movement: the palette is a table of registers per quaternion component
//! (lane `j` of register `q` = joint `16 q + j`), so one `vpermps` (≤ 16 joints), one two-source
//! `vpermt2ps` (≤ 32) or two and a blend (≤ 64) put a component of sixteen vertices' influences in
//! lanes, with no per-vertex loads or transposes; and packed rows (triples of positions, joints
//! and weights; quadruples of joints and weights) are split into lanes by two or three
//! two-source permutes per lane vector.

use std::arch::x86_64::*;

use super::deform::Block;
use crate::math::DualQuat;

/// Palettes up to this many joints fit the lane table.
const MAX_JOINTS: usize = 64;

/// The palette by component (real x, y, z, w, dual x, y, z, w), sixteen joints per register.
type Table = [[__m512; 4]; 8];

/// Whether [`rigid_block`] takes this block: the CPU has AVX-512F, the width is 3 or 4, the
/// palette fits the table and the block has sixteen vertices or more.
#[inline(always)]
pub(super) fn fits(dq: &[DualQuat], b: &Block<'_>) -> bool {
    (b.width == 3 || b.width == 4)
        && dq.len() <= MAX_JOINTS
        && b.positions.len() >= 16
        && std::is_x86_feature_detected!("avx512f")
}

/// Skins one block with a rigid dual quaternion palette.
///
/// # Safety
/// [`fits`] must hold for the block. Joint indices below `dq.len()` (checked by `deform`; a
/// larger one would read another joint's lane or a zero, never memory).
#[target_feature(enable = "avx512f")]
pub(super) unsafe fn rigid_block(dq: &[DualQuat], b: Block<'_>) {
    let table = palette_table(dq);
    match (b.width == 3, dq.len().div_ceil(16)) {
        (true, 1) => rigid_lanes::<3, 1>(&table, b),
        (true, 2) => rigid_lanes::<3, 2>(&table, b),
        (true, _) => rigid_lanes::<3, 4>(&table, b),
        (false, 1) => rigid_lanes::<4, 1>(&table, b),
        (false, 2) => rigid_lanes::<4, 2>(&table, b),
        (false, _) => rigid_lanes::<4, 4>(&table, b),
    }
}

/// [`rigid_block`] for influence width `W`, with the first `Q` registers of each component's table.
#[inline]
#[target_feature(enable = "avx512f")]
unsafe fn rigid_lanes<const W: usize, const Q: usize>(table: &Table, b: Block<'_>) {
    let n = b.positions.len();
    let (ps, out) = (b.positions.as_ptr() as *const f32, b.out_positions.as_mut_ptr() as *mut f32);
    let (ns, out_n) = (b.normals.as_ptr() as *const f32, b.out_normals.as_mut_ptr() as *mut f32);
    let normals = !b.normals.is_empty();
    // As in `block`: a count that is not a multiple of sixteen ends with the last sixteen vertices.
    let last = (n % 16 != 0).then_some(n - 16);
    for v in (0..n / 16).map(|g| 16 * g).chain(last) {
        let m = blend16::<W, Q>(table, &b.joints[v * W..(v + 16) * W], &b.weights[v * W..(v + 16) * W]);
        // SAFETY: `v + 16 <= n`, and every buffer holds `n` vertices of three floats.
        let [px, py, pz] = load_xyz(ps.add(3 * v));
        store_xyz(out.add(3 * v), m.point(px, py, pz));
        if normals {
            let [nx, ny, nz] = load_xyz(ns.add(3 * v));
            store_xyz(out_n.add(3 * v), m.vector(nx, ny, nz));
        }
    }
}

/// The palette's [`Table`] (joints beyond it are zeros).
#[inline]
#[target_feature(enable = "avx512f")]
unsafe fn palette_table(dq: &[DualQuat]) -> Table {
    let mut table = [[0.0f32; MAX_JOINTS]; 8];
    for (j, q) in dq.iter().take(MAX_JOINTS).enumerate() {
        for (c, v) in q.real.to_array().into_iter().chain(q.dual.to_array()).enumerate() {
            table[c][j] = v;
        }
    }
    table.map(|c| std::array::from_fn(|q| _mm512_loadu_ps(c[16 * q..].as_ptr())))
}

/// One component of the joints `idx` (in lanes) from its table registers; `high`: the lanes
/// whose joint is 32 or more (used when `Q` is 4).
#[inline(always)]
unsafe fn lookup<const Q: usize>(t: &[__m512; 4], idx: __m512i, high: __mmask16) -> __m512 {
    match Q {
        1 => _mm512_permutexvar_ps(idx, t[0]),
        2 => _mm512_permutex2var_ps(t[0], idx, t[1]),
        _ => {
            _mm512_mask_blend_ps(high, _mm512_permutex2var_ps(t[0], idx, t[1]), _mm512_permutex2var_ps(t[2], idx, t[3]))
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
        let (mul, add, sub) = (|a, b| _mm512_mul_ps(a, b), |a, b| _mm512_add_ps(a, b), |a, b| _mm512_sub_ps(a, b));
        let p = [x, y, z];
        let up = cross(&self.u, &p);
        let c = [0, 1, 2].map(|i| add(up[i], self.d[i]));
        let uc = cross(&self.u, &c);
        [0, 1, 2].map(|i| add(p[i], mul(sub(add(mul(c[i], self.w), uc[i]), mul(self.u[i], self.dw)), self.s)))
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

/// The running-sum blend and its `s` (`dual_quat_avx2::blend8`), for sixteen vertices; `joints` and `weights` hold `16 * W` entries.
#[inline]
#[target_feature(enable = "avx512f")]
unsafe fn blend16<const W: usize, const Q: usize>(table: &Table, joints: &[u16], weights: &[f32]) -> Motion16 {
    // Packed rows in `W` registers (joints widened to 32 bits), then influence `k` in lanes.
    let joint_rows: [__m512; W] = std::array::from_fn(|i| {
        let j = _mm256_loadu_si256(joints[16 * i..][..16].as_ptr() as *const __m256i);
        _mm512_castsi512_ps(_mm512_cvtepu16_epi32(j))
    });
    let weight_rows: [__m512; W] = std::array::from_fn(|i| _mm512_loadu_ps(weights[16 * i..][..16].as_ptr()));
    let quats = |k: usize| {
        let idx = _mm512_castps_si512(column::<W>(&joint_rows, k));
        let high = if Q == 4 { _mm512_test_epi32_mask(idx, _mm512_set1_epi32(32)) } else { 0 };
        let c = |c: usize| lookup::<Q>(&table[c], idx, high);
        ([c(0), c(1), c(2), c(3)], [c(4), c(5), c(6), c(7)])
    };
    let (mul, add) = (|a, b| _mm512_mul_ps(a, b), |a, b| _mm512_add_ps(a, b));

    let ([qx, qy, qz, qw], [ex, ey, ez, ew]) = quats(0);
    let w = column::<W>(&weight_rows, 0);
    let [mut rx, mut ry, mut rz, mut rw] = [mul(qx, w), mul(qy, w), mul(qz, w), mul(qw, w)];
    let [mut dx, mut dy, mut dz, mut dw] = [mul(ex, w), mul(ey, w), mul(ez, w), mul(ew, w)];
    let sign = _mm512_set1_epi32(i32::MIN);
    for k in 1..W {
        let ([qx, qy, qz, qw], [ex, ey, ez, ew]) = quats(k);
        let dot = add(add(mul(rx, qx), mul(ry, qy)), add(mul(rz, qz), mul(rw, qw)));
        // copysign(weight, dot), as glam's Vec4::copysign: the sign bit of `dot`, the rest of the
        // weight (0xCA: bitwise `sign ? dot : weight`).
        let wk = _mm512_castps_si512(column::<W>(&weight_rows, k));
        let w = _mm512_castsi512_ps(_mm512_ternarylogic_epi32::<0xCA>(sign, _mm512_castps_si512(dot), wk));
        (rx, ry, rz, rw) = (add(rx, mul(qx, w)), add(ry, mul(qy, w)), add(rz, mul(qz, w)), add(rw, mul(qw, w)));
        (dx, dy, dz, dw) = (add(dx, mul(ex, w)), add(dy, mul(ey, w)), add(dz, mul(ez, w)), add(dw, mul(ew, w)));
    }
    let s = _mm512_div_ps(_mm512_set1_ps(2.0), add(add(mul(rx, rx), mul(ry, ry)), add(mul(rz, rz), mul(rw, rw))));
    Motion16 { u: [rx, ry, rz], w: rw, d: [dx, dy, dz], dw, s }
}

/// Lane indices of the two-source permutes that split rows of `W` (3 or 4) packed entries.
/// Entry `k` of vertex `l` is slot `W l + k` of the `16 W` slots in `W` registers.
/// Width 3: the first permute takes slots 0–31 from registers 0 and 1 (index `slot`), the second
/// keeps those (index `l`) and takes slots 32–47 from register 2 (index `16 + slot - 32`).
/// Width 4: lanes 0–7 come from registers 0 and 1, lanes 8–15 from 2 and 3, both with index
/// `slot mod 32`; a blend joins them.
const fn split_indices(w: usize, k: usize) -> [[i32; 16]; 2] {
    let mut idx = [[0; 16]; 2];
    let mut l = 0;
    while l < 16 {
        let slot = w * l + k;
        idx[0][l] = (slot % 32) as i32;
        idx[1][l] = if slot < 32 { l as i32 } else { (slot - 16) as i32 };
        l += 1;
    }
    idx
}

const SPLIT3: [[[i32; 16]; 2]; 3] = [split_indices(3, 0), split_indices(3, 1), split_indices(3, 2)];
const SPLIT4: [[[i32; 16]; 2]; 4] =
    [split_indices(4, 0), split_indices(4, 1), split_indices(4, 2), split_indices(4, 3)];

/// Entry `k` of sixteen packed rows of `W` entries held in `W` registers, in lanes.
#[inline(always)]
unsafe fn column<const W: usize>(rows: &[__m512; W], k: usize) -> __m512 {
    let load = |i: &[i32; 16]| _mm512_loadu_epi32(i.as_ptr());
    if W == 3 {
        let [first, second] = &SPLIT3[k];
        let t = _mm512_permutex2var_ps(rows[0], load(first), rows[1]);
        _mm512_permutex2var_ps(t, load(second), rows[2])
    } else {
        let idx = load(&SPLIT4[k][0]);
        let lo = _mm512_permutex2var_ps(rows[0], idx, rows[1]);
        let hi = _mm512_permutex2var_ps(rows[2], idx, rows[3]);
        _mm512_mask_blend_ps(0xFF00, lo, hi)
    }
}

/// Lane indices that pack x, y, z in lanes into three registers of packed points: float `s` of
/// the output is coordinate `s mod 3` of vertex `s / 3`. The first permute takes x (index `l`) or
/// y (`16 + l`), the second keeps that (index `i`) or takes z (`16 + l`).
const fn pack_indices(m: usize) -> [[i32; 16]; 2] {
    let mut idx = [[0; 16]; 2];
    let mut i = 0;
    while i < 16 {
        let s = 16 * m + i;
        let (l, c) = ((s / 3) as i32, s % 3);
        idx[0][i] = if c == 1 { 16 + l } else { l };
        idx[1][i] = if c == 2 { 16 + l } else { i as i32 };
        i += 1;
    }
    idx
}

const PACK3: [[[i32; 16]; 2]; 3] = [pack_indices(0), pack_indices(1), pack_indices(2)];

/// Loads sixteen packed points as x, y, z in lanes.
#[inline]
#[target_feature(enable = "avx512f")]
unsafe fn load_xyz(p: *const f32) -> [__m512; 3] {
    let rows = [_mm512_loadu_ps(p), _mm512_loadu_ps(p.add(16)), _mm512_loadu_ps(p.add(32))];
    [0, 1, 2].map(|k| column::<3>(&rows, k))
}

/// Stores x, y, z in lanes as sixteen packed points (the inverse of [`load_xyz`]).
#[inline]
#[target_feature(enable = "avx512f")]
unsafe fn store_xyz(p: *mut f32, [x, y, z]: [__m512; 3]) {
    for (m, [first, second]) in PACK3.iter().enumerate() {
        let t = _mm512_permutex2var_ps(x, _mm512_loadu_epi32(first.as_ptr()), y);
        _mm512_storeu_ps(p.add(16 * m), _mm512_permutex2var_ps(t, _mm512_loadu_epi32(second.as_ptr()), z));
    }
}

#[cfg(test)]
mod tests {
    use glam::{Affine3A, Quat, Vec3};
    use proptest::prelude::*;

    use super::super::deform::{block, Block, Kernel};
    use super::super::dual_quat::{DqPalette, RigidDq};

    /// Output bits of a block, by the dispatched AVX2/AVX-512 path or the baseline `block`.
    fn bits(k: &RigidDq<'_>, width: usize, js: &[u16], ws: &[f32], ps: &[Vec3], ns: &[Vec3], fast: bool) -> Vec<u32> {
        let (mut p, mut q) = (vec![Vec3::ZERO; ps.len()], vec![Vec3::ZERO; ns.len()]);
        let b = Block {
            width,
            joints: js,
            weights: ws,
            positions: ps,
            out_positions: &mut p,
            normals: ns,
            out_normals: &mut q,
        };
        if fast {
            // SAFETY: the caller checked AVX2 and FMA; `deform` dispatches these widths so.
            unsafe {
                match width {
                    3 => k.block_avx2::<3>(b),
                    4 => k.block_avx2::<4>(b),
                    8 => k.block_avx2::<8>(b),
                    _ => k.block_avx2::<0>(b),
                }
            }
        } else {
            block::<RigidDq<'_>, 0>(k, b)
        }
        p.iter().chain(&q).flat_map(|v| v.to_array().map(f32::to_bits)).collect()
    }

    proptest! {
        /// Whatever the palette size (the AVX2 8-joint table, the 16-, 32- and 64-joint tables here,
        /// and beyond), width, block length
        /// (sixteen-vertex groups and the overlapping last one) and weights (zero, negative: a
        /// block is skinned as given), and with pairs of rotations near ±180° about one axis
        /// (antipodal quaternions, so the hemisphere rule flips signs), the wide paths give the
        /// baseline build's bits.
        #[test]
        fn wide_blocks_give_the_bits_of_the_baseline_build(
            joints in prop_oneof![1usize..=20, 21usize..=70], width in 1usize..=8, n in 1usize..=70, seed in any::<u64>(),
        ) {
            if !(std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma")) {
                return Ok(());
            }
            let mut state = seed | 1;
            let mut unit = move || {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                (state >> 40) as f32 / (1u64 << 24) as f32
            };
            let vec3 = |u: &mut dyn FnMut() -> f32| Vec3::new(u() * 2.0 - 1.0, u() * 2.0 - 1.0, u() * 2.0 - 1.0);
            let palette: Vec<Affine3A> = (0..joints)
                .map(|_| {
                    let axis = vec3(&mut unit).normalize_or(Vec3::Z);
                    let angle = std::f32::consts::PI - 0.3 * unit();
                    let sign = if unit() < 0.5 { 1.0 } else { -1.0 };
                    let rotation = if unit() < 0.5 { Quat::from_axis_angle(axis, sign * angle) } else { Quat::from_axis_angle(axis, 6.0 * unit()) };
                    Affine3A::from_rotation_translation(rotation, vec3(&mut unit))
                })
                .collect();
            let js: Vec<u16> = (0..n * width).map(|_| ((unit() * joints as f32) as usize).min(joints - 1) as u16).collect();
            let mut ws: Vec<f32> = (0..n * width)
                .map(|_| match (unit() * 4.0) as u32 { 0 => 0.0, 1 => -unit(), _ => unit() + 0.01 })
                .collect();
            for w in ws.chunks_exact_mut(width) {
                if w.iter().all(|&x| x == 0.0) {
                    w[width - 1] = 0.5;
                }
            }
            let ps: Vec<Vec3> = (0..n).map(|_| vec3(&mut unit) * 3.0).collect();
            let ns: Vec<Vec3> = (0..n).map(|_| vec3(&mut unit).normalize_or(Vec3::Y)).collect();
            let dq = DqPalette::new(&palette);
            prop_assert!(dq.is_rigid());
            let k = dq.rigid();
            for normals in [&ns[..], &[]] {
                let base = bits(&k, width, &js, &ws, &ps, normals, false);
                prop_assert!(bits(&k, width, &js, &ws, &ps, normals, true) == base);
            }
        }
    }
}
