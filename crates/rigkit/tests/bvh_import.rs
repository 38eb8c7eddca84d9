//! BVH import and export against bvhio and Blender (reference/{bvhio,blender}/positions.json),
//! round trips through the exporter, and the importer's errors.

mod common;

use std::path::PathBuf;

use glam::{Affine3A, EulerRot, Quat, Vec3};
use rigkit::anim::{Clip, Interpolation, Track};
use rigkit::io::bvh::{self, BvhLayout, Channel};
use rigkit::io::Asset;
use rigkit::pose::local_to_model;
use rigkit::{JointDef, Skeleton, Transform};

const FILES: [&str; 8] = [
    "cmu_01_01_jumps_turn_around.bvh",
    "cmu_09_01_run.bvh",
    "cmu_09_06_run.bvh",
    "cmu_131_01_start_walk_stop.bvh",
    "cmu_16_08_run_sudden_stop.bvh",
    "cmu_16_15_walk.bvh",
    "cmu_16_19_walk_90deg_right_turn.bvh",
    "cmu_35_01_walk.bvh",
];

/// Joint positions written by `reference/<tool>/make_reference.py`.
fn reference(tool: &str) -> serde_json::Value {
    let path = common::project_root().join(format!("reference/{tool}/positions.json"));
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// World positions of every joint at `time` of the asset's first clip (rest pose for `None`).
fn positions(asset: &Asset, time: Option<f32>) -> Vec<Vec3> {
    let s = &asset.skeleton;
    let mut pose = s.rest_pose().to_vec();
    if let Some(t) = time {
        pose = asset.clips[0].sample_pose(s.rest_pose(), t).unwrap();
    }
    let mut model = vec![Affine3A::IDENTITY; s.len()];
    local_to_model(s, &pose, &mut model).unwrap();
    model.iter().map(|m| Vec3::from(m.translation)).collect()
}

/// Vertical extent of the rest pose, End Sites included.
fn height(asset: &Asset) -> f32 {
    let p = positions(asset, None);
    let (lo, hi) = p.iter().fold((f32::MAX, f32::MIN), |(lo, hi), v| {
        (lo.min(v.y), hi.max(v.y))
    });
    hi - lo
}

fn layout(asset: &Asset) -> &BvhLayout {
    asset.bvh.as_ref().unwrap()
}

/// Largest distance between the FK positions of same-named joints of two assets at `frames`.
fn max_difference(a: &Asset, b: &Asset, frames: impl Iterator<Item = usize> + Clone) -> f32 {
    let mut worst = 0f32;
    for f in frames {
        let pa = positions(a, Some(layout(a).time_of_frame(f)));
        let pb = positions(b, Some(layout(b).time_of_frame(f)));
        for (j, name) in a.skeleton.names().iter().enumerate() {
            let k = b
                .skeleton
                .find(name)
                .unwrap_or_else(|| panic!("'{name}' lost"));
            worst = worst.max(pa[j].distance(pb[k]));
        }
    }
    worst
}

fn check_against_reference(asset: &Asset, expected: &serde_json::Value, label: &str) -> f32 {
    let names = expected["joints"].as_array().unwrap();
    let tolerance = 1e-4 * height(asset);
    let mut worst = 0f32;
    for f in expected["frames"].as_array().unwrap() {
        let f = f.as_u64().unwrap() as usize;
        let got = positions(asset, Some(layout(asset).time_of_frame(f)));
        for (name, want) in names
            .iter()
            .zip(expected["positions"][f.to_string()].as_array().unwrap())
        {
            let j = asset.skeleton.find(name.as_str().unwrap()).unwrap();
            let w: Vec<f32> = want
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap() as f32)
                .collect();
            let d = got[j].distance(Vec3::from_slice(&w));
            assert!(
                d <= tolerance,
                "{label} frame {f} joint {name}: {} vs {w:?} ({d} > {tolerance})",
                got[j]
            );
            worst = worst.max(d / height(asset));
        }
    }
    worst
}

/// bvhio and Blender's importer are two independent readers; both must agree with rigkit.
#[test]
fn fk_positions_match_bvhio_and_blender_on_every_shared_file() {
    for tool in ["bvhio", "blender"] {
        let reference = reference(tool);
        for file in FILES {
            let Some(path) = common::data_file(&format!("bvh/{file}")) else {
                return;
            };
            let asset = bvh::load(&path, 1.0).unwrap();
            let expected = &reference["files"][file];
            assert_eq!(
                layout(&asset).frame_count as u64,
                expected["frame_count"].as_u64().unwrap()
            );
            let non_end = layout(&asset).end_sites.iter().filter(|e| !**e).count();
            assert_eq!(
                non_end,
                expected["joints"].as_array().unwrap().len(),
                "{file}"
            );
            let worst = check_against_reference(&asset, expected, &format!("{tool}: {file}"));
            eprintln!(
                "{file}: {} joints, max |rigkit - {tool}| = {worst:.2e} of height",
                asset.skeleton.len()
            );
        }
    }
}

