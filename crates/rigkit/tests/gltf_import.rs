//! glTF import against the files themselves: counts are read from each file's JSON here, with
//! serde_json and a GLB splitter of the test's own; values are checked against closed forms from
//! the glTF 2.0 specification; corrupted copies of real files must give precise errors.

mod common;

use std::path::PathBuf;

use glam::{Quat, Vec3};
use rigkit::anim::SamplingCache;
use rigkit::io::gltf::{load, load_slice, load_slice_with_files};
use rigkit::io::Asset;
use rigkit::Transform;
use serde_json::{json, Value};

// ---------- independent readers (no rigkit code) ----------

/// The JSON of a `.gltf`, or of a `.glb`'s first chunk, and the BIN chunk's offset in the file.
fn json_of(bytes: &[u8]) -> (Value, usize) {
    if bytes.starts_with(b"glTF") {
        let n = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
        let json = serde_json::from_slice(&bytes[20..20 + n]).unwrap();
        let bin = 20 + n.next_multiple_of(4) + 8;
        (json, bin)
    } else {
        (serde_json::from_slice(bytes).unwrap(), 0)
    }
}

const B64: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

fn b64_decode(s: &str) -> Vec<u8> {
    let mut out = Vec::new();
    let (mut acc, mut bits) = (0u32, 0);
    for c in s.bytes().filter(|&c| c != b'=') {
        acc = (acc << 6) | B64.iter().position(|&b| b == c).unwrap() as u32;
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
        }
    }
    out
}

