//! `rigkit bench crowd` / `rigkit crowd --bench`: ORCA agent-steps per second on RVO2's circle
//! (sparse phase, grid rebuild and neighbour search included) and in a dense jam, on 1 and
//! `threads` threads, with the ratio to RVO2 2.0.3 measured on the project's machine.

use std::time::Instant;

use rigkit::crowd::scenarios::{self, Options};

use super::CmdResult;

/// RVO2 2.0.3 on the circle, single thread (agent-steps/s): sparse phase and dense jam.
const RVO2_SPARSE: f64 = 1.1e6;
const RVO2_JAM: f64 = 0.27e6;

/// Median agent-steps per second over `repeats` timings of `steps` steps, after `warm` steps.
pub fn measure(
    scenario: &str,
    agents: usize,
    threads: usize,
    warm: u64,
    steps: u64,
    repeats: usize,
) -> rigkit::Result<f64> {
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
    let mut rates = Vec::with_capacity(repeats);
    for _ in 0..repeats {
        let t = Instant::now();
        for _ in 0..steps {
            sc.sim.step()?;
        }
        rates.push(agents as f64 * steps as f64 / t.elapsed().as_secs_f64());
    }
    rates.sort_by(f64::total_cmp);
    Ok(rates[rates.len() / 2])
}

/// Prints the table for the given agent counts (default 10,000 and 100,000).
pub fn run(agents: &[usize], threads: usize) -> CmdResult {
    let sizes: Vec<usize> = if agents.is_empty() || agents == [250] {
        vec![10_000, 100_000]
    } else {
        agents.to_vec()
    };
    let threads = threads.max(2);
    println!("ORCA, RVO2 circle parameters; agent-steps/s (median of 5), grid + neighbours included");
    println!(
        "{:<22} {:>12} {:>12} {:>9} {:>11}",
        "case",
        "1 thread",
        format!("{threads} threads"),
        "speed-up",
        "vs RVO2"
    );
    for &n in &sizes {
        // Sparse phase: the agents are still on the ring.
        let steps = (2_000_000 / n as u64).clamp(2, 200);
        let one = measure("circle", n, 1, 2, steps, 5)?;
        let many = measure("circle", n, threads, 2, steps, 5)?;
        println!(
            "{:<22} {:>12.3e} {:>12.3e} {:>8.2}x {:>10.2}x",
            format!("circle sparse {n}"),
            one,
            many,
            many / one,
            one / RVO2_SPARSE
        );
    }
    let n = 10_000;
    let one = measure("jam", n, 1, 40, 20, 5)?;
    let many = measure("jam", n, threads, 40, 20, 5)?;
    println!(
        "{:<22} {:>12.3e} {:>12.3e} {:>8.2}x {:>10.2}x",
        format!("dense jam {n}"),
        one,
        many,
        many / one,
        one / RVO2_JAM
    );
    println!("RVO2 2.0.3 anchors (single thread, this machine): sparse {RVO2_SPARSE:.2e}, jam {RVO2_JAM:.2e}");
    Ok(())
}
