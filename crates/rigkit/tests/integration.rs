//! rigkit's integration tests in one test binary: one link of the crate instead of one per file
//! (docs/ci.md).
//!
//! Each file of this folder stays a test file of its own, compiled here as a module, so its
//! tests are named `FILE::test` (`cargo test --release -p rigkit --test integration FILE::`
//! runs one file). A new test file `tests/NAME.rs` is registered by one pair of lines below,
//! in alphabetical order, and one line `{ name = "NAME", test = false },` in Cargo.toml's
//! `test = [...]`; `every_test_file_is_registered` fails until both are there. The `#[path]`
//! keeps a file's own `mod common;` (or `mod support;`) resolving beside it, as before.

// Each file declares its own `mod common;` (or `support`, `rigs`) so that it still builds alone
// (`cargo test --test NAME`); here those helpers are compiled once per file that uses them.
#![allow(clippy::duplicate_mod)]

#[path = "blender_reference.rs"]
mod blender_reference;
#[path = "bvh_import.rs"]
mod bvh_import;
#[path = "clip_sampling.rs"]
mod clip_sampling;
#[path = "clip_storage.rs"]
mod clip_storage;
#[path = "collada_import.rs"]
mod collada_import;
#[path = "compressed_clips.rs"]
mod compressed_clips;
#[path = "cor_skinning.rs"]
mod cor_skinning;
#[path = "crowd.rs"]
mod crowd;
#[path = "crowd_characters.rs"]
mod crowd_characters;
#[path = "crowd_vision.rs"]
mod crowd_vision;
#[path = "expressive_cartoon.rs"]
mod expressive_cartoon;
#[path = "expressive_line_of_action.rs"]
mod expressive_line_of_action;
#[path = "expressive_spring.rs"]
mod expressive_spring;
#[path = "expressive_squash.rs"]
mod expressive_squash;
#[path = "fbx_blender.rs"]
mod fbx_blender;
#[path = "fbx_import.rs"]
mod fbx_import;
#[path = "fbx_mutations.rs"]
mod fbx_mutations;
#[path = "fbx_retarget.rs"]
mod fbx_retarget;
#[path = "fbx_ufbx_eval.rs"]
mod fbx_ufbx_eval;
#[path = "gltf_export.rs"]
mod gltf_export;
#[path = "gltf_import.rs"]
mod gltf_import;
#[path = "heat_vs_artists.rs"]
mod heat_vs_artists;
#[path = "heat_vs_blender.rs"]
mod heat_vs_blender;
#[path = "heat_weights.rs"]
mod heat_weights;
#[path = "ik.rs"]
mod ik;
#[path = "ik_foot_planting.rs"]
mod ik_foot_planting;
#[path = "key_reduction.rs"]
mod key_reduction;
#[path = "layers_real.rs"]
mod layers_real;
#[path = "motion_graph.rs"]
mod motion_graph;
#[path = "motion_matching.rs"]
mod motion_matching;
#[path = "retarget.rs"]
mod retarget;
#[path = "retarget_rigs.rs"]
mod retarget_rigs;
#[path = "retarget_structural.rs"]
mod retarget_structural;
#[path = "skinning.rs"]
mod skinning;
#[path = "usd_export.rs"]
mod usd_export;

/// In each crate whose integration tests run as one binary (rigkit, rigkit-cli, rigkit-physics),
/// every `tests/*.rs` with a test is a module of its `tests/integration.rs` and `test = false` in
/// its Cargo.toml (else it would not run there, or would run twice: there and as a binary of its
/// own).
#[test]
fn every_test_file_is_registered() {
    let crates = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut missing = Vec::new();
    for krate in ["rigkit", "rigkit-cli", "rigkit-physics"] {
        let crate_dir = crates.join(krate);
        let manifest = std::fs::read_to_string(crate_dir.join("Cargo.toml")).expect("Cargo.toml");
        let root =
            std::fs::read_to_string(crate_dir.join("tests/integration.rs")).expect("the root");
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
                    "crates/{krate}/tests/integration.rs: #[path = \"{name}\"] mod {stem};"
                ));
            }
            if !manifest.contains(&format!("{{ name = \"{stem}\", test = false }}")) {
                missing.push(format!(
                    "crates/{krate}/Cargo.toml: {{ name = \"{stem}\", test = false }},"
                ));
            }
        }
    }
    missing.sort();
    assert!(
        missing.is_empty(),
        "register each test file (docs/ci.md): {missing:#?}"
    );
}
