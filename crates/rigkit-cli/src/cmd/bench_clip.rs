//! `rigkit bench clip`: compressed clips on every CMU capture of the data folder and
//! KayKit_Knight's clips: memory against 10 `f32` per joint per sample, the largest error
//! (ACL's metric: 3 points 3 cm from each joint, object space), compression time and whole-pose
//! sampling time; with `--acl`, ACL 2.1.0's harness compresses and decompresses the same
//! samples in every round and each row prints the ratio (> 1 = rigkit better: smaller, more
//! accurate or faster). Without `--acl` no ratio is printed.
//!
//! With `--ozz`, ozz-animation 0.16.0's clip harness (`reference/ozz/clips.cc`) optimises the
//! same samples with its `AnimationOptimizer` at its default tolerance (1 mm at 10 cm) and
//! samples them; rigkit compresses them at that bound ([`acl::OZZ_OPTIONS`]) and both are
//! measured by the same shell metric at 10 cm, in every round.

use std::collections::BTreeMap;
use std::path::Path;
use std::time::{Duration, Instant};

use rigkit::anim::CompressedClip;
use rigkit_bench::acl::{self, ClipCase, HarnessRun, OPTIONS, OZZ_OPTIONS};
use rigkit_bench::time_calls;

use super::bench_rows::{median, print_json, JsonRow};
use super::CmdResult;

/// What `rigkit bench clip` takes.
pub struct Options<'a> {
    /// The data folder.
    pub data: &'a Path,
    /// Samples of whole-pose sampling per clip per round.
    pub samples: usize,
    /// Length of one sample.
    pub sample: Duration,
    /// Rounds in turns with ACL.
    pub rounds: usize,
    /// ACL's harness (file or folder).
    pub acl: Option<&'a Path>,
    /// ozz's clip harness (file, or the folder holding `clips-sse2` / `clips-native`).
    pub ozz: Option<&'a Path>,
    /// Rows as JSON.
    pub json: bool,
}

/// One round of rigkit: per clip, compression time and whole-pose sampling time.
struct Round {
    compress: Vec<Duration>,
    sample: Vec<Duration>,
    /// The same at ozz's tolerance (empty without `--ozz`).
    ozz_compress: Vec<Duration>,
    ozz_sample: Vec<Duration>,
}

/// Forward playback at 60 Hz through the clip, wrapping: one whole pose per call.
fn sampling_time(
    case: &ClipCase,
    c: &CompressedClip,
    samples: usize,
    sample: Duration,
) -> Duration {
    let mut pose = case.skeleton.rest_pose().to_vec();
    let mut t = c.start();
    let mut f = || {
        let _ = c.sample(t, &mut pose);
        t += 1.0 / 60.0;
        if t > c.end() {
            t = c.start();
        }
    };
    time_calls(samples, sample, &mut [&mut f])[0].median
}

fn raw_bytes(case: &ClipCase, c: &CompressedClip) -> usize {
    c.sample_count() * case.skeleton.len() * 40
}

