//! Checks that a retargeting result is what was asked for: both skeletons are bipeds, and the
//! first frame stands upright on the ground.

use glam::Vec3;

use super::{roles, Rig, Role};
use crate::anim::Clip;
use crate::error::Result;
use crate::io::Asset;
use crate::pose::{local_to_model, rest_model_pose};

/// What a skeleton lacks to be retargeted as a biped: roles not found among its deforming
/// joints, and a spine that does not go up from the hips at rest (a quadruped's).
pub fn missing_biped_parts(rig: &Rig) -> Vec<String> {
    let r = roles(rig.skeleton, &rig.candidates);
    let mut missing: Vec<String> = Role::BIPED
        .iter()
        .filter(|role| !r.contains_key(role))
        .map(|role| role.name())
        .collect();
    let rest = rest_model_pose(rig.skeleton);
    let p = |role: Role| r.get(&role).map(|&j| Vec3::from(rest[j].translation));
    if let (Some(h), Some(top)) = (p(Role::Hips), p(Role::Head).or(p(Role::Chest))) {
        let up = (top - h).normalize_or_zero();
        let angle = up.angle_between(Vec3::Y).to_degrees();
        if angle > 45.0 {
            missing.push(format!(
                "an upright spine (hips to head is {angle:.0}° from up at rest)"
            ));
        }
    }
    missing
}

/// How high the feet are off the ground on the first frame of `clip`: the lower ankle (foot
/// joint) there, minus the lower one when standing ([`Rig::standing`]). `None` when the
/// skeleton has no feet.
pub fn foot_clearance(asset: &Asset, clip: &Clip) -> Result<Option<f32>> {
    foot_clearance_of(&Rig::of_asset(asset)?, clip)
}

/// [`foot_clearance`] on a rig already built (building one samples a skeleton-only file's
/// whole first clip, or skins the rest pose).
pub fn foot_clearance_of(rig: &Rig, clip: &Clip) -> Result<Option<f32>> {
    let sk = rig.skeleton;
    let r = roles(sk, &rig.candidates);
    let feet: Vec<usize> = [super::Side::Left, super::Side::Right]
        .iter()
        .filter_map(|&s| r.get(&Role::Foot(s)).copied())
        .collect();
    if feet.is_empty() {
        return Ok(None);
    }
    let pose = clip.sample_pose(sk.rest_pose(), clip.start())?;
    let mut world = vec![glam::Affine3A::IDENTITY; sk.len()];
    local_to_model(sk, &pose, &mut world)?;
    let now = feet
        .iter()
        .map(|&j| world[j].translation.y)
        .fold(f32::INFINITY, f32::min);
    let standing = feet
        .iter()
        .map(|&j| rig.standing[j])
        .fold(f32::INFINITY, f32::min);
    Ok(Some(now - standing))
}

/// The first frame of `clip` on `character` stands upright: head above hips, hips above both
/// feet, and the feet as far off the ground as `expected` says (the source's
/// [`foot_clearance`], scaled) within 2% of the height. Returns what is wrong, empty when it
/// stands.
pub fn upright(character: &Asset, clip: &Clip, expected: Option<f32>) -> Result<Vec<String>> {
    upright_of(&Rig::of_asset(character)?, clip, expected)
}

/// [`upright`] on the character's rig already built.
pub fn upright_of(rig: &Rig, clip: &Clip, expected: Option<f32>) -> Result<Vec<String>> {
    let sk = rig.skeleton;
    let r = roles(sk, &rig.candidates);
    let height = rig.height();
    let pose = clip.sample_pose(sk.rest_pose(), clip.start())?;
    let mut world = vec![glam::Affine3A::IDENTITY; sk.len()];
    local_to_model(sk, &pose, &mut world)?;
    let y = |role: Role| r.get(&role).map(|&j| world[j].translation.y);
    let mut wrong = Vec::new();
    let at = clip.start();
    if let (Some(head), Some(hips)) = (y(Role::Head), y(Role::Hips)) {
        if head <= hips {
            wrong.push(format!(
                "at {at:.3} s the head ({head:.3}) is not above the hips ({hips:.3})"
            ));
        }
        for s in [super::Side::Left, super::Side::Right] {
            if let Some(foot) = y(Role::Foot(s)) {
                if hips <= foot {
                    wrong.push(format!(
                        "at {at:.3} s the hips ({hips:.3}) are not above the {} ({foot:.3})",
                        Role::Foot(s).name()
                    ));
                }
            }
        }
    }
    if let (Some(want), Some(got)) = (expected, foot_clearance_of(rig, clip)?) {
        if (got - want).abs() > 0.02 * height {
            wrong.push(format!(
                "at {at:.3} s the feet are {got:.3} off the ground where the source's are {want:.3} (scaled): more than 2% of the height {height:.3} apart"
            ));
        }
    }
    Ok(wrong)
}
