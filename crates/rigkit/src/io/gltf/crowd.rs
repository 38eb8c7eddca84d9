//! A crowd of one character as one glTF scene: the character's nodes, skins and mesh nodes
//! copied once per instance (the meshes, materials and textures written once and shared, as
//! glTF allows a mesh on many nodes with different skins), each copy under an `agent{i}` node,
//! and one animation in which every instance plays its own baked frames: the agent node's
//! placement and the local rotations (and translations, where the character's clips move them)
//! of its joints.
//!
//! Size: a channel whose value does not change over the frames (within 1e-6 of its size for
//! translations and scales, half a 16-bit step for rotations) is not written as a channel; its
//! first value goes on the node instead (a walk keys every bone's translation, but only the
//! hips move; the others differ by float rounding of the sampling, 1e-16 to 1e-7). The nodes'
//! numbers are written with the fewest digits that read back as the same f32. Joint rotations are stored as normalised 16-bit integers (glTF 2.0 allows them for
//! rotation outputs): half the bytes of floats, within 1/32767 per component of the float key
//! (about 3e-5 rad). The placements of the agents stay floats. All the animation's accessors
//! share two buffer views, one per component type.

use glam::{Affine3A, Quat, Vec3};
use serde_json::{json, Value};

use super::export::{document, glb};
use crate::error::{Error, Result};
use crate::io::Asset;

/// The frames of a crowd to export, all instances of one character.
#[derive(Clone, Copy, Debug)]
pub struct CrowdBake<'a> {
    /// Number of instances.
    pub instances: usize,
    /// Seconds between frames.
    pub frame_time: f32,
    /// Each frame's instance placements (`instances` per frame; scale, rotation, translation).
    pub roots: &'a [Affine3A],
    /// The joints whose rotation is animated (skeleton indices).
    pub rotated: &'a [usize],
    /// The joints whose translation is animated (skeleton indices).
    pub translated: &'a [usize],
    /// Each frame's local rotations of the `rotated` joints, `instances × rotated.len()` per
    /// frame (instance-major).
    pub rotations: &'a [Quat],
    /// Each frame's local translations of the `translated` joints, likewise.
    pub translations: &'a [Vec3],
}

/// The joints the clips `clips` of an asset rotate and translate (sorted, each once): what a
/// [`CrowdBake`] of a character playing them needs to animate.
pub fn animated_joints(asset: &Asset, clips: &[usize]) -> (Vec<usize>, Vec<usize>) {
    let clips = || clips.iter().filter_map(|&c| asset.clips.get(c));
    let mut rotated: Vec<usize> = clips()
        .flat_map(|c| c.rotations().iter().map(|t| t.joint as usize))
        .collect();
    let mut translated: Vec<usize> = clips()
        .flat_map(|c| c.translations().iter().map(|t| t.joint as usize))
        .collect();
    for v in [&mut rotated, &mut translated] {
        v.sort_unstable();
        v.dedup();
    }
    (rotated, translated)
}

