//! glTF 2.0 export (`.glb`, or `.gltf` with its buffer as a data URI): the skeleton as nodes,
//! skins, meshes (positions, normals, every influence as `JOINTS_n`/`WEIGHTS_n` sets of four, and
//! the UVs, colours and tangents an import kept), clips as animations with their interpolation,
//! and the materials, textures and images of [`Extras`] passed through unchanged.
//!
//! The document is built with `gltf-json`'s types and serialised by serde; the raw material
//! arrays are inserted into the serialised value, so that extensions rigkit does not model
//! survive. Node `k` of the output is skeleton joint `joint_of_source(k)`: a glTF import
//! exports with its node indices unchanged.

use std::collections::HashMap;
use std::path::Path;

use glam::{Quat, Vec3};
use gltf::json::{self, accessor, animation, buffer, mesh, scene, validation::Checked, Index};
use serde_json::Value;

use super::Extras;
use crate::anim::{Interpolation, Keyable, Track};
use crate::error::{Error, Result};
use crate::io::Asset;

/// Writes `asset` as `.glb` or `.gltf`, chosen by the file's extension.
pub fn save(path: &Path, asset: &Asset) -> Result<()> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let bytes = match ext.as_deref() {
        Some("glb") => to_glb(asset)?,
        Some("gltf") => to_gltf_json(asset)?,
        _ => {
            return Err(Error::format(
                path.display().to_string(),
                "file name",
                "expected a .glb or .gltf extension",
            ))
        }
    };
    std::fs::write(path, bytes).map_err(|e| Error::io(path, e))
}

/// The asset as a binary glTF (JSON chunk + BIN chunk).
pub fn to_glb(asset: &Asset) -> Result<Vec<u8>> {
    let (doc, bin) = document(asset)?;
    glb(doc, bin)
}

/// A document and its binary buffer as GLB bytes (buffer 0's byte length set here).
pub(super) fn glb(mut doc: Value, bin: Vec<u8>) -> Result<Vec<u8>> {
    if !bin.is_empty() {
        doc["buffers"][0] = serde_json::json!({ "byteLength": bin.len() });
    }
    let mut json =
        serde_json::to_vec(&doc).map_err(|e| Error::invalid("glTF export", e.to_string()))?;
    json.resize(json.len().next_multiple_of(4), b' ');
    let chunks = 8 + json.len() + if bin.is_empty() { 0 } else { 8 + bin.len() };
    let total = u32::try_from(12 + chunks)
        .map_err(|_| Error::invalid("glTF export", "GLB is larger than 4 GiB"))?;
    let mut out = Vec::with_capacity(total as usize);
    out.extend_from_slice(b"glTF");
    out.extend(2u32.to_le_bytes());
    out.extend(total.to_le_bytes());
    out.extend((json.len() as u32).to_le_bytes());
    out.extend(0x4E4F_534Au32.to_le_bytes());
    out.extend(json);
    if !bin.is_empty() {
        out.extend((bin.len() as u32).to_le_bytes());
        out.extend(0x004E_4942u32.to_le_bytes());
        out.extend(bin);
    }
    Ok(out)
}

/// The asset as one glTF JSON file whose buffer is a base64 data URI.
pub fn to_gltf_json(asset: &Asset) -> Result<Vec<u8>> {
    let (mut doc, bin) = document(asset)?;
    if !bin.is_empty() {
        let uri = format!(
            "data:application/octet-stream;base64,{}",
            base64::encode(&bin)
        );
        doc["buffers"][0] = serde_json::json!({ "byteLength": bin.len(), "uri": uri });
    }
    serde_json::to_vec_pretty(&doc).map_err(|e| Error::invalid("glTF export", e.to_string()))
}

