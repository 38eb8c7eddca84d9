//! Baking a clip: sampled at a fixed rate into a dense clip (a linear key per frame on every
//! joint), so that a file written from it plays the same everywhere, whatever curves, constraints
//! or key layout the source had.

use crate::anim::bake as bake_frames;
use crate::anim::SamplingCache;
use crate::io::Asset;
use crate::{Error, Result};

/// `asset` with clip `clip` (default the first) sampled every `1 / rate` seconds from its start
/// through its end (the last frame at or before the end), as its only clip: translation, rotation
/// and scale keys on every joint at each frame, times from 0, the clip's name kept. A BVH layout
/// the asset came with is kept, at the new frame time and count.
pub fn bake(asset: &Asset, clip: Option<usize>, rate: f32) -> Result<Asset> {
    if !(rate.is_finite() && rate > 0.0) {
        return Err(Error::invalid(
            "bake rate",
            format!("{rate} is not a positive number of frames per second"),
        ));
    }
    let index = clip.unwrap_or(0);
    let source = asset
        .clips
        .get(index)
        .ok_or_else(|| Error::format(&asset.source, "clips", "the file has no clip to bake"))?;
    let sk = &asset.skeleton;
    let frame_time = 1.0 / rate;
    let count = frame_count(source.duration(), rate);
    let mut frames = Vec::with_capacity(count * sk.len());
    let mut pose = sk.rest_pose().to_vec();
    let mut cache = SamplingCache::new(source);
    for k in 0..count {
        source.sample(frame_time_of(source, k, rate), &mut cache, &mut pose)?;
        frames.extend_from_slice(&pose);
    }
    let mut out = asset.clone();
    out.clips = vec![bake_frames(&source.name, frame_time, sk.len(), &frames)?];
    if let Some(layout) = &mut out.bvh {
        layout.frame_time = frame_time;
        layout.frame_count = count;
    }
    Ok(out)
}

/// Frames k = 0..=n-1 at k / rate baked from a clip `duration` seconds long: a frame within a
/// thousandth of one past the end still counts.
pub(super) fn frame_count(duration: f32, rate: f32) -> usize {
    (duration as f64 * rate as f64 + 1e-3).floor() as usize + 1
}

/// The clip time of baked frame `k`: `k / rate` seconds from the clip's start, at most its end.
pub(super) fn frame_time_of(source: &crate::anim::Clip, k: usize, rate: f32) -> f32 {
    let t = (source.start() as f64 + k as f64 / rate as f64) as f32;
    t.min(source.start() + source.duration())
}