/// The crowd as GLB bytes. Errors when the bake's arrays do not match the asset or each other.
pub fn crowd_to_glb(asset: &Asset, bake: &CrowdBake) -> Result<Vec<u8>> {
    let joints = asset.skeleton.len();
    let n = bake.instances;
    if n == 0 || bake.roots.is_empty() || !bake.roots.len().is_multiple_of(n) {
        return Err(Error::invalid(
            "crowd export",
            format!(
                "{} placements are not a whole number of frames of {n} instances",
                bake.roots.len()
            ),
        ));
    }
    let frames = bake.roots.len() / n;
    let (nr, nt) = (bake.rotated.len(), bake.translated.len());
    crate::error::check_len(
        "crowd export rotations",
        bake.rotations.len(),
        frames * n * nr,
    )?;
    crate::error::check_len(
        "crowd export translations",
        bake.translations.len(),
        frames * n * nt,
    )?;
    if !(bake.frame_time > 0.0 && bake.frame_time.is_finite()) {
        return Err(Error::invalid(
            "crowd export",
            format!("frame time {} must be positive", bake.frame_time),
        ));
    }
    if let Some(&j) = bake
        .rotated
        .iter()
        .chain(bake.translated)
        .find(|&&j| j >= joints)
    {
        return Err(Error::invalid(
            "crowd export",
            format!("joint {j} is not in the skeleton ({joints} joints)"),
        ));
    }
    let mut character = asset.clone();
    character.clips.clear();
    let (mut doc, mut bin) = document(&character)?;

    let nodes = take_array(&mut doc, "nodes");
    let skins = take_array(&mut doc, "skins");
    let scene = doc["scene"].as_u64().unwrap_or(0) as usize;
    let roots: Vec<u64> = doc["scenes"][scene]["nodes"]
        .as_array()
        .map(|a| a.iter().filter_map(Value::as_u64).collect())
        .unwrap_or_default();
    let (count, skin_count) = (nodes.len() as u64, skins.len() as u64);
    let mut out_nodes = Vec::with_capacity(nodes.len() * n + n);
    let mut out_skins = Vec::with_capacity(skins.len() * n);
    for i in 0..n as u64 {
        let shift = |v: &Value, by: u64| json!(v.as_u64().unwrap_or(0) + by);
        for node in &nodes {
            let mut node = node.clone();
            if let Some(children) = node.get_mut("children").and_then(Value::as_array_mut) {
                for c in children.iter_mut() {
                    *c = shift(c, i * count);
                }
            }
            if let Some(s) = node.get_mut("skin") {
                *s = shift(s, i * skin_count);
            }
            out_nodes.push(node);
        }
        for skin in &skins {
            let mut skin = skin.clone();
            if let Some(list) = skin.get_mut("joints").and_then(Value::as_array_mut) {
                for j in list.iter_mut() {
                    *j = shift(j, i * count);
                }
            }
            if let Some(s) = skin.get_mut("skeleton") {
                *s = shift(s, i * count);
            }
            out_skins.push(skin);
        }
    }
    let agent_base = out_nodes.len() as u64;
    for i in 0..n {
        let (scale, rotation, translation) = decompose(bake.roots[i]);
        let children: Vec<u64> = roots.iter().map(|r| r + i as u64 * count).collect();
        out_nodes.push(json!({
            "name": format!("agent{i}"),
            "children": children,
            "translation": translation.to_array(),
            "rotation": rotation.to_array(),
            "scale": scale.to_array(),
        }));
    }
    doc["nodes"] = Value::Array(out_nodes);
    if !out_skins.is_empty() {
        doc["skins"] = Value::Array(out_skins);
    }
    let agents: Vec<u64> = (0..n as u64).map(|i| agent_base + i).collect();
    doc["scenes"] = json!([{ "name": "crowd", "nodes": agents }]);
    doc["scene"] = json!(0);

    // The animation: one key-time accessor, one output accessor per channel that changes.
    let mut w = Writer::new(
        take_array(&mut doc, "bufferViews"),
        take_array(&mut doc, "accessors"),
    );
    let times: Vec<f32> = (0..frames).map(|f| f as f32 * bake.frame_time).collect();
    let input = w.floats(&times, "SCALAR", true);
    let mut samplers = Vec::new();
    let mut channels = Vec::new();
    let mut channel = |node: u64, path: &str, output: usize| {
        channels
            .push(json!({ "sampler": samplers.len(), "target": { "node": node, "path": path } }));
        samplers.push(json!({ "input": input, "output": output, "interpolation": "LINEAR" }));
    };
    let node_of = |j: usize| asset.skeleton.source_index(j) as u64;
    let nodes = doc["nodes"].as_array_mut().expect("nodes written above");
    for i in 0..n {
        let placements = (0..frames).map(|f| decompose(bake.roots[f * n + i]));
        let (mut t, mut r, mut s) = (Vec::new(), Vec::new(), Vec::new());
        for (scale, rotation, translation) in placements {
            s.extend(scale.to_array());
            r.extend(rotation.to_array());
            t.extend(translation.to_array());
        }
        // The agent node holds frame 0's placement: only what changes is a channel.
        let agent = agent_base + i as u64;
        for (path, values, ty) in [
            ("translation", t, "VEC3"),
            ("rotation", continuous(r), "VEC4"),
            ("scale", s, "VEC3"),
        ] {
            if !constant(&values, ty, NEAR) {
                channel(agent, path, w.floats(&values, ty, false));
            }
        }
        let base = i as u64 * count;
        for (k, &j) in bake.translated.iter().enumerate() {
            let v: Vec<f32> = (0..frames)
                .flat_map(|f| bake.translations[(f * n + i) * nt + k].to_array())
                .collect();
            let node = base + node_of(j);
            if constant(&v, "VEC3", NEAR) {
                nodes[node as usize]["translation"] = json!(&v[..3]);
            } else {
                channel(node, "translation", w.floats(&v, "VEC3", false));
            }
        }
        for (k, &j) in bake.rotated.iter().enumerate() {
            let v: Vec<f32> = (0..frames)
                .flat_map(|f| bake.rotations[(f * n + i) * nr + k].normalize().to_array())
                .collect();
            let node = base + node_of(j);
            if constant(&v, "VEC4", HALF_STEP) {
                nodes[node as usize]["rotation"] = json!(&v[..4]);
            } else {
                channel(node, "rotation", w.shorts(&continuous(v), "VEC4"));
            }
        }
    }
    w.finish(&mut bin);
    shorten_nodes(nodes);
    doc["bufferViews"] = Value::Array(std::mem::take(&mut w.views));
    doc["accessors"] = Value::Array(std::mem::take(&mut w.accessors));
    doc["animations"] = json!([{ "name": "crowd", "channels": channels, "samplers": samplers }]);
    if doc["buffers"].as_array().is_none_or(|b| b.is_empty()) {
        doc["buffers"] = json!([{ "byteLength": 0 }]);
    }
    glb(doc, bin)
}