#[test]
fn synthetic_file_matches_bvhio_offsets_positions_and_orders() {
    // Root OFFSET replaced by position channels, a partial position channel on a child, two
    // rotation channels, CHANNELS 0, angles beyond ±90° and 180°.
    let path = common::project_root().join("reference/bvhio/synthetic.bvh");
    let asset = bvh::load(&path, 1.0).unwrap();
    let worst = check_against_reference(
        &asset,
        &reference("bvhio")["files"]["synthetic.bvh"],
        "synthetic",
    );
    eprintln!("synthetic.bvh: max |rigkit - bvhio| = {worst:.2e} of height");
    assert_eq!(
        asset.skeleton.names(),
        [
            "Base",
            "Slider",
            "Fixed",
            "Wrist",
            "Wrist_End",
            "Other",
            "Other_End"
        ]
    );
}

#[test]
fn layout_and_clip_of_a_cmu_file() {
    let Some(path) = common::data_file("bvh/cmu_131_01_start_walk_stop.bvh") else {
        return;
    };
    let asset = bvh::load(&path, 0.056).unwrap();
    let l = layout(&asset);
    assert_eq!((l.frame_count, l.frame_time), (994, 0.0083333));
    let zxy = [Channel::Zrotation, Channel::Xrotation, Channel::Yrotation];
    let zyx = [Channel::Zrotation, Channel::Yrotation, Channel::Xrotation];
    let count = |order: &[Channel]| {
        l.channels
            .iter()
            .filter(|c| c.ends_with(order) && c.len() == 3)
            .count()
    };
    assert_eq!((count(&zxy), count(&zyx)), (12, 18)); // plus the root's six channels (Z Y X)
    assert_eq!(l.end_sites.iter().filter(|e| **e).count(), 7);
    assert!(asset.skeleton.find("LeftToe_End").is_some());
    let clip = &asset.clips[0];
    assert_eq!(clip.name, "cmu_131_01_start_walk_stop");
    assert_eq!((clip.translations().len(), clip.rotations().len()), (1, 31));
    assert!((clip.end() - 993.0 * 0.0083333).abs() < 1e-5);
    // Scale multiplies offsets: LeftHip's OFFSET is 1.24777 -1.64261 0.71711.
    let hip = asset.skeleton.find("LeftHip").unwrap();
    assert!(asset.skeleton.rest_pose()[hip]
        .translation
        .abs_diff_eq(Vec3::new(1.24777, -1.64261, 0.71711) * 0.056, 1e-7));
}

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("rigkit-bvh-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn export_then_import_gives_the_same_motion_on_every_shared_file() {
    for file in FILES {
        let Some(path) = common::data_file(&format!("bvh/{file}")) else {
            return;
        };
        let original = bvh::load(&path, 1.0).unwrap();
        let out = temp(file);
        bvh::save_asset(&out, &original, Some(0), 0.0).unwrap();
        let back = bvh::load(&out, 1.0).unwrap();
        assert_eq!(back.skeleton.names(), original.skeleton.names());
        assert_eq!(layout(&back), layout(&original));
        let frames = (0..layout(&original).frame_count).step_by(50);
        let worst = max_difference(&original, &back, frames);
        eprintln!(
            "{file}: export -> import, max FK difference {worst:.2e} (height {:.1})",
            height(&original)
        );
        assert!(worst <= 1e-5, "{file}: {worst} file units");
    }
}

