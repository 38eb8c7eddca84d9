//! `rigkit bench`: the performance tables, one per topic (`bench_core.rs`, `bench_ik.rs`, ...),
//! with their anchors timed in the same run. The workloads and scalar baselines are
//! `rigkit_bench`'s, the same as the criterion benches'.

use std::time::Duration;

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
    /// Animating 1,000 KayKit knights on the circle, a frame (sample + FK + foot IK + palette).
    Characters,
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
    /// Compressed clips on the CMU captures and KayKit_Knight: size, error, compression and
    /// sampling time, beside ACL 2.1.0 (`--acl`).
    Clip,
}

#[derive(clap::Args)]
pub struct Args {
    /// The table (default core); each topic is listed below.
    #[arg(value_enum, default_value = "core")]
    topic: Topic,
    /// Crowd sizes for `bench crowd` (default 10,000 and 100,000); for `bench characters` the
    /// number of knights (default 1,000).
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
    /// For `bench weights`: only the skinning row (CoR, LBS and DQS of 65,536 vertices in turns).
    #[arg(long)]
    skinning: bool,
    /// For `bench core`, `ik` and `clip`: ozz-animation 0.16.0's harness, or the folder holding
    /// `harness-sse2` and `harness-native` (`clips-sse2` and `clips-native` for `bench clip`;
    /// `sh reference/ozz/build.sh` prints it), run in turns with rigkit's rows on the same
    /// workloads; without it no ozz ratio is printed.
    #[arg(long)]
    ozz: Option<std::path::PathBuf>,
    /// For `bench core` and `ik`: rounds in turns with the anchors (default 5 with `--ozz`,
    /// else 1); figures are medians over the rounds. For `bench characters`: replays of the
    /// frames, with and without foot locks in turns (default 5).
    #[arg(long)]
    rounds: Option<usize>,
    /// For `bench core` and `ik`: print every row as JSON, `{"name", "median", "best", "unit",
    /// "anchor", "anchor_median", "ratio"}` (ratio > 1 = rigkit faster, null without anchor).
    #[arg(long)]
    json: bool,
    /// For `bench clip`: ACL 2.1.0's harness or its folder (`sh reference/acl/build.sh` prints
    /// it), run in turns with rigkit's rows on the same samples; without it no ratio is printed.
    #[arg(long)]
    acl: Option<std::path::PathBuf>,
}

pub fn run(args: Args) -> CmdResult {
    let core_or_ik = matches!(args.topic, Topic::Core | Topic::Ik);
    let characters = matches!(args.topic, Topic::Characters);
    let clip = matches!(args.topic, Topic::Clip);
    if !core_or_ik
        && !clip
        && (args.json || args.ozz.is_some() || (args.rounds.is_some() && !characters))
    {
        return Err(
            "command line: --json, --ozz and --rounds: only `bench core`, `ik` and `clip` take them \
             (and `characters` --rounds)"
                .into(),
        );
    }
    if !clip && args.acl.is_some() {
        return Err("command line: --acl: only `bench clip` takes it".into());
    }
    match args.topic {
        Topic::Core => core(args),
        Topic::Ik => super::bench_ik::run(
            args.samples.max(1) as u32,
            args.rounds
                .unwrap_or(if args.ozz.is_some() { 5 } else { 1 }),
            args.ozz.as_deref(),
            args.json,
        ),
        Topic::Crowd => super::bench_crowd::run(&args.agents, args.threads, args.rvo2.as_deref())
            .and_then(|()| super::bench_vision::run(&args.agents, args.threads)),
        Topic::Characters => {
            let data = data_dir();
            super::bench_characters::run(&data, &args.agents, args.rounds.unwrap_or(5))
        }
        Topic::Fbx => {
            let data = data_dir();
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
        Topic::Clip => {
            let data = data_dir();
            super::bench_clip::run(super::bench_clip::Options {
                data: &data,
                samples: args.samples,
                sample: Duration::from_millis(args.sample_ms),
                rounds: args
                    .rounds
                    .unwrap_or(if args.acl.is_some() || args.ozz.is_some() {
                        3
                    } else {
                        1
                    }),
                acl: args.acl.as_deref(),
                ozz: args.ozz.as_deref(),
                json: args.json,
            })
        }
        Topic::Weights => super::bench_weights::run(
            args.runs,
            args.skinning,
            args.python.as_deref(),
            args.blender.as_deref(),
        ),
    }
}

fn core(args: Args) -> CmdResult {
    super::bench_core::run(super::bench_core::Options {
        samples: args.samples,
        sample: Duration::from_millis(args.sample_ms),
        rounds: args
            .rounds
            .unwrap_or(if args.ozz.is_some() { 5 } else { 1 }),
        ozz: args.ozz.as_deref(),
        json: args.json,
    })
}

/// The real-data folder the bench topics read: `RIGKIT_DATA`, default `../shared/data` (from the
/// working directory, as the README's commands run from the project root).
pub fn data_dir() -> std::path::PathBuf {
    std::env::var_os("RIGKIT_DATA")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| std::path::PathBuf::from("../shared/data"))
}
