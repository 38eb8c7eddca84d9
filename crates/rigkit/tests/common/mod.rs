//! Shared by the integration tests: where the real data lives (`RIGKIT_DATA`).
#![allow(dead_code)]

// The one `RIGKIT_DATA` lookup of the workspace, shared with the benches and rigkit-physics.
#[path = "../../../rigkit-bench/src/data.rs"]
mod data;
#[allow(unused_imports)] // each test uses some of them
pub use data::{data_dir, data_file, project_root};
