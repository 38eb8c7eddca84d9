//! rigkit: character animation from the skeleton to the crowd.
//!
//! The crate is a set of plain functions and small structs over caller-owned slices, in the style
//! of ozz-animation's jobs: load an [`Asset`] with [`io::load`], sample a [`anim::Clip`] into a local pose,
//! run [`pose::local_to_model`], build a [`skin::palette`] and deform with [`skin`]'s deformers.
//! Conventions: f32, right-handed, Y up, metres, seconds (glTF's).

#![deny(unsafe_op_in_unsafe_fn)]
#![warn(missing_docs)]

pub mod anim;
pub mod asset;
pub mod convert;
pub mod cpu;
pub mod crowd;
pub mod error;
pub mod expressive;
pub mod ik;
pub mod io;
pub mod math;
pub mod motion;
pub mod pose;
pub mod procedural;
pub mod retarget;
pub mod rng;
pub mod skeleton;
pub mod skin;
pub(crate) mod threads;

pub use asset::Asset;
pub use error::{Error, Result};
pub use math::{DualQuat, Transform};
pub use skeleton::{JointDef, Skeleton};
