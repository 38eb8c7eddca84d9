//! Any bytes given to the FBX loader must give an asset or an error, never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = rigkit::io::fbx::parse("fuzz.fbx", data, &rigkit::io::fbx::FbxOptions::default());
});
