//! Test characters built in code, written as GLB through `rigkit::io::gltf` (the files beside
//! this module are its output, committed so that the CLI tests and people can open them;
//! `test_rigs_are_the_committed_files` in `retarget_rigs.rs` rebuilds and compares them).
//!
//! One humanoid body (21 deforming joints, a box per bone skinned to it) in several dresses:
//! - `t_pose`, `a_pose`: the same figure with arms out or 45° down;
//! - `z_up_rolled`: built Z-up under an `Armature` node that turns it Y-up, every bone rolled
//!   90° about its own axis;
//! - `mixamo`: `mixamorig:` names, centimetre bones under an armature node scaled 0.01;
//! - `kit`: rigid mesh pieces (no skin) parented under bones of the same name, the torso skinned,
//!   IK control bones `Foot.L`/`PoleTarget.L` (in the skin, no weight) parented to the root;
//!   mesh nodes come first in the file, so the loader renames the joints (`Head.12`);
//! - `low_poly`: 13 joints (no spine/neck/shoulders/toes), clips starting at 1.5 s, two leaf
//!   joints with the same name.
//!
//! Every rig walks: 1.2 s cycle, 1 m/s forward (+z), legs and arms swing about the world x
//! axis, knees bend; rotations are given in world axes at the rest orientation so that every
//! dress makes the same motion.
#![allow(dead_code)]

use glam::{Affine3A, Quat, Vec3};
use rigkit::anim::{Clip, Interpolation, Track};
use rigkit::io::Asset;
use rigkit::pose::rest_model_pose;
use rigkit::skin::{Influences, Skin, SkinnedMesh};
use rigkit::{JointDef, Skeleton, Transform};

/// Roles of the full body, in parents-first order, with their parent and rest position in
/// metres (Y-up, facing +z, the figure's left at +x, T-pose, feet on y = 0).
const BODY: [(&str, Option<usize>, [f32; 3]); 21] = [
    ("hips", None, [0.0, 0.95, 0.0]),
    ("spine", Some(0), [0.0, 1.08, 0.0]),
    ("chest", Some(1), [0.0, 1.25, 0.0]),
    ("neck", Some(2), [0.0, 1.45, 0.0]),
    ("head", Some(3), [0.0, 1.55, 0.0]),
    ("shoulder.l", Some(2), [0.05, 1.40, 0.0]),
    ("upper_arm.l", Some(5), [0.18, 1.40, 0.0]),
    ("lower_arm.l", Some(6), [0.46, 1.40, 0.0]),
    ("hand.l", Some(7), [0.72, 1.40, 0.0]),
    ("shoulder.r", Some(2), [-0.05, 1.40, 0.0]),
    ("upper_arm.r", Some(9), [-0.18, 1.40, 0.0]),
    ("lower_arm.r", Some(10), [-0.46, 1.40, 0.0]),
    ("hand.r", Some(11), [-0.72, 1.40, 0.0]),
    ("upper_leg.l", Some(0), [0.10, 0.92, 0.0]),
    ("lower_leg.l", Some(13), [0.10, 0.50, 0.0]),
    ("foot.l", Some(14), [0.10, 0.08, 0.0]),
    ("toes.l", Some(15), [0.10, 0.02, 0.12]),
    ("upper_leg.r", Some(0), [-0.10, 0.92, 0.0]),
    ("lower_leg.r", Some(17), [-0.10, 0.50, 0.0]),
    ("foot.r", Some(18), [-0.10, 0.08, 0.0]),
    ("toes.r", Some(19), [-0.10, 0.02, 0.12]),
];

