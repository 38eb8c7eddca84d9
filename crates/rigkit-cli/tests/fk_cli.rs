//! `rigkit fk` against bvhio's joint positions (reference/bvhio/positions.json).

#[path = "../../rigkit/tests/common/mod.rs"]
mod common;
mod support;

use support::{rigkit, temp};

/// Runs `rigkit fk` with `extra` arguments and returns the "joints" object.
fn fk(file: &str, extra: &[&str]) -> serde_json::Map<String, serde_json::Value> {
    let out = temp(&format!("fk_{}.json", extra.join("_")));
    let mut args = vec!["fk", file, "--out", out.to_str().unwrap()];
    args.extend(extra);
    let run = rigkit(&args);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out).unwrap()).unwrap();
    json["joints"].as_object().unwrap().clone()
}

fn xyz(v: &serde_json::Value) -> [f64; 3] {
    let a = v.as_array().unwrap();
    [0, 1, 2].map(|i| a[i].as_f64().unwrap())
}

fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    (0..3).map(|i| (a[i] - b[i]).powi(2)).sum::<f64>().sqrt()
}

#[test]
fn fk_matches_bvhio_at_a_frame_and_at_the_same_time() {
    let name = "cmu_16_15_walk.bvh";
    let Some(path) = common::data_file(&format!("bvh/{name}")) else {
        return;
    };
    let path = path.to_str().unwrap();
    let reference: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(common::project_root().join("reference/bvhio/positions.json"))
            .unwrap(),
    )
    .unwrap();
    let expected = &reference["files"][name];
    let rest = fk(path, &[]);
    let ys: Vec<f64> = rest.values().map(|v| xyz(v)[1]).collect();
    let height =
        ys.iter().cloned().fold(f64::MIN, f64::max) - ys.iter().cloned().fold(f64::MAX, f64::min);
    assert!(height > 20.0, "rest pose height {height}");
    let frame = 157;
    let by_frame = fk(path, &["--frame", &frame.to_string()]);
    // Frame 157 at 0.0083333 s per frame.
    let by_time = fk(path, &["--clip", "0", "--time", "1.3083281"]);
    let names = expected["joints"].as_array().unwrap();
    let want = expected["positions"][frame.to_string()].as_array().unwrap();
    assert_eq!(by_frame.len(), 38); // 31 joints and 7 End Sites
    for (name, w) in names.iter().zip(want) {
        let name = name.as_str().unwrap();
        let d = distance(xyz(&by_frame[name]), xyz(w));
        assert!(d <= 1e-4 * height, "{name}: {:?} vs {w:?}", by_frame[name]);
        assert!(
            distance(xyz(&by_time[name]), xyz(&by_frame[name])) <= 1e-4 * height,
            "{name} by time"
        );
    }
    // --scale multiplies every position.
    let scaled = fk(path, &["--frame", "157", "--scale", "0.056"]);
    let (a, b) = (xyz(&scaled["Head"]), xyz(&by_frame["Head"]));
    assert!(distance(a, b.map(|v| v * 0.056)) < 1e-5, "{a:?} vs {b:?}");
}

#[test]
fn malformed_bvh_exits_1_with_the_message() {
    let bad = temp("bad.bvh");
    let text =
        "HIERARCHY\nROOT Hips\n{\n\tOFFSET 0 0 0\n\tCHANNELS 3 Xposition Yposition Zposition\n}\n\
                MOTION\nFrames: 2\nFrame Time: 0.1\n0 0 0\n0 0\n";
    std::fs::write(&bad, text).unwrap();
    let out = temp("bad.json");
    let run = rigkit(&[
        "fk",
        bad.to_str().unwrap(),
        "--frame",
        "0",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(run.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&run.stderr);
    let expected = format!("rigkit: {}: line 11: frame 1 has 2 values", bad.display());
    assert!(stderr.starts_with(&expected), "{stderr}");
    assert!(!out.exists());
}
