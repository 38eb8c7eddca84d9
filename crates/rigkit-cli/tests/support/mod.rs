//! Shared by the CLI tests: run the built `rigkit` binary, and a scratch folder per test binary.
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::{Command, Output};

/// Runs `rigkit` with `args` and returns what it printed and its status.
pub fn rigkit(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rigkit"))
        .args(args)
        .output()
        .expect("the rigkit binary runs")
}

/// A path in a scratch folder of this test binary and process.
pub fn temp(name: &str) -> PathBuf {
    // `integration::FILE::support`: one folder per test file, as when each file was a binary.
    let file = module_path!().rsplit("::").nth(1).unwrap_or("tests");
    let dir = std::env::temp_dir().join(format!("rigkit-{file}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("the temp folder can be created");
    dir.join(name)
}
