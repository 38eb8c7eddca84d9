//! Joint servos: proportional-derivative (PD) and stable PD (Tan, Liu & Turk, "Stable
//! Proportional-Derivative Controllers", IEEE CG&A 2011) torques that turn each body towards a
//! target rotation relative to its parent, with a torque limit.
//!
//! Torques are computed into a caller-owned buffer (one world-frame torque per joint) and applied
//! separately, so a controller can replace some of them first (SIMBICON's stance hip takes minus
//! the torso's and swing hip's torques).

use glam::{Quat, Vec3};

use crate::description::RagdollDesc;
use crate::ragdoll::Ragdoll;

/// Which servo law.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ServoLaw {
    /// τ = kp · e − kd · ω (explicit: stiff gains need a short step).
    Pd,
    /// Stable PD (Tan et al.): the spring acts on the state at the end of the step. With
    /// [`Servos::drive`] it is rapier's implicit joint motor, solved with the constraints; the
    /// explicit estimate of [`Servos::torques`] is the per-joint form τ = (kp (e − Δt ω) − kd ω) /
    /// (1 + Δt kd / I), I the joint's effective inertia.
    StablePd,
}

/// Gains and torque limit of one joint.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Gains {
    /// Stiffness, N m / rad.
    pub kp: f32,
    /// Damping, N m s / rad.
    pub kd: f32,
    /// Largest torque magnitude, N m.
    pub max_torque: f32,
    /// Effective inertia about the joint, kg m² (what stable PD divides by).
    pub inertia: f32,
}

/// Servo gains for every joint of a ragdoll.
#[derive(Clone, Debug)]
pub struct Servos {
    /// The servo law of every joint.
    pub law: ServoLaw,
    /// One per joint of the description.
    pub gains: Vec<Gains>,
}

impl Servos {
    /// Gains from each joint's effective inertia `I` (the bodies below it about its anchor, at
    /// rest): kp = I ω², kd = 2 ζ I ω for a natural frequency `hz` and damping ratio `zeta`; the
    /// torque limit is `max_torque_per_kg` times the mass below the joint.
    pub fn from_frequency(
        desc: &RagdollDesc,
        law: ServoLaw,
        hz: f32,
        zeta: f32,
        max_torque_per_kg: f32,
    ) -> Servos {
        let w = 2.0 * std::f32::consts::PI * hz;
        let inertia = effective_inertia(desc);
        let below = subtree_mass(desc);
        let gains = desc
            .joints
            .iter()
            .enumerate()
            .map(|(k, j)| Gains {
                kp: inertia[k] * w * w,
                kd: 2.0 * zeta * inertia[k] * w,
                max_torque: max_torque_per_kg * below[j.body],
                inertia: inertia[k],
            })
            .collect();
        Servos { law, gains }
    }

    /// World torque of every joint towards `targets` (the child's rotation relative to its joint
    /// frame, identity = rest), into `out`. The torque acts on the child; minus it on the parent.
    pub fn torques(&self, ragdoll: &Ragdoll, targets: &[Quat], out: &mut [Vec3]) {
        self.torques_tracking(ragdoll, targets, None, out)
    }

    /// As [`Servos::torques`], the damping acting on the relative angular velocity minus the
    /// target's (`velocities`: relative to the parent, in the target's frame, rad/s).
    pub fn torques_tracking(
        &self,
        ragdoll: &Ragdoll,
        targets: &[Quat],
        velocities: Option<&[Vec3]>,
        out: &mut [Vec3],
    ) {
        let desc = ragdoll.desc();
        let dt = ragdoll.settings().dt;
        for (k, j) in desc.joints.iter().enumerate() {
            let (pr, _) = ragdoll.body_frame(j.parent);
            let (cr, _) = ragdoll.body_frame(j.body);
            let (_, wp) = ragdoll.body_velocity(j.parent);
            let (_, wc) = ragdoll.body_velocity(j.body);
            let frame = pr * j.frame().0;
            let g = self.gains[k];
            let error = rotation_error(frame, cr, targets[k]);
            let want = velocities.map_or(Vec3::ZERO, |v| frame * targets[k] * v[k]);
            let omega = wc - wp - want;
            let tau = match self.law {
                ServoLaw::Pd => g.kp * error - g.kd * omega,
                ServoLaw::StablePd => {
                    (g.kp * (error - dt * omega) - g.kd * omega)
                        / (1.0 + dt * g.kd / g.inertia.max(1e-9))
                }
            };
            out[k] = if j.kind == crate::description::JointKind::Fixed {
                Vec3::ZERO
            } else {
                tau.clamp_length_max(g.max_torque)
            };
        }
    }
}

impl Servos {
    /// Sets the servos for this step with targets at rest (no target velocity); see
    /// [`Servos::drive_tracking`].
    pub fn drive(&self, ragdoll: &mut Ragdoll, targets: &[Quat], scratch: &mut [Vec3]) {
        self.drive_tracking(ragdoll, targets, None, scratch);
    }

