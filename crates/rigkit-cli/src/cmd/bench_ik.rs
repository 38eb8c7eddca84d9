//! `rigkit bench ik`: median per-target solve time of each solver on the 8-hinge reference
//! chain, and the two-bone job beside ozz-animation's `IKTwoBoneJob` on the same matrices and
//! targets when `--ozz` names its harness, run in turns with rigkit's rows (`rounds` rounds;
//! figures are medians over the rounds). Without `--ozz` no ratio is printed.

use std::path::{Path, PathBuf};
use std::time::Duration;

use rigkit_bench::ik::BenchRow;
use rigkit_bench::ozz::{self, HarnessRun};

use super::bench_rows::{median, print_json, Figure, JsonRow};
use super::CmdResult;

/// The row whose work is what `IKTwoBoneJob` does: two-bone on model matrices.
const JOB_ROW: &str = "ik two-bone job (matrices)";

/// Runs the table: `repeats` solves per target (20× that for two-bone, as the IK table does).
pub fn run(repeats: u32, rounds: usize, ozz_path: Option<&Path>, json: bool) -> CmdResult {
    let harnesses: Vec<PathBuf> = match ozz_path {
        Some(p) => ozz::harnesses(p)?,
        None => vec![],
    };
    let dir = super::bench_core::tempdir()?;
    let file = dir.join("workloads.bin");
    if !harnesses.is_empty() {
        ozz::write_workloads(&file, None)?;
    }
    let mut ours: Vec<Vec<BenchRow>> = vec![];
    let mut theirs: Vec<Vec<HarnessRun>> = vec![vec![]; harnesses.len()];
    for _ in 0..rounds.max(1) {
        ours.push(rigkit_bench::ik::bench_rows(repeats)?);
        for (h, runs) in harnesses.iter().zip(&mut theirs) {
            runs.push(ozz::run_harness(h, &file, &["ik"], 1, 1, repeats * 20)?);
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    let anchors: Vec<(String, Duration)> = theirs
        .iter()
        .filter_map(|runs| {
            let medians: Vec<Duration> = runs
                .iter()
                .filter_map(|r| r.cases.get("ik_two_bone").map(|t| t.median))
                .collect();
            Some((runs.first()?.build.clone(), median(&medians)?))
        })
        .collect();
    let ns = |x: f64| Duration::from_secs_f64(x * 1e-9);
    let mut json_rows: Vec<JsonRow> = vec![];
    for (k, first) in ours[0].iter().enumerate() {
        let times: Vec<Duration> = ours.iter().map(|r| ns(r[k].median_ns)).collect();
        let (med, best) = (
            median(&times).unwrap_or_default(),
            times.iter().copied().min().unwrap_or_default(),
        );
        let fig = Figure {
            name: first.name.clone(),
            unit: "ns/solve".into(),
            per_call: Box::new(|d| d.as_secs_f64() * 1e9),
        };
        let mine = if first.name == JOB_ROW {
            &anchors[..]
        } else {
            &[]
        };
        if json {
            if mine.is_empty() {
                json_rows.push(fig.row(med, best, None));
            }
            for (build, d) in mine {
                json_rows.push(fig.row(med, best, Some((build, *d))));
            }
            continue;
        }
        let anchor: String = mine
            .iter()
            .map(|(build, d)| {
                format!(
                    ", {:.2}x {build} IKTwoBoneJob ({:.0} ns)",
                    d.as_secs_f64() / med.as_secs_f64(),
                    d.as_secs_f64() * 1e9
                )
            })
            .collect();
        println!(
            "{:<26} {:>9.0} ns/solve (median of {}, {} reached 1 mm){anchor}",
            first.name,
            med.as_secs_f64() * 1e9,
            first.targets,
            first.reached
        );
    }
    if json {
        print_json(&json_rows)?;
    } else if anchors.is_empty() {
        println!("ozz IKTwoBoneJob: not measured in this run, no ratio printed (--ozz DIR)");
    } else {
        println!(
            "ratios: ozz's median time over rigkit's, same run, {} rounds in turns (>1 = rigkit faster)",
            rounds.max(1)
        );
    }
    Ok(())
}
