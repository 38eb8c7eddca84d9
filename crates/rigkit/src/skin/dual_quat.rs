//! Dual quaternion skinning (Kavan et al. 2008, "Geometric skinning with approximate dual
//! quaternion blending"), with its extension to palettes that scale or shear.
//!
//! Each palette matrix `A = [M | t]` is split into a rigid motion `(R, t)` (as a unit dual
//! quaternion) and a scale/shear `S = Rᵀ M`, so that `A p = R (S p) + t`. A vertex blends the dual
//! quaternions with Blender's running-sum hemisphere rule ([`DualQuat::add_weighted`]) and the
//! `S` linearly, then applies the blended `S` before the blended rigid motion (the paper's
//! "non-rigid" section). This is Blender's "Preserve Volume" with the scale taken about the
//! model origin (Blender takes it about each bone's rest frame, which a palette alone does not
//! carry); the two agree whenever the palette is rigid. When every `S` is the identity (the
//! usual case) the per-vertex work skips them.

use glam::{Affine3A, Mat3A, Quat, Vec3A, Vec4};

use super::deform::Kernel;
use crate::math::DualQuat;

/// Largest deviation of `Mᵀ M` from the identity for which `M` counts as a rotation.
const RIGID_TOLERANCE: f32 = 1e-5;

/// The palette as dual quaternions, plus each entry's scale/shear.
pub(super) struct DqPalette {
    dq: Vec<DualQuat>,
    scale: Vec<Mat3A>,
    rigid: bool,
}

impl DqPalette {
    pub fn new(palette: &[Affine3A]) -> DqPalette {
        let mut dq = Vec::with_capacity(palette.len());
        let mut scale = Vec::with_capacity(palette.len());
        for m in palette {
            let (r, s) = if is_rotation(&m.matrix3) {
                (Quat::from_mat3a(&m.matrix3).normalize(), Mat3A::IDENTITY)
            } else {
                let r = rotation_of(&m.matrix3);
                (r, Mat3A::from_quat(r).transpose() * m.matrix3)
            };
            dq.push(DualQuat::from_rotation_translation(r, m.translation.into()));
            scale.push(s);
        }
        let rigid = scale.iter().all(|s| *s == Mat3A::IDENTITY);
        DqPalette { dq, scale, rigid }
    }

    pub fn is_rigid(&self) -> bool {
        self.rigid
    }

    pub fn rigid(&self) -> RigidDq<'_> {
        RigidDq { dq: &self.dq }
    }

    pub fn scaled(&self) -> ScaledDq<'_> {
        ScaledDq { dq: &self.dq, scale: &self.scale }
    }
}

fn is_rotation(m: &Mat3A) -> bool {
    let d = m.transpose() * *m - Mat3A::IDENTITY;
    let dev = d.x_axis.abs().max(d.y_axis.abs()).max(d.z_axis.abs()).max_element();
    dev <= RIGID_TOLERANCE && m.determinant() > 0.0
}

/// The rotation closest to `m` (maximising `tr(Rᵀ m)`), by the iteration of Müller et al. 2016,
/// "A robust method to extract the rotational part of deformations". Unlike a polar
/// decomposition it needs no inverse, so zero or flattening scales (used in files to hide parts)
/// still give a rotation; for them `S` carries the collapse.
fn rotation_of(m: &Mat3A) -> Quat {
    // Start from the columns' directions: exact for scale without shear.
    let cols = Mat3A::from_cols(m.x_axis.normalize_or_zero(), m.y_axis.normalize_or_zero(), m.z_axis.normalize_or_zero());
    let mut q = Quat::from_mat3a(&cols);
    q = if q.is_finite() && q.length_squared() > 0.0 { q.normalize() } else { Quat::IDENTITY };
    for _ in 0..64 {
        let r = Mat3A::from_quat(q);
        let torque = r.x_axis.cross(m.x_axis) + r.y_axis.cross(m.y_axis) + r.z_axis.cross(m.z_axis);
        let align = r.x_axis.dot(m.x_axis) + r.y_axis.dot(m.y_axis) + r.z_axis.dot(m.z_axis);
        let omega = torque / (align.abs() + 1e-9);
        let angle = omega.length();
        if !(angle > 1e-9) {
            break;
        }
        q = (Quat::from_axis_angle((omega / angle).into(), angle) * q).normalize();
    }
    q
}

