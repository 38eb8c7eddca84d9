//! Prints rigkit's IK benchmark rows and writes the reference chain and targets as JSON, for
//! `reference/ikpy/bench_ikpy.py`, which times ikpy on the same problem in the same run.
//!
//! `cargo run --release -p rigkit-bench --example ik_bench -- OUT.json`

use rigkit::ik::reference;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args().nth(1);
    let rows = rigkit_bench::ik::bench_rows(20)?;
    let (angles, targets) = reference::hinge_targets(100, 1)?;
    for r in &rows {
        println!(
            "{:<28} {:>12.0} ns  reached {}/{}, median {} iterations",
            r.name, r.median_ns, r.reached, r.targets, r.median_iterations
        );
    }
    if let Some(out) = out {
        let json = serde_json::json!({
            "chain": {
                "bone_length": 0.25,
                "axes": (0..8).map(|i| reference::hinge_axis(i).to_array()).collect::<Vec<_>>(),
                "range": [-reference::HINGE_RANGE, reference::HINGE_RANGE],
            },
            "angles": angles,
            "targets": targets.iter().map(|t| t.to_array()).collect::<Vec<_>>(),
            "tolerance": 1e-3,
            "rigkit_median_ns": rows.iter().map(|r| (r.name.clone(), serde_json::json!(r.median_ns))).collect::<serde_json::Map<_, _>>(),
        });
        std::fs::write(&out, serde_json::to_string_pretty(&json)?)?;
    }
    Ok(())
}
