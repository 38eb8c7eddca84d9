//! Centre-of-rotation skinning of a rigid palette, eight vertices per AVX2 register, for CPUs
//! without AVX-512 (which took the scalar path before: 16.7× DQS's time).
//!
//! The arithmetic on the lanes is the template's `Turn` (`lanes.rs`, shared with `cor_avx512`):
//! the operations of `cor::rigid_vertex` in its order, fused multiply-adds where it has
//! `mul_add`, so the output has the bits of the scalar path (and of the AVX-512 lanes). What is
//! here is the data movement: a joint is one row of eight floats (its unit quaternion, half
//! translation and a pad), and influence `k` of eight vertices is their eight rows read in two
//! 16-byte halves and put in lanes by two 4×4 transposes, as DQS-AVX2 reads its dual
//! quaternions (seven gathers per influence, the first version, cost several times more). Any
//! palette size and any influence width take this path.

use std::arch::x86_64::*;

use glam::Vec3;

use super::cor::RigidJoint;
use super::deform::Block;
use super::lanes_avx2::{load_xyz, skin_groups, transpose4, Turn};

/// Whether [`rigid_block`] takes this block: the CPU has AVX2 (`crate::cpu`'s AVX2 level), the
/// block eight vertices or more.
#[inline(always)]
pub(super) fn fits(b: &Block<'_>) -> bool {
    b.positions.len() >= 8 && crate::cpu::avx2()
}

/// The palette as rows of eight floats: quaternion x, y, z, w, half translation x, y, z, 0.
pub(super) fn rows(joints: &[RigidJoint]) -> Vec<[f32; 8]> {
    joints
        .iter()
        .map(|j| {
            let (q, h) = (j.q, j.h);
            [q[0], q[1], q[2], q[3], h[0], h[1], h[2], 0.0]
        })
        .collect()
}

/// Skins one block about its `centres` (one per position) with the palette's [`rows`]. For the
/// blocks [`fits`] takes.
///
/// # Panics
/// If `centres` does not hold one centre per position of the block, or a joint index is beyond
/// the palette.
#[target_feature(enable = "avx2,fma")]
pub(super) fn rigid_block(rows: &[[f32; 8]], centres: &[Vec3], b: Block<'_>) {
    assert_eq!(centres.len(), b.positions.len(), "one centre per vertex");
    match b.width {
        3 => rigid_lanes::<3>(rows, centres, b),
        4 => rigid_lanes::<4>(rows, centres, b),
        _ => rigid_lanes::<0>(rows, centres, b),
    }
}

/// [`rigid_block`] for influence width `W` (0: only known at run time). Each influence of eight
/// vertices is eight row loads (two halves of 16 bytes each) and two 4×4 transposes, as
/// DQS-AVX2 reads its dual quaternions: that puts the quaternion and the half translation in
/// lanes with 16 shuffles where seven gathers cost several times more.
#[inline]
#[target_feature(enable = "avx2,fma")]
fn rigid_lanes<const W: usize>(rows: &[[f32; 8]], centres: &[Vec3], b: Block<'_>) {
    let width = if W == 0 { b.width } else { W };
    let (js, ws) = (b.joints, b.weights);
    let cs = centres.as_ptr() as *const f32;
    skin_groups(
        b,
        |v| {
            // SAFETY: `skin_groups` passes group starts with `v + 8 <= n`, and `centres` holds
            // `n` points of three floats (asserted above); the CPU has AVX2.
            let c = unsafe { load_xyz(cs.add(3 * v)) };
            let r = v * width..(v + 8) * width;
            let (js, ws) = (&js[r.clone()], &ws[r]);
            let weights = Weights8::<W>::load(ws);
            Turn::blend::<W>(width, c, |k| {
                let row = |i: usize| &rows[js[i * width + k] as usize];
                // Vertices `i` and `i + 4` in the two halves of a register: floats
                // `4 half .. 4 half + 4` of their rows.
                let pair = |i: usize, half: usize| {
                    let (lo, hi) = (&row(i)[4 * half..][..4], &row(i + 4)[4 * half..][..4]);
                    // SAFETY: `lo` and `hi` are four floats each, the floats loaded.
                    let (lo, hi) =
                        unsafe { (_mm_loadu_ps(lo.as_ptr()), _mm_loadu_ps(hi.as_ptr())) };
                    _mm256_insertf128_ps::<1>(_mm256_castps128_ps256(lo), hi)
                };
                let q = transpose4(pair(0, 0), pair(1, 0), pair(2, 0), pair(3, 0));
                let [hx, hy, hz, _] = transpose4(pair(0, 1), pair(1, 1), pair(2, 1), pair(3, 1));
                (q, [hx, hy, hz], weights.get(ws, width, k))
            })
        },
        |m, p| m.point(p),
        |m, n| m.vector(n),
    );
}

/// The weights of eight vertices, `W` per vertex: for widths 3 and 4 read into lanes all at once
/// (as packed points, or by two 4×4 transposes), else one by one when asked for.
struct Weights8<const W: usize> {
    lanes: [__m256; 4],
}

