//! Any text given to the Collada loader must give an asset or an error, never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = rigkit::io::collada::parse("fuzz.dae", text, "fuzz");
    }
});