#[test]
fn export_without_a_layout_uses_default_channels_and_survives_gimbal_lock() {
    // cmu_16_19's root turns through -89° about Y; written in the default Z X Y order instead of the
    // file's Z Y X, and sampled at the file's own frame rate.
    for file in [
        "cmu_16_19_walk_90deg_right_turn.bvh",
        "cmu_131_01_start_walk_stop.bvh",
    ] {
        let Some(path) = common::data_file(&format!("bvh/{file}")) else {
            return;
        };
        let mut original = bvh::load(&path, 1.0).unwrap();
        let frame_time = layout(&original).frame_time;
        let kept = original.bvh.take();
        let out = temp(&format!("default_{file}"));
        bvh::save_asset(&out, &original, Some(0), frame_time).unwrap();
        original.bvh = kept;
        let back = bvh::load(&out, 1.0).unwrap();
        let l = layout(&back);
        assert_eq!(
            l.channels[0],
            [
                Channel::Xposition,
                Channel::Yposition,
                Channel::Zposition,
                Channel::Zrotation,
                Channel::Xrotation,
                Channel::Yrotation
            ]
        );
        assert!(l.channels[1..]
            .iter()
            .all(|c| c == &[Channel::Zrotation, Channel::Xrotation, Channel::Yrotation]));
        assert_eq!(l.frame_count, layout(&original).frame_count);
        let worst = max_difference(&original, &back, (0..l.frame_count).step_by(10));
        eprintln!("{file}: default-layout export, max FK difference {worst:.2e}");
        assert!(worst <= 1e-5, "{file}: {worst} file units");
    }
}

#[test]
fn default_export_through_exact_gimbal_lock_is_exact_and_continuous() {
    // Middle (X) angle of Z X Y sweeps through exactly 90°, where Z and Y are the same axis.
    let skeleton = Skeleton::new(vec![
        JointDef {
            name: "root".into(),
            parent: None,
            rest: Transform::IDENTITY,
        },
        JointDef {
            name: "arm".into(),
            parent: Some(0),
            rest: Transform::from_translation(Vec3::new(0.0, 1.0, 0.5)),
        },
        JointDef {
            name: "hand".into(),
            parent: Some(1),
            rest: Transform::from_translation(Vec3::new(1.0, 0.0, 0.0)),
        },
    ])
    .unwrap();
    let frames = 41;
    let times: Vec<f32> = (0..frames).map(|f| f as f32 * 0.1).collect();
    let rotations: Vec<Quat> = (0..frames)
        .map(|f| {
            let t = f as f32 / (frames - 1) as f32;
            Quat::from_euler(
                EulerRot::ZXY,
                2.0 * t,
                (70.0 + 40.0 * t).to_radians(),
                1.0 - t,
            )
        })
        .collect();
    let tracks = vec![Track::new(1, Interpolation::Linear, times.clone(), rotations).unwrap()];
    let clip = Clip::new("lock", 3, Vec::new(), tracks, Vec::new()).unwrap();
    let layout = BvhLayout::for_skeleton(&skeleton, Some(&clip), 0.1).unwrap();
    assert_eq!(layout.frame_count, frames);
    let mut text = Vec::new();
    bvh::write(&skeleton, Some(&clip), &layout, &mut text).unwrap();
    let back = bvh::parse(std::str::from_utf8(&text).unwrap(), "lock.bvh", 1.0).unwrap();
    let original = Asset {
        source: "lock".into(),
        skeleton,
        skins: Vec::new(),
        meshes: Vec::new(),
        clips: vec![clip],
        bvh: Some(layout),
        extras: None,
    };
    let worst = max_difference(&original, &back, 0..frames);
    assert!(worst < 2e-6, "{worst}");
    // Angles written for the arm change by little from frame to frame (no ±180° flips).
    let text = String::from_utf8(text).unwrap();
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip_while(|l| !l.starts_with("Frame Time"))
        .skip(1)
        .map(|l| l.split_whitespace().map(|v| v.parse().unwrap()).collect())
        .collect();
    for w in rows.windows(2) {
        for c in 6..9 {
            assert!(
                (w[1][c] - w[0][c]).abs() < 10.0,
                "jump in column {c}: {:?} -> {:?}",
                w[0],
                w[1]
            );
        }
    }
}

