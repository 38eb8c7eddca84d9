//! Issue 27, the CLI items left after the first pass; each test failed before its fix.
//! - `--time` counts from the clip's start (the low-poly rig's clips start at 1.5 s), `--loop`
//!   wraps, times outside the clip are refused by fk, skin, ik and pose, and outputs record the
//!   time sampled; `--frames A..B` writes a JSON per frame (fk) or an OBJ sequence (skin).
//! - `convert` keeps the file's names and writes only skeleton joints to BVH (kit rig).
//!
//! Closed form used: the test rigs walk at 1 m/s along +z from the clip's first key, so the
//! pelvis (rest z = 0) is at z = seconds from the clip's start.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn rig(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../rigkit/tests/rigs")
        .join(name)
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("rigkit-time-convert-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    let _ = std::fs::remove_file(&p);
    p
}

fn rigkit(args: &[&dyn AsRef<std::ffi::OsStr>]) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_rigkit"));
    for a in args {
        c.arg(a);
    }
    c.output().unwrap()
}

fn ok(o: &Output) {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// Exit 1 with a `rigkit: FILE: ...` line holding every word.
fn refused(o: &Output, words: &[&str]) {
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.starts_with("rigkit: "), "{e}");
    for w in words {
        assert!(e.contains(w), "'{w}' not in: {e}");
    }
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn pelvis_z(doc: &serde_json::Value) -> f64 {
    doc["joints"]["pelvis"][2].as_f64().unwrap()
}

#[test]
fn fk_time_counts_from_the_clip_start_and_is_recorded() {
    let lp = rig("low_poly.glb");
    let out = tmp("fk.json");
    for t in ["0", "0.7", "2.4"] {
        ok(&rigkit(&[
            &"fk", &lp, &"--clip", &"Walk", &"--time", &t, &"--out", &out,
        ]));
        let doc = json(&out);
        let want: f64 = t.parse().unwrap();
        assert_eq!(doc["clip"], "Walk");
        assert!((doc["time"].as_f64().unwrap() - want).abs() < 1e-6, "{doc}");
        assert!(
            (pelvis_z(&doc) - want).abs() < 1e-5,
            "t={t}: {}",
            pelvis_z(&doc)
        );
    }
    // 3 s is inside the file's key range (1.5..3.9) but past the clip's 2.4 s: refused.
    std::fs::remove_file(&out).unwrap();
    let o = rigkit(&[
        &"fk", &lp, &"--clip", &"Walk", &"--time", &"3", &"--out", &out,
    ]);
    refused(&o, &["low_poly.glb", "--time 3", "0 to 2.4 s", "--loop"]);
    assert!(!out.exists());
    // --loop wraps: 3 s is 0.6 s into the second pass; the recorded time is the one sampled.
    ok(&rigkit(&[
        &"fk", &lp, &"--clip", &"Walk", &"--time", &"3", &"--loop", &"--out", &out,
    ]));
    let doc = json(&out);
    assert!((doc["time"].as_f64().unwrap() - 0.6).abs() < 1e-5, "{doc}");
    assert!((pelvis_z(&doc) - 0.6).abs() < 1e-4);
    // Negative times wrap too.
    ok(&rigkit(&[
        &"fk", &lp, &"--clip", &"Walk", &"--time", &"-0.4", &"--loop", &"--out", &out,
    ]));
    assert!((json(&out)["time"].as_f64().unwrap() - 2.0).abs() < 1e-5);
}

#[test]
fn skin_ik_and_pose_share_the_time_semantics() {
    let lp = rig("low_poly.glb");
    let out = tmp("skin.json");
    // 0.5 s from the start (the file's 2.0 s): refused before, as it lay before the first key.
    ok(&rigkit(&[
        &"skin", &lp, &"--clip", &"walk", &"--time", &"0.5", &"--out", &out,
    ]));
    assert!((json(&out)["time"].as_f64().unwrap() - 0.5).abs() < 1e-6);
    let o = rigkit(&[
        &"skin", &lp, &"--clip", &"walk", &"--time", &"2.5", &"--out", &out,
    ]);
    refused(&o, &["--time 2.5", "0 to 2.4 s"]);
    let ik = tmp("ik.json");
    let ik_args = |t: &'static str, looped: bool| {
        let mut v: Vec<&dyn AsRef<std::ffi::OsStr>> = vec![
            &"ik",
            &lp,
            &"--root",
            &"thigh_l",
            &"--end",
            &"foot_l",
            &"--target",
            &"0.1,0.2,0.1",
            &"--clip",
            &"Walk",
            &"--time",
            &t,
            &"--out",
            &ik,
        ];
        if looped {
            v.push(&"--loop");
        }
        rigkit(&v)
    };
    // ik clamped 5 s to the clip's end before.
    refused(
        &ik_args("5", false),
        &["low_poly.glb", "--time 5", "0 to 2.4 s"],
    );
    assert!(!ik.exists());
    ok(&ik_args("1.2", false));
    let doc = json(&ik);
    assert_eq!(doc["clip"], "Walk");
    assert!((doc["time"].as_f64().unwrap() - 1.2).abs() < 1e-6, "{doc}");
    ok(&ik_args("3.6", true));
    assert!((json(&ik)["time"].as_f64().unwrap() - 1.2).abs() < 1e-5);
    // --time without --clip is refused everywhere, not ignored.
    let o = rigkit(&[
        &"ik",
        &lp,
        &"--root",
        &"thigh_l",
        &"--end",
        &"foot_l",
        &"--target",
        &"0,0,0",
        &"--time",
        &"1",
        &"--out",
        &ik,
    ]);
    refused(&o, &["--time 1", "--clip"]);
    let help = rigkit(&[&"pose", &"--help"]);
    let text = String::from_utf8_lossy(&help.stdout);
    assert!(
        text.contains("--loop") && text.contains("clip's start"),
        "{text}"
    );
}

