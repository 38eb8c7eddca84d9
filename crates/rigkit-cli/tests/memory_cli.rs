//! Peak memory of the `rigkit` process, as a user measures it (`/usr/bin/time`: the child's
//! maximum resident set from `wait4`), against issue 24's bars: `rigkit skin KayKit_Knight.glb`
//! at most 20 MB, and loading any shared file (`rigkit info FILE`) at most 3 × its size + 10 MB.
//! The figures are in docs/bench/memory.md.

mod support;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

fn data_dir() -> Option<PathBuf> {
    let dir = match std::env::var_os("RIGKIT_DATA") {
        Some(d) => PathBuf::from(d),
        None => PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data"),
    };
    if dir.is_dir() {
        return Some(dir);
    }
    assert!(
        std::env::var("CI").map_or(true, |v| v != "true"),
        "RIGKIT_DATA {} is missing and CI=true requires it",
        dir.display()
    );
    println!("SKIP: no data folder at {}", dir.display());
    None
}

/// Runs `rigkit args` and returns its peak resident set in bytes, or `None` where the platform
/// cannot measure it. Panics (with its stderr) if the command fails.
///
/// The peak is `wait4`'s `ru_maxrss` for the rigkit process, as GNU time (`/usr/bin/time -f
/// %M`) reports it. Not `wait4` from this process: spawned from this multi-threaded test
/// process (tens of MB while other tests run), the child starts from this process's high-water
/// mark (it is vforked out of this process's memory, and Linux keeps the larger mark across
/// exec); GNU time is a ~1 MB process that forks rigkit, so only rigkit's own memory counts.
#[cfg(target_os = "linux")]
fn peak_rss(args: &[&std::ffi::OsStr]) -> Option<u64> {
    let time = Path::new("/usr/bin/time");
    if !time.exists() {
        return None;
    }
    let id = format!("{:?}", std::thread::current().id()).replace(['(', ')'], "");
    let report = support::temp(&format!("maxrss-{id}"));
    let out = Command::new(time)
        .args(["-f", "%M", "-o"])
        .arg(&report)
        .arg(env!("CARGO_BIN_EXE_rigkit"))
        .args(args)
        .stdout(Stdio::null())
        .output()
        .expect("GNU time runs");
    assert!(
        out.status.success(),
        "rigkit {args:?} failed ({}): {}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&report).expect("GNU time's report");
    // GNU time's %M is ru_maxrss, in kilobytes on Linux.
    let kb: u64 = text.trim().lines().last()?.trim().parse().ok()?;
    Some(kb * 1024)
}

#[cfg(not(target_os = "linux"))]
fn peak_rss(_args: &[&std::ffi::OsStr]) -> Option<u64> {
    None
}

const MB: u64 = 1_000_000;

#[test]
fn skinning_the_knight_peaks_under_20_mb() {
    let Some(dir) = data_dir() else { return };
    let model = dir.join("gltf/KayKit_Knight.glb");
    let out = support::temp("knight.json");
    let args: Vec<&std::ffi::OsStr> = vec![
        "skin".as_ref(),
        model.as_os_str(),
        "--clip".as_ref(),
        "0".as_ref(),
        "--time".as_ref(),
        "0.5".as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
    ];
    let Some(peak) = peak_rss(&args) else {
        println!("SKIP: no /usr/bin/time (GNU time) to report the peak resident set");
        return;
    };
    println!(
        "rigkit skin KayKit_Knight.glb: peak RSS {:.1} MB",
        peak as f64 / 1e6
    );
    assert!(peak <= 20 * MB, "peak RSS {peak} B is over 20 MB");
}

fn files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for sub in ["gltf", "bvh", "collada", "fbx"] {
        let Ok(entries) = std::fs::read_dir(dir.join(sub)) else {
            continue;
        };
        for e in entries.flatten() {
            let p = e.path();
            let ext = p.extension().and_then(|e| e.to_str()).unwrap_or("");
            if ["glb", "gltf", "bvh", "dae", "fbx"].contains(&ext.to_ascii_lowercase().as_str()) {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

#[test]
fn loading_any_shared_file_peaks_under_three_times_its_size_plus_10_mb() {
    let Some(dir) = data_dir() else { return };
    let files = files(&dir);
    assert!(
        files.len() >= 20,
        "expected the shared files, found {}",
        files.len()
    );
    let mut over = Vec::new();
    for f in &files {
        let size = std::fs::metadata(f).unwrap().len();
        let Some(peak) = peak_rss(&["info".as_ref(), f.as_os_str()]) else {
            println!("SKIP: no /usr/bin/time (GNU time) to report the peak resident set");
            return;
        };
        let bar = 3 * size + 10 * MB;
        println!(
            "{}: {size} B, bar {bar} B, peak RSS {peak} B ({:.2} of the bar)",
            f.file_name().unwrap().to_string_lossy(),
            peak as f64 / bar as f64
        );
        if peak > bar {
            over.push(format!("{}: {peak} > {bar}", f.display()));
        }
    }
    assert!(over.is_empty(), "over the bar: {over:?}");
}
