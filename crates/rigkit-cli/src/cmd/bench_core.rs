//! `rigkit bench core`: issue 2's and 5's performance targets on this machine, one table, and
//! ozz-animation 0.16.0 on the same workloads in the same run when `--ozz` names its harness
//! (`reference/ozz/build.sh`). The workloads and scalar baselines are `rigkit_bench`'s, the
//! same as the criterion benches'.
//!
//! The run is `rounds` rounds; each round times rigkit's rows (the functions of a group in
//! turns, sample by sample) and then runs every ozz harness on the same workloads. A figure is
//! the median over the rounds of each round's median sample; its best is the fastest sample of
//! all; a ratio is the anchor's median over rigkit's. Without `--ozz` no ozz ratio is printed.

use std::cell::RefCell;
use std::path::{Path, PathBuf};
use std::time::Duration;

use rigkit::skin::Method;
use rigkit_bench::ozz::{self, HarnessRun};
use rigkit_bench::workloads::RealMeshes;
use rigkit_bench::{
    targets, time_calls, FkWorkload, LayersWorkload, SamplingWorkload, SkinningWorkload, Timing,
};

use super::bench_rows::{median, print_json, Figure, JsonRow};
use super::CmdResult;

/// What `rigkit bench core` is told.
pub struct Options<'a> {
    /// Timed samples per figure per round.
    pub samples: usize,
    /// Length of one sample.
    pub sample: Duration,
    /// Rounds in turns with the anchors.
    pub rounds: usize,
    /// `--ozz PATH`: a harness, or the folder holding `harness-sse2` / `harness-native`.
    pub ozz: Option<&'a Path>,
    /// Print JSON rows instead of the table.
    pub json: bool,
}

/// The rigkit functions timed, in this order.
const TIMED: [&str; 15] = [
    "lbs",
    "dqs",
    "lbs2",
    "scalar_lbs",
    "scalar_dqs",
    "fk",
    "fk_scalar",
    "sampling",
    "sampling_scalar",
    "blend",
    "blend_scalar",
    "frame",
    "frame_scalar",
    "lbs_real",
    "dqs_real",
];

struct Workloads {
    one: rayon::ThreadPool,
    two: rayon::ThreadPool,
    skin: RefCell<SkinningWorkload>,
    fk: RefCell<FkWorkload>,
    fk_scalar_out: RefCell<Vec<[[f32; 4]; 3]>>,
    sampling: RefCell<SamplingWorkload>,
    layers: RefCell<LayersWorkload>,
    /// KayKit_Knight's meshes and the procedural humanoid (`None` without the data folder).
    real: RefCell<Option<RealMeshes>>,
}

const JOINTS: usize = 67;

impl Workloads {
    fn new() -> Result<Self, Box<dyn std::error::Error>> {
        // The 2-thread pool counts the calling thread as one of its two (`use_current_thread`),
        // as a game loop that owns its pool would: with both workers spawned, each call hands
        // the job to a worker and puts this thread to sleep, and its sleep and wake-up on the
        // second vCPU make the scheduler queue the helper behind the caller
        // (docs/bench/skinning.md, session 3).
        let w = Workloads {
            one: rayon::ThreadPoolBuilder::new().num_threads(1).build()?,
            two: rayon::ThreadPoolBuilder::new()
                .num_threads(2)
                .use_current_thread()
                .build()?,
            skin: RefCell::new(SkinningWorkload::new(65_536, 4, 64)?),
            fk: RefCell::new(FkWorkload::new(JOINTS)?),
            fk_scalar_out: RefCell::new(vec![[[0.0f32; 4]; 3]; JOINTS]),
            sampling: RefCell::new(SamplingWorkload::new(JOINTS, 120.0, 10.0, 1.0 / 60.0)?),
            layers: RefCell::new(LayersWorkload::new()?),
            real: RefCell::new(real_meshes()?),
        };
        // Errors are reported by a first, untimed call; the timed calls then cannot fail.
        for method in [Method::Linear, Method::DualQuat] {
            w.skin.borrow_mut().run(method)?;
        }
        w.fk.borrow_mut().run()?;
        w.sampling.borrow_mut().run()?;
        w.layers.borrow_mut().run_frame()?;
        if let Some(r) = w.real.borrow_mut().as_mut() {
            for method in [Method::Linear, Method::DualQuat] {
                r.run(method)?;
            }
        }
        Ok(w)
    }

