//! `rigkit bench motion`: motion-matching search on the mirrored CMU database (box search,
//! Rust brute force, and numpy brute force run by `reference/motion/numpy_brute.py` in turns
//! with it), and the box search on a synthetic 1,000,000-frame database.

use std::path::{Path, PathBuf};
use std::time::Instant;

use rigkit::motion::search::{brute_force, BoxIndex};
use rigkit::motion::{FeatureSet, Features};
use rigkit::rng::Rng;
use rigkit::Error;

use super::CmdResult;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Queries like a controller's: one frame's pose part, another's trajectory part, plus noise.
fn queries(f: &Features, count: usize, seed: u64) -> Vec<f32> {
    let mut rng = Rng(seed);
    let mut q = Vec::with_capacity(count * f.dims);
    let frames = f.frames() as u64;
    for _ in 0..count {
        let a = (rng.next_u64() % frames) as usize;
        let b = (rng.next_u64() % frames) as usize;
        for k in 0..f.dims {
            let src = if k < 15 { a } else { b };
            q.push(f.row(src)[k] + 0.1 * rng.symmetric());
        }
    }
    q
}

/// Per-query times (µs) of `search` over all queries, and the frames found.
fn time_each(f: &Features, q: &[f32], search: &dyn Fn(&[f32]) -> usize) -> (Vec<f64>, Vec<usize>) {
    let mut times = Vec::with_capacity(q.len() / f.dims);
    let mut found = Vec::with_capacity(q.len() / f.dims);
    for x in q.chunks_exact(f.dims) {
        let t = Instant::now();
        let best = search(x);
        times.push(t.elapsed().as_secs_f64() * 1e6);
        found.push(best);
    }
    (times, found)
}