#[test]
fn frames_write_one_file_per_frame() {
    let lp = rig("low_poly.glb");
    let out = tmp("seq.json");
    ok(&rigkit(&[
        &"fk",
        &lp,
        &"--clip",
        &"Walk",
        &"--frames",
        &"2..5",
        &"--out",
        &out,
    ]));
    for f in 2..=5 {
        let doc = json(&tmp_name(&out, &format!("seq_{f:04}.json")));
        let t = f as f64 / 30.0;
        assert!((doc["time"].as_f64().unwrap() - t).abs() < 1e-6, "{doc}");
        assert!((pelvis_z(&doc) - t).abs() < 1e-5);
    }
    assert!(!out.exists(), "the un-numbered name is not written");
    // --fps; the last frame of a 2.4 s clip at 10 fps is 24; 25 is refused, no file written.
    ok(&rigkit(&[
        &"fk",
        &lp,
        &"--clip",
        &"Walk",
        &"--frames",
        &"24..24",
        &"--fps",
        &"10",
        &"--out",
        &out,
    ]));
    assert!((pelvis_z(&json(&tmp_name(&out, "seq_0024.json"))) - 2.4).abs() < 1e-5);
    let o = rigkit(&[
        &"fk",
        &lp,
        &"--clip",
        &"Walk",
        &"--frames",
        &"20..25",
        &"--fps",
        &"10",
        &"--out",
        &out,
    ]);
    refused(&o, &["--frames 20..25", "frames 0..24"]);
    assert!(!tmp_name(&out, "seq_0020.json").exists());
    // An OBJ sequence from skin.
    let obj = tmp("walk.obj");
    ok(&rigkit(&[
        &"skin",
        &lp,
        &"--clip",
        &"Walk",
        &"--frames",
        &"0..2",
        &"--out",
        &obj,
    ]));
    let frames: Vec<String> = (0..=2)
        .map(|f| std::fs::read_to_string(tmp_name(&obj, &format!("walk_{f:04}.obj"))).unwrap())
        .collect();
    assert!(frames
        .iter()
        .all(|t| t.lines().filter(|l| l.starts_with("v ")).count() == 104));
    assert_ne!(frames[0], frames[1]);
    let bad = rigkit(&[
        &"fk",
        &lp,
        &"--clip",
        &"Walk",
        &"--frames",
        &"5..2",
        &"--out",
        &out,
    ]);
    refused(&bad, &["--frames", "before"]);
    // The help names the files.
    let help = rigkit(&[&"skin", &"--help"]);
    assert!(String::from_utf8_lossy(&help.stdout).contains("walk_0001.obj"));
}

