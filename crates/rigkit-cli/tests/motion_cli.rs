//! `rigkit motion` on the shared CMU clips: `graph` follows a path by A* over the graph (its
//! figures recomputed here from the motion it wrote), `match` and `graph` retarget onto
//! CesiumMan with `--onto` (the character's hips travel the synthesized path times the
//! retarget's scale), and bad input is refused with a named error and nothing written.

#[path = "../../rigkit/tests/common/mod.rs"]
mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use glam::{Affine3A, Vec2, Vec3};
use rigkit::anim::SamplingCache;
use rigkit::io::{self, Asset, LoadOptions};
use rigkit::motion::controller::closest_on_path;
use rigkit::pose::local_to_model;

const CLIPS: [&str; 3] = [
    "cmu_16_15_walk.bvh",
    "cmu_16_19_walk_90deg_right_turn.bvh",
    "cmu_35_01_walk.bvh",
];

/// A gentle 12 m curve: 6 m straight, then a quarter circle of radius 4 m to the right.
fn path_points() -> Vec<[f32; 2]> {
    let mut p: Vec<[f32; 2]> = (0..=6).map(|z| [0.0, z as f32]).collect();
    for k in 1..=8 {
        let a = k as f32 / 8.0 * std::f32::consts::FRAC_PI_2;
        p.push([4.0 - 4.0 * a.cos(), 6.0 + 4.0 * a.sin()]);
    }
    p
}

fn rigkit(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_rigkit"))
        .args(args)
        .output()
        .unwrap()
}

