//! Any bytes given to the glTF loader must give an asset or an error, never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = rigkit::io::gltf::load_slice(data, "fuzz.glb", None);
});
