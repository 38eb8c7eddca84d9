//! `rigkit weights` and `rigkit skin --method cor` on a shared model: the rebound file loads with
//! the new weights and everything else kept, a PNG per bone, the per-mesh report, and named
//! errors for bad arguments.

mod support;

use std::path::PathBuf;

use support::{rigkit, temp};

fn data(relative: &str) -> Option<PathBuf> {
    let dir = match std::env::var_os("RIGKIT_DATA") {
        Some(d) => PathBuf::from(d),
        None => PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data"),
    };
    if dir.is_dir() {
        return Some(dir.join(relative));
    }
    assert!(
        std::env::var("CI").map_or(true, |v| v != "true"),
        "RIGKIT_DATA {} is missing and CI=true requires it",
        dir.display()
    );
    println!("SKIP: no data folder at {}", dir.display());
    None
}

#[test]
fn weights_rebinds_every_skinned_mesh_and_draws_each_bone() {
    let Some(model) = data("gltf/CesiumMan.glb") else {
        return;
    };
    let out = temp("rebound.glb");
    let pictures = temp("bones");
    let run = rigkit(&[
        "weights",
        model.to_str().unwrap(),
        "--method",
        "heat",
        "--max-influences",
        "3",
        "--out",
        out.to_str().unwrap(),
        "--pictures",
        pictures.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert!(
        stdout.contains("3273 vertices: 3273 by heat") && stdout.contains("0 by distance fallback"),
        "{stdout}"
    );
    let original = rigkit::io::load(&model, &Default::default()).unwrap();
    let rebound = rigkit::io::load(&out, &Default::default()).unwrap();
    assert_eq!(rebound.meshes.len(), original.meshes.len());
    assert_eq!(rebound.clips.len(), original.clips.len());
    assert_eq!(rebound.skeleton.len(), original.skeleton.len());
    let m = &rebound.meshes[0];
    assert_eq!(m.positions, original.meshes[0].positions);
    assert_ne!(m.influences, original.meshes[0].influences);
    // Three influences were asked; the writer pads to sets of four with zero weights.
    let w = m.influences.width();
    assert!(m
        .influences
        .weights()
        .chunks_exact(w)
        .all(|c| c[3..].iter().all(|&x| x == 0.0)));
    let pngs = std::fs::read_dir(&pictures).unwrap().count();
    assert_eq!(pngs, original.skins[0].joints.len());

    // CoR skinning of the rebound file.
    let posed = temp("posed_cor.obj");
    let run = rigkit(&[
        "skin",
        out.to_str().unwrap(),
        "--clip",
        "0",
        "--time",
        "0.5",
        "--method",
        "cor",
        "--out",
        posed.to_str().unwrap(),
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert!(std::fs::metadata(&posed).unwrap().len() > 1000);
}

#[test]
fn weights_refuses_bad_arguments_by_name() {
    let Some(model) = data("gltf/CesiumMan.glb") else {
        return;
    };
    let png = temp("rebound.png");
    let run = rigkit(&[
        "weights",
        model.to_str().unwrap(),
        "--out",
        png.to_str().unwrap(),
    ]);
    assert_eq!(run.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&run.stderr).contains("expected a .glb or .gltf"));
    assert!(!png.exists());
    let glb = temp("k0.glb");
    let run = rigkit(&[
        "weights",
        model.to_str().unwrap(),
        "--max-influences",
        "0",
        "--out",
        glb.to_str().unwrap(),
    ]);
    assert_eq!(run.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&run.stderr).contains("--max-influences"));
    assert!(!glb.exists());
}
