//! The clips rigkit bakes (ufbx's baking, then rigkit's conversion to Y-up metres, its FK and its
//! LBS) against ufbx's other path: `evaluate_scene` at the same time, which evaluates the curves
//! directly and skins with ufbx's own code (`evaluate_skinning`). Covers what Blender cannot read
//! (the ASCII Maya sausage, with segment scale compensation) and every stack of every file, at the
//! first, middle and last key. Bound: 1e-5 of the rest joints' / rest vertices' diagonal.

mod common;

use glam::{Affine3A, Vec3};
use rigkit::io::fbx::{self, FbxOptions};
use rigkit::skin::Method;

fn diagonal<'a>(points: impl Iterator<Item = &'a Vec3>) -> f32 {
    let (mut lo, mut hi) = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN));
    for p in points {
        lo = lo.min(*p);
        hi = hi.max(*p);
    }
    (hi - lo).length().max(f32::MIN_POSITIVE)
}

fn v3(v: ufbx::Vec3) -> Vec3 {
    Vec3::new(v.x as f32, v.y as f32, v.z as f32)
}

#[test]
fn baked_clips_match_ufbx_evaluation() {
    let Some(dir) = common::data_dir() else {
        println!("SKIP: shared data missing");
        return;
    };
    let mut failures = Vec::new();
    let mut paths: Vec<_> = std::fs::read_dir(dir.join("fbx"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    paths.sort();
    for path in paths {
        let import = fbx::import(&path, &FbxOptions::default()).unwrap();
        let asset = &import.asset;
        let opts = ufbx::LoadOpts {
            connect_broken_elements: true,
            inherit_mode_handling: ufbx::InheritModeHandling::Compensate,
            scale_helper_name: "_scale_helper".into(),
            ..Default::default()
        };
        let scene = ufbx::load_file(path.to_str().unwrap(), opts).unwrap();
        let rest = asset.skeleton.rest_pose().to_vec();
        let mut world = vec![Affine3A::IDENTITY; asset.skeleton.len()];
        rigkit::pose::local_to_model(&asset.skeleton, &rest, &mut world).unwrap();
        let joints_diag = diagonal(
            world
                .iter()
                .map(|m| Vec3::from(m.translation))
                .collect::<Vec<_>>()
                .iter(),
        );
        let rest_skin = asset.skin_meshes(&rest, Method::Linear).unwrap();
        let verts_diag = diagonal(rest_skin.iter().flat_map(|m| m.positions.iter()));
        let (mut worst_j, mut worst_v) = (0.0f32, 0.0f32);
        for (clip, stack) in asset.clips.iter().zip(scene.anim_stacks.iter()) {
            assert_eq!(clip.name, stack.element.name.to_string());
            let mut times: Vec<f32> = clip
                .rotations()
                .iter()
                .flat_map(|t| t.times.iter().copied())
                .collect();
            times.sort_by(f32::total_cmp);
            times.dedup();
            for t in [times[0], times[times.len() / 2], times[times.len() - 1]] {
                let eval = ufbx::evaluate_scene(
                    &scene,
                    &stack.anim,
                    t as f64,
                    ufbx::EvaluateOpts {
                        evaluate_skinning: true,
                        ..Default::default()
                    },
                )
                .unwrap();
                let pose = clip.sample_pose(&rest, t).unwrap();
                rigkit::pose::local_to_model(&asset.skeleton, &pose, &mut world).unwrap();
                for node in eval.nodes.iter().filter(|n| !n.is_root) {
                    let name = node.element.name.to_string();
                    if name.is_empty() || name.starts_with("_scale_helper") {
                        continue;
                    }
                    let Some(j) = asset.skeleton.find(&name) else {
                        continue;
                    };
                    let m = &node.node_to_world;
                    let theirs =
                        import
                            .frame
                            .point(Vec3::new(m.m03 as f32, m.m13 as f32, m.m23 as f32));
                    let e = (Vec3::from(world[j].translation) - theirs).length() / joints_diag;
                    worst_j = worst_j.max(e);
                }
                let ours = asset.skin_meshes(&pose, Method::Linear).unwrap();
                for out in &ours {
                    let mesh = &asset.meshes[out.mesh];
                    let node = eval
                        .nodes
                        .iter()
                        .find(|n| n.element.name.to_string() == mesh.name && n.mesh.is_some())
                        .unwrap();
                    let m = node.mesh.as_ref().unwrap();
                    for (v, &cp) in import.source_positions[out.mesh].iter().enumerate() {
                        let mut p = v3(m.skinned_position.values[cp as usize]);
                        if m.skinned_is_local {
                            let g = &node.geometry_to_world;
                            p = Vec3::new(
                                (g.m00 * p.x as f64
                                    + g.m01 * p.y as f64
                                    + g.m02 * p.z as f64
                                    + g.m03) as f32,
                                (g.m10 * p.x as f64
                                    + g.m11 * p.y as f64
                                    + g.m12 * p.z as f64
                                    + g.m13) as f32,
                                (g.m20 * p.x as f64
                                    + g.m21 * p.y as f64
                                    + g.m22 * p.z as f64
                                    + g.m23) as f32,
                            );
                        }
                        let e = (out.positions[v] - import.frame.point(p)).length() / verts_diag;
                        worst_v = worst_v.max(e);
                    }
                }
            }
        }
        println!(
            "{}: joints {worst_j:.2e}, skinned vertices {worst_v:.2e} of the diagonal",
            path.file_name().unwrap().to_string_lossy()
        );
        if worst_j > 1e-5 || worst_v > 1e-5 {
            failures.push(format!("{}: {worst_j:e} {worst_v:e}", path.display()));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
