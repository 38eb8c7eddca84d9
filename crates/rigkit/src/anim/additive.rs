//! Additive layers: a clip stored as its difference from a reference pose, added on top of any pose.
//!
//! Per joint, the delta of a transform `p` from a reference `r` is translation `p.t - r.t`,
//! rotation `p.q * r.q⁻¹` and scale `p.s / r.s`; applying a delta `d` with weight `w` to a pose
//! adds `w * d.t`, pre-multiplies by `d.q` nlerped from identity by `w`, and multiplies the scale
//! by `1 + w (d.s - 1)`. Applying the full delta to the reference gives the clip back.

use glam::{Quat, Vec3, Vec4};

use crate::anim::blend::check_layer;
use crate::error::Result;
use crate::math::Transform;

/// The delta of `pose` from `reference` (see the module's conventions). A zero reference scale
/// component gives a delta scale of 1 there (no ratio exists).
pub fn delta(pose: &Transform, reference: &Transform) -> Transform {
    Transform {
        translation: pose.translation - reference.translation,
        rotation: (pose.rotation * reference.rotation.conjugate()).normalize(),
        scale: scale_ratio(pose.scale, reference.scale),
    }
}

pub(crate) fn scale_ratio(s: Vec3, r: Vec3) -> Vec3 {
    Vec3::select(r.cmpeq(Vec3::ZERO), Vec3::ONE, s / r)
}

/// Adds `deltas` (an additive pose, e.g. an additive clip sampled into an identity pose) to
/// `pose` with `weight`, optionally per-joint weights. Negative weights subtract. Allocation-free.
pub fn apply_additive(
    pose: &mut [Transform],
    deltas: &[Transform],
    weight: f32,
    mask: Option<&[f32]>,
) -> Result<()> {
    check_layer(0, deltas.len(), weight, mask, pose.len())?;
    for (j, (p, d)) in pose.iter_mut().zip(deltas).enumerate() {
        let w = mask.map_or(weight, |m| weight * m[j]);
        if w == 0.0 {
            continue;
        }
        let (q, w_abs) = if w < 0.0 {
            (d.rotation.conjugate(), -w)
        } else {
            (d.rotation, w)
        };
        let qv = Vec4::from(q);
        let qv = if qv.w < 0.0 { -qv } else { qv };
        let r = Quat::from_vec4(Vec4::W.lerp(qv, w_abs)).normalize();
        p.translation += d.translation * w;
        p.rotation = (r * p.rotation).normalize();
        p.scale *= Vec3::ONE + (d.scale - Vec3::ONE) * w;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::anim::blend::tests::{arb_pose, same};
    use crate::anim::offline::make_additive;
    use crate::anim::SamplingCache;
    use crate::anim::{Clip, Interpolation, Track};
    use proptest::prelude::*;

    /// A clip over `n` joints whose keys are the given poses, one key per 0.5 s.
    pub(crate) fn clip_of(keys: &[Vec<Transform>], interpolation: Interpolation) -> Clip {
        let n = keys[0].len();
        let times: Vec<f32> = (0..keys.len()).map(|k| k as f32 * 0.5).collect();
        let track_values = |j: usize| keys.iter().map(move |p| p[j]);
        let cubic = interpolation == Interpolation::CubicSpline;
        let expand = |v: Vec<Vec3>| {
            if cubic {
                v.iter().flat_map(|&x| [x * 0.3, x, -x]).collect()
            } else {
                v
            }
        };
        let expand_q = |v: Vec<Quat>| {
            if cubic {
                v.iter().flat_map(|&x| [x * 0.2, x, x * -0.1]).collect()
            } else {
                v
            }
        };
        let t = (0..n).map(|j| {
            Track::new(
                j as u32,
                interpolation,
                times.clone(),
                expand(track_values(j).map(|p| p.translation).collect()),
            )
            .unwrap()
        });
        let r = (0..n).map(|j| {
            Track::new(
                j as u32,
                interpolation,
                times.clone(),
                expand_q(track_values(j).map(|p| p.rotation).collect()),
            )
            .unwrap()
        });
        let s = (0..n).map(|j| {
            Track::new(
                j as u32,
                interpolation,
                times.clone(),
                expand(track_values(j).map(|p| p.scale).collect()),
            )
            .unwrap()
        });
        Clip::new("keys", n, t.collect(), r.collect(), s.collect()).unwrap()
    }

    proptest! {
        #[test]
        fn additive_applied_to_its_reference_returns_the_clip(
            keys in proptest::collection::vec(arb_pose(3), 2..5), reference in arb_pose(3),
            time in 0.0f32..2.0, interp in 0usize..3,
        ) {
            let interpolation = [Interpolation::Step, Interpolation::Linear, Interpolation::CubicSpline][interp];
            let clip = clip_of(&keys, interpolation);
            let additive = make_additive(&clip, &reference).unwrap();
            let mut deltas = vec![Transform::IDENTITY; 3];
            additive.sample(time, &mut SamplingCache::new(&additive), &mut deltas).unwrap();
            let mut pose = reference.clone();
            apply_additive(&mut pose, &deltas, 1.0, None).unwrap();
            let expect = clip.sample_pose(&reference, time).unwrap();
            for (p, e) in pose.iter().zip(&expect) {
                prop_assert!(same(p, e, 2e-4), "{p:?} vs {e:?}");
            }
            // A zero mask leaves any pose as it was.
            let mut untouched = expect.clone();
            apply_additive(&mut untouched, &deltas, 1.0, Some(&[0.0; 3])).unwrap();
            prop_assert_eq!(&untouched, &expect);
        }

        #[test]
        fn subtracting_an_additive_undoes_it(pose in arb_pose(2), reference in arb_pose(2), other in arb_pose(2)) {
            let deltas: Vec<Transform> = other.iter().zip(&reference).map(|(o, r)| delta(o, r)).collect();
            let mut p = pose.clone();
            apply_additive(&mut p, &deltas, 1.0, None).unwrap();
            apply_additive(&mut p, &deltas, -1.0, None).unwrap();
            for (a, b) in p.iter().zip(&pose) {
                prop_assert!(a.rotation.dot(b.rotation).abs() > 1.0 - 1e-5 && a.translation.abs_diff_eq(b.translation, 1e-4));
            }
        }
    }
}
