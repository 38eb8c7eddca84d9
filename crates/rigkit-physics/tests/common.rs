//! Shared by the integration tests: the data folder and the models every test drops.

#![allow(dead_code)]

use std::path::PathBuf;

use rigkit::io::{Asset, LoadOptions};

/// The workspace root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The shared data folder (RIGKIT_DATA, else ../shared/data beside the workspace); None with a
/// `SKIP:` line when it is missing, a panic under CI=true.
pub fn data_dir() -> Option<PathBuf> {
    let dir = match std::env::var_os("RIGKIT_DATA") {
        Some(d) => PathBuf::from(d),
        None => root().join("../shared/data"),
    };
    if dir.is_dir() {
        return Some(dir);
    }
    if std::env::var("CI").is_ok_and(|v| v == "true") {
        panic!(
            "RIGKIT_DATA folder {} is missing, and CI=true requires it",
            dir.display()
        );
    }
    println!(
        "SKIP: real data folder {} not found (set RIGKIT_DATA)",
        dir.display()
    );
    None
}

/// The procedural humanoid as an asset.
pub fn procedural() -> Asset {
    rigkit::procedural::humanoid(Default::default())
        .expect("procedural humanoid")
        .into_asset("procedural")
}

/// The shared humanoids and the Fox, by short name (the procedural one always).
pub fn models() -> Vec<(String, Asset)> {
    let mut out = vec![("procedural".to_string(), procedural())];
    if let Some(dir) = data_dir() {
        for f in [
            "gltf/CesiumMan.glb",
            "gltf/RiggedFigure.glb",
            "gltf/KayKit_Knight.glb",
            "collada/gz_walk_human.dae",
            "gltf/Fox.glb",
        ] {
            let path = dir.join(f);
            let asset = rigkit::io::load(&path, &LoadOptions::default())
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            out.push((f.to_string(), asset));
        }
    }
    out
}
