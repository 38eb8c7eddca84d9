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

use glam::{Affine3A, Mat3A, Mat4, Quat, Vec3A, Vec4};

#[cfg(target_arch = "x86_64")]
use super::deform::Block;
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
        ScaledDq {
            dq: &self.dq,
            scale: &self.scale,
        }
    }
}

fn is_rotation(m: &Mat3A) -> bool {
    let d = m.transpose() * *m - Mat3A::IDENTITY;
    let dev = d
        .x_axis
        .abs()
        .max(d.y_axis.abs())
        .max(d.z_axis.abs())
        .max_element();
    dev <= RIGID_TOLERANCE && m.determinant() > 0.0
}

/// The rotation closest to `m` (maximising `tr(Rᵀ m)`), by the iteration of Müller et al. 2016,
/// "A robust method to extract the rotational part of deformations". Unlike a polar
/// decomposition it needs no inverse, so zero or flattening scales (used in files to hide parts)
/// still give a rotation; for them `S` carries the collapse.
fn rotation_of(m: &Mat3A) -> Quat {
    // Start from the columns' directions: exact for scale without shear.
    let cols = Mat3A::from_cols(
        m.x_axis.normalize_or_zero(),
        m.y_axis.normalize_or_zero(),
        m.z_axis.normalize_or_zero(),
    );
    let mut q = Quat::from_mat3a(&cols);
    q = if q.is_finite() && q.length_squared() > 0.0 {
        q.normalize()
    } else {
        Quat::IDENTITY
    };
    for _ in 0..64 {
        let r = Mat3A::from_quat(q);
        let torque = r.x_axis.cross(m.x_axis) + r.y_axis.cross(m.y_axis) + r.z_axis.cross(m.z_axis);
        let align = r.x_axis.dot(m.x_axis) + r.y_axis.dot(m.y_axis) + r.z_axis.dot(m.z_axis);
        let omega = torque / (align.abs() + 1e-9);
        let angle = omega.length();
        if angle.is_nan() || angle <= 1e-9 {
            break;
        }
        q = (Quat::from_axis_angle((omega / angle).into(), angle) * q).normalize();
    }
    q
}

/// Blends the dual quaternions of a vertex's influences (unnormalised).
#[inline(always)]
fn blend_sum(dq: &[DualQuat], joints: &[u16], weights: &[f32]) -> DualQuat {
    // DualQuat::add_weighted's rule: negate a weight when the dot of its quaternion with the
    // running sum is negative. Written so the sign decisions form a short dependency chain:
    // with `A` the sum before the last accepted term `w' r`, `dot(A + w' r, q) = dot(A, q) +
    // w' dot(r, q)`, and both dots are computed while the previous decision is pending. The sign
    // is copied from a splatted dot product, so random hemispheres cost no branch mispredictions.
    // (A sum that comes out negated as a whole is the same transform.)
    let first = &dq[joints[0] as usize];
    let mut last_r = Vec4::from(first.real);
    let mut last_w = Vec4::splat(weights[0]);
    let mut before = Vec4::ZERO;
    let mut dual = Vec4::from(first.dual) * last_w;
    for (&j, &w) in joints[1..].iter().zip(&weights[1..]) {
        let q = &dq[j as usize];
        let r = Vec4::from(q.real);
        let d = before.dot_into_vec(r) + last_w * last_r.dot_into_vec(r);
        let w = Vec4::splat(w).copysign(d);
        before += last_r * last_w;
        dual += Vec4::from(q.dual) * w;
        (last_r, last_w) = (r, w);
    }
    DualQuat {
        real: Quat::from_vec4(before + last_r * last_w),
        dual: Quat::from_vec4(dual),
    }
}

/// The rotation matrix and translation of an unnormalised blend `r + ε d`, without a square root:
/// the matrix of the unit quaternion `r/|r|` written with `2/|r|²`, and `t = 2 (d r*) / |r|²`
/// (for [`ScaledDq`], which multiplies the matrix by the blended scale).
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
    Affine3A {
        matrix3,
        translation,
    }
}

