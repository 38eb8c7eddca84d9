//! `rigkit bench`: issue 2's performance targets on this machine, one table. The workloads and
//! scalar baselines are `rigkit_bench`'s, the same as the criterion benches'.

use std::cell::RefCell;
use std::time::Duration;

use rigkit::skin::Method;
use rigkit_bench::{
    targets, time_calls, FkWorkload, LayersWorkload, SamplingWorkload, SkinningWorkload, Timing,
};

use super::CmdResult;

/// Which table to print.
#[derive(Clone, Copy, clap::ValueEnum)]
pub enum Topic {
    /// Skinning, FK and sampling (issue 2's targets), blending and a character frame (issue 5's).
    Core,
    /// IK solvers on the 8-hinge reference chain.
    Ik,
    /// ORCA steps on the circle at 10,000 and 100,000 agents.
    Crowd,
    /// Loading the 11-stack FBX humanoid, and Blender's importer on it (`--blender`).
    Fbx,
    /// One line-of-action solve, beside scipy's least_squares on the same problem (`--python`).
    Expressive,
    /// Ragdoll steps: a 15-body PD humanoid, 100 ragdolls, and MuJoCo on the same model.
    Physics,
    /// Motion-matching search: box search, brute force and numpy on the mirrored CMU clips.
    Motion,
    /// Bone-heat weights, CoR precompute and CoR skinning, with scipy (and Blender) anchors.
    Weights,
}

#[derive(clap::Args)]
pub struct Args {
    /// The table: core (default), ik, crowd or fbx.
    #[arg(value_enum, default_value = "core")]
    topic: Topic,
    /// Crowd sizes for `bench crowd` (default 10,000 and 100,000).
    #[arg(long, value_delimiter = ',')]
    agents: Vec<usize>,
    /// Threads for the multi-threaded crowd row.
    #[arg(long, default_value_t = 2)]
    threads: usize,
    /// Timed samples per measurement (the table shows their median and their best).
    #[arg(long, default_value_t = 101)]
    samples: usize,
    /// Length of one sample, milliseconds.
    #[arg(long, default_value_t = 4)]
    sample_ms: u64,
    /// For `bench crowd`: RVO2's harness (`sh reference/rvo2/build.sh` prints its path), run
    /// after each case so that the ratio to RVO2 is measured in the same run.
    #[arg(long)]
    rvo2: Option<std::path::PathBuf>,
    /// For `bench weights`, `motion` and `expressive`: a Python with numpy and scipy, which runs
    /// the anchor (numpy brute force, scipy's sparse solve or least_squares) in the same run.
    #[arg(long)]
    python: Option<std::path::PathBuf>,
    /// For `bench weights` and `fbx`: a Python with bpy 5.0.1 (Blender as a module), timed on
    /// the same work in the same run.
    #[arg(long)]
    blender: Option<std::path::PathBuf>,
    /// For `bench motion`: folder of BVH clips (default `$RIGKIT_DATA/bvh`).
    #[arg(long)]
    clips: Option<std::path::PathBuf>,
    /// For `bench weights`: runs per measurement.
    #[arg(long, default_value_t = 5)]
    runs: usize,
}

/// One line of the table. `figure` turns a call time into the figure the target is about;
/// `pass` judges that figure.
struct Row {
    name: &'static str,
    time: Timing,
    scalar: Option<Timing>,
    unit: &'static str,
    figure: Box<dyn Fn(Duration) -> f64>,
    /// ozz's figure in the same unit, and whether larger is better for the unit.
    ozz: Option<f64>,
    larger_is_better: bool,
    target: String,
    pass: Box<dyn Fn(Duration) -> bool>,
}

pub fn run(args: Args) -> CmdResult {
    match args.topic {
        Topic::Core => core(args),
        Topic::Ik => {
            for row in super::bench_ik::rows(args.samples.max(1) as u32)? {
                println!("{row}");
            }
            Ok(())
        }
        Topic::Crowd => super::bench_crowd::run(&args.agents, args.threads, args.rvo2.as_deref()),
        Topic::Fbx => {
            let data = std::env::var_os("RIGKIT_DATA")
                .map(std::path::PathBuf::from)
                .unwrap_or_else(|| std::path::PathBuf::from("../shared/data"));
            super::bench_fbx::run(&data, args.blender.as_deref(), args.samples)
        }
        Topic::Expressive => super::bench_expressive::run(args.samples, args.python.as_deref()),
        Topic::Physics => super::bench_physics::run(5),
        Topic::Motion => super::bench_motion::run(
            args.clips.as_deref(),
            args.python
                .as_deref()
                .and_then(|p| p.to_str())
                .unwrap_or("python3"),
        ),
        Topic::Weights => {
            super::bench_weights::run(args.runs, args.python.as_deref(), args.blender.as_deref())
        }
    }
}

