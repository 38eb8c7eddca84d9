//! `rigkit bench crowd`: ORCA agent-steps per second on RVO2's circle
//! (sparse phase, grid rebuild and neighbour search included) and in a dense jam, on 1 and
//! `threads` threads, with the ratio to RVO2 2.0.3 measured in the same run by its harness
//! (`reference/rvo2`) when `--rvo2` names it; without it no ratio is printed.

use std::ops::ControlFlow;
use std::path::Path;
use std::process::Command;
use std::time::Instant;

use rigkit::crowd::scenarios::{self, Options, Scenario};

use super::CmdResult;

/// CPU time of the calling thread (Linux `schedstat`, ns), immune to other processes
/// sharing the cores; `None` elsewhere.
fn thread_cpu_seconds() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    Some(text.split_whitespace().next()?.parse::<f64>().ok()? * 1e-9)
}

/// One case timed on 1 and on `threads` threads in turns (two simulations of the same scenario,
/// advanced `steps` steps per sample after `warm` steps, `repeats` samples each), so that both
/// see the same machine.
struct Case {
    /// Median agent-steps/s, 1 thread: wall clock, and the thread's CPU time where available.
    one: f64,
    one_cpu: Option<f64>,
    /// Median agent-steps/s on `threads` threads, wall clock.
    many: f64,
    /// Median over samples of (many ÷ one) from the same turn.
    speed_up: f64,
    /// Median over samples of (`threads` independent 1-thread runs at once ÷ one alone) from
    /// the same turn: what the machine gives `threads` threads that never wait for each
    /// other, the ceiling of `speed_up` (below `threads` when the host shares the cores).
    ceiling: f64,
    /// Mean contact sweeps per step.
    sweeps: f64,
}

fn measure(
    scenario: &str,
    agents: usize,
    threads: usize,
    warm: u64,
    steps: u64,
    repeats: usize,
) -> rigkit::Result<Case> {
    let build = |threads| -> rigkit::Result<Scenario> {
        let mut sc = scenarios::build(
            scenario,
            &Options {
                agents,
                model: None,
                seed: 0,
                threads,
            },
        )?;
        sc.sim.run(warm, |_| ControlFlow::Continue(()))?;
        Ok(sc)
    };
    let (mut one, mut many) = (build(1)?, build(threads)?);
    let mut apart = (0..threads)
        .map(|_| build(1))
        .collect::<rigkit::Result<Vec<_>>>()?;
    let work = agents as f64 * steps as f64;
    let mut sweeps = 0;
    let (mut rates, mut cpu, mut rates_many, mut ratios) = (vec![], vec![], vec![], vec![]);
    let mut ceilings = vec![];
    for _ in 0..repeats {
        let (t, c) = (Instant::now(), thread_cpu_seconds());
        one.sim.run(steps, |sim| {
            sweeps += sim.contact_sweeps_done();
            ControlFlow::Continue(())
        })?;
        let rate = work / t.elapsed().as_secs_f64();
        if let (Some(c0), Some(c1)) = (c, thread_cpu_seconds()) {
            cpu.push(work / (c1 - c0).max(1e-9));
        }
        let t = Instant::now();
        many.sim.run(steps, |_| ControlFlow::Continue(()))?;
        let rate_many = work / t.elapsed().as_secs_f64();
        let rate_apart = side_by_side(&mut apart, steps)? * work;
        rates.push(rate);
        rates_many.push(rate_many);
        ratios.push(rate_many / rate);
        ceilings.push(rate_apart / rate);
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v.get(v.len() / 2).copied()
    };
    Ok(Case {
        one: median(&mut rates).unwrap_or(0.0),
        one_cpu: median(&mut cpu),
        many: median(&mut rates_many).unwrap_or(0.0),
        speed_up: median(&mut ratios).unwrap_or(0.0),
        ceiling: median(&mut ceilings).unwrap_or(0.0),
        sweeps: sweeps as f64 / (steps as usize * repeats).max(1) as f64,
    })
}

/// Advances every scenario `steps` steps at the same time, each alone on a thread of its own;
/// returns how many of those runs were done per second together.
fn side_by_side(runs: &mut [Scenario], steps: u64) -> rigkit::Result<f64> {
    let t = Instant::now();
    std::thread::scope(|s| {
        let handles: Vec<_> = runs
            .iter_mut()
            .map(|sc| s.spawn(move || sc.sim.run(steps, |_| ControlFlow::Continue(()))))
            .collect();
        handles
            .into_iter()
            .try_for_each(|h| h.join().unwrap_or_else(|p| std::panic::resume_unwind(p)))
    })?;
    Ok(runs.len() as f64 / t.elapsed().as_secs_f64())
}

