//! `rigkit bench core|ik --json`: every row is `{"name", "median", "best", "unit", "anchor",
//! "anchor_median", "ratio"}`; without `--ozz` no row carries an ozz ratio, and a ratio is
//! never printed without the anchor it was measured against. With a stand-in harness, the
//! ratio is the harness's median time over rigkit's.

#[path = "../../rigkit/tests/common/mod.rs"]
mod common;
mod support;

use std::os::unix::fs::PermissionsExt;
use support::{rigkit, temp};

const KEYS: [&str; 7] = [
    "name",
    "median",
    "best",
    "unit",
    "anchor",
    "anchor_median",
    "ratio",
];

/// `rigkit ARGS` with `RIGKIT_DATA` set to the folder the tests found: the CLI's own default,
/// `../shared/data`, is relative to the working directory, which here is the crate's folder.
fn rigkit_on_data(args: &[&str]) -> std::process::Output {
    let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_rigkit"));
    if let Some(dir) = common::data_dir() {
        cmd.env("RIGKIT_DATA", dir);
    }
    cmd.args(args).output().expect("the rigkit binary runs")
}

fn json_rows(args: &[&str]) -> Vec<serde_json::Value> {
    let out = rigkit_on_data(args);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let rows: Vec<serde_json::Value> = serde_json::from_str(&text).expect("one JSON array");
    assert!(!rows.is_empty());
    for row in &rows {
        let obj = row.as_object().expect("a row is an object");
        let mut keys: Vec<&str> = obj.keys().map(String::as_str).collect();
        keys.sort_unstable();
        let mut want = KEYS.to_vec();
        want.sort_unstable();
        assert_eq!(keys, want, "{row}");
        assert!(row["median"].as_f64().is_some_and(|x| x > 0.0), "{row}");
        assert!(row["best"].as_f64().is_some_and(|x| x > 0.0), "{row}");
        assert!(row["unit"].is_string() && row["name"].is_string(), "{row}");
        // A ratio only beside the anchor it was measured against, and the other way round.
        assert_eq!(row["anchor"].is_null(), row["ratio"].is_null(), "{row}");
        assert_eq!(
            row["anchor"].is_null(),
            row["anchor_median"].is_null(),
            "{row}"
        );
    }
    rows
}

#[test]
fn core_rows_have_the_json_shape_and_no_ozz_ratio_without_ozz() {
    let rows = json_rows(&[
        "bench",
        "core",
        "--json",
        "--samples",
        "3",
        "--sample-ms",
        "1",
    ]);
    assert!(rows
        .iter()
        .all(|r| !r["anchor"].as_str().is_some_and(|a| a.contains("ozz"))));
    // The scalar baselines are timed in the same run, so they may carry a ratio.
    assert!(rows
        .iter()
        .any(|r| r["anchor"].as_str() == Some("scalar baseline")));
}

#[test]
fn ik_rows_have_the_json_shape_and_no_ratio_without_ozz() {
    let rows = json_rows(&["bench", "ik", "--json", "--samples", "1"]);
    assert!(rows.iter().all(|r| r["ratio"].is_null()));
    let text =
        String::from_utf8_lossy(&rigkit(&["bench", "ik", "--samples", "1"]).stdout).to_string();
    assert!(!text.contains("x ozz"), "{text}");
    assert!(text.contains("not measured in this run"), "{text}");
}

/// A stand-in for the ozz harness: every case takes 1000 ns (ozz itself is not built in the
/// tests).
fn fake_harness() -> std::path::PathBuf {
    let path = temp("ozz-fake-harness");
    let body = r#"#!/bin/sh
test -s "$1" || { echo "no workload file" >&2; exit 1; }
echo "ozz 0.16.0 fake"
for c in skin_lbs fk sampling blend frame ik_two_bone skin_real_lbs; do echo "$c 1000 900"; done
"#;
    std::fs::write(&path, body).unwrap();
    std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755)).unwrap();
    path
}

