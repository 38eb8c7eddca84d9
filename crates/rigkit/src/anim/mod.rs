//! Keyframe animation: tracks, clips and their sampling.

mod clip;
mod track;

pub use clip::{Clip, SamplingCache};
pub use track::{slerp, Interpolation, Keyable, Track};
