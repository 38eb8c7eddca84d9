//! The integration tests of rigkit-physics in one test binary: one link of the crate instead of one
//! per file (docs/ci.md).
//!
//! Each file of this folder stays a test file of its own, compiled here as a module, so its
//! tests are named `FILE::test` (`cargo test --release -p rigkit-physics --test integration FILE::`
//! runs one file). A new test file `tests/NAME.rs` is registered by one pair of lines below,
//! in alphabetical order, and one line `{ name = "NAME", test = false },` in Cargo.toml's
//! `test = [...]`; rigkit's `every_test_file_is_registered` (crates/rigkit/tests/integration.rs) checks
//! this crate too and fails until both are there. The `#[path]`
//! keeps a file's own `mod common;` (or `mod support;`) resolving beside it, as before.

// Each file declares its own `mod common;` (or `support`, `rigs`) so that it still builds alone
// (`cargo test --test NAME`); here those helpers are compiled once per file that uses them.
#![allow(clippy::duplicate_mod)]

#[path = "drop.rs"]
mod drop;
#[path = "mujoco.rs"]
mod mujoco;
#[path = "simbicon.rs"]
mod simbicon;
#[path = "track.rs"]
mod track;