fn tmp_name(beside: &Path, name: &str) -> PathBuf {
    beside.with_file_name(name)
}

/// Node and mesh names of a .glb (its JSON chunk).
fn glb_names(path: &Path) -> (Vec<Option<String>>, Vec<Option<String>>) {
    let b = std::fs::read(path).unwrap();
    let len = u32::from_le_bytes(b[12..16].try_into().unwrap()) as usize;
    let doc: serde_json::Value = serde_json::from_slice(&b[20..20 + len]).unwrap();
    let names = |key: &str| {
        doc[key]
            .as_array()
            .unwrap()
            .iter()
            .map(|n| n["name"].as_str().map(str::to_string))
            .collect::<Vec<_>>()
    };
    (names("nodes"), names("meshes"))
}

#[test]
fn convert_keeps_the_files_names_and_writes_only_joints_to_bvh() {
    let kit = rig("kit.glb");
    let glb = tmp("kit.glb");
    ok(&rigkit(&[&"convert", &kit, &glb]));
    let (nodes_in, meshes_in) = glb_names(&kit);
    let (nodes_out, meshes_out) = glb_names(&glb);
    // The kit has a bone `Head` and a mesh node `Head`: both keep the name (no `Head.24`).
    assert_eq!(
        nodes_in
            .iter()
            .filter(|n| n.as_deref() == Some("Head"))
            .count(),
        2
    );
    assert_eq!(nodes_out, nodes_in);
    let sorted = |mut v: Vec<Option<String>>| {
        v.sort();
        v
    };
    assert_eq!(sorted(meshes_out), sorted(meshes_in));

    let bvh = tmp("kit.bvh");
    ok(&rigkit(&[&"convert", &kit, &bvh]));
    let text = std::fs::read_to_string(&bvh).unwrap();
    let joints: Vec<&str> = text
        .lines()
        .map(str::trim)
        .filter_map(|l| l.strip_prefix("ROOT ").or_else(|| l.strip_prefix("JOINT ")))
        .collect();
    // Skin joints and their ancestors only, under the file's names, each once.
    let info = rigkit(&[&"info", &kit, &"--joints"]);
    ok(&info);
    for name in ["Hips", "Head", "Arm.L", "Toe.R", "Armature"] {
        assert_eq!(
            joints.iter().filter(|j| **j == name).count(),
            1,
            "{name}: {joints:?}"
        );
    }
    assert!(
        !joints
            .iter()
            .any(|j| j.contains('.') && j.rsplit('.').next().unwrap().parse::<u32>().is_ok()),
        "{joints:?}"
    );
    assert!(
        !joints.contains(&"Body"),
        "the mesh node Body is not a joint: {joints:?}"
    );
    assert!(
        joints.len() < nodes_in.len(),
        "{} of {} nodes",
        joints.len(),
        nodes_in.len()
    );
    // The BVH reads back with as many joints, and its Head is where the glTF bone Head is.
    let fk_bvh = tmp("kit_bvh_fk.json");
    let fk_glb = tmp("kit_glb_fk.json");
    ok(&rigkit(&[&"fk", &bvh, &"--out", &fk_bvh]));
    ok(&rigkit(&[&"fk", &kit, &"--out", &fk_glb]));
    let (a, b) = (json(&fk_bvh), json(&fk_glb));
    assert_eq!(a["joints"].as_object().unwrap().len(), joints.len());
    let bone_head = b["joints"]
        .as_object()
        .unwrap()
        .iter()
        .filter(|(k, _)| k.starts_with("Head"))
        .map(|(_, v)| v.clone())
        .collect::<Vec<_>>();
    let head = &a["joints"]["Head"];
    assert!(
        bone_head
            .iter()
            .any(|v| (0..3)
                .all(|i| (v[i].as_f64().unwrap() - head[i].as_f64().unwrap()).abs() < 1e-4)),
        "BVH Head {head} vs glTF {bone_head:?}"
    );
}

