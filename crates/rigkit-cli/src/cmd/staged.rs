//! Several output files that appear together or not at all (`--frames` sequences): each is
//! written to a temporary file beside it, and all are renamed into place only once every one
//! was written; dropping the set before [`Staged::commit`] removes the temporary files.

use std::path::{Path, PathBuf};

use super::CmdResult;

/// Temporary files waiting to be renamed over their final names.
#[derive(Default)]
pub struct Staged {
    files: Vec<(PathBuf, PathBuf)>,
}

impl Staged {
    /// Writes `path`'s content through `write` into a temporary file beside it.
    pub fn write(&mut self, path: &Path, write: impl FnOnce(&Path) -> CmdResult) -> CmdResult {
        let tmp = super::temp_beside(path);
        self.files.push((tmp.clone(), path.to_path_buf()));
        write(&tmp).map_err(|e| super::name_final_file(path, e))
    }

    /// Renames every temporary file over its final name.
    pub fn commit(mut self) -> CmdResult {
        for (tmp, path) in std::mem::take(&mut self.files) {
            std::fs::rename(&tmp, &path).map_err(|e| {
                let _ = std::fs::remove_file(&tmp);
                rigkit::Error::io(&path, e)
            })?;
        }
        Ok(())
    }
}

impl Drop for Staged {
    fn drop(&mut self) {
        for (tmp, _) in &self.files {
            let _ = std::fs::remove_file(tmp);
        }
    }
}
