//! Centre-of-rotation skinning of a rigid palette of at most 64 joints, sixteen vertices per
//! AVX-512 register, for influence widths 3 and 4 (the lane machinery: `lanes_avx512`).
//!
//! The arithmetic on the lanes is the template's `Turn` (`lanes.rs`, shared with `cor_avx2`):
//! the operations of `cor::rigid_vertex` in its order, fused multiply-adds where it has
//! `mul_add`, so the output has the bits of the scalar path. A joint is seven numbers in the
//! register table (its unit quaternion and half translation), so an influence costs seven
//! lookups, one fewer than DQS's eight: the centre is turned by each joint's quaternion instead
//! of by its matrix.

use glam::Vec3;

use super::cor::RigidJoint;
use super::deform::Block;
use super::lanes_avx512::{
    fits as lanes_fit, load_xyz, lookup, quarters, skin_groups, table, Influences16, Table, Turn,
    MAX_JOINTS,
};

/// Whether [`rigid_block`] takes this block (`lanes_avx512::fits`: AVX-512F, width 3 or 4, at
/// most 64 joints, sixteen vertices or more).
#[inline(always)]
pub(super) fn fits(joints: &[RigidJoint], b: &Block<'_>) -> bool {
    lanes_fit(joints.len(), MAX_JOINTS, b)
}

/// Skins one block about its `centres` (one per position of the block). For the blocks
/// [`fits`] takes: on others the output is wrong, though every read stays in bounds.
///
/// # Panics
/// If `centres` does not hold one centre per position of the block.
#[target_feature(enable = "avx512f")]
pub(super) fn rigid_block(joints: &[RigidJoint], centres: &[Vec3], b: Block<'_>) {
    assert_eq!(centres.len(), b.positions.len(), "one centre per vertex");
    let t = table::<7>(joints.len(), |j| {
        let (q, h) = (joints[j].q, joints[j].h);
        [q[0], q[1], q[2], q[3], h[0], h[1], h[2]]
    });
    match (b.width == 3, quarters(joints.len())) {
        (true, 1) => rigid_lanes::<3, 1>(&t, centres, b),
        (true, 2) => rigid_lanes::<3, 2>(&t, centres, b),
        (true, _) => rigid_lanes::<3, 4>(&t, centres, b),
        (false, 1) => rigid_lanes::<4, 1>(&t, centres, b),
        (false, 2) => rigid_lanes::<4, 2>(&t, centres, b),
        (false, _) => rigid_lanes::<4, 4>(&t, centres, b),
    }
}

/// [`rigid_block`] for influence width `W`, with the first `Q` registers of each component's
/// table.
#[inline]
#[target_feature(enable = "avx512f")]
fn rigid_lanes<const W: usize, const Q: usize>(table: &Table<7>, centres: &[Vec3], b: Block<'_>) {
    let (js, ws) = (b.joints, b.weights);
    let cs = centres.as_ptr() as *const f32;
    skin_groups(
        b,
        |v| {
            let inf = Influences16::<W>::load(&js[v * W..(v + 16) * W], &ws[v * W..(v + 16) * W]);
            // SAFETY: `skin_groups` passes group starts with `v + 16 <= n`, and `centres` holds
            // `n` points of three floats (asserted in `rigid_block`); the CPU has AVX-512F.
            let c = unsafe { load_xyz(cs.add(3 * v)) };
            Turn::blend::<W>(W, c, |k| {
                let (idx, high, w) = inf.get::<Q>(k);
                let c = |c: usize| lookup::<Q>(&table[c], idx, high);
                ([c(0), c(1), c(2), c(3)], [c(4), c(5), c(6)], w)
            })
        },
        |m, p| m.point(p),
        |m, n| m.vector(n),
    );
}

#[cfg(test)]
mod tests {
    use glam::{Affine3A, Quat, Vec3};

    use super::super::cor::{deform_cor, rigid_joints, rigid_vertex};
    use super::super::Influences;

    /// Output bits of `deform_cor` on one thread (AVX-512 lanes where blocks fit) and of
    /// `rigid_vertex` called vertex by vertex.
    fn bits(
        palette: &[Affine3A],
        inf: &Influences,
        cs: &[Vec3],
        ps: &[Vec3],
        ns: &[Vec3],
    ) -> (Vec<u32>, Vec<u32>) {
        let (mut p, mut q) = (vec![Vec3::ZERO; ps.len()], vec![Vec3::ZERO; ns.len()]);
        deform_cor(1, palette, inf, cs, ps, ns, &mut p, &mut q).unwrap();
        let joints = rigid_joints(palette).expect("a rigid palette");
        let k = inf.width();
        let (mut rp, mut rq) = (Vec::new(), Vec::new());
        for v in 0..ps.len() {
            let n = (!ns.is_empty()).then(|| ns[v].to_array());
            let (a, b) = rigid_vertex(
                &joints,
                &inf.joints()[v * k..(v + 1) * k],
                &inf.weights()[v * k..(v + 1) * k],
                cs[v].to_array(),
                ps[v].to_array(),
                n,
            );
            rp.push(Vec3::from_array(a));
            rq.extend(b.map(Vec3::from_array));
        }
        let flat = |a: &[Vec3], b: &[Vec3]| -> Vec<u32> {
            a.iter()
                .chain(b)
                .flat_map(|v| v.to_array().map(f32::to_bits))
                .collect()
        };
        (flat(&p, &q), flat(&rp, &rq))
    }

    /// Whatever the palette size (the 16-, 32- and 64-joint tables and beyond), width and
    /// count (sixteen-vertex groups, the overlapping last one, blocks too small for lanes), and
    /// with rotations near ±180° (antipodal quaternions, so the hemisphere rule flips signs),
    /// the AVX-512 lanes give the scalar path's bits.
    #[test]
    fn lanes_give_the_bits_of_the_scalar_path() {
        if !crate::cpu::or_skip(crate::cpu::avx512(), "CoR lanes bit-for-bit", "AVX-512F") {
            return;
        }
        let unit = super::super::cor::tests::unit_stream(0x9E37_79B9_7F4A_7C15u64);
        for case in 0..super::super::cor::tests::cases() {
            let joints = [1usize, 7, 16, 17, 32, 33, 64, 70][case % 8];
            let width = 1 + case / 8 % 5;
            let n = 1 + (unit() * 2100.0) as usize % [40, 70, 2100][case % 3];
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
            let mut js = Vec::new();
            let mut ws = Vec::new();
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
            for normals in [&ns[..], &[]] {
                let (fast, slow) = bits(&palette, &inf, &cs, &ps, normals);
                assert!(
                    fast == slow,
                    "case {case}: {joints} joints, width {width}, {n} vertices"
                );
            }
        }
    }
}
