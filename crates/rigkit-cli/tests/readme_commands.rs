//! Runs every shell command of README.md's ```sh blocks (`rigkit ...` lines and the `echo`s that
//! make their inputs) with the built binary, in a scratch folder where the README's file names
//! stand for files of the real data folder (table below). A command fails the test when it exits
//! non-zero or when an output it names (`--out`, `--plot`, `--picture`, ..., `> FILE`, convert's
//! second file, a comment's "(+ FILE)") is not written. Not run, each with a `SKIP:` line: the
//! build and install lines (make, cargo, pip), `rigkit bench` (timings belong under the timing
//! lock, not in a test) and `rigkit view` (a server; `view_cli.rs` tests it). The ```python
//! blocks are the Python package's test.

#[path = "../../rigkit/tests/common/mod.rs"]
mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

/// README name → file under RIGKIT_DATA.
const FILES: [(&str, &str); 8] = [
    ("CesiumMan.glb", "gltf/CesiumMan.glb"),
    ("walk.bvh", "bvh/cmu_16_15_walk.bvh"),
    ("run.bvh", "bvh/cmu_09_01_run.bvh"),
    ("turn.bvh", "bvh/cmu_16_19_walk_90deg_right_turn.bvh"),
    ("jump.bvh", "bvh/cmu_01_01_jumps_turn_around.bvh"),
    ("walk.dae", "collada/gz_walk_human.dae"),
    (
        "Male.fbx",
        "fbx/quaternius_male_casual_11stacks_fbx7400_binary.fbx",
    ),
    ("knight.glb", "gltf/KayKit_Knight.glb"),
];

/// Options whose value is a file or folder the command writes.
const OUTPUT_FLAGS: [&str; 7] = [
    "--out",
    "--strip",
    "--plot",
    "--filmstrip",
    "--picture",
    "--pictures",
    "--mjcf",
];

/// The shell lines of the README's ```sh blocks, comments kept (the "(+ FILE)" notes).
fn sh_lines(readme: &str) -> Vec<String> {
    let mut lines = Vec::new();
    let mut inside = false;
    for l in readme.lines() {
        let t = l.trim();
        if t.starts_with("```") {
            inside = !inside && t == "```sh";
            continue;
        }
        if inside && !t.is_empty() && !t.starts_with('#') {
            lines.push(t.to_string());
        }
    }
    lines
}

/// The command without its trailing `# comment` (the README's commands hold no `#` otherwise).
fn command_part(line: &str) -> (&str, &str) {
    match line.find(" #") {
        Some(i) => (line[..i].trim(), line[i + 2..].trim()),
        None => (line, ""),
    }
}

/// Outputs a line promises.
fn promised_outputs(command: &str, comment: &str) -> Vec<String> {
    let words: Vec<&str> = command.split_whitespace().collect();
    let mut out = Vec::new();
    for (i, w) in words.iter().enumerate() {
        if OUTPUT_FLAGS.contains(w) {
            if let Some(v) = words.get(i + 1) {
                out.push(v.to_string());
            }
        }
        if *w == ">" {
            if let Some(v) = words.get(i + 1) {
                out.push(v.to_string());
            }
        }
    }
    if words.get(1) == Some(&"convert") {
        if let Some(v) = words.iter().skip(2).filter(|w| !w.starts_with('-')).nth(1) {
            out.push(v.to_string());
        }
    }
    if let Some(rest) = comment.split("(+ ").nth(1) {
        if let Some(name) = rest.split(')').next() {
            out.push(name.trim().to_string());
        }
    }
    out
}

fn written(dir: &Path, name: &str) -> bool {
    let p = dir.join(name);
    match std::fs::metadata(&p) {
        Ok(m) if m.is_dir() => std::fs::read_dir(&p).is_ok_and(|mut d| d.next().is_some()),
        Ok(m) => m.len() > 0,
        Err(_) => false,
    }
}