/// Scale, rotation (unit) and translation of a placement.
fn decompose(m: Affine3A) -> (Vec3, Quat, Vec3) {
    let (s, r, t) = m.to_scale_rotation_translation();
    (s, r.normalize(), t)
}

/// Rotation keys (x, y, z, w per key) with each key's sign chosen nearest the previous one,
/// so that linear interpolation between keys takes the short way.
fn continuous(mut q: Vec<f32>) -> Vec<f32> {
    for k in 1..q.len() / 4 {
        let (a, b) = q.split_at_mut(4 * k);
        let prev = &a[4 * (k - 1)..];
        let dot: f32 = prev.iter().zip(&b[..4]).map(|(x, y)| x * y).sum();
        if dot < 0.0 {
            b[..4].iter_mut().for_each(|x| *x = -*x);
        }
    }
    q
}

fn take_array(doc: &mut Value, key: &str) -> Vec<Value> {
    match doc.get_mut(key).map(Value::take) {
        Some(Value::Array(a)) => a,
        _ => Vec::new(),
    }
}

/// Relative tolerance of a constant translation or scale channel.
const NEAR: f32 = 1e-6;
/// Tolerance of a constant rotation channel: half the step of its 16-bit keys.
const HALF_STEP: f32 = 0.5 / 32767.0;

/// Whether every key of `values` (keys of `ty`'s width) is within `tol` × max(1, |component|)
/// of the first key.
fn constant(values: &[f32], ty: &str, tol: f32) -> bool {
    let width = if ty == "VEC3" { 3 } else { 4 };
    let first = &values[..width];
    values.chunks_exact(width).all(|k| {
        k.iter()
            .zip(first)
            .all(|(a, b)| (a - b).abs() <= tol * b.abs().max(1.0))
    })
}