/// A blended rigid motion as the unnormalised dual quaternion `r + ε d` (`r = (u, w)`,
/// `d = (d, dw)`) and `s = 2 / |r|²`. Applied to a point directly: `r p r* / |r|² + 2 (d r*) / |r|²`
/// is `p + s (w c + u × c - dw u)` with `c = u × p + d`: 39 multiplies and adds, where building
/// the matrix and transforming the point takes 66; the lane kernels (`dual_quat_avx2`,
/// `dual_quat_avx512`) do these operations in this order, so all builds give the same bits.
#[derive(Clone, Copy, Debug)]
pub(super) struct Blended {
    u: Vec3A,
    w: f32,
    d: Vec3A,
    dw: f32,
    s: f32,
}

impl Blended {
    /// `s` summed as the lanes sum `|r|²`: `(x² + y²) + (z² + w²)`.
    #[inline(always)]
    fn new(sum: &DualQuat) -> Blended {
        let (r, d) = (Vec4::from(sum.real), Vec4::from(sum.dual));
        let s = 2.0 / ((r.x * r.x + r.y * r.y) + (r.z * r.z + r.w * r.w));
        Blended {
            u: Vec3A::new(r.x, r.y, r.z),
            w: r.w,
            d: Vec3A::new(d.x, d.y, d.z),
            dw: d.w,
            s,
        }
    }

    #[inline(always)]
    fn point(&self, p: Vec3A) -> Vec3A {
        let c = self.u.cross(p) + self.d;
        p + ((c * self.w + self.u.cross(c)) - self.u * self.dw) * self.s
    }

    /// The rotation alone: `v + s (w c + u × c)` with `c = u × v`.
    #[inline(always)]
    fn vector(&self, v: Vec3A) -> Vec3A {
        let c = self.u.cross(v);
        v + (c * self.w + self.u.cross(c)) * self.s
    }
}

/// [`blend_sum`] for four vertices at once, one vertex per SIMD lane: the blend's serial chain
/// of sign decisions and `s` then cost a quarter per vertex. The sign rule is the running sum's,
/// exactly as [`DualQuat::add_weighted`] has it.
#[inline(always)]
fn blend4(dq: &[DualQuat], joints: &[u16], weights: &[f32], width: usize) -> [Blended; 4] {
    // Influence `k` of the four vertices: quaternion components in lanes, and the weights.
    let gather = |k: usize| {
        let q = |i: usize| &dq[joints[i * width + k] as usize];
        let real = Mat4::from_cols(
            q(0).real.into(),
            q(1).real.into(),
            q(2).real.into(),
            q(3).real.into(),
        )
        .transpose();
        let dual = Mat4::from_cols(
            q(0).dual.into(),
            q(1).dual.into(),
            q(2).dual.into(),
            q(3).dual.into(),
        )
        .transpose();
        let w = Vec4::new(
            weights[k],
            weights[width + k],
            weights[2 * width + k],
            weights[3 * width + k],
        );
        (real, dual, w)
    };
    let (r, d, w) = gather(0);
    let [mut rx, mut ry, mut rz, mut rw] = [r.x_axis * w, r.y_axis * w, r.z_axis * w, r.w_axis * w];
    let [mut dx, mut dy, mut dz, mut dw] = [d.x_axis * w, d.y_axis * w, d.z_axis * w, d.w_axis * w];
    for k in 1..width {
        let (r, d, w) = gather(k);
        let dot = (rx * r.x_axis + ry * r.y_axis) + (rz * r.z_axis + rw * r.w_axis);
        let w = w.copysign(dot);
        (rx, ry, rz, rw) = (
            rx + r.x_axis * w,
            ry + r.y_axis * w,
            rz + r.z_axis * w,
            rw + r.w_axis * w,
        );
        (dx, dy, dz, dw) = (
            dx + d.x_axis * w,
            dy + d.y_axis * w,
            dz + d.z_axis * w,
            dw + d.w_axis * w,
        );
    }
    let s = Vec4::splat(2.0) / ((rx * rx + ry * ry) + (rz * rz + rw * rw));
    // Back to one dual quaternion per vertex: transposing puts each lane's components in a vector.
    let real = Mat4::from_cols(rx, ry, rz, rw).transpose();
    let dual = Mat4::from_cols(dx, dy, dz, dw).transpose();
    std::array::from_fn(|i| {
        let (r, d) = (real.col(i), dual.col(i));
        Blended {
            u: Vec3A::from_vec4(r),
            w: r.w,
            d: Vec3A::from_vec4(d),
            dw: d.w,
            s: s[i],
        }
    })
}

