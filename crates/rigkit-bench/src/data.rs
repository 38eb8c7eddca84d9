//! Where the real data lives for the criterion benches (`RIGKIT_DATA`), as the integration tests
//! find it: the default is beside the project root fixed at compile time, which holds under
//! `cargo bench`. The `rigkit bench` topics read the folder the CLI's own `data_dir` names
//! (`RIGKIT_DATA`, default `../shared/data` from the working directory), as every command does.

use std::path::PathBuf;

/// The project root (two levels above this crate).
pub fn project_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// `RIGKIT_DATA`, default `../shared/data` beside the project. `None` (and a `SKIP:` line on
/// stderr) when it is absent; under `CI=true` its absence panics instead.
pub fn data_dir() -> Option<PathBuf> {
    let dir = match std::env::var_os("RIGKIT_DATA") {
        Some(d) => PathBuf::from(d),
        None => project_root().join("../shared/data"),
    };
    if dir.is_dir() {
        return Some(dir);
    }
    if std::env::var("CI").is_ok_and(|v| v == "true") {
        panic!(
            "RIGKIT_DATA folder {} is missing, and CI=true requires it",
            dir.display()
        );
    }
    eprintln!(
        "SKIP: real data folder {} not found (set RIGKIT_DATA)",
        dir.display()
    );
    None
}

/// A file under the data folder, or `None` as [`data_dir`] says; panics if the folder exists
/// without it.
pub fn data_file(relative: &str) -> Option<PathBuf> {
    let path = data_dir()?.join(relative);
    assert!(
        path.is_file(),
        "{} is missing from the data folder",
        path.display()
    );
    Some(path)
}
