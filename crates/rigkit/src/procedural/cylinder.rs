//! A skinned open cylinder along +Y over a straight chain of bones: the classic subject for
//! comparing skinning methods, because twisting it shows linear blending's collapse.

use glam::{Affine3A, Quat, Vec3};

use crate::error::{Error, Result};
use crate::io::Asset;
use crate::math::Transform;
use crate::skeleton::{JointDef, Skeleton};
use crate::skin::{Influences, Skin, SkinnedMesh};

/// Parameters of the cylinder. Every field is explicit so that a reference script (Blender, the
/// demo) can rebuild the identical shape.
///
/// Geometry: `rings` rings of `segments` vertices, ring `k` at height `y = k·length/(rings-1)`,
/// vertex `s` at angle `θ = 2πs/segments` measured from +X towards +Z:
/// `(radius·cos θ, y, radius·sin θ)`, normal `(cos θ, 0, sin θ)`. Vertex index `k·segments + s`.
/// Triangles wind counter-clockwise seen from outside; the ends are open.
///
/// Skeleton: `bones` joints named `bone0..`, joint `i` at height `i·h` (`h = length/bones`), each a
/// child of the previous; bone `i` spans `[i·h, (i+1)·h]`. Rest pose is the bind pose.
///
/// Weights (two influences per vertex, one when `bones == 1`): each bone's weight is a smoothstep
/// hat around its midpoint `cᵢ = (i+½)·h`, `wᵢ(y) = s(1 - |y - cᵢ|/h)` with `s(x) = 3x² - 2x³`
/// for `x > 0` (else 0). Neighbouring hats sum to exactly 1 between midpoints (`s(u) + s(1-u) = 1`),
/// so at a joint the two bones weigh ½ each, and below the first / above the last midpoint the
/// end bone has weight 1.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cylinder {
    /// Rings of vertices along the length.
    pub rings: usize,
    /// Vertices per ring.
    pub segments: usize,
    /// Radius, metres.
    pub radius: f32,
    /// Length, metres.
    pub length: f32,
    /// Bones along the length.
    pub bones: usize,
}

impl Cylinder {
    /// The shape of the demo and of the Blender reference: 9,664 vertices, 3 bones of 1 m; ring
    /// 50 lies on joint 1 and ring 100 on joint 2.
    pub const DEMO: Cylinder = Cylinder {
        rings: 151,
        segments: 64,
        radius: 0.25,
        length: 3.0,
        bones: 3,
    };

    fn check(&self) -> Result<()> {
        let ok = self.rings >= 2
            && self.segments >= 3
            && self.bones >= 1
            && self.bones < u16::MAX as usize
            && self
                .rings
                .checked_mul(self.segments)
                .is_some_and(|n| n < u32::MAX as usize)
            && self.radius.is_finite()
            && self.radius > 0.0
            && self.length.is_finite()
            && self.length > 0.0;
        if ok {
            Ok(())
        } else {
            Err(Error::invalid(
                "cylinder",
                format!("{self:?} needs rings ≥ 2, segments ≥ 3, 1 ≤ bones < 65535, positive finite radius and length"),
            ))
        }
    }

    /// Vertices of the mesh (`rings * segments`).
    pub fn vertex_count(&self) -> usize {
        self.rings * self.segments
    }

    fn bone_length(&self) -> f32 {
        self.length / self.bones as f32
    }

    /// Local rest transform of joint `i`: one bone length up from its parent.
    fn rest(&self, i: usize) -> Transform {
        Transform::from_translation(if i == 0 {
            Vec3::ZERO
        } else {
            Vec3::Y * self.bone_length()
        })
    }

    /// Vertex indices of ring `k`.
    pub fn ring(&self, k: usize) -> std::ops::Range<usize> {
        k * self.segments..(k + 1) * self.segments
    }

    /// The ring lying exactly on joint `j`, if the ring spacing puts one there.
    pub fn ring_at_joint(&self, j: usize) -> Option<usize> {
        let steps = (self.rings - 1) * j;
        (j < self.bones && steps.is_multiple_of(self.bones)).then(|| steps / self.bones)
    }

