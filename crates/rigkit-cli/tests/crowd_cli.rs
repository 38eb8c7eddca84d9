//! `rigkit crowd`: the three files it writes agree with each other and with the scenario's
//! closed form (RVO2's circle: every agent ends at the antipode of its start), the same run on
//! 1 and 2 threads writes the same trajectories, and bad arguments are errors that name them.

mod support;

use std::collections::BTreeMap;
use std::path::Path;

use support::{rigkit, temp};

/// (step, agent) → (x, y) from `trajectories.csv`, after checking its header.
fn trajectories(dir: &Path) -> BTreeMap<(u64, u32), (f32, f32)> {
    let text = std::fs::read_to_string(dir.join("trajectories.csv")).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("step,time,agent,x,y,vx,vy"));
    lines
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            assert_eq!(c.len(), 7, "{l}");
            let f = |k: usize| c[k].parse::<f32>().unwrap();
            ((c[0].parse().unwrap(), c[2].parse().unwrap()), (f(3), f(4)))
        })
        .collect()
}

fn run(dir: &Path, threads: &str) {
    let out = rigkit(&[
        "crowd",
        "--scenario",
        "circle",
        "--agents",
        "200",
        "--threads",
        threads,
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn circle_files_agree_with_each_other_and_the_antipodes() {
    let (one, two) = (temp("circle-1"), temp("circle-2"));
    run(&one, "1");
    run(&two, "2");
    let csv = std::fs::read(one.join("trajectories.csv")).unwrap();
    assert_eq!(
        csv,
        std::fs::read(two.join("trajectories.csv")).unwrap(),
        "1 and 2 threads differ"
    );

    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(one.join("metrics.json")).unwrap()).unwrap();
    let (agents, steps) = (m["agents"].as_u64().unwrap(), m["steps"].as_u64().unwrap());
    assert_eq!(agents, 200);
    assert_eq!(m["arrived"].as_u64(), Some(200), "{m}");
    assert_eq!(m["all_arrived_step"].as_u64(), Some(steps), "{m}");

    // The CSV starts at step 0 and ends at the run's last step, each agent once per sampled
    // step. (It samples every other step here, and the run ends at an odd step, 1,679 when
    // this was written: before the fix the CSV stopped one step short.)
    let rows = trajectories(&one);
    let last = rows.keys().map(|&(s, _)| s).max().unwrap();
    assert_eq!(last, steps, "the CSV ends before the run");
    for step in [0, last] {
        assert_eq!(rows.range((step, 0)..(step + 1, 0)).count() as u64, agents);
    }
    // Home means within the radius (1.5 m) of the antipode of the start.
    for a in 0..agents as u32 {
        let ((x0, y0), (x, y)) = (rows[&(0, a)], rows[&(last, a)]);
        let miss = (x + x0).hypot(y + y0);
        assert!(miss <= 1.5, "agent {a} ends {miss:.2} m from its goal");
    }

    let png = std::fs::read(one.join("trajectories.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    let width = u32::from_be_bytes(png[16..20].try_into().unwrap());
    let height = u32::from_be_bytes(png[20..24].try_into().unwrap());
    assert!(width >= 800 && height >= 800, "{width} × {height}");
}

#[test]
fn bad_arguments_are_errors_naming_them() {
    let dir = temp("bad");
    let dir = dir.to_str().unwrap();
    for (args, names) in [
        (vec!["--scenario", "circle", "--agents", "0"], "agents"),
        (vec!["--scenario", "nowhere"], "nowhere"),
        (vec!["--scenario", "circle", "--model", "nope"], "nope"),
        (vec!["--scenario", "circle", "--threads", "0"], "threads"),
    ] {
        let out = rigkit(&[&["crowd"], &args[..], &["--out", dir]].concat());
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
        assert!(err.contains(names), "{args:?}: {err}");
    }
}