impl<const W: usize> Weights8<W> {
    /// `weights` holds `8 * W` entries (for `W` 3 or 4; others read nothing here).
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    fn load(weights: &[f32]) -> Self {
        let mut lanes = [_mm256_setzero_ps(); 4];
        if W == 3 {
            let packed = &weights[..24];
            // SAFETY: `packed` is the 24 floats `load_xyz` reads.
            lanes[..3].copy_from_slice(&unsafe { load_xyz(packed.as_ptr()) });
        }
        if W == 4 {
            let row = |i: usize| {
                let (lo, hi) = (&weights[i * 4..][..4], &weights[(i + 4) * 4..][..4]);
                // SAFETY: `lo` and `hi` are four floats each, the floats loaded.
                let (lo, hi) = unsafe { (_mm_loadu_ps(lo.as_ptr()), _mm_loadu_ps(hi.as_ptr())) };
                _mm256_insertf128_ps::<1>(_mm256_castps128_ps256(lo), hi)
            };
            lanes = transpose4(row(0), row(1), row(2), row(3));
        }
        Weights8 { lanes }
    }

    /// Influence `k`'s weights in lanes (`weights`: the `8 * width` of the group).
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    fn get(&self, weights: &[f32], width: usize, k: usize) -> __m256 {
        if W == 3 || W == 4 {
            self.lanes[k]
        } else {
            let w = |i: usize| weights[i * width + k];
            _mm256_setr_ps(w(0), w(1), w(2), w(3), w(4), w(5), w(6), w(7))
        }
    }
}

#[cfg(test)]
mod tests {
    use glam::{Affine3A, Quat, Vec3};

    use super::super::cor::{rigid_joints, rigid_vertex};
    use super::super::deform::Block;
    use super::super::Influences;

    /// Whatever the palette size, width (1–5) and count (eight-vertex groups, the overlapping
    /// last one), with rotations near ±180° and with and without normals, the AVX2 lanes give
    /// `rigid_vertex`'s bits.
    #[test]
    fn lanes_give_the_bits_of_the_scalar_path() {
        if !crate::cpu::or_skip(crate::cpu::avx2(), "CoR AVX2 lanes bit-for-bit", "AVX2") {
            return;
        }
        let unit = super::super::cor::tests::unit_stream(0x2545_F491_4F6C_DD1Du64);
        for case in 0..super::super::cor::tests::cases() {
            let joints = [1usize, 7, 8, 9, 33, 64, 70, 200][case % 8];
            let width = 1 + case / 8 % 5;
            let n = 8 + (unit() * 2100.0) as usize % [40, 70, 2100][case % 3];
            let v3 = || Vec3::new(unit() * 2.0 - 1.0, unit() * 2.0 - 1.0, unit() * 2.0 - 1.0);
            let palette: Vec<Affine3A> = (0..joints)
                .map(|_| {
                    let axis = v3().normalize_or(Vec3::Z);
                    let angle = if case % 2 == 0 {
                        std::f32::consts::PI - 0.3 * axis.x.abs()
                    } else {
                        6.0 * axis.y
                    };
                    Affine3A::from_rotation_translation(Quat::from_axis_angle(axis, angle), v3())
                })
                .collect();
            let (mut js, mut ws) = (Vec::new(), Vec::new());
            for _ in 0..n {
                for s in 0..width {
                    js.push(((unit() * joints as f32) as usize).min(joints - 1) as u16);
                    ws.push(if s == 0 { 0.2 + unit() } else { unit() * 0.5 });
                }
            }
            let inf = Influences::new(width, js, ws, joints).unwrap();
            let ps: Vec<Vec3> = (0..n).map(|_| v3() * 3.0).collect();
            let cs: Vec<Vec3> = (0..n).map(|_| v3()).collect();
            let ns: Vec<Vec3> = (0..n).map(|_| v3().normalize_or(Vec3::Y)).collect();
            let rigid = rigid_joints(&palette).expect("a rigid palette");
            let rows = super::rows(&rigid);
            for normals in [&ns[..], &[]] {
                let (mut p, mut q) = (vec![Vec3::ZERO; n], vec![Vec3::ZERO; normals.len()]);
                let b = Block {
                    width,
                    joints: inf.joints(),
                    weights: inf.weights(),
                    positions: &ps,
                    out_positions: &mut p,
                    normals,
                    out_normals: &mut q,
                };
                assert!(super::fits(&b));
                // SAFETY: `fits` checked that the CPU has AVX2.
                unsafe { super::rigid_block(&rows, &cs, b) };
                for v in 0..n {
                    let k = width;
                    let (a, m) = rigid_vertex(
                        &rigid,
                        &inf.joints()[v * k..(v + 1) * k],
                        &inf.weights()[v * k..(v + 1) * k],
                        cs[v].to_array(),
                        ps[v].to_array(),
                        (!normals.is_empty()).then(|| normals[v].to_array()),
                    );
                    let same = a.map(f32::to_bits) == p[v].to_array().map(f32::to_bits)
                        && m.is_none_or(|m| {
                            m.map(f32::to_bits) == q[v].to_array().map(f32::to_bits)
                        });
                    assert!(
                        same,
                        "case {case}: {joints} joints, width {width}, {n} vertices, vertex {v}"
                    );
                }
            }
        }
    }
}