    /// Skeleton, skin and mesh as an [`Asset`] (one skinned primitive, no clips), so that
    /// [`Asset::skin_meshes`] deforms it like a loaded file.
    pub fn asset(&self) -> Result<Asset> {
        self.check()?;
        let h = self.bone_length();
        let joints = (0..self.bones)
            .map(|i| JointDef {
                name: format!("bone{i}"),
                parent: i.checked_sub(1),
                rest: self.rest(i),
            })
            .collect();
        let skeleton = Skeleton::new(joints)?;
        let inverse_binds = (0..self.bones)
            .map(|i| Affine3A::from_translation(-Vec3::Y * (i as f32 * h)))
            .collect();
        let skin = Skin::new(
            "cylinder",
            (0..self.bones as u32).collect(),
            inverse_binds,
            self.bones,
        )?;

        let (mut positions, mut normals) = (
            Vec::with_capacity(self.vertex_count()),
            Vec::with_capacity(self.vertex_count()),
        );
        let width = self.bones.min(2);
        let (mut joint_ids, mut weights) = (Vec::new(), Vec::new());
        for k in 0..self.rings {
            let y = k as f32 * self.length / (self.rings - 1) as f32;
            let (js, ws) = self.weights_at(y);
            for s in 0..self.segments {
                let theta = std::f32::consts::TAU * s as f32 / self.segments as f32;
                let n = Vec3::new(theta.cos(), 0.0, theta.sin());
                positions.push(Vec3::new(self.radius * n.x, y, self.radius * n.z));
                normals.push(n);
                joint_ids.extend_from_slice(&js[..width]);
                weights.extend_from_slice(&ws[..width]);
            }
        }
        let influences = Influences::new(width, joint_ids, weights, self.bones)?;
        let seg = self.segments as u32;
        let mut indices = Vec::with_capacity((self.rings - 1) * self.segments * 6);
        for k in 0..self.rings as u32 - 1 {
            for s in 0..seg {
                let (a, d) = (k * seg + s, k * seg + (s + 1) % seg);
                let (b, c) = (a + seg, d + seg);
                indices.extend_from_slice(&[a, b, c, a, c, d]);
            }
        }
        let mesh = SkinnedMesh {
            name: "cylinder".into(),
            node: 0,
            mesh: 0,
            primitive: 0,
            skin: Some(0),
            positions,
            normals,
            indices,
            influences,
        };
        Ok(Asset {
            source: "procedural cylinder".into(),
            skeleton,
            skins: vec![skin],
            meshes: vec![mesh],
            clips: Vec::new(),
            bvh: None,
            extras: None,
        })
    }

    /// The two bones whose hats cover height `y` and their weights (see the type's docs).
    fn weights_at(&self, y: f32) -> ([u16; 2], [f32; 2]) {
        let h = self.bone_length();
        let last = self.bones - 1;
        // Bone whose midpoint is at or below y, clamped to the chain.
        let u = y / h - 0.5;
        if u <= 0.0 || last == 0 {
            return ([0, 0], [1.0, 0.0]);
        }
        let i = (u.floor() as usize).min(last);
        if i == last {
            return ([last as u16, 0], [1.0, 0.0]);
        }
        let f = u - i as f32;
        let s = |x: f32| x * x * (3.0 - 2.0 * x);
        ([i as u16, i as u16 + 1], [s(1.0 - f), s(f)])
    }

    /// A local pose that bends joint 1 by `bend` radians about +Z and twists the last joint by
    /// `twist` about its bone's own axis (+Y). Needs `bones ≥ 3` so that the two are apart.
    pub fn bend_twist_pose(&self, bend: f32, twist: f32) -> Result<Vec<Transform>> {
        self.check()?;
        if self.bones < 3 {
            return Err(Error::invalid(
                "cylinder pose",
                format!(
                    "bending and twisting needs 3 bones, the cylinder has {}",
                    self.bones
                ),
            ));
        }
        let mut pose: Vec<Transform> = (0..self.bones).map(|i| self.rest(i)).collect();
        pose[1].rotation = Quat::from_rotation_z(bend);
        pose[self.bones - 1].rotation = Quat::from_rotation_y(twist);
        Ok(pose)
    }

    /// The pose of the classic artifact: bent 90°, twisted 180°.
    pub fn demo_pose(&self) -> Result<Vec<Transform>> {
        self.bend_twist_pose(std::f32::consts::FRAC_PI_2, std::f32::consts::PI)
    }
}
