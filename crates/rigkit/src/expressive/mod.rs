//! Expressive animation: the animator's principles as operators on clips and poses.
//!
//! - [`retime`]: timing and spacing (retime a key range with an easing, slow-in/slow-out, holds).
//! - [`cartoon_filter`]: anticipation and follow-through by the cartoon animation filter
//!   (Wang, Drucker, Agrawala & Cohen 2006), `x* = x − (x ⊗ LoG_σ)·A`.
//! - [`squash_stretch`]: volume-preserving scale from motion, on joints and on skinned meshes.
//! - [`spring_chain`]: damped springs per joint (jiggle bones), exact integration, capsules.
//! - [`exaggerate`]: scale each joint's deviation from a smoothed clip.
//! - [`arcs`]: joint trajectories, their curvature, and a smoothing that pulls them onto arcs.
//! - [`principles`]: the operators above as one pipeline with an amount each (the viewer's
//!   sliders).
//! - [`line_of_action`]: pose a chain so that its projection follows a 2D curve (Guay, Cani &
//!   Ronfard 2013).
//!
//! Operators that work frame by frame read a clip as [`Frames`] (local poses on a regular grid)
//! and write a baked clip of the same duration.

pub mod arcs;
pub mod cartoon_filter;
pub mod exaggerate;
pub mod line_of_action;
pub mod principles;
pub mod retime;
pub mod spring_chain;
pub mod squash_stretch;

use glam::{Affine3A, Quat, Vec3};

use crate::anim::{bake, Clip, SamplingCache};
use crate::error::{Error, Result};
use crate::math::Transform;
use crate::pose::local_to_model;
use crate::skeleton::Skeleton;

/// A clip sampled on a regular grid: `count` local poses of `joint_count` joints, frame-major,
/// `frame_time` seconds apart, the first at `start`.
#[derive(Clone, Debug, PartialEq)]
pub struct Frames {
    /// Joints per pose.
    pub joint_count: usize,
    /// Seconds between two poses.
    pub frame_time: f32,
    /// Time of the first pose, seconds.
    pub start: f32,
    /// Local poses, `joint_count` per frame, frame after frame.
    pub poses: Vec<Transform>,
}

impl Frames {
    /// Samples `clip` over `skeleton`'s rest pose at about `fps` frames per second, with the
    /// last frame exactly on the clip's end (so the duration is kept).
    pub fn from_clip(skeleton: &Skeleton, clip: &Clip, fps: f32) -> Result<Frames> {
        if !(fps.is_finite() && fps > 0.0) {
            return Err(Error::invalid(
                "frames",
                format!("rate {fps} is not positive"),
            ));
        }
        let n = ((clip.duration() * fps).round() as usize).max(1);
        let frame_time = if clip.duration() > 0.0 {
            clip.duration() / n as f32
        } else {
            1.0 / fps
        };
        let j = skeleton.len();
        let mut poses = Vec::with_capacity((n + 1) * j);
        let mut pose = skeleton.rest_pose().to_vec();
        let mut cache = SamplingCache::new(clip);
        for k in 0..=n {
            let t = if k == n {
                clip.end()
            } else {
                clip.start() + k as f32 * frame_time
            };
            clip.sample(t, &mut cache, &mut pose)?;
            poses.extend_from_slice(&pose);
        }
        Ok(Frames {
            joint_count: j,
            frame_time,
            start: clip.start(),
            poses,
        })
    }

    /// Number of frames.
    pub fn len(&self) -> usize {
        self.poses.len().checked_div(self.joint_count).unwrap_or(0)
    }

    /// True without frames.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The local pose of frame `k`.
    pub fn pose(&self, k: usize) -> &[Transform] {
        &self.poses[k * self.joint_count..(k + 1) * self.joint_count]
    }

    /// The local pose of frame `k`, to edit.
    pub fn pose_mut(&mut self, k: usize) -> &mut [Transform] {
        &mut self.poses[k * self.joint_count..(k + 1) * self.joint_count]
    }

    /// Joint `joint`'s local transform at every frame.
    pub fn column(&self, joint: usize) -> Vec<Transform> {
        self.poses
            .iter()
            .skip(joint)
            .step_by(self.joint_count)
            .copied()
            .collect()
    }

    /// Writes joint `joint`'s local transform at every frame.
    pub fn set_column(&mut self, joint: usize, values: &[Transform]) {
        let j = self.joint_count;
        for (k, v) in values.iter().enumerate() {
            self.poses[k * j + joint] = *v;
        }
    }

    /// Model-space transforms of every joint at every frame (frame-major).
    pub fn model(&self, skeleton: &Skeleton) -> Result<Vec<Affine3A>> {
        let j = self.joint_count;
        let mut out = vec![Affine3A::IDENTITY; self.poses.len()];
        for k in 0..self.len() {
            local_to_model(skeleton, self.pose(k), &mut out[k * j..(k + 1) * j])?;
        }
        Ok(out)
    }

    /// The frames as a clip named `name` with linear tracks on every joint, starting at `start`.
    pub fn to_clip(&self, name: &str) -> Result<Clip> {
        let baked = bake(name, self.frame_time, self.joint_count, &self.poses)?;
        if self.start == 0.0 {
            return Ok(baked);
        }
        retime::shift(&baked, self.start)
    }
}

/// The rotation vector (log map) of `q` relative to `mean`: `log(mean⁻¹ q)`, on the hemisphere
/// of `mean`.
pub fn log_around(mean: Quat, q: Quat) -> Vec3 {
    let mut d = mean.conjugate() * q;
    if d.w < 0.0 {
        d = -d;
    }
    d.to_scaled_axis()
}

/// The inverse of [`log_around`]: `mean · exp(v)`.
pub fn exp_around(mean: Quat, v: Vec3) -> Quat {
    (mean * Quat::from_scaled_axis(v)).normalize()
}

/// The mean rotation of `qs` (the normalised sum on one hemisphere, refined by two steps of the
/// log-map average), identity for none.
pub fn mean_rotation(qs: &[Quat]) -> Quat {
    let Some(&first) = qs.first() else {
        return Quat::IDENTITY;
    };
    let mut sum = glam::Vec4::ZERO;
    for &q in qs {
        let v = glam::Vec4::from(q);
        sum += if v.dot(glam::Vec4::from(first)) < 0.0 {
            -v
        } else {
            v
        };
    }
    let mut mean = Quat::from_vec4(sum).normalize();
    if !mean.is_finite() {
        mean = first;
    }
    for _ in 0..2 {
        let avg = qs.iter().map(|&q| log_around(mean, q)).sum::<Vec3>() / qs.len() as f32;
        mean = exp_around(mean, avg);
    }
    mean
}