#[test]
fn several_roots_end_sites_and_position_channels() {
    let text = "HIERARCHY\nROOT A\n{\n OFFSET 1 0 0\n CHANNELS 3 Xposition Yposition Zposition\n End Site\n {\n  OFFSET 0 1 0\n }\n}\n\
                ROOT B\n{\n OFFSET 0 0 5\n CHANNELS 1 Yrotation\n JOINT A_End\n {\n  OFFSET 2 0 0\n  CHANNELS 0\n  End Site { OFFSET 0 0 1 }\n }\n}\n\
                MOTION\nFrames: 2\nFrame Time: 0.5\n0 0 0 0\n3 4 5 90\n";
    let asset = bvh::parse(text, "two.bvh", 2.0).unwrap();
    // The End Site under A is named around the real joint called A_End.
    assert_eq!(
        asset.skeleton.names(),
        ["A", "A_End2", "B", "A_End", "A_End_End"]
    );
    assert_eq!(layout(&asset).end_sites, [false, true, false, false, true]);
    let p = positions(&asset, Some(0.5));
    // Position channels replace the OFFSET (times scale 2); Ry(90°) maps +X to -Z.
    let expect = [
        Vec3::new(6.0, 8.0, 10.0),
        Vec3::new(6.0, 10.0, 10.0),
        Vec3::new(0.0, 0.0, 10.0),
        Vec3::new(0.0, 0.0, 6.0),
        Vec3::new(2.0, 0.0, 6.0),
    ];
    for (got, want) in p.iter().zip(expect) {
        assert!(got.abs_diff_eq(want, 1e-5), "{got} vs {want}");
    }
    let p0 = positions(&asset, Some(0.0));
    assert!(
        p0[0].abs_diff_eq(Vec3::ZERO, 1e-6),
        "frame 0 position channels are zero: {}",
        p0[0]
    );
    // Written back: End Sites stay End Sites, both roots stay roots.
    let mut out = Vec::new();
    bvh::write(
        &asset.skeleton,
        Some(&asset.clips[0]),
        layout(&asset),
        &mut out,
    )
    .unwrap();
    let out = String::from_utf8(out).unwrap();
    assert_eq!(out.matches("End Site").count(), 2);
    assert_eq!(out.matches("ROOT").count(), 2);
    let back = bvh::parse(&out, "two.bvh", 1.0).unwrap();
    assert_eq!(back.skeleton.names(), asset.skeleton.names());
    assert!(max_difference(&asset, &back, 0..2) < 1e-5);
}

/// Parses `text` and returns the error message, which must name the file and `line N`.
fn error(text: &str, line: usize) -> String {
    let message = match bvh::parse(text, "bad.bvh", 1.0) {
        Ok(_) => panic!("parsed:\n{text}"),
        Err(e) => e.to_string(),
    };
    assert!(
        message.starts_with(&format!("bad.bvh: line {line}: ")),
        "{message}"
    );
    message
}

const GOOD_HEAD: &str = "HIERARCHY\nROOT Hips\n{\n\tOFFSET 0 0 0\n\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n\tJOINT Leg\n\t{\n\t\tOFFSET 0 -1 0\n\t\tCHANNELS 3 Zrotation Yrotation Xrotation\n\t\tEnd Site\n\t\t{\n\t\t\tOFFSET 0 -1 0\n\t\t}\n\t}\n}\n";

fn motion(lines: &[&str], declared: usize) -> String {
    format!(
        "{GOOD_HEAD}MOTION\nFrames: {declared}\nFrame Time: 0.01\n{}\n",
        lines.join("\n")
    )
}

#[test]
fn a_valid_file_parses() {
    let asset = bvh::parse(
        &motion(&["0 1 2 3 4 5 6 7 8", "", "1 1 1 1 1 1 1 1 1"], 2),
        "good.bvh",
        1.0,
    )
    .unwrap();
    assert_eq!(asset.skeleton.names(), ["Hips", "Leg", "Leg_End"]);
    assert_eq!(layout(&asset).frame_count, 2);
}

#[test]
fn wrong_number_of_values_on_a_frame_line() {
    // Line 16 is MOTION, 17 Frames, 18 Frame Time, 19 the first frame.
    let m = error(&motion(&["0 1 2 3 4 5 6 7 8", "0 1 2 3 4 5 6 7"], 2), 20);
    assert!(
        m.contains("frame 1 has 8 values") && m.contains("add up to 9"),
        "{m}"
    );
    let m = error(&motion(&["0 1 2 3 4 5 6 7 8 9"], 1), 19);
    assert!(m.contains("has 10 values"), "{m}");
}

#[test]
fn missing_motion() {
    let m = error(GOOD_HEAD, 15);
    assert!(m.contains("without a MOTION section"), "{m}");
}

#[test]
fn non_numeric_values() {
    let m = error(&motion(&["0 1 2 3 x 5 6 7 8"], 1), 19);
    assert!(m.contains("value 5 'x' is not a number"), "{m}");
    let m = error(&motion(&["0 1 2 3 nan 5 6 7 8"], 1), 19);
    assert!(m.contains("'nan' is not a number"), "{m}");
    let m = error(
        &GOOD_HEAD.replace(
            "OFFSET 0 -1 0\n\t\tCHANNELS",
            "OFFSET 0 -1e ?\n\t\tCHANNELS",
        ),
        8,
    );
    assert!(m.contains("OFFSET value: '-1e' is not a number"), "{m}");
    let m = error(
        &format!("{GOOD_HEAD}MOTION\nFrames: 1\nFrame Time: fast\n0 1 2 3 4 5 6 7 8\n"),
        18,
    );
    assert!(m.contains("frame time: 'fast'"), "{m}");
}

