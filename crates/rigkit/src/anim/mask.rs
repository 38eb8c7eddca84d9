//! Per-joint layer weights, e.g. an upper-body wave over a walk: the spine and everything below it.

use crate::error::Result;
use crate::skeleton::Skeleton;

/// One weight in `[0, 1]` per joint, multiplied into a layer's weight by [`crate::anim::blend`]
/// and [`crate::anim::apply_additive`].
#[derive(Clone, Debug, PartialEq)]
pub struct JointMask {
    weights: Vec<f32>,
}

impl JointMask {
    /// Every joint at `weight`.
    pub fn uniform(joint_count: usize, weight: f32) -> Self {
        JointMask {
            weights: vec![weight.clamp(0.0, 1.0); joint_count],
        }
    }

    /// The named joint and its descendants at 1, others at 0.
    pub fn subtree(skeleton: &Skeleton, joint: &str) -> Result<Self> {
        let mut mask = Self::uniform(skeleton.len(), 0.0);
        mask.set_subtree(skeleton, joint, 1.0)?;
        Ok(mask)
    }

    /// Sets the named joint (name or index) and its descendants to `weight`, so that masks compose:
    /// the upper body at 1, then its head at 0.
    pub fn set_subtree(&mut self, skeleton: &Skeleton, joint: &str, weight: f32) -> Result<()> {
        crate::error::check_len("joint mask", self.weights.len(), skeleton.len())?;
        let j = skeleton.resolve(joint)?;
        let w = weight.clamp(0.0, 1.0);
        for (m, inside) in self.weights.iter_mut().zip(skeleton.subtree_mask(j)) {
            if inside {
                *m = w;
            }
        }
        Ok(())
    }

    /// `1 - w` per joint: the rest of the body, for the layer underneath.
    pub fn inverted(&self) -> Self {
        JointMask {
            weights: self.weights.iter().map(|w| 1.0 - w).collect(),
        }
    }

    /// Per-joint weights, one per joint of the skeleton.
    pub fn weights(&self) -> &[f32] {
        &self.weights
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::anim::blend::tests::{arb_pose, same};
    use crate::anim::blend::{blend, Layer, DEFAULT_THRESHOLD};
    use crate::math::Transform;
    use crate::skeleton::JointDef;
    use proptest::prelude::*;

    fn skeleton() -> Skeleton {
        let parents = [None, Some(0), Some(1), Some(2), Some(1), Some(0)];
        let names = ["hips", "spine", "arm", "hand", "head", "leg"];
        let joints = names.iter().zip(parents).map(|(n, p)| JointDef {
            name: n.to_string(),
            parent: p,
            rest: Transform::IDENTITY,
        });
        Skeleton::new(joints.collect()).unwrap()
    }

    #[test]
    fn subtree_masks_compose_by_name() {
        let s = skeleton();
        let mut m = JointMask::subtree(&s, "spine").unwrap();
        m.set_subtree(&s, "head", 0.0).unwrap();
        assert_eq!(m.weights(), [0.0, 1.0, 1.0, 1.0, 0.0, 0.0]);
        assert_eq!(m.inverted().weights(), [1.0, 0.0, 0.0, 0.0, 1.0, 1.0]);
        assert!(JointMask::subtree(&s, "tail").is_err());
    }

    proptest! {
        #[test]
        fn zero_mask_changes_nothing_and_ones_equal_the_full_blend(
            base in arb_pose(6), layer in arb_pose(6), rest in arb_pose(6), w in 0.0f32..1.0,
        ) {
            let mut plain = vec![Transform::IDENTITY; 6];
            blend(&rest, &[Layer::new(&base, 1.0)], DEFAULT_THRESHOLD, &mut plain).unwrap();
            let zeros = JointMask::uniform(6, 0.0);
            let mut out = vec![Transform::IDENTITY; 6];
            blend(&rest, &[Layer::new(&base, 1.0), Layer::masked(&layer, w, zeros.weights())], DEFAULT_THRESHOLD, &mut out).unwrap();
            for (o, p) in out.iter().zip(&plain) {
                prop_assert!(same(o, p, 1e-6));
            }
            let mut full = vec![Transform::IDENTITY; 6];
            blend(&rest, &[Layer::new(&base, 1.0), Layer::new(&layer, w)], DEFAULT_THRESHOLD, &mut full).unwrap();
            let ones = JointMask::uniform(6, 1.0);
            blend(&rest, &[Layer::new(&base, 1.0), Layer::masked(&layer, w, ones.weights())], DEFAULT_THRESHOLD, &mut out).unwrap();
            prop_assert_eq!(&out, &full);
        }
    }
}
