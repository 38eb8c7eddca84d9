//! Translation–rotation–scale transforms, the unit of every local pose.

use glam::{Affine3A, Mat3A, Mat4, Quat, Vec3, Vec3A};

/// A local joint transform as glTF stores it: `T * R * S` (scale applied first).
///
/// Kept as TRS rather than a matrix so that poses blend and interpolate per component; converted to
/// [`Affine3A`] once, in forward kinematics. The layout is fixed (rotation at 0, translation at
/// 16, scale at 28) so that [`crate::anim::blend`] can load translation and scale as two vectors.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub struct Transform {
    /// Rotation, a unit quaternion.
    pub rotation: Quat,
    /// Translation, in the parent's units (metres for glTF).
    pub translation: Vec3,
    /// Scale per axis, applied first.
    pub scale: Vec3,
}

impl Default for Transform {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Transform {
    /// No translation, no rotation, unit scale.
    pub const IDENTITY: Self = Self {
        translation: Vec3::ZERO,
        rotation: Quat::IDENTITY,
        scale: Vec3::ONE,
    };

    /// A pure translation.
    pub fn from_translation(translation: Vec3) -> Self {
        Self {
            translation,
            ..Self::IDENTITY
        }
    }

    /// A pure rotation.
    pub fn from_rotation(rotation: Quat) -> Self {
        Self {
            rotation,
            ..Self::IDENTITY
        }
    }

    /// A translation and rotation with unit scale.
    pub fn from_translation_rotation(translation: Vec3, rotation: Quat) -> Self {
        Self {
            translation,
            rotation,
            scale: Vec3::ONE,
        }
    }

    /// Decomposes a matrix without shear into TRS. A negative determinant goes into `scale.x`'s sign
    /// (glam's convention); shear, which TRS cannot hold, is dropped.
    pub fn from_matrix(m: Mat4) -> Self {
        let (scale, rotation, translation) = m.to_scale_rotation_translation();
        Self {
            translation,
            rotation: rotation.normalize(),
            scale,
        }
    }

    /// The matrix `T * R * S` as an affine transform.
    pub fn to_affine(&self) -> Affine3A {
        let m = Mat3A::from_quat(self.rotation);
        let s = Vec3A::from(self.scale);
        Affine3A {
            matrix3: Mat3A::from_cols(m.x_axis * s.x, m.y_axis * s.y, m.z_axis * s.z),
            translation: self.translation.into(),
        }
    }

    /// The matrix `T * R * S`.
    pub fn to_matrix(&self) -> Mat4 {
        Mat4::from(self.to_affine())
    }

    /// `self * other` (apply `other` first). Exact when `self.scale` is uniform; with non-uniform
    /// parent scale the product has shear, which TRS cannot represent (use matrices for that).
    pub fn mul_transform(&self, other: &Transform) -> Transform {
        Transform {
            translation: self.transform_point(other.translation),
            rotation: (self.rotation * other.rotation).normalize(),
            scale: self.scale * other.scale,
        }
    }

    /// Inverse, exact for uniform scale.
    pub fn inverse(&self) -> Transform {
        let rotation = self.rotation.conjugate();
        let scale = self.scale.recip();
        let translation = -(rotation * (self.translation * scale));
        Transform {
            translation,
            rotation,
            scale,
        }
    }

    /// Transforms a point: scale, rotate, translate.
    pub fn transform_point(&self, p: Vec3) -> Vec3 {
        self.rotation * (p * self.scale) + self.translation
    }

    /// Transforms a direction: scale and rotate, no translation.
    pub fn transform_vector(&self, v: Vec3) -> Vec3 {
        self.rotation * (v * self.scale)
    }

    /// Whether every component is finite (neither NaN nor infinite).
    pub fn is_finite(&self) -> bool {
        self.translation.is_finite() && self.rotation.is_finite() && self.scale.is_finite()
    }
}

impl core::ops::Mul for Transform {
    type Output = Transform;
    fn mul(self, rhs: Transform) -> Transform {
        self.mul_transform(&rhs)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matrix_round_trip_and_composition_agree_with_mat4() {
        let a = Transform {
            translation: Vec3::new(1.0, -2.0, 0.5),
            rotation: Quat::from_euler(glam::EulerRot::ZXY, 0.3, -1.1, 2.0),
            scale: Vec3::splat(1.7),
        };
        let b = Transform {
            translation: Vec3::new(-0.3, 0.2, 4.0),
            rotation: Quat::from_euler(glam::EulerRot::XYZ, 1.0, 0.5, -0.2),
            scale: Vec3::new(0.5, 2.0, 1.5),
        };
        let back = Transform::from_matrix(a.to_matrix());
        assert!(back.translation.abs_diff_eq(a.translation, 1e-5));
        assert!(back.rotation.dot(a.rotation).abs() > 1.0 - 1e-6);
        assert!(back.scale.abs_diff_eq(a.scale, 1e-5));
        let ab = (a * b).to_matrix();
        assert!(ab.abs_diff_eq(a.to_matrix() * b.to_matrix(), 1e-4));
        let p = Vec3::new(0.1, 0.2, 0.3);
        assert!(a
            .inverse()
            .transform_point(a.transform_point(p))
            .abs_diff_eq(p, 1e-5));
    }
}
