//! The chains and targets the tests, benchmarks, CLI plot and the ikpy comparison share, so that
//! every figure is about the same problem: an 8-hinge chain and a two-bone chain, 2 m long,
//! straight along +Y at rest, with targets made by forward kinematics of seeded random joint
//! angles inside the limits (so they are reachable).

use glam::{Affine3A, Quat, Vec3};

use crate::error::Result;
use crate::ik::{Chain, Limit};
use crate::math::Transform;
use crate::pose::local_to_model;
use crate::rng::Rng;
use crate::skeleton::{JointDef, Skeleton};

/// A skeleton `j0 … j{n-1}, tip`, bones of `bone` metres along +Y, and its chain `j0 → tip`.
pub fn straight_chain(joints: usize, bone: f32) -> Result<(Skeleton, Chain)> {
    let mut defs = vec![JointDef {
        name: "j0".into(),
        parent: None,
        rest: Transform::IDENTITY,
    }];
    for i in 1..=joints {
        let name = if i == joints {
            "tip".to_string()
        } else {
            format!("j{i}")
        };
        defs.push(JointDef {
            name,
            parent: Some(i - 1),
            rest: Transform::from_translation(Vec3::Y * bone),
        });
    }
    let skeleton = Skeleton::new(defs)?;
    let chain = Chain::new(&skeleton, 0, joints)?;
    Ok((skeleton, chain))
}

/// Hinge axis of joint `i` of [`hinge_chain`]: z, x, z, x, …
pub fn hinge_axis(i: usize) -> Vec3 {
    if i.is_multiple_of(2) {
        Vec3::Z
    } else {
        Vec3::X
    }
}

/// Hinge range of [`hinge_chain`]'s joints: ±100°.
pub const HINGE_RANGE: f32 = 1.745;

/// 8 hinges (axes alternating z and x, ±100°) and a tip, 0.25 m bones.
pub fn hinge_chain() -> Result<(Skeleton, Chain)> {
    let (s, mut c) = straight_chain(8, 0.25)?;
    for i in 0..8 {
        c.set_limit(
            i,
            Some(Limit::hinge(hinge_axis(i), -HINGE_RANGE, HINGE_RANGE)?),
        )?;
    }
    Ok((s, c))
}

/// Joint angles and end positions of `count` random poses of [`hinge_chain`] (angles uniform in
/// the hinge range).
pub fn hinge_targets(count: usize, seed: u64) -> Result<(Vec<[f32; 8]>, Vec<Vec3>)> {
    let (s, c) = hinge_chain()?;
    let mut rng = Rng(seed);
    let mut angles = Vec::with_capacity(count);
    let mut targets = Vec::with_capacity(count);
    let mut model = vec![Affine3A::IDENTITY; s.len()];
    for _ in 0..count {
        let a: [f32; 8] = std::array::from_fn(|_| rng.range(-HINGE_RANGE, HINGE_RANGE));
        let mut pose = s.rest_pose().to_vec();
        for (i, &x) in a.iter().enumerate() {
            pose[c.joints()[i]].rotation = Quat::from_axis_angle(hinge_axis(i), x);
        }
        local_to_model(&s, &pose, &mut model)?;
        angles.push(a);
        targets.push(Vec3::from(model[s.len() - 1].translation));
    }
    Ok((angles, targets))
}

/// Targets for a two-bone chain `straight_chain(2, 1.0)`: random directions, distances between
/// 0.2 m and the 2 m reach.
pub fn two_bone_targets(count: usize, seed: u64) -> Vec<Vec3> {
    let mut rng = Rng(seed);
    (0..count)
        .map(|_| {
            let d = Vec3::new(
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
            );
            d.normalize_or(Vec3::X) * rng.range(0.2, 1.95)
        })
        .collect()
}
