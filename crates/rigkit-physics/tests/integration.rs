//! The integration tests of rigkit-physics in one test binary: one link of the crate instead of one
//! per file (docs/ci.md).
//!
//! Each file of this folder stays a test file of its own, compiled here as a module, so its
//! tests are named `FILE::test` (`cargo test --release -p rigkit-physics --test integration FILE::`
//! runs one file). A new test file `tests/NAME.rs` is registered by one pair of lines below,
//! in alphabetical order, and one line `{ name = "NAME", test = false },` in Cargo.toml's
//! `test = [...]`; `every_test_file_is_registered` fails until both are there. The `#[path]`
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

/// Every `tests/*.rs` with a test is one of the modules above, and `test = false` in Cargo.toml
/// (else it would not run here, or would run twice: here and as a binary of its own).
#[test]
fn every_test_file_is_registered() {
    let crate_dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let manifest = std::fs::read_to_string(crate_dir.join("Cargo.toml")).expect("Cargo.toml");
    let root = std::fs::read_to_string(crate_dir.join("tests/integration.rs")).expect("this file");
    let mut missing = Vec::new();
    for entry in std::fs::read_dir(crate_dir.join("tests")).expect("the tests folder") {
        let path = entry.expect("a tests folder entry").path();
        let Some(name) = path.file_name().and_then(|n| n.to_str()) else {
            continue;
        };
        let Some(stem) = name.strip_suffix(".rs") else {
            continue;
        };
        let text = std::fs::read_to_string(&path).unwrap_or_default();
        if stem == "integration" || !(text.contains("#[test]") || text.contains("proptest!")) {
            continue;
        }
        if !root.contains(&format!("#[path = \"{name}\"]\nmod {stem};")) {
            missing.push(format!(
                "tests/integration.rs: #[path = \"{name}\"] mod {stem};"
            ));
        }
        if !manifest.contains(&format!("{{ name = \"{stem}\", test = false }}")) {
            missing.push(format!(
                "Cargo.toml: {{ name = \"{stem}\", test = false }},"
            ));
        }
    }
    missing.sort();
    assert!(
        missing.is_empty(),
        "register each test file (docs/ci.md): {missing:#?}"
    );
}
