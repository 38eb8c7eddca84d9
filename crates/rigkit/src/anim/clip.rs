//! Animation clips: per-joint translation, rotation and scale tracks, sampled into a local pose.

use std::sync::OnceLock;

use glam::{Quat, Vec3};

use crate::anim::compressed::{CompressOptions, CompressedClip};
use crate::anim::packed::{Packed, Span};
use crate::anim::track::Track;
use crate::error::{Error, Result};
use crate::math::Transform;

/// A named set of tracks over one skeleton. Joints or components without a track are not
/// animated: sampling leaves them as they are in the output buffer (pass the rest pose there).
///
/// A clip has a *playback form*, what [`Clip::sample`] reads: its keys in playback layout,
/// built once by [`Clip::new`] (see `anim/packed.rs`), or a [`CompressedClip`]
/// ([`Clip::compress`]). Its *editable tracks* (for editing, export, key reduction) are the
/// tracks given to [`Clip::new`]; [`Clip::drop_tracks`] lets them go (the loaders do, unless
/// [`crate::io::LoadOptions::clips`] asks for them), and the track accessors then rebuild them
/// from the playback form on first use and keep them: exactly the tracks given (same keys, same
/// bits, same order) from the playback layout; from a compressed clip, linear tracks through its
/// samples (within its error bound at the samples).
#[derive(Clone, Debug)]
pub struct Clip {
    /// Name of the clip (from the file, or generated).
    pub name: String,
    tracks: OnceLock<Tracks>,
    start: f32,
    end: f32,
    /// One more than the highest animated joint (0 without tracks).
    joint_span: usize,
    form: Form,
}

/// The editable tracks of a clip.
#[derive(Clone, Debug, Default)]
struct Tracks {
    translations: Vec<Track<Vec3>>,
    rotations: Vec<Track<Quat>>,
    scales: Vec<Track<Vec3>>,
}

/// What [`Clip::sample`] reads.
#[derive(Clone, Debug)]
enum Form {
    Packed(Packed),
    Compressed(Box<CompressedClip>),
}

impl Form {
    fn timeline_count(&self) -> usize {
        match self {
            Form::Packed(p) => p.timeline_count(),
            Form::Compressed(_) => 0,
        }
    }
}

/// Key cursors for [`Clip::sample`] (one per set of shared key times), and room for what a
/// sample finds on them; one per clip being played. Cursors are hints: a cache made for another
/// clip gives the same results, only slower.
#[derive(Clone, Debug, Default)]
pub struct SamplingCache {
    cursors: Vec<u32>,
    spans: Vec<Span>,
}

impl SamplingCache {
    /// An empty cache for `clip`.
    pub fn new(clip: &Clip) -> Self {
        let n = clip.form.timeline_count();
        SamplingCache {
            cursors: vec![0; n],
            spans: vec![Span::default(); n],
        }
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
        let joints = translations
            .iter()
            .map(|t| t.joint)
            .chain(rotations.iter().map(|t| t.joint));
        if let Some(j) = joints
            .chain(scales.iter().map(|t| t.joint))
            .find(|&j| j as usize >= joint_count)
        {
            return Err(Error::invalid(
                format!("clip '{name}'"),
                format!("a track targets joint {j}, but the skeleton has {joint_count} joints"),
            ));
        }
        let starts = translations
            .iter()
            .map(Track::start)
            .chain(rotations.iter().map(Track::start));
        let ends = translations
            .iter()
            .map(Track::end)
            .chain(rotations.iter().map(Track::end));
        let start = starts
            .chain(scales.iter().map(Track::start))
            .fold(f32::INFINITY, f32::min);
        let end = ends
            .chain(scales.iter().map(Track::end))
            .fold(f32::NEG_INFINITY, f32::max);
        let (start, end) = if start.is_finite() {
            (start, end)
        } else {
            (0.0, 0.0)
        };
        let span = translations
            .iter()
            .map(|t| t.joint)
            .chain(rotations.iter().map(|t| t.joint));
        let joint_span = span
            .chain(scales.iter().map(|t| t.joint))
            .max()
            .map_or(0, |j| j as usize + 1);
        let packed = Packed::new(&translations, &rotations, &scales);
        Ok(Clip {
            name,
            tracks: OnceLock::from(Tracks {
                translations,
                rotations,
                scales,
            }),
            start,
            end,
            joint_span,
            form: Form::Packed(packed),
        })
    }

    /// Lets the editable tracks go, keeping only the playback form; the track accessors rebuild
    /// them when asked (see [`Clip`]). Kept when the playback layout cannot give them back
    /// exactly (several tracks on one component of a joint: only the last is played). Returns
    /// whether they went.
    pub fn drop_tracks(&mut self) -> bool {
        let rebuildable = match &self.form {
            Form::Packed(p) => p.rebuilds_tracks(),
            Form::Compressed(_) => true,
        };
        if rebuildable {
            self.tracks = OnceLock::new();
        }
        rebuildable
    }

