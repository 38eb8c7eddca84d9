//! glTF export round trip: every shared glTF model, exported (GLB, and .gltf for the .gltf file)
//! and read back, skins to the same positions at three times of every clip (to 1e-6 of the
//! bounding-box diagonal), with the same skeleton, clips, materials and UVs. The reference is the
//! original file as the importer reads it (checked against three.js in gltf_import.rs and
//! reference/threejs); the Khronos validator run is `make test-gltf-validator`.

mod common;

use rigkit::io::{self, gltf, Asset, LoadOptions};
use rigkit::skin::Method;

const MODELS: [&str; 7] = [
    "CesiumMan.glb",
    "Fox.glb",
    "KayKit_Knight.glb",
    "RecursiveSkeletons.glb",
    "RiggedFigure.glb",
    "RiggedSimple.glb",
    "SimpleSkin.gltf",
];

fn diagonal(a: &Asset) -> f32 {
    let rest = a
        .skin_meshes(a.skeleton.rest_pose(), Method::Linear)
        .unwrap();
    let (mut lo, mut hi) = (
        glam::Vec3::splat(f32::INFINITY),
        glam::Vec3::splat(f32::NEG_INFINITY),
    );
    for p in rest.iter().flat_map(|s| &s.positions) {
        lo = lo.min(*p);
        hi = hi.max(*p);
    }
    (hi - lo).length()
}

/// Largest vertex distance between the two assets' skinned meshes over 3 times per clip.
fn worst_difference(a: &Asset, b: &Asset) -> f32 {
    let mut worst = 0.0f32;
    let mut poses = vec![a.skeleton.rest_pose().to_vec()];
    let mut poses_b = vec![b.skeleton.rest_pose().to_vec()];
    for (ca, cb) in a.clips.iter().zip(&b.clips) {
        for k in 0..3 {
            let t = ca.start() + ca.duration() * k as f32 / 2.0;
            poses.push(ca.sample_pose(a.skeleton.rest_pose(), t).unwrap());
            poses_b.push(cb.sample_pose(b.skeleton.rest_pose(), t).unwrap());
        }
    }
    for (pa, pb) in poses.iter().zip(&poses_b) {
        let sa = a.skin_meshes(pa, Method::Linear).unwrap();
        let sb = b.skin_meshes(pb, Method::Linear).unwrap();
        assert_eq!(sa.len(), sb.len());
        for (x, y) in sa.iter().zip(&sb) {
            assert_eq!(x.positions.len(), y.positions.len());
            for (p, q) in x.positions.iter().zip(&y.positions) {
                worst = worst.max(p.distance(*q));
            }
        }
    }
    worst
}

fn round_trip(original: &Asset, bytes: &[u8], name: &str) {
    let back = gltf::load_slice(bytes, name, None).unwrap();
    assert_eq!(back.skeleton.names(), original.skeleton.names(), "{name}");
    assert_eq!(
        back.skeleton.parents(),
        original.skeleton.parents(),
        "{name}"
    );
    assert_eq!(back.clips.len(), original.clips.len(), "{name}");
    for (a, b) in original.clips.iter().zip(&back.clips) {
        assert_eq!(a.name, b.name);
        assert_eq!(a.track_count(), b.track_count(), "{name} clip {}", a.name);
        let kinds = |c: &rigkit::anim::Clip| {
            c.rotations()
                .iter()
                .map(|t| (t.joint, t.interpolation, t.times.len()))
                .collect::<Vec<_>>()
        };
        assert_eq!(kinds(a), kinds(b), "{name} clip {}", a.name);
    }
    assert_eq!(back.meshes.len(), original.meshes.len(), "{name}");
    for (a, b) in original.meshes.iter().zip(&back.meshes) {
        assert_eq!(a.indices, b.indices, "{name}");
        // Weights are normalised again on import, which may move their last bit.
        assert!(
            a.influences.joints() == b.influences.joints(),
            "{name}: joints differ"
        );
        let dw = a
            .influences
            .weights()
            .iter()
            .zip(b.influences.weights())
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f32::max);
        assert!(dw < 1e-6, "{name}: weights differ by {dw}");
        assert!(a.normals == b.normals, "{name}: normals differ");
    }
    // Materials, textures, images (bytes included) and UVs pass through.
    let (ea, eb) = (
        original.extras.as_deref().unwrap(),
        back.extras.as_deref().unwrap(),
    );
    assert_eq!(ea.materials, eb.materials, "{name}");
    assert_eq!(ea.textures, eb.textures, "{name}");
    assert_eq!(ea.samplers, eb.samplers, "{name}");
    assert_eq!(ea.images, eb.images, "{name}");
    assert_eq!(ea.primitives, eb.primitives, "{name}");
    let (diag, worst) = (diagonal(original), worst_difference(original, &back));
    eprintln!("{name}: worst skinned-position difference {worst:.3e} (diagonal {diag:.3})");
    assert!(worst <= 1e-6 * diag, "{name}: {worst} > 1e-6 x {diag}");
}

#[test]
fn every_shared_model_round_trips_through_glb_and_gltf() {
    for model in MODELS {
        let Some(path) = common::data_file(&format!("gltf/{model}")) else {
            return;
        };
        let original = io::load(&path, &LoadOptions::default()).unwrap();
        round_trip(
            &original,
            &gltf::to_glb(&original).unwrap(),
            &format!("{model} as glb"),
        );
        round_trip(
            &original,
            &gltf::to_gltf_json(&original).unwrap(),
            &format!("{model} as gltf"),
        );
    }
}

