//! The CLI's integration tests in one test binary: one link of the crate instead of one per file
//! (docs/ci.md).
//!
//! Each file of this folder stays a test file of its own, compiled here as a module, so its
//! tests are named `FILE::test` (`cargo test --release -p rigkit-cli --test integration FILE::`
//! runs one file). A new test file `tests/NAME.rs` is registered by one pair of lines below,
//! in alphabetical order, and one line `{ name = "NAME", test = false },` in Cargo.toml's
//! `test = [...]`; rigkit's `every_test_file_is_registered` (crates/rigkit/tests/integration.rs) checks
//! this crate too and fails until both are there. The `#[path]`
//! keeps a file's own `mod common;` (or `mod support;`) resolving beside it, as before.

// Each file declares its own `mod common;` (or `support`, `rigs`) so that it still builds alone
// (`cargo test --test NAME`); here those helpers are compiled once per file that uses them.
#![allow(clippy::duplicate_mod)]

#[path = "bench_crowd_cli.rs"]
mod bench_crowd_cli;
#[path = "bench_json_cli.rs"]
mod bench_json_cli;
#[path = "cli.rs"]
mod cli;
#[path = "cli_never_misleads.rs"]
mod cli_never_misleads;
#[path = "cli_time_and_convert.rs"]
mod cli_time_and_convert;
#[path = "convert_retarget_cli.rs"]
mod convert_retarget_cli;
#[path = "crowd_cli.rs"]
mod crowd_cli;
#[path = "curves_cli.rs"]
mod curves_cli;
#[path = "demo_cli.rs"]
mod demo_cli;
#[path = "fk_cli.rs"]
mod fk_cli;
#[path = "ik_cli.rs"]
mod ik_cli;
#[path = "layers_cli.rs"]
mod layers_cli;
#[path = "memory_cli.rs"]
mod memory_cli;
#[path = "motion_cli.rs"]
mod motion_cli;
#[path = "physics_cli.rs"]
mod physics_cli;
#[path = "readme_commands.rs"]
mod readme_commands;
#[path = "retarget_cli.rs"]
mod retarget_cli;
#[path = "skin.rs"]
mod skin;
#[path = "view_cli.rs"]
mod view_cli;
#[path = "weights_cli.rs"]
mod weights_cli;
