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
    let dir = std::env::temp_dir().join(format!(
        "rigkit-{}-{}",
        env!("CARGO_CRATE_NAME"),
        std::process::id()
    ));
    std::fs::create_dir_all(&dir).expect("the temp folder can be created");
    dir.join(name)
}
