//! The ragdoll description: one rigid body per simulated bone and one joint per body with a parent
//! body. It is plain data (JSON through serde) so that a person can edit shapes, masses and limits
//! and hand the file back; [`RagdollDesc::validate`] checks what the simulator relies on.
//!
//! Frames: a body's frame is its bone's rest model transform without scale (so writing the
//! simulated pose back to the skeleton is one matrix product). Shapes are placed in that frame.
//! Units are the model's (metres for glTF), kilograms and seconds.

use std::f32::consts::PI;
use std::path::Path;

use glam::{Quat, Vec3};
use rigkit::{Error, Result};
use serde::{Deserialize, Serialize};

/// Version written in every description; files of another version are refused.
pub const FORMAT_VERSION: u32 = 1;

/// A collision and mass shape in its body's frame.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum Shape {
    /// A capsule along the shape frame's Y axis: a cylinder of `2 * half_length` capped by two
    /// hemispheres of `radius`.
    Capsule {
        /// Radius of the cylinder and caps, model units.
        radius: f32,
        /// Half the cylinder's length, model units.
        half_length: f32,
    },
    /// A box of the given half extents along the shape frame's axes.
    Box {
        /// Half extents along X, Y, Z, model units.
        half_extents: [f32; 3],
    },
}

impl Shape {
    /// Volume of the shape.
    pub fn volume(&self) -> f32 {
        match *self {
            Shape::Capsule {
                radius,
                half_length,
            } => PI * radius * radius * 2.0 * half_length + 4.0 / 3.0 * PI * radius.powi(3),
            Shape::Box { half_extents: h } => 8.0 * h[0] * h[1] * h[2],
        }
    }

    /// Principal moments of inertia about the shape's centre, along its frame's axes, for a
    /// solid of uniform density and the given mass.
    pub fn principal_inertia(&self, mass: f32) -> [f32; 3] {
        match *self {
            Shape::Capsule {
                radius: r,
                half_length: h,
            } => {
                // Cylinder of height 2h plus two hemispheres, each hemisphere's inertia moved
                // from its own centre of mass (3r/8 from the flat face) to the capsule's centre.
                let vol_c = PI * r * r * 2.0 * h;
                let vol_s = 4.0 / 3.0 * PI * r.powi(3);
                let density = mass / (vol_c + vol_s);
                let mc = density * vol_c;
                let ms = density * vol_s;
                let len = 2.0 * h;
                let axial = mc * r * r / 2.0 + ms * 2.0 * r * r / 5.0;
                let transverse = mc * (r * r / 4.0 + len * len / 12.0)
                    + ms * (2.0 * r * r / 5.0 + len * len / 4.0 + 3.0 * len * r / 8.0);
                [transverse, axial, transverse]
            }
            Shape::Box { half_extents: h } => {
                let (x, y, z) = (2.0 * h[0], 2.0 * h[1], 2.0 * h[2]);
                [
                    mass * (y * y + z * z) / 12.0,
                    mass * (x * x + z * z) / 12.0,
                    mass * (x * x + y * y) / 12.0,
                ]
            }
        }
    }

    /// Lowest extent of the shape along world -Y when the shape frame has the given rotation
    /// (a support distance: the centre's height minus this is the shape's lowest point).
    pub fn support_down(&self, rotation: Quat) -> f32 {
        match *self {
            Shape::Capsule {
                radius,
                half_length,
            } => (rotation * Vec3::Y).y.abs() * half_length + radius,
            Shape::Box { half_extents: h } => {
                let m = glam::Mat3::from_quat(rotation);
                (m.x_axis.y.abs() * h[0]) + (m.y_axis.y.abs() * h[1]) + (m.z_axis.y.abs() * h[2])
            }
        }
    }
}

/// One rigid body of the ragdoll.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BodyDesc {
    /// Name of the bone the body drives.
    pub bone: String,
    /// Index of that bone in the skeleton (checked against `bone` when the ragdoll is built).
    pub bone_index: usize,
    /// The body this one hangs from, by index into `bodies` (None for the root body).
    pub parent: Option<usize>,
    /// Collision and mass shape, in the body frame.
    pub shape: Shape,
    /// Shape centre in the body frame.
    pub center: [f32; 3],
    /// Shape frame orientation in the body frame (quaternion x, y, z, w).
    pub orientation: [f32; 4],
    /// Mass, kilograms.
    pub mass: f32,
    /// Principal inertia about the shape centre, along the shape frame's axes (kg m²).
    pub inertia: [f32; 3],
}

impl BodyDesc {
    /// Shape centre in the body frame.
    pub fn center(&self) -> Vec3 {
        Vec3::from_array(self.center)
    }

