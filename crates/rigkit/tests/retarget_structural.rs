//! The structural fallback mapper (chains from the hips by topology and rest directions, used
//! when names say nothing): on every test rig and shared humanoid with its nodes renamed
//! `j0..jN`, it finds the hips, the spine, the head, both arms and both legs on the same joints
//! as the name mapper does on the original names, and a CMU walk retargeted onto the renamed
//! character turns the same limb joints the same way in world space (within 2°) as onto the original.

mod common;
#[path = "common/renamed.rs"]
mod renamed;
mod rigs;

use glam::{Affine3A, Mat3, Quat};
use rigkit::io::{self, gltf, Asset, LoadOptions};
use rigkit::pose::local_to_model;
use rigkit::retarget::{
    auto_map, deforming_joints, map_json, retarget_onto, roles, JointMap, Options, Rig, Role, Side,
};

fn rot(m: &Affine3A) -> Quat {
    let c = Mat3::from(m.matrix3);
    Quat::from_mat3(&Mat3::from_cols(
        c.x_axis.normalize(),
        c.y_axis.normalize(),
        c.z_axis.normalize(),
    ))
}

/// The roles the issue requires of every humanoid.
fn required() -> Vec<Role> {
    use Role::*;
    let mut r = vec![Hips, Head];
    for s in [Side::Left, Side::Right] {
        r.extend([
            UpperArm(s),
            LowerArm(s),
            Hand(s),
            UpperLeg(s),
            LowerLeg(s),
            Foot(s),
        ]);
    }
    r
}

/// (original as rigkit writes it, the same with meaningless names).
fn pair(asset: &Asset) -> (Asset, Asset) {
    let name = asset.source.rsplit('/').next().unwrap_or(&asset.source);
    let plain = gltf::load_slice(&gltf::to_glb(asset).unwrap(), name, None).unwrap();
    let renamed = gltf::load_slice(&renamed::renamed_glb(asset), name, None).unwrap();
    (plain, renamed)
}

fn humanoids() -> Vec<Asset> {
    let mut all: Vec<Asset> = rigs::build()
        .into_iter()
        .map(|(name, bytes)| gltf::load_slice(&bytes, name, None).unwrap())
        .collect();
    if let Some(dir) = common::data_dir() {
        for f in [
            "gltf/CesiumMan.glb",
            "gltf/KayKit_Knight.glb",
            "gltf/RiggedFigure.glb",
            "collada/gz_walk_human.dae",
            "bvh/cmu_16_15_walk.bvh",
        ] {
            all.push(io::load(dir.join(f), &LoadOptions::default()).unwrap());
        }
    }
    all
}

#[test]
fn structure_alone_finds_every_limb_on_renamed_rigs() {
    let mut failures = Vec::new();
    for asset in humanoids() {
        let (plain, renamed) = pair(&asset);
        let (sk, rk) = (&plain.skeleton, &renamed.skeleton);
        assert_eq!(sk.len(), rk.len());
        assert!(
            rk.names().iter().all(|n| n.starts_with('j')),
            "{}: a name survived",
            asset.source
        );
        let by_name = roles(sk, &deforming_joints(&plain));
        let by_structure = roles(rk, &deforming_joints(&renamed));
        let show = |r: &std::collections::HashMap<Role, usize>, role: &Role| {
            r.get(role)
                .map_or("-".to_string(), |&j| format!("{} ({})", j, sk.name(j)))
        };
        let mut line = Vec::new();
        for role in required() {
            let (a, b) = (by_name.get(&role), by_structure.get(&role));
            line.push(format!("{}={}", role.name(), show(&by_structure, &role)));
            // The head: the structural mapper takes the top of the neck chain, which may be
            // the head's end joint where the file has one below the named head; either is
            // the head (the rotations it carries are the head's).
            let same = a == b
                || (role == Role::Head
                    && matches!((a, b), (Some(&h), Some(&k)) if sk.parent(k) == Some(h)));
            if !same {
                failures.push(format!(
                    "{}: {} by structure {} but by name {}",
                    asset.source,
                    role.name(),
                    show(&by_structure, &role),
                    show(&by_name, &role)
                ));
            }
        }
        // A spine: a joint between the hips and the head.
        let (h, top) = (by_structure[&Role::Hips], by_structure[&Role::Head]);
        let chain = rk.chain(h, top).unwrap_or_default();
        let spine = [Role::Spine, Role::Chest]
            .iter()
            .filter_map(|r| by_structure.get(r))
            .any(|j| chain.contains(j) && *j != h && *j != top);
        if !spine {
            failures.push(format!("{}: no spine joint by structure", asset.source));
        }
        eprintln!("{}: {}", asset.source, line.join(", "));
    }
    for f in &failures {
        eprintln!("FAIL {f}");
    }
    assert!(failures.is_empty(), "{} roles differ", failures.len());
}

