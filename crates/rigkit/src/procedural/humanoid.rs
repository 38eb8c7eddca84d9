//! A procedural humanoid: a 19-joint skeleton with a capsule for each bone, skinned with
//! distance-based weights. It needs no asset, so the demo, the quick-start and the benchmarks can
//! run anywhere.

use std::f32::consts::PI;

use glam::{Affine3A, Quat, Vec3};

use crate::error::Result;
use crate::math::Transform;
use crate::pose::rest_model_pose;
use crate::skeleton::{JointDef, Skeleton};
use crate::skin::{distance_weights, segment_distance, BoneSegment, Skin, SkinnedMesh};

/// A character built by code: skeleton, one skin over every joint, one mesh.
#[derive(Clone, Debug)]
pub struct Character {
    /// The skeleton.
    pub skeleton: Skeleton,
    /// The skin binding the mesh to the skeleton.
    pub skin: Skin,
    /// The skinned mesh.
    pub mesh: SkinnedMesh,
}

impl Character {
    /// How much the left elbow's ring of vertices keeps its girth: the mean distance of the
    /// ring's `posed` vertices from the forearm axis (of the model pose `model`) over the same at
    /// rest. 1 keeps the volume; LBS's candy-wrapper collapse is well below. NaN when the
    /// skeleton has no `forearm.l` / `upper_arm.l` or `model` is too short.
    pub fn elbow_ring_ratio(&self, posed: &[Vec3], model: &[Affine3A]) -> f32 {
        let (Some(fore), Some(upper)) = (
            self.skeleton.find("forearm.l"),
            self.skeleton.find("upper_arm.l"),
        ) else {
            return f32::NAN;
        };
        let Some(m) = model.get(fore) else {
            return f32::NAN;
        };
        let rest = rest_model_pose(&self.skeleton);
        let elbow_rest = Vec3::from(rest[fore].translation);
        let axis_rest = (elbow_rest - Vec3::from(rest[upper].translation)).normalize();
        let elbow = Vec3::from(m.translation);
        let axis = Vec3::from(m.matrix3 * glam::Vec3A::from(axis_rest)).normalize();
        let radial = |p: Vec3, o: Vec3, a: Vec3| (p - o - a * (p - o).dot(a)).length();
        let (mut before, mut after) = (0.0, 0.0);
        for (&p0, &p1) in self.mesh.positions.iter().zip(posed) {
            let along = (p0 - elbow_rest).dot(axis_rest);
            let r0 = radial(p0, elbow_rest, axis_rest);
            if along.abs() < 0.008 && r0 > 0.03 && r0 < 0.06 {
                before += r0;
                after += radial(p1, elbow, axis);
            }
        }
        after / before
    }

    /// The character as an [`crate::io::Asset`] without clips, for code that takes loaded files.
    pub fn into_asset(self, source: &str) -> crate::io::Asset {
        crate::io::Asset {
            source: source.into(),
            skeleton: self.skeleton,
            skins: vec![self.skin],
            meshes: vec![self.mesh],
            clips: Vec::new(),
            bvh: None,
            extras: None,
        }
    }
}

/// One bone of the humanoid: joint name, parent, offset from the parent (metres, Y up, facing +Z),
/// the vector from the joint to the end of its capsule, and the capsule radius.
struct BoneSpec {
    name: &'static str,
    parent: Option<usize>,
    offset: Vec3,
    tip: Vec3,
    radius: f32,
}

const fn bone(
    name: &'static str,
    parent: Option<usize>,
    offset: [f32; 3],
    tip: [f32; 3],
    radius: f32,
) -> BoneSpec {
    BoneSpec {
        name,
        parent,
        offset: Vec3::from_array(offset),
        tip: Vec3::from_array(tip),
        radius,
    }
}