/// Names per convention for the 21 roles of [`BODY`].
pub const MIXAMO: [&str; 21] = [
    "mixamorig:Hips",
    "mixamorig:Spine",
    "mixamorig:Spine1",
    "mixamorig:Neck",
    "mixamorig:Head",
    "mixamorig:LeftShoulder",
    "mixamorig:LeftArm",
    "mixamorig:LeftForeArm",
    "mixamorig:LeftHand",
    "mixamorig:RightShoulder",
    "mixamorig:RightArm",
    "mixamorig:RightForeArm",
    "mixamorig:RightHand",
    "mixamorig:LeftUpLeg",
    "mixamorig:LeftLeg",
    "mixamorig:LeftFoot",
    "mixamorig:LeftToeBase",
    "mixamorig:RightUpLeg",
    "mixamorig:RightLeg",
    "mixamorig:RightFoot",
    "mixamorig:RightToeBase",
];
/// Blender Rigify-like `.L`/`.R`.
pub const BLENDER: [&str; 21] = [
    "hips",
    "spine",
    "chest",
    "neck",
    "head",
    "shoulder.L",
    "upper_arm.L",
    "forearm.L",
    "hand.L",
    "shoulder.R",
    "upper_arm.R",
    "forearm.R",
    "hand.R",
    "thigh.L",
    "shin.L",
    "foot.L",
    "toe.L",
    "thigh.R",
    "shin.R",
    "foot.R",
    "toe.R",
];
/// Unreal Engine mannequin.
pub const UNREAL: [&str; 21] = [
    "pelvis",
    "spine_01",
    "spine_02",
    "neck_01",
    "head",
    "clavicle_l",
    "upperarm_l",
    "lowerarm_l",
    "hand_l",
    "clavicle_r",
    "upperarm_r",
    "lowerarm_r",
    "hand_r",
    "thigh_l",
    "calf_l",
    "foot_l",
    "ball_l",
    "thigh_r",
    "calf_r",
    "foot_r",
    "ball_r",
];
/// Unity Humanoid avatar bone names.
pub const UNITY: [&str; 21] = [
    "Hips",
    "Spine",
    "Chest",
    "Neck",
    "Head",
    "LeftShoulder",
    "LeftUpperArm",
    "LeftLowerArm",
    "LeftHand",
    "RightShoulder",
    "RightUpperArm",
    "RightLowerArm",
    "RightHand",
    "LeftUpperLeg",
    "LeftLowerLeg",
    "LeftFoot",
    "LeftToes",
    "RightUpperLeg",
    "RightLowerLeg",
    "RightFoot",
    "RightToes",
];
/// Kit names (Blender `.L/.R`, short); the torso pieces are skinned, the rest rigid.
const KIT: [&str; 21] = [
    "Hips",
    "Spine",
    "Chest",
    "Neck",
    "Head",
    "Shoulder.L",
    "Arm.L",
    "Forearm.L",
    "Hand.L",
    "Shoulder.R",
    "Arm.R",
    "Forearm.R",
    "Hand.R",
    "Thigh.L",
    "Shin.L",
    "Ankle.L",
    "Toe.L",
    "Thigh.R",
    "Shin.R",
    "Ankle.R",
    "Toe.R",
];
/// The low-poly figure's 13 joints: indices into [`BODY`] and names (`_l`/`_r`).
const LOW_POLY: [(usize, &str); 13] = [
    (0, "pelvis"),
    (2, "torso"),
    (4, "head"),
    (6, "arm_l"),
    (7, "forearm_l"),
    (10, "arm_r"),
    (11, "forearm_r"),
    (13, "thigh_l"),
    (14, "shin_l"),
    (15, "foot_l"),
    (17, "thigh_r"),
    (18, "shin_r"),
    (19, "foot_r"),
];

/// How the body is dressed.
#[derive(Clone, Copy)]
struct Dress {
    a_pose: bool,
    /// An `Armature` node and a `Root` bone above the hips (control bones hang off it).
    root_bone: bool,
    /// Built Z-up under an armature node, bones rolled 90°.
    z_up_rolled: bool,
    /// Bone units per metre (Mixamo: 100), with the armature node scaling back.
    units: f32,
}

/// Position of body joint `i` at rest (A-pose: arms turned 45° down about the shoulder).
fn body_position(i: usize, a_pose: bool) -> Vec3 {
    let p = Vec3::from(BODY[i].2);
    if !a_pose || !(6..=12).contains(&i) || i == 9 {
        return p;
    }
    let pivot = Vec3::from(BODY[if i < 9 { 6 } else { 10 }].2);
    // The rig's authored angle (six digits), not π/4 itself: the fixtures are of this value.
    #[allow(clippy::approx_constant)]
    let angle = if i < 9 { -0.785398 } else { 0.785398 };
    pivot + Quat::from_rotation_z(angle) * (p - pivot)
}

