//! The dense jam of `rigkit bench crowd` alone, one thread, by the thread's CPU time: 10,000
//! agents, 40 steps of warm-up, then `SAMPLES` samples of `STEPS` steps. Copies of this binary
//! from two commits, run in turns or side by side (`docs/bench/side_by_side.sh`), give an A/B
//! free of the bench's two-thread turns.
//!
//! `cargo run --release -p rigkit-bench --example crowd_jam -- [SAMPLES] [STEPS] [SCENARIO AGENTS]`
//! (default 7 × 20 of `jam 10000`; another scenario, such as `circle 10000`, warms up 2 steps
//! as the bench's sparse case does); prints the overall rate, the median and best samples,
//! every sample (M agent-steps/s) and the mean contact sweeps per step.

use rigkit::crowd::scenarios::{self, Options};

/// CPU time of the calling thread (Linux `schedstat`, seconds).
fn thread_cpu() -> Result<f64, Box<dyn std::error::Error>> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat")?;
    let ns: f64 = text
        .split_whitespace()
        .next()
        .ok_or("empty schedstat")?
        .parse()?;
    Ok(ns * 1e-9)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let number = |k: usize, default: usize| args.get(k).map_or(Ok(default), |a| a.parse());
    let (samples, steps) = (number(0, 7)?.max(1), number(1, 20)?.max(1));
    let name = args.get(2).map_or("jam", String::as_str);
    let agents = number(3, 10_000)?;
    let warm = if name == "jam" { 40 } else { 2 };
    let options = Options {
        agents,
        model: None,
        seed: 0,
        threads: 1,
    };
    let mut scenario = scenarios::build(name, &options)?;
    for _ in 0..warm {
        scenario.sim.step()?;
    }
    let work = (agents * steps) as f64;
    let mut seconds = Vec::new();
    let mut sweeps = 0;
    for _ in 0..samples {
        let t = thread_cpu()?;
        for _ in 0..steps {
            scenario.sim.step()?;
            sweeps += scenario.sim.contact_sweeps_done();
        }
        seconds.push(thread_cpu()? - t);
    }
    let rates: Vec<f64> = seconds.iter().map(|s| work / s.max(1e-9) / 1e6).collect();
    let mut sorted = rates.clone();
    sorted.sort_by(f64::total_cmp);
    let total = work * samples as f64 / seconds.iter().sum::<f64>().max(1e-9) / 1e6;
    let all: Vec<String> = rates.iter().map(|r| format!("{r:.3}")).collect();
    println!(
        "{name} {agents}, 1 thread, CPU time: total {total:.3} M  median {:.3} M best {:.3} M  [{}]  sweeps/step {:.1}",
        sorted[samples / 2],
        sorted[samples - 1],
        all.join(" "),
        sweeps as f64 / (samples * steps) as f64
    );
    Ok(())
}