    /// Whether the editable tracks are held now (given, or rebuilt since).
    pub fn holds_tracks(&self) -> bool {
        self.tracks.get().is_some()
    }

    /// The clip as a compressed clip within `options`' error bound over `skeleton` (see
    /// [`CompressedClip::new`]): its playback form is the [`CompressedClip`], sampled directly;
    /// it holds no editable tracks (the accessors rebuild linear tracks through its samples).
    pub fn compress(&self, skeleton: &crate::Skeleton, options: CompressOptions) -> Result<Clip> {
        Ok(Clip::from_compressed(CompressedClip::new(
            self, skeleton, options,
        )?))
    }

    /// A clip whose playback form is `compressed`.
    pub fn from_compressed(compressed: CompressedClip) -> Clip {
        Clip {
            name: compressed.name.clone(),
            tracks: OnceLock::new(),
            start: compressed.start(),
            end: compressed.end(),
            joint_span: compressed.joint_span(),
            form: Form::Compressed(Box::new(compressed)),
        }
    }

    /// The compressed clip sampled, when the clip is one ([`Clip::compress`]).
    pub fn compressed(&self) -> Option<&CompressedClip> {
        match &self.form {
            Form::Compressed(c) => Some(c),
            Form::Packed(_) => None,
        }
    }

    /// Bytes of memory the clip's samples and keys hold: the playback form, and the editable
    /// tracks when held (key times and values; not names or fixed fields).
    pub fn byte_size(&self) -> usize {
        let form = match &self.form {
            Form::Packed(p) => p.byte_size(),
            Form::Compressed(c) => c.byte_size(),
        };
        let tracks = self.tracks.get().map_or(0, |t| {
            let keys = |times: &[f32], values: usize, size: usize| 4 * times.len() + values * size;
            t.translations
                .iter()
                .chain(&t.scales)
                .map(|t| keys(&t.times, t.values.len(), std::mem::size_of::<Vec3>()))
                .chain(
                    t.rotations
                        .iter()
                        .map(|t| keys(&t.times, t.values.len(), std::mem::size_of::<Quat>())),
                )
                .sum()
        });
        form + tracks
    }

    fn tracks(&self) -> &Tracks {
        self.tracks.get_or_init(|| match &self.form {
            Form::Packed(p) => {
                let (translations, rotations, scales) = p.tracks();
                Tracks {
                    translations,
                    rotations,
                    scales,
                }
            }
            Form::Compressed(c) => {
                let (translations, rotations, scales) = c.tracks();
                Tracks {
                    translations,
                    rotations,
                    scales,
                }
            }
        })
    }

    /// Time of the first key (glTF clips need not start at 0).
    pub fn start(&self) -> f32 {
        self.start
    }

    /// Time of the last key, seconds.
    pub fn end(&self) -> f32 {
        self.end
    }

    /// `end() - start()`, seconds.
    pub fn duration(&self) -> f32 {
        self.end - self.start
    }

    /// Translation tracks, by joint.
    pub fn translations(&self) -> &[Track<Vec3>] {
        &self.tracks().translations
    }

    /// Rotation tracks, by joint.
    pub fn rotations(&self) -> &[Track<Quat>] {
        &self.tracks().rotations
    }

    /// Scale tracks, by joint.
    pub fn scales(&self) -> &[Track<Vec3>] {
        &self.tracks().scales
    }

    /// Number of tracks (channels) of all three kinds.
    pub fn track_count(&self) -> usize {
        match (self.tracks.get(), &self.form) {
            (Some(t), _) => t.translations.len() + t.rotations.len() + t.scales.len(),
            (None, Form::Packed(p)) => p.track_count(),
            (None, Form::Compressed(c)) => c.animated_tracks().len(),
        }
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
    /// the animated components of `out`; others keep their value. Each track's value is what
    /// [`Track::sample`] gives, to float precision (rotations are slerped; see [`crate::anim::slerp`]).
    /// Any time order works; forward playback with one cache per clip is the fast case.
    pub fn sample(
        &self,
        time: f32,
        cache: &mut SamplingCache,
        out: &mut [Transform],
    ) -> Result<()> {
        match &self.form {
            Form::Packed(packed) => {
                if cache.cursors.len() != packed.timeline_count() {
                    *cache = SamplingCache::new(self);
                }
                self.check_joint_count(out.len())?;
                packed.sample(time, &mut cache.cursors, &mut cache.spans, out);
                Ok(())
            }
            Form::Compressed(c) => c.sample(time, out),
        }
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
                format!(
                    "has {joint_count} joints, clip '{}' animates joint {}",
                    self.name,
                    self.joint_span - 1
                ),
            ));
        }
        Ok(())
    }
}
