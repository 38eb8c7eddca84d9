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
        // Selects rather than branches: random weights would defeat a branch predictor.
        let (mut joint, mut best) = (joints[0], weights[0]);
        for (&j, &w) in joints[1..].iter().zip(&weights[1..]) {
            let more = w > best;
            joint = if more { j } else { joint };
            best = if more { w } else { best };
        }
        self.palette[joint as usize]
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
