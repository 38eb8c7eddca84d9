//! `rigkit curves --op reduce` on a BVH capture: the tolerance is in metres, so the file's unit
//! must be given; with it, the printed figures meet issue 5's ≥5× at 1 mm.

#[path = "../../rigkit/tests/common/mod.rs"]
mod common;
mod support;

use support::{rigkit, temp};

#[test]
fn reduce_on_bvh_needs_the_unit_and_reports_in_millimetres() {
    let Some(src) = common::data_file("bvh/cmu_16_15_walk.bvh") else {
        return;
    };
    let png = temp("reduce_curves.png");
    let args = |extra: &[&'static str]| {
        let mut a = vec![
            "curves",
            src.to_str().unwrap(),
            "--clip",
            "0",
            "--joint",
            "Hips",
            "--op",
            "reduce",
            "--out",
            png.to_str().unwrap(),
        ];
        a.extend_from_slice(extra);
        rigkit(&a)
    };
    let unitless = args(&[]);
    assert_eq!(unitless.status.code(), Some(1));
    let err = String::from_utf8_lossy(&unitless.stderr);
    assert!(err.contains("--scale") && err.contains("0.056444"), "{err}");

    let run = args(&["--scale", "0.056444"]);
    let out = String::from_utf8_lossy(&run.stdout);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert!(out.contains("file unit = 0.056444 m"), "{out}");
    // "... N -> M keys (R x), max joint error E mm"
    let number = |after: &str, until: &str| -> f32 {
        let rest = &out[out.find(after).unwrap() + after.len()..];
        rest[..rest.find(until).unwrap()].trim().parse().unwrap()
    };
    let ratio = number("keys (", "x)");
    let error = number("max joint error ", " mm");
    assert!(ratio >= 5.0 && error <= 1.0, "{out}");
    assert_eq!(&std::fs::read(&png).unwrap()[..4], b"\x89PNG");
}