/// The JSON document (buffer 0 still without its uri) and the binary buffer, padded to 4 bytes.
pub(super) fn document(asset: &Asset) -> Result<(Value, Vec<u8>)> {
    let mut b = Builder::default();
    b.root.asset = json::Asset {
        generator: Some("rigkit".into()),
        ..Default::default()
    };
    let extras = asset.extras.as_deref();
    nodes(&mut b, asset, extras)?;
    meshes(&mut b, asset, extras)?;
    for clip in &asset.clips {
        animation(&mut b, asset, clip);
    }
    let images = extras.map(|e| images(&mut b, e)).unwrap_or_default();
    b.bin.resize(b.bin.len().next_multiple_of(4), 0);
    if !b.bin.is_empty() {
        b.root.buffers.push(buffer::Buffer {
            byte_length: b.bin.len().into(),
            name: None,
            uri: None,
            extensions: None,
            extras: Default::default(),
        });
    }
    if let Some(e) = extras.filter(|e| !e.materials.is_empty() || !e.textures.is_empty()) {
        b.root.extensions_used = e.extensions_used.clone();
        b.root.extensions_required = e.extensions_required.clone();
    }
    let mut doc =
        serde_json::to_value(&b.root).map_err(|e| Error::invalid("glTF export", e.to_string()))?;
    if let (Some(e), Some(map)) = (extras, doc.as_object_mut()) {
        for (key, values) in [
            ("materials", &e.materials),
            ("textures", &e.textures),
            ("samplers", &e.samplers),
            ("images", &images),
        ] {
            if !values.is_empty() {
                map.insert(key.into(), Value::Array(values.clone()));
            }
        }
    }
    Ok((doc, b.bin))
}

/// The elements of an accessor: how many, of which component type and shape.
#[derive(Clone, Copy)]
struct Layout {
    count: usize,
    component: accessor::ComponentType,
    ty: accessor::Type,
    normalized: bool,
}

#[derive(Default)]
struct Builder {
    root: json::Root,
    bin: Vec<u8>,
    /// Key-time accessors already written, by the bits of their times (clips share them).
    times: HashMap<Vec<u32>, Index<json::Accessor>>,
}

impl Builder {
    fn view(&mut self, bytes: &[u8], target: Option<buffer::Target>) -> Index<buffer::View> {
        self.bin.resize(self.bin.len().next_multiple_of(4), 0);
        let offset = self.bin.len();
        self.bin.extend_from_slice(bytes);
        self.root.push(buffer::View {
            buffer: Index::new(0),
            byte_length: bytes.len().into(),
            byte_offset: Some(offset.into()),
            byte_stride: None,
            name: None,
            target: target.map(Checked::Valid),
            extensions: None,
            extras: Default::default(),
        })
    }

    /// A tightly packed accessor of `layout` over new bytes; `bounds` adds min/max (required for
    /// positions and key times).
    fn accessor(
        &mut self,
        bytes: &[u8],
        layout: Layout,
        target: Option<buffer::Target>,
        bounds: Option<(Vec<f32>, Vec<f32>)>,
    ) -> Index<json::Accessor> {
        let Layout {
            count,
            component,
            ty,
            normalized,
        } = layout;
        let view = self.view(bytes, target);
        let (min, max) = match bounds {
            Some((lo, hi)) => (Some(Value::from(lo)), Some(Value::from(hi))),
            None => (None, None),
        };
        self.root.push(json::Accessor {
            buffer_view: Some(view),
            byte_offset: None,
            count: count.into(),
            component_type: Checked::Valid(accessor::GenericComponentType(component)),
            extensions: None,
            extras: Default::default(),
            type_: Checked::Valid(ty),
            min,
            max,
            name: None,
            normalized,
            sparse: None,
        })
    }

