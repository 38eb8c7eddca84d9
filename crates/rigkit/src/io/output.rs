//! Output files, for every front: the extension check made before any work, the temporary
//! name a file is written under, and [`write_atomic`], which renames it over the one asked for
//! only once it is whole.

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

/// Writes `path` through `write` into [`temp_beside`] it, renamed over `path` only when `write`
/// succeeded: a failure leaves no partial file (the temporary one is removed), and an I/O error
/// on the temporary file names `path`.
pub fn write_atomic<E: NamesFile>(
    path: &Path,
    write: impl FnOnce(&Path) -> std::result::Result<(), E>,
) -> std::result::Result<(), E> {
    let tmp = temp_beside(path);
    match write(&tmp) {
        Ok(()) => std::fs::rename(&tmp, path).map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            Error::io(path, e).into()
        }),
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(e.naming(path))
        }
    }
}

/// An error a writer returns: one whose I/O failure can be made to name another file (the file
/// asked for rather than the temporary one [`write_atomic`] wrote).
pub trait NamesFile: From<Error> {
    /// `self` with an I/O error's file replaced by `path`; other errors unchanged.
    fn naming(self, path: &Path) -> Self;
}

impl NamesFile for Error {
    fn naming(self, path: &Path) -> Self {
        match self {
            Error::Io { source, .. } => Error::io(path, source),
            other => other,
        }
    }
}

impl NamesFile for Box<dyn std::error::Error> {
    fn naming(self, path: &Path) -> Self {
        let e = match self.downcast::<std::io::Error>() {
            Ok(io) => return Error::io(path, *io).into(),
            Err(e) => e,
        };
        match e.downcast::<Error>() {
            Ok(r) => (*r).naming(path).into(),
            Err(e) => e,
        }
    }
}