/// The world-axis rotation of body joint `i` at walk phase `u` (0..1), applied at its rest
/// orientation; the hips path is separate.
fn walk_delta(i: usize, u: f32) -> Quat {
    let s = (u * std::f32::consts::TAU).sin();
    let c = (u * std::f32::consts::TAU).cos();
    match i {
        0 => Quat::from_rotation_y(0.08 * s),
        2 => Quat::from_rotation_y(-0.12 * s),
        4 => Quat::from_rotation_x(0.05 * c),
        6 => Quat::from_rotation_x(0.45 * s) * Quat::from_rotation_z(-0.9),
        10 => Quat::from_rotation_x(-0.45 * s) * Quat::from_rotation_z(0.9),
        7 | 11 => Quat::from_rotation_x(-0.3 - 0.2 * c),
        13 => Quat::from_rotation_x(-0.5 * s),
        17 => Quat::from_rotation_x(0.5 * s),
        14 => Quat::from_rotation_x(0.6 * (1.0 + c).max(0.0) * 0.5),
        18 => Quat::from_rotation_x(0.6 * (1.0 - c).max(0.0) * 0.5),
        15 | 19 => Quat::from_rotation_x(0.1 * s),
        _ => Quat::IDENTITY,
    }
}

/// A rest rotation that rolls joint `i` 90° about its bone (the direction to its first child).
fn roll(i: usize) -> Quat {
    let child = BODY.iter().position(|b| b.1 == Some(i));
    let dir = match child {
        Some(c) => (Vec3::from(BODY[c].2) - Vec3::from(BODY[i].2)).normalize(),
        None => Vec3::Y,
    };
    Quat::from_axis_angle(dir, std::f32::consts::FRAC_PI_2)
}

/// Node list under construction: names, parents, rest transforms.
#[derive(Default)]
struct Nodes {
    defs: Vec<JointDef>,
}

impl Nodes {
    fn add(&mut self, name: &str, parent: Option<usize>, rest: Transform) -> usize {
        self.defs.push(JointDef {
            name: name.to_string(),
            parent,
            rest,
        });
        self.defs.len() - 1
    }
}

/// A box from `a` to `b` (model space) of half-width `w`: 8 corners, 12 triangles.
fn bone_box(a: Vec3, b: Vec3, w: f32) -> (Vec<Vec3>, Vec<u32>) {
    let d = b - a;
    let u = d.any_orthonormal_vector() * w;
    let v = d.normalize_or(Vec3::X).cross(u);
    let mut p = Vec::new();
    for end in [a, b] {
        for (x, y) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            p.push(end + u * x + v * y);
        }
    }
    let idx = vec![
        0, 2, 1, 0, 3, 2, 4, 5, 6, 4, 6, 7, 0, 1, 5, 0, 5, 4, 1, 2, 6, 1, 6, 5, 2, 3, 7, 2, 7, 6,
        3, 0, 4, 3, 4, 7,
    ];
    (p, idx)
}

fn normals_of(p: &[Vec3], idx: &[u32]) -> Vec<Vec3> {
    let mut n = vec![Vec3::ZERO; p.len()];
    for t in idx.chunks(3) {
        let (a, b, c) = (p[t[0] as usize], p[t[1] as usize], p[t[2] as usize]);
        let f = (b - a).cross(c - a);
        for &k in t {
            n[k as usize] += f;
        }
    }
    n.iter().map(|v| v.normalize_or(Vec3::Y)).collect()
}

