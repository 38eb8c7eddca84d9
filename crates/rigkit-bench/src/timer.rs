//! The one timer of rigkit's benchmarks. [`mean_call`] is the measurement; [`time_calls`] (several
//! functions, interleaved samples), [`median`] (single calls) and the IK table's per-target
//! figures are built on it, so every figure rigkit prints is measured the same way.

use std::time::{Duration, Instant};

/// Mean wall time of one call of `f` over `calls` consecutive calls (at least one).
pub fn mean_call(calls: u32, f: &mut dyn FnMut()) -> Duration {
    let calls = calls.max(1);
    let start = Instant::now();
    for _ in 0..calls {
        f();
    }
    start.elapsed() / calls
}

/// Median wall time of `runs` single calls of `f` (for the benches' one-line summaries).
pub fn median(f: &mut dyn FnMut(), runs: usize) -> Duration {
    let mut t: Vec<Duration> = (0..runs.max(1)).map(|_| mean_call(1, f)).collect();
    t.sort();
    t[t.len() / 2]
}

/// Time of one call: the median over samples, and the fastest sample (on a shared machine the
/// least disturbed one, closest to the uncontended speed).
#[derive(Clone, Copy, Debug)]
pub struct Timing {
    /// Median over the samples.
    pub median: Duration,
    /// Fastest sample.
    pub min: Duration,
}

/// Times one call of each function in `fs` over `samples` samples of about `sample_time` each.
///
/// The functions take turns sample by sample, so that on a shared machine they see the same
/// load and their ratios stay meaningful when the absolute figures drift.
pub fn time_calls(
    samples: usize,
    sample_time: Duration,
    fs: &mut [&mut dyn FnMut()],
) -> Vec<Timing> {
    // Calibrate the number of calls per sample for each function.
    let per_sample: Vec<u32> = fs
        .iter_mut()
        .map(|f| {
            let start = Instant::now();
            let mut calls = 0u32;
            while start.elapsed() < sample_time / 4 || calls == 0 {
                f();
                calls += 1;
            }
            calls * 4
        })
        .collect();
    let mut times = vec![Vec::with_capacity(samples.max(1)); fs.len()];
    for _ in 0..samples.max(1) {
        for ((f, &calls), t) in fs.iter_mut().zip(&per_sample).zip(&mut times) {
            t.push(mean_call(calls, *f));
        }
    }
    times
        .into_iter()
        .map(|mut t| {
            t.sort();
            Timing {
                median: t[t.len() / 2],
                min: t[0],
            }
        })
        .collect()
}
