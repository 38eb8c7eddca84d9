//! N-way pose blending: weighted average of local poses, per joint, over caller-owned buffers.
//!
//! Translations and scales are averaged linearly; rotations by normalised lerp with each
//! quaternion flipped onto the running sum's hemisphere (q and -q are one rotation, and averaging
//! across hemispheres would cancel them out). Below a total weight of `threshold`, the rest pose
//! fills the missing weight, so that fading every layer out ends smoothly in the rest pose
//! (ozz-animation's `BlendingJob` does the same).

use glam::{Quat, Vec4, Vec4Swizzles};

use crate::error::{check_len, Error, Result};
use crate::math::Transform;

/// Threshold used when callers have no better value (ozz-animation's default).
pub const DEFAULT_THRESHOLD: f32 = 0.1;

/// One input of [`blend`]: a local pose, its weight, and optionally per-joint weights (a mask,
/// see [`crate::anim::JointMask`]) that multiply the layer's weight joint by joint.
#[derive(Clone, Copy, Debug)]
pub struct Layer<'a> {
    /// The layer's local pose, one transform per joint.
    pub pose: &'a [Transform],
    /// The layer's weight (negative counts as zero).
    pub weight: f32,
    /// Per-joint factors on `weight`, one per joint; `None` weighs every joint alike.
    pub mask: Option<&'a [f32]>,
}

impl<'a> Layer<'a> {
    /// A layer of `pose` with `weight` on every joint.
    pub fn new(pose: &'a [Transform], weight: f32) -> Self {
        Layer {
            pose,
            weight,
            mask: None,
        }
    }

    /// A layer of `pose` with `weight` times `mask[j]` on joint `j`.
    pub fn masked(pose: &'a [Transform], weight: f32, mask: &'a [f32]) -> Self {
        Layer {
            pose,
            weight,
            mask: Some(mask),
        }
    }
}

/// Checks the lengths and finiteness of a layer's inputs against a skeleton of `n` joints
/// (messages are only formatted on failure: this runs every frame).
pub(crate) fn check_layer(
    i: usize,
    pose_len: usize,
    weight: f32,
    mask: Option<&[f32]>,
    n: usize,
) -> Result<()> {
    if pose_len != n {
        return check_len(&format!("layer {i} pose"), pose_len, n);
    }
    if !weight.is_finite() {
        return Err(Error::invalid(
            format!("layer {i}"),
            format!("weight {weight} is not finite"),
        ));
    }
    if let Some(m) = mask {
        if m.len() != n {
            return check_len(&format!("layer {i} mask"), m.len(), n);
        }
        if let Some(j) = m.iter().position(|w| !w.is_finite()) {
            return Err(Error::invalid(
                format!("layer {i} mask"),
                format!("weight of joint {j} is not finite"),
            ));
        }
    }
    Ok(())
}

/// Blends `layers` into `out` (all of `rest`'s length). Negative weights count as zero.
///
/// Per joint, with `w` the sum of the layers' effective weights: if `w < threshold`, the rest pose
/// is added with weight `threshold - w`; the sums are then normalised. Allocation-free. On
/// x86-64 CPUs with AVX2, two joints per 256-bit register, with the bits of the 4-lane blend.
pub fn blend(
    rest: &[Transform],
    layers: &[Layer],
    threshold: f32,
    out: &mut [Transform],
) -> Result<()> {
    let n = rest.len();
    check_len("blend output", out.len(), n)?;
    if !(threshold.is_finite() && threshold >= 0.0) {
        return Err(Error::invalid(
            "blend threshold",
            format!("{threshold} is not a finite non-negative number"),
        ));
    }
    for (i, l) in layers.iter().enumerate() {
        check_layer(i, l.pose.len(), l.weight, l.mask, n)?;
    }
    #[cfg(target_arch = "x86_64")]
    if n >= 4 && crate::cpu::avx2() {
        // SAFETY: AVX2 was just detected, and every length checked.
        unsafe { super::blend_avx2::blend(rest, layers, threshold, out) };
        return Ok(());
    }
    blend4(rest, layers, threshold, out);
    Ok(())
}

