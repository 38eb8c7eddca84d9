//! The test rigs of `tests/rigs/` (built in code) are the committed GLB files, and they load.
//! `RIGKIT_WRITE_RIGS=1 cargo test -p rigkit --test retarget_rigs` rewrites the files.

mod rigs;

use std::path::PathBuf;

fn dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/rigs")
}

#[test]
fn test_rigs_are_the_committed_files() {
    let write = std::env::var("RIGKIT_WRITE_RIGS").is_ok_and(|v| v == "1");
    for (name, bytes) in rigs::build() {
        let path = dir().join(name);
        if write {
            std::fs::write(&path, &bytes).unwrap();
        }
        let committed = std::fs::read(&path).unwrap_or_default();
        assert!(
            committed == bytes,
            "{name}: the committed file differs from what tests/rigs builds (RIGKIT_WRITE_RIGS=1 rewrites it)"
        );
        let asset = rigkit::io::gltf::load_slice(&bytes, name, None).unwrap();
        assert!(asset.clips.len() == 2, "{name}: clips");
        eprintln!(
            "{name}: {} nodes, {} meshes, clip start {:.2}",
            asset.skeleton.len(),
            asset.meshes.len(),
            asset.clips[0].start()
        );
    }
}

mod common;

use glam::{Affine3A, Vec3};
use rigkit::io::{self, Asset, LoadOptions};
use rigkit::pose::local_to_model;
use rigkit::retarget::{
    check, deforming_joints, retarget, retarget_onto, roles, JointMap, Options, Rig, Role, Side,
};
use rigkit::skin::Method;

fn rig_assets() -> Vec<Asset> {
    rigs::build()
        .into_iter()
        .map(|(name, bytes)| rigkit::io::gltf::load_slice(&bytes, name, None).unwrap())
        .collect()
}

fn shared(relative: &str) -> Option<Asset> {
    let path = common::data_file(relative)?;
    Some(io::load(&path, &LoadOptions::default()).unwrap())
}

/// The humanoid characters and motions of `../shared/data` (`None` when the folder is absent).
fn shared_humanoids() -> Vec<Asset> {
    [
        "gltf/CesiumMan.glb",
        "gltf/KayKit_Knight.glb",
        "gltf/RiggedFigure.glb",
        "collada/gz_walk_human.dae",
        "bvh/cmu_16_15_walk.bvh",
        "bvh/cmu_131_01_start_walk_stop.bvh",
    ]
    .iter()
    .filter_map(|f| shared(f))
    .collect()
}

#[test]
fn mapper_uses_only_deforming_joints_and_finds_every_limb() {
    let mut humanoids = rig_assets();
    humanoids.extend(shared_humanoids());
    for asset in &humanoids {
        let sk = &asset.skeleton;
        let ok = deforming_joints(asset);
        let r = roles(sk, &ok);
        let named: Vec<String> = r
            .iter()
            .map(|(k, j)| format!("{}={}", k.name(), sk.name(*j)))
            .collect();
        use Role::*;
        for role in [
            Hips,
            Head,
            UpperArm(Side::Left),
            LowerArm(Side::Left),
            UpperArm(Side::Right),
            LowerArm(Side::Right),
            UpperLeg(Side::Left),
            LowerLeg(Side::Left),
            Foot(Side::Left),
            UpperLeg(Side::Right),
            LowerLeg(Side::Right),
            Foot(Side::Right),
        ] {
            assert!(
                r.contains_key(&role),
                "{}: {} not mapped ({named:?})",
                asset.source,
                role.name()
            );
        }
        assert!(
            r.contains_key(&Spine) || r.contains_key(&Chest),
            "{}: no spine",
            asset.source
        );
        assert_ne!(
            r[&UpperLeg(Side::Left)],
            r[&UpperLeg(Side::Right)],
            "{}",
            asset.source
        );
        // Never a mesh node.
        for m in &asset.meshes {
            assert!(
                !r.values().any(|&j| j == m.node),
                "{}: mesh node {} mapped",
                asset.source,
                sk.name(m.node)
            );
        }
        if asset.source != "low_poly.glb" {
            assert!(
                r.contains_key(&Hand(Side::Left)) && r.contains_key(&Hand(Side::Right)),
                "{}: hands",
                asset.source
            );
        }
        eprintln!("{}: {} roles", asset.source, r.len());
    }
    // The kit: no mesh node, armature, root or control bone; the bones are the renamed joints.
    let kit = rig_assets()
        .into_iter()
        .find(|a| a.source == "kit.glb")
        .unwrap();
    let sk = &kit.skeleton;
    let r = roles(sk, &deforming_joints(&kit));
    for (role, j) in &r {
        let name = sk.name(*j);
        assert!(
            !["Armature", "Root", "Body"].contains(&name)
                && !name.starts_with("Foot.")
                && !name.starts_with("PoleTarget."),
            "kit: {} mapped to {name}",
            role.name()
        );
    }
    assert_eq!(sk.name(r[&Role::Head]), "Head.24", "kit head");
    assert!(sk.name(r[&Role::Foot(Side::Left)]).starts_with("Ankle.L"));
}