fn core(args: Args) -> CmdResult {
    let sample = Duration::from_millis(args.sample_ms);
    // The 2-thread pool counts the calling thread as one of its two (`use_current_thread`), as a
    // game loop that owns its pool would: with both workers spawned, each call hands the job to a
    // worker and puts this thread to sleep, and its sleep and wake-up on the second vCPU make the
    // scheduler queue the helper behind the caller (docs/bench/skinning.md, session 3).
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build()?;
    let two = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .use_current_thread()
        .build()?;
    // The timed functions of each group take turns, so they share workloads through RefCells.
    let w = RefCell::new(SkinningWorkload::new(65_536, 4, 64)?);
    let n = w.borrow().vertex_count() as f64;
    // Errors are reported by a first, untimed call; the timed calls then cannot fail.
    for method in [Method::Linear, Method::DualQuat] {
        w.borrow_mut().run(method)?;
    }
    let t = time_calls(
        args.samples,
        sample,
        &mut [
            &mut || {
                let mut guard = w.borrow_mut();
                let w: &mut SkinningWorkload = &mut guard;
                let _ = one.install(|| w.run(Method::Linear));
            },
            &mut || {
                let mut guard = w.borrow_mut();
                let w: &mut SkinningWorkload = &mut guard;
                let _ = one.install(|| w.run(Method::DualQuat));
            },
            &mut || {
                let mut guard = w.borrow_mut();
                let w: &mut SkinningWorkload = &mut guard;
                let _ = two.install(|| w.run(Method::Linear));
            },
            &mut || w.borrow_mut().run_scalar_lbs(),
            &mut || w.borrow_mut().run_scalar_dqs(),
        ],
    );
    let [lbs, dqs, lbs2, scalar_lbs, scalar_dqs] = [t[0], t[1], t[2], t[3], t[4]];

    let joints = 67;
    let fk = RefCell::new(FkWorkload::new(joints)?);
    fk.borrow_mut().run()?;
    let mut scalar_out = vec![[[0.0f32; 4]; 3]; joints];
    let t = time_calls(
        args.samples,
        sample,
        &mut [&mut || drop(fk.borrow_mut().run()), &mut || {
            fk.borrow_mut().run_scalar(&mut scalar_out)
        }],
    );
    let (fk_time, fk_scalar) = (t[0], t[1]);
    let s = RefCell::new(SamplingWorkload::new(joints, 120.0, 10.0, 1.0 / 60.0)?);
    s.borrow_mut().run()?;
    let t = time_calls(
        args.samples,
        sample,
        &mut [&mut || drop(s.borrow_mut().run()), &mut || {
            s.borrow_mut().run_scalar()
        }],
    );
    let (sampling, sampling_scalar) = (t[0], t[1]);
    let l = RefCell::new(LayersWorkload::new()?);
    l.borrow_mut().run_frame()?;
    let t = time_calls(
        args.samples,
        sample,
        &mut [
            &mut || drop(l.borrow_mut().run_blend()),
            &mut || l.borrow_mut().run_blend_scalar(),
            &mut || drop(l.borrow_mut().run_frame()),
            &mut || drop(l.borrow_mut().run_frame_scalar()),
        ],
    );
    let [blend, blend_scalar, frame, frame_scalar] = [t[0], t[1], t[2], t[3]];

    let mvps = move |d: Duration| n / d.as_secs_f64() / 1e6;
    let per_joint = move |d: Duration| d.as_secs_f64() * 1e9 / joints as f64;
    let micros = |d: Duration| d.as_secs_f64() * 1e6;
    let rows = [
        Row {
            name: "skin LBS, 1 thread",
            time: lbs,
            scalar: Some(scalar_lbs),
            unit: "M vert/s",
            figure: Box::new(mvps),
            ozz: Some(targets::OZZ_SKINNING_MVPS),
            larger_is_better: true,
            target: format!(">= {} M vert/s", targets::LBS_MVPS),
            pass: Box::new(move |d| mvps(d) >= targets::LBS_MVPS),
        },
        Row {
            name: "skin DQS, 1 thread",
            time: dqs,
            scalar: Some(scalar_dqs),
            unit: "M vert/s",
            figure: Box::new(mvps),
            ozz: None,
            larger_is_better: true,
            target: format!(
                "<= {}x LBS time ({:.2}x; best {:.2}x)",
                targets::DQS_OVER_LBS,
                ratio(dqs.median, lbs.median),
                ratio(dqs.min, lbs.min)
            ),
            pass: Box::new(move |d| {
                ratio(d, if d == dqs.min { lbs.min } else { lbs.median }) <= targets::DQS_OVER_LBS
            }),
        },
        Row {
            name: "skin LBS, 2 threads",
            time: lbs2,
            scalar: Some(scalar_lbs),
            unit: "M vert/s",
            figure: Box::new(mvps),
            ozz: Some(targets::OZZ_SKINNING_MVPS),
            larger_is_better: true,
            target: format!(
                ">= {}x 1 thread ({:.2}x; best {:.2}x)",
                targets::TWO_THREAD_SPEEDUP,
                ratio(lbs.median, lbs2.median),
                ratio(lbs.min, lbs2.min)
            ),
            pass: Box::new(move |d| {
                ratio(if d == lbs2.min { lbs.min } else { lbs.median }, d)
                    >= targets::TWO_THREAD_SPEEDUP
            }),
        },
        Row {
            name: "FK, 67 joints",
            time: fk_time,
            scalar: Some(fk_scalar),
            unit: "ns/joint",
            figure: Box::new(per_joint),
            ozz: Some(targets::OZZ_FK_NS),
            larger_is_better: false,
            target: format!("<= {} ns/joint", targets::FK_NS),
            pass: Box::new(move |d| per_joint(d) <= targets::FK_NS),
        },
        Row {
            name: "sampling T+R+S, 67 joints",
            time: sampling,
            scalar: Some(sampling_scalar),
            unit: "ns/joint",
            figure: Box::new(per_joint),
            ozz: Some(targets::OZZ_SAMPLING_NS),
            larger_is_better: false,
            target: format!("<= {} ns/joint", targets::SAMPLING_NS),
            pass: Box::new(move |d| per_joint(d) <= targets::SAMPLING_NS),
        },
        Row {
            name: "blend 3 layers, 67 joints",
            time: blend,
            scalar: Some(blend_scalar),
            unit: "ns/joint",
            figure: Box::new(per_joint),
            ozz: None,
            larger_is_better: false,
            target: format!("<= {} ns/joint", targets::BLEND_NS),
            pass: Box::new(move |d| per_joint(d) <= targets::BLEND_NS),
        },
        Row {
            name: "frame: 3 clips, 67 joints",
            time: frame,
            scalar: Some(frame_scalar),
            unit: "µs",
            figure: Box::new(micros),
            ozz: Some(targets::OZZ_FRAME_US),
            larger_is_better: false,
            target: format!("<= {} µs (sample, blend, FK, palette)", targets::FRAME_US),
            pass: Box::new(move |d| micros(d) <= targets::FRAME_US),
        },
    ];

    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    let load: Vec<&str> = load.split_whitespace().take(3).collect();
    println!(
        "rigkit bench: {} samples of ~{} ms per figure; load average {}",
        args.samples,
        args.sample_ms,
        load.join(" ")
    );
    println!("figures at the median sample (best sample in brackets); ratios are speed-ups, >1 = rigkit faster");
    println!(
        "{:<26} {:>10} {:>24} {:>10} {:>8}  {:<38} result (median/best)",
        "name", "median", "figure", "vs scalar", "vs ozz", "target"
    );
    for r in &rows {
        let (f, best) = ((r.figure)(r.time.median), (r.figure)(r.time.min));
        let speedup = |theirs: f64| {
            if r.larger_is_better {
                f / theirs
            } else {
                theirs / f
            }
        };
        let vs_scalar = r.scalar.map_or("-".into(), |s| {
            format!("{:.2}x", ratio(s.median, r.time.median))
        });
        let vs_ozz = r.ozz.map_or("-".into(), |o| format!("{:.2}x", speedup(o)));
        let verdict = |d| if (r.pass)(d) { "pass" } else { "FAIL" };
        println!(
            "{:<26} {:>7.1} µs {:>24} {:>10} {:>8}  {:<38} {}/{}",
            r.name,
            r.time.median.as_secs_f64() * 1e6,
            format!("{f:.1} ({best:.1}) {}", r.unit),
            vs_scalar,
            vs_ozz,
            r.target,
            verdict(r.time.median),
            verdict(r.time.min)
        );
    }
    Ok(())
}

fn ratio(slow: Duration, fast: Duration) -> f64 {
    slow.as_secs_f64() / fast.as_secs_f64()
}
