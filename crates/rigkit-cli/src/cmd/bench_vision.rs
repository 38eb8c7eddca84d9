//! `rigkit bench crowd`, the vision rows: synthetic-vision agent-steps per second on RVO2's
//! sparse circle (64-pixel ring; grid rebuild, rendering and steering included), 1 and
//! `threads` threads timed in turns, beside ORCA on the same scenario timed in the same turns.

use std::ops::ControlFlow;
use std::time::Instant;

use rigkit::crowd::scenarios::{self, ModelKind, Options, Scenario};

use super::CmdResult;

/// CPU time of the calling thread (Linux `schedstat`, s); `None` elsewhere.
fn thread_cpu_seconds() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    Some(text.split_whitespace().next()?.parse::<f64>().ok()? * 1e-9)
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(0.0)
}

/// Agent-steps/s of `steps` steps of `sc`: wall clock, and the thread's CPU time.
fn time(sc: &mut Scenario, steps: u64) -> rigkit::Result<(f64, Option<f64>)> {
    let work = sc.sim.agents.len() as f64 * steps as f64;
    let (t, c) = (Instant::now(), thread_cpu_seconds());
    sc.sim.run(steps, |_| ControlFlow::Continue(()))?;
    let wall = work / t.elapsed().as_secs_f64();
    let cpu = match (c, thread_cpu_seconds()) {
        (Some(c0), Some(c1)) => Some(work / (c1 - c0).max(1e-9)),
        _ => None,
    };
    Ok((wall, cpu))
}

/// Prints the vision rows: sparse circle of `agents` (10,000 by default).
pub fn run(agents: &[usize], threads: usize) -> CmdResult {
    let n = agents.first().copied().unwrap_or(10_000);
    let threads = threads.max(2);
    let (warm, steps, repeats) = (2, (200_000 / n as u64).clamp(2, 50), 5);
    println!();
    println!(
        "vision (64-pixel ring over 150°), circle sparse {n}: agent-steps/s, median of {repeats}; \
         ORCA 1 thread on the same scenario timed in the same turns"
    );
    println!(
        "{:<24} {:>12} {:>12} {:>12} {:>9} {:>12} {:>10}",
        "model",
        "1 thr wall",
        "1 thr cpu",
        format!("{threads} thr wall"),
        "speed-up",
        "ORCA cpu",
        "cpu/ORCA"
    );
    let build = |model, threads| -> rigkit::Result<Scenario> {
        let mut sc = scenarios::build(
            "circle",
            &Options {
                agents: n,
                model: Some(model),
                seed: 0,
                threads,
            },
        )?;
        sc.sim.run(warm, |_| ControlFlow::Continue(()))?;
        Ok(sc)
    };
    for (name, model) in [
        ("vision (Ondřej)", ModelKind::Vision),
        ("vision-gradient (Dutra)", ModelKind::VisionGradient),
    ] {
        let (mut one, mut many) = (build(model, 1)?, build(model, threads)?);
        let mut orca = build(ModelKind::Orca, 1)?;
        let (mut wall, mut wall_many, mut cpu, mut ratio) = (vec![], vec![], vec![], vec![]);
        let (mut orca_cpu, mut vs) = (vec![], vec![]);
        for _ in 0..repeats {
            let (w1, c1) = time(&mut one, steps)?;
            let (w2, _) = time(&mut many, steps)?;
            let (wo, co) = time(&mut orca, steps)?;
            let (c1, co) = (c1.unwrap_or(w1), co.unwrap_or(wo));
            wall.push(w1);
            wall_many.push(w2);
            cpu.push(c1);
            ratio.push(w2 / w1);
            orca_cpu.push(co);
            vs.push(c1 / co);
        }
        let (w1, c1, r) = (median(&mut wall), median(&mut cpu), median(&mut ratio));
        println!(
            "{name:<24} {w1:>12.3e} {c1:>12.3e} {:>12.3e} {r:>8.2}x {:>12.3e} {:>9.2}x",
            median(&mut wall_many),
            median(&mut orca_cpu),
            median(&mut vs)
        );
    }
    Ok(())
}
