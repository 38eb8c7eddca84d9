//! Forward kinematics, issue 2: `local_to_model` over a 67-joint tree, ns per joint, against the
//! plain scalar loop of `rigkit::perf` and ozz-animation's LocalToModelJob figure.
//!
//! `cargo bench -p rigkit-bench --bench fk`

use std::time::Duration;

use criterion::{Criterion, Throughput};
use rigkit_bench::{targets, time_calls, FkWorkload};

fn main() {
    let mut c = Criterion::default()
        .configure_from_args()
        .measurement_time(Duration::from_secs(3));
    let joints = 67;
    let mut w = FkWorkload::new(joints).expect("workload");
    let mut scalar_out = vec![[[0.0f32; 4]; 3]; joints];
    let mut g = c.benchmark_group("fk");
    g.throughput(Throughput::Elements(joints as u64));
    g.bench_function("local_to_model", |b| b.iter(|| w.run().expect("fk")));
    g.bench_function("scalar", |b| b.iter(|| w.run_scalar(&mut scalar_out)));
    g.finish();

    // The timed functions take turns, so they share the workload through a RefCell.
    let w = std::cell::RefCell::new(w);
    let t = time_calls(
        31,
        Duration::from_millis(4),
        &mut [&mut || w.borrow_mut().run().expect("fk"), &mut || {
            w.borrow_mut().run_scalar(&mut scalar_out)
        }],
    );
    let (fast, scalar) = (t[0].median.as_secs_f64(), t[1].median.as_secs_f64());
    let ns = fast * 1e9 / joints as f64;
    println!(
        "FK: {ns:.2} ns/joint, {:.2}x scalar, target <= {} ns (ozz: rigkit bench core --ozz)",
        scalar / fast,
        targets::FK_NS
    );
}