/// Joints parents-first. Arms hang along -Y, legs too; feet point along +Z.
const BONES: [BoneSpec; 19] = [
    bone("hips", None, [0.0, 1.0, 0.0], [0.0, 0.12, 0.0], 0.13),
    bone("spine", Some(0), [0.0, 0.12, 0.0], [0.0, 0.2, 0.0], 0.14),
    bone("chest", Some(1), [0.0, 0.2, 0.0], [0.0, 0.2, 0.0], 0.15),
    bone("neck", Some(2), [0.0, 0.2, 0.0], [0.0, 0.1, 0.0], 0.05),
    bone("head", Some(3), [0.0, 0.1, 0.0], [0.0, 0.18, 0.0], 0.1),
    bone(
        "upper_arm.l",
        Some(2),
        [0.2, 0.14, 0.0],
        [0.0, -0.28, 0.0],
        0.05,
    ),
    bone(
        "forearm.l",
        Some(5),
        [0.0, -0.28, 0.0],
        [0.0, -0.25, 0.0],
        0.045,
    ),
    bone(
        "hand.l",
        Some(6),
        [0.0, -0.25, 0.0],
        [0.0, -0.1, 0.0],
        0.035,
    ),
    bone(
        "upper_arm.r",
        Some(2),
        [-0.2, 0.14, 0.0],
        [0.0, -0.28, 0.0],
        0.05,
    ),
    bone(
        "forearm.r",
        Some(8),
        [0.0, -0.28, 0.0],
        [0.0, -0.25, 0.0],
        0.045,
    ),
    bone(
        "hand.r",
        Some(9),
        [0.0, -0.25, 0.0],
        [0.0, -0.1, 0.0],
        0.035,
    ),
    bone(
        "thigh.l",
        Some(0),
        [0.1, -0.04, 0.0],
        [0.0, -0.42, 0.0],
        0.07,
    ),
    bone(
        "shin.l",
        Some(11),
        [0.0, -0.42, 0.0],
        [0.0, -0.42, 0.0],
        0.055,
    ),
    bone(
        "foot.l",
        Some(12),
        [0.0, -0.42, 0.0],
        [0.0, -0.06, 0.12],
        0.045,
    ),
    bone(
        "toe.l",
        Some(13),
        [0.0, -0.06, 0.12],
        [0.0, 0.0, 0.06],
        0.035,
    ),
    bone(
        "thigh.r",
        Some(0),
        [-0.1, -0.04, 0.0],
        [0.0, -0.42, 0.0],
        0.07,
    ),
    bone(
        "shin.r",
        Some(15),
        [0.0, -0.42, 0.0],
        [0.0, -0.42, 0.0],
        0.055,
    ),
    bone(
        "foot.r",
        Some(16),
        [0.0, -0.42, 0.0],
        [0.0, -0.06, 0.12],
        0.045,
    ),
    bone(
        "toe.r",
        Some(17),
        [0.0, -0.06, 0.12],
        [0.0, 0.0, 0.06],
        0.035,
    ),
];

/// How finely the capsules are tessellated.
#[derive(Clone, Copy, Debug)]
pub struct HumanoidDetail {
    /// Vertices around each capsule.
    pub segments: usize,
    /// Distance between rings along a capsule, metres.
    pub ring_spacing: f32,
    /// Rings in each hemispherical end cap.
    pub cap_rings: usize,
}

impl Default for HumanoidDetail {
    /// About 17,000 vertices.
    fn default() -> Self {
        HumanoidDetail {
            segments: 32,
            ring_spacing: 0.015,
            cap_rings: 6,
        }
    }
}

/// Builds the humanoid. Weights: 4 influences, [`distance_weights`] with falloff 8 (a compromise
/// between smooth joints and limbs that stay rigid away from them), each capsule's vertices homed
/// on its bone so that an arm does not capture the chest it hangs beside, and blended with a
/// parent or child bone only across a joint that lies inside the parent's capsule.
pub fn humanoid(detail: HumanoidDetail) -> Result<Character> {
    let joints = BONES
        .iter()
        .map(|b| JointDef {
            name: b.name.to_string(),
            parent: b.parent,
            rest: Transform::from_translation(b.offset),
        })
        .collect();
    let skeleton = Skeleton::new(joints)?;
    let model = rest_model_pose(&skeleton);
    let mut positions = Vec::new();
    let mut normals = Vec::new();
    let mut indices = Vec::new();
    let mut segments = Vec::with_capacity(BONES.len());
    let mut home = Vec::new();
    for (j, b) in BONES.iter().enumerate() {
        let head = Vec3::from(model[j].translation);
        let tail = head + b.tip;
        // A bone blends with its parent only where their joint lies inside the parent's capsule
        // (spine, neck, hips to thighs). The shoulders stand outside the chest, so the arms turn
        // rigidly there instead of dragging the side of the chest with them.
        let parent = b.parent.filter(|&p| {
            let s: &BoneSegment = &segments[p];
            segment_distance(head, s.head, s.tail) <= BONES[p].radius
        });
        segments.push(BoneSegment {
            palette_index: j as u16,
            head,
            tail,
            parent,
        });
        capsule(
            head,
            tail,
            b.radius,
            detail,
            &mut positions,
            &mut normals,
            &mut indices,
        );
        home.resize(positions.len(), j);
    }
    let influences = distance_weights(&positions, Some(&home), &segments, 4, 8.0)?;
    let inverse_binds: Vec<Affine3A> = model.iter().map(Affine3A::inverse).collect();
    let skin = Skin::new(
        "humanoid",
        (0..BONES.len() as u32).collect(),
        inverse_binds,
        skeleton.len(),
    )?;
    let mesh = SkinnedMesh {
        name: "humanoid".into(),
        node: 0,
        mesh: 0,
        primitive: 0,
        skin: Some(0),
        positions,
        normals,
        indices,
        influences,
    };
    Ok(Character {
        skeleton,
        skin,
        mesh,
    })
}

