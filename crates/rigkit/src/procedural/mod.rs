//! Characters, shapes and motions built by code: test subjects whose right answer is known, and
//! examples and benchmarks that need no asset.

mod cylinder;
mod humanoid;
mod walk;

pub use cylinder::Cylinder;
pub use humanoid::{humanoid, twisted_arm_pose, Character, HumanoidDetail};
pub use walk::walk_cycle;
