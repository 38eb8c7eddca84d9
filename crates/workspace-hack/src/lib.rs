//! Feature pins for the rigkit workspace: no code, only dependencies with the features every
//! build of the workspace shares (see this crate's Cargo.toml and docs/ci.md).
