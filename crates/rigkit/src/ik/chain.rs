//! A joint chain pulled out of a skeleton's local pose: the working state every solver shares.
//!
//! Solvers work in the space of the root's parent ("base space"), on the chain's local rotations,
//! with forward kinematics over the chain only. [`Chain::load`] reads a pose, [`Chain::store`]
//! writes the solved local rotations back; translations and scales are never changed. Buffers are
//! sized once in [`Chain::new`], so solving allocates nothing.

use glam::{Quat, Vec3};

use crate::error::{check_len, Error, Result};
use crate::ik::jacobian;
use crate::ik::limits::{twist_angle, wrap_angle, Limit};
use crate::ik::Target;
use crate::math::Transform;
use crate::skeleton::Skeleton;

/// The joints from a root down to an end joint, their limits and the solver scratch.
#[derive(Clone, Debug)]
pub struct Chain {
    /// Skeleton joints, root first, end last.
    pub(crate) joints: Vec<usize>,
    /// The root's ancestors, top first (for the base transform).
    ancestors: Vec<usize>,
    pub(crate) limits: Vec<Option<Limit>>,
    /// Rest local rotations: limits are relative to these.
    pub(crate) rest: Vec<Quat>,
    /// Position of joint `i` in the frame of joint `i - 1` (base frame for the root), scaled.
    pub(crate) offset: Vec<Vec3>,
    /// Local rotations being solved.
    pub(crate) local: Vec<Quat>,
    /// Base-space rotations and positions, valid after [`Chain::fk`].
    pub(crate) rot: Vec<Quat>,
    pub(crate) pos: Vec<Vec3>,
    /// Base space relative to model space: `model = base_rot · (base_scale · p) + base_pos`.
    base_rot: Quat,
    base_pos: Vec3,
    pub(crate) base_scale: f32,
    /// Sum of bone lengths (base space), kept by [`Chain::load`] (NaN before the first load).
    reach: f32,
    /// Solver scratch: FABRIK's backward positions and frames, a saved copy of `local`, Jacobians.
    pub(crate) points: Vec<Vec3>,
    pub(crate) saved: Vec<Quat>,
    pub(crate) jacobian: jacobian::Scratch,
}

impl Chain {
    /// The chain from `root` down to `end` (skeleton joint indices), without limits.
    pub fn new(skeleton: &Skeleton, root: usize, end: usize) -> Result<Chain> {
        let n = skeleton.len();
        if root >= n || end >= n {
            return Err(Error::invalid(
                "ik chain",
                format!("joint {root} or {end} is out of range ({n} joints)"),
            ));
        }
        let joints = skeleton.chain(root, end).ok_or_else(|| {
            Error::invalid(
                "ik chain",
                format!(
                    "end joint '{}' is not below root joint '{}'",
                    skeleton.name(end),
                    skeleton.name(root)
                ),
            )
        })?;
        if joints.len() < 2 {
            return Err(Error::invalid(
                "ik chain",
                "needs at least two joints (root and end differ)",
            ));
        }
        let mut ancestors = Vec::new();
        let mut j = root;
        while let Some(p) = skeleton.parent(j) {
            ancestors.push(p);
            j = p;
        }
        ancestors.reverse();
        let len = joints.len();
        let rest = joints
            .iter()
            .map(|&j| skeleton.rest_pose()[j].rotation)
            .collect();
        Ok(Chain {
            joints,
            ancestors,
            limits: vec![None; len],
            rest,
            offset: vec![Vec3::ZERO; len],
            local: vec![Quat::IDENTITY; len],
            rot: vec![Quat::IDENTITY; len],
            pos: vec![Vec3::ZERO; len],
            base_rot: Quat::IDENTITY,
            base_pos: Vec3::ZERO,
            base_scale: 1.0,
            reach: f32::NAN,
            points: vec![Vec3::ZERO; len],
            saved: vec![Quat::IDENTITY; len],
            jacobian: jacobian::Scratch::new(len),
        })
    }

