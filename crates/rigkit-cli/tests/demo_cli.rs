//! `rigkit demo`, the README's first command: it writes its meshes and pictures, and what it
//! prints about the twisted forearm is the candy-wrapper artifact and its fix.

mod support;

use support::{rigkit, temp};

/// The percentage printed on the line for `method`, e.g. "... dqs: elbow ring keeps 100.0% ...".
fn ring_percent(stdout: &str, method: &str) -> f32 {
    let line = stdout
        .lines()
        .find(|l| l.contains(&format!("{method}: elbow ring keeps")))
        .expect("the ring line is printed");
    let pct = line
        .split("keeps ")
        .nth(1)
        .and_then(|r| r.split('%').next())
        .expect("a percentage follows");
    pct.trim().parse().expect("the percentage is a number")
}

#[test]
fn demo_writes_its_files_and_shows_lbs_collapse_and_dqs_volume() {
    let dir = temp("demo");
    let out = rigkit(&["demo", "--out", dir.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    for f in [
        "walk.png",
        "walk_lbs.obj",
        "lbs_vs_dqs.png",
        "twisted_arm_lbs.obj",
        "twisted_arm_dqs.obj",
    ] {
        let meta = std::fs::metadata(dir.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
        assert!(meta.len() > 1000, "{f} is only {} bytes", meta.len());
    }
    assert!(ring_percent(&stdout, "lbs") < 10.0, "{stdout}");
    assert!(ring_percent(&stdout, "dqs") >= 99.0, "{stdout}");
    let character = stdout.lines().next().unwrap_or_default();
    let joints: usize = character
        .split("character: ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or(0);
    assert!(joints >= 15, "{character}");
}