    /// Shape frame orientation in the body frame.
    pub fn orientation(&self) -> Quat {
        Quat::from_array(self.orientation).normalize()
    }
}

/// How a body turns against its parent.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum JointKind {
    /// Three rotational degrees of freedom, each limited by `limits_deg`.
    Spherical,
    /// One rotational degree of freedom about the joint frame's X axis (`limits_deg[0]`).
    Revolute,
    /// No degree of freedom: the body is welded to its parent in the rest relation (a bone the
    /// clip never turns, like CMU's hip and collar offsets).
    Fixed,
}

/// The joint between a body and its parent body, at the body's bone origin.
///
/// The joint frame on the parent is the child's rest frame seen from the parent, so every joint
/// angle is 0 in the rest pose. An angle about axis `i` is `2 atan2(q_i, q_w)` of the relative
/// rotation `q` = (parent frame)⁻¹ × (child frame), the measure rapier's limits use.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct JointDesc {
    /// The child body (index into `bodies`).
    pub body: usize,
    /// The parent body.
    pub parent: usize,
    /// The joint's degrees of freedom and limits.
    pub kind: JointKind,
    /// Child frame in the parent body's frame at rest: translation.
    pub anchor: [f32; 3],
    /// Child frame in the parent body's frame at rest: rotation (x, y, z, w).
    pub frame: [f32; 4],
    /// `[min, max]` degrees about the joint frame's X, Y and Z axes.
    pub limits_deg: [[f32; 2]; 3],
    /// Where the limits came from: "table:<class>", "clip:<name>", or "edited".
    pub limits_from: String,
}

impl JointDesc {
    /// Child frame in the parent body's frame at rest.
    pub fn frame(&self) -> (Quat, Vec3) {
        (
            Quat::from_array(self.frame).normalize(),
            Vec3::from_array(self.anchor),
        )
    }
}

/// A whole ragdoll: bodies in parent-first order and their joints.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RagdollDesc {
    /// Version of the description format.
    pub version: u32,
    /// The model file the description was fitted to.
    pub source: String,
    /// Number of joints in that model's skeleton (checked when the ragdoll is built).
    pub skeleton_joints: usize,
    /// Density used for the masses, kg/m³ (informative; the masses are what count).
    pub density: f32,
    /// Model units in one metre (100 for a model in centimetres): gravity and speeds are scaled
    /// by it, so a model drawn in centimetres falls like one drawn in metres.
    #[serde(default = "one")]
    pub units_per_metre: f32,
    /// The bodies, parents first.
    pub bodies: Vec<BodyDesc>,
    /// The joints, one per non-root body.
    pub joints: Vec<JointDesc>,
}

impl RagdollDesc {
    /// Total mass, kilograms.
    pub fn total_mass(&self) -> f32 {
        self.bodies.iter().map(|b| b.mass).sum()
    }

    /// The description without the leaf bodies `drop` picks (a body with children is kept):
    /// indices and joints renumbered.
    pub fn without_bodies(&self, drop: impl Fn(&BodyDesc) -> bool) -> RagdollDesc {
        let has_child = |i: usize| self.bodies.iter().any(|b| b.parent == Some(i));
        let keep: Vec<bool> = (0..self.bodies.len())
            .map(|i| i == 0 || has_child(i) || !drop(&self.bodies[i]))
            .collect();
        let mut index = vec![usize::MAX; self.bodies.len()];
        let mut bodies = Vec::new();
        for (i, b) in self.bodies.iter().enumerate() {
            if keep[i] {
                index[i] = bodies.len();
                let mut b = b.clone();
                b.parent = b.parent.map(|p| index[p]);
                bodies.push(b);
            }
        }
        let joints = self
            .joints
            .iter()
            .filter(|j| keep[j.body])
            .map(|j| JointDesc {
                body: index[j.body],
                parent: index[j.parent],
                ..j.clone()
            })
            .collect();
        RagdollDesc {
            bodies,
            joints,
            ..self.clone()
        }
    }

    /// The joint whose child is `body`, if any.
    pub fn joint_of(&self, body: usize) -> Option<usize> {
        self.joints.iter().position(|j| j.body == body)
    }