/// Largest distance between the skinned (and rigid) vertices of `a` posed by two clips, at 5
/// times over `clip`'s range, over the rest bounding box diagonal; for a skeleton without meshes
/// (BVH), between the joints, over the rest height (the measure for BVH).
fn vertex_error(asset: &Asset, a: &rigkit::anim::Clip, b: &rigkit::anim::Clip) -> f32 {
    let sk = &asset.skeleton;
    let points = |clip: &rigkit::anim::Clip, t: f32| -> Vec<Vec3> {
        let pose = clip.sample_pose(sk.rest_pose(), t).unwrap();
        let mut world = vec![Affine3A::IDENTITY; sk.len()];
        local_to_model(sk, &pose, &mut world).unwrap();
        let mut out: Vec<Vec3> = asset
            .skin_meshes(&pose, Method::Linear)
            .unwrap()
            .into_iter()
            .flat_map(|s| s.positions)
            .collect();
        for m in asset.meshes.iter().filter(|m| m.skin.is_none()) {
            out.extend(
                m.positions
                    .iter()
                    .map(|p| world[m.node].transform_point3(*p)),
            );
        }
        if asset.meshes.is_empty() {
            out.extend(world.iter().map(|m| Vec3::from(m.translation)));
        }
        out
    };
    let rest = points(
        &rigkit::anim::Clip::new("rest", sk.len(), vec![], vec![], vec![]).unwrap(),
        0.0,
    );
    let (lo, hi) = rest
        .iter()
        .fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(l, h), p| {
            (l.min(*p), h.max(*p))
        });
    let norm = if asset.meshes.is_empty() {
        (hi.y - lo.y).max(1e-6)
    } else {
        (hi - lo).length().max(1e-6)
    };
    let mut worst = 0.0f32;
    for k in 0..5 {
        let t = a.start() + a.duration() * k as f32 / 4.0;
        let (pa, pb) = (points(a, t), points(b, t));
        for (x, y) in pa.iter().zip(&pb) {
            worst = worst.max(x.distance(*y));
        }
    }
    worst / norm
}