/// The blend in 4-lane vectors (SSE2 on x86-64, simd128 on wasm), for checked inputs.
fn blend4(rest: &[Transform], layers: &[Layer], threshold: f32, out: &mut [Transform]) {
    // One joint per SIMD register set (glam's `Vec4` and `Quat` are one SSE / simd128 vector
    // each), with one branch on the data (the rest fill, skipped where the total reaches the
    // threshold): a zero weight adds nothing, the hemisphere flip and the rest-pose fallbacks
    // are selects. Layers are the outer loop over a stack block of joints:
    // the joints of a block are independent, so the out-of-order core overlaps their
    // dot-product → flip → sum chains, which one joint's layers in turn could not.
    const BLOCK: usize = 16;
    let threshold = Vec4::splat(threshold);
    let mut block = [Sum::default(); BLOCK];
    for (b, (out, rest)) in out.chunks_mut(BLOCK).zip(rest.chunks(BLOCK)).enumerate() {
        let joints = b * BLOCK..b * BLOCK + out.len();
        let sums = &mut block[..out.len()];
        if layers.is_empty() {
            sums.fill(Sum::default()); // else the first layer sets them
        }
        for (i, l) in layers.iter().enumerate() {
            if i == 0 {
                add_layer::<true>(sums, l, joints.clone());
            } else {
                add_layer::<false>(sums, l, joints.clone());
            }
        }
        for ((s, o), r) in sums.iter_mut().zip(out).zip(rest) {
            let fill = (threshold - s.total).max(Vec4::ZERO);
            if fill.x > 0.0 {
                s.add::<false>(r, fill);
            }
            s.normalise(r, o);
        }
    }
}

/// Adds layer `l`'s `joints` to their `sums` (which it sets, if `FIRST`).
#[inline(always)]
fn add_layer<const FIRST: bool>(sums: &mut [Sum], l: &Layer, joints: std::ops::Range<usize>) {
    let pose = &l.pose[joints.clone()];
    match l.mask {
        None => {
            let w = Vec4::splat(l.weight).max(Vec4::ZERO);
            for (s, p) in sums.iter_mut().zip(pose) {
                s.add::<FIRST>(p, w);
            }
        }
        Some(m) => {
            for ((s, p), &m) in sums.iter_mut().zip(pose).zip(&m[joints]) {
                s.add::<FIRST>(p, Vec4::splat(l.weight * m).max(Vec4::ZERO));
            }
        }
    }
}

/// Running weighted sums of one joint's transforms; every weight is splat across four lanes.
/// Translation and scale are summed as two overlapping vectors, `ts = [tx ty tz sx]` and
/// `zs = [tz sx sy sz]` (see [`load_ts`]).
#[derive(Clone, Copy, Default)]
struct Sum {
    q: Vec4,
    ts: Vec4,
    zs: Vec4,
    total: Vec4,
}

impl Sum {
    /// Adds `p` with weight `w`, its rotation flipped onto the sum's hemisphere; or, if
    /// `FIRST`, sets the sums to `p`'s (as adding it to zero sums would, with no flip).
    #[inline(always)]
    fn add<const FIRST: bool>(&mut self, p: &Transform, w: Vec4) {
        let q = Vec4::from(p.rotation);
        let (ts, zs) = load_ts(p);
        if FIRST {
            *self = Sum {
                q: q * w,
                ts: ts * w,
                zs: zs * w,
                total: w,
            };
        } else {
            let flip = dot(self.q, q).cmplt(Vec4::ZERO);
            self.q += q * Vec4::select(flip, -w, w);
            self.ts += ts * w;
            self.zs += zs * w;
            self.total += w;
        }
    }

    /// Divides by the total weight and normalises the rotation (IEEE `sqrt` and divides, so the
    /// result is the same on every CPU, unlike an `rsqrt` estimate). A zero total keeps `rest`,
    /// and so does a rotation that cancelled out (opposite rotations of equal weight: the rest
    /// rotation is the only neutral answer); their infinite quotients are discarded by selects.
    #[inline(always)]
    fn normalise(&self, rest: &Transform, out: &mut Transform) {
        let len2 = dot(self.q, self.q);
        let some = self.total.cmpgt(Vec4::ZERO);
        let turned = len2.cmpgt(Vec4::splat(1e-12)) & some;
        let qinv = Vec4::ONE / Vec4::splat(len2.x.sqrt());
        let tinv = Vec4::ONE / self.total;
        let (ts, zs) = load_ts(rest);
        out.rotation = Quat::from_vec4(Vec4::select(turned, self.q * qinv, rest.rotation.into()));
        store_ts(
            out,
            Vec4::select(some, self.ts * tinv, ts),
            Vec4::select(some, self.zs * tinv, zs),
        );
    }
}

/// `a · b` in every lane, with two shuffles (glam's `dot_into_vec` takes three on SSE2).
#[inline(always)]
fn dot(a: Vec4, b: Vec4) -> Vec4 {
    let m = a * b;
    let m = m + m.zwxy();
    m + m.yxwz()
}