    /// One round: every function of [`TIMED`], the functions of a group in turns.
    fn round(&self, samples: usize, sample: Duration) -> Vec<Timing> {
        let w = &self.skin;
        let skin = |pool: &rayon::ThreadPool, method| {
            let mut guard = w.borrow_mut();
            let w: &mut SkinningWorkload = &mut guard;
            let _ = pool.install(|| w.run(method));
        };
        let mut t = time_calls(
            samples,
            sample,
            &mut [
                &mut || skin(&self.one, Method::Linear),
                &mut || skin(&self.one, Method::DualQuat),
                &mut || skin(&self.two, Method::Linear),
                &mut || w.borrow_mut().run_scalar_lbs(),
                &mut || w.borrow_mut().run_scalar_dqs(),
            ],
        );
        t.extend(time_calls(
            samples,
            sample,
            &mut [&mut || drop(self.fk.borrow_mut().run()), &mut || {
                self.fk
                    .borrow_mut()
                    .run_scalar(&mut self.fk_scalar_out.borrow_mut())
            }],
        ));
        t.extend(time_calls(
            samples,
            sample,
            &mut [&mut || drop(self.sampling.borrow_mut().run()), &mut || {
                self.sampling.borrow_mut().run_scalar()
            }],
        ));
        let l = &self.layers;
        t.extend(time_calls(
            samples,
            sample,
            &mut [
                &mut || drop(l.borrow_mut().run_blend()),
                &mut || l.borrow_mut().run_blend_scalar(),
                &mut || drop(l.borrow_mut().run_frame()),
                &mut || drop(l.borrow_mut().run_frame_scalar()),
            ],
        ));
        let real = |method| {
            if let Some(r) = self.real.borrow_mut().as_mut() {
                let _ = self.one.install(|| r.run(method));
            }
        };
        t.extend(time_calls(
            samples,
            sample,
            &mut [&mut || real(Method::Linear), &mut || real(Method::DualQuat)],
        ));
        t
    }
}

/// A printed row: a figure, the rigkit function it times, its scalar baseline, the ozz case
/// that does the same work (if any) and its target.
struct Row {
    figure: Figure,
    timed: &'static str,
    scalar: Option<&'static str>,
    ozz_case: Option<&'static str>,
    target: String,
    /// `None`: a row without a target of its own (its figure is read beside the anchor).
    pass: Option<PassRule>,
}

/// Whether a row meets its target, from the round medians and the row's median.
type PassRule = Box<dyn Fn(&Timings, Duration) -> bool>;

/// An anchor build's median per ozz case name (`None`: the build did not time it).
type AnchorCase = Box<dyn Fn(&str) -> Option<Duration>>;

/// Per timed function: median over the rounds of the round medians, and the best sample.
struct Timings(Vec<Timing>);

impl Timings {
    fn get(&self, name: &str) -> Timing {
        self.0[TIMED.iter().position(|&n| n == name).unwrap_or(0)]
    }
}

fn over_rounds(rounds: &[Timing]) -> Timing {
    let medians: Vec<Duration> = rounds.iter().map(|t| t.median).collect();
    Timing {
        median: median(&medians).unwrap_or_default(),
        min: rounds.iter().map(|t| t.min).min().unwrap_or_default(),
    }
}

