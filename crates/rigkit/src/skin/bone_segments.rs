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

/// The segments whose palette entry `used` marks, with each parent moved to its nearest kept
/// ancestor: for rebinding a file whose skin lists control bones (IK targets, slots) that its
/// weights never use and that should not pull the surface.
pub fn deforming_segments(segments: &[BoneSegment], used: &[bool]) -> Vec<BoneSegment> {
    let keep = |s: &BoneSegment| used.get(s.palette_index as usize).copied().unwrap_or(false);
    let mut new_index = vec![usize::MAX; segments.len()];
    let mut out = Vec::new();
    for (i, s) in segments.iter().enumerate() {
        if keep(s) {
            new_index[i] = out.len();
            out.push(*s);
        }
    }
    for s in out.iter_mut() {
        let mut p = s.parent;
        while let Some(q) = p {
            if new_index[q] != usize::MAX {
                break;
            }
            p = segments[q].parent;
        }
        s.parent = p.map(|q| new_index[q]);
    }
    out
}

/// Which of `palette_len` entries some vertex of `influences` weighs above zero.
pub fn used_entries<'a>(
    influences: impl IntoIterator<Item = &'a super::Influences>,
    palette_len: usize,
) -> Vec<bool> {
    let mut used = vec![false; palette_len];
    for inf in influences {
        for (&j, &w) in inf.joints().iter().zip(inf.weights()) {
            if w > 0.0 && (j as usize) < palette_len {
                used[j as usize] = true;
            }
        }
    }
    used
}