// `Transform` is `repr(C)`: rotation, then translation and scale as six consecutive f32s.
pub(super) const TS: usize = std::mem::offset_of!(Transform, translation);
const _: () = assert!(TS == 16 && std::mem::offset_of!(Transform, scale) == TS + 12);

/// `p`'s translation and scale as `[tx ty tz sx]` and `[tz sx sy sz]`: two plain loads, where
/// widening each `Vec3` to a vector takes a load and two shuffles.
#[inline(always)]
fn load_ts(p: &Transform) -> (Vec4, Vec4) {
    let base = (p as *const Transform).cast::<f32>();
    // SAFETY: by the layout assertion, f32s 4..10 of `*p` are translation then scale, so both
    // reads (f32s 4..8 and 6..10) are of initialised f32s inside `*p`; `read_unaligned` needs
    // no alignment.
    unsafe {
        (
            Vec4::from_array(base.add(TS / 4).cast::<[f32; 4]>().read_unaligned()),
            Vec4::from_array(base.add(TS / 4 + 2).cast::<[f32; 4]>().read_unaligned()),
        )
    }
}

/// Writes the two vectors of [`load_ts`] back as `p`'s translation and scale. `ts.z == zs.x`
/// and `ts.w == zs.y` (same sums, same order), so the overlapping writes agree.
#[inline(always)]
fn store_ts(p: &mut Transform, ts: Vec4, zs: Vec4) {
    let base = (p as *mut Transform).cast::<f32>();
    // SAFETY: as in `load_ts`, both writes cover f32s of `*p`'s translation and scale only.
    unsafe {
        base.add(TS / 4)
            .cast::<[f32; 4]>()
            .write_unaligned(ts.to_array());
        base.add(TS / 4 + 2)
            .cast::<[f32; 4]>()
            .write_unaligned(zs.to_array());
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use glam::{Quat, Vec3};
    use proptest::prelude::*;

    pub fn arb_transform() -> impl Strategy<Value = Transform> {
        let v = || (-2.0f32..2.0, -2.0f32..2.0, -2.0f32..2.0);
        (
            v(),
            v(),
            -3.2f32..3.2,
            (0.2f32..2.0, 0.2f32..2.0, 0.2f32..2.0),
            any::<bool>(),
        )
            .prop_map(|((tx, ty, tz), (ax, ay, az), angle, (sx, sy, sz), flip)| {
                let axis = Vec3::new(ax, ay, az).try_normalize().unwrap_or(Vec3::Y);
                let q = Quat::from_axis_angle(axis, angle);
                Transform {
                    translation: Vec3::new(tx, ty, tz),
                    rotation: if flip { -q } else { q },
                    scale: Vec3::new(sx, sy, sz),
                }
            })
    }

    pub fn arb_pose(n: usize) -> impl Strategy<Value = Vec<Transform>> {
        proptest::collection::vec(arb_transform(), n)
    }

    pub fn same(a: &Transform, b: &Transform, tol: f32) -> bool {
        a.translation.abs_diff_eq(b.translation, tol)
            && a.scale.abs_diff_eq(b.scale, tol)
            && a.rotation.dot(b.rotation).abs() > 1.0 - tol
    }

    #[test]
    fn two_way_blend_matches_the_closed_form() {
        // Half-way between 0 and 90 degrees about z is 45 degrees, also when one key is -q.
        let rest = [Transform::IDENTITY];
        let a = [Transform::from_translation(Vec3::X)];
        let b = [Transform {
            translation: Vec3::new(3.0, 0.0, 0.0),
            rotation: -Quat::from_rotation_z(std::f32::consts::FRAC_PI_2),
            scale: Vec3::splat(3.0),
        }];
        let mut out = [Transform::IDENTITY];
        blend(
            &rest,
            &[Layer::new(&a, 0.5), Layer::new(&b, 0.5)],
            0.1,
            &mut out,
        )
        .unwrap();
        let expect = Transform {
            translation: Vec3::new(2.0, 0.0, 0.0),
            rotation: Quat::from_rotation_z(std::f32::consts::FRAC_PI_4),
            scale: Vec3::splat(2.0),
        };
        assert!(same(&out[0], &expect, 1e-6), "{:?}", out[0]);
        // Below the threshold the rest pose fills in: weight 0.05 of `a` + 0.05 of rest.
        blend(&rest, &[Layer::new(&a, 0.05)], 0.1, &mut out).unwrap();
        assert!(out[0]
            .translation
            .abs_diff_eq(Vec3::new(0.5, 0.0, 0.0), 1e-6));
        // No layers at all: the rest pose, in every block of joints.
        let rest40: Vec<Transform> = (0..40)
            .map(|i| Transform::from_translation(Vec3::splat(i as f32)))
            .collect();
        let mut out40 = vec![Transform::IDENTITY; 40];
        blend(&rest40, &[], 0.1, &mut out40).unwrap();
        assert!(out40.iter().zip(&rest40).all(|(o, r)| same(o, r, 1e-5)));
        assert!(blend(&rest, &[Layer::new(&a, f32::NAN)], 0.1, &mut out).is_err());
        assert!(blend(&rest, &[Layer::new(&[], 1.0)], 0.1, &mut out).is_err());
    }

    /// Layer weights that reach every path: zero, negative, tiny enough to leave the rotation
    /// sum below `1e-12`, below the threshold, and ordinary.
    fn arb_weight() -> impl Strategy<Value = f32> {
        prop_oneof![
            Just(0.0f32),
            Just(-0.5),
            1e-8f32..1e-6,
            0.0f32..0.1,
            0.0f32..2.0
        ]
    }

    #[test]
    fn the_avx2_blend_runs_on_this_cpu() {
        crate::cpu::or_skip(crate::cpu::avx2(), "anim::blend AVX2 bits", "AVX2");
    }

    proptest! {
        /// Rust does not fuse multiplies and adds, and the AVX2 blend does the 4-lane blend's
        /// operations in its order per lane, so it must give the 4-lane blend's bits (which CPUs
        /// without AVX2 run, and which this test otherwise never would), for every joint count
        /// (groups of four, and the last group overlapping the one before).
        #[test]
        fn avx2_blend_gives_the_bits_of_the_4_lane_blend(
            n in 1usize..24,
            layers in proptest::collection::vec((arb_pose(24), arb_weight(), proptest::option::of(proptest::collection::vec(arb_weight(), 24))), 0..5),
            rest in arb_pose(24),
            threshold in prop_oneof![Just(0.0f32), 0.0f32..1.0],
        ) {
            // Without AVX2 `blend` is `blend4`: nothing to compare (the skip is reported by
            // `the_avx2_blend_runs_on_this_cpu`).
            if !crate::cpu::avx2() {
                return Ok(());
            }
            let layers: Vec<Layer> = layers
                .iter()
                .map(|(p, w, m)| Layer { pose: &p[..n], weight: *w, mask: m.as_ref().map(|m| &m[..n]) })
                .collect();
            let mut fast = vec![Transform::IDENTITY; n];
            let mut four = vec![Transform::IDENTITY; n];
            blend(&rest[..n], &layers, threshold, &mut fast).unwrap();
            blend4(&rest[..n], &layers, threshold, &mut four);
            let bits = |p: &[Transform]| -> Vec<u32> {
                p.iter()
                    .flat_map(|t| t.rotation.to_array().into_iter().chain(t.translation.to_array()).chain(t.scale.to_array()))
                    .map(f32::to_bits)
                    .collect()
            };
            prop_assert_eq!(bits(&fast), bits(&four));
        }

        #[test]
        fn blending_a_pose_with_itself_returns_it(
            pose in arb_pose(5), rest in arb_pose(5), weights in proptest::collection::vec(0.0f32..3.0, 1..5),
        ) {
            prop_assume!(weights.iter().sum::<f32>() >= DEFAULT_THRESHOLD);
            let layers: Vec<Layer> = weights.iter().map(|&w| Layer::new(&pose, w)).collect();
            let mut out = vec![Transform::IDENTITY; 5];
            blend(&rest, &layers, DEFAULT_THRESHOLD, &mut out).unwrap();
            for (o, p) in out.iter().zip(&pose) {
                prop_assert!(same(o, p, 1e-5), "{o:?} vs {p:?}");
            }
        }

        #[test]
        fn weights_summing_to_zero_give_the_rest_pose(
            poses in proptest::collection::vec(arb_pose(4), 1..4), rest in arb_pose(4), threshold in 0.0f32..1.0,
        ) {
            let layers: Vec<Layer> = poses.iter().map(|p| Layer::new(p, 0.0)).collect();
            let mut out = vec![Transform::IDENTITY; 4];
            blend(&rest, &layers, threshold, &mut out).unwrap();
            for (o, r) in out.iter().zip(&rest) {
                prop_assert!(same(o, r, 1e-5), "{o:?} vs {r:?}");
            }
        }
    }
}
