//! `rigkit blend` and `rigkit curves`: outputs reload and agree with the source clips.

#[path = "../../rigkit/tests/common/mod.rs"]
mod common;
mod support;

use support::{rigkit, temp};

use glam::Affine3A;
use rigkit::io::{load, LoadOptions};
use rigkit::pose::local_to_model;

/// A clip crossfaded with itself (same time on both sides) is the clip: the BVH written by
/// `rigkit blend --crossfade` reloads to the source's joint positions at every output frame.
#[test]
fn crossfade_of_a_clip_with_itself_round_trips_through_bvh() {
    let Some(src) = common::data_file("bvh/cmu_16_15_walk.bvh") else {
        return;
    };
    let out = temp("self.bvh");
    let run = rigkit(&[
        "blend",
        src.to_str().unwrap(),
        "--clip",
        "0",
        "--clip",
        "0",
        "--crossfade",
        "0.5",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let a = load(&src, &LoadOptions::default()).unwrap();
    let b = load(&out, &LoadOptions::default()).unwrap();
    let (ca, cb) = (&a.clips[0], &b.clips[0]);
    let frames = b.bvh.as_ref().unwrap().frame_count;
    assert_eq!(frames, ((0.5 + ca.duration()) * 30.0).ceil() as usize + 1);
    let (mut ma, mut mb) = (
        vec![Affine3A::IDENTITY; a.skeleton.len()],
        vec![Affine3A::IDENTITY; b.skeleton.len()],
    );
    for k in 0..frames {
        let t = k as f32 / 30.0;
        local_to_model(
            &a.skeleton,
            &ca.sample_pose(a.skeleton.rest_pose(), ca.wrap_time(ca.start() + t))
                .unwrap(),
            &mut ma,
        )
        .unwrap();
        local_to_model(
            &b.skeleton,
            &cb.sample_pose(b.skeleton.rest_pose(), cb.start() + t)
                .unwrap(),
            &mut mb,
        )
        .unwrap();
        for (j, name) in a.skeleton.names().iter().enumerate() {
            let jb = b.skeleton.find(name).unwrap();
            let d = ma[j].translation.distance(mb[jb].translation);
            assert!(d < 1e-3, "frame {k} joint {name}: {d} (CMU units)");
        }
    }
}

#[test]
fn blend_writes_json_poses_and_curves_writes_a_png() {
    let Some(knight) = common::data_file("gltf/KayKit_Knight.glb") else {
        return;
    };
    let k = knight.to_str().unwrap();
    let json = temp("blend.json");
    let run = rigkit(&[
        "blend",
        k,
        "--clip",
        "Walking_A",
        "--clip",
        "Running_A",
        "--weight",
        "0.25",
        "--weight",
        "0.75",
        "--out",
        json.to_str().unwrap(),
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    // One cycle of the blend: 0.25·1.0667 s + 0.75·0.8 s at 30 fps, both ends included.
    let frames = doc["frames"].as_array().unwrap();
    assert_eq!(
        frames.len(),
        ((0.25f32 * 1.0667 + 0.75 * 0.8) * 30.0).round() as usize + 1
    );
    assert_eq!(
        frames[0].as_array().unwrap().len(),
        doc["joints"].as_array().unwrap().len()
    );
    let png = temp("curves.png");
    let run = rigkit(&[
        "curves",
        k,
        "--clip",
        "Walking_A",
        "--joint",
        "hips",
        "--op",
        "reduce",
        "--out",
        png.to_str().unwrap(),
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert_eq!(&std::fs::read(&png).unwrap()[..4], b"\x89PNG");
    let bad = rigkit(&[
        "curves",
        k,
        "--clip",
        "Walking_A",
        "--joint",
        "tail",
        "--op",
        "reduce",
        "--out",
        png.to_str().unwrap(),
    ]);
    assert_eq!(bad.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("joint 'tail'"));
    let bad = rigkit(&[
        "blend",
        k,
        "--clip",
        "Idle",
        "--clip",
        "Nope",
        "--out",
        json.to_str().unwrap(),
    ]);
    assert!(String::from_utf8_lossy(&bad.stderr).contains("clip 'Nope'"));
}
