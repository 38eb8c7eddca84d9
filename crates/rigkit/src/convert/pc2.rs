//! Skinned vertex caches: every skinned mesh of an asset deformed at a fixed rate through a clip,
//! written as a PC2 point cache (the Blender / 3ds Max format).
//!
//! PC2 layout, little-endian: 12 bytes `"POINTCACHE2\0"`, i32 version 1, i32 point count, f32
//! start frame, f32 sample rate (frames between samples), i32 sample count; then for each sample
//! the points' x, y, z as f32. The file holds no frames per second: frame k is the clip at
//! `k / rate` seconds from its start, so an importer set to `rate` frames per second plays it in
//! time.

use std::io::Write;
use std::path::Path;

use glam::Vec3;

use crate::anim::SamplingCache;
use crate::io::{output, Asset};
use crate::skin::Method;
use crate::{Error, Result};

/// Skinned positions of every skinned primitive of an asset, one sample per frame.
#[derive(Clone, Debug, PartialEq)]
pub struct VertexCache {
    /// Points per sample: the vertices of every skinned primitive, in the order of
    /// `asset.meshes` (meshes without a skin left out).
    pub points: usize,
    /// Frames per second the samples were taken at.
    pub rate: f32,
    /// `points` positions per sample, sample after sample.
    pub positions: Vec<Vec3>,
}

impl VertexCache {
    /// Number of samples (frames).
    pub fn samples(&self) -> usize {
        self.positions.len().checked_div(self.points).unwrap_or(0)
    }

    /// The cache as PC2 bytes (start frame 0, one frame between samples).
    pub fn to_pc2(&self) -> Vec<u8> {
        let mut b = Vec::with_capacity(32 + self.positions.len() * 12);
        b.extend_from_slice(b"POINTCACHE2\0");
        b.extend_from_slice(&1i32.to_le_bytes());
        b.extend_from_slice(&(self.points as i32).to_le_bytes());
        b.extend_from_slice(&0.0f32.to_le_bytes());
        b.extend_from_slice(&1.0f32.to_le_bytes());
        b.extend_from_slice(&(self.samples() as i32).to_le_bytes());
        for p in &self.positions {
            for c in p.to_array() {
                b.extend_from_slice(&c.to_le_bytes());
            }
        }
        b
    }

    /// Writes the cache to `path` as PC2, through a temporary file renamed into place.
    pub fn save_pc2(&self, path: &Path) -> Result<()> {
        output::write_atomic(path, |tmp| {
            let mut f = std::fs::File::create(tmp).map_err(|e| Error::io(tmp, e))?;
            f.write_all(&self.to_pc2()).map_err(|e| Error::io(tmp, e))
        })
    }
}

/// Skins every skinned mesh of `asset` with `method` at the frames [`super::bake`] bakes (clip
/// `clip`, default the first, every `1 / rate` seconds from its start through its end): the
/// clip sampled at each frame's time, the pose skinned as [`Asset::skin_meshes`] does (world
/// space, the node transform of a skinned mesh ignored).
pub fn bake_vertex_cache(
    asset: &Asset,
    clip: Option<usize>,
    rate: f32,
    method: Method,
) -> Result<VertexCache> {
    if !(rate.is_finite() && rate > 0.0) {
        return Err(Error::invalid(
            "bake rate",
            format!("{rate} is not a positive number of frames per second"),
        ));
    }
    if !asset.meshes.iter().any(|m| m.skin.is_some()) {
        return Err(Error::format(
            &asset.source,
            "meshes",
            "the file has no skinned mesh (no vertex cache to bake)",
        ));
    }
    let source = asset
        .clips
        .get(clip.unwrap_or(0))
        .ok_or_else(|| Error::format(&asset.source, "clips", "the file has no clip to bake"))?;
    let count = super::bake::frame_count(source.duration(), rate);
    let mut pose = asset.skeleton.rest_pose().to_vec();
    let mut cache = SamplingCache::new(source);
    let mut positions = Vec::new();
    let mut points = 0;
    for k in 0..count {
        let t = super::bake::frame_time_of(source, k, rate);
        source.sample(t, &mut cache, &mut pose)?;
        let skinned = if method == Method::Cor {
            crate::skin::cor::skin_asset(asset, &pose)?
        } else {
            asset.skin_meshes(&pose, method)?
        };
        let before = positions.len();
        for s in &skinned {
            positions.extend_from_slice(&s.positions);
        }
        points = positions.len() - before;
    }
    Ok(VertexCache {
        points,
        rate,
        positions,
    })
}
