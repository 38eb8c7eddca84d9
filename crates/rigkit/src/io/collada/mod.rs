//! Collada (`.dae`) import: the visual scene's node hierarchy, skinned and rigid meshes, and
//! animations, as the same [`Asset`] the glTF loader returns.
//!
//! Conventions of the result (see the submodules for details):
//! - The skeleton is the whole node hierarchy of the scene, JOINT and NODE nodes alike, in
//!   depth-first document order (as for glTF: non-joint nodes take part in FK). Names are the
//!   nodes' `name`, else `id`, else `sid`, made unique with a `#k` suffix.
//! - Y up and metres: every matrix is conjugated by the `<up_axis>` rotation and `<unit>` scale
//!   (`frame.rs`), vertices are rotated and scaled.
//! - The skin's bind shape matrix is folded into the vertices (positions, and normals by its
//!   inverse transpose), as glTF has none; inverse bind matrices are kept as the file gives them.
//! - Each `<triangles>`/`<polylist>`/`<polygons>`/... element is one [`SkinnedMesh`]; vertices
//!   are de-indexed glTF-style and [`ColladaImport::source_positions`] maps them back.
//! - A skin (one per `<instance_controller>`) finds its joints by sid under the `<skeleton>`
//!   roots (several are allowed), then by name or id. Influences on joint -1 (the bind shape)
//!   are dropped and the rest renormalised; a vertex left without influences is an error.
//! - Animations become TRS tracks sampled from the node's whole transform stack (`anim.rs`:
//!   BEZIER sampled into LINEAR keys, channels with unresolved targets skipped).
//! - Not read: `<skew>` (an error), shear (dropped by the TRS decomposition), morph targets
//!   (a morph controller contributes its base mesh), external `file.dae#id` references (an
//!   error), animation of other than the first instance of an `<instance_node>`d node.

mod anim;
mod doc;
mod frame;
mod mesh;
mod scene;
mod skin;

use std::collections::HashMap;
use std::path::Path;

use glam::{Affine3A, Mat3, Vec3};
use roxmltree::Node;

use self::doc::{child, children, Doc};
use self::frame::Frame;
use self::scene::{local_matrix, Scene};
use self::skin::SkinData;
use super::Asset;
use crate::error::{Error, Result};
use crate::math::Transform;
use crate::skeleton::{JointDef, Skeleton};
use crate::skin::{Influences, Skin, SkinnedMesh};

/// An imported Collada file and what Collada has that [`Asset`] does not.
#[derive(Clone, Debug)]
pub struct ColladaImport {
    /// The imported asset.
    pub asset: Asset,
    /// For each of `asset.meshes`, the Collada position index (into the geometry's POSITION
    /// source, which `<vertex_weights>` also indexes) of each vertex.
    pub source_positions: Vec<Vec<u32>>,
}

/// Loads a `.dae` file.
pub fn load(path: &Path) -> Result<Asset> {
    import(path).map(|i| i.asset)
}

/// Loads a `.dae` file, keeping the map from vertices back to Collada positions.
pub fn import(path: &Path) -> Result<ColladaImport> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let file = path.display().to_string();
    let stem = path
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("animation");
    let text = std::str::from_utf8(&bytes)
        .map_err(|e| Error::format(&file, "file", format!("is not UTF-8 text ({e})")))?;
    parse(&file, text, stem)
}

/// Imports Collada text; `file` names it in errors, `clip_name` names the clip made when the
/// file has animations but no `<animation_clip>`.
pub fn parse(file: &str, text: &str, clip_name: &str) -> Result<ColladaImport> {
    // DTDs stay disallowed (roxmltree's default): Collada files have none, and entity expansion
    // is a way to make small files huge.
    let xml =
        roxmltree::Document::parse(text).map_err(|e| Error::format(file, "XML", e.to_string()))?;
    let doc = Doc::new(file, &xml)?;
    let root = xml.root_element();
    let frame = Frame::read(&doc, root)?;
    let scene = Scene::read(&doc, root)?;

    let joints = scene
        .nodes
        .iter()
        .map(|n| JointDef {
            name: n.name.clone(),
            parent: n.parent,
            rest: Transform::from_matrix(frame.matrix(local_matrix(&n.ops))),
        })
        .collect();
    let skeleton = Skeleton::new(joints).map_err(|e| e.in_file(file))?;

    let geometry_index: HashMap<_, usize> = child(root, "library_geometries")
        .map(|l| {
            children(l, "geometry")
                .enumerate()
                .map(|(i, g)| (g.id(), i))
                .collect()
        })
        .unwrap_or_default();
    let mut out = ColladaImport {
        asset: Asset {
            source: file.to_string(),
            skeleton,
            skins: Vec::new(),
            meshes: Vec::new(),
            clips: Vec::new(),
            bvh: None,
            extras: None,
        },
        source_positions: Vec::new(),
    };
    for (index, node) in scene.nodes.iter().enumerate() {
        for inst in node.xml.children() {
            let tag = inst.tag_name().name();
            if tag != "instance_geometry" && tag != "instance_controller" {
                continue;
            }
            let url = doc.attr(inst, "url")?;
            let target = doc.resolve(inst, url)?;
            let is_skin =
                target.tag_name().name() == "controller" && child(target, "skin").is_some();
            let (geometry, skin) = if is_skin {
                let data = skin::read_skin(&doc, target)?;
                let skin = build_skin(
                    &doc,
                    &scene,
                    &out.asset.skeleton,
                    &frame,
                    inst,
                    target,
                    &data,
                )?;
                out.asset.skins.push(skin);
                (data.geometry, Some((out.asset.skins.len() - 1, data)))
            } else {
                (skin::base_geometry(&doc, inst, url)?, None)
            };
            let mesh = *geometry_index
                .get(&geometry.id())
                .ok_or_else(|| doc.err(geometry, "is not in <library_geometries>"))?;
            for (primitive, prim) in mesh::read_geometry(&doc, geometry)?.into_iter().enumerate() {
                let (positions, normals, influences) = match &skin {
                    None => (
                        prim.positions.iter().map(|&p| frame.point(p)).collect(),
                        prim.normals
                            .iter()
                            .map(|&n| frame.direction(n).normalize_or_zero())
                            .collect(),
                        Influences::default(),
                    ),
                    Some((k, data)) => skinned_vertices(
                        &doc,
                        inst,
                        &frame,
                        data,
                        &prim,
                        out.asset.skins[*k].len(),
                    )?,
                };
                out.asset.meshes.push(SkinnedMesh {
                    name: node.name.clone(),
                    node: out.asset.skeleton.joint_of_source(index),
                    mesh,
                    primitive,
                    skin: skin.as_ref().map(|s| s.0),
                    positions,
                    normals,
                    indices: prim.indices,
                    influences,
                });
                out.source_positions.push(prim.source_positions);
            }
        }
    }
    let channels = anim::read_channels(&doc, root, &scene)?;
    let cx = anim::Context {
        doc: &doc,
        scene: &scene,
        skeleton: &out.asset.skeleton,
        frame: &frame,
    };
    out.asset.clips = anim::build_clips(&cx, root, &channels, clip_name)?;
    Ok(out)
}

