//! Foot planting: find when each foot is on the ground in a clip, and hold it there with two-bone
//! IK so that it does not slide (mocap cleanup, retargeted or blended walks).
//!
//! The steps are separate functions over plain slices so each can be checked on its own:
//! [`joint_trajectory`] samples a joint's model-space path, [`detect_contacts`] marks frames where
//! the foot is low and slow, [`plant_targets`] holds each contact at one point (easing in and out
//! over a few frames), [`FootPlanter`] applies them to a pose with two-bone IK (knee bend plane and
//! ankle orientation kept from the animation), and [`foot_sliding`] measures the result.

use glam::{Affine3A, Vec3};

use crate::anim::{Clip, SamplingCache};
use crate::error::{Error, Result};
use crate::ik::{solve, Chain, Limit, Settings, Solver, Target, TwoBoneSettings};
use crate::math::Transform;
use crate::pose::local_to_model;
use crate::skeleton::Skeleton;

/// Thresholds that make a frame a contact (model units, Y up).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactSettings {
    /// The foot is at most this far above its lowest point in the clip.
    pub height: f32,
    /// And moves slower than this (units per second, central difference).
    pub speed: f32,
    /// Shorter runs of contact frames are dropped.
    pub min_frames: usize,
}

/// Model-space positions of `joint` at each of `times` (the pose starts from the rest pose).
pub fn joint_trajectory(
    skeleton: &Skeleton,
    clip: &Clip,
    joint: usize,
    times: &[f32],
) -> Result<Vec<Vec3>> {
    if joint >= skeleton.len() {
        return Err(Error::invalid(
            "foot planting",
            format!("joint {joint} is out of range"),
        ));
    }
    let mut pose = skeleton.rest_pose().to_vec();
    let mut model = vec![Affine3A::IDENTITY; skeleton.len()];
    let mut cache = SamplingCache::new(clip);
    times
        .iter()
        .map(|&t| {
            clip.sample(t, &mut cache, &mut pose)?;
            local_to_model(skeleton, &pose, &mut model)?;
            Ok(Vec3::from(model[joint].translation))
        })
        .collect()
}

/// Speed at each frame by central differences (one-sided at the ends), frames `dt` apart.
fn speeds(positions: &[Vec3], dt: f32, horizontal: bool) -> Vec<f32> {
    let n = positions.len();
    let flat = |v: Vec3| {
        if horizontal {
            Vec3::new(v.x, 0.0, v.z)
        } else {
            v
        }
    };
    (0..n)
        .map(|i| {
            let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
            if a == b {
                0.0
            } else {
                flat(positions[b] - positions[a]).length() / (dt * (b - a) as f32)
            }
        })
        .collect()
}

/// Frames where the foot is within `height` of its lowest point and slower than `speed`.
pub fn detect_contacts(positions: &[Vec3], dt: f32, s: &ContactSettings) -> Result<Vec<bool>> {
    if !(dt > 0.0 && dt.is_finite() && s.height >= 0.0 && s.speed >= 0.0) {
        return Err(Error::invalid(
            "contact settings",
            "frame time must be positive, thresholds not negative",
        ));
    }
    if positions.is_empty() {
        return Ok(Vec::new());
    }
    let floor = positions.iter().map(|p| p.y).fold(f32::INFINITY, f32::min);
    let v = speeds(positions, dt, false);
    let mut contact: Vec<bool> = positions
        .iter()
        .zip(&v)
        .map(|(p, &v)| p.y - floor <= s.height && v <= s.speed)
        .collect();
    for (start, end) in runs(&contact) {
        if end - start < s.min_frames {
            contact[start..end].iter_mut().for_each(|c| *c = false);
        }
    }
    Ok(contact)
}

/// `[start, end)` ranges of consecutive `true`.
pub fn runs(flags: &[bool]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut start = None;
    for (i, &f) in flags.iter().chain([&false]).enumerate() {
        match (f, start) {
            (true, None) => start = Some(i),
            (false, Some(s)) => {
                out.push((s, i));
                start = None;
            }
            _ => {}
        }
    }
    out
}

/// Mean horizontal speed of the foot over contact frames (units per second): how much it slides.
pub fn foot_sliding(positions: &[Vec3], contacts: &[bool], dt: f32) -> f32 {
    let mut sum = 0.0;
    let mut count = 0usize;
    for (start, end) in runs(contacts) {
        for i in start + 1..end {
            let d = positions[i] - positions[i - 1];
            sum += Vec3::new(d.x, 0.0, d.z).length() / dt;
            count += 1;
        }
    }
    if count == 0 {
        0.0
    } else {
        sum / count as f32
    }
}

/// Where the foot should be at each frame: during a contact, the mean of its positions over the
/// contact; for `blend` frames on either side, eased from the animation toward that point;
/// elsewhere `None` (leave the animation alone).
pub fn plant_targets(positions: &[Vec3], contacts: &[bool], blend: usize) -> Vec<Option<Vec3>> {
    let mut out: Vec<Option<Vec3>> = vec![None; positions.len()];
    let mut weight = vec![0.0f32; positions.len()];
    for (start, end) in runs(contacts) {
        let held = positions[start..end].iter().copied().sum::<Vec3>() / (end - start) as f32;
        let first = start.saturating_sub(blend);
        let last = (end + blend).min(positions.len());
        for i in first..last {
            let w = if i < start {
                (i + 1 - first) as f32 / (start - first + 1) as f32
            } else if i >= end {
                (last - i) as f32 / (last - end + 1) as f32
            } else {
                1.0
            };
            let w = w * w * (3.0 - 2.0 * w);
            // Where two contacts' blends overlap, the stronger one wins.
            if w > weight[i] {
                weight[i] = w;
                out[i] = Some(positions[i].lerp(held, w));
            }
        }
    }
    out
}

