//! Rigid skinning: each vertex follows the joint with its largest weight (the first on ties).

use glam::{Affine3A, Vec3A};

use super::deform::Kernel;

pub(super) struct Rigid<'a> {
    pub palette: &'a [Affine3A],
}

impl Kernel for Rigid<'_> {
    type Blend = Affine3A;

    #[inline(always)]
    fn blend(&self, joints: &[u16], weights: &[f32]) -> Affine3A {
        let mut best = 0;
        for k in 1..weights.len() {
            if weights[k] > weights[best] {
                best = k;
            }
        }
        self.palette[joints[best] as usize]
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