/// Builds a humanoid of the body joints `joints` (indices into [`BODY`] with names), under an
/// optional armature node, skinned (one box per bone, weight 1 on the bone, 0.3/0.7 blended at
/// the child end), with a walk clip of `cycles` cycles starting at `start`.
fn humanoid(
    file: &str,
    joints: &[(usize, String)],
    dress: Dress,
    start: f32,
    extra: &dyn Fn(&mut Nodes, &[usize]),
) -> Asset {
    let mut nodes = Nodes::default();
    let armature = (dress.z_up_rolled || dress.units != 1.0 || dress.root_bone).then(|| {
        let rotation = if dress.z_up_rolled {
            Quat::from_rotation_x(-std::f32::consts::FRAC_PI_2)
        } else {
            Quat::IDENTITY
        };
        nodes.add(
            "Armature",
            None,
            Transform {
                rotation,
                translation: Vec3::ZERO,
                scale: Vec3::splat(1.0 / dress.units),
            },
        )
    });
    let root = dress
        .root_bone
        .then(|| nodes.add("Root", armature, Transform::IDENTITY));
    let top = root.or(armature);
    // Z-up: the body's model position p (Y-up) is stored as zup(p) under the armature.
    let zup = Quat::from_rotation_x(std::f32::consts::FRAC_PI_2);
    let to_arm = |p: Vec3| {
        let p = p * dress.units;
        if dress.z_up_rolled {
            zup * p
        } else {
            p
        }
    };
    // World (armature-space) rest rotation of each joint.
    let rest_rot = |i: usize| {
        if dress.z_up_rolled {
            zup * roll(i)
        } else {
            Quat::IDENTITY
        }
    };
    let mut node_of = vec![usize::MAX; BODY.len()];
    let parent_in = |i: usize, node_of: &[usize]| {
        let mut p = BODY[i].1;
        while let Some(k) = p {
            if node_of[k] != usize::MAX {
                return Some(k);
            }
            p = BODY[k].1;
        }
        None
    };
    for (i, name) in joints {
        let i = *i;
        let parent = parent_in(i, &node_of);
        let (pp, pr) = match parent {
            Some(k) => (to_arm(body_position(k, dress.a_pose)), rest_rot(k)),
            None => (Vec3::ZERO, Quat::IDENTITY),
        };
        let local_t = pr.conjugate() * (to_arm(body_position(i, dress.a_pose)) - pp);
        let local_r = pr.conjugate() * rest_rot(i);
        node_of[i] = nodes.add(
            name,
            parent.map(|k| node_of[k]).or(top),
            Transform {
                rotation: local_r,
                translation: local_t,
                scale: Vec3::ONE,
            },
        );
    }
    let joint_nodes: Vec<usize> = joints.iter().map(|(i, _)| node_of[*i]).collect();
    extra(&mut nodes, &joint_nodes);
    let body_node = nodes.add("Body", None, Transform::IDENTITY);
    let skeleton = Skeleton::new(nodes.defs).expect("test rig skeleton");
    let rest = rest_model_pose(&skeleton);
    let sk = |node: usize| skeleton.joint_of_source(node);
    // Skin: every body joint, plus whatever `extra` added that is named like a control bone.
    let mut skin_joints: Vec<u32> = joint_nodes.iter().map(|&n| sk(n) as u32).collect();
    for j in 0..skeleton.len() {
        let n = skeleton.name(j);
        if n == "Root" || n.starts_with("Foot.") || n.starts_with("PoleTarget.") {
            skin_joints.push(j as u32);
        }
    }
    let inverse_binds = skin_joints
        .iter()
        .map(|&j| rest[j as usize].inverse())
        .collect();
    let skin = Skin::new("Skin", skin_joints.clone(), inverse_binds, skeleton.len()).unwrap();
    let (mut positions, mut indices, mut ij, mut w) = (Vec::new(), Vec::new(), Vec::new(), vec![]);
    let world_of = |i: usize| Vec3::from(rest[sk(node_of[i])].translation);
    let mesh_from = |i: usize| !kit_rigid(file, i);
    for (k, (i, _)) in joints.iter().enumerate() {
        let i = *i;
        if !mesh_from(i) {
            continue;
        }
        let child = joints
            .iter()
            .position(|(c, _)| parent_in(*c, &node_of) == Some(i));
        let a = world_of(i);
        let b = child.map_or(a + Vec3::Y * 0.1, |c| world_of(joints[c].0));
        let (p, idx) = bone_box(a, b, 0.04);
        let base = positions.len() as u32;
        for (v, _) in p.iter().enumerate() {
            // Far-end corners lean on the child joint when there is one.
            match (v >= 4, child) {
                (true, Some(c)) => {
                    ij.extend([k as u16, c as u16, 0, 0]);
                    w.extend([0.7, 0.3, 0.0, 0.0]);
                }
                _ => {
                    ij.extend([k as u16, 0, 0, 0]);
                    w.extend([1.0, 0.0, 0.0, 0.0]);
                }
            }
        }
        positions.extend(p);
        indices.extend(idx.iter().map(|x| x + base));
    }
    let mut meshes = Vec::new();
    let body_node = sk(body_node);
    if !positions.is_empty() {
        let normals = normals_of(&positions, &indices);
        meshes.push(SkinnedMesh {
            name: "Body".into(),
            node: body_node,
            mesh: 0,
            primitive: 0,
            skin: Some(0),
            normals,
            indices,
            influences: Influences::new(4, ij, w, skin_joints.len()).unwrap(),
            positions,
        });
    }
    // Rigid pieces: mesh nodes named `NAME~mesh` (renamed to `NAME` in the file).
    #[allow(clippy::needless_range_loop)] // `j` names the joint in the skeleton and `rest`
    for j in 0..skeleton.len() {
        if let Some(bone) = skeleton.name(j).strip_suffix("~mesh") {
            let parent = skeleton.find(bone).unwrap();
            let i = joints
                .iter()
                .find(|(_, n)| n == bone)
                .map(|(i, _)| *i)
                .unwrap();
            let child = joints
                .iter()
                .find(|(c, _)| parent_in(*c, &node_of) == Some(i));
            let a = world_of(i);
            let b = child.map_or(a + Vec3::Y * 0.12, |(c, _)| world_of(*c));
            // In the mesh node's own frame (it sits at its bone with the bone's rotation).
            let inv = rest[j].inverse();
            let (p, idx) = bone_box(a, b, 0.05);
            let p: Vec<Vec3> = p.iter().map(|&x| inv.transform_point3(x)).collect();
            let _ = parent;
            meshes.push(SkinnedMesh {
                name: bone.into(),
                node: j,
                mesh: meshes.len(),
                primitive: 0,
                skin: None,
                normals: normals_of(&p, &idx),
                positions: p,
                indices: idx,
                influences: Influences::default(),
            });
        }
    }
    // The walk: 2 cycles of 1.2 s, 24 keys a cycle.
    let keys = 48;
    let times: Vec<f32> = (0..=keys)
        .map(|k| start + 2.4 * k as f32 / keys as f32)
        .collect();
    let mut rotations = Vec::new();
    for (i, _) in joints {
        let j = sk(node_of[*i]);
        let parent_world = skeleton
            .parent(j)
            .map_or(Quat::IDENTITY, |p| quat_of(&rest[p]));
        let world = quat_of(&rest[j]);
        let arm = armature.map_or(Quat::IDENTITY, |a| quat_of(&rest[sk(a)]));
        // The delta is in world axes; the bone's world rotation is delta * rest world rotation.
        let values: Vec<Quat> = times
            .iter()
            .map(|&t| {
                let d = walk_delta(*i, (t - start) / 1.2);
                (parent_world.conjugate() * d * world).normalize()
            })
            .collect();
        let _ = arm;
        if values
            .iter()
            .any(|q| q.angle_between(skeleton.rest_pose()[j].rotation) > 1e-6)
        {
            rotations
                .push(Track::new(j as u32, Interpolation::Linear, times.clone(), values).unwrap());
        }
    }
    let hips = sk(node_of[joints[0].0]);
    let hips_rest = skeleton.rest_pose()[hips].translation;
    let parent_inv = skeleton
        .parent(hips)
        .map_or(Affine3A::IDENTITY, |p| rest[p].inverse());
    let path: Vec<Vec3> = times
        .iter()
        .map(|&t| {
            let u = (t - start) / 1.2;
            let bob = 0.02 * (u * 2.0 * std::f32::consts::TAU).cos() - 0.02;
            let world = Vec3::new(0.0, 0.95 + bob, t - start);
            parent_inv.transform_point3(world)
        })
        .collect();
    let _ = hips_rest;
    let translations =
        vec![Track::new(hips as u32, Interpolation::Linear, times.clone(), path).unwrap()];
    let clip = Clip::new("Walk", skeleton.len(), translations, rotations, Vec::new()).unwrap();
    // A second clip: standing still with the arms down (starts at the same time).
    let still_times = vec![start, start + 1.0];
    let mut still_rot = Vec::new();
    for (i, _) in joints {
        if !matches!(i, 6 | 10) {
            continue;
        }
        let j = sk(node_of[*i]);
        let parent_world = skeleton
            .parent(j)
            .map_or(Quat::IDENTITY, |p| quat_of(&rest[p]));
        let world = quat_of(&rest[j]);
        let angle = if *i == 6 { -1.2 } else { 1.2 };
        let q = (parent_world.conjugate() * Quat::from_rotation_z(angle) * world).normalize();
        still_rot.push(
            Track::new(
                j as u32,
                Interpolation::Linear,
                still_times.clone(),
                vec![q, q],
            )
            .unwrap(),
        );
    }
    let still = Clip::new("Stand", skeleton.len(), Vec::new(), still_rot, Vec::new()).unwrap();
    Asset {
        source: file.to_string(),
        skeleton,
        skins: vec![skin],
        meshes,
        clips: vec![clip, still],
        bvh: None,
        extras: None,
    }
}

