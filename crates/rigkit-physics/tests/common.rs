//! Shared by the integration tests: the data folder and the models every test drops.

#![allow(dead_code)]

use rigkit::io::{Asset, LoadOptions};

// The one `RIGKIT_DATA` lookup of the workspace, shared with rigkit's tests and the benches.
#[path = "../../rigkit-bench/src/data.rs"]
mod data;
#[allow(unused_imports)] // each test uses some of them
pub use data::{data_dir, project_root as root};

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
