//! Key reduction: drop keys whose removal moves no joint by more than a tolerance, measured as a
//! position error in model space (as ozz-animation's optimiser measures it), not as raw value
//! differences, so that a hip rotation counts for the whole leg below it.
//!
//! Each linear track is decimated by Ramer–Douglas–Peucker over its keys with its own error
//! metric: translation error in metres; rotation and scale errors times the joint's reach (the
//! farthest rest-pose descendant, plus `distance` for the skin around it). Errors add up along a
//! chain, so the per-track tolerance is tightened until the measured error of the whole
//! skeleton, by FK at every original key time, is within the tolerance. Step tracks lose only
//! repeated keys; cubic-spline tracks are kept as they are.

use glam::{Affine3A, Quat, Vec3, Vec3A};

use crate::anim::{Clip, Interpolation, Keyable, SamplingCache, Track};
use crate::error::{Error, Result};
use crate::pose::{local_to_model, rest_model_pose};
use crate::skeleton::Skeleton;

/// What [`reduce`] did.
#[derive(Clone, Debug)]
pub struct Reduction {
    pub clip: Clip,
    pub keys_before: usize,
    pub keys_after: usize,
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
            .map(|tr| decimate(tr, t, |a, b| a.distance(b)))
            .collect::<Result<_>>()?;
        let rotations = clip
            .rotations()
            .iter()
            .map(|tr| {
                decimate(tr, t, |a: Quat, b| {
                    a.angle_between(b) * reach[tr.joint as usize]
                })
            })
            .collect::<Result<_>>()?;
        let scales = clip
            .scales()
            .iter()
            .map(|tr| {
                decimate(tr, t, |a: Vec3, b| {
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

/// Every key time of every track, sorted and deduplicated.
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

/// Ramer–Douglas–Peucker over the keys of a linear track (first and last keys always kept).
fn decimate<T: Keyable>(
    track: &Track<T>,
    tolerance: f32,
    error: impl Fn(T, T) -> f32,
) -> Result<Track<T>> {
    let n = track.times.len();
    let keep: Vec<bool> = match track.interpolation {
        Interpolation::CubicSpline => return Ok(track.clone()),
        Interpolation::Step => (0..n)
            .map(|k| k == 0 || k == n - 1 || error(track.values[k], track.values[k - 1]) > 0.0)
            .collect(),
        Interpolation::Linear => {
            let mut keep = vec![false; n];
            keep[0] = true;
            keep[n - 1] = true;
            let mut stack = vec![(0, n - 1)];
            while let Some((a, b)) = stack.pop() {
                let (ta, tb) = (track.times[a], track.times[b]);
                let (va, vb) = (track.values[a], track.values[b]);
                let worst = (a + 1..b)
                    .map(|k| {
                        (
                            k,
                            error(
                                T::lerp_key(va, vb, (track.times[k] - ta) / (tb - ta)),
                                track.values[k],
                            ),
                        )
                    })
                    .fold((a, 0.0f32), |best, e| if e.1 > best.1 { e } else { best });
                if worst.1 > tolerance {
                    keep[worst.0] = true;
                    stack.push((a, worst.0));
                    stack.push((worst.0, b));
                }
            }
            keep
        }
    };
    let times = (0..n)
        .filter(|&k| keep[k])
        .map(|k| track.times[k])
        .collect();
    let values = (0..n)
        .filter(|&k| keep[k])
        .map(|k| track.values[k])
        .collect();
    Track::new(track.joint, track.interpolation, times, values)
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
        let r = reduce(&s, &clip, 1e-3, 0.0).unwrap();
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
        assert!(reduce(&s, &clip, 0.0, 0.0).is_err());
    }
}
