//! The CMU skeleton-only FBX files retargeted onto KayKit_Knight and CesiumMan, with the checks
//! the BVH clips pass in tests/retarget.rs (a compact copy over the public API): the main roles
//! are mapped, every upper/lower arm and leg points where the source's does (within 5°, before
//! the foot clean-up) at every key time, the result with foot IK is upright and keeps its feet
//! at the source's clearance (`retarget::check::upright`), and the GLB reads back.

mod common;

use glam::{Affine3A, Vec3};
use rigkit::io::{self, gltf, LoadOptions};
use rigkit::pose::local_to_model;
use rigkit::retarget::{roles, JointMap, Options};

const MOTIONS: [&str; 2] = [
    "cmu_07_01_walk_isaacgymenvs_fbx7400_binary.fbx",
    "cmu_09_11_run_isaacgymenvs_fbx7400_binary.fbx",
];
const CHARACTERS: [&str; 2] = ["KayKit_Knight.glb", "CesiumMan.glb"];
const LIMB_LIMIT: f32 = 5.0;

fn pos(m: &Affine3A) -> Vec3 {
    m.translation.into()
}

#[test]
fn cmu_fbx_clips_onto_knight_and_cesium_man() {
    let mut failures = Vec::new();
    for motion in MOTIONS {
        let Some(mpath) = common::data_file(&format!("fbx/{motion}")) else {
            return;
        };
        let source = io::load(&mpath, &LoadOptions::default()).unwrap();
        let src_clip = &source.clips[0];
        for character in CHARACTERS {
            let name = format!("{motion} onto {character}");
            let cpath = common::data_file(&format!("gltf/{character}")).unwrap();
            let target = io::load(&cpath, &LoadOptions::default()).unwrap();
            let (ss, ts) = (&source.skeleton, &target.skeleton);
            let (out, r) = rigkit::retarget::retarget_onto(
                &source,
                src_clip,
                &target,
                &JointMap::default(),
                &Options::default(),
            )
            .unwrap();
            let (_, r_no_ik) = rigkit::retarget::retarget_onto(
                &source,
                src_clip,
                &target,
                &JointMap::default(),
                &Options {
                    foot_ik: false,
                    ..Options::default()
                },
            )
            .unwrap();
            let expected = rigkit::retarget::check::foot_clearance(&source, src_clip)
                .unwrap()
                .map(|c| c * r.scale);
            let not_upright =
                rigkit::retarget::check::upright(&out, &out.clips[0], expected).unwrap();
            if !not_upright.is_empty() {
                failures.push(format!("{name}: not upright: {not_upright:?}"));
            }
            let mut back = out;
            back.clips = vec![r.clip.clone()];
            let read = gltf::load_slice(&gltf::to_glb(&back).unwrap(), &name, None).unwrap();
            assert_eq!(read.clips.len(), 1, "{name}: GLB reads back with its clip");
            let rs = roles(ss, &rigkit::retarget::deforming_joints(&source));
            let rt = roles(ts, &rigkit::retarget::deforming_joints(&target));
            common::assert_core_roles_mapped(&name, &r.pairs, &rs, &rt);
            let bones = common::limb_bones(&rs, &rt);
            assert_eq!(
                bones.len(),
                8,
                "{name}: every limb bone has a role on both sides"
            );
            let mut times: Vec<f32> = src_clip
                .rotations()
                .iter()
                .flat_map(|t| t.times.iter().copied())
                .collect();
            times.sort_by(f32::total_cmp);
            times.dedup();
            let mut ws = vec![Affine3A::IDENTITY; ss.len()];
            let mut wt = vec![Affine3A::IDENTITY; ts.len()];
            let mut worst = (0.0f32, String::new());
            for &t in &times {
                local_to_model(
                    ss,
                    &src_clip.sample_pose(ss.rest_pose(), t).unwrap(),
                    &mut ws,
                )
                .unwrap();
                local_to_model(
                    ts,
                    &r_no_ik.clip.sample_pose(ts.rest_pose(), t).unwrap(),
                    &mut wt,
                )
                .unwrap();
                for &((a, b), (c, d)) in &bones {
                    let ds = (pos(&ws[b]) - pos(&ws[a])).normalize();
                    let dt = (pos(&wt[d]) - pos(&wt[c])).normalize();
                    let e = ds.angle_between(dt).to_degrees();
                    if e > worst.0 {
                        worst = (e, format!("{} at t {t:.3}", ts.name(c)));
                    }
                }
            }
            println!(
                "{name}: {} key times, limb direction error max {:.2}° ({}), upright {}",
                times.len(),
                worst.0,
                worst.1,
                not_upright.is_empty()
            );
            if worst.0 > LIMB_LIMIT {
                failures.push(format!("{name}: limb {:.2}° at {}", worst.0, worst.1));
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}