/// Appends a capsule around the segment `a → b`: a tube of rings every `ring_spacing`, closed by
/// two hemispheres, with outward normals and counter-clockwise triangles seen from outside.
fn capsule(
    a: Vec3,
    b: Vec3,
    radius: f32,
    detail: HumanoidDetail,
    positions: &mut Vec<Vec3>,
    normals: &mut Vec<Vec3>,
    indices: &mut Vec<u32>,
) {
    let axis = (b - a).normalize_or(Vec3::Y);
    let length = a.distance(b);
    let (u, v) = axis.any_orthonormal_pair();
    let tube_rings = ((length / detail.ring_spacing).ceil() as usize).max(1);
    // Ring profile from the `a` pole to the `b` pole: (axial position, radial scale, axial normal).
    let mut profile: Vec<(f32, f32, f32)> = Vec::new();
    for k in 1..=detail.cap_rings {
        let phi = PI / 2.0 * (1.0 - k as f32 / (detail.cap_rings + 1) as f32);
        profile.push((-radius * phi.sin(), phi.cos(), -phi.sin()));
    }
    for k in 0..=tube_rings {
        profile.push((length * k as f32 / tube_rings as f32, 1.0, 0.0));
    }
    for k in (1..=detail.cap_rings).rev() {
        let phi = PI / 2.0 * (1.0 - k as f32 / (detail.cap_rings + 1) as f32);
        profile.push((length + radius * phi.sin(), phi.cos(), phi.sin()));
    }
    let base = positions.len() as u32;
    let n = detail.segments.max(3);
    for &(along, scale, axial) in &profile {
        for s in 0..n {
            let angle = 2.0 * PI * s as f32 / n as f32;
            let radial = u * angle.cos() + v * angle.sin();
            positions.push(a + axis * along + radial * (radius * scale));
            normals.push((radial * scale + axis * axial).normalize());
        }
    }
    let ring = |r: usize, s: usize| base + (r * n + s % n) as u32;
    for r in 0..profile.len() - 1 {
        for s in 0..n {
            let (p0, p1, p2, p3) = (
                ring(r, s),
                ring(r, s + 1),
                ring(r + 1, s),
                ring(r + 1, s + 1),
            );
            indices.extend_from_slice(&[p0, p1, p3, p0, p3, p2]);
        }
    }
    // Poles.
    let last = profile.len() - 1;
    let pole_a = positions.len() as u32;
    positions.push(a - axis * radius);
    normals.push(-axis);
    let pole_b = pole_a + 1;
    positions.push(b + axis * radius);
    normals.push(axis);
    for s in 0..n {
        indices.extend_from_slice(&[pole_a, ring(0, s + 1), ring(0, s)]);
        indices.extend_from_slice(&[pole_b, ring(last, s), ring(last, s + 1)]);
    }
}

/// A rest-relative pose that raises the left arm sideways and twists the forearm by `twist`
/// radians about its own axis: the case where linear blend skinning collapses the elbow.
pub fn twisted_arm_pose(skeleton: &Skeleton, twist: f32) -> Vec<Transform> {
    let mut pose = skeleton.rest_pose().to_vec();
    if let (Some(upper), Some(fore)) = (skeleton.find("upper_arm.l"), skeleton.find("forearm.l")) {
        pose[upper].rotation = Quat::from_rotation_z(PI / 2.0);
        pose[fore].rotation = Quat::from_rotation_y(twist);
    }
    pose
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn humanoid_has_the_promised_size_and_closed_capsules() {
        let c = humanoid(HumanoidDetail::default()).unwrap();
        assert!(c.skeleton.len() >= 15);
        assert!(c.mesh.vertex_count() >= 5000, "{}", c.mesh.vertex_count());
        assert_eq!(c.mesh.influences.vertex_count(), c.mesh.vertex_count());
        // Each capsule is a closed surface: every edge is shared by exactly two triangles.
        let mut edges = std::collections::HashMap::new();
        for t in c.mesh.indices.chunks_exact(3) {
            for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                *edges.entry((a.min(b), a.max(b))).or_insert(0) += 1;
            }
        }
        assert!(edges.values().all(|&n| n == 2));
        assert!(c
            .mesh
            .normals
            .iter()
            .all(|n| (n.length() - 1.0).abs() < 1e-5));
    }
}