    /// Sets the servos for this step: for [`ServoLaw::StablePd`], implicit spring-dampers
    /// measured from each target ([`Ragdoll::set_servo`]: the torque is solved with the step, so
    /// it is stable at any gain, the aim of Tan et al.'s stable PD); for [`ServoLaw::Pd`],
    /// explicit torques computed by [`Servos::torques_tracking`] into `scratch` and applied.
    /// `velocities` (one per joint: the target's angular velocity relative to the parent, in
    /// the target's frame, rad/s) turn the damping into tracking of the target's velocity.
    pub fn drive_tracking(
        &self,
        ragdoll: &mut Ragdoll,
        targets: &[Quat],
        velocities: Option<&[Vec3]>,
        scratch: &mut [Vec3],
    ) {
        match self.law {
            ServoLaw::StablePd => {
                for (k, g) in self.gains.iter().enumerate() {
                    let v = velocities.map_or(Vec3::ZERO, |v| v[k]);
                    ragdoll.set_servo(k, targets[k], v, g.kp, g.kd, g.max_torque);
                }
            }
            ServoLaw::Pd => {
                self.torques_tracking(ragdoll, targets, velocities, scratch);
                apply_torques(ragdoll, scratch);
            }
        }
    }

    /// Turns every motor off (a limp ragdoll).
    pub fn release(ragdoll: &mut Ragdoll) {
        for k in 0..ragdoll.desc().joints.len() {
            ragdoll.release_motor(k);
        }
    }
}

/// World-frame rotation vector turning the child from its rotation `child` to its target: the
/// target orientation is `frame × target`, the error the log map of `frame × target × child⁻¹`
/// (axis × angle, the shortest arc).
pub fn rotation_error(frame: Quat, child: Quat, target: Quat) -> Vec3 {
    log_map(frame * target * child.inverse())
}

/// Rotation vector (axis × angle, angle in [0, π]) of a rotation: the shortest arc, accurate for
/// small angles (2 atan2(|v|, w), not an arc cosine of w).
pub fn log_map(q: Quat) -> Vec3 {
    let mut q = q.normalize();
    if q.w < 0.0 {
        q = -q;
    }
    let v = Vec3::new(q.x, q.y, q.z);
    let s = v.length();
    if !(s.is_finite() && q.w.is_finite()) {
        return Vec3::ZERO;
    }
    if s < 1e-12 {
        return 2.0 * v;
    }
    v * (2.0 * s.atan2(q.w) / s)
}

/// Applies joint torques: `torques[k]` on joint k's child and its opposite on the parent.
pub fn apply_torques(ragdoll: &mut Ragdoll, torques: &[Vec3]) {
    let pairs: Vec<(usize, usize)> = ragdoll
        .desc()
        .joints
        .iter()
        .map(|j| (j.parent, j.body))
        .collect();
    for (k, (p, c)) in pairs.into_iter().enumerate() {
        ragdoll.add_torque(c, torques[k]);
        ragdoll.add_torque(p, -torques[k]);
    }
}

/// Mass of each body and everything below it.
pub fn subtree_mass(desc: &RagdollDesc) -> Vec<f32> {
    let mut m: Vec<f32> = desc.bodies.iter().map(|b| b.mass).collect();
    for i in (1..desc.bodies.len()).rev() {
        if let Some(p) = desc.bodies[i].parent {
            m[p] += m[i];
        }
    }
    m
}

/// Per joint: inertia of the bodies below it about its anchor, at rest (largest principal
/// moment of each shape plus m d², the parallel-axis term), in the rest frames of the description.
pub fn effective_inertia(desc: &RagdollDesc) -> Vec<f32> {
    // Rest positions of body origins and centres in the root body's frame.
    let n = desc.bodies.len();
    let mut frame = vec![(Quat::IDENTITY, Vec3::ZERO); n];
    for i in 1..n {
        let Some(k) = desc.joint_of(i) else { continue };
        let j = &desc.joints[k];
        let (pr, pt) = frame[j.parent];
        let (fr, ft) = j.frame();
        frame[i] = ((pr * fr).normalize(), pt + pr * ft);
    }
    let centre: Vec<Vec3> = (0..n)
        .map(|i| frame[i].1 + frame[i].0 * desc.bodies[i].center())
        .collect();
    desc.joints
        .iter()
        .map(|j| {
            let anchor = frame[j.body].1;
            let mut sum = 0.0;
            let mut stack = vec![j.body];
            while let Some(b) = stack.pop() {
                let body = &desc.bodies[b];
                let big = body.inertia.iter().cloned().fold(0.0f32, f32::max);
                sum += big + body.mass * (centre[b] - anchor).length_squared();
                for (c, cb) in desc.bodies.iter().enumerate() {
                    if cb.parent == Some(b) {
                        stack.push(c);
                    }
                }
            }
            sum
        })
        .collect()
}
