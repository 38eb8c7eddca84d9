//! BVH motion capture: import and export.

use std::path::Path;

use crate::error::Result;

/// What a BVH file says beyond skeleton and clip: each joint's channels and the frame time.
#[derive(Clone, Debug, Default)]
pub struct BvhLayout {
    pub frame_time: f32,
    pub frame_count: usize,
}

pub fn load(path: &Path, scale: f32) -> Result<super::Asset> {
    let _ = (path, scale);
    todo!("BVH import")
}