/// Blends the dual quaternions of a vertex's influences into a rotation matrix and a translation.
#[inline(always)]
fn blend_rigid(dq: &[DualQuat], joints: &[u16], weights: &[f32]) -> Affine3A {
    let first = &dq[joints[0] as usize];
    let mut sum = DualQuat {
        real: Quat::from_vec4(Vec4::from(first.real) * weights[0]),
        dual: Quat::from_vec4(Vec4::from(first.dual) * weights[0]),
    };
    for (&j, &w) in joints[1..].iter().zip(&weights[1..]) {
        sum.add_weighted(&dq[j as usize], w);
    }
    rigid_motion(&sum)
}

/// The rotation matrix and translation of an unnormalised blend `r + ε d`, without a square root:
/// the matrix of the unit quaternion `r/|r|` written with `2/|r|²`, and `t = 2 (d r*) / |r|²`.
#[inline(always)]
fn rigid_motion(sum: &DualQuat) -> Affine3A {
    let r = Vec4::from(sum.real);
    let d = Vec4::from(sum.dual);
    let s = 2.0 / r.dot(r);
    let (x, y, z, w) = (r.x, r.y, r.z, r.w);
    let (xs, ys, zs) = (x * s, y * s, z * s);
    let (xx, xy, xz) = (x * xs, x * ys, x * zs);
    let (yy, yz, zz) = (y * ys, y * zs, z * zs);
    let (wx, wy, wz) = (w * xs, w * ys, w * zs);
    let matrix3 = Mat3A::from_cols(
        Vec3A::new(1.0 - (yy + zz), xy + wz, xz - wy),
        Vec3A::new(xy - wz, 1.0 - (xx + zz), yz + wx),
        Vec3A::new(xz + wy, yz - wx, 1.0 - (xx + yy)),
    );
    let rv = Vec3A::new(x, y, z);
    let dv = Vec3A::new(d.x, d.y, d.z);
    let translation = (dv * w - rv * d.w + rv.cross(dv)) * s;
    Affine3A { matrix3, translation }
}

/// Every palette entry rigid: normals need no renormalisation.
pub(super) struct RigidDq<'a> {
    dq: &'a [DualQuat],
}

impl Kernel for RigidDq<'_> {
    type Blend = Affine3A;

    #[inline(always)]
    fn blend(&self, joints: &[u16], weights: &[f32]) -> Affine3A {
        blend_rigid(self.dq, joints, weights)
    }

    #[inline(always)]
    fn point(m: &Affine3A, p: Vec3A) -> Vec3A {
        m.transform_point3a(p)
    }

    #[inline(always)]
    fn normal(m: &Affine3A, n: Vec3A) -> Vec3A {
        m.matrix3 * n
    }
}

/// Some palette entry scales or shears: blend `S` too and fold it into the matrix.
pub(super) struct ScaledDq<'a> {
    dq: &'a [DualQuat],
    scale: &'a [Mat3A],
}

impl Kernel for ScaledDq<'_> {
    type Blend = Affine3A;

    #[inline(always)]
    fn blend(&self, joints: &[u16], weights: &[f32]) -> Affine3A {
        let rigid = blend_rigid(self.dq, joints, weights);
        let mut s = Mat3A::ZERO;
        for (&j, &w) in joints.iter().zip(weights) {
            s += self.scale[j as usize] * w;
        }
        Affine3A { matrix3: rigid.matrix3 * s, translation: rigid.translation }
    }

    #[inline(always)]
    fn point(m: &Affine3A, p: Vec3A) -> Vec3A {
        m.transform_point3a(p)
    }

    #[inline(always)]
    fn normal(m: &Affine3A, n: Vec3A) -> Vec3A {
        (m.matrix3 * n).normalize_or_zero()
    }
}