#[test]
fn every_readme_command_runs_and_writes_what_it_promises() {
    let root = common::project_root();
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let Some(data) = common::data_dir() else {
        return;
    };
    let dir = std::env::temp_dir().join(format!("rigkit-readme-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let bin = dir.join("bin");
    std::fs::create_dir_all(&bin).unwrap();
    std::os::unix::fs::symlink(env!("CARGO_BIN_EXE_rigkit"), bin.join("rigkit")).unwrap();
    for (name, rel) in FILES {
        let src = data.join(rel);
        assert!(
            src.is_file(),
            "{} is missing from the data folder",
            src.display()
        );
        std::os::unix::fs::symlink(&src, dir.join(name)).unwrap();
    }
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );

    // Lines run in README order (later lines read earlier outputs: db.rkm, curve.json), except
    // the crowd runs, which read nothing and take longest: they start first, beside the others.
    let mut run = 0;
    let mut failures = Vec::new();
    let started = std::time::Instant::now();
    let shell = |command: &str| {
        let mut c = Command::new("sh");
        c.arg("-c")
            .arg(command)
            .current_dir(&dir)
            .env("PATH", &path)
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped());
        c
    };
    let lines = sh_lines(&readme);
    let is_crowd = |l: &str| l.starts_with("rigkit crowd ");
    let background: Vec<(String, String, std::process::Child)> = lines
        .iter()
        .filter(|l| is_crowd(l))
        .map(|l| {
            let (command, comment) = command_part(l);
            (
                command.to_string(),
                comment.to_string(),
                shell(command).spawn().unwrap(),
            )
        })
        .collect();
    let mut check = |command: &str, comment: &str, out: std::process::Output| {
        if !out.status.success() {
            failures.push(format!(
                "`{command}` exited {:?}: {}",
                out.status.code(),
                String::from_utf8_lossy(&out.stderr).trim()
            ));
            return;
        }
        for name in promised_outputs(command, comment) {
            if !written(&dir, &name) {
                failures.push(format!("`{command}` did not write {name}"));
            }
        }
    };
    for line in lines.iter().filter(|l| !is_crowd(l)) {
        let (command, comment) = command_part(line);
        let first = command.split_whitespace().next().unwrap_or("");
        let second = command.split_whitespace().nth(1).unwrap_or("");
        let skip = match (first, second) {
            ("make" | "cargo" | "pip", _) => Some("a build or install line"),
            ("rigkit", "bench") => Some("timings run under the timing lock, not in a test"),
            ("rigkit", "view") => Some("a server (view_cli.rs tests it)"),
            ("rigkit", "batch") => Some(
                "runs the Python package on a manifest (crates/rigkit-python/tests/test_batch.py)",
            ),
            ("rigkit" | "echo", _) => None,
            _ => Some("not a rigkit command"),
        };
        if let Some(why) = skip {
            eprintln!("SKIP: README `{command}`: {why}");
            continue;
        }
        let t = std::time::Instant::now();
        let out = shell(command).output().unwrap();
        run += 1;
        eprintln!("{:6.2} s  {command}", t.elapsed().as_secs_f64());
        check(command, comment, out);
    }
    for (command, comment, child) in background {
        let out = child.wait_with_output().unwrap();
        run += 1;
        eprintln!("(background) {command}");
        check(&command, &comment, out);
    }
    eprintln!(
        "{run} README commands in {:.1} s",
        started.elapsed().as_secs_f64()
    );
    assert!(run >= 20, "only {run} README commands found");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    let _ = std::fs::remove_dir_all(PathBuf::from(&dir));
}

#[test]
fn the_extractor_finds_outputs() {
    let (c, note) =
        command_part("rigkit motion match --db db.rkm --out walk.glb   # x (+ walk.png)");
    assert_eq!(
        promised_outputs(c, note),
        ["walk.glb".to_string(), "walk.png".to_string()]
    );
    let (c, note) = command_part("rigkit convert walk.dae walk.glb               # any");
    assert_eq!(promised_outputs(c, note), ["walk.glb".to_string()]);
    let (c, _) = command_part("rigkit retarget --print-map > map.json");
    assert_eq!(promised_outputs(c, ""), ["map.json".to_string()]);
}