#[test]
fn bvh_to_glb_keeps_the_motion() {
    let Some(path) = common::data_file("bvh/cmu_09_01_run.bvh") else {
        return;
    };
    let original = io::load(
        &path,
        &LoadOptions {
            bvh_scale: 0.056,
            ..Default::default()
        },
    )
    .unwrap();
    let back = gltf::load_slice(&gltf::to_glb(&original).unwrap(), "run.glb", None).unwrap();
    assert_eq!(back.skeleton.names(), original.skeleton.names());
    let mut world_a = vec![glam::Affine3A::IDENTITY; original.skeleton.len()];
    let mut world_b = world_a.clone();
    let (ca, cb) = (&original.clips[0], &back.clips[0]);
    let mut worst = 0.0f32;
    for k in 0..10 {
        let t = ca.duration() * k as f32 / 9.0;
        let pa = ca.sample_pose(original.skeleton.rest_pose(), t).unwrap();
        let pb = cb.sample_pose(back.skeleton.rest_pose(), t).unwrap();
        rigkit::pose::local_to_model(&original.skeleton, &pa, &mut world_a).unwrap();
        rigkit::pose::local_to_model(&back.skeleton, &pb, &mut world_b).unwrap();
        for (a, b) in world_a.iter().zip(&world_b) {
            worst = worst.max(a.translation.distance(b.translation));
        }
    }
    assert!(worst < 1e-6, "{worst}");
}

#[test]
fn exported_material_json_is_the_files_own() {
    // An independent look at the output: the raw JSON of the written GLB has the file's material
    // array verbatim and an image whose bytes start with the PNG signature.
    let Some(path) = common::data_file("gltf/KayKit_Knight.glb") else {
        return;
    };
    let original = std::fs::read(&path).unwrap();
    let json_of = |glb: &[u8]| -> serde_json::Value {
        let len = u32::from_le_bytes(glb[12..16].try_into().unwrap()) as usize;
        serde_json::from_slice(&glb[20..20 + len]).unwrap()
    };
    let asset = io::load(&path, &LoadOptions::default()).unwrap();
    let out = gltf::to_glb(&asset).unwrap();
    let (a, b) = (json_of(&original), json_of(&out));
    assert_eq!(a["materials"], b["materials"]);
    assert_eq!(a["textures"], b["textures"]);
    let view = &b["bufferViews"][b["images"][0]["bufferView"].as_u64().unwrap() as usize];
    let json_len = u32::from_le_bytes(out[12..16].try_into().unwrap()) as usize;
    let bin = &out[20 + json_len + 8..];
    let start = view["byteOffset"].as_u64().unwrap_or(0) as usize;
    assert!(bin[start..].starts_with(b"\x89PNG"));
}

/// Files the fuzzer's export round trip found: a file without nodes, and a rotation key whose
/// squared length overflows f32; each exports to a GLB that loads again.
#[test]
fn odd_files_export_to_glb_that_loads() {
    let empty = br#"{"asset": {"version": "2.0"}}"#;
    let a = gltf::load_slice(empty, "empty.gltf", None).unwrap();
    let back = gltf::load_slice(&gltf::to_glb(&a).unwrap(), "empty.glb", None).unwrap();
    assert_eq!(back.skeleton.len(), 0);

    let mut bin = Vec::new();
    for t in [0.0f32, 1.0] {
        bin.extend(t.to_le_bytes());
    }
    for q in [[0.0f32, 0.0, 0.0, 1.0], [0.08, 0.0, 6.7e25, 3e-22]] {
        q.iter().for_each(|c| bin.extend(c.to_le_bytes()));
    }
    let json = format!(
        r#"{{"asset": {{"version": "2.0"}}, "scene": 0, "scenes": [{{"nodes": [0]}}], "nodes": [{{"name": "a"}}],
        "buffers": [{{"byteLength": {}, "uri": "0.bin"}}],
        "bufferViews": [{{"buffer": 0, "byteLength": 8}}, {{"buffer": 0, "byteOffset": 8, "byteLength": 32}}],
        "accessors": [{{"bufferView": 0, "componentType": 5126, "count": 2, "type": "SCALAR", "min": [0], "max": [1]}},
                      {{"bufferView": 1, "componentType": 5126, "count": 2, "type": "VEC4"}}],
        "animations": [{{"channels": [{{"sampler": 0, "target": {{"node": 0, "path": "rotation"}}}}],
                         "samplers": [{{"input": 0, "output": 1}}]}}]}}"#,
        bin.len()
    );
    let a =
        gltf::load_slice_with_files(json.as_bytes(), "big.gltf", &[("0.bin".into(), bin)]).unwrap();
    let back = gltf::load_slice(&gltf::to_glb(&a).unwrap(), "big.glb", None).unwrap();
    let q = back.clips[0]
        .sample_pose(back.skeleton.rest_pose(), 1.0)
        .unwrap()[0]
        .rotation;
    assert!(
        (q - glam::Quat::from_xyzw(0.0, 0.0, 1.0, 0.0)).length() < 1e-6,
        "{q:?}"
    );
}
