//! Linear blend skinning: the weighted sum of the palette matrices, applied to the vertex.

use glam::{Affine3A, Mat3A, Vec3A};

#[cfg(target_arch = "x86_64")]
use super::deform::Block;
use super::deform::Kernel;

pub(super) struct Linear<'a> {
    pub palette: &'a [Affine3A],
}

impl Kernel for Linear<'_> {
    type Blend = Affine3A;

    /// Four SIMD multiply-adds per influence (three matrix columns and the translation).
    #[inline(always)]
    fn blend(&self, joints: &[u16], weights: &[f32]) -> Affine3A {
        let m = &self.palette[joints[0] as usize];
        let w = Vec3A::splat(weights[0]);
        let (mut x, mut y, mut z, mut t) = (
            m.matrix3.x_axis * w,
            m.matrix3.y_axis * w,
            m.matrix3.z_axis * w,
            m.translation * w,
        );
        for (&j, &w) in joints[1..].iter().zip(&weights[1..]) {
            let m = &self.palette[j as usize];
            let w = Vec3A::splat(w);
            x += m.matrix3.x_axis * w;
            y += m.matrix3.y_axis * w;
            z += m.matrix3.z_axis * w;
            t += m.translation * w;
        }
        Affine3A {
            matrix3: Mat3A::from_cols(x, y, z),
            translation: t,
        }
    }

    /// Sixteen vertices per register (`linear_avx512`) when the CPU has AVX-512F and the block
    /// fits it, else two 256-bit multiply-adds per influence and eight vertices' transforms in
    /// lanes (`linear_avx2`); both with the bits of this blend.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    unsafe fn block_simd<const W: usize>(&self, b: Block<'_>) {
        if super::linear_avx512::fits(self.palette, &b) {
            // SAFETY: `fits` checked that the CPU has AVX-512F, the kernel's feature.
            return unsafe { super::linear_avx512::block(self.palette, b) };
        }
        // SAFETY: the caller promises AVX2 and FMA (# Safety of `Kernel::block_simd`), the
        // kernel's features.
        unsafe { super::linear_avx2::block::<W>(self.palette, b) }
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