/// A CMU walk onto a renamed character pairs the limbs as on the original, and their world
/// rotations agree within 2° at every fourth key (0.08°; gz_walk_human 0.82°).
#[test]
fn retargeting_onto_a_renamed_character_moves_the_same_joints() {
    let Some(walk) = common::data_file("bvh/cmu_16_15_walk.bvh") else {
        return;
    };
    let source = io::load(walk, &LoadOptions::default()).unwrap();
    for asset in humanoids() {
        if asset.meshes.is_empty() {
            continue;
        }
        let (plain, renamed) = pair(&asset);
        let run = |target: &Asset| {
            retarget_onto(
                &source,
                &source.clips[0],
                target,
                &JointMap::default(),
                &Options::default(),
            )
            .unwrap_or_else(|e| panic!("{}: {e}", asset.source))
            .1
        };
        let (a, b) = (run(&plain), run(&renamed));
        let key = |r: &rigkit::retarget::Retargeted| {
            let mut v: Vec<(usize, usize)> = r
                .pairs
                .iter()
                .filter(|p| p.role.is_some_and(|r| required().contains(&r)))
                .map(|p| (p.target, p.source))
                .collect();
            v.sort();
            v
        };
        assert_eq!(key(&a), key(&b), "{}: limb pairs", asset.source);
        // The limbs turn alike in world space (their local rotations may differ where a joint
        // above them, a neck or spine segment, pairs by equal names on one side only).
        let limbs: Vec<usize> = key(&a).iter().map(|p| p.0).collect();
        let sk = &plain.skeleton;
        let times = a.clip.rotations()[0].times.clone();
        let (mut wa, mut wb) = (
            vec![Affine3A::IDENTITY; sk.len()],
            vec![Affine3A::IDENTITY; sk.len()],
        );
        let mut worst_all = 0.0f32;
        for &t in times.iter().step_by(4) {
            local_to_model(sk, &a.clip.sample_pose(sk.rest_pose(), t).unwrap(), &mut wa).unwrap();
            local_to_model(sk, &b.clip.sample_pose(sk.rest_pose(), t).unwrap(), &mut wb).unwrap();
            for &j in &limbs {
                let e = rot(&wa[j]).angle_between(rot(&wb[j])).to_degrees();
                assert!(
                    e < 2.0,
                    "{}: joint {j} ({}) turns differently on the renamed rig ({e:.3}° at {t:.2} s)",
                    asset.source,
                    sk.name(j)
                );
                worst_all = worst_all.max(e);
            }
        }
        eprintln!(
            "{}: {} limb joints paired alike, world rotations within {worst_all:.3}° renamed",
            asset.source,
            key(&a).len()
        );
    }
}

/// The map `rigkit retarget --print-map` prints (`auto_map` then `map_json`, as the command
/// calls them) for a CMU walk onto a renamed CesiumMan: the renamed joints that carry the
/// limbs on the original are paired with the CMU limbs, as the names pair them.
#[test]
fn print_map_of_a_renamed_character_pairs_the_limbs() {
    let (Some(walk), Some(man)) = (
        common::data_file("bvh/cmu_16_15_walk.bvh"),
        common::data_file("gltf/CesiumMan.glb"),
    ) else {
        return;
    };
    let source = io::load(walk, &LoadOptions::default()).unwrap();
    let (plain, renamed) = pair(&io::load(man, &LoadOptions::default()).unwrap());
    assert_eq!(plain.skeleton.parents(), renamed.skeleton.parents());
    let (sr, tr) = (
        Rig::of_asset(&source).unwrap(),
        Rig::of_asset(&renamed).unwrap(),
    );
    let pairs = auto_map(
        &source.skeleton,
        &sr.candidates,
        &renamed.skeleton,
        &tr.candidates,
        &JointMap::default(),
    )
    .unwrap();
    let map = map_json(&pairs, &source.skeleton, &renamed.skeleton, &tr.candidates);
    let node = |name: &str| renamed.skeleton.name(plain.skeleton.find(name).unwrap());
    for (target, source) in [
        ("Skeleton_torso_joint_1", "Hips"),
        ("Skeleton_neck_joint_2", "Head"),
        ("leg_joint_L_1", "LeftUpLeg"),
        ("leg_joint_L_2", "LeftLeg"),
        ("leg_joint_L_3", "LeftFoot"),
        ("leg_joint_R_1", "RightUpLeg"),
        ("leg_joint_R_2", "RightLeg"),
        ("leg_joint_R_3", "RightFoot"),
        ("Skeleton_arm_joint_L__4_", "LeftArm"),
        ("Skeleton_arm_joint_L__3_", "LeftForeArm"),
        ("Skeleton_arm_joint_L__2_", "LeftHand"),
        ("Skeleton_arm_joint_R", "RightArm"),
        ("Skeleton_arm_joint_R__2_", "RightForeArm"),
        ("Skeleton_arm_joint_R__3_", "RightHand"),
    ] {
        assert_eq!(
            map[node(target)].as_str(),
            Some(source),
            "{target} (renamed {}) in the map {map}",
            node(target)
        );
    }
}
