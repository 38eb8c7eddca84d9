//! MJCF (MuJoCo's model format) for a ragdoll description, so that MuJoCo can simulate the same
//! bodies, masses, inertias and joint limits as the independent reference.
//!
//! Each body is a MuJoCo body nested under its parent, placed at its frame in the given pose; each
//! spherical joint becomes three hinges about the joint frame's X, Y and Z axes with the
//! description's limits (for a revolute joint, one hinge about X); the root gets a free joint
//! unless the root is fixed. Gravity is along -Y, as in rigkit.

use std::fmt::Write;

use glam::{Quat, Vec3};

use crate::description::{JointKind, RagdollDesc, Shape};

/// What the MJCF carries besides the description.
#[derive(Clone, Debug)]
pub struct MjcfOptions {
    /// Time step, seconds.
    pub dt: f32,
    /// Gravity along -Y, m/s².
    pub gravity: f32,
    /// Ground plane height (None: no ground).
    pub ground: Option<f32>,
    /// Friction coefficient of the ground.
    pub friction: f32,
    /// The root body is welded to the world (no free joint).
    pub fixed_root: bool,
    /// Passive damping of each joint (N m s / rad), on each of its hinges; empty: none.
    pub damping: Vec<f32>,
    /// Pairs of bodies that must not collide (by body index), beyond MuJoCo's parent-child rule.
    pub exclude: Vec<(usize, usize)>,
}

/// Writes the MJCF of `desc` with every body at `frames[b]` (world rotation, world origin).
pub fn to_mjcf(desc: &RagdollDesc, frames: &[(Quat, Vec3)], options: &MjcfOptions) -> String {
    let mut s = String::new();
    let name = |b: usize| format!("b{b}_{}", sanitize(&desc.bodies[b].bone));
    let _ = writeln!(s, "<mujoco model=\"rigkit_ragdoll\">");
    let _ = writeln!(s, "  <compiler angle=\"degree\" autolimits=\"true\"/>");
    let _ = writeln!(
        s,
        "  <option timestep=\"{}\" gravity=\"0 {} 0\"/>",
        options.dt, -options.gravity
    );
    let _ = writeln!(s, "  <worldbody>");
    if let Some(h) = options.ground {
        let _ = writeln!(
            s,
            "    <geom name=\"ground\" type=\"plane\" size=\"50 50 0.1\" pos=\"0 {h} 0\" zaxis=\"0 1 0\" friction=\"{} 0.005 0.0001\"/>",
            options.friction
        );
    }
    // Children lists.
    let n = desc.bodies.len();
    let mut kids = vec![Vec::new(); n];
    for (i, b) in desc.bodies.iter().enumerate() {
        if let Some(p) = b.parent {
            kids[p].push(i);
        }
    }
    #[allow(clippy::too_many_arguments)]
    fn body(
        s: &mut String,
        desc: &RagdollDesc,
        frames: &[(Quat, Vec3)],
        options: &MjcfOptions,
        kids: &[Vec<usize>],
        b: usize,
        depth: usize,
        name: &dyn Fn(usize) -> String,
    ) {
        let ind = "  ".repeat(depth + 2);
        let d = &desc.bodies[b];
        let (r, t) = frames[b];
        let (pos, quat) = match d.parent {
            Some(p) => {
                let (pr, pt) = frames[p];
                (pr.inverse() * (t - pt), pr.inverse() * r)
            }
            None => (t, r),
        };
        let _ = writeln!(
            s,
            "{ind}<body name=\"{}\" pos=\"{}\" quat=\"{}\">",
            name(b),
            v3(pos),
            q4(quat)
        );
        if d.parent.is_none() && !options.fixed_root {
            let _ = writeln!(s, "{ind}  <freejoint name=\"root\"/>");
        }
        if let Some(k) = desc.joint_of(b) {
            let j = &desc.joints[k];
            // The joint frame on the child is its body frame at rest; in the given pose the
            // child's frame equals it only when the joint is at 0, so the axes are those of the
            // joint frame expressed in the child body: child⁻¹ × parent × frame.
            let (pr, _) = frames[j.parent];
            let axes_rot = r.inverse() * pr * j.frame().0;
            let count = match j.kind {
                JointKind::Revolute => 1,
                JointKind::Spherical => 3,
                JointKind::Fixed => 0,
            };
            for (i, axis) in [Vec3::X, Vec3::Y, Vec3::Z]
                .into_iter()
                .enumerate()
                .take(count)
            {
                let l = j.limits_deg[i];
                let damping = options.damping.get(k).copied().unwrap_or(0.0);
                let _ = writeln!(
                    s,
                    "{ind}  <joint name=\"{}_{}\" type=\"hinge\" pos=\"0 0 0\" axis=\"{}\" range=\"{} {}\" damping=\"{damping}\"/>",
                    name(b),
                    ["x", "y", "z"][i],
                    v3(axes_rot * axis),
                    l[0],
                    l[1]
                );
            }
        }
        let c = d.center();
        let o = d.orientation();
        let _ = writeln!(
            s,
            "{ind}  <inertial pos=\"{}\" quat=\"{}\" mass=\"{}\" diaginertia=\"{} {} {}\"/>",
            v3(c),
            q4(o),
            d.mass,
            d.inertia[0],
            d.inertia[1],
            d.inertia[2]
        );
        // MuJoCo capsules and boxes run along the geom's Z axis; ours along Y.
        let geom_rot = o * Quat::from_rotation_x(-std::f32::consts::FRAC_PI_2);
        match d.shape {
            Shape::Capsule {
                radius,
                half_length,
            } => {
                let _ = writeln!(
                    s,
                    "{ind}  <geom type=\"capsule\" size=\"{radius} {}\" pos=\"{}\" quat=\"{}\" mass=\"0\" friction=\"{} 0.005 0.0001\"/>",
                    half_length.max(1e-6),
                    v3(c),
                    q4(geom_rot),
                    options.friction
                );
            }
            Shape::Box { half_extents: h } => {
                let _ = writeln!(
                    s,
                    "{ind}  <geom type=\"box\" size=\"{} {} {}\" pos=\"{}\" quat=\"{}\" mass=\"0\" friction=\"{} 0.005 0.0001\"/>",
                    h[0],
                    h[1],
                    h[2],
                    v3(c),
                    q4(o),
                    options.friction
                );
            }
        }
        for &k in &kids[b] {
            body(s, desc, frames, options, kids, k, depth + 1, name);
        }
        let _ = writeln!(s, "{ind}</body>");
    }
    body(&mut s, desc, frames, options, &kids, 0, 0, &name);
    let _ = writeln!(s, "  </worldbody>");
    if !options.exclude.is_empty() {
        let _ = writeln!(s, "  <contact>");
        for &(a, b) in &options.exclude {
            let _ = writeln!(
                s,
                "    <exclude body1=\"{}\" body2=\"{}\"/>",
                name(a),
                name(b)
            );
        }
        let _ = writeln!(s, "  </contact>");
    }
    let _ = writeln!(s, "</mujoco>");
    s
}

