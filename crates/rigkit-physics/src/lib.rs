//! Physics-based characters on rapier3d: a ragdoll fitted to any rigkit skeleton, PD and stable-PD
//! joint servos, pushes, and an active ragdoll that falls when pushed and blends back to its clip.
//!
//! The flow: [`fit::fit`] an [`description::RagdollDesc`] to an asset (or load one edited by hand),
//! build a [`ragdoll::Ragdoll`], set its pose from a local pose, step, and write the simulated pose
//! back with [`ragdoll::Ragdoll::write_pose`] so skinning and export work unchanged. Conventions
//! are rigkit's: f32, right-handed, Y up, metres, seconds, kilograms.

#![warn(missing_docs)]

pub mod cma_es;
pub mod convert;
pub mod description;
pub mod drop_test;
pub mod fit;
pub mod mjcf;
pub mod optimise;
pub mod push;
pub mod ragdoll;
pub mod servo;
pub mod simbicon;
pub mod track;

pub use description::{BodyDesc, JointDesc, JointKind, RagdollDesc, Shape};
pub use fit::{fit, FitOptions};
pub use ragdoll::{Ragdoll, SimSettings};

use glam::Quat;

/// Angles of a joint, radians about the X, Y and Z axes of its frame on the parent: `2 atan2(q_i,
/// q_w)` of the relative rotation `q` = (parent rotation × `frame`)⁻¹ × child rotation, taken in the
/// hemisphere `q_w ≥ 0`. This is the measure rapier's joint limits use, so limits and reports agree.
pub fn joint_angles(frame: Quat, parent: Quat, child: Quat) -> [f32; 3] {
    let mut q = ((parent * frame).inverse() * child).normalize();
    if q.w < 0.0 {
        q = -q;
    }
    [
        2.0 * q.x.atan2(q.w),
        2.0 * q.y.atan2(q.w),
        2.0 * q.z.atan2(q.w),
    ]
}
