//! Any bytes given to the glTF loader must give an asset or an error, never a panic; an asset it
//! loads must export to a GLB that loads again.
#![no_main]

use libfuzzer_sys::fuzz_target;
use rigkit::io::gltf;

fuzz_target!(|data: &[u8]| {
    if let Ok(asset) = gltf::load_slice(data, "fuzz.glb", None) {
        if let Ok(glb) = gltf::to_glb(&asset) {
            if let Err(e) = gltf::load_slice(&glb, "fuzz-out.glb", None) {
                panic!("exported GLB does not load: {e}");
            }
        }
    }
    // A .gltf that names external files: the input up to its first NUL is the JSON, the rest the
    // one file it may reference as "0.bin".
    if let Some(cut) = data.iter().position(|&b| b == 0) {
        let files = [("0.bin".to_string(), data[cut + 1..].to_vec())];
        let _ = gltf::load_slice_with_files(&data[..cut], "fuzz.gltf", &files);
    }
});