fn kit_rigid(file: &str, i: usize) -> bool {
    file.starts_with("kit") && i > 2
}

fn quat_of(m: &Affine3A) -> Quat {
    let (_, r, _) = m.to_scale_rotation_translation();
    r.normalize()
}

fn full(names: &[&str; 21]) -> Vec<(usize, String)> {
    names
        .iter()
        .enumerate()
        .map(|(i, n)| (i, n.to_string()))
        .collect()
}

/// The test rigs as (file name, GLB bytes).
pub fn build() -> Vec<(&'static str, Vec<u8>)> {
    let none = |_: &mut Nodes, _: &[usize]| {};
    let plain = Dress {
        root_bone: false,
        a_pose: false,
        z_up_rolled: false,
        units: 1.0,
    };
    let mut out = Vec::new();
    let glb = |a: &Asset| rigkit::io::gltf::to_glb(a).expect("test rig export");
    out.push((
        "t_pose.glb",
        glb(&humanoid("t_pose.glb", &full(&UNITY), plain, 0.0, &none)),
    ));
    let a = Dress {
        a_pose: true,
        ..plain
    };
    out.push((
        "a_pose.glb",
        glb(&humanoid("a_pose.glb", &full(&BLENDER), a, 0.0, &none)),
    ));
    let z = Dress {
        z_up_rolled: true,
        ..plain
    };
    out.push((
        "z_up_rolled.glb",
        glb(&humanoid("z_up_rolled.glb", &full(&UNREAL), z, 0.0, &none)),
    ));
    let m = Dress {
        units: 100.0,
        ..plain
    };
    out.push((
        "mixamo.glb",
        glb(&humanoid("mixamo.glb", &full(&MIXAMO), m, 0.0, &none)),
    ));
    // Kit: root bone above the hips, IK control bones under it, mesh nodes named like bones.
    let kit_names: Vec<(usize, String)> = full(&KIT);
    let kit_extra = |nodes: &mut Nodes, joints: &[usize]| {
        let root = nodes.defs.iter().position(|d| d.name == "Root").unwrap();
        for (side, x) in [("L", 0.1f32), ("R", -0.1)] {
            nodes.add(
                &format!("Foot.{side}"),
                Some(root),
                Transform::from_translation(Vec3::new(x, 0.08, 0.0)),
            );
            nodes.add(
                &format!("PoleTarget.{side}"),
                Some(root),
                Transform::from_translation(Vec3::new(x, 0.5, 0.5)),
            );
        }
        for (k, &node) in joints.iter().enumerate() {
            if kit_rigid("kit", BODY_INDEX[k]) {
                let name = format!("{}~mesh", nodes.defs[node].name);
                nodes.add(&name, Some(node), Transform::IDENTITY);
            }
        }
    };
    let k = Dress {
        root_bone: true,
        ..plain
    };
    let kit = humanoid("kit.glb", &kit_names, k, 0.0, &kit_extra);
    out.push(("kit.glb", mesh_nodes_first(&glb(&kit))));
    let lp: Vec<(usize, String)> = LOW_POLY.iter().map(|(i, n)| (*i, n.to_string())).collect();
    let lp_extra = |nodes: &mut Nodes, joints: &[usize]| {
        // Two leaf joints both called `end` (glTF allows it; the loader makes one `end.N`).
        nodes.add(
            "end",
            Some(joints[2]),
            Transform::from_translation(Vec3::Y * 0.15),
        );
        nodes.add(
            "end~dup",
            Some(joints[0]),
            Transform::from_translation(Vec3::Z * 0.1),
        );
    };
    let l = plain;
    out.push((
        "low_poly.glb",
        mesh_nodes_first(&glb(&humanoid("low_poly.glb", &lp, l, 1.5, &lp_extra))),
    ));
    out
}

