//! Automatic skin weights from the distance of each vertex to each bone segment.

use glam::Vec3;

use crate::error::{Error, Result};
use crate::skin::Influences;

/// A bone as a segment from its joint to its child (or tip), with its palette index and the index
/// of its parent bone in the same list.
#[derive(Clone, Copy, Debug)]
pub struct BoneSegment {
    /// Palette entry the segment's vertices are bound to.
    pub palette_index: u16,
    /// Start of the bone, model space.
    pub head: Vec3,
    /// End of the bone, model space.
    pub tail: Vec3,
    /// Index of the parent bone in the same list, if any.
    pub parent: Option<usize>,
}

/// Distance from `p` to the segment `[a, b]`.
pub(crate) fn segment_distance(p: Vec3, a: Vec3, b: Vec3) -> f32 {
    let ab = b - a;
    let len2 = ab.length_squared();
    let t = if len2 > 0.0 {
        ((p - a).dot(ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    p.distance(a + ab * t)
}

/// Weights `w ∝ (d_min / d)^falloff` over the `width` nearest bones, then normalised.
///
/// Distances are taken relative to the vertex's nearest bone (`d_min`), so that the blend between
/// two bones depends on how much farther the second one is, not on the limb's thickness: a vertex
/// equidistant from two bones (at a joint) gets half of each, and one twice as far from its second
/// bone gets `2^-falloff` of it. Higher `falloff` gives tighter, more rigid joints.
///
/// Pure distance lets a bone capture surface it merely passes near (an arm hanging beside the
/// chest). `home`, when given, names for each vertex the bone it belongs to (a segmentation, e.g.
/// the limb a mesh part was modelled for); the vertex is then weighted only among that bone, its
/// parent and its children.
pub fn distance_weights(
    positions: &[Vec3],
    home: Option<&[usize]>,
    bones: &[BoneSegment],
    width: usize,
    falloff: f32,
) -> Result<Influences> {
    if bones.is_empty() {
        return Err(Error::invalid("bones", "no bone segments given"));
    }
    if !(falloff.is_finite() && falloff > 0.0) {
        return Err(Error::invalid(
            "falloff",
            format!("{falloff} is not a positive number"),
        ));
    }
    if let Some(i) = bones
        .iter()
        .position(|b| !(b.head.is_finite() && b.tail.is_finite()))
    {
        return Err(Error::invalid(format!("bone {i}"), "segment is not finite"));
    }
    if let Some(i) = bones
        .iter()
        .position(|b| b.parent.is_some_and(|p| p >= bones.len()))
    {
        return Err(Error::invalid(
            format!("bone {i}"),
            "parent index is out of range",
        ));
    }
    if let Some(home) = home {
        if home.len() != positions.len() {
            return Err(Error::invalid(
                "home",
                format!(
                    "has {} entries for {} vertices",
                    home.len(),
                    positions.len()
                ),
            ));
        }
        if let Some(v) = home.iter().position(|&b| b >= bones.len()) {
            return Err(Error::invalid(
                format!("vertex {v}"),
                format!("home bone {} is out of range", home[v]),
            ));
        }
    }
    let width = width.clamp(1, bones.len());
    let palette_len = bones
        .iter()
        .map(|b| b.palette_index as usize + 1)
        .max()
        .unwrap_or(0);
    let mut joints = Vec::with_capacity(positions.len() * width);
    let mut weights = Vec::with_capacity(positions.len() * width);
    let mut nearest: Vec<(f32, u16)> = Vec::with_capacity(bones.len());
    for (v, &p) in positions.iter().enumerate() {
        if !p.is_finite() {
            return Err(Error::invalid(
                format!("vertex {v}"),
                "position is not finite",
            ));
        }
        nearest.clear();
        let candidates = bones.iter().enumerate().filter(|&(i, b)| match home {
            None => true,
            Some(home) => {
                let h = home[v];
                i == h || bones[h].parent == Some(i) || b.parent == Some(h)
            }
        });
        nearest.extend(
            candidates.map(|(_, b)| (segment_distance(p, b.head, b.tail), b.palette_index)),
        );
        // Ties broken by palette index so that the result does not depend on sort stability.
        nearest.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let d_min = nearest[0].0.max(1e-6);
        for k in 0..width {
            // Fewer candidates than `width`: pad with zero weights.
            let (d, j) = nearest
                .get(k)
                .copied()
                .unwrap_or((f32::INFINITY, nearest[0].1));
            joints.push(j);
            weights.push((d_min / d.max(1e-6)).powf(falloff));
        }
    }
    Influences::new(width, joints, weights, palette_len)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn joint_vertices_split_evenly_and_mid_bone_vertices_stay_rigid() {
        let bones = [
            BoneSegment {
                palette_index: 0,
                head: Vec3::ZERO,
                tail: Vec3::X,
                parent: None,
            },
            BoneSegment {
                palette_index: 1,
                head: Vec3::X,
                tail: Vec3::X * 2.0,
                parent: Some(0),
            },
            BoneSegment {
                palette_index: 2,
                head: Vec3::X * 2.0,
                tail: Vec3::X * 3.0,
                parent: Some(1),
            },
        ];
        // At the joint (x = 1, off-axis by 0.1): both segments are at distance 0.1.
        let at_joint = Vec3::new(1.0, 0.1, 0.0);
        // Mid first bone: distance 0.1 to bone 0 and sqrt(0.5² + 0.1²) to bone 1.
        let mid = Vec3::new(0.5, 0.1, 0.0);
        let inf = distance_weights(&[at_joint, mid], None, &bones, 2, 4.0).unwrap();
        let w = inf.weights();
        assert!((w[0] - 0.5).abs() < 1e-6 && (w[1] - 0.5).abs() < 1e-6);
        let ratio = (0.1f32 / (0.25f32 + 0.01).sqrt()).powi(4);
        assert!((w[3] - ratio / (1.0 + ratio)).abs() < 1e-6, "{w:?}");
        assert!(distance_weights(&[Vec3::NAN], None, &bones, 2, 4.0).is_err());
        // At x = 2.9, homed on bone 0: bone 2 is not a neighbour of bone 0, so only 0 and 1 count.
        let far = Vec3::new(2.9, 0.1, 0.0);
        let homed = distance_weights(&[far], Some(&[0]), &bones, 3, 4.0).unwrap();
        assert_eq!(&homed.joints()[..2], &[1, 0]);
        assert_eq!(homed.weights()[2], 0.0);
    }
}
