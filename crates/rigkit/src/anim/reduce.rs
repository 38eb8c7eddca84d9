//! Key reduction: drop keys whose removal moves no joint by more than a tolerance, measured as a
//! position error in model space (as ozz-animation's optimiser measures it), not as raw value
//! differences, so that a hip rotation counts for the whole leg below it.
//!
//! Each linear track is decimated by Ramer–Douglas–Peucker over its keys with its own error
//! metric: translation error in metres; rotation and scale errors times the joint's reach (the
//! farthest rest-pose descendant, plus `distance` for the skin around it). The kept keys are
//! joined either linearly or by cubic Hermite segments whose tangents are the original curve's
//! central differences (glTF CUBICSPLINE tracks, three values per key): on smooth motion the
//! error of a linear segment grows with the square of its length, a Hermite's with the fourth
//! power, so far fewer keys hold the tolerance. Errors add up along a chain, so the per-track
//! tolerance is tightened until the measured error of the whole skeleton, by FK at every original
//! key time and half-way between, is within the tolerance. Step tracks lose only repeated keys;
//! cubic-spline tracks are kept as they are.

use glam::{Affine3A, Quat, Vec3, Vec3A, Vec4};

use crate::anim::{Clip, Interpolation, Keyable, SamplingCache, Track};
use crate::error::{Error, Result};
use crate::pose::{local_to_model, rest_model_pose};
use crate::skeleton::Skeleton;

/// How kept keys are joined.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fit {
    Linear,
    /// Cubic Hermite with the original curve's tangents (CUBICSPLINE output).
    Hermite,
}

/// What [`reduce`] did.
#[derive(Clone, Debug)]
pub struct Reduction {
    pub clip: Clip,
    pub keys_before: usize,
    pub keys_after: usize,
    /// Stored values after reduction (three per cubic-spline key).
    pub values_after: usize,
    /// Largest measured position error of any joint (or skin point) at any original key time, m.
    pub max_error: f32,
}

/// Removes keys from `clip` (over `skeleton`) while every joint stays within `tolerance` metres of
/// its original model-space position; with `distance > 0`, points at that distance along each
/// joint's axes (the skin) are held to the tolerance too.
pub fn reduce(
    skeleton: &Skeleton,
    clip: &Clip,
    tolerance: f32,
    distance: f32,
    fit: Fit,
) -> Result<Reduction> {
    clip.check_joint_count(skeleton.len())?;
    if !(tolerance.is_finite() && tolerance > 0.0 && distance.is_finite() && distance >= 0.0) {
        return Err(Error::invalid(
            "key reduction",
            format!("tolerance {tolerance} and distance {distance} must be positive"),
        ));
    }
    let reach = reach(skeleton, distance);
    let times = key_times(clip);
    let original = model_poses(skeleton, clip, &times, distance)?;
    let keys_before = key_count(clip);
    let attempt = |scale: f32| -> Result<Reduction> {
        let t = tolerance * scale;
        let translations = clip
            .translations()
            .iter()
            .map(|tr| decimate(tr, t, fit, |a, b| a.distance(b)))
            .collect::<Result<_>>()?;
        let rotations = clip
            .rotations()
            .iter()
            .map(|tr| {
                decimate(tr, t, fit, |a: Quat, b| {
                    a.angle_between(b) * reach[tr.joint as usize]
                })
            })
            .collect::<Result<_>>()?;
        let scales = clip
            .scales()
            .iter()
            .map(|tr| {
                decimate(tr, t, fit, |a: Vec3, b| {
                    (a - b).abs().max_element() * reach[tr.joint as usize]
                })
            })
            .collect::<Result<_>>()?;
        let reduced = Clip::new(
            clip.name.clone(),
            skeleton.len(),
            translations,
            rotations,
            scales,
        )?;
        let poses = model_poses(skeleton, &reduced, &times, distance)?;
        let max_error = original
            .iter()
            .zip(&poses)
            .map(|(a, b)| a.distance(*b))
            .fold(0.0, f32::max);
        Ok(Reduction {
            keys_after: key_count(&reduced),
            values_after: value_count(&reduced),
            clip: reduced,
            keys_before,
            max_error,
        })
    };
    // Tighten until within tolerance, then bisect the per-track scale between the last failure
    // and the first success. Scale 0 keeps every key that differs at all (error 0): the fallback.
    let (mut fail, mut best) = (None, None);
    let mut scale = 1.0f32;
    for _ in 0..12 {
        let r = attempt(scale)?;
        if r.max_error <= tolerance {
            best = Some((scale, r));
            break;
        }
        fail = Some(scale);
        scale *= (0.9 * tolerance / r.max_error).clamp(0.3, 0.9);
    }
    let Some((mut good, mut best)) = best else {
        return attempt(0.0);
    };
    if let Some(mut bad) = fail {
        for _ in 0..4 {
            let mid = 0.5 * (good + bad);
            let r = attempt(mid)?;
            if r.max_error <= tolerance {
                (good, best) = (mid, r);
            } else {
                bad = mid;
            }
        }
    }
    Ok(best)
}

