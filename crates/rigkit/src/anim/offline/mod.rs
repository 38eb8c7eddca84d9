//! Offline tools: clips built or rewritten ahead of playback (key reduction, baking sampled poses,
//! additive clips), as ozz-animation keeps `animation/offline/` apart from its runtime. Nothing
//! here runs per frame.

mod additive;
mod bake;
mod reduce;

pub use additive::make_additive;
pub use bake::bake;
pub use reduce::{key_count, reduce, Fit, Reduction};
