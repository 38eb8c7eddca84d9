//! Spring chains ("jiggle bones"): secondary motion and follow-through for tails, ears,
//! antennas, hair and cloth strips.
//!
//! Each joint below the chain's root carries a point mass that follows its animated position
//! through a damped spring (natural frequency `f` Hz, damping ratio `ζ`) under gravity. Between
//! two frames the animated target is taken to move at constant velocity, and the spring's
//! equation relative to it, `ÿ + 2ζωẏ + ω²y = g`, is integrated in closed form
//! ([`damped_step`]), so the result is stable at any frame rate and does not depend on it
//! except through the target's sampling. After each step the points keep their bone lengths
//! (projected root to tip), are pushed out of [`Capsule`]s, and the chain's local rotations are
//! turned so that each bone points at its simulated child.

use glam::{Affine3A, Quat, Vec3};

use crate::error::{Error, Result};
use crate::expressive::Frames;
use crate::math::Transform;
use crate::pose::local_to_model;
use crate::skeleton::Skeleton;

/// A damped spring: natural frequency in hertz and damping ratio (1 = critical).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spring {
    /// Natural frequency, Hz.
    pub frequency: f32,
    /// Damping ratio (1: critical).
    pub damping_ratio: f32,
}

impl Spring {
    /// Checks `frequency > 0` and `damping_ratio ≥ 0`.
    pub fn validate(&self) -> Result<()> {
        if !(self.frequency.is_finite()
            && self.frequency > 0.0
            && self.damping_ratio.is_finite()
            && self.damping_ratio >= 0.0)
        {
            return Err(Error::invalid(
                "spring",
                format!(
                    "frequency {} must be positive and damping ratio {} not negative",
                    self.frequency, self.damping_ratio
                ),
            ));
        }
        Ok(())
    }
}

/// One exact step of `ÿ + 2ζωẏ + ω²y = 0` over `h` seconds, in f64: under-, critically and
/// over-damped cases in closed form.
pub fn damped_step(y: f64, v: f64, omega: f64, zeta: f64, h: f64) -> (f64, f64) {
    if (zeta - 1.0).abs() < 1e-6 {
        // y = (c1 + c2 t) e^{-ωt}
        let (c1, c2) = (y, v + omega * y);
        let e = (-omega * h).exp();
        let yh = (c1 + c2 * h) * e;
        let vh = (c2 - omega * (c1 + c2 * h)) * e;
        (yh, vh)
    } else if zeta < 1.0 {
        let wd = omega * (1.0 - zeta * zeta).sqrt();
        let a = zeta * omega;
        let e = (-a * h).exp();
        let (s, c) = (wd * h).sin_cos();
        let c2 = (v + a * y) / wd;
        let yh = e * (y * c + c2 * s);
        let vh = e * ((-a) * (y * c + c2 * s) + (-y * wd * s + c2 * wd * c));
        (yh, vh)
    } else {
        let r = omega * (zeta * zeta - 1.0).sqrt();
        let (l1, l2) = (-zeta * omega + r, -zeta * omega - r);
        // y = A e^{l1 t} + B e^{l2 t}
        let b = (v - l1 * y) / (l2 - l1);
        let a = y - b;
        let (e1, e2) = ((l1 * h).exp(), (l2 * h).exp());
        (a * e1 + b * e2, a * l1 * e1 + b * l2 * e2)
    }
}

/// A capsule the chain's points stay out of: the segment `a`–`b` (model space) and a radius.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Capsule {
    /// One end of the axis, model space.
    pub a: Vec3,
    /// The other end of the axis, model space.
    pub b: Vec3,
    /// Radius, model units.
    pub radius: f32,
}