/// The skin of one `<instance_controller>`: its joints found under its `<skeleton>` roots.
fn build_skin(
    doc: &Doc,
    scene: &Scene,
    skeleton: &Skeleton,
    frame: &Frame,
    inst: Node,
    controller: Node,
    data: &SkinData,
) -> Result<Skin> {
    let mut roots = Vec::new();
    for s in children(inst, "skeleton") {
        let url = s.text().unwrap_or("").trim();
        let node = doc.resolve_tag(s, url, "node")?;
        roots.push(
            scene
                .of_xml(node)
                .ok_or_else(|| doc.err(s, format!("'{url}' is not a node of the visual scene")))?,
        );
    }
    let joints = data
        .joint_names
        .iter()
        .map(|name| {
            scene
                .find_joint(&roots, name)
                .map(|j| skeleton.joint_of_source(j) as u32)
                .ok_or_else(|| {
                    doc.err(
                        inst,
                        format!("skin joint '{name}' is not found under the <skeleton> roots"),
                    )
                })
        })
        .collect::<Result<_>>()?;
    let inverse_binds = data
        .inverse_binds
        .iter()
        .map(|&m| Affine3A::from_mat4(frame.matrix(m)))
        .collect();
    let name = controller
        .attribute("name")
        .or(controller.attribute("id"))
        .unwrap_or("skin");
    Skin::new(name, joints, inverse_binds, skeleton.len()).map_err(|e| within(doc, controller, e))
}

/// Positions and normals with the bind shape matrix folded in, in Y-up metres, and influences
/// looked up through each vertex's Collada position.
fn skinned_vertices(
    doc: &Doc,
    inst: Node,
    frame: &Frame,
    data: &SkinData,
    prim: &mesh::Primitive,
    palette_len: usize,
) -> Result<(Vec<Vec3>, Vec<Vec3>, Influences)> {
    let bind = data.bind_shape;
    let normal_matrix = Mat3::from_mat4(bind).inverse().transpose();
    let positions: Vec<Vec3> = prim
        .positions
        .iter()
        .map(|&p| frame.point(bind.transform_point3(p)))
        .collect();
    let normals: Vec<Vec3> = prim
        .normals
        .iter()
        .map(|&n| frame.direction(normal_matrix * n).normalize_or_zero())
        .collect();
    if positions.iter().chain(&normals).any(|v| !v.is_finite()) {
        return Err(doc.err(inst, "the bind shape matrix makes vertices non-finite"));
    }
    let covered = data.starts.len() - 1;
    let range = |p: u32| -> Result<std::ops::Range<usize>> {
        let p = p as usize;
        if p >= covered {
            return Err(doc.err(
                inst,
                format!("<vertex_weights> covers {covered} positions, the mesh uses position {p}"),
            ));
        }
        Ok(data.starts[p]..data.starts[p + 1])
    };
    let mut width = 1;
    for &p in &prim.source_positions {
        width = width.max(range(p)?.len());
    }
    let mut joints = Vec::with_capacity(positions.len() * width);
    let mut weights = Vec::with_capacity(positions.len() * width);
    for &p in &prim.source_positions {
        let r = range(p)?;
        let pad = width - r.len();
        for &(j, w) in &data.influences[r] {
            joints.push(j);
            weights.push(w);
        }
        joints.extend(std::iter::repeat_n(0, pad));
        weights.extend(std::iter::repeat_n(0.0, pad));
    }
    let influences =
        Influences::new(width, joints, weights, palette_len).map_err(|e| within(doc, inst, e))?;
    Ok((positions, normals, influences))
}

/// An `Invalid` error from building library objects, placed at a Collada element.
fn within(doc: &Doc, node: Node, e: Error) -> Error {
    match e {
        Error::Invalid { element, problem } => doc.err(node, format!("{element}: {problem}")),
        other => other,
    }
}
