//! Characters and motions built by code, so that examples, tests and benchmarks need no asset.

mod humanoid;
mod walk;

pub use humanoid::{humanoid, twisted_arm_pose, Character, HumanoidDetail};
pub use walk::walk_cycle;
