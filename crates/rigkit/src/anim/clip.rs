//! Animation clips: per-joint translation, rotation and scale tracks, sampled into a local pose.

use glam::{Quat, Vec3};

use crate::anim::track::Track;
use crate::error::{Error, Result};
use crate::math::Transform;

/// A named set of tracks over one skeleton. Joints or components without a track are not
/// animated: sampling leaves them as they are in the output buffer (pass the rest pose there).
#[derive(Clone, Debug)]
pub struct Clip {
    pub name: String,
    translations: Vec<Track<Vec3>>,
    rotations: Vec<Track<Quat>>,
    scales: Vec<Track<Vec3>>,
    start: f32,
    end: f32,
    /// One more than the highest animated joint (0 without tracks).
    joint_span: usize,
}

/// Per-track key cursors for [`Clip::sample`]; one per clip being played.
#[derive(Clone, Debug, Default)]
pub struct SamplingCache {
    cursors: Vec<u32>,
}

impl SamplingCache {
    pub fn new(clip: &Clip) -> Self {
        SamplingCache { cursors: vec![0; clip.track_count()] }
    }
}

impl Clip {
    /// Builds a clip over a skeleton of `joint_count` joints; every track must name a joint in range.
    /// The clip's time range is the union of its tracks' key times (`[0, 0]` without tracks).
    pub fn new(
        name: impl Into<String>,
        joint_count: usize,
        translations: Vec<Track<Vec3>>,
        rotations: Vec<Track<Quat>>,
        scales: Vec<Track<Vec3>>,
    ) -> Result<Clip> {
        let name = name.into();
        let joints = translations.iter().map(|t| t.joint).chain(rotations.iter().map(|t| t.joint));
        if let Some(j) = joints.chain(scales.iter().map(|t| t.joint)).find(|&j| j as usize >= joint_count) {
            return Err(Error::invalid(
                format!("clip '{name}'"),
                format!("a track targets joint {j}, but the skeleton has {joint_count} joints"),
            ));
        }
        let starts = translations.iter().map(Track::start).chain(rotations.iter().map(Track::start));
        let ends = translations.iter().map(Track::end).chain(rotations.iter().map(Track::end));
        let start = starts.chain(scales.iter().map(Track::start)).fold(f32::INFINITY, f32::min);
        let end = ends.chain(scales.iter().map(Track::end)).fold(f32::NEG_INFINITY, f32::max);
        let (start, end) = if start.is_finite() { (start, end) } else { (0.0, 0.0) };
        let span = translations.iter().map(|t| t.joint).chain(rotations.iter().map(|t| t.joint));
        let joint_span = span.chain(scales.iter().map(|t| t.joint)).max().map_or(0, |j| j as usize + 1);
        Ok(Clip { name, translations, rotations, scales, start, end, joint_span })
    }

    /// Time of the first key (glTF clips need not start at 0).
    pub fn start(&self) -> f32 {
        self.start
    }

    pub fn end(&self) -> f32 {
        self.end
    }

    pub fn duration(&self) -> f32 {
        self.end - self.start
    }

    pub fn translations(&self) -> &[Track<Vec3>] {
        &self.translations
    }

    pub fn rotations(&self) -> &[Track<Quat>] {
        &self.rotations
    }

    pub fn scales(&self) -> &[Track<Vec3>] {
        &self.scales
    }

    /// Number of tracks (channels) of all three kinds.
    pub fn track_count(&self) -> usize {
        self.translations.len() + self.rotations.len() + self.scales.len()
    }

    /// Maps any time onto the clip's range for looping playback: `start + (t - start) mod duration`.
    pub fn wrap_time(&self, time: f32) -> f32 {
        let d = self.duration();
        if d <= 0.0 || !time.is_finite() {
            return self.start;
        }
        self.start + (time - self.start).rem_euclid(d)
    }

    /// Writes the clip's value at `time` (on the clip's own key axis, clamped to its range) into
    /// the animated components of `out`; others keep their value.
    pub fn sample(&self, time: f32, cache: &mut SamplingCache, out: &mut [Transform]) -> Result<()> {
        if cache.cursors.len() != self.track_count() {
            *cache = SamplingCache::new(self);
        }
        self.check_joint_count(out.len())?;
        let (ct, rest) = cache.cursors.split_at_mut(self.translations.len());
        let (cr, cs) = rest.split_at_mut(self.rotations.len());
        for (track, c) in self.translations.iter().zip(ct) {
            out[track.joint as usize].translation = track.sample(time, c);
        }
        for (track, c) in self.rotations.iter().zip(cr) {
            out[track.joint as usize].rotation = track.sample(time, c);
        }
        for (track, c) in self.scales.iter().zip(cs) {
            out[track.joint as usize].scale = track.sample(time, c);
        }
        Ok(())
    }

    /// Samples into a pose that starts as `rest` (convenience over [`Clip::sample`]).
    pub fn sample_pose(&self, rest: &[Transform], time: f32) -> Result<Vec<Transform>> {
        let mut pose = rest.to_vec();
        self.sample(time, &mut SamplingCache::new(self), &mut pose)?;
        Ok(pose)
    }

    /// Checks that a pose of `joint_count` joints holds every joint the clip animates.
    pub fn check_joint_count(&self, joint_count: usize) -> Result<()> {
        if self.joint_span > joint_count {
            return Err(Error::invalid(
                "pose",
                format!("has {joint_count} joints, clip '{}' animates joint {}", self.name, self.joint_span - 1),
            ));
        }
        Ok(())
    }
}
