//! Joint limits, expressed on the rotation of a joint relative to its rest (bind) local rotation,
//! `delta = rest⁻¹ · local`, so that a rig's rest pose is always inside its limits' frame.
//!
//! Every solver calls [`Limit::clamp`] after it moves a joint: clamping projects onto the allowed
//! set, so a solved pose never violates a limit; [`Limit::violation`] measures by how much a
//! rotation is outside (0 inside), for tests and tools.

use glam::{EulerRot, Quat, Vec3};

use crate::error::{Error, Result};

/// Allowed rotations of one joint, relative to its rest local rotation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Limit {
    /// One degree of freedom: rotation about `axis` (unit, joint frame) by an angle in `[min, max]`.
    Hinge {
        /// Unit hinge axis, joint frame.
        axis: Vec3,
        /// Smallest angle, radians.
        min: f32,
        /// Largest angle, radians.
        max: f32,
    },
    /// Ball joint: the swing (rotation moving `twist_axis`) stays within a cone of half-angle `swing`,
    /// the twist about `twist_axis` within `[twist_min, twist_max]`; `delta = swing · twist`.
    SwingTwist {
        /// Unit twist axis, joint frame.
        twist_axis: Vec3,
        /// Largest swing angle, radians.
        swing: f32,
        /// Smallest twist angle, radians.
        twist_min: f32,
        /// Largest twist angle, radians.
        twist_max: f32,
    },
    /// Per-axis ranges of Tait–Bryan angles in `order` (glam's convention); the middle angle's
    /// range lies within `[-π/2, π/2]`, where the decomposition is unique.
    Euler {
        /// The order of the Tait–Bryan angles.
        order: EulerRot,
        /// Smallest angle per axis, radians.
        min: Vec3,
        /// Largest angle per axis, radians.
        max: Vec3,
    },
}

fn check_range(element: &str, min: f32, max: f32, bound: f32) -> Result<()> {
    if !(min.is_finite()
        && max.is_finite()
        && min <= max
        && min >= -bound - 1e-6
        && max <= bound + 1e-6)
    {
        return Err(Error::invalid(
            element,
            format!("range [{min}, {max}] is not an interval within ±{bound}"),
        ));
    }
    Ok(())
}

fn unit_axis(element: &str, axis: Vec3) -> Result<Vec3> {
    axis.try_normalize()
        .filter(|a| a.is_finite())
        .ok_or_else(|| Error::invalid(element, "axis has zero length"))
}

/// Signed angle in `(-π, π]` of the twist of `q` about the unit `axis` (swing–twist decomposition).
pub fn twist_angle(q: Quat, axis: Vec3) -> f32 {
    let v = Vec3::new(q.x, q.y, q.z);
    let angle = 2.0 * v.dot(axis).atan2(q.w);
    wrap_angle(angle)
}

/// `a` wrapped into `(-π, π]` (for `a` within `±3π`).
pub(crate) fn wrap_angle(a: f32) -> f32 {
    let pi = std::f32::consts::PI;
    if a > pi {
        a - 2.0 * pi
    } else if a <= -pi {
        a + 2.0 * pi
    } else {
        a
    }
}

/// Rotation angle of a unit quaternion in `[0, π]`.
pub fn rotation_angle(q: Quat) -> f32 {
    2.0 * Vec3::new(q.x, q.y, q.z).length().atan2(q.w.abs())
}

impl Limit {
    /// A hinge about `axis` with the angle in `[min, max]` (radians, within ±π).
    pub fn hinge(axis: Vec3, min: f32, max: f32) -> Result<Limit> {
        let axis = unit_axis("hinge limit", axis)?;
        check_range("hinge limit", min, max, std::f32::consts::PI)?;
        Ok(Limit::Hinge { axis, min, max })
    }

    /// A swing cone of half-angle `swing` (within `[0, π]`) around `twist_axis`, and a twist range.
    pub fn swing_twist(
        twist_axis: Vec3,
        swing: f32,
        twist_min: f32,
        twist_max: f32,
    ) -> Result<Limit> {
        let twist_axis = unit_axis("swing-twist limit", twist_axis)?;
        check_range("swing-twist limit swing", 0.0, swing, std::f32::consts::PI)?;
        check_range(
            "swing-twist limit twist",
            twist_min,
            twist_max,
            std::f32::consts::PI,
        )?;
        Ok(Limit::SwingTwist {
            twist_axis,
            swing,
            twist_min,
            twist_max,
        })
    }

    /// Per-axis Euler ranges for a Tait–Bryan `order` (`XYZ`, `ZYX`, ... intrinsic or extrinsic).
    pub fn euler(order: EulerRot, min: Vec3, max: Vec3) -> Result<Limit> {
        use EulerRot::*;
        if matches!(
            order,
            ZYZ | ZXZ | YXY | YZY | XYX | XZX | ZYZEx | ZXZEx | YXYEx | YZYEx | XYXEx | XZXEx
        ) {
            return Err(Error::invalid(
                "euler limit",
                "proper Euler orders (e.g. ZYZ) are not supported, use Tait-Bryan",
            ));
        }
        let pi = std::f32::consts::PI;
        check_range("euler limit first axis", min.x, max.x, pi)?;
        check_range("euler limit middle axis", min.y, max.y, pi / 2.0)?;
        check_range("euler limit last axis", min.z, max.z, pi)?;
        Ok(Limit::Euler { order, min, max })
    }