/// Keys of all tracks of a clip.
pub fn key_count(clip: &Clip) -> usize {
    let t: usize = clip.translations().iter().map(|t| t.times.len()).sum();
    let r: usize = clip.rotations().iter().map(|t| t.times.len()).sum();
    t + r + clip.scales().iter().map(|t| t.times.len()).sum::<usize>()
}

fn value_count(clip: &Clip) -> usize {
    let t: usize = clip.translations().iter().map(|t| t.values.len()).sum();
    let r: usize = clip.rotations().iter().map(|t| t.values.len()).sum();
    t + r + clip.scales().iter().map(|t| t.values.len()).sum::<usize>()
}

/// Per joint: `distance` plus the longest rest-pose distance to any descendant.
fn reach(skeleton: &Skeleton, distance: f32) -> Vec<f32> {
    let model = rest_model_pose(skeleton);
    let mut reach = vec![distance; skeleton.len()];
    for j in (0..skeleton.len()).rev() {
        let mut a = skeleton.parent(j);
        while let Some(p) = a {
            let d = (model[j].translation - model[p].translation).length() + distance;
            reach[p] = reach[p].max(d);
            a = skeleton.parent(p);
        }
    }
    reach
}

/// Every key time of every track and the midpoints between them, sorted.
fn key_times(clip: &Clip) -> Vec<f32> {
    let mut t: Vec<f32> = clip
        .translations()
        .iter()
        .flat_map(|t| t.times.iter().copied())
        .collect();
    t.extend(
        clip.rotations()
            .iter()
            .flat_map(|t| t.times.iter().copied()),
    );
    t.extend(clip.scales().iter().flat_map(|t| t.times.iter().copied()));
    t.sort_by(f32::total_cmp);
    t.dedup();
    let mids: Vec<f32> = t.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect();
    t.extend(mids);
    t.sort_by(f32::total_cmp);
    t
}

/// Model-space points (joints, and skin points at `distance`) at each time, concatenated.
fn model_poses(
    skeleton: &Skeleton,
    clip: &Clip,
    times: &[f32],
    distance: f32,
) -> Result<Vec<Vec3A>> {
    let mut cache = SamplingCache::new(clip);
    let mut local = skeleton.rest_pose().to_vec();
    let mut model = vec![Affine3A::IDENTITY; skeleton.len()];
    let mut points =
        Vec::with_capacity(times.len() * skeleton.len() * if distance > 0.0 { 4 } else { 1 });
    for &t in times {
        local.copy_from_slice(skeleton.rest_pose());
        clip.sample(t, &mut cache, &mut local)?;
        local_to_model(skeleton, &local, &mut model)?;
        for m in &model {
            points.push(m.translation);
            if distance > 0.0 {
                points.extend([m.x_axis, m.y_axis, m.z_axis].map(|a| m.translation + a * distance));
            }
        }
    }
    Ok(points)
}