pub fn run(clips: Option<&Path>, python: &str) -> CmdResult {
    let dir = match clips {
        Some(d) => d.to_path_buf(),
        None => super::bench::data_dir().join("bvh"),
    };
    let mut paths: Vec<PathBuf> = std::fs::read_dir(&dir)
        .map_err(|e| Error::io(&dir, e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "bvh"))
        .collect();
    paths.sort();
    if paths.is_empty() {
        return Err(Error::format(dir.display().to_string(), "folder", "no .bvh clips").into());
    }
    let t = Instant::now();
    let db = super::motion::build_database(&paths, Some(0.056444), &[], true, 60.0)?;
    let build = t.elapsed().as_secs_f64();
    let f = Features::new(&db, FeatureSet::holden(&db), 20)?;
    let ix = BoxIndex::new(&f);
    // The queries of the scripted runs (reference/motion/inputs), as the controller made them.
    let inputs = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../reference/motion/inputs");
    let matcher = rigkit::motion::Matcher {
        db: &db,
        features: &f,
        index: &ix,
    };
    let mut q = Vec::new();
    let mut playing: Vec<Option<usize>> = Vec::new();
    for name in [
        "straight",
        "turns_90",
        "figure_eight",
        "zigzag",
        "stop_and_go",
        "speed_ramp",
    ] {
        let p = inputs.join(format!("{name}.json"));
        let text = std::fs::read_to_string(&p).map_err(|e| Error::io(&p, e))?;
        let input = rigkit::motion::Input::from_json(&text, &p.display().to_string())?;
        let settings = rigkit::motion::ControllerSettings {
            verify: false,
            ..Default::default()
        };
        let run = matcher.run(&input, 60.0, &settings)?;
        q.extend_from_slice(&run.queries);
        playing.extend_from_slice(&run.query_frames);
    }
    println!(
        "queries: the {} searches of the six scripted 60 s runs (no frame to beat: the search alone)",
        q.len() / f.dims
    );
    println!(
        "motion database: {} clips mirrored, {} frames at 60 Hz, {} candidates, 27-D; load + build {:.3} s (target <= 2 s)",
        paths.len(),
        db.frames(),
        f.spans.iter().map(|s| s.1 - s.0).sum::<usize>(),
        build
    );
    // numpy's input: the candidate rows, and the queries.
    let cand: Vec<usize> = f.spans.iter().flat_map(|&(s, e)| s..e).collect();
    let tmp = std::env::temp_dir().join(format!("rigkit-bench-motion-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).map_err(|e| Error::io(&tmp, e))?;
    let fpath = tmp.join("features.f32");
    let qpath = tmp.join("queries.f32");
    let bytes =
        |v: &mut dyn Iterator<Item = f32>| v.flat_map(f32::to_le_bytes).collect::<Vec<u8>>();
    std::fs::write(
        &fpath,
        bytes(&mut cand.iter().flat_map(|&i| f.row(i).iter().copied())),
    )
    .map_err(|e| Error::io(&fpath, e))?;
    std::fs::write(&qpath, bytes(&mut q.iter().copied())).map_err(|e| Error::io(&qpath, e))?;
    let script =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../reference/motion/numpy_brute.py");
    let boxed = |x: &[f32]| {
        ix.search(&f, x, None)
            .ok()
            .flatten()
            .map_or(usize::MAX, |m| m.frame)
    };
    let brute = |x: &[f32]| {
        brute_force(&f, x, None)
            .ok()
            .flatten()
            .map_or(usize::MAX, |m| m.frame)
    };
    let (mut box_med, mut box_mean, mut brute_med, mut numpy_med) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut ctl_med = Vec::new();
    let mut ctl_agree = true;
    let mut agree = true;
    for _round in 0..3 {
        let (tb, fb) = time_each(&f, &q, &boxed);
        box_mean.push(tb.iter().sum::<f64>() / tb.len() as f64);
        box_med.push(median(tb));
        // As the controller calls it: the frame playing is the cost to beat.
        let mut times = Vec::with_capacity(playing.len());
        for (x, p) in q.chunks_exact(f.dims).zip(&playing) {
            let t = Instant::now();
            let initial = p.map(|fr| rigkit::motion::Match {
                frame: fr,
                cost: rigkit::motion::search::cost(f.row(fr), x),
            });
            let a = ix.search(&f, x, initial).ok().flatten();
            times.push(t.elapsed().as_secs_f64() * 1e6);
            if _round == 0 {
                ctl_agree &= a == brute_force(&f, x, initial).ok().flatten();
            }
        }
        ctl_med.push(median(times));
        let (tr, fr) = time_each(&f, &q, &brute);
        brute_med.push(median(tr));
        agree &= fb == fr;
        let out = std::process::Command::new(python)
            .arg(&script)
            .arg(&fpath)
            .arg(&qpath)
            .arg(f.dims.to_string())
            .arg("1")
            .output()
            .map_err(|e| Error::io(python, e))?;
        if !out.status.success() {
            return Err(Error::invalid(
                "numpy anchor",
                format!(
                    "{python} {} failed: {}",
                    script.display(),
                    String::from_utf8_lossy(&out.stderr).trim()
                ),
            )
            .into());
        }
        let v: serde_json::Value = serde_json::from_slice(&out.stdout)?;
        numpy_med.push(v["median_us"].as_f64().unwrap_or(f64::NAN));
        let np: Vec<usize> = v["best"]
            .as_array()
            .into_iter()
            .flatten()
            .filter_map(|x| x.as_u64())
            .map(|i| cand[i as usize])
            .collect();
        // numpy may break exact ties or round differently: count frames that differ.
        let differ = np.iter().zip(&fb).filter(|(a, b)| a != b).count();
        if differ > 0 {
            println!("  note: numpy's best frame differs on {differ} of {} queries (float summation order)", fb.len());
        }
    }
    let _ = std::fs::remove_dir_all(&tmp);
    let (b, bm, r, n) = (
        median(box_med),
        median(box_mean),
        median(brute_med),
        median(numpy_med),
    );
    println!(
        "{:<44} {:>12} {:>12} {:>10}",
        "search, one thread, per query", "median µs", "vs numpy", "target"
    );
    println!(
        "{:<44} {:>12.2} {:>11.1}× {:>10}",
        "box search (64/16-frame AABBs, early-out)",
        b,
        n / b,
        "<= 10 µs, >= 20×"
    );
    println!(
        "{:<44} {:>12.2} {:>11.1}× {:>10}",
        "  (mean per query)",
        bm,
        n / bm,
        ""
    );
    let c = median(ctl_med);
    println!(
        "{:<44} {:>12.2} {:>11.1}× {:>10}",
        "box search, frame playing as the bound",
        c,
        n / c,
        ""
    );
    println!(
        "{:<44} {:>12.2} {:>11.1}× {:>10}",
        "brute force, Rust",
        r,
        n / r,
        ""
    );
    println!(
        "{:<44} {:>12.2} {:>11.1}× {:>10}",
        "brute force, numpy (same run, in turns)", n, 1.0, "anchor"
    );
    println!(
        "box search = Rust brute force on all {} queries: {} (with the bound: {})",
        q.len() / f.dims,
        if agree { "yes" } else { "NO" },
        if ctl_agree { "yes" } else { "NO" }
    );

    // Synthetic 1,000,000 frames: smooth random walks in ranges of 1,000 frames.
    let frames = 1_000_000;
    let dims = 27;
    let mut rng = Rng(11);
    let mut data = vec![0.0f32; frames * dims];
    let mut x = vec![0.0f32; dims];
    let mut v = vec![0.0f32; dims];
    for i in 0..frames {
        if i % 1000 == 0 {
            for k in 0..dims {
                x[k] = rng.symmetric() * 2.0;
                v[k] = 0.0;
            }
        }
        for k in 0..dims {
            v[k] = 0.95 * v[k] + 0.01 * rng.symmetric();
            x[k] = (x[k] + v[k]).clamp(-3.0, 3.0);
            data[i * dims + k] = x[k];
        }
    }
    let synth = Features {
        set: f.set.clone(),
        dims,
        data,
        mean: vec![0.0; dims],
        scale: vec![1.0; dims],
        spans: (0..frames / 1000)
            .map(|r| (r * 1000, r * 1000 + 980))
            .collect(),
    };
    let t = Instant::now();
    let six = BoxIndex::new(&synth);
    let boxes = t.elapsed().as_secs_f64();
    let sq = queries(&synth, 200, 3);
    let _ = queries(&f, 0, 0);
    let (tb, fb) = time_each(&synth, &sq, &|x| {
        six.search(&synth, x, None)
            .ok()
            .flatten()
            .map_or(usize::MAX, |m| m.frame)
    });
    let (tr, fr) = time_each(&synth, &sq[..20 * dims], &|x| {
        brute_force(&synth, x, None)
            .ok()
            .flatten()
            .map_or(usize::MAX, |m| m.frame)
    });
    println!(
        "synthetic 1,000,000 frames: box search median {:.1} µs/query (target <= 1,000), Rust brute force {:.0} µs; boxes built in {:.2} s; same frames: {}",
        median(tb),
        median(tr),
        boxes,
        if fb[..20] == fr[..] { "yes" } else { "NO" }
    );
    Ok(())
}
