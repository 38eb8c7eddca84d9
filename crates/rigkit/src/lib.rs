//! rigkit: character animation from the skeleton to the crowd.
//!
//! The crate is a set of plain functions and small structs over caller-owned slices, in the style
//! of ozz-animation's jobs: load an [`io::Asset`], sample a [`anim::Clip`] into a local pose,
//! run [`pose::local_to_model`], build a [`skin::palette`] and deform with [`skin`]'s deformers.
//! Conventions: f32, right-handed, Y up, metres, seconds (glTF's).

pub mod anim;
pub mod crowd;
pub mod error;
pub mod ik;
pub mod io;
pub mod math;
pub mod motion;
pub mod perf;
pub mod pose;
pub mod procedural;
pub mod rng;
pub mod skeleton;
pub mod skin;
pub mod synth;

pub use error::{Error, Result};
pub use math::{DualQuat, Transform};
pub use skeleton::{JointDef, Skeleton};