    /// Checks what the simulator relies on: the version, parent-first order, positive finite
    /// masses, inertias and shape sizes, ordered limits inside (-180°, 180°), and one joint per
    /// non-root body. `source` names the file in errors.
    pub fn validate(&self, source: &str) -> Result<()> {
        let bad = |element: String, problem: String| Err(Error::format(source, element, problem));
        if self.version != FORMAT_VERSION {
            return bad(
                "version".into(),
                format!("is {}, this build reads {FORMAT_VERSION}", self.version),
            );
        }
        if !(self.units_per_metre.is_finite() && self.units_per_metre > 0.0) {
            return bad(
                "units_per_metre".into(),
                format!("{} is not positive", self.units_per_metre),
            );
        }
        if self.bodies.is_empty() {
            return bad("bodies".into(), "is empty".into());
        }
        for (i, b) in self.bodies.iter().enumerate() {
            let el = || format!("bodies[{i}] ('{}')", b.bone);
            if let Some(p) = b.parent {
                if p >= i {
                    return bad(el(), format!("parent {p} does not come before it"));
                }
            } else if i != 0 {
                return bad(el(), "has no parent but is not the first body".into());
            }
            if !(b.mass.is_finite() && b.mass > 0.0) {
                return bad(el(), format!("mass {} is not positive", b.mass));
            }
            if !b.inertia.iter().all(|v| v.is_finite() && *v > 0.0) {
                return bad(el(), format!("inertia {:?} is not positive", b.inertia));
            }
            let sizes_ok = match b.shape {
                Shape::Capsule {
                    radius,
                    half_length,
                } => {
                    radius > 0.0
                        && half_length >= 0.0
                        && radius.is_finite()
                        && half_length.is_finite()
                }
                Shape::Box { half_extents } => {
                    half_extents.iter().all(|v| v.is_finite() && *v > 0.0)
                }
            };
            if !sizes_ok {
                return bad(
                    el(),
                    format!("shape {:?} has a size that is not positive", b.shape),
                );
            }
            if !b
                .center
                .iter()
                .chain(b.orientation.iter())
                .all(|v| v.is_finite())
                || Quat::from_array(b.orientation).length() < 1e-6
            {
                return bad(el(), "center or orientation is not finite".into());
            }
        }
        for (k, j) in self.joints.iter().enumerate() {
            let el = || format!("joints[{k}]");
            if j.body >= self.bodies.len() || self.bodies[j.body].parent != Some(j.parent) {
                return bad(
                    el(),
                    format!(
                        "body {} / parent {} do not match the bodies' parents",
                        j.body, j.parent
                    ),
                );
            }
            for (axis, l) in j.limits_deg.iter().enumerate() {
                if !(l[0].is_finite()
                    && l[1].is_finite()
                    && l[0] <= l[1]
                    && l[0] > -180.0
                    && l[1] < 180.0)
                {
                    return bad(
                        format!("{} limits_deg[{axis}]", el()),
                        format!("{l:?} is not an ordered range inside (-180, 180)"),
                    );
                }
            }
        }
        for i in 1..self.bodies.len() {
            let n = self.joints.iter().filter(|j| j.body == i).count();
            if n != 1 {
                return bad(
                    format!("bodies[{i}]"),
                    format!("has {n} joints (expected 1)"),
                );
            }
        }
        Ok(())
    }

    /// Reads and validates a description written by [`RagdollDesc::save`] (or edited by hand).
    pub fn load(path: impl AsRef<Path>) -> Result<RagdollDesc> {
        let path = path.as_ref();
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(&name, e))?;
        let desc: RagdollDesc = serde_json::from_str(&text)
            .map_err(|e| Error::format(&name, format!("line {}", e.line()), e.to_string()))?;
        desc.validate(&name)?;
        Ok(desc)
    }

    /// Writes the description as pretty JSON (through a temporary file, renamed into place).
    pub fn save(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        let name = path.display().to_string();
        let text = serde_json::to_string_pretty(self)
            .map_err(|e| Error::invalid("ragdoll description", e.to_string()))?;
        write_atomic(path, text.as_bytes()).map_err(|e| Error::io(&name, e))
    }
}

fn one() -> f32 {
    1.0
}

/// Writes `bytes` to a temporary file beside `path` and renames it into place.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = std::path::PathBuf::from(tmp);
    std::fs::write(&tmp, bytes)?;
    std::fs::rename(&tmp, path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn capsule_inertia_tends_to_rod_and_sphere() {
        // A long thin capsule is a rod: I = m L² / 12.
        let rod = Shape::Capsule {
            radius: 1e-3,
            half_length: 0.5,
        };
        let i = rod.principal_inertia(2.0);
        assert!((i[0] - 2.0 / 12.0).abs() < 1e-3, "{i:?}");
        // A capsule without cylinder is a sphere: I = 2/5 m r².
        let ball = Shape::Capsule {
            radius: 0.3,
            half_length: 0.0,
        };
        let i = ball.principal_inertia(5.0);
        for v in i {
            assert!((v - 0.4 * 5.0 * 0.09).abs() < 1e-6, "{i:?}");
        }
    }
}