/// The knee's bend axis in its own frame, relative to its rest rotation: the angle-weighted mean
/// of the rotation axes of `rest⁻¹ · local` over the frames at `times`, signed so that the
/// animation's bends are positive.
pub fn estimate_knee_axis(
    skeleton: &Skeleton,
    clip: &Clip,
    knee: usize,
    times: &[f32],
) -> Result<Vec3> {
    if knee >= skeleton.len() {
        return Err(Error::invalid(
            "knee axis",
            format!("joint {knee} is out of range"),
        ));
    }
    let rest = skeleton.rest_pose()[knee].rotation;
    let mut pose = skeleton.rest_pose().to_vec();
    let mut cache = SamplingCache::new(clip);
    let mut sum = Vec3::ZERO;
    for &t in times {
        clip.sample(t, &mut cache, &mut pose)?;
        let mut d = rest.conjugate() * pose[knee].rotation;
        if d.w < 0.0 {
            d = -d;
        }
        // The scaled axis, aligned with the running sum (bends in one direction dominate a walk).
        let v = d.to_scaled_axis();
        sum += if v.dot(sum) < 0.0 { -v } else { v };
    }
    sum.try_normalize()
        .ok_or_else(|| Error::invalid("knee axis", "the knee never bends in this clip"))
}

/// A leg for two-bone IK: hip (thigh root), knee, ankle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Leg {
    /// The hip joint.
    pub hip: usize,
    /// The knee joint.
    pub knee: usize,
    /// The ankle joint.
    pub ankle: usize,
}

/// Holds feet on their targets with two-bone IK; owns one chain per leg and a model-space buffer.
#[derive(Clone, Debug)]
pub struct FootPlanter {
    legs: Vec<(Leg, Chain)>,
    model: Vec<Affine3A>,
    /// Soft reach start for the knee (see [`TwoBoneSettings::soft_start`]).
    pub soft_start: f32,
}

impl FootPlanter {
    /// A planter for `legs` of `skeleton`; errors when a leg's joints are not a chain.
    pub fn new(skeleton: &Skeleton, legs: &[Leg]) -> Result<FootPlanter> {
        let mut out = Vec::with_capacity(legs.len());
        for &leg in legs {
            let chain = Chain::new(skeleton, leg.hip, leg.ankle)?;
            if chain.joints() != [leg.hip, leg.knee, leg.ankle] {
                return Err(Error::invalid(
                    "foot planting leg",
                    format!(
                        "'{}' is not the joint between '{}' and '{}'",
                        skeleton.name(leg.knee),
                        skeleton.name(leg.hip),
                        skeleton.name(leg.ankle)
                    ),
                ));
            }
            out.push((leg, chain));
        }
        Ok(FootPlanter {
            legs: out,
            model: vec![Affine3A::IDENTITY; skeleton.len()],
            soft_start: 0.98,
        })
    }

    /// Makes leg `leg`'s knee a hinge about `axis` (knee frame, relative to its rest rotation,
    /// which must be the straight leg) bending from 0 to `max_flexion`: the knee then bends only
    /// forward and never hyperextends. [`estimate_knee_axis`] finds the axis from a clip.
    pub fn set_knee_hinge(&mut self, leg: usize, axis: Vec3, max_flexion: f32) -> Result<()> {
        let (_, chain) = self
            .legs
            .get_mut(leg)
            .ok_or_else(|| Error::invalid("foot planting", format!("no leg {leg}")))?;
        chain.set_limit(1, Some(Limit::hinge(axis, 0.0, max_flexion)?))
    }

    /// Moves each leg with a target onto it (`targets[i]` for leg `i`), keeping the knee's bend
    /// plane (the animated knee is the pole) and the ankle's model-space rotation.
    pub fn apply(
        &mut self,
        skeleton: &Skeleton,
        pose: &mut [Transform],
        targets: &[Option<Vec3>],
    ) -> Result<()> {
        if targets.len() != self.legs.len() {
            return Err(Error::invalid(
                "foot planting targets",
                format!("{} targets for {} legs", targets.len(), self.legs.len()),
            ));
        }
        for ((leg, chain), target) in self.legs.iter_mut().zip(targets) {
            let Some(t) = *target else { continue };
            local_to_model(skeleton, pose, &mut self.model)?;
            let knee = Vec3::from(self.model[leg.knee].translation);
            let (_, ankle_rot, _) = self.model[leg.ankle].to_scale_rotation_translation();
            let settings = Settings {
                two_bone: TwoBoneSettings {
                    pole: Some(knee),
                    soft_start: self.soft_start,
                    weight: 1.0,
                },
                ..Settings::default()
            };
            let target = Target {
                position: t,
                orientation: Some(ankle_rot.normalize()),
            };
            solve(chain, skeleton, pose, &target, Solver::TwoBone, &settings)?;
        }
        Ok(())
    }
}
