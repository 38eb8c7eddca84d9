//! Transforms, dual quaternions and the small numeric helpers the rest of the crate shares.

mod dual_quat;
mod transform;

pub use dual_quat::DualQuat;
pub use transform::Transform;
