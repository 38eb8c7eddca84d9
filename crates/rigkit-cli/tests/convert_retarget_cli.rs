//! `rigkit convert` and `rigkit retarget` end to end: outputs read back with the same content,
//! the mapping report names the pairs, and bad input is an error message, not a panic.

#[path = "../../rigkit/tests/common/mod.rs"]
mod common;

use std::path::PathBuf;
use std::process::Command;

fn rigkit(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_rigkit"))
        .args(args)
        .output()
        .unwrap()
}

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("rigkit-convert-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn convert_gltf_to_glb_and_bvh() {
    let Some(input) = common::data_file("gltf/RiggedFigure.glb") else {
        return;
    };
    let (glb, bvh) = (temp("figure.glb"), temp("figure.bvh"));
    for out in [&glb, &bvh] {
        let run = rigkit(&["convert", input.to_str().unwrap(), out.to_str().unwrap()]);
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
    }
    let a = rigkit::io::load(&input, &Default::default()).unwrap();
    let b = rigkit::io::load(&glb, &Default::default()).unwrap();
    assert_eq!(a.skeleton.names(), b.skeleton.names());
    assert_eq!(a.meshes.len(), b.meshes.len());
    let c = rigkit::io::load(&bvh, &Default::default()).unwrap();
    assert_eq!(c.clips.len(), 1);
    let bad = rigkit(&[
        "convert",
        input.to_str().unwrap(),
        temp("x.obj").to_str().unwrap(),
    ]);
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).starts_with("rigkit: "));
}

#[test]
fn retarget_writes_a_glb_strip_and_report() {
    let (Some(motion), Some(character)) = (
        common::data_file("bvh/cmu_09_01_run.bvh"),
        common::data_file("gltf/CesiumMan.glb"),
    ) else {
        return;
    };
    let (out, strip) = (temp("run.glb"), temp("run.png"));
    let run = rigkit(&[
        "retarget",
        "--motion",
        motion.to_str().unwrap(),
        "--onto",
        character.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--strip",
        strip.to_str().unwrap(),
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    let mapped = report["mapped"].as_array().unwrap();
    assert!(mapped
        .iter()
        .any(|m| m["source"] == "LeftUpLeg" && m["target"] == "leg_joint_L_1"));
    let back = rigkit::io::load(&out, &Default::default()).unwrap();
    assert_eq!(back.clips.len(), 1);
    assert!(std::fs::read(&strip).unwrap().starts_with(b"\x89PNG"));
    let map = temp("bad_map.json");
    std::fs::write(&map, r#"{"leg_joint_L_1": "NoSuchJoint"}"#).unwrap();
    let bad = rigkit(&[
        "retarget",
        "--motion",
        motion.to_str().unwrap(),
        "--onto",
        character.to_str().unwrap(),
        "--map",
        map.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("NoSuchJoint"));
}
