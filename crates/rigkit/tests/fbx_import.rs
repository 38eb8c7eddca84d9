//! FBX import on the shared files (counts a person can check in any FBX viewer) and named errors
//! for broken files, made by editing copies of the shared ones.

mod common;

use std::path::Path;

use rigkit::io::fbx::{self, FbxOptions, UpAxis};

const SAUSAGE: &str = "fbx/ufbx_maya_game_sausage_3stacks_fbx7500_ascii.fbx";
const HUMAN: &str = "fbx/quaternius_male_casual_11stacks_fbx7400_binary.fbx";

fn parse(bytes: &[u8]) -> rigkit::Result<fbx::FbxImport> {
    fbx::parse("test.fbx", bytes, &FbxOptions::default())
}

fn error_of(bytes: &[u8]) -> String {
    match parse(bytes) {
        Ok(_) => panic!("a broken file loaded"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn shared_files_load_with_every_stack() {
    // (file, clips, skins, meshes, unit stated by the file in metres, up axis)
    let cases = [
        (HUMAN, 11, 1, 1),
        (SAUSAGE, 3, 1, 1),
        (
            "fbx/assimp_animation_with_skeleton_fbx7400_binary.fbx",
            1,
            1,
            1,
        ),
        (
            "fbx/cmu_07_01_walk_isaacgymenvs_fbx7400_binary.fbx",
            1,
            0,
            0,
        ),
        (
            "fbx/cmu_08_02_walk_isaacgymenvs_fbx7400_binary.fbx",
            1,
            0,
            0,
        ),
        ("fbx/cmu_09_11_run_isaacgymenvs_fbx7400_binary.fbx", 1, 0, 0),
    ];
    for (file, clips, skins, meshes) in cases {
        let Some(path) = common::data_file(file) else {
            println!("SKIP: shared data missing");
            return;
        };
        let i = fbx::import(&path, &FbxOptions::default()).expect(file);
        assert_eq!(i.asset.clips.len(), clips, "{file} clips");
        assert_eq!(i.asset.skins.len(), skins, "{file} skins");
        assert_eq!(i.asset.meshes.len(), meshes, "{file} meshes");
        assert!(
            i.frame.unit_from_file && i.frame.up_from_file,
            "{file} states its frame"
        );
        println!(
            "{file}: FBX {} {}, {} m/unit, {:?} up, {} joints",
            i.version,
            if i.ascii { "ASCII" } else { "binary" },
            i.frame.unit_meters,
            i.frame.up,
            i.asset.skeleton.len()
        );
    }
    // The CMU files carry the BVH files' 31 joints (plus 7 end sites).
    let path = common::data_file("fbx/cmu_07_01_walk_isaacgymenvs_fbx7400_binary.fbx").unwrap();
    let cmu = fbx::load(&path).unwrap();
    for name in [
        "Hips",
        "LHipJoint",
        "LeftUpLeg",
        "LeftLeg",
        "Head",
        "RightHandIndex1",
    ] {
        assert!(cmu.skeleton.find(name).is_some(), "CMU joint {name}");
    }
    // Every cluster of the humanoid is a palette entry (31 clusters; every vertex is weighted,
    // so the mesh node is not one).
    let human = fbx::load(&common::data_file(HUMAN).unwrap()).unwrap();
    assert_eq!(human.skins[0].len(), 31);
}

#[test]
fn unit_and_up_overrides_scale_and_turn() {
    let Some(path) = common::data_file(HUMAN) else {
        println!("SKIP: shared data missing");
        return;
    };
    let own = fbx::import(&path, &FbxOptions::default()).unwrap();
    let other = fbx::import(
        &path,
        &FbxOptions {
            unit_meters: Some(own.frame.unit_meters * 2.0),
            up: Some(UpAxis::Z),
        },
    )
    .unwrap();
    // The file is Y up: read as Z up with twice the unit, its (x, y, z) lands at 2 (x, z, -y).
    let a = own.asset.meshes[0].positions[10];
    let b = other.asset.meshes[0].positions[10];
    let expected = 2.0 * glam::Vec3::new(a.x, a.z, -a.y);
    assert!(
        (b - expected).length() < 1e-5 * a.length().max(1.0),
        "{a} {b}"
    );
}

fn sausage_text() -> Option<String> {
    let path = common::data_file(SAUSAGE)?;
    Some(std::fs::read_to_string(path).unwrap())
}

#[test]
fn truncated_file_is_named() {
    let Some(path) = common::data_file(HUMAN) else {
        println!("SKIP: shared data missing");
        return;
    };
    let bytes = std::fs::read(path).unwrap();
    for cut in [bytes.len() / 2, 1000, 30] {
        let e = error_of(&bytes[..cut]);
        assert!(
            e.contains("test.fbx") && e.contains("truncated"),
            "{cut}: {e}"
        );
    }
}

#[test]
fn wrong_version_is_named() {
    let Some(path) = common::data_file(HUMAN) else {
        println!("SKIP: shared data missing");
        return;
    };
    let mut bytes = std::fs::read(path).unwrap();
    // Binary header: "Kaydara FBX Binary  \0\x1a\0" then the version as little-endian u32.
    bytes[23..27].copy_from_slice(&5800u32.to_le_bytes());
    let e = error_of(&bytes);
    assert!(e.contains("version") && e.contains("5800"), "{e}");
    bytes[23..27].copy_from_slice(&9900u32.to_le_bytes());
    let e = error_of(&bytes);
    assert!(e.contains("version"), "{e}");
    let e = error_of(b"this is not an FBX file at all, only some text");
    assert!(e.contains("FBX"), "{e}");
}

#[test]
fn skin_without_links_is_named() {
    let Some(text) = sausage_text() else {
        println!("SKIP: shared data missing");
        return;
    };
    // The skin deformer loses its link to the geometry.
    let broken = text.replace("\tC: \"OO\",2516901321520,2518830167680\n", "");
    assert_ne!(broken, text);
    let e = error_of(broken.as_bytes());
    assert!(
        e.contains("skin deformer") && e.contains("deforms no mesh"),
        "{e}"
    );
    // The clusters lose their skin deformer.
    let broken = text
        .replace("\tC: \"OO\",2519910039680,2516901321520\n", "")
        .replace("\tC: \"OO\",2519910047952,2516901321520\n", "")
        .replace("\tC: \"OO\",2519910054720,2516901321520\n", "");
    let e = error_of(broken.as_bytes());
    assert!(
        e.contains("skin cluster") && e.contains("belongs to no skin deformer")
            || e.contains("has no clusters"),
        "{e}"
    );
}

#[test]
fn cluster_without_its_node_is_named() {
    let Some(text) = sausage_text() else {
        println!("SKIP: shared data missing");
        return;
    };
    // joint2 → first cluster: gone.
    let broken = text.replace("\tC: \"OO\",2519950487616,2519910039680\n", "");
    assert_ne!(broken, text);
    let e = error_of(broken.as_bytes());
    assert!(
        e.contains("skin cluster") && e.contains("names no node"),
        "{e}"
    );
}

#[test]
fn nan_curve_is_named() {
    let Some(text) = sausage_text() else {
        println!("SKIP: shared data missing");
        return;
    };
    let broken = text.replacen(
        "KeyValueFloat: *20 {\n\t\t\ta: 1,1,",
        "KeyValueFloat: *20 {\n\t\t\ta: 1,nan,",
        1,
    );
    assert_ne!(broken, text);
    let e = error_of(broken.as_bytes());
    assert!(
        e.contains("animation curve") && e.contains("not a finite number"),
        "{e}"
    );
}

#[test]
fn missing_file_is_an_io_error() {
    let e = fbx::load(Path::new("/nonexistent/x.fbx")).unwrap_err();
    assert!(e.to_string().contains("/nonexistent/x.fbx"), "{e}");
}

#[test]
fn fbx_to_gltf_skins_the_same() {
    let Some(dir) = common::data_dir() else {
        println!("SKIP: shared data missing");
        return;
    };
    let tmp = std::env::temp_dir().join(format!("rigkit_fbx_roundtrip_{}", std::process::id()));
    std::fs::create_dir_all(&tmp).unwrap();
    for entry in std::fs::read_dir(dir.join("fbx")).unwrap() {
        let path = entry.unwrap().path();
        let fbx = fbx::load(&path).unwrap();
        let out = tmp.join(path.file_stem().unwrap()).with_extension("glb");
        rigkit::io::gltf::save(&out, &fbx).unwrap();
        let back = rigkit::io::gltf::load(&out).unwrap();
        assert_eq!(back.clips.len(), fbx.clips.len());
        let mut worst = 0.0f32;
        let mut poses = vec![fbx.skeleton.rest_pose().to_vec()];
        for c in &fbx.clips {
            for t in [c.start(), 0.5 * (c.start() + c.end()), c.end()] {
                poses.push(c.sample_pose(fbx.skeleton.rest_pose(), t).unwrap());
            }
        }
        for (k, pose) in poses.iter().enumerate() {
            let a = fbx.skin_meshes(pose, rigkit::skin::Method::Linear).unwrap();
            // The glTF's clips are the same clips on the same joints (rigkit writes every node).
            let pose_b = if k == 0 {
                back.skeleton.rest_pose().to_vec()
            } else {
                let c = &back.clips[(k - 1) / 3];
                let f = &fbx.clips[(k - 1) / 3];
                let t = [f.start(), 0.5 * (f.start() + f.end()), f.end()][(k - 1) % 3];
                c.sample_pose(back.skeleton.rest_pose(), t).unwrap()
            };
            // Joints too (the CMU files have no mesh): world positions by name.
            let mut wa = vec![glam::Affine3A::IDENTITY; fbx.skeleton.len()];
            let mut wb = vec![glam::Affine3A::IDENTITY; back.skeleton.len()];
            rigkit::pose::local_to_model(&fbx.skeleton, pose, &mut wa).unwrap();
            rigkit::pose::local_to_model(&back.skeleton, &pose_b, &mut wb).unwrap();
            let (lo, hi) = wa.iter().fold(
                (glam::Vec3::splat(f32::MAX), glam::Vec3::splat(f32::MIN)),
                |(l, h), m| (l.min(m.translation.into()), h.max(m.translation.into())),
            );
            let jdiag = (hi - lo).length().max(f32::MIN_POSITIVE);
            let mut matched = 0;
            for (j, name) in fbx.skeleton.names().iter().enumerate() {
                let Some(k) = back.skeleton.find(name) else {
                    continue;
                };
                matched += 1;
                let d = glam::Vec3::from(wa[j].translation - wb[k].translation).length();
                worst = worst.max(d / jdiag);
            }
            assert_eq!(matched, fbx.skeleton.len(), "every joint keeps its name");
            let b = back
                .skin_meshes(&pose_b, rigkit::skin::Method::Linear)
                .unwrap();
            assert_eq!(a.len(), b.len());
            let all: Vec<_> = a.iter().flat_map(|m| m.positions.iter().copied()).collect();
            let (lo, hi) = all.iter().fold(
                (glam::Vec3::splat(f32::MAX), glam::Vec3::splat(f32::MIN)),
                |(l, h), p| (l.min(*p), h.max(*p)),
            );
            let diag = (hi - lo).length().max(f32::MIN_POSITIVE);
            for (ma, mb) in a.iter().zip(&b) {
                for (p, q) in ma.positions.iter().zip(&mb.positions) {
                    worst = worst.max((*p - *q).length() / diag);
                }
            }
        }
        println!(
            "{}: glTF round trip skins to {worst:.2e} of the diagonal",
            path.display()
        );
        assert!(worst <= 1e-5, "{}: {worst:e}", path.display());
    }
    let _ = std::fs::remove_dir_all(&tmp);
}

/// Blend shapes against Blender's importer: `reference/blender/fbx_blend_shapes.py` makes a small
/// skinned box with two shape keys in Blender, exports it with Blender's FBX exporter and reads it
/// back with Blender's FBX importer; each shape key's positions there (world, Z up, metres) must
/// be rigkit's rest positions plus the blend shape's offsets at full weight, to 1e-5 of the
/// diagonal, with the same names and weights.
#[test]
fn blend_shapes_match_blenders_shape_keys() {
    use glam::Vec3;
    let dir = common::project_root().join("reference/blender");
    let import = fbx::import(&dir.join("fbx_blend_shapes.fbx"), &FbxOptions::default()).unwrap();
    let text = std::fs::read_to_string(dir.join("fbx_blend_shapes.json")).unwrap();
    let reference: serde_json::Value = serde_json::from_str(&text).unwrap();
    let keys = reference["shape_keys"].as_object().unwrap();
    let blender = |key: &str| -> Vec<Vec3> {
        let positions = keys[key]["positions"].as_array().unwrap();
        let c = |p: &serde_json::Value, i: usize| p[i].as_f64().unwrap() as f32;
        positions
            .iter()
            .map(|p| Vec3::new(c(p, 0), c(p, 2), -c(p, 1)))
            .collect()
    };
    assert_eq!(import.asset.meshes.len(), 1);
    let mesh = &import.asset.meshes[0];
    let control = &import.source_positions[0];
    // Shape first, then skin (at the rest pose), as FBX and Blender apply them: the mesh's
    // positions (and the offsets) are in its bind space, not the world.
    let rest_pose = import.asset.skeleton.rest_pose().to_vec();
    let skinned = |positions: Vec<Vec3>| {
        let mut asset = import.asset.clone();
        asset.meshes[0].positions = positions;
        let out = asset
            .skin_meshes(&rest_pose, rigkit::skin::Method::Linear)
            .unwrap();
        out[0].positions.clone()
    };
    let basis = blender("Basis");
    let (lo, hi) = basis
        .iter()
        .fold((Vec3::MAX, Vec3::MIN), |(l, h), p| (l.min(*p), h.max(*p)));
    let diagonal = (hi - lo).length();
    let worst = |expected: &[Vec3], ours: &[Vec3]| {
        control
            .iter()
            .zip(ours)
            .map(|(&c, p)| (*p - expected[c as usize]).length() / diagonal)
            .fold(0.0f32, f32::max)
    };
    let rest = worst(&basis, &skinned(mesh.positions.clone()));
    println!("rest: {rest:.2e} of the diagonal");
    assert!(
        rest <= 1e-5,
        "rest positions {rest:e} of the diagonal from Blender's Basis"
    );

    let mut names: Vec<&str> = import
        .blend_shapes
        .iter()
        .map(|b| b.name.as_str())
        .collect();
    names.sort_unstable();
    let mut expected: Vec<&str> = keys
        .keys()
        .map(String::as_str)
        .filter(|k| *k != "Basis")
        .collect();
    expected.sort_unstable();
    assert_eq!(names, expected, "one blend shape per Blender shape key");
    for b in &import.blend_shapes {
        assert_eq!(b.mesh, 0);
        let value = keys[&b.name]["value"].as_f64().unwrap() as f32;
        assert!(
            (b.weight - value).abs() <= 1e-6,
            "{}: weight {} vs Blender's {value}",
            b.name,
            b.weight
        );
        let mut shaped = mesh.positions.clone();
        for (&v, &o) in b.vertices.iter().zip(&b.offsets) {
            shaped[v as usize] += o;
        }
        let moved = shaped
            .iter()
            .zip(&mesh.positions)
            .filter(|(s, p)| s != p)
            .count();
        let error = worst(&blender(&b.name), &skinned(shaped.clone()));
        println!(
            "'{}' (shape '{}', weight {}): {} of {} vertices moved, {error:.2e} of the diagonal",
            b.name,
            b.shape,
            b.weight,
            moved,
            shaped.len()
        );
        assert!(moved > 0, "{}: moves nothing", b.name);
        assert!(
            error <= 1e-5,
            "{}: {error:e} of the diagonal from Blender",
            b.name
        );
    }
}