/// Runs the table.
pub fn run(o: Options) -> CmdResult {
    let harnesses: Vec<PathBuf> = match o.ozz {
        Some(p) => ozz::harnesses(p)?,
        None => vec![],
    };
    let w = Workloads::new()?;
    // The workload file the harnesses read, written once per run.
    let dir = tempdir()?;
    let file = dir.join("workloads.bin");
    if !harnesses.is_empty() {
        ozz::write_workloads(&file, w.real.borrow().as_ref())?;
    }
    let rounds = o.rounds.max(1);
    let mut ours: Vec<Vec<Timing>> = vec![vec![]; TIMED.len()];
    let mut theirs: Vec<Vec<HarnessRun>> = vec![vec![]; harnesses.len()];
    let groups: Vec<&str> = ["skin", "fk", "sampling", "layers"]
        .into_iter()
        .chain(w.real.borrow().is_some().then_some("meshes"))
        .collect();
    let ms = o.sample.as_millis().max(1) as u64;
    for _ in 0..rounds {
        for (k, t) in w.round(o.samples, o.sample).into_iter().enumerate() {
            ours[k].push(t);
        }
        for (h, runs) in harnesses.iter().zip(&mut theirs) {
            runs.push(ozz::run_harness(h, &file, &groups, o.samples, ms, 1)?);
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    let t = Timings(ours.iter().map(|r| over_rounds(r)).collect());
    // Each harness: its build's name and, per case, the median over rounds.
    let anchors: Vec<(String, AnchorCase)> = theirs
        .into_iter()
        .map(|runs| {
            let build = runs.first().map(|r| r.build.clone()).unwrap_or_default();
            let case = move |c: &str| {
                let medians: Vec<Duration> = runs
                    .iter()
                    .filter_map(|r| r.cases.get(c).map(|t| t.median))
                    .collect();
                median(&medians)
            };
            (
                build,
                Box::new(case) as Box<dyn Fn(&str) -> Option<Duration>>,
            )
        })
        .collect();

    let rows = rows(&w);
    if o.json {
        let mut out: Vec<JsonRow> = vec![];
        for r in &rows {
            let mine = t.get(r.timed);
            let mut any = false;
            if let Some(s) = r.scalar {
                out.push(r.figure.row(
                    mine.median,
                    mine.min,
                    Some(("scalar baseline", t.get(s).median)),
                ));
                any = true;
            }
            for (build, case) in &anchors {
                if let Some(d) = r.ozz_case.and_then(case) {
                    out.push(r.figure.row(mine.median, mine.min, Some((build, d))));
                    any = true;
                }
            }
            if !any {
                out.push(r.figure.row(mine.median, mine.min, None));
            }
        }
        print_json(&out)?;
        return Ok(());
    }

    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    let load: Vec<&str> = load.split_whitespace().take(3).collect();
    println!(
        "rigkit bench: {rounds} round(s) of {} samples of ~{} ms per figure; load average {}",
        o.samples,
        ms,
        load.join(" ")
    );
    println!("figures: median over rounds of each round's median sample (best sample in brackets)");
    println!("ratios: the other's median time over rigkit's, same run (>1 = rigkit faster)");
    match anchors.len() {
        0 => println!(
            "ozz: not measured in this run, no ratio printed (--ozz DIR; sh reference/ozz/build.sh builds it)"
        ),
        _ => println!(
            "ozz: each harness run after rigkit's rows in every round, on the same workloads: {}",
            anchors
                .iter()
                .map(|(b, _)| b.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
    let short = |b: &str| {
        format!(
            "vs {}",
            b.strip_prefix("ozz 0.16.0 ")
                .map(|s| format!("ozz {}", s.split(' ').next().unwrap_or(s)))
                .unwrap_or_else(|| b.to_string())
        )
    };
    let mut header = format!(
        "{:<26} {:>10} {:>24} {:>10}",
        "name", "median", "figure", "vs scalar"
    );
    for (b, _) in &anchors {
        header += &format!(" {:>14}", short(b));
    }
    println!("{header}  {:<38} result (median/best)", "target");
    for r in &rows {
        let mine = t.get(r.timed);
        let (f, best) = (
            (r.figure.per_call)(mine.median),
            (r.figure.per_call)(mine.min),
        );
        let vs_scalar = r.scalar.map_or("-".into(), |s| {
            format!("{:.2}x", ratio(t.get(s).median, mine.median))
        });
        let mut line = format!(
            "{:<26} {:>7.1} µs {:>24} {:>10}",
            r.figure.name,
            mine.median.as_secs_f64() * 1e6,
            format!("{f:.1} ({best:.1}) {}", r.figure.unit),
            vs_scalar
        );
        for (_, case) in &anchors {
            let cell = r.ozz_case.and_then(case).map_or("-".into(), |d| {
                format!(
                    "{:.2}x ({:.1})",
                    ratio(d, mine.median),
                    (r.figure.per_call)(d)
                )
            });
            line += &format!(" {cell:>14}");
        }
        let verdict = |d| match &r.pass {
            Some(p) if p(&t, d) => "pass",
            Some(_) => "FAIL",
            None => "-",
        };
        println!(
            "{line}  {:<38} {}/{}",
            r.target,
            verdict(mine.median),
            verdict(mine.min)
        );
    }
    Ok(())
}

fn rows(w: &Workloads) -> Vec<Row> {
    let n = w.skin.borrow().vertex_count() as f64;
    let mvps = move |d: Duration| n / d.as_secs_f64() / 1e6;
    let real = w.real.borrow();
    let real_n = real.as_ref().map_or(0, |r| r.vertex_count()) as f64;
    let real_mvps = move |d: Duration| real_n / d.as_secs_f64() / 1e6;
    let per_joint = |d: Duration| d.as_secs_f64() * 1e9 / JOINTS as f64;
    let micros = |d: Duration| d.as_secs_f64() * 1e6;
    let fig = |name: &str, unit: &str, f: Box<dyn Fn(Duration) -> f64>| Figure {
        name: name.into(),
        unit: unit.into(),
        per_call: f,
    };
    // The DQS and 2-thread targets compare with LBS: median with median, best with best.
    let vs_lbs = |t: &Timings, d: Duration, name: &str| {
        let (me, lbs) = (t.get(name), t.get("lbs"));
        if d == me.min {
            (d, lbs.min)
        } else {
            (d, lbs.median)
        }
    };
    let mut rows = vec![
        Row {
            figure: fig("skin LBS, 1 thread", "M vert/s", Box::new(mvps)),
            timed: "lbs",
            scalar: Some("scalar_lbs"),
            ozz_case: Some("skin_lbs"),
            target: format!(">= {} M vert/s", targets::LBS_MVPS),
            pass: Some(Box::new(move |_, d| mvps(d) >= targets::LBS_MVPS)),
        },
        Row {
            figure: fig("skin DQS, 1 thread", "M vert/s", Box::new(mvps)),
            timed: "dqs",
            scalar: Some("scalar_dqs"),
            // ozz has no DQS: the anchor is its LBS (the target: DQS >= 1.3x it).
            ozz_case: Some("skin_lbs"),
            target: format!("<= {}x LBS time", targets::DQS_OVER_LBS),
            pass: Some(Box::new(move |t, d| {
                let (d, lbs) = vs_lbs(t, d, "dqs");
                ratio(d, lbs) <= targets::DQS_OVER_LBS
            })),
        },
        Row {
            figure: fig("skin LBS, 2 threads", "M vert/s", Box::new(mvps)),
            timed: "lbs2",
            scalar: Some("scalar_lbs"),
            ozz_case: None,
            target: format!(">= {}x 1 thread", targets::TWO_THREAD_SPEEDUP),
            pass: Some(Box::new(move |t, d| {
                let (d, lbs) = vs_lbs(t, d, "lbs2");
                ratio(lbs, d) >= targets::TWO_THREAD_SPEEDUP
            })),
        },
        Row {
            figure: fig("FK, 67 joints", "ns/joint", Box::new(per_joint)),
            timed: "fk",
            scalar: Some("fk_scalar"),
            ozz_case: Some("fk"),
            target: format!("<= {} ns/joint", targets::FK_NS),
            pass: Some(Box::new(move |_, d| per_joint(d) <= targets::FK_NS)),
        },
        Row {
            figure: fig("sampling T+R+S, 67 joints", "ns/joint", Box::new(per_joint)),
            timed: "sampling",
            scalar: Some("sampling_scalar"),
            ozz_case: Some("sampling"),
            target: format!("<= {} ns/joint", targets::SAMPLING_NS),
            pass: Some(Box::new(move |_, d| per_joint(d) <= targets::SAMPLING_NS)),
        },
        Row {
            figure: fig("blend 3 layers, 67 joints", "ns/joint", Box::new(per_joint)),
            timed: "blend",
            scalar: Some("blend_scalar"),
            ozz_case: Some("blend"),
            target: format!("<= {} ns/joint", targets::BLEND_NS),
            pass: Some(Box::new(move |_, d| per_joint(d) <= targets::BLEND_NS)),
        },
        Row {
            figure: fig("frame: 3 clips, 67 joints", "µs", Box::new(micros)),
            timed: "frame",
            scalar: Some("frame_scalar"),
            ozz_case: Some("frame"),
            target: format!("<= {} µs (sample, blend, FK, palette)", targets::FRAME_US),
            pass: Some(Box::new(move |_, d| micros(d) <= targets::FRAME_US)),
        },
    ];
    if let Some(r) = real.as_ref() {
        let v = r.vertex_count();
        for (name, timed) in [("LBS", "lbs_real"), ("DQS", "dqs_real")] {
            rows.push(Row {
                figure: fig(
                    &format!("skin {name}, real, 1 thread"),
                    "M vert/s",
                    Box::new(real_mvps),
                ),
                timed,
                scalar: None,
                // ozz has no DQS: both rows beside its LBS, partitioned by influence count.
                ozz_case: Some("skin_real_lbs"),
                target: format!("{v} v; issue 24: >= 1.3x ozz native"),
                pass: None,
            });
        }
    }
    rows
}

/// A fresh folder under the system's temporary folder for this run's workload file.
pub fn tempdir() -> Result<PathBuf, rigkit::Error> {
    let dir = std::env::temp_dir().join(format!("rigkit-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| rigkit::Error::io(&dir, e))?;
    Ok(dir)
}

fn ratio(slow: Duration, fast: Duration) -> f64 {
    slow.as_secs_f64() / fast.as_secs_f64()
}

/// The real meshes' workload from the data folder every bench topic reads
/// ([`super::bench::data_dir`]), or `None` with a `SKIP:` line when the folder is absent.
fn real_meshes() -> Result<Option<RealMeshes>, rigkit::Error> {
    let dir = super::bench::data_dir();
    if !dir.is_dir() {
        eprintln!(
            "SKIP: real-mesh rows: data folder {} not found (set RIGKIT_DATA)",
            dir.display()
        );
        return Ok(None);
    }
    Ok(Some(RealMeshes::new(&dir)?))
}
