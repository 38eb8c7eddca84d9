//! Automatic skin weights from the distance of each vertex to each bone segment.

use glam::Vec3;

use crate::error::{Error, Result};
use crate::skin::Influences;

/// A bone as a segment from its joint to its child (or tip), with its palette index.
#[derive(Clone, Copy, Debug)]
pub struct BoneSegment {
    pub palette_index: u16,
    pub head: Vec3,
    pub tail: Vec3,
}

/// Distance from `p` to the segment `[a, b]`.
fn segment_distance(p: Vec3, a: Vec3, b: Vec3) -> f32 {
    let ab = b - a;
    let len2 = ab.length_squared();
    let t = if len2 > 0.0 { ((p - a).dot(ab) / len2).clamp(0.0, 1.0) } else { 0.0 };
    p.distance(a + ab * t)
}

/// Weights `w ∝ (d_min / d)^falloff` over the `width` nearest bones, then normalised.
///
/// Distances are taken relative to the vertex's nearest bone (`d_min`), so that the blend between
/// two bones depends on how much farther the second one is, not on the limb's thickness: a vertex
/// equidistant from two bones (at a joint) gets half of each, and one twice as far from its second
/// bone gets `2^-falloff` of it. Higher `falloff` gives tighter, more rigid joints.
pub fn distance_weights(positions: &[Vec3], bones: &[BoneSegment], width: usize, falloff: f32) -> Result<Influences> {
    if bones.is_empty() {
        return Err(Error::invalid("bones", "no bone segments given"));
    }
    if !(falloff.is_finite() && falloff > 0.0) {
        return Err(Error::invalid("falloff", format!("{falloff} is not a positive number")));
    }
    if let Some(i) = bones.iter().position(|b| !(b.head.is_finite() && b.tail.is_finite())) {
        return Err(Error::invalid(format!("bone {i}"), "segment is not finite"));
    }
    let width = width.clamp(1, bones.len());
    let palette_len = bones.iter().map(|b| b.palette_index as usize + 1).max().unwrap_or(0);
    let mut joints = Vec::with_capacity(positions.len() * width);
    let mut weights = Vec::with_capacity(positions.len() * width);
    let mut nearest: Vec<(f32, u16)> = Vec::with_capacity(bones.len());
    for (v, &p) in positions.iter().enumerate() {
        if !p.is_finite() {
            return Err(Error::invalid(format!("vertex {v}"), "position is not finite"));
        }
        nearest.clear();
        nearest.extend(bones.iter().map(|b| (segment_distance(p, b.head, b.tail), b.palette_index)));
        // Ties broken by palette index so that the result does not depend on sort stability.
        nearest.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let d_min = nearest[0].0.max(1e-6);
        for &(d, j) in &nearest[..width] {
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
            BoneSegment { palette_index: 0, head: Vec3::ZERO, tail: Vec3::X },
            BoneSegment { palette_index: 1, head: Vec3::X, tail: Vec3::X * 2.0 },
        ];
        // At the joint (x = 1, off-axis by 0.1): both segments are at distance 0.1.
        let at_joint = Vec3::new(1.0, 0.1, 0.0);
        // Mid first bone: distance 0.1 to bone 0 and sqrt(0.5² + 0.1²) to bone 1.
        let mid = Vec3::new(0.5, 0.1, 0.0);
        let inf = distance_weights(&[at_joint, mid], &bones, 2, 4.0).unwrap();
        let w = inf.weights();
        assert!((w[0] - 0.5).abs() < 1e-6 && (w[1] - 0.5).abs() < 1e-6);
        let ratio = (0.1f32 / (0.25f32 + 0.01).sqrt()).powi(4);
        assert!((w[3] - ratio / (1.0 + ratio)).abs() < 1e-6, "{w:?}");
        assert!(distance_weights(&[Vec3::NAN], &bones, 2, 4.0).is_err());
    }
}
