//! Inertialization (Bollo, GDC 2016; Holden's formulation): at a transition the difference
//! between the pose playing and the new one becomes an offset, added to the new pose and decayed
//! to zero by the exact critically damped spring of [`decay_spring_exact`], so that position and
//! velocity stay continuous and the output converges to the new animation.
//!
//! Joint 0 (the simulation bone) is inertialized in world space: the character's root (the
//! `base`) moves by the animation root's own frame-to-frame motion, so the new animation starts
//! where the character is and only its velocity differs at the transition; callers may move the
//! base (to pull the character toward a goal) without a jump. Other joints are inertialized in
//! local space.

use glam::{Quat, Vec3};

use crate::error::{check_len, Result};
use crate::math::Transform;
use crate::motion::spring::{
    decay_spring_exact, from_scaled_angle_axis, quat_abs, to_scaled_angle_axis,
};

/// Per-joint offsets of translation and rotation (as axis × angle) and their velocities.
#[derive(Clone, Debug)]
pub struct Inertializer {
    /// Seconds for the spring's characteristic halflife (Holden's `halflife_to_damping`).
    pub halflife: f32,
    offset_pos: Vec<Vec3>,
    offset_vel: Vec<Vec3>,
    offset_rot: Vec<Vec3>,
    offset_ang: Vec<Vec3>,
    /// The character's root in the world without its offset, and the animation root it
    /// corresponds to (the last input's joint 0, in the animation's own frame).
    base: Transform,
    last_input: Transform,
}

/// One pose and its velocities: local transforms, translation velocities and angular velocities.
/// Joint 0 is the root in its own (animation) frame.
#[derive(Clone, Copy, Debug)]
pub struct PoseState<'a> {
    /// Local pose of the frame.
    pub local: &'a [Transform],
    /// Translation velocity of each joint, units per second.
    pub velocity: &'a [Vec3],
    /// Angular velocity of each joint, axis × radians per second.
    pub angular: &'a [Vec3],
}

impl Inertializer {
    /// An inertializer for `joints` joints with no offset, the root frame at `root` (world).
    pub fn new(joints: usize, halflife: f32, root: Transform, animation_root: Transform) -> Self {
        Inertializer {
            halflife,
            offset_pos: vec![Vec3::ZERO; joints],
            offset_vel: vec![Vec3::ZERO; joints],
            offset_rot: vec![Vec3::ZERO; joints],
            offset_ang: vec![Vec3::ZERO; joints],
            base: root,
            last_input: animation_root,
        }
    }

    /// Maps an animation-frame root transform into the world by the base's alignment.
    pub fn root_to_world(&self, root: &Transform) -> Transform {
        let turn = self.base.rotation * self.last_input.rotation.inverse();
        Transform {
            translation: turn * (root.translation - self.last_input.translation)
                + self.base.translation,
            rotation: (turn * root.rotation).normalize(),
            scale: root.scale,
        }
    }

    /// The character's root without its offset (world).
    pub fn base(&self) -> Transform {
        self.base
    }

    /// Moves the character's root (without its offset) to `base`: a shift that later frames keep.
    pub fn set_base(&mut self, base: Transform) {
        self.base = base;
    }

    /// Starts a transition from `src` (the animation playing, before offsets) to `dst`.
    /// `out` holds the pose shown now (world root at joint 0), `out_root_velocity` and
    /// `out_root_angular` the world velocities of its root.
    pub fn transition(
        &mut self,
        src: &PoseState<'_>,
        dst: &PoseState<'_>,
        out: &[Transform],
        out_root_velocity: Vec3,
        out_root_angular: Vec3,
    ) -> Result<()> {
        let n = self.offset_pos.len();
        for (what, len) in [
            ("source pose", src.local.len()),
            ("source velocities", src.velocity.len()),
            ("source angular velocities", src.angular.len()),
            ("destination pose", dst.local.len()),
            ("destination velocities", dst.velocity.len()),
            ("destination angular velocities", dst.angular.len()),
            ("output pose", out.len()),
        ] {
            check_len(what, len, n)?;
        }
        // Root: the destination trajectory starts at the character's root.
        self.base = out[0];
        self.last_input = dst.local[0];
        let turn = self.base.rotation * self.last_input.rotation.inverse();
        let world_vel = turn * dst.velocity[0];
        let world_ang = turn * dst.angular[0];
        self.offset_pos[0] = Vec3::ZERO;
        self.offset_vel[0] = out_root_velocity - world_vel;
        self.offset_rot[0] = Vec3::ZERO;
        self.offset_ang[0] = out_root_angular - world_ang;
        for j in 1..n {
            let (s, d) = (&src.local[j], &dst.local[j]);
            self.offset_pos[j] = (s.translation + self.offset_pos[j]) - d.translation;
            self.offset_vel[j] = (src.velocity[j] + self.offset_vel[j]) - dst.velocity[j];
            let off = from_scaled_angle_axis(self.offset_rot[j]);
            self.offset_rot[j] =
                to_scaled_angle_axis(quat_abs(off * s.rotation * d.rotation.inverse()));
            self.offset_ang[j] = (src.angular[j] + self.offset_ang[j]) - dst.angular[j];
        }
        Ok(())
    }

    /// Decays the offsets over `dt` and writes `input` plus offsets into `out` (root in world).
    pub fn update(&mut self, input: &[Transform], dt: f32, out: &mut [Transform]) -> Result<()> {
        let n = self.offset_pos.len();
        check_len("input pose", input.len(), n)?;
        check_len("output pose", out.len(), n)?;
        for j in 0..n {
            decay_spring_exact(
                &mut self.offset_pos[j],
                &mut self.offset_vel[j],
                self.halflife,
                dt,
            );
            decay_spring_exact(
                &mut self.offset_rot[j],
                &mut self.offset_ang[j],
                self.halflife,
                dt,
            );
        }
        let root = self.root_to_world(&input[0]);
        self.base = root;
        self.last_input = input[0];
        out[0] = Transform {
            translation: root.translation + self.offset_pos[0],
            rotation: (from_scaled_angle_axis(self.offset_rot[0]) * root.rotation).normalize(),
            scale: root.scale,
        };
        for j in 1..n {
            out[j] = Transform {
                translation: input[j].translation + self.offset_pos[j],
                rotation: (from_scaled_angle_axis(self.offset_rot[j]) * input[j].rotation)
                    .normalize(),
                scale: input[j].scale,
            };
        }
        Ok(())
    }

    /// The current offset of joint `j`: translation and rotation (axis × angle).
    pub fn offset(&self, j: usize) -> (Vec3, Vec3) {
        (self.offset_pos[j], self.offset_rot[j])
    }

    /// The current offset velocities of joint `j`.
    pub fn offset_velocity(&self, j: usize) -> (Vec3, Vec3) {
        (self.offset_vel[j], self.offset_ang[j])
    }
}

/// Rotation of an axis × angle offset (re-exported for callers that apply offsets themselves).
pub fn offset_rotation(v: Vec3) -> Quat {
    from_scaled_angle_axis(v)
}
