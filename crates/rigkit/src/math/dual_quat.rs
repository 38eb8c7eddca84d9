//! Unit dual quaternions: rigid transforms that blend without the collapse of linear blending.

use glam::{Quat, Vec3, Vec3A, Vec4};

/// `real + ε dual`, with `real` the rotation and `dual = ½ t real` carrying the translation `t`.
///
/// Blending is a weighted sum followed by [`DualQuat::normalize`] (Kavan et al. 2008, "Geometric
/// skinning with approximate dual quaternion blending"); summands must first be brought to one
/// hemisphere ([`DualQuat::add_weighted`] does it).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DualQuat {
    /// Rotation part.
    pub real: Quat,
    /// Translation part: `0.5 * t * real`, `t` a pure quaternion.
    pub dual: Quat,
}

impl Default for DualQuat {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl DualQuat {
    /// No rotation, no translation.
    pub const IDENTITY: Self = Self {
        real: Quat::IDENTITY,
        dual: Quat::from_xyzw(0.0, 0.0, 0.0, 0.0),
    };
    /// All zeros: the start of a weighted sum.
    pub const ZERO: Self = Self {
        real: Quat::from_xyzw(0.0, 0.0, 0.0, 0.0),
        dual: Quat::from_xyzw(0.0, 0.0, 0.0, 0.0),
    };

    /// The rigid transform `p ↦ rotation * p + translation`.
    pub fn from_rotation_translation(rotation: Quat, translation: Vec3) -> Self {
        let t = Quat::from_xyzw(translation.x, translation.y, translation.z, 0.0);
        let dual = t * rotation;
        Self {
            real: rotation,
            dual: Quat::from_vec4(Vec4::from(dual) * 0.5),
        }
    }

    /// Rotation and translation of a unit dual quaternion.
    pub fn to_rotation_translation(&self) -> (Quat, Vec3) {
        (self.real, self.translation())
    }

    /// The translation of a unit dual quaternion.
    pub fn translation(&self) -> Vec3 {
        let t = self.dual * self.real.conjugate();
        Vec3::new(t.x, t.y, t.z) * 2.0
    }

    /// Accumulates `weight * other`, flipping `other` to the hemisphere of the running sum
    /// (Blender's rule in its armature deform; it keeps the blend on the shorter arc).
    #[inline]
    pub fn add_weighted(&mut self, other: &DualQuat, weight: f32) {
        let r = Vec4::from(other.real);
        let w = if Vec4::from(self.real).dot(r) < 0.0 {
            -weight
        } else {
            weight
        };
        self.real = Quat::from_vec4(Vec4::from(self.real) + r * w);
        self.dual = Quat::from_vec4(Vec4::from(self.dual) + Vec4::from(other.dual) * w);
    }

    /// Projects a blended dual quaternion back onto unit dual quaternions: divide by `|real|` and
    /// remove the part of `dual` that is not orthogonal to `real`.
    pub fn normalize(&self) -> DualQuat {
        let r = Vec4::from(self.real);
        let d = Vec4::from(self.dual);
        let inv = r.length_recip();
        let rn = r * inv;
        let dn = d * inv;
        DualQuat {
            real: Quat::from_vec4(rn),
            dual: Quat::from_vec4(dn - rn * rn.dot(dn)),
        }
    }

    /// Applies the transform of a *normalized* dual quaternion to a point.
    #[inline]
    pub fn transform_point(&self, p: Vec3A) -> Vec3A {
        self.transform_vector(p) + Vec3A::from(self.translation())
    }

    /// Applies only the rotation.
    #[inline]
    pub fn transform_vector(&self, v: Vec3A) -> Vec3A {
        self.real * v
    }

    /// Rotation and translation of an unnormalized blend in one pass, as skinning needs them:
    /// normalizing the real part and recovering `t = 2 (d r*) / |r|²` with the non-unit parts
    /// cancelled (equivalent to `normalize()` followed by `to_rotation_translation()`).
    #[inline]
    pub fn blended_rotation_translation(&self) -> (Quat, Vec3A) {
        let r = Vec4::from(self.real);
        let d = Vec4::from(self.dual);
        let n2 = r.dot(r);
        let inv = n2.sqrt().recip();
        // t = 2 (d0 r_vec - r0 d_vec + r_vec × d_vec) / |r|² ... written with the real part w.
        let rv = Vec3A::new(r.x, r.y, r.z);
        let dv = Vec3A::new(d.x, d.y, d.z);
        let t = (dv * r.w - rv * d.w + rv.cross(dv)) * (2.0 / n2);
        (Quat::from_vec4(r * inv), t)
    }

    /// Whether every component is finite.
    pub fn is_finite(&self) -> bool {
        self.real.is_finite() && self.dual.is_finite()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: Vec3A, b: Vec3A) -> bool {
        a.abs_diff_eq(b, 1e-5)
    }

    #[test]
    fn rigid_round_trip_and_point_transform() {
        let r = Quat::from_axis_angle(Vec3::new(1.0, 2.0, -0.5).normalize(), 2.3);
        let t = Vec3::new(0.4, -1.5, 3.0);
        let dq = DualQuat::from_rotation_translation(r, t);
        let (r2, t2) = dq.to_rotation_translation();
        assert!(r2.abs_diff_eq(r, 1e-6) && t2.abs_diff_eq(t, 1e-5));
        let p = Vec3A::new(0.3, 0.7, -0.2);
        assert!(close(
            dq.transform_point(p),
            Vec3A::from(r * Vec3::from(p) + t)
        ));
        let (r3, t3) = dq.blended_rotation_translation();
        assert!(r3.abs_diff_eq(r, 1e-6) && close(t3, t.into()));
    }

    #[test]
    fn blend_of_antipodal_copies_is_the_transform_itself() {
        let r = Quat::from_axis_angle(Vec3::Y, 1.0);
        let t = Vec3::new(1.0, 2.0, 3.0);
        let a = DualQuat::from_rotation_translation(r, t);
        let b = DualQuat {
            real: -a.real,
            dual: -a.dual,
        };
        let mut sum = DualQuat::ZERO;
        sum.add_weighted(&a, 0.5);
        sum.add_weighted(&b, 0.5);
        let (r2, t2) = sum.normalize().to_rotation_translation();
        assert!(r2.abs_diff_eq(r, 1e-6) && t2.abs_diff_eq(t, 1e-5));
    }

    #[test]
    fn half_blend_of_two_rotations_is_the_midway_rotation() {
        let a = DualQuat::from_rotation_translation(Quat::IDENTITY, Vec3::ZERO);
        let b = DualQuat::from_rotation_translation(Quat::from_rotation_z(3.0), Vec3::ZERO);
        let mut sum = DualQuat::ZERO;
        sum.add_weighted(&a, 0.5);
        sum.add_weighted(&b, 0.5);
        let (r, _) = sum.blended_rotation_translation();
        assert!(r.abs_diff_eq(Quat::from_rotation_z(1.5), 1e-6));
    }
}
