//! Baking: poses sampled on a regular grid become a clip (linear tracks on every joint), so that
//! a blend, crossfade or layered result can be saved like any other clip.

use crate::anim::{Clip, Interpolation, Track};
use crate::error::{Error, Result};
use crate::math::Transform;

/// A clip from `frames` (frame-major, `joint_count` transforms each) at `frame_time` seconds apart,
/// starting at 0. Every joint gets translation, rotation and scale tracks.
pub fn bake(name: &str, frame_time: f32, joint_count: usize, frames: &[Transform]) -> Result<Clip> {
    if joint_count == 0 || frames.is_empty() || !frames.len().is_multiple_of(joint_count) {
        return Err(Error::invalid(
            format!("baked clip '{name}'"),
            format!(
                "{} transforms are not whole frames of {joint_count} joints",
                frames.len()
            ),
        ));
    }
    if !(frame_time.is_finite() && frame_time > 0.0) {
        return Err(Error::invalid(
            format!("baked clip '{name}'"),
            format!("frame time {frame_time} is not positive"),
        ));
    }
    let n = frames.len() / joint_count;
    let times: Vec<f32> = (0..n).map(|k| k as f32 * frame_time).collect();
    let column = |j: usize| frames.iter().skip(j).step_by(joint_count);
    let mut translations = Vec::with_capacity(joint_count);
    let mut rotations = Vec::with_capacity(joint_count);
    let mut scales = Vec::with_capacity(joint_count);
    for j in 0..joint_count {
        let joint = j as u32;
        translations.push(Track::new(
            joint,
            Interpolation::Linear,
            times.clone(),
            column(j).map(|t| t.translation).collect(),
        )?);
        rotations.push(Track::new(
            joint,
            Interpolation::Linear,
            times.clone(),
            column(j).map(|t| t.rotation).collect(),
        )?);
        scales.push(Track::new(
            joint,
            Interpolation::Linear,
            times.clone(),
            column(j).map(|t| t.scale).collect(),
        )?);
    }
    Clip::new(name, joint_count, translations, rotations, scales)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{Quat, Vec3};

    #[test]
    fn baked_clip_replays_its_frames() {
        let frames: Vec<Transform> = (0..6)
            .map(|i| {
                Transform::from_translation_rotation(
                    Vec3::splat(i as f32),
                    Quat::from_rotation_y(0.1 * i as f32),
                )
            })
            .collect();
        let clip = bake("b", 0.5, 2, &frames).unwrap();
        assert_eq!(clip.duration(), 1.0);
        let pose = clip.sample_pose(&[Transform::IDENTITY; 2], 1.0).unwrap();
        assert_eq!(pose, frames[4..6]);
        assert!(bake("b", 0.5, 4, &frames).is_err());
    }
}
