//! `rigkit bench crowd --rvo2`: the ratio column is rigkit's rate over the harness's, and a
//! missing or broken harness stops the bench with a message naming it.

mod support;

use std::os::unix::fs::PermissionsExt;
use support::{rigkit, temp};

/// A stand-in harness printing a fixed rate (RVO2 itself is not built in the tests).
fn fake_harness(name: &str, body: &str) -> std::path::PathBuf {
    let path = temp(name);
    std::fs::write(&path, format!("#!/bin/sh\n{body}\n")).unwrap();
    std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755)).unwrap();
    path
}

#[test]
fn ratio_is_measured_rate_over_the_harness_rate() {
    let harness = fake_harness(
        "rvo2-fake",
        r#"echo "rvo2 $1 $2: 1.000000e+05 agent-steps/s (thread CPU, median of 5 samples)""#,
    );
    let out = rigkit(&[
        "bench",
        "crowd",
        "--agents",
        "500",
        "--rvo2",
        harness.to_str().unwrap(),
    ]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut rows = 0;
    let is_row = |l: &&str| {
        (l.starts_with("circle sparse") || l.starts_with("dense jam")) && !l.contains(':')
    };
    for line in text.lines().filter(is_row) {
        let cols: Vec<&str> = line.split_whitespace().collect();
        // case (2 or 3 words), 1 thr wall, 1 thr cpu, n thr wall, speed-up, ceiling, RVO2 cpu,
        // cpu/RVO2
        let n = cols.len();
        assert!(n == 9 || n == 10, "{line}");
        // The table's shape, not the machine's speed: every figure a positive finite number,
        // the ratios marked `x`.
        for (k, col) in cols[n - 7..].iter().enumerate() {
            let ratio_column = matches!(k, 3 | 4 | 6);
            assert_eq!(col.ends_with('x'), ratio_column, "column {k} of {line}");
            let v: f64 = col.trim_end_matches('x').parse().unwrap();
            assert!(v.is_finite() && v > 0.0, "column {k} of {line}");
        }
        let cpu: f64 = cols[n - 6].parse().unwrap();
        let anchor: f64 = cols[n - 2].parse().unwrap();
        let ratio: f64 = cols[n - 1].trim_end_matches('x').parse().unwrap();
        assert_eq!(anchor, 1e5, "{line}");
        assert!(
            (ratio - cpu / 1e5).abs() <= 0.006 * ratio.max(1.0),
            "{line}"
        );
        rows += 1;
    }
    assert_eq!(rows, 2, "{text}");
}

#[test]
fn a_missing_or_silent_harness_is_an_error_naming_it() {
    let out = rigkit(&[
        "bench",
        "crowd",
        "--agents",
        "500",
        "--rvo2",
        "/nonexistent/harness",
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("RVO2 harness /nonexistent/harness: no such file"),
        "{err}"
    );

    let harness = fake_harness("rvo2-silent", "echo nothing useful");
    let out = rigkit(&[
        "bench",
        "crowd",
        "--agents",
        "500",
        "--rvo2",
        harness.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("rvo2-silent circle 500: no rate in its output"),
        "{err}"
    );
}
