//! ORCA agent-steps per second on RVO2's circle (sparse phase) and in a dense jam, grid
//! rebuild and neighbour search included, on 1 and 2 threads. The ratio to RVO2 2.0.3 is
//! `rigkit bench crowd --rvo2 HARNESS`'s, which times both in the same run.

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use rigkit::crowd::scenarios::{self, Options};

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("crowd_orca");
    group.sample_size(10);
    let cases = [
        ("circle", 10_000, 2),
        ("circle", 100_000, 2),
        ("jam", 10_000, 40),
    ];
    for (name, agents, warm) in cases {
        for threads in [1, 2] {
            let build = || {
                let mut sc = scenarios::build(
                    name,
                    &Options {
                        agents,
                        model: None,
                        seed: 0,
                        threads,
                    },
                )
                .unwrap();
                for _ in 0..warm {
                    sc.sim.step().unwrap();
                }
                sc.sim
            };
            let mut sim = build();
            group.throughput(Throughput::Elements(agents as u64));
            let id = format!("{name}_{agents}_t{threads}");
            let t = std::time::Instant::now();
            let steps = 5;
            for _ in 0..steps {
                sim.step().unwrap();
            }
            let rate = (agents * steps) as f64 / t.elapsed().as_secs_f64();
            println!("{id}: {rate:.3e} agent-steps/s");
            group.bench_function(&id, |b| {
                b.iter_batched_ref(build, |s| s.step().unwrap(), BatchSize::PerIteration)
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
