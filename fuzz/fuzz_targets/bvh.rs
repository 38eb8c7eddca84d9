//! Any text: `rigkit::io::bvh::parse` returns Ok or Err, never panics; whatever parses is
//! written back and must parse again with the same joints and frames.
#![no_main]

use libfuzzer_sys::fuzz_target;
use rigkit::io::bvh;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let Ok(asset) = bvh::parse(&text, "fuzz.bvh", 1.0) else { return };
    let Some(layout) = &asset.bvh else { panic!("a BVH asset without its layout") };
    let mut out = Vec::new();
    // Export may refuse exotic channel lists (repeated rotation axes); it must not panic.
    if bvh::write(&asset.skeleton, asset.clips.first(), layout, &mut out).is_err() {
        return;
    }
    let written = String::from_utf8(out).expect("the writer writes UTF-8");
    let back = match bvh::parse(&written, "fuzz-out.bvh", 1.0) {
        Ok(back) => back,
        Err(e) => panic!("written file does not parse: {e}\n{written}"),
    };
    assert_eq!(back.skeleton.names(), asset.skeleton.names());
    assert_eq!(back.bvh.as_ref().map(|l| l.frame_count), Some(layout.frame_count));
});