/// Every palette entry rigid: normals need no renormalisation.
pub(super) struct RigidDq<'a> {
    pub(super) dq: &'a [DualQuat],
}

impl Kernel for RigidDq<'_> {
    type Blend = Blended;

    #[inline(always)]
    fn blend(&self, joints: &[u16], weights: &[f32]) -> Blended {
        Blended::new(&blend_sum(self.dq, joints, weights))
    }

    #[inline(always)]
    fn blend4(&self, joints: &[u16], weights: &[f32], width: usize) -> [Blended; 4] {
        blend4(self.dq, joints, weights, width)
    }

    /// Sixteen vertices per register (`dual_quat_avx512`) when the CPU has AVX-512F and the
    /// block fits it, else eight (`dual_quat_avx2`); both with the bits of the 4-lane blend.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    unsafe fn block_simd<const W: usize>(&self, b: Block<'_>) {
        if super::dual_quat_avx512::fits(self.dq, &b) {
            // SAFETY: `fits` checked that the CPU has AVX-512F, the kernel's feature.
            return unsafe { super::dual_quat_avx512::rigid_block(self.dq, b) };
        }
        // SAFETY: the caller promises AVX2 and FMA (# Safety of `Kernel::block_simd`), the
        // kernel's features.
        unsafe { super::dual_quat_avx2::rigid_block::<W>(self, b) }
    }

    #[inline(always)]
    fn point(m: &Blended, p: Vec3A) -> Vec3A {
        m.point(p)
    }

    #[inline(always)]
    fn normal(m: &Blended, n: Vec3A) -> Vec3A {
        m.vector(n)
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
        let rigid = rigid_motion(&blend_sum(self.dq, joints, weights));
        let mut s = Mat3A::ZERO;
        for (&j, &w) in joints.iter().zip(weights) {
            s += self.scale[j as usize] * w;
        }
        Affine3A {
            matrix3: rigid.matrix3 * s,
            translation: rigid.translation,
        }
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

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn rigid_palettes_take_the_fast_path_and_scaled_ones_split_exactly() {
        let rigid: Vec<Affine3A> = (0..64)
            .map(|i| {
                Affine3A::from_rotation_translation(
                    Quat::from_euler(
                        glam::EulerRot::XYZ,
                        i as f32,
                        0.3 * i as f32,
                        -0.7 * i as f32,
                    ),
                    Vec3::X * i as f32,
                )
            })
            .collect();
        assert!(DqPalette::new(&rigid).is_rigid());
        let shear = Mat3A::from_cols(
            Vec3A::new(2.0, 0.0, 0.0),
            Vec3A::new(0.4, 0.5, 0.0),
            Vec3A::new(0.0, 0.1, 1.5),
        );
        let scaled: Vec<Affine3A> = rigid
            .iter()
            .map(|m| Affine3A {
                matrix3: m.matrix3 * shear,
                translation: m.translation,
            })
            .collect();
        let p = DqPalette::new(&scaled);
        assert!(!p.is_rigid());
        for (i, m) in scaled.iter().enumerate() {
            let (r, t) = p.dq[i].blended_rotation_translation();
            let back = Mat3A::from_quat(r) * p.scale[i];
            assert!(
                back.abs_diff_eq(m.matrix3, 1e-5) && t.abs_diff_eq(m.translation, 1e-5),
                "entry {i}"
            );
        }
    }
}
