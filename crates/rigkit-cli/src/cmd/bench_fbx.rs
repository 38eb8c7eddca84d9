//! `rigkit bench fbx`: loading the 11-stack Quaternius humanoid (1.98 MB binary FBX) against the
//! issue's targets (at most 30 ms, at least 10x faster than Blender's importer), with Blender's
//! importer timed in the same run when its Python is given (`--blender /tmp/bpy/bin/python`).

use std::path::Path;
use std::time::{Duration, Instant};

use super::CmdResult;

const FILE: &str = "fbx/quaternius_male_casual_11stacks_fbx7400_binary.fbx";

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v[v.len() / 2]
}

/// Median of `samples` loads (each a whole `fbx::import`: read, parse, convert, bake 11 stacks).
fn time_rigkit(path: &Path, samples: usize) -> Result<Duration, rigkit::Error> {
    let options = rigkit::io::fbx::FbxOptions::default();
    let mut times = Vec::with_capacity(samples);
    for _ in 0..samples.max(1) {
        let t = Instant::now();
        let i = rigkit::io::fbx::import(path, &options)?;
        times.push(t.elapsed());
        std::hint::black_box(&i);
    }
    Ok(median(times))
}

/// Blender's importer on the same file, as `reference/blender/fbx_timing.py` prints it.
fn time_blender(
    python: &Path,
    path: &Path,
    samples: usize,
) -> Result<Duration, Box<dyn std::error::Error>> {
    let script =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../reference/blender/fbx_timing.py");
    let out = std::process::Command::new(python)
        .arg(&script)
        .arg(path)
        .arg(samples.to_string())
        .output()?;
    let text = String::from_utf8_lossy(&out.stdout);
    let secs: f64 = text
        .lines()
        .find_map(|l| l.strip_prefix("median_seconds "))
        .ok_or_else(|| format!("{}: printed no median_seconds line", script.display()))?
        .trim()
        .parse()?;
    Ok(Duration::from_secs_f64(secs))
}

pub fn run(data: &Path, blender: Option<&Path>, samples: usize) -> CmdResult {
    let path = data.join(FILE);
    let size = std::fs::metadata(&path)
        .map_err(|e| rigkit::Error::io(&path, e))?
        .len();
    let samples = samples.clamp(1, 51);
    // Turns: rigkit, Blender, rigkit; the rigkit figure is the median of both turns' medians.
    let a = time_rigkit(&path, samples)?;
    let b = blender.map(|p| time_blender(p, &path, 5)).transpose()?;
    let c = time_rigkit(&path, samples)?;
    let ours = (a + c) / 2;
    println!("file: {} ({size} bytes)", path.display());
    println!(
        "rigkit fbx::import: {:.2} ms (turns {:.2} / {:.2} ms); target <= 30 ms: {}",
        ours.as_secs_f64() * 1e3,
        a.as_secs_f64() * 1e3,
        c.as_secs_f64() * 1e3,
        if ours <= Duration::from_millis(30) {
            "pass"
        } else {
            "FAIL"
        }
    );
    match b {
        Some(b) => {
            let ratio = b.as_secs_f64() / ours.as_secs_f64();
            println!(
                "Blender 5.0 import_scene.fbx: {:.1} ms (median of 5); rigkit is {ratio:.1}x faster; target >= 10x: {}",
                b.as_secs_f64() * 1e3,
                if ratio >= 10.0 { "pass" } else { "FAIL" }
            );
        }
        None => println!("SKIP: Blender not timed (give --blender PATH_TO_BPY_PYTHON)"),
    }
    Ok(())
}