/// A folder of one test's own (removed at its end).
fn temp_dir(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("rigkit-motion-cli-{}-{test}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn json(o: &std::process::Output) -> serde_json::Value {
    assert!(o.status.success(), "{}", stderr(o));
    serde_json::from_slice(&o.stdout).unwrap()
}

/// World positions of `joint` over `frames` frames at 60 Hz of the first clip.
fn joint_path(asset: &Asset, joint: usize, frames: usize) -> Vec<Vec3> {
    let clip = &asset.clips[0];
    let sk = &asset.skeleton;
    let mut pose = sk.rest_pose().to_vec();
    let mut model = vec![Affine3A::IDENTITY; sk.len()];
    let mut cache = SamplingCache::new(clip);
    (0..frames)
        .map(|k| {
            let t = clip.start() + k as f32 / 60.0;
            clip.sample(t, &mut cache, &mut pose).unwrap();
            local_to_model(sk, &pose, &mut model).unwrap();
            Vec3::from(model[joint].translation)
        })
        .collect()
}

fn ground_travel(p: &[Vec3]) -> f32 {
    p.windows(2)
        .map(|w| Vec2::new(w[1].x - w[0].x, w[1].z - w[0].z).length())
        .sum()
}

/// The character's hips: the target of the retarget report's "hips" pair.
fn hips_of(asset: &Asset, report: &serde_json::Value) -> usize {
    let pair = report["mapped"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["role"] == "hips")
        .unwrap_or_else(|| panic!("no hips pair in {report}"));
    asset
        .skeleton
        .find(pair["target"].as_str().unwrap())
        .unwrap()
}

fn load(p: &Path) -> Asset {
    io::load(p, &LoadOptions::default()).unwrap()
}

#[test]
fn graph_follows_a_path_and_retargets_onto_cesium_man() {
    let Some(data) = common::data_dir() else {
        println!("SKIP: no shared data (RIGKIT_DATA)");
        return;
    };
    let dir = temp_dir("graph");
    let clips: Vec<String> = CLIPS
        .iter()
        .map(|c| data.join("bvh").join(c).display().to_string())
        .collect();
    let points = path_points();
    let path = dir.join("path.json");
    std::fs::write(
        &path,
        serde_json::json!({"points": points, "speed": 1.3}).to_string(),
    )
    .unwrap();
    let points: Vec<Vec2> = points.iter().map(|p| Vec2::from(*p)).collect();
    let (out, onto) = (dir.join("graph.glb"), dir.join("graph_cesium.glb"));
    let mut args = vec!["motion", "graph", "--clips"];
    args.extend(clips.iter().map(String::as_str));
    args.extend(["--scale", "0.056444", "--mirror", "--path"]);
    args.push(path.to_str().unwrap());
    let plain = {
        let mut a = args.clone();
        a.extend(["--out", out.to_str().unwrap()]);
        json(&rigkit(&a))
    };
    println!("motion graph: {plain}");
    assert!(dir.join("graph.png").exists());
    // The figures again from the motion written: the simulation bone's ground path.
    let motion = load(&out);
    let frames = (plain["seconds"].as_f64().unwrap() * 60.0).round() as usize;
    let duration = motion.clips[0].duration();
    assert!(
        (duration - (frames - 1) as f32 / 60.0).abs() < 1e-4,
        "{duration} s"
    );
    let root = joint_path(&motion, motion.skeleton.find("Simulation").unwrap(), frames);
    let mean = root
        .iter()
        .map(|p| closest_on_path(&points, Vec2::new(p.x, p.z)).1)
        .sum::<f32>()
        / frames as f32;
    let reported = plain["mean_distance_to_path"].as_f64().unwrap() as f32;
    assert!((mean - reported).abs() < 1e-3, "{mean} vs {reported}");
    assert!(reported <= 0.3, "mean distance to the path {reported} m");
    let last = root.last().unwrap();
    let reached = closest_on_path(&points, Vec2::new(last.x, last.z)).0;
    assert!(reached > 11.0, "reached {reached} m of 12.3");
    // No frame of the written motion jumps: the hips move at most 5 cm a frame (60 Hz).
    let hips_path = joint_path(&motion, motion.skeleton.find("Hips").unwrap(), frames);
    let step = hips_path
        .windows(2)
        .map(|w| (w[1] - w[0]).length())
        .fold(0.0, f32::max);
    assert!(step < 0.05, "hips step {step} m");
    // Onto CesiumMan: the same walk, the hips' travel scaled by the retarget's leg ratio.
    let cesium = data.join("gltf/CesiumMan.glb");
    let retargeted = {
        let mut a = args.clone();
        a.extend([
            "--out",
            onto.to_str().unwrap(),
            "--onto",
            cesium.to_str().unwrap(),
        ]);
        json(&rigkit(&a))
    };
    for k in [
        "mean_distance_to_path",
        "transitions",
        "seconds",
        "kept_transitions",
    ] {
        assert_eq!(plain[k], retargeted[k], "{k}");
    }
    let r = &retargeted["retarget"];
    assert_eq!(r["upright"], true, "{r}");
    let scale = r["scale"].as_f64().unwrap() as f32;
    let character = load(&onto);
    assert!(!character.meshes.is_empty() && character.clips.len() == 1);
    let d = character.clips[0].duration();
    assert!((d - duration).abs() < 1e-4, "{d} s vs {duration} s");
    let cesium_hips = joint_path(&character, hips_of(&character, r), frames);
    let (a, b) = (
        ground_travel(&hips_path) * scale,
        ground_travel(&cesium_hips),
    );
    println!("hips travel: source {a:.3} m x scale, CesiumMan {b:.3} m (scale {scale:.3})");
    assert!((a - b).abs() < 0.02 * a, "{a} vs {b}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn match_retargets_and_bad_input_is_refused() {
    let Some(data) = common::data_dir() else {
        println!("SKIP: no shared data (RIGKIT_DATA)");
        return;
    };
    let dir = temp_dir("match");
    let db = dir.join("db.rkm");
    let mut args = vec!["motion", "db", "--clips"];
    let clips: Vec<String> = CLIPS
        .iter()
        .map(|c| data.join("bvh").join(c).display().to_string())
        .collect();
    args.extend(clips.iter().map(String::as_str));
    args.extend([
        "--scale",
        "0.056444",
        "--mirror",
        "--out",
        db.to_str().unwrap(),
    ]);
    let o = rigkit(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let stick = dir.join("stick.json");
    std::fs::write(
        &stick,
        r#"{"dt": 0.5, "velocity": [[0, 1.3], [0, 1.3], [0.9, 0.9], [1.3, 0]]}"#,
    )
    .unwrap();
    let cesium = data.join("gltf/CesiumMan.glb");
    let out = dir.join("walk_cesium.glb");
    let base = [
        "motion",
        "match",
        "--db",
        db.to_str().unwrap(),
        "--input",
        stick.to_str().unwrap(),
        "--seconds",
        "8",
    ];
    let mut a = base.to_vec();
    a.extend([
        "--out",
        out.to_str().unwrap(),
        "--onto",
        cesium.to_str().unwrap(),
    ]);
    let report = json(&rigkit(&a));
    assert_eq!(report["retarget"]["upright"], true);
    assert!(report["desired_distance_mean"].as_f64().unwrap() <= 0.3);
    let character = load(&out);
    assert!(!character.meshes.is_empty());
    let d = character.clips[0].duration();
    assert!((d - 479.0 / 60.0).abs() < 1e-4, "{d} s");
    let h = joint_path(&character, hips_of(&character, &report["retarget"]), 480);
    // CesiumMan walks: about 8 s x 1.3 m/s x the leg ratio of ground travel.
    let scale = report["retarget"]["scale"].as_f64().unwrap() as f32;
    let travel = ground_travel(&h) / scale;
    assert!((8.0..12.5).contains(&travel), "travel {travel} m");
    // --onto writes a character: a .bvh output is refused before anything runs.
    let mut a = base.to_vec();
    let bvh = dir.join("walk.bvh");
    a.extend([
        "--out",
        bvh.to_str().unwrap(),
        "--onto",
        cesium.to_str().unwrap(),
    ]);
    let o = rigkit(&a);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).starts_with("rigkit: "), "{}", stderr(&o));
    assert!(!bvh.exists() && !dir.join("walk.png").exists());
    // Not a biped: refused, naming the character, nothing written.
    let mut a = base.to_vec();
    let fox = dir.join("fox.glb");
    let fox_in = data.join("gltf/Fox.glb");
    a.extend([
        "--out",
        fox.to_str().unwrap(),
        "--onto",
        fox_in.to_str().unwrap(),
    ]);
    let o = rigkit(&a);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("Fox.glb"), "{}", stderr(&o));
    assert!(!fox.exists() && !dir.join("fox.png").exists());
    // NaN in a stick script: a named error.
    std::fs::write(&stick, r#"{"dt": 0.1, "velocity": [[NaN, 1.3]]}"#).unwrap();
    let walk = dir.join("walk.glb");
    let mut a = base.to_vec();
    a.extend(["--out", walk.to_str().unwrap()]);
    let o = rigkit(&a);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("stick.json"), "{}", stderr(&o));
    assert!(!walk.exists());
    // A stick script where the graph needs a path.
    std::fs::write(&stick, r#"{"dt": 0.1, "velocity": [[0, 1.3]]}"#).unwrap();
    let mut a = vec!["motion", "graph", "--clips"];
    a.extend(clips.iter().map(String::as_str));
    a.extend(["--scale", "0.056444", "--path", stick.to_str().unwrap()]);
    a.extend(["--out", walk.to_str().unwrap()]);
    let o = rigkit(&a);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("expected a path"), "{}", stderr(&o));
    assert!(!walk.exists());
    // A straight walk and a straight run cannot turn 45 degrees: refused, not walked away from.
    std::fs::write(
        &stick,
        r#"{"points": [[0, 0], [0, 6], [3, 9], [6, 9]], "speed": 1.3}"#,
    )
    .unwrap();
    let straight: Vec<String> = ["cmu_16_15_walk.bvh", "cmu_09_01_run.bvh"]
        .iter()
        .map(|c| data.join("bvh").join(c).display().to_string())
        .collect();
    let mut a = vec!["motion", "graph", "--clips"];
    a.extend(straight.iter().map(String::as_str));
    a.extend([
        "--scale",
        "0.056444",
        "--mirror",
        "--path",
        stick.to_str().unwrap(),
    ]);
    a.extend(["--out", walk.to_str().unwrap()]);
    let o = rigkit(&a);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).starts_with("rigkit: motion graph: cannot follow the path: no progress past"),
        "{}",
        stderr(&o)
    );
    assert!(!walk.exists() && !dir.join("walk.png").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn tags_restrict_match_and_graph_and_unknown_tags_are_refused() {
    let Some(data) = common::data_dir() else {
        println!("SKIP: no shared data (RIGKIT_DATA)");
        return;
    };
    let dir = temp_dir("tags");
    let db = dir.join("db.rkm");
    let clips: Vec<String> = CLIPS
        .iter()
        .chain(&["cmu_09_01_run.bvh"])
        .map(|c| data.join("bvh").join(c).display().to_string())
        .collect();
    let mut args = vec!["motion", "db", "--clips"];
    args.extend(clips.iter().map(String::as_str));
    // A user label beside the tags read from the file names.
    args.extend(["--tag", "cmu_35_01_walk=slow", "--scale", "0.056444"]);
    args.extend(["--mirror", "--out", db.to_str().unwrap()]);
    let o = rigkit(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let stick = dir.join("stick.json");
    std::fs::write(&stick, r#"{"dt": 1, "velocity": [[0, 1.3], [1.3, 0]]}"#).unwrap();
    let out = dir.join("walk.glb");
    let matching = |tags: &str| {
        rigkit(&[
            "motion",
            "match",
            "--db",
            db.to_str().unwrap(),
            "--input",
            stick.to_str().unwrap(),
            "--seconds",
            "2",
            "--out",
            out.to_str().unwrap(),
            "--tags",
            tags,
        ])
    };
    // The user's label and a name tag select ranges (which frames play is tested in the
    // library, `motion_matching::a_tag_filter_plays_only_tagged_frames`).
    let report = json(&matching("slow,run"));
    assert!(report["searches"].as_u64().unwrap() >= 20);
    assert!(out.exists() && dir.join("walk.png").exists());
    std::fs::remove_file(&out).unwrap();
    std::fs::remove_file(dir.join("walk.png")).unwrap();
    for (tags, problem) in [
        ("dance", "tags: no range is tagged 'dance'"),
        ("walk,Walk", "tags: no range is tagged 'Walk'"),
    ] {
        let o = matching(tags);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{e}");
        assert!(
            e.starts_with(&format!("rigkit: {}: {problem}", db.display())),
            "{e}"
        );
        assert!(!out.exists() && !dir.join("walk.png").exists());
    }
    // The graph: from the walks only (the run's frames are never kept), and refused by name.
    let path = dir.join("path.json");
    let pts = path_points();
    std::fs::write(
        &path,
        serde_json::json!({"points": pts, "speed": 1.3}).to_string(),
    )
    .unwrap();
    let graph = |tags: &str| {
        let mut a = vec!["motion", "graph", "--clips"];
        a.extend(clips.iter().map(String::as_str));
        a.extend(["--scale", "0.056444", "--mirror", "--tags", tags]);
        a.extend([
            "--path",
            path.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        rigkit(&a)
    };
    let o = graph("dance");
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).starts_with("rigkit: motion graph: tags: no range is tagged 'dance'"),
        "{}",
        stderr(&o)
    );
    assert!(!out.exists());
    let walks = json(&graph("walk"));
    println!("graph --tags walk: {walks}");
    assert!(walks["mean_distance_to_path"].as_f64().unwrap() <= 0.3);
    assert!(out.exists());
    std::fs::remove_dir_all(&dir).unwrap();
}
