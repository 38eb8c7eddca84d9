//! Centre-of-rotation skinning of a rigid palette, eight vertices per AVX2 register, for CPUs
//! without AVX-512 (which took the scalar path before: 16.7× DQS's time).
//!
//! Each lane does the operations of `cor::rigid_vertex` in its order, one IEEE operation at a
//! time and no fused multiply-adds, so the output has the bits of the scalar path (and of the
//! AVX-512 lanes, `cor_avx512`). A joint is one row of eight floats (its unit quaternion, half
//! translation and a pad); each component of influence `k` of eight vertices is one gather from
//! those rows, so any palette size and any influence width take this path.

use std::arch::x86_64::*;

use glam::Vec3;

use super::cor::RigidJoint;
use super::deform::Block;
use super::lanes_avx2::{load_xyz, skin_groups};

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
/// the palette (every gather is bounds-checked first).
#[target_feature(enable = "avx2,fma")]
pub(super) fn rigid_block(rows: &[[f32; 8]], centres: &[Vec3], b: Block<'_>) {
    assert_eq!(centres.len(), b.positions.len(), "one centre per vertex");
    assert!(
        b.joints.iter().all(|&j| (j as usize) < rows.len()),
        "joint index beyond the palette"
    );
    let width = b.width;
    let (js, ws) = (b.joints, b.weights);
    let cs = centres.as_ptr() as *const f32;
    let base = rows.as_ptr() as *const f32;
    skin_groups(
        b,
        |v| {
            // SAFETY: `skin_groups` passes group starts with `v + 8 <= n`, and `centres` holds
            // `n` points of three floats (asserted above); the CPU has AVX2.
            let c = unsafe { load_xyz(cs.add(3 * v)) };
            Turn::blend(width, c, |k| {
                let j = |i: usize| i32::from(js[(v + i) * width + k]) * 8;
                let idx = _mm256_setr_epi32(j(0), j(1), j(2), j(3), j(4), j(5), j(6), j(7));
                // SAFETY: every joint index is below `rows.len()` (asserted above), so
                // `base + 8 j + c`, `c < 7`, is inside the rows.
                let g = |c: usize| unsafe { _mm256_i32gather_ps::<4>(base.add(c), idx) };
                let w = |i: usize| ws[(v + i) * width + k];
                let w = _mm256_setr_ps(w(0), w(1), w(2), w(3), w(4), w(5), w(6), w(7));
                ([g(0), g(1), g(2), g(3)], [g(4), g(5), g(6)], w)
            })
        },
        |m, p| m.point(p),
        |m, n| m.vector(n),
    );
}

/// `a × b` per component, as `cor::cross`.
#[inline]
#[target_feature(enable = "avx2,fma")]
fn cross(a: &[__m256; 3], b: &[__m256; 3]) -> [__m256; 3] {
    [
        _mm256_sub_ps(_mm256_mul_ps(a[1], b[2]), _mm256_mul_ps(a[2], b[1])),
        _mm256_sub_ps(_mm256_mul_ps(a[2], b[0]), _mm256_mul_ps(a[0], b[2])),
        _mm256_sub_ps(_mm256_mul_ps(a[0], b[1]), _mm256_mul_ps(a[1], b[0])),
    ]
}

/// `magnitude`'s magnitude with `sign`'s sign bit (`f32::copysign`), per lane.
#[inline]
#[target_feature(enable = "avx2,fma")]
fn copysign(magnitude: __m256, sign: __m256) -> __m256 {
    let bit = _mm256_set1_ps(-0.0);
    _mm256_or_ps(_mm256_and_ps(sign, bit), _mm256_andnot_ps(bit, magnitude))
}

/// The blended rotation (quaternion `(u, w)`, `s = 2 / |q|²`, 0 for a zero sum), the blended
/// centre `l` and the centre `c` of eight vertices: `cor::rigid_vertex` in lanes.
struct Turn {
    u: [__m256; 3],
    w: __m256,
    s: __m256,
    l: [__m256; 3],
    c: [__m256; 3],
}

impl Turn {
    /// `influence(k)`: quaternion, half translation and weight of influence `k` in lanes.
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    fn blend(
        width: usize,
        c: [__m256; 3],
        influence: impl Fn(usize) -> ([__m256; 4], [__m256; 3], __m256),
    ) -> Turn {
        let zero = _mm256_setzero_ps();
        let mut q = [zero; 4];
        let mut e = [zero; 3];
        for k in 0..width {
            let (qj, hj, w) = influence(k);
            let u = [qj[0], qj[1], qj[2]];
            let a = cross(&u, &c);
            let b = cross(&u, &a);
            let sj: [__m256; 3] = std::array::from_fn(|i| {
                _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(a[i], qj[3]), b[i]), hj[i])
            });
            if k == 0 {
                q = qj.map(|x| _mm256_mul_ps(x, w));
                e = sj.map(|x| _mm256_mul_ps(x, w));
                continue;
            }
            let dot = _mm256_add_ps(
                _mm256_add_ps(_mm256_mul_ps(q[0], qj[0]), _mm256_mul_ps(q[1], qj[1])),
                _mm256_add_ps(_mm256_mul_ps(q[2], qj[2]), _mm256_mul_ps(q[3], qj[3])),
            );
            let signed = copysign(w, dot);
            q = std::array::from_fn(|i| _mm256_add_ps(q[i], _mm256_mul_ps(qj[i], signed)));
            e = std::array::from_fn(|i| _mm256_add_ps(e[i], _mm256_mul_ps(sj[i], w)));
        }
        let l = std::array::from_fn(|i| _mm256_add_ps(c[i], _mm256_add_ps(e[i], e[i])));
        let n2 = _mm256_add_ps(
            _mm256_add_ps(_mm256_mul_ps(q[0], q[0]), _mm256_mul_ps(q[1], q[1])),
            _mm256_add_ps(_mm256_mul_ps(q[2], q[2]), _mm256_mul_ps(q[3], q[3])),
        );
        let positive = _mm256_cmp_ps::<_CMP_GT_OQ>(n2, zero);
        let s = _mm256_and_ps(_mm256_div_ps(_mm256_set1_ps(2.0), n2), positive);
        Turn {
            u: [q[0], q[1], q[2]],
            w: q[3],
            s,
            l,
            c,
        }
    }

    /// The rotation alone: `v + (w e + u × e) s` with `e = u × v`.
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    fn vector(&self, v: [__m256; 3]) -> [__m256; 3] {
        let e = cross(&self.u, &v);
        let ue = cross(&self.u, &e);
        std::array::from_fn(|i| {
            _mm256_add_ps(
                v[i],
                _mm256_mul_ps(_mm256_add_ps(_mm256_mul_ps(e[i], self.w), ue[i]), self.s),
            )
        })
    }

    /// `l + R (p − c)`.
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    fn point(&self, p: [__m256; 3]) -> [__m256; 3] {
        let d = std::array::from_fn(|i| _mm256_sub_ps(p[i], self.c[i]));
        let r = self.vector(d);
        std::array::from_fn(|i| _mm256_add_ps(self.l[i], r[i]))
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
        let state = std::cell::Cell::new(0x2545_F491_4F6C_DD1Du64);
        let unit = || {
            let mut s = state.get();
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            state.set(s);
            (s >> 40) as f32 / (1u64 << 24) as f32
        };
        for case in 0..300 {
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
