//! N-way pose blending: weighted average of local poses, per joint, over caller-owned buffers.
//!
//! Translations and scales are averaged linearly; rotations by normalised lerp with each
//! quaternion flipped onto the running sum's hemisphere (q and -q are one rotation, and averaging
//! across hemispheres would cancel them out). Below a total weight of `threshold`, the rest pose
//! fills the missing weight, so that fading every layer out ends smoothly in the rest pose
//! (ozz-animation's `BlendingJob` does the same).

use glam::{Mat4, Quat, Vec4};

use crate::error::{check_len, Error, Result};
use crate::math::Transform;

/// Threshold used when callers have no better value (ozz-animation's default).
pub const DEFAULT_THRESHOLD: f32 = 0.1;

/// One input of [`blend`]: a local pose, its weight, and optionally per-joint weights (a mask,
/// see [`crate::anim::JointMask`]) that multiply the layer's weight joint by joint.
#[derive(Clone, Copy, Debug)]
pub struct Layer<'a> {
    pub pose: &'a [Transform],
    pub weight: f32,
    pub mask: Option<&'a [f32]>,
}

impl<'a> Layer<'a> {
    pub fn new(pose: &'a [Transform], weight: f32) -> Self {
        Layer {
            pose,
            weight,
            mask: None,
        }
    }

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
/// is added with weight `threshold - w`; the sums are then normalised. Allocation-free.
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
    // Four joints at a time in SIMD lanes (transposed on load and store): per-joint sums,
    // hemisphere flips and normalisations become lane operations, with no branch on the data
    // (a zero weight adds nothing; the flip is a select).
    for (b, (o, r)) in out.chunks_mut(4).zip(rest.chunks(4)).enumerate() {
        let lanes = o.len();
        let mut sum = Soa::default();
        let mut total = Vec4::ZERO;
        for l in layers {
            // Lanes past the last joint are computed but never stored.
            let w = match l.mask {
                Some(m) => {
                    Vec4::from_array(std::array::from_fn(|i| m[4 * b + i.min(lanes - 1)]))
                        * l.weight
                }
                None => Vec4::splat(l.weight),
            }
            .max(Vec4::ZERO);
            sum.add(&Soa::load(&l.pose[4 * b..4 * b + lanes]), w);
            total += w;
        }
        let rest4 = Soa::load(r);
        let fill = (Vec4::splat(threshold) - total).max(Vec4::ZERO);
        sum.add(&rest4, fill);
        total += fill;
        sum.normalise(total, &rest4).store(o);
    }
    Ok(())
}

/// Four transforms, component by component (`t[0]` holds the four x translations, ...).
#[derive(Clone, Copy, Default)]
struct Soa {
    t: [Vec4; 3],
    q: [Vec4; 4],
    s: [Vec4; 3],
}

impl Soa {
    /// Up to four transforms; missing lanes repeat the last.
    #[inline(always)]
    fn load(p: &[Transform]) -> Soa {
        let at = |i: usize| &p[i.min(p.len() - 1)];
        let cols = |f: &dyn Fn(&Transform) -> Vec4| {
            let m = Mat4::from_cols(f(at(0)), f(at(1)), f(at(2)), f(at(3))).transpose();
            [m.x_axis, m.y_axis, m.z_axis, m.w_axis]
        };
        let [tx, ty, tz, _] = cols(&|p| p.translation.extend(0.0));
        let [sx, sy, sz, _] = cols(&|p| p.scale.extend(0.0));
        Soa {
            t: [tx, ty, tz],
            q: cols(&|p| Vec4::from(p.rotation)),
            s: [sx, sy, sz],
        }
    }

    #[inline(always)]
    fn store(&self, out: &mut [Transform]) {
        let t = Mat4::from_cols(self.t[0], self.t[1], self.t[2], Vec4::ZERO).transpose();
        let q = Mat4::from_cols(self.q[0], self.q[1], self.q[2], self.q[3]).transpose();
        let s = Mat4::from_cols(self.s[0], self.s[1], self.s[2], Vec4::ZERO).transpose();
        for (i, o) in out.iter_mut().enumerate() {
            *o = Transform {
                translation: t.col(i).truncate(),
                rotation: Quat::from_vec4(q.col(i)),
                scale: s.col(i).truncate(),
            };
        }
    }

    /// Adds `p` with per-lane weights `w`, each rotation flipped onto the sum's hemisphere.
    #[inline(always)]
    fn add(&mut self, p: &Soa, w: Vec4) {
        for c in 0..3 {
            self.t[c] += p.t[c] * w;
            self.s[c] += p.s[c] * w;
        }
        let q = &self.q;
        let d = q[0] * p.q[0] + q[1] * p.q[1] + q[2] * p.q[2] + q[3] * p.q[3];
        let w = Vec4::select(d.cmplt(Vec4::ZERO), -w, w);
        for c in 0..4 {
            self.q[c] += p.q[c] * w;
        }
    }

    /// Divides by the total weight and normalises the rotations. Lanes of zero total weight
    /// keep `rest`, and so do rotations that cancelled out (opposite rotations of equal weight:
    /// the rest rotation is the only neutral answer).
    #[inline(always)]
    fn normalise(&self, total: Vec4, rest: &Soa) -> Soa {
        let some = total.cmpgt(Vec4::ZERO);
        let inv = Vec4::ONE / Vec4::select(some, total, Vec4::ONE);
        let q = &self.q;
        let len2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
        let turned = len2.cmpgt(Vec4::splat(1e-12)) & some;
        let qinv = Vec4::ONE / Vec4::select(turned, len2, Vec4::ONE).map(f32::sqrt);
        Soa {
            t: std::array::from_fn(|c| Vec4::select(some, self.t[c] * inv, rest.t[c])),
            q: std::array::from_fn(|c| Vec4::select(turned, self.q[c] * qinv, rest.q[c])),
            s: std::array::from_fn(|c| Vec4::select(some, self.s[c] * inv, rest.s[c])),
        }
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
        assert!(blend(&rest, &[Layer::new(&a, f32::NAN)], 0.1, &mut out).is_err());
        assert!(blend(&rest, &[Layer::new(&[], 1.0)], 0.1, &mut out).is_err());
    }

    proptest! {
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