fn b64_encode(data: &[u8]) -> String {
    let mut out = String::new();
    for chunk in data.chunks(3) {
        let b = [
            chunk[0],
            *chunk.get(1).unwrap_or(&0),
            *chunk.get(2).unwrap_or(&0),
        ];
        let n = (b[0] as u32) << 16 | (b[1] as u32) << 8 | b[2] as u32;
        for i in 0..4 {
            if i <= chunk.len() {
                out.push(B64[(n >> (18 - 6 * i) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

fn data_uri(bytes: &[u8]) -> String {
    format!("data:application/octet-stream;base64,{}", b64_encode(bytes))
}

fn f32s(bytes: &[u8]) -> Vec<f32> {
    bytes
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
        .collect()
}

fn arr(v: &Value) -> &Vec<Value> {
    v.as_array().unwrap()
}

fn u(v: &Value) -> usize {
    v.as_u64().unwrap() as usize
}

/// Mesh instances as the loader must order them: pre-order of the default scene, then the rest.
/// Each entry: (node, mesh, primitive).
fn expected_primitives(j: &Value) -> Vec<(usize, usize, usize)> {
    let nodes = arr(&j["nodes"]);
    let scene = j["scene"].as_u64().unwrap_or(0) as usize;
    let mut order = Vec::new();
    fn visit(nodes: &[Value], n: usize, order: &mut Vec<usize>) {
        order.push(n);
        for c in nodes[n]["children"].as_array().into_iter().flatten() {
            visit(nodes, u(c), order);
        }
    }
    if let Some(s) = j["scenes"].get(scene) {
        for n in arr(&s["nodes"]) {
            visit(nodes, u(n), &mut order);
        }
    }
    order.extend(
        (0..nodes.len())
            .filter(|n| !order.contains(n))
            .collect::<Vec<_>>(),
    );
    let mut out = Vec::new();
    for n in order {
        if let Some(m) = nodes[n]["mesh"].as_u64() {
            for (p, prim) in arr(&j["meshes"][m as usize]["primitives"])
                .iter()
                .enumerate()
            {
                let mode = prim["mode"].as_u64().unwrap_or(4);
                if (4..=6).contains(&mode) {
                    out.push((n, m as usize, p));
                }
            }
        }
    }
    out
}

fn shared_files() -> Vec<PathBuf> {
    let Some(dir) = common::data_dir() else {
        return Vec::new();
    };
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir.join("gltf"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    files
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("rigkit-gltf-test-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

// ---------- every shared file against its own JSON ----------

#[test]
fn every_shared_file_matches_its_json() {
    let files = shared_files();
    for path in &files {
        let bytes = std::fs::read(path).unwrap();
        let (j, _) = json_of(&bytes);
        let asset = load(path).unwrap_or_else(|e| panic!("{e}"));
        let file = path.display();
        let nodes = arr(&j["nodes"]);
        let s = &asset.skeleton;
        assert_eq!(s.len(), nodes.len(), "{file}: joints");
        for (i, node) in nodes.iter().enumerate() {
            let name = node["name"].as_str();
            let unique = name.is_some_and(|n| {
                nodes
                    .iter()
                    .filter(|o| o["name"].as_str() == Some(n))
                    .count()
                    == 1
            });
            let joint = s.joint_of_source(i);
            assert_eq!(s.source_index(joint), i);
            if unique {
                assert_eq!(s.name(joint), name.unwrap(), "{file}: node {i}");
            }
            let parent = nodes.iter().position(|p| {
                p["children"]
                    .as_array()
                    .is_some_and(|c| c.iter().any(|c| u(c) == i))
            });
            assert_eq!(
                s.parent(joint),
                parent.map(|p| s.joint_of_source(p)),
                "{file}: node {i} parent"
            );
        }
        let skins = j["skins"].as_array().cloned().unwrap_or_default();
        assert_eq!(asset.skins.len(), skins.len(), "{file}: skins");
        for (skin, js) in asset.skins.iter().zip(&skins) {
            let joints: Vec<u32> = arr(&js["joints"])
                .iter()
                .map(|n| s.joint_of_source(u(n)) as u32)
                .collect();
            assert_eq!(skin.joints, joints, "{file}: skin joints");
        }
        let accessors = arr(&j["accessors"]);
        let expected = expected_primitives(&j);
        assert_eq!(asset.meshes.len(), expected.len(), "{file}: primitives");
        for (m, &(n, mesh, p)) in asset.meshes.iter().zip(&expected) {
            let prim = &j["meshes"][mesh]["primitives"][p];
            let attrs = prim["attributes"].as_object().unwrap();
            let vertices = u(&accessors[u(&attrs["POSITION"])]["count"]);
            let index_count = prim["indices"]
                .as_u64()
                .map_or(vertices, |a| u(&accessors[a as usize]["count"]));
            let sets = attrs.keys().filter(|k| k.starts_with("JOINTS_")).count();
            let skinned = nodes[n]["skin"].as_u64().map(|k| k as usize);
            assert_eq!(
                (m.node, m.mesh, m.primitive),
                (s.joint_of_source(n), mesh, p),
                "{file}"
            );
            assert_eq!(m.vertex_count(), vertices, "{file}: mesh {mesh} vertices");
            assert_eq!(
                m.indices.len(),
                index_count,
                "{file}: mesh {mesh} indices (triangle lists)"
            );
            assert_eq!(m.skin, skinned, "{file}: mesh {mesh} skin");
            assert_eq!(
                m.influences.width(),
                if skinned.is_some() { 4 * sets } else { 0 },
                "{file}"
            );
            if attrs.contains_key("NORMAL") {
                assert_eq!(m.normals.len(), vertices);
            }
            // POSITION min/max are required by the specification: the bounds must agree.
            let (min, max) = (
                arr(&accessors[u(&attrs["POSITION"])]["min"]),
                arr(&accessors[u(&attrs["POSITION"])]["max"]),
            );
            let lo = m.positions.iter().fold(Vec3::MAX, |a, &b| a.min(b));
            let hi = m.positions.iter().fold(Vec3::MIN, |a, &b| a.max(b));
            for k in 0..3 {
                assert!(
                    (lo[k] as f64 - min[k].as_f64().unwrap()).abs() < 1e-4,
                    "{file}: min {lo} vs {min:?}"
                );
                assert!(
                    (hi[k] as f64 - max[k].as_f64().unwrap()).abs() < 1e-4,
                    "{file}: max {hi} vs {max:?}"
                );
            }
        }
        let anims = j["animations"].as_array().cloned().unwrap_or_default();
        assert_eq!(asset.clips.len(), anims.len(), "{file}: clips");
        for (i, (clip, a)) in asset.clips.iter().zip(&anims).enumerate() {
            let name = a["name"]
                .as_str()
                .map_or(format!("animation{i}"), str::to_string);
            assert_eq!(clip.name, name);
            let channels: Vec<&Value> = arr(&a["channels"])
                .iter()
                .filter(|c| c["target"]["path"] != "weights")
                .collect();
            assert_eq!(
                clip.track_count(),
                channels.len(),
                "{file}: clip {i} channels"
            );
            // Input accessors must carry min/max: the clip's range is their union.
            let input = |c: &Value| &accessors[u(&a["samplers"][u(&c["sampler"])]["input"])];
            let start = channels
                .iter()
                .map(|c| input(c)["min"][0].as_f64().unwrap())
                .fold(f64::INFINITY, f64::min);
            let end = channels
                .iter()
                .map(|c| input(c)["max"][0].as_f64().unwrap())
                .fold(f64::NEG_INFINITY, f64::max);
            assert!(
                (clip.start() as f64 - start).abs() < 1e-5
                    && (clip.end() as f64 - end).abs() < 1e-5,
                "{file}: clip {i} range"
            );
        }
        println!(
            "{file}: {} joints, {} skins, {} primitives, {} clips",
            s.len(),
            asset.skins.len(),
            asset.meshes.len(),
            asset.clips.len()
        );
    }
}

#[test]
fn recursive_skeletons_has_84_skins_on_one_hierarchy() {
    let Some(path) = common::data_file("gltf/RecursiveSkeletons.glb") else {
        return;
    };
    let asset = load(&path).unwrap();
    assert_eq!(asset.skins.len(), 84);
    assert!(asset.meshes.iter().all(|m| m
        .skin
        .is_some_and(|k| m.influences.max_joint() < asset.skins[k].len())));
}

// ---------- SimpleSkin: data URIs, external buffers ----------

fn simple_skin() -> Option<(Value, Vec<Vec<u8>>)> {
    let path = common::data_file("gltf/SimpleSkin.gltf")?;
    let (j, _) = json_of(&std::fs::read(path).unwrap());
    let buffers = arr(&j["buffers"])
        .iter()
        .map(|b| b64_decode(b["uri"].as_str().unwrap().split(',').nth(1).unwrap()))
        .collect();
    Some((j, buffers))
}

fn load_json(j: &Value) -> rigkit::Result<Asset> {
    load_slice(&serde_json::to_vec(j).unwrap(), "SimpleSkin.gltf", None)
}

#[test]
fn simple_skin_data_uris_decode_to_the_buffers() {
    let Some((j, buffers)) = simple_skin() else {
        return;
    };
    let asset = load_json(&j).unwrap();
    let mesh = &asset.meshes[0];
    // Accessor 1 is POSITION: buffer view 1 = buffer 0 from byte 48.
    let expected: Vec<f32> = f32s(&buffers[0][48..48 + 120]);
    let got: Vec<f32> = mesh.positions.iter().flat_map(|p| p.to_array()).collect();
    assert_eq!(got, expected);
    // JOINTS_0: u16 x4 at stride 16 from byte 0 of buffer 1; WEIGHTS_0 floats from byte 160.
    for v in 0..10 {
        let b = &buffers[1][16 * v..16 * v + 8];
        let joints: Vec<u16> = b
            .chunks_exact(2)
            .map(|c| u16::from_le_bytes([c[0], c[1]]))
            .collect();
        let weights = f32s(&buffers[1][160 + 16 * v..176 + 16 * v]);
        for c in 0..4 {
            assert_eq!(mesh.influences.weights()[4 * v + c], weights[c]);
            if weights[c] > 0.0 {
                assert_eq!(mesh.influences.joints()[4 * v + c], joints[c]);
            }
        }
    }
    // The tutorial's second joint sits 1 m up: its inverse bind matrix translates by -1 in y.
    let ibm = asset.skins[0].inverse_binds[1];
    assert_eq!(ibm.translation.to_array(), [0.0, -1.0, 0.0]);
    assert_eq!(mesh.indices.len(), 24);
}

#[test]
fn external_buffers_load_beside_the_file() {
    let Some((mut j, buffers)) = simple_skin() else {
        return;
    };
    let dir = temp_dir("external");
    for (i, data) in buffers.iter().enumerate() {
        std::fs::write(dir.join(format!("buffer {i}.bin")), data).unwrap();
        j["buffers"][i]["uri"] = json!(format!("buffer%20{i}.bin")); // percent-encoded space
    }
    let path = dir.join("split.gltf");
    std::fs::write(&path, serde_json::to_vec_pretty(&j).unwrap()).unwrap();
    let from_files = load(&path).unwrap();
    let (original, _) = simple_skin().unwrap();
    let from_uris = load_json(&original).unwrap();
    assert_eq!(
        from_files.meshes[0].positions,
        from_uris.meshes[0].positions
    );
    assert_eq!(
        from_files.meshes[0].influences,
        from_uris.meshes[0].influences
    );
    assert_eq!(
        from_files.clips[0].rotations()[0].values,
        from_uris.clips[0].rotations()[0].values
    );
    // The same JSON from memory has no directory to resolve the files against.
    let e = load_slice(&std::fs::read(&path).unwrap(), "split.gltf", None)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("split.gltf: buffer 0") && e.contains("base directory"),
        "{e}"
    );
    // From memory with the files handed over by name (the browser's case), under a directory
    // prefix in the URI that the names lack; without buffer 1, the error names it.
    j["buffers"][0]["uri"] = json!("bin/buffer%200.bin");
    let text = serde_json::to_vec(&j).unwrap();
    let named: Vec<(String, Vec<u8>)> = buffers
        .iter()
        .enumerate()
        .map(|(i, b)| (format!("buffer {i}.bin"), b.clone()))
        .collect();
    let from_named = load_slice_with_files(&text, "split.gltf", &named).unwrap();
    assert_eq!(
        from_named.meshes[0].positions,
        from_files.meshes[0].positions
    );
    assert_eq!(
        from_named.meshes[0].influences,
        from_files.meshes[0].influences
    );
    let e = load_slice_with_files(&text, "split.gltf", &named[..1])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("split.gltf: buffer 1")
            && e.contains("'buffer%201.bin'")
            && e.contains("not among"),
        "{e}"
    );
    std::fs::remove_dir_all(dir).unwrap();
}

// ---------- corrupted files ----------

fn expect_err(result: rigkit::Result<Asset>, parts: &[&str]) -> String {
    let e = result
        .map(|_| ())
        .expect_err("corrupt input was accepted")
        .to_string();
    for p in parts {
        assert!(e.contains(p), "error '{e}' lacks '{p}'");
    }
    e
}

fn corrupt_glb(name: &str, bytes: &[u8]) -> rigkit::Result<Asset> {
    let dir = temp_dir("corrupt");
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    let r = load(&path);
    std::fs::remove_file(&path).unwrap();
    r
}

#[test]
fn truncated_and_mislabelled_glb() {
    let Some(path) = common::data_file("gltf/Fox.glb") else {
        return;
    };
    let bytes = std::fs::read(path).unwrap();
    expect_err(
        corrupt_glb("half.glb", &bytes[..bytes.len() / 2]),
        &["half.glb", "GLB header", "truncated GLB"],
    );
    expect_err(
        corrupt_glb("tiny.glb", &bytes[..7]),
        &["tiny.glb", "truncated GLB"],
    );
    let mut magic = bytes.clone();
    magic[0] = b'x';
    expect_err(
        corrupt_glb("magic.glb", &magic),
        &["magic.glb", "header", "wrong magic"],
    );
    // Header length kept, BIN chunk cut short: the chunk runs past the end.
    let mut cut = bytes[..bytes.len() - 100].to_vec();
    let len = cut.len() as u32;
    cut[8..12].copy_from_slice(&len.to_le_bytes());
    expect_err(
        corrupt_glb("cut.glb", &cut),
        &["cut.glb", "GLB chunk 1", "truncated GLB"],
    );
    // Every prefix fails cleanly (no panic), and in memory too.
    for n in (0..bytes.len()).step_by(997) {
        assert!(load_slice(&bytes[..n], "prefix.glb", None).is_err());
    }
}

#[test]
fn bad_indices_and_views_name_the_element() {
    let Some((j, _)) = simple_skin() else { return };
    let mut bad = j.clone();
    bad["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = json!(99);
    expect_err(
        load_json(&bad),
        &[
            "SimpleSkin.gltf: mesh 0 primitive 0 POSITION",
            "accessor 99 is out of range (the file has 7)",
        ],
    );
    let mut bad = j.clone();
    bad["skins"][0]["joints"][1] = json!(7);
    expect_err(
        load_json(&bad),
        &["skin 0 joint 1", "node 7 is out of range (the file has 3)"],
    );
    let mut bad = j.clone();
    bad["animations"][0]["channels"][0]["target"]["node"] = json!(3);
    expect_err(
        load_json(&bad),
        &["animation 0 channel 0", "target node 3 is out of range"],
    );
    let mut bad = j.clone();
    bad["animations"][0]["samplers"][0]["output"] = json!(70);
    expect_err(
        load_json(&bad),
        &[
            "animation 0 channel 0 output",
            "accessor 70 is out of range",
        ],
    );
    let mut bad = j.clone();
    bad["extensionsRequired"] = json!(["KHR_draco_mesh_compression"]);
    expect_err(
        load_json(&bad),
        &[
            "extensionsRequired",
            "KHR_draco_mesh_compression",
            "not supported",
        ],
    );
    let mut bad = j.clone();
    bad["bufferViews"][1]["byteLength"] = json!(1000);
    expect_err(
        load_json(&bad),
        &["buffer view 1", "beyond buffer 0's 168 bytes"],
    );
    let mut bad = j.clone();
    bad["accessors"][1]["count"] = json!(11);
    expect_err(
        load_json(&bad),
        &[
            "accessor 1 (mesh 0 primitive 0 POSITION)",
            "overrun buffer view 1",
        ],
    );
    let mut bad = j.clone();
    bad["accessors"][1]["byteOffset"] = json!(4_000_000_000u64);
    expect_err(
        load_json(&bad),
        &["accessor 1 (mesh 0 primitive 0 POSITION)", "overrun"],
    );
    let mut bad = j.clone();
    bad["accessors"][0]["count"] = json!(23);
    expect_err(
        load_json(&bad),
        &[
            "mesh 0 primitive 0 indices",
            "23 indices do not make whole triangles",
        ],
    );
    let mut bad = j.clone();
    bad["meshes"][0]["primitives"][0]["mode"] = json!(4);
    bad["accessors"][0]["componentType"] = json!(5126);
    expect_err(
        load_json(&bad),
        &[
            "accessor 0 (mesh 0 primitive 0 indices)",
            "componentType F32 is not allowed",
        ],
    );
}

#[test]
fn joint_index_beyond_the_skin() {
    let Some((mut j, buffers)) = simple_skin() else {
        return;
    };
    // Keep only the first joint: the first vertex weighted to joint 1 must be reported.
    j["skins"][0]["joints"] = json!([1]);
    let first = (0..10)
        .find(|&v| {
            (0..4).any(|c| {
                let jv = u16::from_le_bytes([
                    buffers[1][16 * v + 2 * c],
                    buffers[1][16 * v + 2 * c + 1],
                ]);
                let w = f32s(&buffers[1][160 + 16 * v + 4 * c..164 + 16 * v + 4 * c])[0];
                jv == 1 && w > 0.0
            })
        })
        .unwrap();
    let e = expect_err(
        load_json(&j),
        &[
            &format!("mesh 0 primitive 0 JOINTS_0 vertex {first}"),
            "beyond skin 0's 1 joints",
        ],
    );
    println!("{e}");
}

#[test]
fn mismatched_counts() {
    let Some((j, _)) = simple_skin() else { return };
    let mut bad = j.clone();
    bad["accessors"][3]["count"] = json!(9);
    expect_err(
        load_json(&bad),
        &["mesh 0 primitive 0 WEIGHTS_0", "9 elements for 10 vertices"],
    );
    let mut bad = j.clone();
    bad["accessors"][6]["count"] = json!(11);
    expect_err(
        load_json(&bad),
        &["animation 0 channel 0", "11 output values for 12 keys"],
    );
    let mut bad = j.clone();
    bad["accessors"][4]["count"] = json!(1);
    expect_err(
        load_json(&bad),
        &["skin 0", "1 inverse bind matrices for 2 joints"],
    );
    let mut bad = j.clone();
    bad["meshes"][0]["primitives"][0]["attributes"]
        .as_object_mut()
        .unwrap()
        .remove("WEIGHTS_0");
    expect_err(load_json(&bad), &["mesh 0 primitive 0", "do not match"]);
}

/// Fox.glb with bytes changed inside its BIN chunk, located from the JSON.
fn fox_with(edit: impl Fn(&Value, usize, &mut Vec<u8>)) -> Option<rigkit::Result<Asset>> {
    let path = common::data_file("gltf/Fox.glb")?;
    let mut bytes = std::fs::read(path).unwrap();
    let (j, bin) = json_of(&bytes);
    edit(&j, bin, &mut bytes);
    Some(load_slice(&bytes, "Fox.glb", None))
}

/// Byte offset in the GLB of element `i` of accessor `a`.
fn element_offset(j: &Value, bin: usize, a: usize, i: usize) -> usize {
    let acc = &j["accessors"][a];
    let view = &j["bufferViews"][u(&acc["bufferView"])];
    let size = match acc["type"].as_str().unwrap() {
        "MAT4" => 64,
        "VEC4" => 16,
        _ => unreachable!(),
    };
    let stride = view["byteStride"].as_u64().map_or(size, |s| s as usize);
    bin + view["byteOffset"].as_u64().unwrap_or(0) as usize
        + acc["byteOffset"].as_u64().unwrap_or(0) as usize
        + i * stride
}

#[test]
fn weights_summing_to_zero() {
    let r = fox_with(|j, bin, bytes| {
        let a = u(&j["meshes"][0]["primitives"][0]["attributes"]["WEIGHTS_0"]);
        let at = element_offset(j, bin, a, 17);
        bytes[at..at + 16].fill(0);
    });
    let Some(r) = r else { return };
    expect_err(
        r,
        &[
            "Fox.glb",
            "mesh 0 primitive 0 WEIGHTS_0 vertex 17",
            "weights sum to zero",
        ],
    );
}

#[test]
fn nan_and_non_affine_inverse_bind_matrices() {
    let ibm = |j: &Value, bin| element_offset(j, bin, u(&j["skins"][0]["inverseBindMatrices"]), 3);
    let Some(r) = fox_with(|j, bin, bytes| {
        let at = ibm(j, bin) + 4 * 5;
        bytes[at..at + 4].copy_from_slice(&f32::NAN.to_le_bytes());
    }) else {
        return;
    };
    expect_err(
        r,
        &[
            "Fox.glb",
            "skin 0 joint 3",
            "inverse bind matrix has a non-finite entry",
        ],
    );
    let r = fox_with(|j, bin, bytes| {
        let at = ibm(j, bin) + 4 * 3; // row 3 of column 0: a projective term
        bytes[at..at + 4].copy_from_slice(&0.5f32.to_le_bytes());
    })
    .unwrap();
    expect_err(r, &["skin 0 joint 3", "inverse bind matrix is not affine"]);
}

#[test]
fn hierarchy_errors() {
    let Some((j, _)) = simple_skin() else { return };
    let mut bad = j.clone();
    bad["nodes"][0]["children"] = json!([2]);
    expect_err(
        load_json(&bad),
        &["node 2", "is a child of both node 0 and node 1"],
    );
    let mut bad = j.clone();
    bad["nodes"][2]["children"] = json!([1]);
    expect_err(load_json(&bad), &["node hierarchy", "cycle"]);
    let mut bad = j.clone();
    bad["nodes"][2]["rotation"] = json!([0.0, 0.0, 0.0, 0.0]);
    expect_err(load_json(&bad), &["node 2", "zero quaternion"]);
}

// ---------- sampling against the specification's closed forms ----------

/// One node, one animation over a single buffer of little-endian bytes given as data URI.
fn one_node_animation(
    bin: &[u8],
    accessors: Value,
    views: Value,
    channels: Value,
    samplers: Value,
) -> Asset {
    let j = json!({
        "asset": {"version": "2.0"},
        "scenes": [{"nodes": [0]}],
        "nodes": [{"name": "n"}],
        "buffers": [{"byteLength": bin.len(), "uri": data_uri(bin)}],
        "bufferViews": views,
        "accessors": accessors,
        "animations": [{"channels": channels, "samplers": samplers}],
    });
    load_slice(&serde_json::to_vec(&j).unwrap(), "closed-form.gltf", None).unwrap()
}

fn push_f32(bin: &mut Vec<u8>, v: &[f32]) {
    v.iter().for_each(|x| bin.extend(x.to_le_bytes()));
}

#[test]
fn cubic_spline_matches_the_hermite_closed_form() {
    // Keys at t = 0 and 2 (so dt = 2). Per key: in-tangent a, value v, out-tangent b.
    let mut bin = Vec::new();
    push_f32(&mut bin, &[0.0, 2.0]);
    #[rustfmt::skip]
    push_f32(&mut bin, &[
        9.0, 9.0, 9.0,  0.0, 0.0, 0.0,  4.0, 0.0, 0.0, // key 0: a0 (unused), v0, b0
        0.0, 8.0, 0.0,  2.0, 2.0, 2.0,  9.0, 9.0, 9.0, // key 1: a1, v1, b1 (unused)
    ]);
    let asset = one_node_animation(
        &bin,
        json!([
            {"bufferView": 0, "componentType": 5126, "count": 2, "type": "SCALAR", "min": [0.0], "max": [2.0]},
            {"bufferView": 1, "componentType": 5126, "count": 6, "type": "VEC3"}
        ]),
        json!([{"buffer": 0, "byteLength": 8}, {"buffer": 0, "byteOffset": 8, "byteLength": 72}]),
        json!([{"sampler": 0, "target": {"node": 0, "path": "translation"}}]),
        json!([{"input": 0, "output": 1, "interpolation": "CUBICSPLINE"}]),
    );
    let clip = &asset.clips[0];
    let sample = |t: f32| clip.sample_pose(&[Transform::IDENTITY], t).unwrap()[0].translation;
    // Spec: p(s) = (2s³-3s²+1)v0 + (s³-2s²+s)·dt·b0 + (-2s³+3s²)v1 + (s³-s²)·dt·a1, s = (t-t0)/dt.
    // At t = 1 (s = ½): ½·v0 + ¼·b0 + ½·v1 - ¼·a1 = (0,0,0) + (1,0,0) + (1,1,1) - (0,2,0) = (2,-1,1).
    assert!(
        (sample(1.0) - Vec3::new(2.0, -1.0, 1.0))
            .abs()
            .max_element()
            < 1e-6,
        "{}",
        sample(1.0)
    );
    // At t = 0.5 (s = ¼): h = (0.84375, 0.140625, 0.15625, -0.046875):
    // 0.140625·2·(4,0,0) + 0.15625·(2,2,2) - 0.046875·2·(0,8,0) = (1.4375, -0.4375, 0.3125).
    assert!(
        (sample(0.5) - Vec3::new(1.4375, -0.4375, 0.3125))
            .abs()
            .max_element()
            < 1e-6,
        "{}",
        sample(0.5)
    );
    // Keys themselves and outside the range: the key values.
    assert_eq!(sample(0.0), Vec3::ZERO);
    assert_eq!(sample(-1.0), Vec3::ZERO);
    assert_eq!(sample(2.0), Vec3::splat(2.0));
    assert_eq!(sample(7.0), Vec3::splat(2.0));
}

#[test]
fn step_rotation_from_normalised_shorts_holds_each_key() {
    // Three keys at t = 0, 1, 2, rotations as normalised i16 (x, y, z, w), 8 bytes each.
    let mut bin = Vec::new();
    push_f32(&mut bin, &[0.0, 1.0, 2.0]);
    bin.extend([0u8; 4]); // pad to a multiple of 4 after 12 bytes: views start at 12, 16
    let keys: [[i16; 4]; 3] = [[0, 0, 0, 32767], [0, 0, 23170, 23170], [32767, 0, 0, 0]];
    keys.iter()
        .flatten()
        .for_each(|x| bin.extend(x.to_le_bytes()));
    let asset = one_node_animation(
        &bin,
        json!([
            {"bufferView": 0, "componentType": 5126, "count": 3, "type": "SCALAR", "min": [0.0], "max": [2.0]},
            {"bufferView": 1, "componentType": 5122, "normalized": true, "count": 3, "type": "VEC4"}
        ]),
        json!([{"buffer": 0, "byteLength": 12}, {"buffer": 0, "byteOffset": 16, "byteLength": 24}]),
        json!([{"sampler": 0, "target": {"node": 0, "path": "rotation"}}]),
        json!([{"input": 0, "output": 1, "interpolation": "STEP"}]),
    );
    let clip = &asset.clips[0];
    let mut cache = SamplingCache::new(clip);
    let mut pose = [Transform::IDENTITY];
    let half = std::f32::consts::FRAC_1_SQRT_2;
    let expected = [
        (-1.0, Quat::IDENTITY),
        (0.0, Quat::IDENTITY),
        (0.999, Quat::IDENTITY),
        (1.0, Quat::from_xyzw(0.0, 0.0, half, half)),
        (1.5, Quat::from_xyzw(0.0, 0.0, half, half)),
        (1.999, Quat::from_xyzw(0.0, 0.0, half, half)),
        (2.0, Quat::from_xyzw(1.0, 0.0, 0.0, 0.0)),
        (9.0, Quat::from_xyzw(1.0, 0.0, 0.0, 0.0)),
        (0.25, Quat::IDENTITY), // backwards seek
    ];
    for (t, q) in expected {
        clip.sample(t, &mut cache, &mut pose).unwrap();
        let r = pose[0].rotation;
        assert!(
            (glam::Vec4::from(r) - glam::Vec4::from(q))
                .abs()
                .max_element()
                < 1e-6,
            "t={t}: {r:?} vs {q:?}"
        );
    }
}

#[test]
fn linear_rotation_is_slerp() {
    // SimpleSkin's keys: sample halfway between keys 1 and 2 and compare with slerp in f64.
    let Some((j, buffers)) = simple_skin() else {
        return;
    };
    let asset = load_json(&j).unwrap();
    let data = f32s(&buffers[3]);
    let (times, quats) = (&data[..12], &data[12..]);
    let q = |k: usize| {
        [
            quats[4 * k] as f64,
            quats[4 * k + 1] as f64,
            quats[4 * k + 2] as f64,
            quats[4 * k + 3] as f64,
        ]
    };
    // The file's keys are unit only to about 1e-5; the loader normalises them, as slerp needs.
    let unit = |q: [f64; 4]| {
        let n = q.iter().map(|x| x * x).sum::<f64>().sqrt();
        q.map(|x| x / n)
    };
    let (a, b) = (unit(q(1)), unit(q(2)));
    let dot: f64 = (0..4).map(|i| a[i] * b[i]).sum();
    let theta = dot.acos();
    let (wa, wb) = (
        (0.5 * theta).sin() / theta.sin(),
        (0.5 * theta).sin() / theta.sin(),
    );
    let expected: Vec<f64> = (0..4).map(|i| wa * a[i] + wb * b[i]).collect();
    let t = 0.5 * (times[1] + times[2]);
    let joint = asset.skeleton.joint_of_source(2);
    let pose = asset.clips[0]
        .sample_pose(asset.skeleton.rest_pose(), t)
        .unwrap();
    let got = pose[joint].rotation.to_array();
    for i in 0..4 {
        assert!(
            (got[i] as f64 - expected[i]).abs() < 1e-6,
            "{got:?} vs {expected:?}"
        );
    }
}

#[test]
fn strips_and_fans_become_triangle_lists_in_spec_order() {
    let mut bin = Vec::new();
    push_f32(
        &mut bin,
        &[
            0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 1.0, 0.0, 2.0, 0.0, 0.0,
        ],
    );
    let mesh_file = |mode: u32| {
        let j = json!({
            "asset": {"version": "2.0"},
            "nodes": [{"mesh": 0}],
            "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "mode": mode}]}],
            "buffers": [{"byteLength": bin.len(), "uri": data_uri(&bin)}],
            "bufferViews": [{"buffer": 0, "byteLength": 60}],
            "accessors": [{"bufferView": 0, "componentType": 5126, "count": 5, "type": "VEC3",
                           "min": [0.0, 0.0, 0.0], "max": [2.0, 1.0, 0.0]}],
        });
        load_slice(&serde_json::to_vec(&j).unwrap(), "modes.gltf", None).map(|a| a.meshes)
    };
    // Spec 3.7.2.1: strip triangle i = (v_i, v_{i+1+i%2}, v_{i+2-i%2}); fan = (v_{i+1}, v_{i+2}, v_0).
    assert_eq!(
        mesh_file(5).unwrap()[0].indices,
        [0, 1, 2, 1, 3, 2, 2, 3, 4]
    );
    assert_eq!(
        mesh_file(6).unwrap()[0].indices,
        [1, 2, 0, 2, 3, 0, 3, 4, 0]
    );
    assert!(mesh_file(1).unwrap().is_empty(), "points are skipped");
    // A non-indexed list reads vertices 0..n, which must make whole triangles.
    expect_err(
        mesh_file(4).map(|_| unreachable!()),
        &["modes.gltf", "mesh 0 primitive 0 indices", "5 indices"],
    );
}

#[test]
fn sparse_accessors_substitute_values_and_budgets_bound_allocation() {
    // POSITION: three zero vertices (no buffer view) with vertex 2 replaced sparsely by (5, 6, 7).
    let mut bin = Vec::new();
    bin.extend(2u16.to_le_bytes());
    bin.extend([0u8; 2]);
    push_f32(&mut bin, &[5.0, 6.0, 7.0]);
    let file = |count: u64, sparse_index: u16| {
        let mut bin = bin.clone();
        bin[0..2].copy_from_slice(&sparse_index.to_le_bytes());
        let j = json!({
            "asset": {"version": "2.0"},
            "nodes": [{"mesh": 0}],
            "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
            "buffers": [{"byteLength": bin.len(), "uri": data_uri(&bin)}],
            "bufferViews": [{"buffer": 0, "byteLength": 2}, {"buffer": 0, "byteOffset": 4, "byteLength": 12}],
            "accessors": [{"componentType": 5126, "count": count, "type": "VEC3",
                           "sparse": {"count": 1, "indices": {"bufferView": 0, "componentType": 5123},
                                      "values": {"bufferView": 1}}}],
        });
        load_slice(&serde_json::to_vec(&j).unwrap(), "sparse.gltf", None)
    };
    let asset = file(3, 2).unwrap();
    assert_eq!(
        asset.meshes[0].positions,
        [Vec3::ZERO, Vec3::ZERO, Vec3::new(5.0, 6.0, 7.0)]
    );
    expect_err(
        file(3, 3),
        &[
            "accessor 0 (mesh 0 primitive 0 POSITION) sparse",
            "index 0 is 3",
        ],
    );
    expect_err(
        file(4_000_000_000, 2),
        &[
            "accessor 0 (mesh 0 primitive 0 POSITION)",
            "decoding budget",
        ],
    );
}

#[test]
fn nodes_outside_the_scene_duplicate_names_and_morph_channels() {
    let Some((mut j, _)) = simple_skin() else {
        return;
    };
    // Node 3 is in no scene but instances the skinned mesh; nodes 1 and 3 share a name.
    j["nodes"][1]["name"] = json!("bone");
    j["nodes"]
        .as_array_mut()
        .unwrap()
        .push(json!({"name": "bone", "mesh": 0, "skin": 0}));
    j["animations"][0]["channels"]
        .as_array_mut()
        .unwrap()
        .push(json!({"sampler": 0, "target": {"node": 0, "path": "weights"}}));
    let asset = load_json(&j).unwrap();
    let s = &asset.skeleton;
    assert_eq!(s.len(), 4);
    assert_eq!(s.name(s.joint_of_source(1)), "bone");
    assert_eq!(s.name(s.joint_of_source(3)), "bone.3");
    assert_eq!(s.name(s.joint_of_source(0)), "node0");
    let nodes: Vec<usize> = asset
        .meshes
        .iter()
        .map(|m| s.source_index(m.node))
        .collect();
    assert_eq!(nodes, [0, 3], "scene meshes first, then the rest");
    assert_eq!(asset.meshes[1].skin, Some(0));
    assert_eq!(
        asset.clips[0].track_count(),
        1,
        "the weights channel is skipped"
    );
}
