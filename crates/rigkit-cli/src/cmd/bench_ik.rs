//! IK rows for `rigkit bench` (hooked up by `cmd/bench.rs`): median per-target solve time of each
//! solver on the 8-hinge reference chain, and two-bone against ozz-animation's IKTwoBoneJob.

/// One printed row per solver: name, median ns per solve, targets reached, anchor ratio if any.
pub fn rows(repeats: u32) -> Result<Vec<String>, rigkit::Error> {
    Ok(rigkit_bench::ik::bench_rows(repeats)?
        .into_iter()
        .map(|r| {
            let anchor = if r.name.contains("two-bone") {
                // A speed ratio as in `rigkit bench core`: > 1 means rigkit is faster.
                format!(
                    ", speed vs ozz IKTwoBoneJob {:.2}x (>1 = rigkit faster; ozz {} ns recorded \
                     in rigkit-bench/src/targets.rs, not timed in this run)",
                    rigkit_bench::targets::OZZ_TWO_BONE_NS / r.median_ns,
                    rigkit_bench::targets::OZZ_TWO_BONE_NS
                )
            } else {
                String::new()
            };
            format!(
                "{:<26} {:>9.0} ns/solve (median of {}, {} reached 1 mm){anchor}",
                r.name, r.median_ns, r.targets, r.reached
            )
        })
        .collect())
}