/// RVO2's rate on a case, from its harness (`harness circle|jam N`, one line ending in
/// "agent-steps/s ...").
fn rvo2_rate(harness: &Path, case: &str, agents: usize) -> Result<f64, String> {
    let shown = harness.display();
    let out = Command::new(harness)
        .args([case, &agents.to_string()])
        .output()
        .map_err(|e| format!("RVO2 harness {shown}: cannot run it: {e}"))?;
    let text = String::from_utf8_lossy(&out.stdout);
    if !out.status.success() {
        let err = String::from_utf8_lossy(&out.stderr);
        return Err(format!(
            "RVO2 harness {shown} {case} {agents}: {} {}",
            out.status,
            err.trim()
        ));
    }
    let words: Vec<&str> = text.split_whitespace().collect();
    words
        .iter()
        .position(|w| *w == "agent-steps/s")
        .and_then(|k| words.get(k.checked_sub(1)?)?.parse::<f64>().ok())
        .filter(|r| r.is_finite() && *r > 0.0)
        .ok_or_else(|| {
            format!(
                "RVO2 harness {shown} {case} {agents}: no rate in its output {:?}",
                text.trim()
            )
        })
}

/// Prints the table for the given agent counts (default 10,000 and 100,000).
pub fn run(agents: &[usize], threads: usize, rvo2: Option<&Path>) -> CmdResult {
    let sizes: Vec<usize> = if agents.is_empty() {
        vec![10_000, 100_000]
    } else {
        agents.to_vec()
    };
    let threads = threads.max(2);
    if let Some(h) = rvo2.filter(|h| !h.is_file()) {
        return Err(format!(
            "RVO2 harness {}: no such file (sh reference/rvo2/build.sh builds it)",
            h.display()
        )
        .into());
    }
    println!(
        "ORCA, RVO2 circle parameters; agent-steps/s (median of 7), grid + neighbours included"
    );
    println!("1 and {threads} threads timed in turns; speed-up = median of the turns' ratios");
    println!(
        "ceiling: {threads} independent 1-thread runs at once ÷ 1 alone, in the same turns (what the machine gives; a shared host gives less than {threads})"
    );
    println!(
        "1 thread: wall clock and the thread's CPU time (robust when other jobs share the cores)"
    );
    match rvo2 {
        Some(h) => println!("RVO2: its harness {} run after each case (thread CPU time)", h.display()),
        None => println!(
            "RVO2: not measured in this run, no ratio printed (--rvo2 PATH; sh reference/rvo2/build.sh builds it)"
        ),
    }
    // The anchor of a case, measured now (none without a harness).
    let anchor = |case: &str, n: usize| -> Result<Option<f64>, String> {
        rvo2.map(|h| rvo2_rate(h, case, n)).transpose()
    };
    println!(
        "{:<22} {:>12} {:>12} {:>12} {:>9} {:>8} {:>12} {:>11}",
        "case",
        "1 thr wall",
        "1 thr cpu",
        format!("{threads} thr wall"),
        "speed-up",
        "ceiling",
        "RVO2 cpu",
        "cpu/RVO2"
    );
    for &n in &sizes {
        // Sparse phase: the agents are still on the ring.
        let steps = (2_000_000 / n as u64).clamp(2, 200);
        let case = measure("circle", n, threads, 2, steps, 7)?;
        row(&format!("circle sparse {n}"), &case, anchor("circle", n)?);
    }
    let n = 10_000;
    let jam = measure("jam", n, threads, 40, 20, 7)?;
    row(&format!("dense jam {n}"), &jam, anchor("jam", n)?);
    println!(
        "dense jam: {:.1} contact sweeps per step on average",
        jam.sweeps
    );
    Ok(())
}

/// One case's row; `anchor`: RVO2's rate measured in this run, else `-` in its two columns.
fn row(case: &str, c: &Case, anchor: Option<f64>) {
    let cpu_text = c.one_cpu.map_or("-".to_string(), |v| format!("{v:.3e}"));
    let (anchor_text, ratio_text) = anchor.map_or(("-".to_string(), "-".to_string()), |a| {
        let ratio = c.one_cpu.unwrap_or(c.one) / a;
        (format!("{a:.3e}"), format!("{ratio:.2}x"))
    });
    println!(
        "{case:<22} {:>12.3e} {cpu_text:>12} {:>12.3e} {:>8.2}x {:>7.2}x {anchor_text:>12} {ratio_text:>11}",
        c.one, c.many, c.speed_up, c.ceiling
    );
}