#[test]
fn ik_plot_prints_the_real_error_not_its_axis_floor() {
    let png = tmp("ik.png");
    let o = rigkit(&[
        &"ik-plot",
        &"--targets",
        &"9",
        &"--iterations",
        &"40",
        &"--out",
        &png,
    ]);
    ok(&o);
    let text = String::from_utf8_lossy(&o.stdout);
    let lines: Vec<&str> = text
        .lines()
        .filter(|l| l.contains("median error"))
        .collect();
    assert_eq!(lines.len(), 6, "{text}");
    // Before: every converged solver printed the plot's floor, 1.00e-7 m.
    assert!(!text.contains("1.00e-7"), "{text}");
    // The Jacobian pseudo-inverse converges within 40 iterations far below 1e-7 (or exactly).
    let pinv = lines
        .iter()
        .find(|l| l.trim_start().starts_with("pinv"))
        .unwrap();
    let figure = pinv.rsplit("iterations ").next().unwrap();
    let value: f64 = figure.split_whitespace().next().unwrap().parse().unwrap();
    assert!(value < 1e-7, "{pinv}");
}

#[test]
fn swarm_writes_no_empty_centre_picture() {
    let dir = tmp("swarm");
    let _ = std::fs::remove_dir_all(&dir);
    let o = rigkit(&[&"crowd", &"--scenario", &"swarm", &"--out", &dir]);
    ok(&o);
    assert!(dir.join("trajectories.png").is_file());
    assert!(!dir.join("trajectories_centre.png").exists());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("trajectories_centre.png not written"), "{e}");
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(!out.contains("trajectories_centre.png"), "{out}");
}

/// RGB rows of a PNG.
fn png_rgb(path: &Path) -> (usize, usize, Vec<u8>) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    let channels = info.color_type.samples();
    let (w, h) = (info.width as usize, info.height as usize);
    let rgb = buf[..info.buffer_size()]
        .chunks_exact(channels)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    (w, h, rgb)
}

/// Whether every pixel of columns `x0..w` in rows `y0..y1` is `background`.
fn right_margin_is_clear(
    path: &Path,
    y0: usize,
    y1: usize,
    margin: usize,
    background: [u8; 3],
) -> bool {
    let (w, h, rgb) = png_rgb(path);
    (y0..y1.min(h))
        .all(|y| (w - margin..w).all(|x| rgb[3 * (y * w + x)..3 * (y * w + x) + 3] == background))
}

#[test]
fn captions_fit_their_pictures() {
    // The crowd picture's caption ran past the right edge (key and outcome on one line).
    let dir = tmp("circle100");
    let _ = std::fs::remove_dir_all(&dir);
    ok(&rigkit(&[
        &"crowd",
        &"--scenario",
        &"circle",
        &"--agents",
        &"100",
        &"--out",
        &dir,
    ]));
    assert!(right_margin_is_clear(
        &dir.join("trajectories.png"),
        0,
        78,
        6,
        [255, 255, 255]
    ));
    // The retarget strip's labels name the files: a long path is shrunk to fit.
    let long = tmp(&format!(
        "{}_low_poly.glb",
        "a_motion_file_with_a_long_name_to_show_that_labels_are_measured".repeat(2)
    ));
    std::fs::copy(rig("low_poly.glb"), &long).unwrap();
    let strip = tmp("strip.png");
    let out = tmp("retargeted.glb");
    ok(&rigkit(&[
        &"retarget",
        &"--motion",
        &long,
        &"--onto",
        &rig("t_pose.glb"),
        &"--out",
        &out,
        &"--strip",
        &strip,
    ]));
    let (_, _, rgb) = png_rgb(&strip);
    let background = [rgb[0], rgb[1], rgb[2]];
    assert!(right_margin_is_clear(&strip, 0, 24, 3, background));
}