/// BODY index of the k-th joint of a full body (identity: all 21 in order).
const BODY_INDEX: [usize; 21] = [
    0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20,
];

/// Rewrites a GLB's JSON so that nodes called `X~mesh` / `X~dup` are called `X`, and moves
/// them to the front of the node list (so the loader keeps their name and renames the bone).
fn mesh_nodes_first(glb: &[u8]) -> Vec<u8> {
    let json_len = u32::from_le_bytes(glb[12..16].try_into().unwrap()) as usize;
    let mut doc: serde_json::Value = serde_json::from_slice(&glb[20..20 + json_len]).unwrap();
    let bin = &glb[20 + json_len..];
    let nodes = doc["nodes"].as_array().unwrap().clone();
    let is_dup = |n: &serde_json::Value| {
        n["name"]
            .as_str()
            .is_some_and(|s| s.ends_with("~mesh") || s.ends_with("~dup"))
    };
    let mut order: Vec<usize> = (0..nodes.len()).filter(|&i| is_dup(&nodes[i])).collect();
    order.extend((0..nodes.len()).filter(|&i| !is_dup(&nodes[i])));
    let mut new_index = vec![0usize; nodes.len()];
    for (new, &old) in order.iter().enumerate() {
        new_index[old] = new;
    }
    let remap = |v: &mut serde_json::Value| {
        if let Some(i) = v.as_u64() {
            *v = (new_index[i as usize] as u64).into();
        }
    };
    let mut out_nodes: Vec<serde_json::Value> = order.iter().map(|&i| nodes[i].clone()).collect();
    for n in &mut out_nodes {
        if let Some(name) = n["name"].as_str() {
            let clean = name
                .trim_end_matches("~mesh")
                .trim_end_matches("~dup")
                .to_string();
            n["name"] = clean.into();
        }
        if let Some(children) = n.get_mut("children").and_then(|c| c.as_array_mut()) {
            children.iter_mut().for_each(remap);
        }
    }
    doc["nodes"] = out_nodes.into();
    for scene in doc["scenes"].as_array_mut().into_iter().flatten() {
        for n in scene["nodes"].as_array_mut().into_iter().flatten() {
            remap(n);
        }
    }
    for skin in doc["skins"].as_array_mut().into_iter().flatten() {
        for n in skin["joints"].as_array_mut().into_iter().flatten() {
            remap(n);
        }
        if let Some(s) = skin.get_mut("skeleton") {
            remap(s);
        }
    }
    for anim in doc["animations"].as_array_mut().into_iter().flatten() {
        for ch in anim["channels"].as_array_mut().into_iter().flatten() {
            if let Some(n) = ch["target"].get_mut("node") {
                remap(n);
            }
        }
    }
    let mut json = serde_json::to_vec(&doc).unwrap();
    json.resize(json.len().next_multiple_of(4), b' ');
    let total = 12 + 8 + json.len() + bin.len();
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend(2u32.to_le_bytes());
    out.extend((total as u32).to_le_bytes());
    out.extend((json.len() as u32).to_le_bytes());
    out.extend(0x4E4F_534Au32.to_le_bytes());
    out.extend(json);
    out.extend_from_slice(bin);
    out
}
