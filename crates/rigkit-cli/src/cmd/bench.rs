//! `rigkit bench`: issue 2's performance targets on this machine, one table. The workloads and
//! scalar baselines are `rigkit::perf`'s, the same as the criterion benches'.

use std::time::Duration;

use rigkit::perf::{median_time, targets, FkWorkload, SamplingWorkload, SkinningWorkload};
use rigkit::skin::Method;

use super::CmdResult;

#[derive(clap::Args)]
pub struct Args {
    /// Timed samples per measurement (the table shows their median).
    #[arg(long, default_value_t = 21)]
    samples: usize,
    /// Length of one sample, milliseconds.
    #[arg(long, default_value_t = 40)]
    sample_ms: u64,
}

struct Row {
    name: &'static str,
    median: Duration,
    throughput: String,
    vs_scalar: Option<f64>,
    vs_ozz: Option<f64>,
    target: String,
    pass: bool,
}

pub fn run(args: Args) -> CmdResult {
    let time = |f: &mut dyn FnMut()| median_time(args.samples, Duration::from_millis(args.sample_ms), f);
    let pool = |n| rayon::ThreadPoolBuilder::new().num_threads(n).build();
    let (one, two) = (pool(1)?, pool(2)?);
    let mut rows = Vec::new();

    let mut w = SkinningWorkload::new(65_536, 4, 64)?;
    let n = w.vertex_count() as f64;
    let mut result = Ok(());
    let mut keep = |r: rigkit::Result<()>| {
        if r.is_err() {
            result = r;
        }
    };
    let lbs = time(&mut || keep(one.install(|| w.run(Method::Linear))));
    let dqs = time(&mut || keep(one.install(|| w.run(Method::DualQuat))));
    let lbs2 = time(&mut || keep(two.install(|| w.run(Method::Linear))));
    let scalar_lbs = time(&mut || w.run_scalar_lbs());
    let scalar_dqs = time(&mut || w.run_scalar_dqs());
    let mvps = |d: Duration| n / d.as_secs_f64() / 1e6;
    let ratio = |slow: Duration, fast: Duration| slow.as_secs_f64() / fast.as_secs_f64();
    rows.push(Row {
        name: "skin LBS, 1 thread",
        median: lbs,
        throughput: format!("{:.1} M vert/s", mvps(lbs)),
        vs_scalar: Some(ratio(scalar_lbs, lbs)),
        vs_ozz: Some(mvps(lbs) / targets::OZZ_SKINNING_MVPS),
        target: format!(">= {} M vert/s", targets::LBS_MVPS),
        pass: mvps(lbs) >= targets::LBS_MVPS,
    });
    rows.push(Row {
        name: "skin DQS, 1 thread",
        median: dqs,
        throughput: format!("{:.1} M vert/s", mvps(dqs)),
        vs_scalar: Some(ratio(scalar_dqs, dqs)),
        vs_ozz: None,
        target: format!("<= {}x LBS time ({:.2}x)", targets::DQS_OVER_LBS, ratio(dqs, lbs)),
        pass: ratio(dqs, lbs) <= targets::DQS_OVER_LBS,
    });
    rows.push(Row {
        name: "skin LBS, 2 threads",
        median: lbs2,
        throughput: format!("{:.1} M vert/s", mvps(lbs2)),
        vs_scalar: Some(ratio(scalar_lbs, lbs2)),
        vs_ozz: Some(mvps(lbs2) / targets::OZZ_SKINNING_MVPS),
        target: format!(">= {}x 1 thread ({:.2}x)", targets::TWO_THREAD_SPEEDUP, ratio(lbs, lbs2)),
        pass: ratio(lbs, lbs2) >= targets::TWO_THREAD_SPEEDUP,
    });

    let joints = 67;
    let mut fk = FkWorkload::new(joints)?;
    let mut scalar_out = vec![[[0.0f32; 4]; 3]; joints];
    let fast = time(&mut || keep(fk.run()));
    let scalar = time(&mut || fk.run_scalar(&mut scalar_out));
    let ns = fast.as_secs_f64() * 1e9 / joints as f64;
    rows.push(Row {
        name: "FK, 67 joints",
        median: fast,
        throughput: format!("{ns:.2} ns/joint"),
        vs_scalar: Some(ratio(scalar, fast)),
        vs_ozz: Some(targets::OZZ_FK_NS / ns),
        target: format!("<= {} ns/joint", targets::FK_NS),
        pass: ns <= targets::FK_NS,
    });

    let mut s = SamplingWorkload::new(joints, 120.0, 10.0, 1.0 / 60.0)?;
    let fast = time(&mut || keep(s.run()));
    let scalar = time(&mut || s.run_scalar());
    let ns = fast.as_secs_f64() * 1e9 / joints as f64;
    rows.push(Row {
        name: "sampling T+R+S, 67 joints",
        median: fast,
        throughput: format!("{ns:.2} ns/joint"),
        vs_scalar: Some(ratio(scalar, fast)),
        vs_ozz: Some(targets::OZZ_SAMPLING_NS / ns),
        target: format!("<= {} ns/joint", targets::SAMPLING_NS),
        pass: ns <= targets::SAMPLING_NS,
    });
    result?;

    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!("rigkit bench: medians of {} samples; load average {}", args.samples, load.split_whitespace().take(3).collect::<Vec<_>>().join(" "));
    println!("speed-ups are >1 when rigkit is faster; ozz = ozz-animation 0.16 figure measured on this machine");
    println!("{:<27} {:>11} {:>16} {:>10} {:>8}  {:<30} {}", "name", "median", "throughput", "vs scalar", "vs ozz", "target", "result");
    let x = |r: Option<f64>| r.map_or("-".to_string(), |r| format!("{r:.2}x"));
    for r in &rows {
        println!(
            "{:<27} {:>8.1} µs {:>16} {:>10} {:>8}  {:<30} {}",
            r.name,
            r.median.as_secs_f64() * 1e6,
            r.throughput,
            x(r.vs_scalar),
            x(r.vs_ozz),
            r.target,
            if r.pass { "pass" } else { "FAIL" }
        );
    }
    Ok(())
}