    fn floats(
        &mut self,
        values: &[f32],
        ty: accessor::Type,
        target: Option<buffer::Target>,
        bounds: bool,
    ) -> Index<json::Accessor> {
        let n = ty.multiplicity();
        let bounds = bounds.then(|| {
            let mut lo = vec![f32::INFINITY; n];
            let mut hi = vec![f32::NEG_INFINITY; n];
            for c in values.chunks_exact(n) {
                for k in 0..n {
                    lo[k] = lo[k].min(c[k]);
                    hi[k] = hi[k].max(c[k]);
                }
            }
            (lo, hi)
        });
        let bytes: Vec<u8> = values.iter().flat_map(|x| x.to_le_bytes()).collect();
        self.accessor(
            &bytes,
            Layout {
                count: values.len() / n,
                component: accessor::ComponentType::F32,
                ty,
                normalized: false,
            },
            target,
            bounds,
        )
    }
}

/// Every skeleton joint as a node, in the caller's (file) order, and the scenes.
fn nodes(b: &mut Builder, asset: &Asset, extras: Option<&Extras>) -> Result<()> {
    let sk = &asset.skeleton;
    let n = sk.len();
    // The file's own names (duplicates allowed in glTF) where the import kept them.
    let file_names = extras.map_or_else(|| vec![None; n], |e| e.file_joint_names(sk));
    for k in 0..n {
        let j = sk.joint_of_source(k);
        let rest = sk.rest_pose()[j];
        b.root.nodes.push(json::Node {
            name: Some(
                file_names[j]
                    .clone()
                    .unwrap_or_else(|| sk.name(j).to_string()),
            ),
            translation: (rest.translation != Vec3::ZERO).then(|| rest.translation.into()),
            rotation: (rest.rotation != Quat::IDENTITY)
                .then(|| scene::UnitQuaternion(rest.rotation.to_array())),
            scale: (rest.scale != Vec3::ONE).then(|| rest.scale.into()),
            ..Default::default()
        });
    }
    // Children: the file's order when the import kept it and it still fits, else skeleton order.
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); n];
    for j in 0..n {
        if let Some(p) = sk.parent(j) {
            children[sk.source_index(p)].push(sk.source_index(j));
        }
    }
    if let Some(kept) = extras.map(|e| &e.children).filter(|c| c.len() == n) {
        for (now, before) in children.iter_mut().zip(kept) {
            let mut a = now.clone();
            let mut b = before.clone();
            a.sort_unstable();
            b.sort_unstable();
            if a == b {
                now.clone_from(before);
            }
        }
    }
    for (node, c) in b.root.nodes.iter_mut().zip(children) {
        if !c.is_empty() {
            node.children = Some(c.into_iter().map(|c| Index::new(c as u32)).collect());
        }
    }
    let roots: Vec<usize> = (0..n)
        .filter(|&j| sk.parent(j).is_none())
        .map(|j| sk.source_index(j))
        .collect();
    let is_root = |k: usize| k < n && sk.parent(sk.joint_of_source(k)).is_none();
    let kept =
        extras.filter(|e| !e.scenes.is_empty() && e.scenes.iter().flatten().all(|&k| is_root(k)));
    let (scenes, default) = match kept {
        Some(e) => (e.scenes.clone(), e.scene.filter(|&s| s < e.scenes.len())),
        // No nodes, no scene: glTF readers (gltf-json among them) require a scene's `nodes`.
        None if roots.is_empty() => (Vec::new(), None),
        None => (vec![roots], Some(0)),
    };
    for s in scenes {
        b.root.scenes.push(json::Scene {
            name: None,
            nodes: s.into_iter().map(|k| Index::new(k as u32)).collect(),
            extensions: None,
            extras: Default::default(),
        });
    }
    b.root.scene = default.map(|s| Index::new(s as u32));
    Ok(())
}

