//! IK solvers on the 8-hinge reference chain (100 seeded reachable targets, to 1 mm) and two-bone
//! on a 2 m leg (pose-level solve and the model-matrix job); prints the median per-target solve
//! time and the ratio of two-bone to ozz-animation's IKTwoBoneJob (341 ns on this machine).
//!
//! `cargo bench -p rigkit-bench --bench ik`

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use glam::Vec3;
use rigkit::ik::{
    reference, solve, two_bone, Settings, Solver, Target, TwoBoneJob, TwoBoneSettings,
};

fn solvers(c: &mut Criterion) {
    let (skeleton, mut chain) = reference::hinge_chain().unwrap();
    let (_, targets) = reference::hinge_targets(100, 1).unwrap();
    let mut group = c.benchmark_group("ik 8-hinge chain, 100 targets");
    group.throughput(Throughput::Elements(targets.len() as u64));
    for solver in Solver::ALL.into_iter().filter(|&s| s != Solver::TwoBone) {
        let slow = matches!(solver, Solver::Ccd | Solver::JacobianTranspose);
        let settings = Settings {
            max_iterations: if slow { 200 } else { 100 },
            ..Settings::default()
        };
        let mut pose = skeleton.rest_pose().to_vec();
        group.bench_function(BenchmarkId::from_parameter(solver.name()), |b| {
            b.iter(|| {
                for &t in &targets {
                    pose.copy_from_slice(skeleton.rest_pose());
                    solve(
                        &mut chain,
                        &skeleton,
                        &mut pose,
                        &Target::position(t),
                        solver,
                        &settings,
                    )
                    .unwrap();
                }
            })
        });
    }
    group.finish();

    let (skeleton, mut chain) = reference::straight_chain(2, 1.0).unwrap();
    let targets = reference::two_bone_targets(100, 2);
    let settings = Settings {
        two_bone: TwoBoneSettings {
            pole: Some(Vec3::Z),
            ..Default::default()
        },
        ..Settings::default()
    };
    let mut group = c.benchmark_group("ik two-bone, 100 targets");
    group.throughput(Throughput::Elements(targets.len() as u64));
    let mut pose = skeleton.rest_pose().to_vec();
    group.bench_function("two-bone", |b| {
        b.iter(|| {
            for &t in &targets {
                pose.copy_from_slice(skeleton.rest_pose());
                solve(
                    &mut chain,
                    &skeleton,
                    &mut pose,
                    &Target::position(t),
                    Solver::TwoBone,
                    &settings,
                )
                .unwrap();
            }
        })
    });
    let model = rigkit::pose::rest_model_pose(&skeleton);
    group.bench_function("two-bone job (matrices)", |b| {
        b.iter(|| {
            for &t in &targets {
                let job = TwoBoneJob {
                    start: model[0],
                    mid: model[1],
                    end: model[2],
                    target: t.into(),
                    settings: settings.two_bone,
                    mid_axis: None,
                };
                std::hint::black_box(two_bone(std::hint::black_box(&job)).unwrap());
            }
        })
    });
    group.finish();

    println!("\nmedian over the targets of one solve (ozz: rigkit bench ik --ozz):");
    for r in rigkit_bench::ik::bench_rows(20).unwrap() {
        println!(
            "  {:<26} {:>9.0} ns  reached {}/{}",
            r.name, r.median_ns, r.reached, r.targets
        );
    }
}

criterion_group!(benches, solvers);
criterion_main!(benches);
