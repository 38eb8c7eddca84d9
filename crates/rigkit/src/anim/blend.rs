//! N-way pose blending: weighted average of local poses, per joint, over caller-owned buffers.
//!
//! Translations and scales are averaged linearly; rotations by normalised lerp with each
//! quaternion flipped onto the running sum's hemisphere (q and -q are one rotation, and averaging
//! across hemispheres would cancel them out). Below a total weight of `threshold`, the rest pose
//! fills the missing weight, so that fading every layer out ends smoothly in the rest pose
//! (ozz-animation's `BlendingJob` does the same).

use glam::{Vec3A, Vec4};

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
    for (j, (o, r)) in out.iter_mut().zip(rest).enumerate() {
        // Sums in SIMD registers (Vec3A, Vec4), without branches on the data: a zero weight
        // adds nothing, and the hemisphere flip is a select.
        let mut t = Vec3A::ZERO;
        let mut s = Vec3A::ZERO;
        let mut q = Vec4::ZERO;
        let mut total = 0.0f32;
        for l in layers {
            let w = (l.weight * l.mask.map_or(1.0, |m| m[j])).max(0.0);
            accumulate(&l.pose[j], w, &mut t, &mut s, &mut q);
            total += w;
        }
        let fill = (threshold - total).max(0.0);
        accumulate(r, fill, &mut t, &mut s, &mut q);
        total += fill;
        *o = if total > 0.0 { normalise(t, s, q, total, r) } else { *r };
    }
    Ok(())
}

#[inline(always)]
fn accumulate(p: &Transform, w: f32, t: &mut Vec3A, s: &mut Vec3A, q: &mut Vec4) {
    *t += Vec3A::from(p.translation) * w;
    *s += Vec3A::from(p.scale) * w;
    let r = Vec4::from(p.rotation);
    *q += r * if q.dot(r) < 0.0 { -w } else { w };
}

#[inline(always)]
fn normalise(t: Vec3A, s: Vec3A, q: Vec4, total: f32, fallback: &Transform) -> Transform {
    let inv = total.recip();
    let len2 = q.length_squared();
    // Opposite rotations of equal weight cancel; the rest rotation is the only neutral answer.
    let rotation = if len2 > 1e-12 { glam::Quat::from_vec4(q * len2.sqrt().recip()) } else { fallback.rotation };
    Transform { translation: (t * inv).into(), rotation, scale: (s * inv).into() }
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
