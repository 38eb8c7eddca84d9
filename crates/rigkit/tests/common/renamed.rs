//! A character whose node names mean nothing: every glTF node renamed `j0`, `j1`, ... in file
//! order (joints, mesh nodes and the armature alike), so that only the structural mapper can
//! find its limbs (`tests/retarget_structural.rs`).
#![allow(dead_code)]

/// The asset written as GLB by rigkit's exporter, with every node renamed `j{index}`.
pub fn renamed_glb(asset: &rigkit::io::Asset) -> Vec<u8> {
    let glb = rigkit::io::gltf::to_glb(asset).unwrap();
    let u32_at = |i: usize| u32::from_le_bytes(glb[i..i + 4].try_into().unwrap()) as usize;
    assert_eq!(&glb[0..4], b"glTF");
    let json_len = u32_at(12);
    assert_eq!(&glb[16..20], b"JSON");
    let mut doc: serde_json::Value = serde_json::from_slice(&glb[20..20 + json_len]).unwrap();
    let nodes = doc["nodes"].as_array_mut().unwrap();
    for (i, node) in nodes.iter_mut().enumerate() {
        node["name"] = format!("j{i}").into();
    }
    let mut json = serde_json::to_vec(&doc).unwrap();
    while !json.len().is_multiple_of(4) {
        json.push(b' ');
    }
    let rest = &glb[20 + json_len..];
    let total = 12 + 8 + json.len() + rest.len();
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json);
    out.extend_from_slice(rest);
    out
}