impl Capsule {
    /// `p` moved onto the capsule's surface if it is inside, else `p`.
    pub fn push_out(&self, p: Vec3) -> Vec3 {
        let ab = self.b - self.a;
        let t = if ab.length_squared() > 0.0 {
            ((p - self.a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let c = self.a + ab * t;
        let d = p - c;
        let len = d.length();
        if len >= self.radius {
            p
        } else if len > 1e-12 {
            c + d * (self.radius / len)
        } else {
            c + Vec3::Y * self.radius
        }
    }
}

/// The simulated chain: joints root to end, the spring, gravity, colliders and the points' state.
#[derive(Clone, Debug)]
pub struct SpringChain {
    joints: Vec<usize>,
    /// Offset of the virtual tip past the end joint, in the end joint's frame.
    tip: Vec3,
    /// The spring of every joint of the chain.
    pub spring: Spring,
    /// Acceleration of gravity, model units per second² (e.g. `(0, -9.81, 0)` in metres).
    pub gravity: Vec3,
    /// Capsules the chain is kept out of.
    pub capsules: Vec<Capsule>,
    /// Simulated points (joints 1..n and the tip) and velocities; empty before the first step.
    points: Vec<Vec3>,
    velocities: Vec<Vec3>,
    targets: Vec<Vec3>,
    model: Vec<Affine3A>,
}

impl SpringChain {
    /// The chain from `root` (animated, not simulated) down to `end`; a virtual tip continues
    /// the last bone past `end` by the end joint's own offset.
    pub fn new(
        skeleton: &Skeleton,
        root: usize,
        end: usize,
        spring: Spring,
    ) -> Result<SpringChain> {
        spring.validate()?;
        let joints = skeleton.chain(root, end).ok_or_else(|| {
            Error::invalid(
                "spring chain",
                format!(
                    "'{}' is not below '{}'",
                    skeleton.name(end),
                    skeleton.name(root)
                ),
            )
        })?;
        let rest = skeleton.rest_pose();
        let tip = Some(rest[end].translation)
            .filter(|t| t.length() > 0.0)
            .unwrap_or(Vec3::Y);
        Ok(SpringChain {
            joints,
            tip,
            spring,
            gravity: Vec3::ZERO,
            capsules: Vec::new(),
            points: Vec::new(),
            velocities: Vec::new(),
            targets: Vec::new(),
            model: vec![Affine3A::IDENTITY; skeleton.len()],
        })
    }

    /// The chain's joints, root first.
    pub fn joints(&self) -> &[usize] {
        &self.joints
    }

    /// Simulated positions of joints 1..n and the tip (model space), after a step.
    pub fn points(&self) -> &[Vec3] {
        &self.points
    }

    /// Forgets the state: the next step starts at rest on the animation.
    pub fn reset(&mut self) {
        self.points.clear();
    }

    fn animated_points(&self, out: &mut Vec<Vec3>) {
        out.clear();
        for &j in &self.joints {
            out.push(Vec3::from(self.model[j].translation));
        }
        let end = self.joints[self.joints.len() - 1];
        out.push(self.model[end].transform_point3(self.tip));
    }

    /// Advances `dt` seconds toward the animated `pose` (local), then writes the chain's
    /// simulated rotations into `pose`. The first step (or after [`SpringChain::reset`]) starts
    /// at rest on the animation.
    pub fn step(&mut self, skeleton: &Skeleton, pose: &mut [Transform], dt: f32) -> Result<()> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(Error::invalid(
                "spring chain",
                format!("time step {dt} is not positive"),
            ));
        }
        local_to_model(skeleton, pose, &mut self.model)?;
        let mut target = Vec::new();
        self.animated_points(&mut target);
        if self.points.is_empty() {
            self.points = target.clone();
            self.velocities = vec![Vec3::ZERO; target.len()];
            self.targets = target;
            return Ok(());
        }
        let omega = 2.0 * std::f64::consts::PI * self.spring.frequency as f64;
        let zeta = self.spring.damping_ratio as f64;
        let h = dt as f64;
        let sag = self.gravity.as_dvec3() / (omega * omega);
        for (i, &goal) in target.iter().enumerate().skip(1) {
            let vt = (goal - self.targets[i]).as_dvec3() / h;
            let y = self.points[i].as_dvec3() - self.targets[i].as_dvec3() - sag;
            let v = self.velocities[i].as_dvec3() - vt;
            let mut ny = glam::DVec3::ZERO;
            let mut nv = glam::DVec3::ZERO;
            for c in 0..3 {
                let (a, b) = damped_step(y[c], v[c], omega, zeta, h);
                ny[c] = a;
                nv[c] = b;
            }
            self.points[i] = (goal.as_dvec3() + ny + sag).as_vec3();
            self.velocities[i] = (nv + vt).as_vec3();
        }
        // Bone lengths and colliders, root to tip.
        self.points[0] = target[0];
        for i in 1..target.len() {
            let len = (target[i] - target[i - 1]).length();
            let mut p = self.points[i];
            for c in &self.capsules {
                p = c.push_out(p);
            }
            let d = (p - self.points[i - 1])
                .try_normalize()
                .unwrap_or_else(|| (target[i] - target[i - 1]).normalize_or_zero());
            p = self.points[i - 1] + d * len;
            // The velocity loses its part along the bone (relative to the parent point).
            let rel = self.velocities[i] - self.velocities[i - 1];
            self.velocities[i] -= d * rel.dot(d);
            self.points[i] = p;
        }
        self.targets = target;
        // Turn each chain joint so that its bone points at the simulated child.
        for i in 0..self.joints.len() {
            let j = self.joints[i];
            local_to_model(skeleton, pose, &mut self.model)?;
            let here = Vec3::from(self.model[j].translation);
            let child = if i + 1 < self.joints.len() {
                Vec3::from(self.model[self.joints[i + 1]].translation)
            } else {
                self.model[j].transform_point3(self.tip)
            };
            let (Some(from), Some(to)) = (
                (child - here).try_normalize(),
                (self.points[i + 1] - here).try_normalize(),
            ) else {
                continue;
            };
            let delta = Quat::from_rotation_arc(from, to);
            let parent_rot = match skeleton.parent(j) {
                Some(p) => self.model[p].to_scale_rotation_translation().1.normalize(),
                None => Quat::IDENTITY,
            };
            let local = pose[j].rotation;
            pose[j].rotation = (parent_rot.conjugate() * delta * parent_rot * local).normalize();
        }
        Ok(())
    }
}

/// Runs `chain` over every frame of `frames` (from rest on the first frame), in place.
pub fn apply(frames: &mut Frames, skeleton: &Skeleton, chain: &mut SpringChain) -> Result<()> {
    chain.reset();
    let dt = frames.frame_time;
    for k in 0..frames.len() {
        chain.step(skeleton, frames.pose_mut(k), dt)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_step_composes() {
        // Two half steps equal one full step (the flow property of the exact solution).
        for zeta in [0.0, 0.2, 1.0, 2.5] {
            let (a, b) = damped_step(1.0, -0.3, 7.0, zeta, 0.1);
            let (c, d) = damped_step(1.0, -0.3, 7.0, zeta, 0.05);
            let (e, f) = damped_step(c, d, 7.0, zeta, 0.05);
            assert!(
                (a - e).abs() < 1e-12 && (b - f).abs() < 1e-12,
                "zeta {zeta}"
            );
        }
    }

    #[test]
    fn capsule_pushes_out() {
        let c = Capsule {
            a: Vec3::ZERO,
            b: Vec3::X,
            radius: 0.5,
        };
        let p = c.push_out(Vec3::new(0.5, 0.1, 0.0));
        assert!((p - Vec3::new(0.5, 0.5, 0.0)).length() < 1e-6);
        assert_eq!(
            c.push_out(Vec3::new(0.5, 2.0, 0.0)),
            Vec3::new(0.5, 2.0, 0.0)
        );
    }
}