/// One glTF mesh per instancing node (and skin), primitives in the asset's order.
fn meshes(b: &mut Builder, asset: &Asset, extras: Option<&Extras>) -> Result<()> {
    let prim_extras = extras
        .map(|e| &e.primitives)
        .filter(|p| p.len() == asset.meshes.len());
    let materials = extras.map_or(0, |e| e.materials.len());
    // (instancing joint, skin) → indices into `asset.meshes`.
    type Group = ((usize, Option<usize>), Vec<usize>);
    let mut groups: Vec<Group> = Vec::new();
    for (i, m) in asset.meshes.iter().enumerate() {
        match groups.iter_mut().find(|(key, _)| *key == (m.node, m.skin)) {
            Some((_, list)) => list.push(i),
            None => groups.push(((m.node, m.skin), vec![i])),
        }
    }
    let skins = skins(b, asset)?;
    for ((joint, skin), list) in groups {
        let mut primitives = Vec::with_capacity(list.len());
        for &i in &list {
            let m = &asset.meshes[i];
            let element = || format!("mesh {} primitive {} ('{}')", m.mesh, m.primitive, m.name);
            let mut attributes = std::collections::BTreeMap::new();
            let flat: Vec<f32> = m.positions.iter().flat_map(|p| p.to_array()).collect();
            let target = Some(buffer::Target::ArrayBuffer);
            attributes.insert(
                Checked::Valid(mesh::Semantic::Positions),
                b.floats(&flat, accessor::Type::Vec3, target, true),
            );
            if !m.normals.is_empty() {
                if m.normals.len() != m.positions.len() {
                    return Err(Error::invalid(
                        element(),
                        "has a different number of normals and positions",
                    ));
                }
                let flat: Vec<f32> = m.normals.iter().flat_map(|p| p.to_array()).collect();
                attributes.insert(
                    Checked::Valid(mesh::Semantic::Normals),
                    b.floats(&flat, accessor::Type::Vec3, target, false),
                );
            }
            let mut material = None;
            if let Some(pe) = prim_extras.map(|p| &p[i]) {
                material = pe
                    .material
                    .filter(|&k| k < materials)
                    .map(|k| Index::new(k as u32));
                for a in pe
                    .attributes
                    .iter()
                    .filter(|a| a.values.len() == a.components * m.vertex_count())
                {
                    let Ok(semantic) = serde_json::from_value::<Checked<mesh::Semantic>>(
                        Value::from(a.semantic.as_str()),
                    ) else {
                        continue;
                    };
                    let ty = [
                        accessor::Type::Vec2,
                        accessor::Type::Vec3,
                        accessor::Type::Vec4,
                    ][a.components.clamp(2, 4) - 2];
                    attributes.insert(semantic, b.floats(&a.values, ty, target, false));
                }
            }
            if skin.is_some() {
                influences(b, m, &mut attributes)
                    .map_err(|e| Error::invalid(element(), e.to_string()))?;
            }
            if !m.indices.len().is_multiple_of(3)
                || m.indices.iter().any(|&x| x as usize >= m.vertex_count())
            {
                return Err(Error::invalid(
                    element(),
                    "indices are not whole triangles within the vertices",
                ));
            }
            let (bytes, component) = if m.vertex_count() <= u16::MAX as usize {
                (
                    m.indices
                        .iter()
                        .flat_map(|&x| (x as u16).to_le_bytes())
                        .collect::<Vec<u8>>(),
                    accessor::ComponentType::U16,
                )
            } else {
                (
                    m.indices.iter().flat_map(|&x| x.to_le_bytes()).collect(),
                    accessor::ComponentType::U32,
                )
            };
            let indices = b.accessor(
                &bytes,
                Layout {
                    count: m.indices.len(),
                    component,
                    ty: accessor::Type::Scalar,
                    normalized: false,
                },
                Some(buffer::Target::ElementArrayBuffer),
                None,
            );
            primitives.push(mesh::Primitive {
                attributes,
                extensions: None,
                extras: Default::default(),
                indices: Some(indices),
                material,
                mode: Checked::Valid(mesh::Mode::Triangles),
                targets: None,
            });
        }
        // The file's mesh name where the import kept one, else the node's.
        let first = &asset.meshes[list[0]];
        let name = extras
            .and_then(|e| e.mesh_names.get(first.mesh))
            .cloned()
            .flatten()
            .unwrap_or_else(|| first.name.clone());
        let mesh = b.root.push(json::Mesh {
            extensions: None,
            extras: Default::default(),
            name: Some(name),
            primitives,
            weights: None,
        });
        let skin = skin.map(|s| skins[s]);
        // A node holds one mesh; a second mesh of the same node goes to a new node (a child, so
        // that a rigid mesh follows it; skinned meshes ignore their node's transform).
        let k = asset.skeleton.source_index(joint);
        let node = if b.root.nodes[k].mesh.is_none() {
            k
        } else {
            let extra = b.root.push(json::Node {
                name: Some(format!(
                    "{}.mesh{}",
                    asset.skeleton.name(joint),
                    mesh.value()
                )),
                ..Default::default()
            });
            b.root.nodes[k]
                .children
                .get_or_insert_with(Vec::new)
                .push(extra);
            extra.value()
        };
        b.root.nodes[node].mesh = Some(mesh);
        b.root.nodes[node].skin = skin;
    }
    Ok(())
}

