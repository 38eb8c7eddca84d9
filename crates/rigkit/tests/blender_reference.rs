//! rigkit's LBS and DQS against Blender 5.0's Armature modifier (reference/blender/: the outputs
//! were written by `blender_skin.py`, which is beside them, from Blender's own glTF import and
//! animation evaluation). Every case must match to 1e-5 of the reference's bounding-box diagonal.
//!
//! One exclusion, for DQS only: a vertex blending two joints whose rotations are 180 degrees
//! apart (their quaternions orthogonal, as the cylinder's mid and end joints at t = 1 s) has no
//! defined DQS result: the hemisphere test sees a dot product of zero and rounding noise picks
//! the arc. Such vertices are skipped and counted; the cylinder at t = 0.5 s checks them all.

mod common;

use std::path::{Path, PathBuf};

use glam::Affine3A;
use rigkit::anim::SamplingCache;
use rigkit::io::{self, LoadOptions};
use rigkit::skin::Method;
use serde_json::Value;

const TOLERANCE: f64 = 1e-5;
/// |q_a . q_b| below this makes a DQS blend of joints a and b ambiguous (rotations ~180 degrees apart).
const HEMISPHERE_TIE: f32 = 1e-3;

fn blender_dir() -> PathBuf {
    common::project_root().join("reference/blender")
}

fn positions(mesh: &Value) -> Vec<[f64; 3]> {
    let rows = mesh["positions"].as_array().expect("positions array");
    rows.iter()
        .map(|p| {
            let c: Vec<f64> = p
                .as_array()
                .expect("vertex")
                .iter()
                .map(|x| x.as_f64().expect("number"))
                .collect();
            [c[0], c[1], c[2]]
        })
        .collect()
}

