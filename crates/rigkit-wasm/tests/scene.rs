//! The viewer's `Scene`, run natively: what it hands to JavaScript must be what the library
//! computes (`Asset::skin_meshes`, itself checked against three.js), its crossfade must be the
//! textbook weighted blend of the two clips' samples, and its IK must put the hand on the target.

#[path = "../../rigkit/tests/common/mod.rs"]
mod common;

use glam::{Affine3A, Quat, Vec3};
use rigkit::pose::local_to_model;
use rigkit::skin::Method;
use rigkit::Transform;
use rigkit_wasm::{Files, Scene};

fn vec3s(flat: &[f32]) -> Vec<Vec3> {
    flat.chunks(3).map(Vec3::from_slice).collect()
}

fn max_gap(a: &[Vec3], b: &[Vec3]) -> f32 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(p, q)| p.distance(*q))
        .fold(0.0, f32::max)
}

fn fox() -> Option<(Vec<u8>, rigkit::io::Asset)> {
    let path = common::data_file("gltf/Fox.glb")?;
    Some((
        std::fs::read(&path).unwrap(),
        rigkit::io::gltf::load(&path).unwrap(),
    ))
}

fn model_positions(asset: &rigkit::io::Asset, pose: &[Transform]) -> Vec<Vec3> {
    let mut model = vec![Affine3A::IDENTITY; asset.skeleton.len()];
    local_to_model(&asset.skeleton, pose, &mut model).unwrap();
    model.iter().map(|m| Vec3::from(m.translation)).collect()
}

#[test]
fn skinned_vertices_are_the_librarys() {
    let Some((bytes, asset)) = fox() else { return };
    let mut scene = Scene::load(&bytes, "Fox.glb", 1.0, &Files::new())
        .ok()
        .unwrap();
    for (c, clip) in asset.clips.iter().enumerate() {
        let t = clip.start() + 0.37 * clip.duration();
        scene.play(c as i32).ok().unwrap();
        scene.set_time(t);
        scene.evaluate().ok().unwrap();
        let pose = clip.sample_pose(asset.skeleton.rest_pose(), t).unwrap();
        for (name, method) in [
            ("lbs", Method::Linear),
            ("dqs", Method::DualQuat),
            ("rigid", Method::Rigid),
        ] {
            scene.skin(name).ok().unwrap();
            for out in asset.skin_meshes(&pose, method).unwrap() {
                let got = vec3s(&scene.positions(out.mesh).ok().unwrap());
                assert!(
                    max_gap(&got, &out.positions) < 1e-5,
                    "clip {c} {name}: positions differ"
                );
                let got = vec3s(&scene.normals(out.mesh).ok().unwrap());
                assert!(
                    max_gap(&got, &out.normals) < 1e-5,
                    "clip {c} {name}: normals differ"
                );
            }
        }
        let joints = vec3s(&scene.joint_positions());
        assert!(max_gap(&joints, &model_positions(&asset, &pose)) < 1e-5);
    }
}

/// Weighted blend by formula: translations and scales lerp, rotations normalised-lerp in one
/// hemisphere.
fn mix(a: &Transform, b: &Transform, w: f32) -> Transform {
    let qb = if a.rotation.dot(b.rotation) < 0.0 {
        -b.rotation
    } else {
        b.rotation
    };
    let q = Quat::from_vec4(glam::Vec4::from(a.rotation) * (1.0 - w) + glam::Vec4::from(qb) * w)
        .normalize();
    Transform {
        translation: a.translation.lerp(b.translation, w),
        rotation: q,
        scale: a.scale.lerp(b.scale, w),
    }
}

#[test]
fn crossfade_is_the_weighted_blend_of_both_clips_then_the_new_clip() {
    let Some((bytes, asset)) = fox() else { return };
    let (a, b) = (&asset.clips[0], &asset.clips[1]);
    let rest = asset.skeleton.rest_pose();
    let mut scene = Scene::load(&bytes, "Fox.glb", 1.0, &Files::new())
        .ok()
        .unwrap();
    scene.play(0).ok().unwrap();
    scene.set_time(a.start() + 0.2);
    scene.crossfade_to(1, 1.0).ok().unwrap();
    scene.advance(0.4);
    assert!((scene.fade_weight() - 0.4).abs() < 1e-6);
    scene.evaluate().ok().unwrap();
    scene.skin("lbs").ok().unwrap();
    let pa = a.sample_pose(rest, a.wrap_time(a.start() + 0.6)).unwrap();
    let pb = b.sample_pose(rest, b.wrap_time(b.start() + 0.4)).unwrap();
    let blended: Vec<Transform> = pa.iter().zip(&pb).map(|(x, y)| mix(x, y, 0.4)).collect();
    let want = model_positions(&asset, &blended);
    let scale = want.iter().map(|p| p.length()).fold(0.0, f32::max);
    assert!(max_gap(&vec3s(&scene.joint_positions()), &want) < 1e-5 * scale.max(1.0));

    scene.advance(0.7);
    assert_eq!((scene.clip(), scene.fade_target()), (1, -1));
    assert!((scene.time() - b.wrap_time(b.start() + 1.1)).abs() < 1e-5);
}