/// Skins with their inverse bind matrices; returns the glTF index of each asset skin.
fn skins(b: &mut Builder, asset: &Asset) -> Result<Vec<Index<json::Skin>>> {
    let mut out = Vec::with_capacity(asset.skins.len());
    for skin in &asset.skins {
        let mut joints = Vec::with_capacity(skin.joints.len());
        for &j in &skin.joints {
            if j as usize >= asset.skeleton.len() {
                return Err(Error::invalid(
                    format!("skin '{}'", skin.name),
                    format!("joint {j} is beyond the skeleton"),
                ));
            }
            joints.push(Index::new(asset.skeleton.source_index(j as usize) as u32));
        }
        let flat: Vec<f32> = skin
            .inverse_binds
            .iter()
            .flat_map(|m| glam::Mat4::from(*m).to_cols_array())
            .collect();
        let ibm = (!flat.is_empty()).then(|| b.floats(&flat, accessor::Type::Mat4, None, false));
        out.push(b.root.push(json::Skin {
            extensions: None,
            extras: Default::default(),
            inverse_bind_matrices: ibm,
            joints,
            name: Some(skin.name.clone()),
            skeleton: None,
        }));
    }
    Ok(out)
}

/// `JOINTS_n` (u8 or u16) and `WEIGHTS_n` (f32) sets of four; a width that is not a multiple of
/// four is padded with zero weights.
fn influences(
    b: &mut Builder,
    m: &crate::skin::SkinnedMesh,
    attributes: &mut std::collections::BTreeMap<Checked<mesh::Semantic>, Index<json::Accessor>>,
) -> Result<()> {
    let inf = &m.influences;
    let (w, n) = (inf.width(), inf.vertex_count());
    if w == 0 || n != m.vertex_count() {
        return Err(Error::invalid(
            "influences",
            format!("{n} influenced vertices for {} positions", m.vertex_count()),
        ));
    }
    let small = inf.max_joint() < 256;
    for set in 0..w.div_ceil(4) {
        let mut joints = Vec::with_capacity(n * 4 * if small { 1 } else { 2 });
        let mut weights = Vec::with_capacity(n * 16);
        for v in 0..n {
            for c in 4 * set..4 * set + 4 {
                let (j, wt) = if c < w {
                    (inf.joints()[v * w + c], inf.weights()[v * w + c])
                } else {
                    (0, 0.0)
                };
                if small {
                    joints.push(j as u8);
                } else {
                    joints.extend(j.to_le_bytes());
                }
                weights.extend(wt.to_le_bytes());
            }
        }
        let component = if small {
            accessor::ComponentType::U8
        } else {
            accessor::ComponentType::U16
        };
        let target = Some(buffer::Target::ArrayBuffer);
        let ja = b.accessor(
            &joints,
            Layout {
                count: n,
                component,
                ty: accessor::Type::Vec4,
                normalized: false,
            },
            target,
            None,
        );
        let wa = b.accessor(
            &weights,
            Layout {
                count: n,
                component: accessor::ComponentType::F32,
                ty: accessor::Type::Vec4,
                normalized: false,
            },
            target,
            None,
        );
        attributes.insert(Checked::Valid(mesh::Semantic::Joints(set as u32)), ja);
        attributes.insert(Checked::Valid(mesh::Semantic::Weights(set as u32)), wa);
    }
    Ok(())
}