    /// The allowed rotation nearest to `delta` (exactly so for hinge angle and twist; the swing
    /// is shortened along its own great circle; Euler angles are clamped one by one).
    pub fn clamp(&self, delta: Quat) -> Quat {
        match *self {
            Limit::Hinge { axis, min, max } => {
                // The twist part is the answer when its angle is in range (no sin/cos then).
                let s = Vec3::new(delta.x, delta.y, delta.z).dot(axis);
                let (s, w) = if delta.w < 0.0 {
                    (-s, -delta.w)
                } else {
                    (s, delta.w)
                };
                let len = (s * s + w * w).sqrt();
                // |angle| = 2 atan(|s|/w) ≤ 2|s|/w: when that bound is already in range (most
                // moves of a solver), the atan2 is not needed.
                let bound = 2.0 * s.abs() / w;
                let inside = len > 1e-9
                    && ((-bound >= min && bound <= max) || {
                        let angle = 2.0 * s.atan2(w);
                        angle >= min && angle <= max
                    });
                if inside {
                    let v = axis * (s / len);
                    Quat::from_xyzw(v.x, v.y, v.z, w / len)
                } else {
                    Quat::from_axis_angle(axis, (2.0 * s.atan2(w)).clamp(min, max))
                }
            }
            Limit::SwingTwist {
                twist_axis,
                swing,
                twist_min,
                twist_max,
            } => {
                let (sw, tw) = swing_twist(delta, twist_axis);
                let twist = Quat::from_axis_angle(
                    twist_axis,
                    twist_angle(tw, twist_axis).clamp(twist_min, twist_max),
                );
                let angle = rotation_angle(sw);
                let sw = if angle > swing {
                    let (axis, _) = sw.to_axis_angle();
                    Quat::from_axis_angle(axis, swing)
                } else {
                    sw
                };
                (sw * twist).normalize()
            }
            Limit::Euler { order, min, max } => {
                let (a, b, c) = delta.to_euler(order);
                let v = Vec3::new(a, b, c).clamp(min, max);
                Quat::from_euler(order, v.x, v.y, v.z)
            }
        }
    }

    /// Radians by which `delta` lies outside the limit (0 inside), summed over the parts checked.
    pub fn violation(&self, delta: Quat) -> f32 {
        let outside = |v: f32, lo: f32, hi: f32| (lo - v).max(v - hi).max(0.0);
        match *self {
            Limit::Hinge { axis, min, max } => {
                let (sw, tw) = swing_twist(delta, axis);
                rotation_angle(sw) + outside(twist_angle(tw, axis), min, max)
            }
            Limit::SwingTwist {
                twist_axis,
                swing,
                twist_min,
                twist_max,
            } => {
                let (sw, tw) = swing_twist(delta, twist_axis);
                (rotation_angle(sw) - swing).max(0.0)
                    + outside(twist_angle(tw, twist_axis), twist_min, twist_max)
            }
            Limit::Euler { order, min, max } => {
                let (a, b, c) = delta.to_euler(order);
                outside(a, min.x, max.x) + outside(b, min.y, max.y) + outside(c, min.z, max.z)
            }
        }
    }
}

/// Splits `q` into `swing · twist`, the twist a rotation about the unit `axis`.
pub fn swing_twist(q: Quat, axis: Vec3) -> (Quat, Quat) {
    let v = Vec3::new(q.x, q.y, q.z);
    let p = axis * v.dot(axis);
    let twist = Quat::from_xyzw(p.x, p.y, p.z, q.w);
    let twist = if twist.length_squared() < 1e-12 {
        Quat::IDENTITY
    } else {
        twist.normalize()
    };
    ((q * twist.conjugate()).normalize(), twist)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rng(seed: &mut u64) -> f32 {
        *seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((*seed >> 40) as f32 / (1u64 << 24) as f32) * 2.0 - 1.0
    }

    #[test]
    fn clamped_rotations_are_inside_and_inside_rotations_are_kept() {
        let limits = [
            Limit::hinge(Vec3::Z, -0.5, 1.2).unwrap(),
            Limit::swing_twist(Vec3::Y, 0.7, -0.3, 0.4).unwrap(),
            Limit::euler(
                EulerRot::XYZ,
                Vec3::new(-0.4, -0.6, -1.0),
                Vec3::new(0.9, 0.2, 0.5),
            )
            .unwrap(),
        ];
        let mut seed = 7;
        for _ in 0..2000 {
            let q = Quat::from_euler(
                EulerRot::ZXY,
                rng(&mut seed) * 3.0,
                rng(&mut seed) * 1.5,
                rng(&mut seed) * 3.0,
            );
            for l in &limits {
                let c = l.clamp(q);
                assert!(
                    l.violation(c) < 1e-4,
                    "{l:?} {q:?} -> {c:?}: {}",
                    l.violation(c)
                );
                let cc = l.clamp(c);
                assert!(
                    cc.dot(c).abs() > 1.0 - 1e-6,
                    "clamp is not idempotent for {l:?}"
                );
            }
        }
        // A hinge angle in range is kept; out of range it stops at the bound.
        let h = limits[0];
        assert!(h
            .clamp(Quat::from_rotation_z(0.3))
            .abs_diff_eq(Quat::from_rotation_z(0.3), 1e-6));
        assert!(h
            .clamp(Quat::from_rotation_z(2.0))
            .abs_diff_eq(Quat::from_rotation_z(1.2), 1e-6));
        assert!((h.violation(Quat::from_rotation_z(2.0)) - 0.8).abs() < 1e-5);
        assert!(Limit::hinge(Vec3::ZERO, 0.0, 1.0).is_err());
        assert!(Limit::hinge(Vec3::X, 1.0, 0.0).is_err());
        assert!(Limit::euler(EulerRot::XYZ, Vec3::ZERO, Vec3::new(0.0, 2.0, 0.0)).is_err());
    }
}