    /// The chain between two joints given by name or index.
    pub fn between(skeleton: &Skeleton, root: &str, end: &str) -> Result<Chain> {
        Chain::new(skeleton, skeleton.resolve(root)?, skeleton.resolve(end)?)
    }

    /// Skeleton joints of the chain, root first.
    pub fn joints(&self) -> &[usize] {
        &self.joints
    }

    /// Joints in the chain.
    pub fn len(&self) -> usize {
        self.joints.len()
    }

    /// Whether the chain has no joints.
    pub fn is_empty(&self) -> bool {
        self.joints.is_empty()
    }

    /// Sets the limit of the `i`-th chain joint (0 = root). The end joint's limit matters only
    /// for orientation targets.
    pub fn set_limit(&mut self, i: usize, limit: Option<Limit>) -> Result<()> {
        let len = self.len();
        let slot = self.limits.get_mut(i).ok_or_else(|| {
            Error::invalid(
                "ik limit",
                format!("chain joint {i} is out of range ({len} joints)"),
            )
        })?;
        *slot = limit;
        Ok(())
    }

    /// The limit of each joint of the chain, root first.
    pub fn limits(&self) -> &[Option<Limit>] {
        &self.limits
    }

    /// Reads the chain's local rotations and bone offsets from `pose`, and the base transform
    /// from the root's ancestors.
    pub fn load(&mut self, skeleton: &Skeleton, pose: &[Transform]) -> Result<()> {
        self.load_base(skeleton, pose)?;
        let mut scale = Vec3::ONE;
        let mut moved = false;
        for (i, &j) in self.joints.iter().enumerate() {
            let t = &pose[j];
            if !t.is_finite() {
                self.reach = f32::NAN;
                return Err(not_finite(skeleton, j));
            }
            let offset = scale * t.translation;
            moved |= offset != self.offset[i];
            self.offset[i] = offset;
            scale *= t.scale;
            self.local[i] = unit(t.rotation);
        }
        // Bone lengths change only with the pose's translations (rarely animated).
        if moved || self.reach.is_nan() {
            self.reach = self.offset[1..].iter().map(|o| o.length()).sum();
        }
        self.fk();
        Ok(())
    }

    /// Checks `pose` against the chain and reads the base transform from the root's ancestors
    /// (their forward kinematics, once).
    pub(crate) fn load_base(&mut self, skeleton: &Skeleton, pose: &[Transform]) -> Result<()> {
        check_len("ik pose", pose.len(), skeleton.len())?;
        if self
            .joints
            .iter()
            .chain(&self.ancestors)
            .any(|&j| j >= skeleton.len())
        {
            return Err(Error::invalid(
                "ik chain",
                "was built for a larger skeleton than this one",
            ));
        }
        let (scale, rot, pos) = match self.ancestors.split_first() {
            None => (Vec3::ONE, Quat::IDENTITY, Vec3::ZERO),
            Some((&first, rest)) => {
                let mut base = pose[first].to_affine();
                for &a in rest {
                    base *= pose[a].to_affine();
                }
                let (s, r, t) = base.to_scale_rotation_translation();
                (s, r.normalize(), t)
            }
        };
        self.base_scale = if scale == Vec3::ONE {
            1.0
        } else {
            (scale.x.abs() * scale.y.abs() * scale.z.abs()).cbrt()
        };
        if !(self.base_scale > 0.0 && self.base_scale.is_finite()) {
            return Err(Error::invalid(
                "ik chain",
                "the root's parent has zero or non-finite scale",
            ));
        }
        self.base_rot = rot;
        self.base_pos = pos;
        Ok(())
    }

    /// Writes the local rotations back into `pose`.
    pub fn store(&self, pose: &mut [Transform]) {
        for (&j, &q) in self.joints.iter().zip(&self.local) {
            pose[j].rotation = q;
        }
    }

