//! glTF 2.0 import.

use std::path::Path;

use crate::error::Result;

pub fn load(path: &Path) -> Result<super::Asset> {
    let _ = path;
    todo!("glTF import")
}
