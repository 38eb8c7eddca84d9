//! `rigkit physics`: describe writes a description that ragdoll reads back (and an MJCF), the
//! run writes a glb with one clip, a PNG and a JSON report, bad arguments name themselves and
//! leave no file behind.

use std::path::PathBuf;
use std::process::Command;

fn rigkit(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_rigkit"))
        .args(args)
        .output()
        .expect("rigkit runs");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rigkit-physics-cli-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).expect("tmp dir");
    d
}

#[test]
fn describe_then_ragdoll_with_a_push() {
    let d = dir("run");
    let json = d.join("ragdoll.json");
    let xml = d.join("ragdoll.xml");
    let (ok, out, err) = rigkit(&[
        "physics",
        "describe",
        "procedural",
        "--out",
        json.to_str().unwrap(),
        "--mjcf",
        xml.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    assert!(out.contains("19 bodies, 18 joints"), "{out}");
    assert!(std::fs::read_to_string(&xml)
        .unwrap()
        .contains("<freejoint"));
    let glb = d.join("drop.glb");
    let png = d.join("drop.png");
    let report = d.join("drop.json");
    let (ok, out, err) = rigkit(&[
        "physics",
        "ragdoll",
        "procedural",
        "--ragdoll",
        json.to_str().unwrap(),
        "--seconds",
        "1.5",
        "--push",
        "300N@0.5s:front,0.2s",
        "--out",
        glb.to_str().unwrap(),
        "--plot",
        png.to_str().unwrap(),
        "--report",
        report.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    assert!(out.contains("dropped 19 bodies"), "{out}");
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    assert!(r["max_speed"].as_f64().unwrap() < 20.0, "{r}");
    let asset = rigkit::io::load(&glb, &Default::default()).expect("glb loads");
    assert_eq!(asset.clips.len(), 1);
    assert!(
        (asset.clips[0].duration() - 1.5 + 1.0 / 30.0).abs() < 0.02,
        "{}",
        asset.clips[0].duration()
    );
    assert!(std::fs::metadata(&png).unwrap().len() > 1000);
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn bad_arguments_name_themselves() {
    let d = dir("errors");
    let out = d.join("x.glb");
    let o = out.to_str().unwrap();
    for (args, says) in [
        (
            vec![
                "physics",
                "ragdoll",
                "procedural",
                "--push",
                "300N@1s:up,0.2s",
                "--out",
                o,
            ],
            "direction 'up'",
        ),
        (
            vec![
                "physics",
                "ragdoll",
                "procedural",
                "--push",
                "300N@1s:front",
                "--out",
                o,
            ],
            "needs a duration",
        ),
        (
            vec!["physics", "ragdoll", "procedural", "--out", "/tmp/x.obj"],
            "must end in .glb or .gltf",
        ),
        (
            vec!["physics", "track", "procedural", "--out", o],
            "track needs a clip",
        ),
        (
            vec![
                "physics",
                "ragdoll",
                "procedural",
                "--seconds",
                "0",
                "--out",
                o,
            ],
            "--seconds",
        ),
        (
            vec![
                "physics",
                "describe",
                "procedural",
                "--density=-1",
                "--out",
                "/tmp/x.json",
            ],
            "--density",
        ),
    ] {
        let (ok, _, err) = rigkit(&args);
        assert!(!ok, "{args:?} succeeded");
        assert!(err.contains(says), "{args:?}: {err}");
    }
    assert!(!out.exists(), "a failed run left {}", out.display());
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn walk_writes_its_files_and_a_fall_fails_the_command() {
    let d = dir("walk");
    let glb = d.join("walk.glb");
    let png = d.join("walk.png");
    let report = d.join("walk.json");
    let (ok, out, err) = rigkit(&[
        "physics",
        "walk",
        "--seconds",
        "2",
        "--out",
        glb.to_str().unwrap(),
        "--plot",
        png.to_str().unwrap(),
        "--report",
        report.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    assert!(out.contains("walked 2.00 s"), "{out}");
    assert!(glb.is_file() && png.is_file() && report.is_file());
    let fell = d.join("fell.glb");
    let (ok, _, err) = rigkit(&[
        "physics",
        "walk",
        "--seconds",
        "3",
        "--push",
        "1500N@1s:front,0.2s",
        "--out",
        fell.to_str().unwrap(),
    ]);
    assert!(!ok, "a toppled walker must fail the command");
    assert!(
        err.starts_with("rigkit: procedural: the walker FELL at"),
        "{err}"
    );
    let bad = d.join("bad.glb");
    let (ok, _, err) = rigkit(&[
        "physics",
        "walk",
        "--push",
        "350N@1s:up,0.2s",
        "--out",
        bad.to_str().unwrap(),
    ]);
    assert!(!ok && err.contains("direction 'up'"), "{err}");
    assert!(!bad.exists());
}