/// One animation per clip with at least one track.
fn animation(b: &mut Builder, asset: &Asset, clip: &crate::anim::Clip) {
    let mut anim = json::Animation {
        extensions: None,
        extras: Default::default(),
        channels: Vec::new(),
        name: Some(clip.name.clone()),
        samplers: Vec::new(),
    };
    let node = |joint: u32| Index::new(asset.skeleton.source_index(joint as usize) as u32);
    for t in clip.translations() {
        let values: Vec<f32> = t.values.iter().flat_map(|v| v.to_array()).collect();
        channel(
            b,
            &mut anim,
            t,
            &values,
            accessor::Type::Vec3,
            node(t.joint),
            animation::Property::Translation,
        );
    }
    for t in clip.rotations() {
        let values: Vec<f32> = t.values.iter().flat_map(|v| v.to_array()).collect();
        channel(
            b,
            &mut anim,
            t,
            &values,
            accessor::Type::Vec4,
            node(t.joint),
            animation::Property::Rotation,
        );
    }
    for t in clip.scales() {
        let values: Vec<f32> = t.values.iter().flat_map(|v| v.to_array()).collect();
        channel(
            b,
            &mut anim,
            t,
            &values,
            accessor::Type::Vec3,
            node(t.joint),
            animation::Property::Scale,
        );
    }
    if !anim.channels.is_empty() {
        b.root.animations.push(anim);
    }
}

fn channel<T: Keyable>(
    b: &mut Builder,
    anim: &mut json::Animation,
    track: &Track<T>,
    values: &[f32],
    ty: accessor::Type,
    node: Index<json::Node>,
    path: animation::Property,
) {
    let key: Vec<u32> = track.times.iter().map(|t| t.to_bits()).collect();
    let input = match b.times.get(&key) {
        Some(&a) => a,
        None => {
            let a = b.floats(&track.times, accessor::Type::Scalar, None, true);
            b.times.insert(key, a);
            a
        }
    };
    let output = b.floats(values, ty, None, false);
    let interpolation = match track.interpolation {
        Interpolation::Step => animation::Interpolation::Step,
        Interpolation::Linear => animation::Interpolation::Linear,
        Interpolation::CubicSpline => animation::Interpolation::CubicSpline,
    };
    let sampler = Index::new(anim.samplers.len() as u32);
    anim.samplers.push(animation::Sampler {
        extensions: None,
        extras: Default::default(),
        input,
        interpolation: Checked::Valid(interpolation),
        output,
    });
    anim.channels.push(animation::Channel {
        sampler,
        target: animation::Target {
            extensions: None,
            extras: Default::default(),
            node,
            path: Checked::Valid(path),
        },
        extensions: None,
        extras: Default::default(),
    });
}

/// The kept images, their bytes moved into buffer views; returns their JSON.
fn images(b: &mut Builder, e: &Extras) -> Vec<Value> {
    e.images
        .iter()
        .map(|img| {
            let mut json = img.json.clone();
            if let (Some(bytes), Some(map)) = (&img.bytes, json.as_object_mut()) {
                let view = b.view(bytes, None);
                map.insert("bufferView".into(), Value::from(view.value()));
                let mime = img
                    .mime_type
                    .clone()
                    .or_else(|| sniff_mime(bytes).map(str::to_string));
                if let Some(mime) = mime {
                    map.insert("mimeType".into(), Value::from(mime));
                }
            }
            json
        })
        .collect()
}

fn sniff_mime(bytes: &[u8]) -> Option<&'static str> {
    if bytes.starts_with(b"\x89PNG") {
        Some("image/png")
    } else if bytes.starts_with(&[0xFF, 0xD8]) {
        Some("image/jpeg")
    } else {
        None
    }
}