#[test]
fn ratio_is_the_harness_time_over_rigkits() {
    let h = fake_harness();
    let rows = json_rows(&[
        "bench",
        "core",
        "--json",
        "--samples",
        "3",
        "--sample-ms",
        "1",
        "--rounds",
        "2",
        "--ozz",
        h.to_str().unwrap(),
    ]);
    let fk = rows
        .iter()
        .find(|r| r["name"] == "FK, 67 joints" && r["anchor"] == "ozz 0.16.0 fake")
        .expect("an FK row beside the harness");
    // 1000 ns per call over 67 joints.
    let anchor = fk["anchor_median"].as_f64().unwrap();
    assert!((anchor - 1000.0 / 67.0).abs() < 1e-6, "{fk}");
    let ratio = fk["ratio"].as_f64().unwrap();
    let expect = anchor / fk["median"].as_f64().unwrap();
    assert!((ratio / expect - 1.0).abs() < 1e-9, "{fk}");
    // ozz has no DQS: the DQS row is beside ozz's LBS of the same vertices.
    let beside = |name: &str| {
        rows.iter()
            .find(|r| r["name"] == name && r["anchor"] == "ozz 0.16.0 fake")
            .unwrap_or_else(|| panic!("no {name} row beside the harness"))["anchor_median"]
            .as_f64()
            .unwrap()
    };
    assert_eq!(beside("skin DQS, 1 thread"), beside("skin LBS, 1 thread"));
    // Rows ozz has no counterpart for (2 threads) carry no ozz anchor.
    assert!(!rows
        .iter()
        .any(|r| r["name"] == "skin LBS, 2 threads" && r["anchor"] == "ozz 0.16.0 fake"));
    // With the data folder, the real meshes' rows are beside the harness's skin_real_lbs.
    let real = rows.iter().find(|r| {
        r["name"]
            .as_str()
            .is_some_and(|n| n.starts_with("skin LBS, real, 1 thread"))
            && r["anchor"] == "ozz 0.16.0 fake"
    });
    assert_eq!(real.is_some(), common::data_dir().is_some());
    if let Some(lbs) = real {
        let (v, m) = (
            lbs["anchor_median"].as_f64().unwrap(),
            lbs["median"].as_f64().unwrap(),
        );
        assert!(
            (lbs["ratio"].as_f64().unwrap() - m / v).abs() < 1e-9 * m / v,
            "{lbs}"
        );
    }
}

/// A stand-in for ozz's clip harness: every clip of the file 1000 bytes, 0.05 cm, 1000 ns.
fn fake_clip_harness() -> std::path::PathBuf {
    let path = temp("ozz-fake-clips");
    let body = r#"#!/bin/sh
test -s "$1" || { echo "no workload file" >&2; exit 1; }
n=$(od -An -tu4 -j8 -N4 "$1" | tr -d ' ')
echo "ozz 0.16.0 fake"
i=0
while [ "$i" -lt "$n" ]; do echo "clip $i 1000 0.05 1000 1000 900"; i=$((i + 1)); done
"#;
    std::fs::write(&path, body).unwrap();
    std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755)).unwrap();
    path
}

#[test]
fn clip_rows_beside_ozz_at_its_tolerance() {
    if common::data_dir().is_none() {
        return;
    }
    let h = fake_clip_harness();
    let rows = json_rows(&[
        "bench",
        "clip",
        "--json",
        "--samples",
        "1",
        "--sample-ms",
        "1",
        "--rounds",
        "1",
        "--ozz",
        h.to_str().unwrap(),
    ]);
    let size = rows
        .iter()
        .find(|r| r["name"] == "ozz tolerance: size, all clips")
        .expect("a size row beside ozz");
    assert_eq!(size["anchor"], "ozz 0.16.0 fake");
    // 86 clips of 1000 bytes; ratio > 1 = rigkit smaller.
    let clips = size["anchor_median"].as_f64().unwrap() / 1000.0;
    assert!(clips >= 1.0 && clips.fract() == 0.0, "{size}");
    let expect = size["anchor_median"].as_f64().unwrap() / size["median"].as_f64().unwrap();
    assert!(
        (size["ratio"].as_f64().unwrap() / expect - 1.0).abs() < 1e-9,
        "{size}"
    );
    // ACL is not run: its rows carry no anchor.
    assert!(rows
        .iter()
        .filter(|r| !r["name"].as_str().unwrap().starts_with("ozz tolerance"))
        .all(|r| r["anchor"].is_null()));
    let out = rigkit_on_data(&["bench", "clip", "--samples", "1", "--sample-ms", "1"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("SKIP: ozz not run") && text.contains("SKIP: ACL not run"),
        "{text}"
    );
}

#[test]
fn a_missing_harness_is_refused_with_its_name() {
    let out = rigkit(&["bench", "core", "--ozz", "/nonexistent/ozz-harness"]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.starts_with("rigkit: /nonexistent/ozz-harness: no ozz harness"),
        "{err}"
    );
}