/// Runs the table.
pub fn run(o: Options) -> CmdResult {
    let harness = o.acl.map(acl::harness).transpose()?;
    let ozz_harnesses = o
        .ozz
        .map(acl::ozz_clip_harnesses)
        .transpose()?
        .unwrap_or_default();
    let cases = acl::clip_cases(o.data)?;
    let mut compressed: Vec<CompressedClip> = Vec::with_capacity(cases.len());
    for case in &cases {
        compressed.push(CompressedClip::new(&case.clip, &case.skeleton, OPTIONS)?);
    }
    let mut errors = Vec::with_capacity(cases.len());
    for (case, c) in cases.iter().zip(&compressed) {
        errors.push(acl::shell_error(case, c, OPTIONS.shell_distance)?);
    }
    // At ozz's tolerance, when ozz is compared.
    let mut ozz_compressed: Vec<CompressedClip> = Vec::new();
    let mut ozz_errors = Vec::new();
    if !ozz_harnesses.is_empty() {
        for case in &cases {
            let c = CompressedClip::new(&case.clip, &case.skeleton, OZZ_OPTIONS)?;
            ozz_errors.push(acl::shell_error(case, &c, OZZ_OPTIONS.shell_distance)?);
            ozz_compressed.push(c);
        }
    }
    let dir = super::bench_core::tempdir()?;
    let file = dir.join("clips.bin");
    let pairs: Vec<(ClipCase, CompressedClip)> =
        cases.into_iter().zip(compressed.iter().cloned()).collect();
    if harness.is_some() || !ozz_harnesses.is_empty() {
        // The clips resampled on rigkit's sample grid: both sides compress the same samples.
        acl::write_workloads(&file, &pairs)?;
    }
    let rounds = o.rounds.max(1);
    let mut ours: Vec<Round> = Vec::with_capacity(rounds);
    let mut theirs: Vec<HarnessRun> = Vec::new();
    // Per ozz harness, its runs.
    let mut ozz_runs: Vec<Vec<HarnessRun>> = vec![Vec::new(); ozz_harnesses.len()];
    for _ in 0..rounds {
        let mut round = Round {
            compress: vec![],
            sample: vec![],
            ozz_compress: vec![],
            ozz_sample: vec![],
        };
        for (case, c) in &pairs {
            let start = Instant::now();
            let again = CompressedClip::new(&case.clip, &case.skeleton, OPTIONS)?;
            round.compress.push(start.elapsed());
            std::hint::black_box(&again);
            round
                .sample
                .push(sampling_time(case, c, o.samples, o.sample));
        }
        for ((case, _), c) in pairs.iter().zip(&ozz_compressed) {
            let start = Instant::now();
            let again = CompressedClip::new(&case.clip, &case.skeleton, OZZ_OPTIONS)?;
            round.ozz_compress.push(start.elapsed());
            std::hint::black_box(&again);
            round
                .ozz_sample
                .push(sampling_time(case, c, o.samples, o.sample));
        }
        ours.push(round);
        for (h, runs) in ozz_harnesses.iter().zip(&mut ozz_runs) {
            runs.push(acl::run_ozz_clips(
                h,
                &file,
                o.samples,
                o.sample.as_millis() as u64,
                OZZ_OPTIONS,
                pairs.len(),
            )?);
        }
        if let Some(h) = &harness {
            theirs.push(acl::run_harness(
                h,
                &file,
                1,
                o.samples,
                o.sample.as_millis() as u64,
                pairs.len(),
            )?);
        }
    }
    let _ = std::fs::remove_dir_all(&dir);

    // Per clip: the median over rounds.
    let over = |f: &dyn Fn(usize, usize) -> Duration, rounds: usize, k: usize| -> Duration {
        median(&(0..rounds).map(|r| f(r, k)).collect::<Vec<_>>()).unwrap_or_default()
    };
    let n = pairs.len();
    let our_compress: Vec<Duration> = (0..n)
        .map(|k| over(&|r, k| ours[r].compress[k], rounds, k))
        .collect();
    let our_sample: Vec<Duration> = (0..n)
        .map(|k| over(&|r, k| ours[r].sample[k], rounds, k))
        .collect();
    let acl_compress: Vec<Duration> = (0..n)
        .map(|k| over(&|r, k| theirs[r].clips[k].compress, theirs.len(), k))
        .take(if theirs.is_empty() { 0 } else { n })
        .collect();
    let acl_sample: Vec<Duration> = (0..n)
        .map(|k| {
            over(
                &|r, k| theirs[r].clips[k].decompress.median,
                theirs.len(),
                k,
            )
        })
        .take(if theirs.is_empty() { 0 } else { n })
        .collect();
    let acl_clips = theirs.first().map(|r| r.clips.clone());
    let anchor = theirs.first().map(|r| r.build.clone());

    let raw: usize = pairs.iter().map(|(a, c)| raw_bytes(a, c)).sum();
    let ours_bytes: usize = compressed.iter().map(CompressedClip::byte_size).sum();
    let keys: usize = pairs
        .iter()
        .map(|(a, c)| a.skeleton.len() * c.sample_count())
        .sum();
    let worst = errors.iter().copied().fold(0.0f32, f32::max);
    let sum = |v: &[Duration]| v.iter().sum::<Duration>();
    let mut rows = vec![];
    let row =
        |name: &str, ours: f64, unit: &str, theirs: Option<f64>, better_when_less: bool| JsonRow {
            name: name.into(),
            median: ours,
            best: ours,
            unit: unit.into(),
            anchor: theirs.and(anchor.clone()),
            anchor_median: theirs,
            ratio: theirs.map(|t| if better_when_less { t / ours } else { ours / t }),
        };
    let acl_bytes = acl_clips
        .as_ref()
        .map(|c| c.iter().map(|x| x.bytes).sum::<usize>());
    rows.push(row(
        "compressed size, all clips",
        ours_bytes as f64,
        "bytes",
        acl_bytes.map(|b| b as f64),
        true,
    ));
    rows.push(row(
        "compression ratio vs 10 f32 per joint per sample",
        raw as f64 / ours_bytes as f64,
        ":1",
        acl_bytes.map(|b| raw as f64 / b as f64),
        false,
    ));
    rows.push(row(
        "bytes per joint per sample",
        ours_bytes as f64 / keys as f64,
        "bytes",
        acl_bytes.map(|b| b as f64 / keys as f64),
        true,
    ));
    let acl_worst = acl_clips
        .as_ref()
        .map(|c| c.iter().map(|x| x.error).fold(0.0f32, f32::max));
    rows.push(row(
        "max error (3 cm shell, object space)",
        worst as f64 * 100.0,
        "cm",
        acl_worst.map(|e| e as f64 * 100.0),
        true,
    ));
    let mb = raw as f64 / 1e6;
    let oc = sum(&our_compress).as_secs_f64();
    rows.push(row(
        "compression, all clips",
        mb / oc,
        "MB/s (raw)",
        (!acl_compress.is_empty()).then(|| mb / sum(&acl_compress).as_secs_f64()),
        false,
    ));
    let per_pose = |v: &[Duration]| sum(v).as_secs_f64() * 1e6 / n as f64;
    rows.push(row(
        "sample a whole pose (mean over clips)",
        per_pose(&our_sample),
        "µs/pose",
        (!acl_sample.is_empty()).then(|| per_pose(&acl_sample)),
        true,
    ));
    let joints: usize = pairs.iter().map(|(a, _)| a.skeleton.len()).sum();
    let per_joint = |v: &[Duration]| sum(v).as_secs_f64() * 1e9 / joints as f64;
    rows.push(row(
        "sample a whole pose, per joint",
        per_joint(&our_sample),
        "ns/joint",
        (!acl_sample.is_empty()).then(|| per_joint(&acl_sample)),
        true,
    ));

    // At ozz's tolerance, beside each ozz build.
    let mut ozz_rows: Vec<JsonRow> = vec![];
    let ozz_bytes_ours: usize = ozz_compressed.iter().map(CompressedClip::byte_size).sum();
    let ozz_worst = ozz_errors.iter().copied().fold(0.0f32, f32::max);
    let our_ozz_compress: Vec<Duration> = (0..ozz_compressed.len())
        .map(|k| over(&|r, k| ours[r].ozz_compress[k], rounds, k))
        .collect();
    let our_ozz_sample: Vec<Duration> = (0..ozz_compressed.len())
        .map(|k| over(&|r, k| ours[r].ozz_sample[k], rounds, k))
        .collect();
    for (b, runs) in ozz_runs.iter().enumerate() {
        let build = runs[0].build.clone();
        let row =
            |name: &str, ours: f64, unit: &str, theirs: f64, better_when_less: bool| JsonRow {
                name: format!("ozz tolerance: {name}"),
                median: ours,
                best: ours,
                unit: unit.into(),
                anchor: Some(build.clone()),
                anchor_median: Some(theirs),
                ratio: Some(if better_when_less {
                    theirs / ours
                } else {
                    ours / theirs
                }),
            };
        let their_sample: Vec<Duration> = (0..n)
            .map(|k| over(&|r, k| runs[r].clips[k].decompress.median, runs.len(), k))
            .collect();
        let their_build: Vec<Duration> = (0..n)
            .map(|k| over(&|r, k| runs[r].clips[k].compress, runs.len(), k))
            .collect();
        if b == 0 {
            let bytes: usize = runs[0].clips.iter().map(|x| x.bytes).sum();
            ozz_rows.push(row(
                "size, all clips",
                ozz_bytes_ours as f64,
                "bytes",
                bytes as f64,
                true,
            ));
            ozz_rows.push(row(
                "bytes per joint per sample",
                ozz_bytes_ours as f64 / keys as f64,
                "bytes",
                bytes as f64 / keys as f64,
                true,
            ));
            let worst_theirs = runs[0].clips.iter().map(|x| x.error).fold(0.0f32, f32::max);
            ozz_rows.push(row(
                "max error (10 cm shell, object space)",
                ozz_worst as f64 * 100.0,
                "cm",
                worst_theirs as f64 * 100.0,
                true,
            ));
            ozz_rows.push(row(
                "compression (ozz: optimise + build), all clips",
                mb / sum(&our_ozz_compress).as_secs_f64(),
                "MB/s (raw)",
                mb / sum(&their_build).as_secs_f64(),
                false,
            ));
        }
        ozz_rows.push(row(
            "sample a whole pose (mean over clips)",
            per_pose(&our_ozz_sample),
            "µs/pose",
            per_pose(&their_sample),
            true,
        ));
        ozz_rows.push(row(
            "sample a whole pose, per joint",
            per_joint(&our_ozz_sample),
            "ns/joint",
            per_joint(&their_sample),
            true,
        ));
    }
    if o.json {
        let mut all = rows.clone();
        all.extend(ozz_rows.iter().cloned());
        print_json(&all)?;
        return Ok(());
    }

    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    let load: Vec<&str> = load.split_whitespace().take(3).collect();
    println!(
        "rigkit bench clip: {n} clips ({} joint-samples), {rounds} round(s); sampling: {} samples of ~{} ms per clip; load average {}",
        keys,
        o.samples,
        o.sample.as_millis(),
        load.join(" ")
    );
    println!(
        "bound {} cm at {} cm (ACL's defaults); figures: per clip the median over rounds",
        OPTIONS.precision * 100.0,
        OPTIONS.shell_distance * 100.0
    );
    match &anchor {
        Some(a) => println!(
            "{a}: default settings, run after rigkit's rows in every round on the same samples; ratio > 1 = rigkit better"
        ),
        None => println!(
            "SKIP: ACL not run, no ACL ratio (--acl DIR; sh reference/acl/build.sh builds it)"
        ),
    }
    if ozz_runs.is_empty() {
        println!("SKIP: ozz not run, no ozz rows (--ozz DIR; sh reference/ozz/build.sh builds it)");
    }
    println!();
    println!(
        "{:<50} {:>14} {:>14} {:>8}",
        "row",
        "rigkit",
        anchor.as_deref().unwrap_or(""),
        if anchor.is_some() { "ratio" } else { "" }
    );
    for r in &rows {
        let a = r.anchor_median.map_or(String::new(), |x| format!("{x:.4}"));
        let q = r.ratio.map_or(String::new(), |x| format!("{x:.2}"));
        println!(
            "{:<50} {:>14} {:>14} {:>8}  {}",
            r.name,
            format!("{:.4}", r.median),
            a,
            q,
            r.unit
        );
    }
    // Per file.
    println!();
    println!(
        "{:<40} {:>5} {:>12} {:>12} {:>12} {:>10} {:>10}",
        "file", "clips", "raw bytes", "rigkit", "acl", "err cm", "acl err"
    );
    let mut files: BTreeMap<&str, (usize, usize, usize, usize, f32, f32)> = BTreeMap::new();
    for (k, (case, c)) in pairs.iter().enumerate() {
        let e = files.entry(case.file.as_str()).or_default();
        e.0 += 1;
        e.1 += raw_bytes(case, c);
        e.2 += c.byte_size();
        if let Some(a) = &acl_clips {
            e.3 += a[k].bytes;
            e.5 = e.5.max(a[k].error);
        }
        e.4 = e.4.max(errors[k]);
    }
    for (f, (clips, raw, ours, theirs, err, aerr)) in files {
        println!(
            "{:<40} {:>5} {:>12} {:>12} {:>12} {:>10.5} {:>10.5}",
            f,
            clips,
            raw,
            ours,
            theirs,
            err * 100.0,
            aerr * 100.0
        );
    }
    if ozz_runs.is_empty() {
        return Ok(());
    }
    println!();
    println!(
        "at ozz's default tolerance ({} cm at {} cm; ozz: AnimationOptimizer defaults, run after rigkit's rows in every round on the same samples)",
        OZZ_OPTIONS.precision * 100.0,
        OZZ_OPTIONS.shell_distance * 100.0
    );
    println!(
        "{:<60} {:>14} {:>14} {:>8}",
        "row", "rigkit", "ozz", "ratio"
    );
    for r in &ozz_rows {
        println!(
            "{:<60} {:>14} {:>14} {:>8}  {} ({})",
            r.name,
            format!("{:.4}", r.median),
            r.anchor_median.map_or(String::new(), |x| format!("{x:.4}")),
            r.ratio.map_or(String::new(), |x| format!("{x:.2}")),
            r.unit,
            r.anchor.as_deref().unwrap_or("")
        );
    }
    println!();
    println!(
        "{:<40} {:>5} {:>12} {:>12} {:>10} {:>10} {:>10}",
        "file", "clips", "rigkit", "ozz", "rigkit/ozz", "err cm", "ozz err"
    );
    let first = &ozz_runs[0][0];
    let mut files: BTreeMap<&str, (usize, usize, usize, f32, f32)> = BTreeMap::new();
    for (k, (case, _)) in pairs.iter().enumerate() {
        let e = files.entry(case.file.as_str()).or_default();
        e.0 += 1;
        e.1 += ozz_compressed[k].byte_size();
        e.2 += first.clips[k].bytes;
        e.3 = e.3.max(ozz_errors[k]);
        e.4 = e.4.max(first.clips[k].error);
    }
    for (f, (clips, ours, theirs, err, oerr)) in files {
        println!(
            "{:<40} {:>5} {:>12} {:>12} {:>10.2} {:>10.5} {:>10.5}",
            f,
            clips,
            ours,
            theirs,
            ours as f64 / theirs as f64,
            err * 100.0,
            oerr * 100.0
        );
    }
    Ok(())
}
