//! Making new motion from existing motion: retargeting between skeletons.

pub mod retarget;