#[test]
fn ik_puts_the_hand_on_a_reachable_target() {
    let mut scene = Scene::twisted_arm(2.6).ok().unwrap();
    let names = scene.joint_names();
    let find = |n: &str| names.iter().position(|x| x == n).unwrap();
    let (upper, hand) = (find("upper_arm.l"), find("hand.l"));
    scene.evaluate().ok().unwrap();
    scene.skin("dqs").ok().unwrap();
    let start = vec3s(&scene.joint_positions())[hand];
    let target = start + Vec3::new(-0.1, -0.15, 0.1);
    for solver in ["fabrik", "ccd", "dls", "two-bone"] {
        scene.evaluate().ok().unwrap();
        let report = scene
            .solve_ik(upper, hand, solver, &target.to_array())
            .ok()
            .unwrap();
        scene.skin("dqs").ok().unwrap();
        let reached = vec3s(&scene.joint_positions())[hand];
        assert!(report[2] == 1.0, "{solver}: not reached ({report:?})");
        assert!(
            (reached.distance(target) - report[1]).abs() < 1e-4,
            "{solver}: reported error is not the real one"
        );
        assert!(
            reached.distance(target) < 2e-3,
            "{solver}: hand {} m from the target",
            reached.distance(target)
        );
    }
}

#[test]
fn line_of_action_and_principles_are_the_librarys() {
    use rigkit::expressive::line_of_action::{Curve, LineOfAction, View};
    use rigkit::expressive::principles::Principles;
    let Some((bytes, asset)) = fox() else {
        println!(
            "SKIP: line_of_action_and_principles_are_the_librarys: no gltf/Fox.glb in RIGKIT_DATA"
        );
        return;
    };
    let s = &asset.skeleton;
    let (root, end) = (
        s.find("b_Tail01_012").unwrap(),
        s.find("b_Tail03_014").unwrap(),
    );
    let mut scene = Scene::load(&bytes, "Fox.glb", 1.0, &Files::new())
        .ok()
        .unwrap();
    let walk = asset.clips.iter().position(|c| c.name == "Walk").unwrap();
    let clip = &asset.clips[walk];
    let t = clip.start() + 0.37 * clip.duration();
    scene.play(walk as i32).ok().unwrap();
    scene
        .set_principles(1.5, 1.0, 1.0, 2.0, root, end)
        .ok()
        .unwrap();
    scene.set_time(t);
    scene.evaluate().ok().unwrap();
    let p = Principles {
        exaggeration: 1.5,
        anticipation: 1.0,
        squash: 1.0,
        follow_through: Some((root, end, 2.0)),
        ..Principles::default()
    };
    let want = p
        .apply(s, clip)
        .unwrap()
        .sample_pose(s.rest_pose(), t)
        .unwrap();
    let got: Vec<f32> = scene.local_pose();
    for (j, w) in want.iter().enumerate() {
        let g = &got[10 * j..10 * j + 10];
        assert_eq!(g[3..7], w.rotation.to_array(), "joint {j}");
    }
    // (Errors are not checked here: natively, wasm-bindgen's JsError::new panics.)

    // A stroke up and over, on the tail: the library's solver on the same pose.
    let points = [0.0f32, 0.0, 10.0, 20.0, 30.0, 25.0];
    scene.set_principles(1.0, 0.0, 0.0, 0.0, 0, 0).ok().unwrap();
    let chain = scene
        .set_line_of_action(&points, "side", "b_Tail01_012..b_Tail03_014")
        .ok()
        .unwrap();
    scene.evaluate().ok().unwrap();
    let fit = scene.solve_line_of_action().ok().unwrap();
    let mut pose = clip.sample_pose(s.rest_pose(), t).unwrap();
    let mut solver = LineOfAction::with_cone_limits(s, root, end, 1.75, 0.5).unwrap();
    let curve = Curve::new(
        &points
            .chunks(2)
            .map(glam::Vec2::from_slice)
            .collect::<Vec<_>>(),
    )
    .unwrap();
    let f = solver.solve(s, &mut pose, &curve, View::Side).unwrap();
    assert_eq!(
        chain,
        solver
            .joints()
            .iter()
            .map(|&j| j as u32)
            .collect::<Vec<_>>()
    );
    assert_eq!(fit[1], f.mean_line_distance);
    let got = scene.local_pose();
    for (j, w) in pose.iter().enumerate() {
        assert_eq!(
            got[10 * j + 3..10 * j + 7],
            w.rotation.to_array(),
            "joint {j}"
        );
    }
    assert_eq!(scene.line_of_action_targets().len(), 2 * chain.len());
}

