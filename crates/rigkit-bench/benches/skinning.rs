//! Skinning throughput, issue 2: 65,536 vertices, 4 influences over 64 joints, positions and
//! normals; LBS and DQS on one thread, LBS on two, and the plain scalar loops of
//! `rigkit::perf` in the same run.
//!
//! `cargo bench -p rigkit-bench --bench skinning`

use std::time::Duration;

use criterion::{Criterion, Throughput};
use rigkit::skin::Method;
use rigkit_bench::{targets, time_calls, SkinningWorkload};

/// A pool of `threads` threads; the 2-thread one counts the calling thread as one of them, as
/// `rigkit bench` does (a third, sleeping thread per call makes the helper share the caller's vCPU:
/// docs/bench/skinning.md, session 3).
fn pool(threads: usize) -> rayon::ThreadPool {
    let b = rayon::ThreadPoolBuilder::new().num_threads(threads);
    let b = if threads > 1 {
        b.use_current_thread()
    } else {
        b
    };
    b.build().expect("thread pool")
}

fn main() {
    let mut c = Criterion::default()
        .configure_from_args()
        .measurement_time(Duration::from_secs(3));
    let mut w = SkinningWorkload::new(65_536, 4, 64).expect("workload");
    let n = w.vertex_count() as f64;
    let (one, two) = (pool(1), pool(2));
    let mut g = c.benchmark_group("skinning");
    g.throughput(Throughput::Elements(n as u64));
    g.bench_function("lbs_1thread", |b| {
        b.iter(|| one.install(|| w.run(Method::Linear)).expect("deform"))
    });
    g.bench_function("dqs_1thread", |b| {
        b.iter(|| one.install(|| w.run(Method::DualQuat)).expect("deform"))
    });
    g.bench_function("lbs_2threads", |b| {
        b.iter(|| two.install(|| w.run(Method::Linear)).expect("deform"))
    });
    g.bench_function("scalar_lbs", |b| b.iter(|| w.run_scalar_lbs()));
    g.bench_function("scalar_dqs", |b| b.iter(|| w.run_scalar_dqs()));
    g.finish();

    // Ratios from medians of interleaved samples in this run; the timed functions take turns,
    // so they share the workload through a RefCell.
    let w = std::cell::RefCell::new(w);
    let t = time_calls(
        31,
        Duration::from_millis(4),
        &mut [
            &mut || {
                let mut guard = w.borrow_mut();
                let w: &mut SkinningWorkload = &mut guard;
                one.install(|| w.run(Method::Linear)).expect("deform")
            },
            &mut || {
                let mut guard = w.borrow_mut();
                let w: &mut SkinningWorkload = &mut guard;
                one.install(|| w.run(Method::DualQuat)).expect("deform")
            },
            &mut || {
                let mut guard = w.borrow_mut();
                let w: &mut SkinningWorkload = &mut guard;
                two.install(|| w.run(Method::Linear)).expect("deform")
            },
            &mut || w.borrow_mut().run_scalar_lbs(),
            &mut || w.borrow_mut().run_scalar_dqs(),
        ],
    );
    let [lbs, dqs, lbs2, slbs, sdqs] = [0, 1, 2, 3, 4].map(|i| t[i].median.as_secs_f64());
    let mvps = |s: f64| n / s / 1e6;
    println!(
        "LBS 1 thread : {:7.1} M vertices/s, {:.2}x scalar, target >= {} (ozz: rigkit bench core --ozz)",
        mvps(lbs),
        slbs / lbs,
        targets::LBS_MVPS
    );
    println!(
        "DQS 1 thread : {:7.1} M vertices/s, {:.2}x scalar, {:.2}x LBS time, target <= {}",
        mvps(dqs),
        sdqs / dqs,
        dqs / lbs,
        targets::DQS_OVER_LBS
    );
    println!(
        "LBS 2 threads: {:7.1} M vertices/s, {:.2}x one thread, target >= {}",
        mvps(lbs2),
        lbs / lbs2,
        targets::TWO_THREAD_SPEEDUP
    );
}
