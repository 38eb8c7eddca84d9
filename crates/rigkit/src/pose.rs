//! Forward kinematics: local joint transforms to model space, one linear pass over the joints.

use glam::Affine3A;

use crate::error::{check_len, Result};
use crate::math::Transform;
use crate::skeleton::Skeleton;

/// Computes model-space matrices from local transforms: `model[i] = model[parent(i)] * local[i]`.
///
/// Matrices rather than TRS, because a non-uniformly scaled parent shears its children, which
/// glTF allows and TRS cannot hold. Roots are relative to the model origin.
pub fn local_to_model(
    skeleton: &Skeleton,
    local: &[Transform],
    model: &mut [Affine3A],
) -> Result<()> {
    check_len("local pose", local.len(), skeleton.len())?;
    check_len("model pose", model.len(), skeleton.len())?;
    fk(skeleton, local, model);
    Ok(())
}

/// [`local_to_model`]'s pass, for `local` and `model` of the skeleton's length.
#[inline(always)]
fn fk(skeleton: &Skeleton, local: &[Transform], model: &mut [Affine3A]) {
    for (i, (&parent, l)) in skeleton.parents().iter().zip(local).enumerate() {
        let m = l.to_affine();
        model[i] = if parent == Skeleton::NO_PARENT {
            m
        } else {
            model[parent as usize] * m
        };
    }
}

/// Model-space matrices of the rest pose.
pub fn rest_model_pose(skeleton: &Skeleton) -> Vec<Affine3A> {
    let mut model = vec![Affine3A::IDENTITY; skeleton.len()];
    fk(skeleton, skeleton.rest_pose(), &mut model);
    model
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::skeleton::JointDef;
    use glam::{Quat, Vec3};

    #[test]
    fn chain_positions_match_the_closed_form() {
        // Three unit bones along x, each joint bent 90° about z: positions (0,0), (1,0), (1,1), (0,1).
        let bend = Quat::from_rotation_z(std::f32::consts::FRAC_PI_2);
        let joint = |name: &str, parent: Option<usize>, t: Vec3| JointDef {
            name: name.into(),
            parent,
            rest: Transform::from_translation_rotation(t, bend),
        };
        let s = Skeleton::new(vec![
            JointDef {
                name: "root".into(),
                parent: None,
                rest: Transform::from_rotation(Quat::IDENTITY),
            },
            joint("a", Some(0), Vec3::X),
            joint("b", Some(1), Vec3::X),
            joint("c", Some(2), Vec3::X),
        ])
        .unwrap();
        let model = rest_model_pose(&s);
        let expect = [
            Vec3::ZERO,
            Vec3::X,
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
        ];
        for (m, e) in model.iter().zip(expect) {
            assert!(
                Vec3::from(m.translation).abs_diff_eq(e, 1e-6),
                "{m:?} vs {e}"
            );
        }
        assert!(local_to_model(&s, &[Transform::IDENTITY], &mut [Affine3A::IDENTITY; 4]).is_err());
    }
}
