//! The test rigs of `tests/rigs/` (built in code) are the committed GLB files, and they load.
//! `RIGKIT_WRITE_RIGS=1 cargo test -p rigkit --test retarget_rigs` rewrites the files.

mod rigs;

use std::path::PathBuf;

fn dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/rigs")
}

#[test]
fn test_rigs_are_the_committed_files() {
    let write = std::env::var("RIGKIT_WRITE_RIGS").is_ok_and(|v| v == "1");
    for (name, bytes) in rigs::build() {
        let path = dir().join(name);
        if write {
            std::fs::write(&path, &bytes).unwrap();
        }
        let committed = std::fs::read(&path).unwrap_or_default();
        assert!(
            committed == bytes,
            "{name}: the committed file differs from what tests/rigs builds (RIGKIT_WRITE_RIGS=1 rewrites it)"
        );
        let asset = rigkit::io::gltf::load_slice(&bytes, name, None).unwrap();
        assert!(asset.clips.len() == 2, "{name}: clips");
        eprintln!(
            "{name}: {} nodes, {} meshes, clip start {:.2}",
            asset.skeleton.len(),
            asset.meshes.len(),
            asset.clips[0].start()
        );
    }
}
