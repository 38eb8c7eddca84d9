//! rigkit for the browser: a [`Scene`] (a loaded or built asset with its playback, IK and
//! skinning buffers, loaded with the [`Files`] opened beside it), a [`Crowd`] and a [`MotionMatcher`] (motion matching stepped per frame), exchanging flat `f32`/`u32` typed arrays with JavaScript.
//!
//! The core's rayon calls run on the calling thread here: rayon falls back to the current thread
//! on targets without threads, so the core needs no wasm-specific code.

mod crowd;
mod expressive;
mod files;
mod motion;
mod scene;
mod weights;

pub use crowd::Crowd;
pub use files::{gltf_external_uris, Files};
pub use motion::MotionMatcher;
pub use scene::Scene;

use wasm_bindgen::JsError;

/// rigkit's error as a JavaScript `Error` carrying the same message.
fn js(e: rigkit::Error) -> JsError {
    JsError::new(&e.to_string())
}