#[test]
fn external_uris_are_io_gltfs() {
    let doc = br#"{"buffers": [{"uri": "a%20b.bin"}, {"uri": "data:,x"}, {"uri": "../up.bin"}],
        "images": [{"uri": "tex/./c.png"}, {"uri": "a%20b.bin"}]}"#;
    assert_eq!(
        rigkit_wasm::gltf_external_uris(doc),
        ["a b.bin".to_string(), "tex/c.png".to_string()]
    );
    assert!(rigkit_wasm::gltf_external_uris(b"glTF").is_empty());
}

/// A stroke over CesiumMan's whole body, neck to right foot, with the chain left to the scene:
/// it takes the two-branch line through the hips, and poses it as the library does, within 2%
/// of the height of the curve.
#[test]
fn a_whole_body_stroke_poses_the_line_through_the_hips() {
    use rigkit::expressive::line_of_action::{choose_chain, Curve, LineOfAction, View};
    let Some(path) = common::data_file("gltf/CesiumMan.glb") else {
        println!("SKIP: a_whole_body_stroke_poses_the_line_through_the_hips: no gltf/CesiumMan.glb in RIGKIT_DATA");
        return;
    };
    let bytes = std::fs::read(&path).unwrap();
    let asset = rigkit::io::gltf::load(&path).unwrap();
    let s = &asset.skeleton;
    let mut scene = Scene::load(&bytes, "CesiumMan.glb", 1.0, &Files::new())
        .ok()
        .unwrap();
    scene.play(0).ok().unwrap();
    let clip = &asset.clips[0];
    let t = clip.start() + 0.25 * clip.duration();
    scene.set_time(t);
    scene.evaluate().ok().unwrap();
    let start = clip.sample_pose(s.rest_pose(), t).unwrap();
    let p = model_positions(&asset, &start);
    let (neck, foot) = (
        s.find("Skeleton_neck_joint_2").unwrap(),
        s.find("leg_joint_R_5").unwrap(),
    );
    let (a, b) = (View::Front.project(p[neck]), View::Front.project(p[foot]));
    let d = b - a;
    let perp = glam::Vec2::new(-d.y, d.x);
    let points: Vec<f32> = (0..=32)
        .flat_map(|i| {
            let u = i as f32 / 32.0;
            (a + d * u + perp * (0.18 * (2.0 * std::f32::consts::PI * u).sin())).to_array()
        })
        .collect();
    let chain = scene.set_line_of_action(&points, "front", "").ok().unwrap();
    let curve = Curve::new(
        &points
            .chunks(2)
            .map(glam::Vec2::from_slice)
            .collect::<Vec<_>>(),
    )
    .unwrap();
    let (r, e, reversed) = choose_chain(s, &start, &curve, View::Front).unwrap();
    let mut solver = LineOfAction::with_cone_limits(s, r, e, 1.75, 0.5).unwrap();
    assert!(
        !reversed && solver.is_two_branch(),
        "chose {}..{}",
        s.name(r),
        s.name(e)
    );
    assert_eq!(
        chain,
        solver
            .joints()
            .iter()
            .map(|&j| j as u32)
            .collect::<Vec<_>>()
    );
    let fit = scene.solve_line_of_action().ok().unwrap();
    let mut pose = start.clone();
    let f = solver.solve(s, &mut pose, &curve, View::Front).unwrap();
    assert_eq!(fit[1], f.mean_line_distance);
    let got = scene.local_pose();
    for (j, w) in pose.iter().enumerate() {
        assert_eq!(
            got[10 * j + 3..10 * j + 7],
            w.rotation.to_array(),
            "joint {j}"
        );
    }
    let (lo, hi) = p
        .iter()
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(l, h), q| {
            (l.min(q.y), h.max(q.y))
        });
    eprintln!(
        "CesiumMan whole-body S in the viewer's scene: {}..{}, bones {:.2}% of height from the curve",
        s.name(r),
        s.name(e),
        100.0 * fit[1] / (hi - lo)
    );
    assert!(fit[1] <= 0.02 * (hi - lo) && fit[2] < 1e-4, "{fit:?}");
}
