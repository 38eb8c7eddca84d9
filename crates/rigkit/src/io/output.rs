//! Output files, for every front: the extension check made before any work, and the temporary
//! name a file is written under before it is renamed over the one asked for.

use std::path::{Path, PathBuf};

use crate::{Error, Result};

/// Refuses `path` unless its extension (any case) is one of `allowed` (lower case, no dot);
/// `subject` names the output in the message ("output", "retarget output").
pub fn check_extension(path: &Path, allowed: &[&str], subject: &str) -> Result<()> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    if ext.as_deref().is_some_and(|e| allowed.contains(&e)) {
        return Ok(());
    }
    let list: Vec<String> = allowed.iter().map(|e| format!(".{e}")).collect();
    Err(Error::format(
        path.display().to_string(),
        "file name",
        format!("{subject} must end in {}", list.join(" or ")),
    ))
}

/// The temporary file beside `path` that a writer fills before renaming it over `path`:
/// `.NAME.PID.tmp.EXT`, same folder and extension, so format writers chosen by extension work.
pub fn temp_beside(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let ext = path
        .extension()
        .map(|e| format!(".{}", e.to_string_lossy()))
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.{}.tmp{ext}", std::process::id()))
}
