//! Aim (look-at): turn one joint so that a local axis points at a target, another local axis
//! leans toward a model-space up vector, with an extra twist about the aim line and a weight.
//! Heads, eyes, turrets, spot lights.

use glam::{Affine3A, Mat3, Quat, Vec3};

use crate::error::{check_len, Error, Result};
use crate::ik::chain::arc;
use crate::ik::limits::Limit;
use crate::math::Transform;
use crate::skeleton::Skeleton;

/// Aim settings (axes in the joint's own frame, `up` in model space).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AimSettings {
    /// The joint axis to point at the target.
    pub forward: Vec3,
    /// The joint axis to keep toward `up`.
    pub local_up: Vec3,
    /// Model-space up direction.
    pub up: Vec3,
    /// Extra rotation about the aim line after aligning (radians).
    pub twist: f32,
    /// 0 keeps the input rotation, 1 aims fully.
    pub weight: f32,
}

impl Default for AimSettings {
    fn default() -> Self {
        AimSettings {
            forward: Vec3::Z,
            local_up: Vec3::Y,
            up: Vec3::Y,
            twist: 0.0,
            weight: 1.0,
        }
    }
}

/// Aims `joint` of `pose` at the model-space `target`; `limit` (relative to the rest rotation)
/// is applied to the result. Returns the final angle between the forward axis and the target
/// direction.
pub fn aim(
    skeleton: &Skeleton,
    pose: &mut [Transform],
    joint: usize,
    target: Vec3,
    settings: &AimSettings,
    limit: Option<&Limit>,
) -> Result<f32> {
    check_len("aim pose", pose.len(), skeleton.len())?;
    if joint >= skeleton.len() {
        return Err(Error::invalid(
            "aim",
            format!("joint {joint} is out of range"),
        ));
    }
    let s = settings;
    let (Some(f), Some(lu), Some(up)) = (
        s.forward.try_normalize(),
        s.local_up.try_normalize(),
        s.up.try_normalize(),
    ) else {
        return Err(Error::invalid(
            "aim",
            "forward, local up and up axes need non-zero length",
        ));
    };
    if !(target.is_finite() && s.twist.is_finite() && s.weight.is_finite()) {
        return Err(Error::invalid(
            "aim",
            "target, twist or weight is not finite",
        ));
    }
    // Parent model rotation and the joint's model position.
    let mut parent = Affine3A::IDENTITY;
    let mut j = joint;
    let mut ancestors = Vec::new();
    while let Some(p) = skeleton.parent(j) {
        ancestors.push(p);
        j = p;
    }
    for &a in ancestors.iter().rev() {
        parent *= pose[a].to_affine();
    }
    let (_, parent_rot, _) = parent.to_scale_rotation_translation();
    let origin = parent.transform_point3(pose[joint].translation);
    let Some(d) = (target - origin).try_normalize() else {
        return Ok(0.0);
    };
    let world = parent_rot * pose[joint].rotation;

    // Frames (forward, up', side) in the joint and in the model; the rotation maps one onto the other.
    let frame = |f: Vec3, u: Vec3| -> Option<Mat3> {
        let u = (u - f * u.dot(f)).try_normalize()?;
        Some(Mat3::from_cols(f, u, f.cross(u)))
    };
    let aimed = match (frame(f, lu), frame(d, up)) {
        (Some(local), Some(model)) => Quat::from_mat3(&(model * local.transpose())),
        // Up parallel to the aim line or to forward: turn by the shortest arc instead.
        _ => arc((world * f).normalize(), d) * world,
    };
    let aimed = (Quat::from_axis_angle(d, s.twist) * aimed).normalize();
    let mut local = (parent_rot.conjugate() * aimed).normalize();
    local = pose[joint].rotation.slerp(local, s.weight.clamp(0.0, 1.0));
    if let Some(l) = limit {
        let rest = skeleton.rest_pose()[joint].rotation;
        local = (rest * l.clamp(rest.conjugate() * local)).normalize();
    }
    pose[joint].rotation = local;
    let now = (parent_rot * local * f).normalize();
    Ok(now.dot(d).clamp(-1.0, 1.0).acos())
}
