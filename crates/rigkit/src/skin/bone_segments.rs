//! Bone segments of a skin in its bind pose, in the mesh's space, for automatic weights.

use glam::Vec3;

use super::{BoneSegment, Skin};
use crate::skeleton::Skeleton;

/// One segment per palette entry of `skin`, in the space of the skinned mesh's bind-pose
/// vertices: the head is where the joint sits at bind (the inverse of its inverse bind matrix
/// applied to the origin); the tail is the mean of the heads of its children in the skin, or,
/// for a joint with none, its head moved on along its parent's direction by half the parent's
/// length (a point when it has no parent in the skin either). `parent` is the nearest ancestor
/// in the skin.
pub fn bind_segments(skeleton: &Skeleton, skin: &Skin) -> Vec<BoneSegment> {
    let heads: Vec<Vec3> = skin
        .inverse_binds
        .iter()
        .map(|m| Vec3::from(m.inverse().translation))
        .collect();
    let mut entry_of = vec![usize::MAX; skeleton.len()];
    for (k, &j) in skin.joints.iter().enumerate() {
        if entry_of[j as usize] == usize::MAX {
            entry_of[j as usize] = k;
        }
    }
    let parent_entry = |k: usize| {
        let mut j = skeleton.parent(skin.joints[k] as usize);
        while let Some(p) = j {
            if entry_of[p] != usize::MAX {
                return Some(entry_of[p]);
            }
            j = skeleton.parent(p);
        }
        None
    };
    let parents: Vec<Option<usize>> = (0..skin.joints.len()).map(parent_entry).collect();
    let mut child_sum = vec![Vec3::ZERO; heads.len()];
    let mut child_count = vec![0u32; heads.len()];
    for (k, p) in parents.iter().enumerate() {
        if let Some(p) = *p {
            child_sum[p] += heads[k];
            child_count[p] += 1;
        }
    }
    (0..heads.len())
        .map(|k| {
            let tail = if child_count[k] > 0 {
                child_sum[k] / child_count[k] as f32
            } else if let Some(p) = parents[k] {
                heads[k] + (heads[k] - heads[p]) * 0.5
            } else {
                heads[k]
            };
            BoneSegment {
                palette_index: k as u16,
                head: heads[k],
                tail,
                parent: parents[k],
            }
        })
        .collect()
}