/// `x` as the JSON number with the fewest digits that reads back as the same f32.
fn short(x: f64) -> Value {
    let f = x as f32;
    match format!("{f}").parse::<f64>() {
        Ok(v) if v.is_finite() => json!(v),
        _ => json!(x),
    }
}

/// The nodes' translations, rotations, scales and matrices written with [`short`] numbers.
fn shorten_nodes(nodes: &mut [Value]) {
    for node in nodes {
        for key in ["translation", "rotation", "scale", "matrix"] {
            if let Some(a) = node.get_mut(key).and_then(Value::as_array_mut) {
                for x in a.iter_mut() {
                    if let Some(v) = x.as_f64() {
                        *x = short(v);
                    }
                }
            }
        }
    }
}

/// Collects the animation's accessors: floats in one buffer view, normalised 16-bit integers
/// in another, both appended to buffer 0 by [`Writer::finish`].
struct Writer {
    views: Vec<Value>,
    accessors: Vec<Value>,
    /// Index of the float view; the shorts' is the next.
    first_view: usize,
    floats: Vec<u8>,
    shorts: Vec<u8>,
}

fn width(ty: &str) -> usize {
    match ty {
        "SCALAR" => 1,
        "VEC3" => 3,
        _ => 4,
    }
}

impl Writer {
    fn new(views: Vec<Value>, accessors: Vec<Value>) -> Writer {
        Writer {
            first_view: views.len(),
            views,
            accessors,
            floats: Vec::new(),
            shorts: Vec::new(),
        }
    }

    /// A float accessor of `values`; with `bounds` its min and max (animation inputs need them).
    fn floats(&mut self, values: &[f32], ty: &str, bounds: bool) -> usize {
        let offset = self.floats.len();
        self.floats
            .extend(values.iter().flat_map(|x| x.to_le_bytes()));
        let mut accessor = json!({
            "bufferView": self.first_view,
            "byteOffset": offset,
            "componentType": 5126,
            "count": values.len() / width(ty),
            "type": ty,
        });
        if bounds {
            let lo = values.iter().copied().fold(f32::INFINITY, f32::min);
            let hi = values.iter().copied().fold(f32::NEG_INFINITY, f32::max);
            accessor["min"] = json!([lo]);
            accessor["max"] = json!([hi]);
        }
        self.accessors.push(accessor);
        self.accessors.len() - 1
    }

    /// A normalised signed 16-bit accessor of `values` (each in [-1, 1]), rounded to nearest.
    fn shorts(&mut self, values: &[f32], ty: &str) -> usize {
        let offset = self.shorts.len();
        self.shorts.extend(
            values
                .iter()
                .flat_map(|x| ((x.clamp(-1.0, 1.0) * 32767.0).round() as i16).to_le_bytes()),
        );
        self.accessors.push(json!({
            "bufferView": self.first_view + 1,
            "byteOffset": offset,
            "componentType": 5122,
            "normalized": true,
            "count": values.len() / width(ty),
            "type": ty,
        }));
        self.accessors.len() - 1
    }

    /// Appends the views' bytes to `bin` (each 4-aligned) and the views: the float view (never
    /// empty: the key times are in it), then the shorts' if any accessor is in it.
    fn finish(&mut self, bin: &mut Vec<u8>) {
        for data in [
            std::mem::take(&mut self.floats),
            std::mem::take(&mut self.shorts),
        ] {
            if data.is_empty() {
                continue;
            }
            bin.resize(bin.len().next_multiple_of(4), 0);
            let offset = bin.len();
            bin.extend_from_slice(&data);
            self.views.push(json!({
                "buffer": 0,
                "byteOffset": offset,
                "byteLength": data.len(),
            }));
        }
    }
}