#[test]
fn every_clip_onto_its_own_character_is_the_identity() {
    let mut assets = rig_assets();
    for f in [
        "gltf/CesiumMan.glb",
        "gltf/KayKit_Knight.glb",
        "gltf/RiggedFigure.glb",
        "gltf/RiggedSimple.glb",
        "gltf/SimpleSkin.gltf",
        "gltf/Fox.glb",
        "gltf/RecursiveSkeletons.glb",
        "collada/gz_walk_human.dae",
        "collada/gz_box_with_double_skeleton.dae",
    ] {
        assets.extend(shared(f));
    }
    // Every shared BVH take, measured against its height.
    if let Some(dir) = common::data_dir() {
        let mut bvh: Vec<String> = std::fs::read_dir(dir.join("bvh"))
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.ends_with(".bvh"))
            .collect();
        bvh.sort();
        assert!(bvh.len() >= 10, "shared BVH takes: {bvh:?}");
        for f in bvh {
            assets.extend(shared(&format!("bvh/{f}")));
        }
    }
    let mut clips = 0;
    for asset in &assets {
        let rig = Rig::of_asset(asset).unwrap();
        let mut worst = (0.0f32, String::new());
        for clip in &asset.clips {
            let r = retarget(&rig, clip, &rig, &JointMap::default(), &Options::default())
                .unwrap_or_else(|e| panic!("{} clip {}: {e}", asset.source, clip.name));
            let e = vertex_error(asset, clip, &r.clip);
            if e > worst.0 {
                worst = (e, clip.name.clone());
            }
            clips += 1;
        }
        eprintln!(
            "{}: {} clips onto itself, worst vertex error {:.2e} of the {} ({})",
            asset.source,
            asset.clips.len(),
            worst.0,
            if asset.meshes.is_empty() {
                "height"
            } else {
                "bbox diagonal"
            },
            worst.1
        );
        if std::env::var("RIGKIT_DEBUG_SELF").is_ok() {
            for clip in &asset.clips {
                let r =
                    retarget(&rig, clip, &rig, &JointMap::default(), &Options::default()).unwrap();
                let sk = &asset.skeleton;
                let t = clip.start() + clip.duration() * 0.5;
                let (mut wa, mut wb) = (
                    vec![Affine3A::IDENTITY; sk.len()],
                    vec![Affine3A::IDENTITY; sk.len()],
                );
                local_to_model(sk, &clip.sample_pose(sk.rest_pose(), t).unwrap(), &mut wa).unwrap();
                local_to_model(sk, &r.clip.sample_pose(sk.rest_pose(), t).unwrap(), &mut wb)
                    .unwrap();
                for j in 0..sk.len() {
                    let d = Vec3::from(wa[j].translation).distance(wb[j].translation.into());
                    if d > 1e-4 && rig.candidates[j] {
                        eprintln!(
                            "  {} {}: {} off by {d:.2e}",
                            asset.source,
                            clip.name,
                            sk.name(j)
                        );
                    }
                }
            }
        }
        assert!(
            worst.0 <= 1e-5,
            "{}: clip {} onto itself moved vertices (joints for BVH) by {:.2e} of the diagonal (height for BVH)",
            asset.source,
            worst.1,
            worst.0
        );
    }
    assert!(clips > 0);
}

#[test]
fn cmu_onto_every_test_rig_stands_and_a_biped_onto_the_fox_is_refused() {
    let Some(walk) = shared("bvh/cmu_16_15_walk.bvh") else {
        return;
    };
    for character in rig_assets() {
        let (out, r) = retarget_onto(
            &walk,
            &walk.clips[0],
            &character,
            &JointMap::default(),
            &Options::default(),
        )
        .unwrap();
        let expected = check::foot_clearance(&walk, &walk.clips[0])
            .unwrap()
            .map(|c| c * r.scale);
        let wrong = check::upright(&out, &out.clips[0], expected).unwrap();
        assert!(wrong.is_empty(), "{}: {wrong:?}", character.source);
        assert_eq!(r.foot_ik, "both legs", "{}", character.source);
        assert!(
            r.unmapped.is_empty() || character.source == "kit.glb",
            "{}: {:?}",
            character.source,
            r.unmapped
        );
    }
    let Some(fox) = shared("gltf/Fox.glb") else {
        return;
    };
    let e = retarget_onto(
        &walk,
        &walk.clips[0],
        &fox,
        &JointMap::default(),
        &Options::default(),
    )
    .expect_err("a biped onto the Fox must be refused");
    let text = e.to_string();
    eprintln!("{text}");
    assert!(
        text.contains("Fox.glb") && text.contains("not a biped"),
        "{text}"
    );
}
