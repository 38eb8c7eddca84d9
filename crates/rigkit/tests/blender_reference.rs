//! rigkit's LBS and DQS against Blender 5.0's Armature modifier (reference/blender/: the outputs
//! were written by `blender_skin.py`, which is beside them, from Blender's own glTF import and
//! animation evaluation). Every case must match to 1e-5 of the reference's bounding-box diagonal.

mod common;

use std::path::{Path, PathBuf};

use rigkit::anim::SamplingCache;
use rigkit::io::{self, LoadOptions};
use rigkit::skin::Method;
use serde_json::Value;

const TOLERANCE: f64 = 1e-5;

fn blender_dir() -> PathBuf {
    common::project_root().join("reference/blender")
}

fn positions(mesh: &Value) -> Vec<[f64; 3]> {
    let rows = mesh["positions"].as_array().expect("positions array");
    rows.iter()
        .map(|p| {
            let c: Vec<f64> = p.as_array().expect("vertex").iter().map(|x| x.as_f64().expect("number")).collect();
            [c[0], c[1], c[2]]
        })
        .collect()
}

fn bbox_diagonal(points: &[[f64; 3]]) -> f64 {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in points {
        for c in 0..3 {
            lo[c] = lo[c].min(p[c]);
            hi[c] = hi[c].max(p[c]);
        }
    }
    (0..3).map(|c| (hi[c] - lo[c]).powi(2)).sum::<f64>().sqrt()
}

/// Skins `model` at every case of the Blender output `reference` and returns the largest error
/// relative to the bounding-box diagonal; panics with the case when one exceeds the tolerance.
fn check(model: &Path, reference: &str, method: Method) -> f64 {
    let text = std::fs::read_to_string(blender_dir().join(reference)).expect("reference output");
    let doc: Value = serde_json::from_str(&text).expect("reference JSON");
    let asset = io::load(model, &LoadOptions::default()).expect("load model");
    let clip = &asset.clips[0];
    let mut worst = 0.0f64;
    for case in doc["cases"].as_array().expect("cases") {
        let time = case["time"].as_f64().expect("time") as f32;
        if let Some(name) = case["clip"].as_str() {
            assert_eq!(name, clip.name, "{reference}: clip");
        }
        let mut local = asset.skeleton.rest_pose().to_vec();
        clip.sample(time, &mut SamplingCache::new(clip), &mut local).expect("sample");
        let skinned = asset.skin_meshes(&local, method).expect("skin");
        let expected = case["meshes"].as_array().expect("meshes");
        assert_eq!(skinned.len(), expected.len(), "{reference} t={time}: skinned primitive count");
        let all: Vec<[f64; 3]> = expected.iter().flat_map(positions).collect();
        let diagonal = bbox_diagonal(&all);
        for (ours, theirs) in skinned.iter().zip(expected) {
            let mesh = &asset.meshes[ours.mesh];
            assert_eq!(mesh.name, theirs["node"].as_str().expect("node"), "{reference} t={time}: node");
            assert_eq!(mesh.mesh as u64, theirs["mesh"].as_u64().expect("mesh"), "{reference}: mesh index");
            assert_eq!(mesh.primitive as u64, theirs["primitive"].as_u64().expect("primitive"), "{reference}: primitive");
            let theirs = positions(theirs);
            assert_eq!(ours.positions.len(), theirs.len(), "{reference} t={time}: vertex count of '{}'", mesh.name);
            let (mut max, mut at) = (0.0f64, 0);
            for (i, (p, q)) in ours.positions.iter().zip(&theirs).enumerate() {
                let d = ((p.x as f64 - q[0]).powi(2) + (p.y as f64 - q[1]).powi(2) + (p.z as f64 - q[2]).powi(2)).sqrt();
                if d > max {
                    (max, at) = (d, i);
                }
            }
            assert!(
                max <= TOLERANCE * diagonal,
                "{reference} t={time} '{}': vertex {at} is {:?} in rigkit, {:?} in Blender ({max:.3e} = {:.3e} x diagonal)",
                mesh.name,
                ours.positions[at],
                theirs[at],
                max / diagonal
            );
            worst = worst.max(max / diagonal);
        }
    }
    eprintln!("{reference}: max error {worst:.2e} x bbox diagonal");
    worst
}

#[test]
fn cylinder_bend_twist_lbs_matches_blender() {
    check(&blender_dir().join("cylinder_twist.glb"), "cylinder_lbs.json", Method::Linear);
}

#[test]
fn cylinder_bend_twist_dqs_matches_blender() {
    check(&blender_dir().join("cylinder_twist.glb"), "cylinder_dqs.json", Method::DualQuat);
}

#[test]
fn cesium_man_lbs_matches_blender() {
    if let Some(model) = common::data_file("gltf/CesiumMan.glb") {
        check(&model, "CesiumMan_lbs.json", Method::Linear);
    }
}

#[test]
fn cesium_man_dqs_matches_blender() {
    if let Some(model) = common::data_file("gltf/CesiumMan.glb") {
        check(&model, "CesiumMan_dqs.json", Method::DualQuat);
    }
}