/// Key values as the tangent arithmetic of [`Fit::Hermite`] needs them.
trait Curve: Keyable {
    /// `a * wa + b * wb`, unnormalised.
    fn combine(a: Self, wa: f32, b: Self, wb: f32) -> Self;
    /// `value`, or its equivalent nearest `previous` (quaternion hemisphere).
    fn align(previous: Self, value: Self) -> Self;
}

impl Curve for Vec3 {
    fn combine(a: Self, wa: f32, b: Self, wb: f32) -> Self {
        a * wa + b * wb
    }
    fn align(_: Self, value: Self) -> Self {
        value
    }
}

impl Curve for Quat {
    fn combine(a: Self, wa: f32, b: Self, wb: f32) -> Self {
        Quat::from_vec4(Vec4::from(a) * wa + Vec4::from(b) * wb)
    }
    fn align(previous: Self, value: Self) -> Self {
        if previous.dot(value) < 0.0 {
            -value
        } else {
            value
        }
    }
}

/// Ramer–Douglas–Peucker over the keys of a linear track (first and last keys always kept),
/// checking each candidate segment at the original keys it spans and half-way between them.
/// Values are kept on one quaternion hemisphere so that Hermite tangents are differences of
/// nearby quaternions.
fn decimate<T: Curve>(
    track: &Track<T>,
    tolerance: f32,
    fit: Fit,
    error: impl Fn(T, T) -> f32,
) -> Result<Track<T>> {
    let n = track.times.len();
    let times = &track.times;
    if track.interpolation == Interpolation::CubicSpline {
        return Ok(track.clone());
    }
    if track.interpolation == Interpolation::Step {
        let keep: Vec<usize> = (0..n)
            .filter(|&k| k == 0 || k == n - 1 || error(track.values[k], track.values[k - 1]) > 0.0)
            .collect();
        return Track::new(
            track.joint,
            track.interpolation,
            keep.iter().map(|&k| times[k]).collect(),
            keep.iter().map(|&k| track.values[k]).collect(),
        );
    }
    let mut values = track.values.clone();
    for k in 1..n {
        values[k] = T::align(values[k - 1], values[k]);
    }
    // Central differences (one-sided at the ends), per second.
    let slope = |a: usize, b: usize| {
        T::combine(
            values[b],
            1.0 / (times[b] - times[a]),
            values[a],
            -1.0 / (times[b] - times[a]),
        )
    };
    let tangents: Vec<T> = (0..n)
        .map(|k| {
            if n == 1 {
                values[0]
            } else {
                slope(k.saturating_sub(1), (k + 1).min(n - 1))
            }
        })
        .collect();
    let segment = |a: usize, b: usize, t: f32| -> T {
        let (ta, tb) = (times[a], times[b]);
        let u = (t - ta) / (tb - ta);
        match fit {
            Fit::Linear => T::lerp_key(values[a], values[b], u),
            Fit::Hermite => {
                let (u2, u3, dt) = (u * u, u * u * u, tb - ta);
                let h = [
                    2.0 * u3 - 3.0 * u2 + 1.0,
                    (u3 - 2.0 * u2 + u) * dt,
                    -2.0 * u3 + 3.0 * u2,
                    (u3 - u2) * dt,
                ];
                T::hermite(values[a], tangents[a], values[b], tangents[b], h)
            }
        }
    };
    let mut keep = vec![false; n];
    keep[0] = true;
    keep[n - 1] = true;
    let mut stack = vec![(0, n - 1)];
    while let Some((a, b)) = stack.pop() {
        if b <= a + 1 {
            continue;
        }
        let mut worst = (a + 1, 0.0f32);
        for k in a..b {
            let mid = 0.5 * (times[k] + times[k + 1]);
            let e_mid = error(
                segment(a, b, mid),
                T::lerp_key(values[k], values[k + 1], 0.5),
            );
            let e_key = if k > a {
                error(segment(a, b, times[k]), values[k])
            } else {
                0.0
            };
            let (e, at) = if e_key >= e_mid {
                (e_key, k)
            } else {
                (e_mid, if k > a { k } else { k + 1 })
            };
            if e > worst.1 {
                worst = (at.clamp(a + 1, b - 1), e);
            }
        }
        if worst.1 > tolerance {
            keep[worst.0] = true;
            stack.push((a, worst.0));
            stack.push((worst.0, b));
        }
    }
    let kept: Vec<usize> = (0..n).filter(|&k| keep[k]).collect();
    let key_times = kept.iter().map(|&k| times[k]).collect();
    match fit {
        Fit::Linear => Track::new(
            track.joint,
            Interpolation::Linear,
            key_times,
            kept.iter().map(|&k| values[k]).collect(),
        ),
        Fit::Hermite => {
            // Between keys that were neighbours in the original, both tangents are the chord: the
            // segment stays the original's straight line (and a jump stays a jump).
            let mut v = Vec::with_capacity(3 * kept.len());
            for (i, &k) in kept.iter().enumerate() {
                let before = if i > 0 && kept[i - 1] + 1 == k {
                    slope(k - 1, k)
                } else {
                    tangents[k]
                };
                let after = if i + 1 < kept.len() && kept[i + 1] == k + 1 {
                    slope(k, k + 1)
                } else {
                    tangents[k]
                };
                v.extend([before, values[k], after]);
            }
            Track::new(track.joint, Interpolation::CubicSpline, key_times, v)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Transform;
    use crate::skeleton::JointDef;

    #[test]
    fn reduces_a_dense_smooth_clip_within_the_tolerance() {
        // A 5-joint chain of 0.3 m bones, each swinging smoothly, keyed at 120 Hz for 2 s.
        let joints = (0..5usize).map(|i| JointDef {
            name: format!("j{i}"),
            parent: i.checked_sub(1),
            rest: Transform::from_translation(if i == 0 {
                Vec3::ZERO
            } else {
                Vec3::new(0.0, 0.3, 0.0)
            }),
        });
        let s = Skeleton::new(joints.collect()).unwrap();
        let times: Vec<f32> = (0..=240).map(|k| k as f32 / 120.0).collect();
        let rot = |j: usize| {
            let v = times
                .iter()
                .map(|&t| Quat::from_rotation_z(0.5 * (t * (1.0 + j as f32)).sin()))
                .collect();
            Track::new(j as u32, Interpolation::Linear, times.clone(), v).unwrap()
        };
        let still = Track::new(
            0,
            Interpolation::Linear,
            times.clone(),
            vec![Vec3::ONE; times.len()],
        )
        .unwrap();
        let clip = Clip::new("swing", 5, vec![], (0..5).map(rot).collect(), vec![still]).unwrap();
        let r = reduce(&s, &clip, 1e-3, 0.0, Fit::Hermite).unwrap();
        assert_eq!(r.keys_before, 6 * 241);
        assert!(
            r.max_error <= 1e-3 && r.keys_after * 4 < r.keys_before,
            "{} -> {} keys, {} m",
            r.keys_before,
            r.keys_after,
            r.max_error
        );
        // Checked independently of `max_error`: FK of both clips at off-key times.
        let (mut a, mut b) = (vec![Affine3A::IDENTITY; 5], vec![Affine3A::IDENTITY; 5]);
        for k in 0..97 {
            let t = k as f32 / 48.3;
            local_to_model(&s, &clip.sample_pose(s.rest_pose(), t).unwrap(), &mut a).unwrap();
            local_to_model(&s, &r.clip.sample_pose(s.rest_pose(), t).unwrap(), &mut b).unwrap();
            for (x, y) in a.iter().zip(&b) {
                assert!(x.translation.distance(y.translation) < 1.2e-3);
            }
        }
        assert!(reduce(&s, &clip, 0.0, 0.0, Fit::Linear).is_err());
    }
}