fn sanitize(name: &str) -> String {
    name.chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect()
}

fn v3(v: Vec3) -> String {
    format!("{:.7} {:.7} {:.7}", v.x, v.y, v.z)
}

fn q4(q: Quat) -> String {
    let q = q.normalize();
    format!("{:.7} {:.7} {:.7} {:.7}", q.w, q.x, q.y, q.z)
}

/// On its back: the rest pose turned -90° about X (a +Z-facing character then faces +Y).
pub fn lying_turn() -> Quat {
    Quat::from_rotation_x(-std::f32::consts::FRAC_PI_2)
}

/// Height of the lowest point above the ground in the comparison drop, metres.
pub const LYING_DROP_HEIGHT: f32 = 0.3;

/// MJCF of the comparison drop: the rest pose on its back ([`lying_turn`]), lowest point
/// [`LYING_DROP_HEIGHT`] above the ground, with `sim`'s step, gravity, friction, joint damping and
/// self-collision exclusions.
pub fn lying_drop_mjcf(
    desc: &crate::RagdollDesc,
    skeleton: &rigkit::Skeleton,
    sim: &crate::SimSettings,
) -> rigkit::Result<String> {
    let mut r = crate::Ragdoll::new(desc, skeleton, sim)?;
    crate::drop_test::release_pose(
        &mut r,
        skeleton,
        skeleton.rest_pose(),
        lying_turn(),
        LYING_DROP_HEIGHT,
    )?;
    let frames: Vec<_> = (0..r.body_count()).map(|b| r.body_frame(b)).collect();
    Ok(to_mjcf(
        desc,
        &frames,
        &MjcfOptions {
            dt: sim.dt,
            gravity: sim.gravity,
            ground: sim.ground,
            friction: sim.friction,
            fixed_root: sim.fixed_root,
            damping: r.joint_damping().to_vec(),
            exclude: r.excluded_pairs(),
        },
    ))
}