#[test]
fn frame_count_that_disagrees_with_the_lines() {
    let m = error(&motion(&["0 1 2 3 4 5 6 7 8"], 3), 17);
    assert!(
        m.contains("'Frames: 3' but the file has 1 frame lines"),
        "{m}"
    );
    let m = error(&motion(&["0 1 2 3 4 5 6 7 8", "0 1 2 3 4 5 6 7 8"], 1), 20);
    assert!(m.contains("more frame lines than 'Frames: 1'"), "{m}");
    let m = error(
        &format!("{GOOD_HEAD}MOTION\nFrames: -2\nFrame Time: 0.1\n"),
        17,
    );
    assert!(m.contains("frame count '-2'"), "{m}");
}

#[test]
fn unknown_channel_name() {
    let m = error(
        &GOOD_HEAD.replace(
            "Zrotation Yrotation Xrotation",
            "Zrotation Wrotation Xrotation",
        ),
        9,
    );
    assert!(m.contains("unknown channel 'Wrotation'"), "{m}");
    let m = error(
        &GOOD_HEAD.replace(
            "CHANNELS 3 Zrotation Yrotation Xrotation",
            "CHANNELS 4 Zrotation Yrotation Xrotation",
        ),
        10,
    );
    assert!(m.contains("unknown channel 'End'"), "{m}");
}

#[test]
fn unbalanced_braces() {
    let m = error(
        &motion(&["0 1 2 3 4 5 6 7 8"], 1).replacen("\t\t}\n", "", 1),
        15,
    );
    assert!(m.contains("MOTION before joint 'Hips' is closed"), "{m}");
    let m = error(
        &motion(&["0 1 2 3 4 5 6 7 8"], 1).replacen("\t}\n}\n", "\t}\n}\n}\n", 1),
        16,
    );
    assert!(m.contains("'}' without a matching '{'"), "{m}");
    let m = error(
        "HIERARCHY\nROOT Hips\n{\n\tOFFSET 0 0 0\n\tJOINT Leg\n\t{\n\t\tOFFSET 0 1 0\n",
        5,
    );
    assert!(m.contains("joint 'Leg' is never closed"), "{m}");
    let m = error("HIERARCHY\nROOT Hips\n\tOFFSET 0 0 0\n", 3);
    assert!(m.contains("expected '{' after ROOT"), "{m}");
}

#[test]
fn missing_offset() {
    let m = error(
        &GOOD_HEAD.replace("\t\tOFFSET 0 -1 0\n\t\tCHANNELS", "\t\tCHANNELS"),
        6,
    );
    assert!(m.contains("joint 'Leg' has no OFFSET"), "{m}");
    let m = error(&GOOD_HEAD.replace("\t\t\tOFFSET 0 -1 0\n", ""), 10);
    assert!(m.contains("End Site of joint 'Leg' has no OFFSET"), "{m}");
}

#[test]
fn duplicate_joint_names() {
    let m = error(&GOOD_HEAD.replace("JOINT Leg", "JOINT Hips"), 6);
    assert!(
        m.contains("duplicate joint name 'Hips' (also on line 2)"),
        "{m}"
    );
}

#[test]
fn other_malformed_input_is_an_error_not_a_panic() {
    let cases: [(&str, usize, &str); 7] = [
        ("", 1, "empty file"),
        ("HIERARCHY\n", 1, "file ends before any ROOT"),
        ("MOTION\n", 1, "expected HIERARCHY"),
        ("HIERARCHY\nJOINT x\n{\n", 2, "JOINT outside any ROOT"),
        (
            "HIERARCHY\nROOT a\n{\nOFFSET 0 0\n}\n",
            5,
            "'}' is not a number",
        ),
        (
            "HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nEnd Point\n",
            5,
            "expected 'End Site'",
        ),
        (
            "HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\n}\nMOTION\nFrames: 1\nFrame Time: 0\n",
            8,
            "frame time 0 is not positive",
        ),
    ];
    for (text, line, problem) in cases {
        let m = error(text, line);
        assert!(m.contains(problem), "{m}");
    }
    assert!(bvh::parse(&motion(&["0 1 2 3 4 5 6 7 8"], 1), "x.bvh", 0.0).is_err());
    let missing = bvh::load(std::path::Path::new("/nonexistent/file.bvh"), 1.0)
        .unwrap_err()
        .to_string();
    assert!(missing.contains("/nonexistent/file.bvh"), "{missing}");
}
