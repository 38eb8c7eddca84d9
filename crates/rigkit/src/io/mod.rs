//! File formats: what a loader returns, and loading by file extension.

pub mod bvh;
pub mod collada;
#[cfg(not(target_arch = "wasm32"))]
pub mod fbx;
pub mod gltf;
pub mod obj;
mod skinning;
pub mod usd;

pub use skinning::SkinnedOutput;

use std::path::Path;

use crate::anim::Clip;
use crate::error::{Error, Result};
use crate::skeleton::Skeleton;
use crate::skin::{Skin, SkinnedMesh};

/// Everything read from one file: one skeleton (for glTF, the whole node hierarchy, so that
/// non-joint nodes between joints take part in FK), its skins, meshes and clips.
#[derive(Clone, Debug)]
pub struct Asset {
    /// File name the asset was read from (used in later error messages).
    pub source: String,
    pub skeleton: Skeleton,
    pub skins: Vec<Skin>,
    pub meshes: Vec<SkinnedMesh>,
    pub clips: Vec<Clip>,
    /// Present for BVH files: channel layout and frame time, needed to write the file back.
    pub bvh: Option<bvh::BvhLayout>,
    /// Present for glTF files: materials, textures, UVs and scenes, kept for export.
    pub extras: Option<Box<gltf::Extras>>,
}

impl Asset {
    /// Finds a clip by name, or by index when the text is a number.
    pub fn clip(&self, name_or_index: &str) -> Result<&Clip> {
        if let Some(c) = self.clips.iter().find(|c| c.name == name_or_index) {
            return Ok(c);
        }
        match name_or_index.parse::<usize>() {
            Ok(i) if i < self.clips.len() => Ok(&self.clips[i]),
            _ => Err(Error::format(
                &self.source,
                format!("clip '{name_or_index}'"),
                format!("no such clip (the file has {})", self.clips.len()),
            )),
        }
    }
}

/// Options that loaders cannot guess.
#[derive(Clone, Copy, Debug)]
pub struct LoadOptions {
    /// Factor applied to BVH offsets and positions (BVH has no unit). glTF is always metres.
    pub bvh_scale: f32,
}

impl Default for LoadOptions {
    fn default() -> Self {
        LoadOptions { bvh_scale: 1.0 }
    }
}

/// Loads `.gltf`, `.glb`, `.bvh`, `.dae` (Collada) or `.fbx` by extension.
pub fn load(path: impl AsRef<Path>, options: &LoadOptions) -> Result<Asset> {
    let path = path.as_ref();
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("gltf" | "glb") => gltf::load(path),
        Some("bvh") => bvh::load(path, options.bvh_scale),
        Some("dae") => collada::load(path),
        #[cfg(not(target_arch = "wasm32"))]
        Some("fbx") => fbx::load(path),
        _ => Err(Error::format(
            path.display().to_string(),
            "file name",
            "unknown extension (expected .gltf, .glb, .bvh, .dae or .fbx)",
        )),
    }
}

/// Writes an asset by extension: `.glb`/`.gltf` (everything), `.usda` (UsdSkel: everything but
/// materials), or `.bvh` (the skeleton and clip `clip`, default the first, sampled every
/// `frame_time` seconds when the asset has no BVH layout).
pub fn save(
    path: impl AsRef<Path>,
    asset: &Asset,
    clip: Option<usize>,
    frame_time: f32,
) -> Result<()> {
    let path = path.as_ref();
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("glb" | "gltf") => gltf::save(path, asset),
        Some("usda") => usd::save(path, asset),
        Some("bvh") => bvh::save_asset(
            path,
            asset,
            clip.or((!asset.clips.is_empty()).then_some(0)),
            frame_time,
        ),
        _ => Err(Error::format(
            path.display().to_string(),
            "file name",
            "unknown extension (expected .glb, .gltf, .usda or .bvh)",
        )),
    }
}
