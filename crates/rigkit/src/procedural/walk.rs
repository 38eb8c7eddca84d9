//! A procedural walk cycle for the humanoid, keyed like a captured clip so that it exercises the
//! same sampling path as loaded animation.

use std::f32::consts::TAU;

use glam::{Quat, Vec3};

use crate::anim::{Clip, Interpolation, Track};
use crate::error::Result;
use crate::skeleton::Skeleton;

/// One loop of a walk: `period` seconds, `keys_per_second` keys, forward speed `speed` m/s along +Z.
///
/// Legs swing about X in antiphase, knees bend during the swing phase, arms counter-swing, the
/// hips bob twice per cycle and the spine counter-rotates. The first and last keys are equal
/// (but for the root's forward travel) so the clip loops.
pub fn walk_cycle(
    skeleton: &Skeleton,
    period: f32,
    keys_per_second: f32,
    speed: f32,
) -> Result<Clip> {
    let keys = ((period * keys_per_second).round() as usize).max(2);
    let times: Vec<f32> = (0..=keys)
        .map(|k| period * k as f32 / keys as f32)
        .collect();
    let phase = |t: f32| TAU * t / period;
    let mut rotations = Vec::new();
    let mut rotate = |name: &str, f: &dyn Fn(f32) -> Quat| -> Result<()> {
        if let Some(j) = skeleton.find(name) {
            let values = times.iter().map(|&t| f(phase(t))).collect();
            rotations.push(Track::new(
                j as u32,
                Interpolation::Linear,
                times.clone(),
                values,
            )?);
        }
        Ok(())
    };
    for (side, offset) in [("l", 0.0f32), ("r", std::f32::consts::PI)] {
        rotate(&format!("thigh.{side}"), &move |p| {
            Quat::from_rotation_x(-0.45 * (p + offset).sin())
        })?;
        // Knee: bent through the swing (when the thigh moves forward), nearly straight in stance.
        rotate(&format!("shin.{side}"), &move |p| {
            Quat::from_rotation_x(0.1 + 0.6 * (0.5 + 0.5 * (p + offset + 1.2).sin()).powi(2))
        })?;
        rotate(&format!("foot.{side}"), &move |p| {
            Quat::from_rotation_x(-0.2 * (p + offset).cos())
        })?;
        rotate(&format!("upper_arm.{side}"), &move |p| {
            let out = if side == "l" { 0.12 } else { -0.12 };
            Quat::from_rotation_z(out) * Quat::from_rotation_x(0.35 * (p + offset).sin())
        })?;
        rotate(&format!("forearm.{side}"), &move |p| {
            Quat::from_rotation_x(-0.35 - 0.15 * (p + offset).sin())
        })?;
    }
    rotate("spine", &|p| Quat::from_rotation_y(0.12 * p.sin()))?;
    rotate("chest", &|p| Quat::from_rotation_y(-0.2 * p.sin()))?;
    let mut translations = Vec::new();
    if let Some(root) = skeleton
        .parents()
        .iter()
        .position(|&p| p == Skeleton::NO_PARENT)
    {
        let rest = skeleton.rest_pose()[root].translation;
        let values = times
            .iter()
            .map(|&t| rest + Vec3::new(0.0, -0.03 + 0.025 * (2.0 * phase(t)).cos(), speed * t))
            .collect();
        translations.push(Track::new(
            root as u32,
            Interpolation::Linear,
            times.clone(),
            values,
        )?);
    }
    Clip::new("walk", skeleton.len(), translations, rotations, Vec::new())
}
