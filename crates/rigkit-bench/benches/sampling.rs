//! Clip sampling, issue 2: a 67-joint clip with linear T, R and S tracks keyed at 120 Hz,
//! played forward by 1/60 s per call; ns per joint, against the plain scalar loop of
//! `rigkit::perf` (binary search and slerp per track) and ozz-animation's SamplingJob figure.
//!
//! `cargo bench -p rigkit-bench --bench sampling`

use std::time::Duration;

use criterion::{Criterion, Throughput};
use rigkit_bench::{targets, time_calls, SamplingWorkload};

fn main() {
    let mut c = Criterion::default()
        .configure_from_args()
        .measurement_time(Duration::from_secs(3));
    let joints = 67;
    let mut w = SamplingWorkload::new(joints, 120.0, 10.0, 1.0 / 60.0).expect("workload");
    let mut g = c.benchmark_group("sampling");
    g.throughput(Throughput::Elements(joints as u64));
    g.bench_function("forward", |b| b.iter(|| w.run().expect("sample")));
    g.bench_function("scalar", |b| b.iter(|| w.run_scalar()));
    g.finish();

    // The timed functions take turns, so they share the workload through a RefCell.
    let w = std::cell::RefCell::new(w);
    let t = time_calls(
        31,
        Duration::from_millis(4),
        &mut [&mut || w.borrow_mut().run().expect("sample"), &mut || {
            w.borrow_mut().run_scalar()
        }],
    );
    let (fast, scalar) = (t[0].median.as_secs_f64(), t[1].median.as_secs_f64());
    let ns = fast * 1e9 / joints as f64;
    println!(
        "Sampling: {ns:.2} ns/joint, {:.2}x scalar, target <= {} ns (ozz: rigkit bench core --ozz)",
        scalar / fast,
        targets::SAMPLING_NS
    );
}