    /// Forward kinematics over the whole chain.
    pub(crate) fn fk(&mut self) {
        self.fk_from(0);
    }

    /// Forward kinematics from chain joint `i` down (joints above are up to date).
    pub(crate) fn fk_from(&mut self, i: usize) {
        self.fk_range(i, self.len());
    }

    /// Forward kinematics of chain joints `i..end` (joints above `i` are up to date).
    pub(crate) fn fk_range(&mut self, i: usize, end: usize) {
        for k in i..end {
            if k == 0 {
                self.rot[0] = self.local[0];
                self.pos[0] = self.offset[0];
            } else {
                // Renormalised: a quaternion off unit length by δ scales the bones it rotates
                // by 2δ, which left CCD and FABRIK a 1e-6 m floor without it.
                self.rot[k] = (self.rot[k - 1] * self.local[k]).normalize();
                self.pos[k] = self.pos[k - 1] + self.rot[k - 1] * self.offset[k];
            }
        }
    }

    /// Base-space rotation of the parent of chain joint `i`.
    pub(crate) fn parent_rot(&self, i: usize) -> Quat {
        if i == 0 {
            Quat::IDENTITY
        } else {
            self.rot[i - 1]
        }
    }

    /// Sum of bone lengths: the chain's reach in base space.
    pub(crate) fn reach(&self) -> f32 {
        self.reach
    }

    pub(crate) fn end(&self) -> Vec3 {
        self.pos[self.len() - 1]
    }

    /// A model-space target in base space.
    pub(crate) fn to_base(&self, target: &Target) -> (Vec3, Option<Quat>) {
        let p = self.point_to_base(target.position);
        (
            p,
            target
                .orientation
                .map(|q| (self.base_rot.conjugate() * q).normalize()),
        )
    }

    /// A model-space point in base space.
    pub(crate) fn point_to_base(&self, p: Vec3) -> Vec3 {
        self.base_rot.conjugate() * (p - self.base_pos) / self.base_scale
    }

    /// Model-space position of chain joint `i` (after forward kinematics).
    pub fn model_position(&self, i: usize) -> Vec3 {
        self.base_rot * (self.pos[i] * self.base_scale) + self.base_pos
    }

    /// Rotates chain joint `i` by the base-space rotation `delta` (pre-multiplied on its base-space
    /// rotation), then applies its limit; returns whether the limit stopped it. Descendants
    /// need [`Chain::fk_from`] afterwards.
    pub(crate) fn rotate_world(&mut self, i: usize, delta: Quat) -> bool {
        let p = self.parent_rot(i);
        self.local[i] = (p.conjugate() * delta * p * self.local[i]).normalize();
        self.apply_limit(i)
    }

    /// Sets chain joint `i`'s base-space rotation (subject to its limit).
    pub(crate) fn set_world_rotation(&mut self, i: usize, world: Quat) {
        self.local[i] = (self.parent_rot(i).conjugate() * world).normalize();
        self.apply_limit(i);
    }

    /// Projects chain joint `i`'s local rotation onto its limit; returns whether it moved.
    pub(crate) fn apply_limit(&mut self, i: usize) -> bool {
        let clamped = self.limited(i, self.local[i]);
        let moved = clamped.dot(self.local[i]).abs() < 1.0 - 1e-9;
        self.local[i] = clamped;
        moved
    }

    /// `local` projected onto chain joint `i`'s limit.
    pub(crate) fn limited(&self, i: usize, local: Quat) -> Quat {
        match &self.limits[i] {
            Some(limit) => {
                (self.rest[i] * limit.clamp(self.rest[i].conjugate() * local)).normalize()
            }
            None => local,
        }
    }

