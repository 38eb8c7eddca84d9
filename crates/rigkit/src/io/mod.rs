//! File formats: files into an [`Asset`] and back, chosen by file extension. What happens to an
//! asset every frame is [`crate::asset`]'s.

pub mod bvh;
pub mod collada;
#[cfg(not(target_arch = "wasm32"))]
pub mod fbx;
pub mod gltf;
pub mod obj;
pub mod output;
pub mod usd;

pub use crate::asset::{Asset, SkinnedOutput};

use std::path::Path;

use crate::error::{Error, Result};

/// Options that loaders cannot guess.
#[derive(Clone, Copy, Debug)]
pub struct LoadOptions {
    /// Factor applied to BVH offsets and positions (BVH has no unit). glTF is always metres.
    pub bvh_scale: f32,
    /// What each loaded clip keeps (default [`ClipStorage::Playback`]).
    pub clips: ClipStorage,
}

impl Default for LoadOptions {
    fn default() -> Self {
        LoadOptions {
            bvh_scale: 1.0,
            clips: ClipStorage::Playback,
        }
    }
}

/// What a loaded clip keeps in memory.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum ClipStorage {
    /// Its playback layout only, the file's keys exactly (the tracks are rebuilt, the same bits,
    /// when asked for: [`crate::anim::Clip::drop_tracks`]).
    #[default]
    Playback,
    /// Its playback layout and its editable tracks, as [`crate::anim::Clip::new`] makes it.
    Editable,
    /// A compressed clip within this bound, in the skeleton's units ([`crate::anim::Clip::compress`]).
    Compressed(crate::anim::CompressOptions),
}

impl ClipStorage {
    /// `clip` (just built over `skeleton`) stored this way.
    pub fn store(
        self,
        mut clip: crate::anim::Clip,
        skeleton: &crate::Skeleton,
    ) -> Result<crate::anim::Clip> {
        match self {
            ClipStorage::Editable => {}
            ClipStorage::Playback => {
                clip.drop_tracks();
            }
            ClipStorage::Compressed(options) => clip = clip.compress(skeleton, options)?,
        }
        Ok(clip)
    }

    /// Every clip of `asset` stored this way.
    pub fn store_all(self, asset: &mut Asset) -> Result<()> {
        if self == ClipStorage::Editable {
            return Ok(());
        }
        let clips = std::mem::take(&mut asset.clips);
        asset.clips = clips
            .into_iter()
            .map(|c| self.store(c, &asset.skeleton))
            .collect::<Result<_>>()?;
        Ok(())
    }
}

/// Loads `.gltf`, `.glb`, `.bvh`, `.dae` (Collada) or `.fbx` by extension.
pub fn load(path: impl AsRef<Path>, options: &LoadOptions) -> Result<Asset> {
    let path = path.as_ref();
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let mut asset = match ext.as_deref() {
        // Clips stored one by one as they are read: the file's clips never all exist twice.
        Some("gltf" | "glb") => return gltf::load_storing(path, options.clips),
        Some("bvh") => bvh::load(path, options.bvh_scale),
        Some("dae") => collada::load(path),
        #[cfg(not(target_arch = "wasm32"))]
        Some("fbx") => fbx::load(path),
        _ => Err(Error::format(
            path.display().to_string(),
            "file name",
            "unknown extension (expected .gltf, .glb, .bvh, .dae or .fbx)",
        )),
    }?;
    options.clips.store_all(&mut asset)?;
    Ok(asset)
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
