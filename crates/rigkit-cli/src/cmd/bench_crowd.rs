//! `rigkit bench crowd` / `rigkit crowd --bench`: ORCA agent-steps per second on RVO2's circle
//! (sparse phase, grid rebuild and neighbour search included) and in a dense jam, on 1 and
//! `threads` threads, with the ratio to RVO2 2.0.3 measured on the project's machine.

use std::time::Instant;

use rigkit::crowd::scenarios::{self, Options};

use super::CmdResult;

/// RVO2 2.0.3 on the same two cases, single thread, by thread CPU time (agent-steps/s),
/// measured with a C++ harness on the project's machine (docs/bench/crowd.md). The issue's
/// wall-clock anchors were 1.0–1.2 M (sparse) and 0.27 M (jam).
const RVO2_SPARSE: f64 = 3.1e6;
const RVO2_JAM: f64 = 0.85e6;

/// CPU time of the calling thread (Linux `schedstat`, ns), immune to other processes
/// sharing the cores; `None` elsewhere.
fn thread_cpu_seconds() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    Some(text.split_whitespace().next()?.parse::<f64>().ok()? * 1e-9)
}

/// Median agent-steps per second over `repeats` timings of `steps` steps, after `warm` steps:
/// by wall clock, and by the thread's CPU time when single-threaded; and the mean number of
/// contact sweeps per timed step.
pub fn measure(
    scenario: &str,
    agents: usize,
    threads: usize,
    warm: u64,
    steps: u64,
    repeats: usize,
) -> rigkit::Result<(f64, Option<f64>, f64)> {
    let mut sc = scenarios::build(
        scenario,
        &Options {
            agents,
            model: None,
            seed: 0,
            threads,
        },
    )?;
    for _ in 0..warm {
        sc.sim.step()?;
    }
    let (mut wall, mut cpu) = (Vec::with_capacity(repeats), Vec::with_capacity(repeats));
    let mut sweeps = 0;
    for _ in 0..repeats {
        let (t, c) = (Instant::now(), thread_cpu_seconds());
        for _ in 0..steps {
            sc.sim.step()?;
            sweeps += sc.sim.contact_sweeps_done();
        }
        let work = agents as f64 * steps as f64;
        wall.push(work / t.elapsed().as_secs_f64());
        if let (Some(c0), Some(c1)) = (c, thread_cpu_seconds()) {
            cpu.push(work / (c1 - c0).max(1e-9));
        }
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v.get(v.len() / 2).copied()
    };
    let cpu = if threads == 1 { median(&mut cpu) } else { None };
    let mean_sweeps = sweeps as f64 / (steps as usize * repeats).max(1) as f64;
    Ok((median(&mut wall).unwrap_or(0.0), cpu, mean_sweeps))
}

/// Prints the table for the given agent counts (default 10,000 and 100,000).
pub fn run(agents: &[usize], threads: usize) -> CmdResult {
    let sizes: Vec<usize> = if agents.is_empty() {
        vec![10_000, 100_000]
    } else {
        agents.to_vec()
    };
    let threads = threads.max(2);
    println!("ORCA, RVO2 circle parameters; agent-steps/s (median of 5), grid + neighbours included");
    println!("1 thread: wall clock and the thread's CPU time (robust when other jobs share the cores)");
    println!(
        "{:<22} {:>12} {:>12} {:>12} {:>9} {:>11}",
        "case",
        "1 thr wall",
        "1 thr cpu",
        format!("{threads} thr wall"),
        "speed-up",
        "cpu/RVO2"
    );
    for &n in &sizes {
        // Sparse phase: the agents are still on the ring.
        let steps = (2_000_000 / n as u64).clamp(2, 200);
        let (one, cpu, _) = measure("circle", n, 1, 2, steps, 5)?;
        let (many, _, _) = measure("circle", n, threads, 2, steps, 5)?;
        row(&format!("circle sparse {n}"), one, cpu, many, RVO2_SPARSE);
    }
    let n = 10_000;
    let (one, cpu, sweeps) = measure("jam", n, 1, 40, 20, 5)?;
    let (many, _, _) = measure("jam", n, threads, 40, 20, 5)?;
    row(&format!("dense jam {n}"), one, cpu, many, RVO2_JAM);
    println!("dense jam: {sweeps:.1} contact sweeps per step on average");
    println!("RVO2 2.0.3, same cases, thread CPU time on this machine: sparse {RVO2_SPARSE:.2e}, jam {RVO2_JAM:.2e}");
    Ok(())
}

fn row(case: &str, wall: f64, cpu: Option<f64>, many: f64, anchor: f64) {
    let cpu_text = cpu.map_or("-".to_string(), |c| format!("{c:.3e}"));
    let ratio = cpu.unwrap_or(wall) / anchor;
    println!(
        "{case:<22} {wall:>12.3e} {cpu_text:>12} {many:>12.3e} {:>8.2}x {ratio:>10.2}x",
        many / wall
    );
}