    /// Base-space hinge axis of chain joint `i`, if its limit is a hinge.
    pub(crate) fn hinge_axis(&self, i: usize) -> Option<Vec3> {
        match self.limits[i] {
            Some(Limit::Hinge { axis, .. }) => Some(self.parent_rot(i) * self.rest[i] * axis),
            _ => None,
        }
    }

    /// Rotates chain joint `i` so that the point `from` (base space, moving with the joint)
    /// turns toward `to`, about the joint's hinge axis when it has one.
    pub(crate) fn turn_toward(&mut self, i: usize, from: Vec3, to: Vec3) {
        let p = self.pos[i];
        let (a, b) = (from - p, to - p);
        match self.hinge_axis(i) {
            Some(axis) => {
                let (a, b) = (a - axis * a.dot(axis), b - axis * b.dot(axis));
                if a.length_squared() < 1e-14 || b.length_squared() < 1e-14 {
                    return;
                }
                // Half-way quaternion (1 + â·b̂, â × b̂): the turn about the axis without trigonometry.
                let (a, b) = (a.normalize(), b.normalize());
                let (c, s) = (1.0 + a.dot(b), a.cross(b).dot(axis));
                if c < 1e-6 {
                    self.turn_hinge(i, std::f32::consts::PI.copysign(s));
                } else if let Some(Limit::Hinge { axis, .. }) = self.limits[i] {
                    let v = axis * s;
                    let turn = Quat::from_xyzw(v.x, v.y, v.z, c).normalize();
                    self.local[i] = (self.local[i] * turn).normalize();
                    self.apply_limit(i);
                }
            }
            None => {
                let (Some(a), Some(b)) = (a.try_normalize(), b.try_normalize()) else {
                    return;
                };
                self.rotate_world(i, arc(a, b));
            }
        }
    }

    /// Turns hinge joint `i` by `angle` about its axis, within its range; returns whether the
    /// range stopped it. (`local = rest · R(axis, θ)`, so turning is `local · R(axis, angle)`.)
    pub(crate) fn turn_hinge(&mut self, i: usize, angle: f32) -> bool {
        let Some(Limit::Hinge { axis, min, max }) = self.limits[i] else {
            return self.apply_limit(i);
        };
        // Turning adds to the twist angle about the axis (the swing off it is what the limit
        // drops), so clamp the sum and build the rotation once: one atan2 and one sin/cos.
        let rest = self.rest[i];
        let want = wrap_angle(twist_angle(rest.conjugate() * self.local[i], axis) + angle);
        let got = want.clamp(min, max);
        self.local[i] = (rest * Quat::from_axis_angle(axis, got)).normalize();
        got != want
    }

    /// Whether chain joint `i` is a hinge.
    pub(crate) fn is_hinge(&self, i: usize) -> bool {
        matches!(self.limits[i], Some(Limit::Hinge { .. }))
    }
}

/// A pose rotation as a unit quaternion: most poses hold unit quaternions already, so only
/// those that are not are normalised.
pub(crate) fn unit(q: Quat) -> Quat {
    if (q.length_squared() - 1.0).abs() < 1e-6 {
        q
    } else {
        q.normalize()
    }
}

/// The error for a pose joint whose transform is not finite.
pub(crate) fn not_finite(skeleton: &Skeleton, joint: usize) -> Error {
    Error::invalid(
        format!("ik pose joint '{}'", skeleton.name(joint)),
        "transform is not finite",
    )
}

/// The shortest rotation taking unit `a` to unit `b`: the half-way quaternion `(a × b, 1 + a·b)`
/// normalised. Not glam's `from_rotation_arc`, which returns the identity below 1.4e-3 rad and so
/// stalls CCD and leaves stretched chains that far off their target.
pub(crate) fn arc(a: Vec3, b: Vec3) -> Quat {
    let w = 1.0 + a.dot(b);
    if w < 1e-6 {
        return Quat::from_rotation_arc(a, b);
    }
    let c = a.cross(b);
    Quat::from_xyzw(c.x, c.y, c.z, w).normalize()
}
