//! `rigkit retarget` on the test rigs and the shared data: it refuses instead of writing a
//! broken character, usage errors exit 1 in the one error format, and `--print-map` writes
//! the map `--map` reads back.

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

fn rig(name: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../rigkit/tests/rigs")
        .join(name)
        .display()
        .to_string()
}

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("rigkit-retarget-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn usage_errors_exit_1_in_the_error_format() {
    let o = rigkit(&[
        "retarget", "--motion", "a.bvh", "--onto", "b.glb", "--bogus",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).starts_with("rigkit: command line: "),
        "{}",
        stderr(&o)
    );
    // Enums in any case.
    let out = temp("rot.glb");
    let o = rigkit(&[
        "retarget",
        "--motion",
        &rig("t_pose.glb"),
        "--onto",
        &rig("a_pose.glb"),
        "--root",
        "ROTATION-ONLY",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("µs per frame"), "{}", stderr(&o));
}

#[test]
fn outputs_are_checked_before_work_and_never_partial() {
    let (out, strip) = (temp("never.glb"), temp("s.txt"));
    let o = rigkit(&[
        "retarget",
        "--motion",
        &rig("t_pose.glb"),
        "--onto",
        &rig("kit.glb"),
        "--out",
        out.to_str().unwrap(),
        "--strip",
        strip.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("s.txt: file name: output must end in .png"),
        "{}",
        stderr(&o)
    );
    assert!(!out.exists() && !strip.exists());
}

#[test]
fn clip_names_in_any_case_and_did_you_mean() {
    let out = temp("case.glb");
    let base = ["retarget", "--motion"];
    let run = |clip: &str| {
        let (m, o) = (rig("low_poly.glb"), rig("t_pose.glb"));
        let mut a: Vec<&str> = base.to_vec();
        a.extend([
            m.as_str(),
            "--onto",
            o.as_str(),
            "--clip",
            clip,
            "--out",
            out.to_str().unwrap(),
        ]);
        rigkit(&a)
    };
    assert!(run("walk").status.success());
    let o = run("Wlak");
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(
        e.starts_with("rigkit: ") && e.contains("low_poly.glb: clip 'Wlak'"),
        "{e}"
    );
    assert!(
        e.contains("did you mean 'Walk'") && e.contains("Walk, Stand"),
        "{e}"
    );
}

#[test]
fn print_map_round_trips_through_map() {
    let (a, b, map) = (temp("auto.glb"), temp("mapped.glb"), temp("map.json"));
    let (m, c) = (rig("mixamo.glb"), rig("kit.glb"));
    let o = rigkit(&["retarget", "--motion", &m, "--onto", &c, "--print-map"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let printed: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(printed["Head.24"], "mixamorig:Head", "{printed}");
    assert!(printed.get("Foot.L").is_none() && printed.get("Armature").is_none());
    std::fs::write(&map, &o.stdout).unwrap();
    for (out, extra) in [(&a, None), (&b, Some(&map))] {
        let mut args = vec![
            "retarget",
            "--motion",
            &m,
            "--onto",
            &c,
            "--out",
            out.to_str().unwrap(),
        ];
        if let Some(p) = extra {
            args.extend(["--map", p.to_str().unwrap()]);
        }
        let o = rigkit(&args);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
}

#[test]
fn a_biped_onto_the_fox_is_refused() {
    let (Some(walk), Some(fox)) = (
        common::data_file("bvh/cmu_16_15_walk.bvh"),
        common::data_file("gltf/Fox.glb"),
    ) else {
        return;
    };
    let out = temp("fox.glb");
    let o = rigkit(&[
        "retarget",
        "--motion",
        walk.to_str().unwrap(),
        "--onto",
        fox.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(
        e.starts_with("rigkit: ") && e.contains("Fox.glb: skeleton: not a biped"),
        "{e}"
    );
    assert!(!out.exists());
}
