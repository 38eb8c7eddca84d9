//! BVH motion capture: import and export.
//!
//! Conventions (the same as bvhio's and Blender's importers; `tests/bvh_import.rs` checks FK
//! positions against both on the shared CMU files):
//! - Axes are kept as the file has them (BVH files are Y-up in practice); units are multiplied by
//!   the caller's `scale` and never guessed (CMU files are in inches/0.45, roughly 1/0.056 m).
//! - A joint's rest transform is its OFFSET with identity rotation.
//! - A joint's rotation is the product of its rotation channels in the order they are listed
//!   (`Zrotation Xrotation Yrotation` is `Rz * Rx * Ry`, intrinsic), angles in degrees.
//! - Position channels replace the matching OFFSET component for that frame (they are the joint's
//!   local translation, not added to the OFFSET). bvhio does this for every joint; Blender's
//!   importer sets the pose location to the channel values minus the OFFSET, the same thing.
//! - End Sites become joints without channels named `<parent>_End` (made unique if needed); the
//!   layout remembers them so that [`write()`] writes them back as `End Site`.
//! - Frame `f` is keyed at [`BvhLayout::time_of_frame`]`(f)` = `f * frame_time`, linear interpolation.

mod euler;
mod read;
mod write;

pub use read::{load, parse};
pub use write::{save, save_asset, write};

use crate::anim::Clip;
use crate::error::{Error, Result};
use crate::skeleton::Skeleton;

/// One BVH channel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Channel {
    /// Translation along X.
    Xposition,
    /// Translation along Y.
    Yposition,
    /// Translation along Z.
    Zposition,
    /// Rotation about X, degrees.
    Xrotation,
    /// Rotation about Y, degrees.
    Yrotation,
    /// Rotation about Z, degrees.
    Zrotation,
}

impl Channel {
    /// The name as written in a CHANNELS line.
    pub fn name(self) -> &'static str {
        match self {
            Channel::Xposition => "Xposition",
            Channel::Yposition => "Yposition",
            Channel::Zposition => "Zposition",
            Channel::Xrotation => "Xrotation",
            Channel::Yrotation => "Yrotation",
            Channel::Zrotation => "Zrotation",
        }
    }

    /// Reads a channel name (ASCII case is ignored, as several exporters differ in it).
    pub fn from_name(name: &str) -> Option<Channel> {
        [
            Channel::Xposition,
            Channel::Yposition,
            Channel::Zposition,
            Channel::Xrotation,
            Channel::Yrotation,
            Channel::Zrotation,
        ]
        .into_iter()
        .find(|c| c.name().eq_ignore_ascii_case(name))
    }

    /// Axis index (0 = X, 1 = Y, 2 = Z).
    pub fn axis(self) -> usize {
        match self {
            Channel::Xposition | Channel::Xrotation => 0,
            Channel::Yposition | Channel::Yrotation => 1,
            Channel::Zposition | Channel::Zrotation => 2,
        }
    }

    /// Whether the channel is a rotation.
    pub fn is_rotation(self) -> bool {
        matches!(
            self,
            Channel::Xrotation | Channel::Yrotation | Channel::Zrotation
        )
    }
}

/// What a BVH file says beyond skeleton and clip: each joint's channels, which joints are End
/// Sites, and the frame timing. Indexed by skeleton joint (BVH order is already parents-first,
/// so skeleton order is file order).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BvhLayout {
    /// Seconds between frames.
    pub frame_time: f32,
    /// Frames in the file's MOTION section.
    pub frame_count: usize,
    /// Per joint, its channels in file order (empty for End Sites).
    pub channels: Vec<Vec<Channel>>,
    /// Per joint, `true` when it was an `End Site` (written back as one).
    pub end_sites: Vec<bool>,
}

/// Root channels used when a skeleton has no BVH layout.
const DEFAULT_ROOT_CHANNELS: [Channel; 6] = [
    Channel::Xposition,
    Channel::Yposition,
    Channel::Zposition,
    Channel::Zrotation,
    Channel::Xrotation,
    Channel::Yrotation,
];

impl BvhLayout {
    /// Key time of frame `f`; the importer keys frames at exactly these times.
    pub fn time_of_frame(&self, frame: usize) -> f32 {
        (frame as f64 * self.frame_time as f64) as f32
    }

    /// Number of values on one frame line.
    pub fn channel_count(&self) -> usize {
        self.channels.iter().map(Vec::len).sum()
    }

    /// A layout for a skeleton that has none (e.g. read from glTF): roots and joints whose
    /// translation `clip` animates get `Xposition Yposition Zposition`, every joint gets
    /// `Zrotation Xrotation Yrotation`, no End Sites; frames every `frame_time` seconds over the
    /// clip's range (one frame without a clip).
    pub fn for_skeleton(
        skeleton: &Skeleton,
        clip: Option<&Clip>,
        frame_time: f32,
    ) -> Result<BvhLayout> {
        if !(frame_time.is_finite() && frame_time > 0.0) {
            return Err(Error::invalid(
                "frame time",
                format!("{frame_time} is not a positive number of seconds"),
            ));
        }
        let mut moves = vec![false; skeleton.len()];
        if let Some(clip) = clip {
            clip.check_joint_count(skeleton.len())?;
            clip.translations()
                .iter()
                .for_each(|t| moves[t.joint as usize] = true);
        }
        let channels = (0..skeleton.len())
            .map(|j| {
                let with_position = skeleton.parent(j).is_none() || moves[j];
                DEFAULT_ROOT_CHANNELS[if with_position { 0 } else { 3 }..].to_vec()
            })
            .collect();
        let frames = clip.map_or(0.0, |c| {
            (c.duration() as f64 / frame_time as f64 + 1e-6).floor()
        }) + 1.0;
        if frames > u32::MAX as f64 {
            return Err(Error::invalid(
                "frame time",
                format!("{frame_time} s gives {frames} frames"),
            ));
        }
        Ok(BvhLayout {
            frame_time,
            frame_count: frames as usize,
            channels,
            end_sites: vec![false; skeleton.len()],
        })
    }

    /// Checks that the layout fits `skeleton`: one entry per joint, End Sites are leaves
    /// without channels, and a positive frame time.
    pub fn check(&self, skeleton: &Skeleton) -> Result<()> {
        let n = skeleton.len();
        if self.channels.len() != n || self.end_sites.len() != n {
            return Err(Error::invalid(
                "BVH layout",
                format!(
                    "has {} channel lists and {} End Site flags for a skeleton of {n} joints",
                    self.channels.len(),
                    self.end_sites.len()
                ),
            ));
        }
        if !(self.frame_time.is_finite() && self.frame_time > 0.0) {
            return Err(Error::invalid(
                "BVH layout",
                format!("frame time {} is not positive", self.frame_time),
            ));
        }
        for j in 0..n {
            if !self.end_sites[j] {
                continue;
            }
            let has_child = (j + 1..n).any(|c| skeleton.parent(c) == Some(j));
            let element = || format!("BVH layout: joint '{}'", skeleton.name(j));
            if !self.channels[j].is_empty() {
                return Err(Error::invalid(element(), "is an End Site but has channels"));
            }
            if has_child || skeleton.parent(j).is_none() {
                return Err(Error::invalid(
                    element(),
                    "is an End Site but is not a leaf below a joint",
                ));
            }
        }
        Ok(())
    }
}