/// Per vertex of `mesh`: does it blend two palette rotations that are ~180 degrees apart?
fn hemisphere_ties(
    asset: &io::Asset,
    mesh: &rigkit::skin::SkinnedMesh,
    local: &[rigkit::math::Transform],
) -> Vec<bool> {
    let mut model = vec![Affine3A::IDENTITY; local.len()];
    rigkit::pose::local_to_model(&asset.skeleton, local, &mut model).expect("FK");
    let skin = &asset.skins[mesh.skin.expect("skinned")];
    let mut palette = vec![Affine3A::IDENTITY; skin.len()];
    rigkit::skin::palette(skin, &model, &mut palette).expect("palette");
    let rotations: Vec<_> = palette
        .iter()
        .map(|m| m.to_scale_rotation_translation().1)
        .collect();
    let (joints, weights, width) = (
        mesh.influences.joints(),
        mesh.influences.weights(),
        mesh.influences.width(),
    );
    (0..mesh.vertex_count())
        .map(|v| {
            let used: Vec<usize> = (v * width..(v + 1) * width)
                .filter(|&k| weights[k] > 0.0)
                .map(|k| joints[k] as usize)
                .collect();
            used.iter().any(|&a| {
                used.iter()
                    .any(|&b| rotations[a].dot(rotations[b]).abs() < HEMISPHERE_TIE)
            })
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

/// Skins `model` at every case of the Blender output `reference`; panics with the case when one
/// exceeds the tolerance. Returns the largest error relative to the bounding-box diagonal and the
/// number of vertices skipped as DQS hemisphere ties.
fn check(model: &Path, reference: &str, method: Method) -> (f64, usize) {
    check_with(model, reference, method, &LoadOptions::default(), |_| {
        TOLERANCE
    })
}

/// [`check`] with the clips loaded by `options`, and the tolerance (relative to the bounding-box
/// diagonal) a function of that diagonal.
fn check_with(
    model: &Path,
    reference: &str,
    method: Method,
    options: &LoadOptions,
    tolerance: impl Fn(f64) -> f64,
) -> (f64, usize) {
    let text = std::fs::read_to_string(blender_dir().join(reference)).expect("reference output");
    let doc: Value = serde_json::from_str(&text).expect("reference JSON");
    let asset = io::load(model, options).expect("load model");
    let clip = &asset.clips[0];
    let mut worst = 0.0f64;
    let mut skipped = 0;
    for case in doc["cases"].as_array().expect("cases") {
        let time = case["time"].as_f64().expect("time") as f32;
        if let Some(name) = case["clip"].as_str() {
            assert_eq!(name, clip.name, "{reference}: clip");
        }
        let mut local = asset.skeleton.rest_pose().to_vec();
        clip.sample(time, &mut SamplingCache::new(clip), &mut local)
            .expect("sample");
        let skinned = asset.skin_meshes(&local, method).expect("skin");
        let expected = case["meshes"].as_array().expect("meshes");
        assert_eq!(
            skinned.len(),
            expected.len(),
            "{reference} t={time}: skinned primitive count"
        );
        let all: Vec<[f64; 3]> = expected.iter().flat_map(positions).collect();
        let diagonal = bbox_diagonal(&all);
        for (ours, theirs) in skinned.iter().zip(expected) {
            let mesh = &asset.meshes[ours.mesh];
            assert_eq!(
                mesh.name,
                theirs["node"].as_str().expect("node"),
                "{reference} t={time}: node"
            );
            assert_eq!(
                mesh.mesh as u64,
                theirs["mesh"].as_u64().expect("mesh"),
                "{reference}: mesh index"
            );
            assert_eq!(
                mesh.primitive as u64,
                theirs["primitive"].as_u64().expect("primitive"),
                "{reference}: primitive"
            );
            let theirs = positions(theirs);
            assert_eq!(
                ours.positions.len(),
                theirs.len(),
                "{reference} t={time}: vertex count of '{}'",
                mesh.name
            );
            let ties = match method {
                Method::DualQuat => hemisphere_ties(&asset, mesh, &local),
                _ => vec![false; theirs.len()],
            };
            skipped += ties.iter().filter(|&&t| t).count();
            let (mut max, mut at) = (0.0f64, 0);
            for (i, (p, q)) in ours
                .positions
                .iter()
                .zip(&theirs)
                .enumerate()
                .filter(|&(i, _)| !ties[i])
            {
                let d = ((p.x as f64 - q[0]).powi(2)
                    + (p.y as f64 - q[1]).powi(2)
                    + (p.z as f64 - q[2]).powi(2))
                .sqrt();
                if d > max {
                    (max, at) = (d, i);
                }
            }
            assert!(
                max <= tolerance(diagonal) * diagonal,
                "{reference} t={time} '{}': vertex {at} is {:?} in rigkit, {:?} in Blender ({max:.3e} = {:.3e} x diagonal)",
                mesh.name,
                ours.positions[at],
                theirs[at],
                max / diagonal
            );
            worst = worst.max(max / diagonal);
        }
    }
    eprintln!("{reference}: max error {worst:.2e} x bbox diagonal, {skipped} hemisphere-tie vertices skipped");
    (worst, skipped)
}

#[test]
fn cylinder_bend_twist_lbs_matches_blender() {
    check(
        &blender_dir().join("cylinder_twist.glb"),
        "cylinder_lbs.json",
        Method::Linear,
    );
}

#[test]
fn cylinder_bend_twist_dqs_matches_blender() {
    let (_, skipped) = check(
        &blender_dir().join("cylinder_twist.glb"),
        "cylinder_dqs.json",
        Method::DualQuat,
    );
    // At t = 1 s the mid/end blend region (0.5 < y < 0.9: 40 of the 100 rings) is a tie; at 0.5 s nothing is.
    assert_eq!(skipped, 4000, "hemisphere-tie vertices");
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
        assert_eq!(
            check(&model, "CesiumMan_dqs.json", Method::DualQuat).1,
            0,
            "no hemisphere ties expected"
        );
    }
}

/// CesiumMan with its clip loaded compressed within 0.1 mm at 3 cm (`rigkit --clip-error
/// 0.0001`): Blender's vertices within the bound carried to the vertices' distance, taken as the
/// model's size: a joint within `e` at points `s` from it moves a vertex `d` from it by about
/// `e (1 + d / s)`, so the tolerance is `e (1 + diagonal / s)`, plus the uncompressed tolerance.
#[test]
fn cesium_man_lbs_matches_blender_with_compressed_clips() {
    let Some(model) = common::data_file("gltf/CesiumMan.glb") else {
        return;
    };
    let c = rigkit::anim::CompressOptions::METRES;
    let options = LoadOptions {
        clips: rigkit::io::ClipStorage::Compressed(c),
        ..Default::default()
    };
    let bound = |diagonal: f64| {
        TOLERANCE + c.precision as f64 * (1.0 + diagonal / c.shell_distance as f64) / diagonal
    };
    let (worst, _) = check_with(
        &model,
        "CesiumMan_lbs.json",
        Method::Linear,
        &options,
        bound,
    );
    eprintln!(
        "CesiumMan compressed within {} m at {} m: worst {worst:.2e} x diagonal",
        c.precision, c.shell_distance
    );
}
