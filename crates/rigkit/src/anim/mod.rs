//! Keyframe animation: tracks, clips and their sampling; layers over them (blending, additive
//! layers, masks, crossfades, root motion). Tools that build clips ahead of playback are in
//! [`offline`].

mod additive;
mod blend;
#[cfg(target_arch = "x86_64")]
mod blend_avx2;
mod blend_space;
mod clip;
pub mod compressed;
mod compressed_decode;
mod crossfade;
mod easing;
mod mask;
pub mod offline;
mod packed;
mod playback;
mod root_motion;
mod state_machine;
mod sync;
mod track;

pub use additive::{apply_additive, delta};
// The offline tools keep their old paths too.
pub use blend::{blend, Layer, DEFAULT_THRESHOLD};
pub use blend_space::{BlendSpace1D, BlendSpace2D, Sample1D, Sample2D};
pub use clip::{Clip, SamplingCache};
pub use compressed::{CompressOptions, CompressedClip};
pub use crossfade::{Crossfade, CrossfadeOptions};
pub use easing::Easing;
pub use mask::JointMask;
pub use offline::{bake, key_count, make_additive, reduce, Fit, Reduction};
pub use playback::Playback;
pub use root_motion::{Planar, RootMotion};
pub use state_machine::{
    Condition, Contribution, Motion, StateDef, StateMachine, StateMachineDef, SyncMode,
    TransitionDef,
};
pub use sync::{touch_downs, PhaseMap};
pub use track::{slerp, Interpolation, Keyable, Track};
