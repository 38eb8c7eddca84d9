//! One FBX mesh instance as a [`SkinnedMesh`]: triangles, vertices split by corner attributes,
//! the skin's clusters as a palette, blend shapes, UVs.

use std::collections::HashMap;

use glam::{Affine3A, Mat3, Vec3};

use super::{affine, vec3, Frame};
use crate::error::{Error, Result};
use crate::io::gltf::{Attribute, Extras, PrimitiveExtras};
use crate::io::Asset;
use crate::skin::{Influences, Skin, SkinnedMesh};

/// A morph target of one mesh: offsets added to some of its vertices at weight 1.
#[derive(Clone, Debug, PartialEq)]
pub struct BlendShape {
    /// Index into `Asset::meshes`.
    pub mesh: usize,
    /// The blend channel's name (what animators key), and the shape's own.
    pub name: String,
    /// Name of the shape.
    pub shape: String,
    /// The channel's weight in the file (FBX's DeformPercent / 100).
    pub weight: f32,
    /// Vertices of the mesh the shape moves, and by how much (Y-up metres).
    pub vertices: Vec<u32>,
    /// Offset of each vertex at full weight, model units.
    pub offsets: Vec<Vec3>,
}

/// What [`build`] makes of one mesh instance.
pub(super) struct Built {
    pub mesh: SkinnedMesh,
    pub skin: Option<Skin>,
    pub blend_shapes: Vec<BlendShape>,
    /// glTF-convention UVs (v flipped), empty when the mesh has none.
    pub uvs: Vec<[f32; 2]>,
    /// FBX control point (position index) of each vertex.
    pub source_positions: Vec<u32>,
}

pub(super) fn build(
    file: &str,
    frame: &Frame,
    node: &ufbx::Node,
    m: &ufbx::Mesh,
    node_joint: usize,
    joint: &dyn Fn(u32) -> Option<usize>,
    asset: &Asset,
) -> Result<Built> {
    let name = node.element.name.to_string();
    let element = || format!("mesh '{name}'");
    let skin_deformer = match m.skin_deformers.len() {
        0 => None,
        1 => Some(&m.skin_deformers[0]),
        n => {
            return Err(Error::format(
                file,
                element(),
                format!("has {n} skin deformers (one is supported)"),
            ))
        }
    };
    // Rigid meshes live in the node's space (geometric transform folded in); skinned ones in
    // geometry space, which the clusters' matrices start from.
    let to_space = if skin_deformer.is_some() {
        Affine3A::IDENTITY
    } else {
        affine(&node.geometry_to_node)
    };
    let normal_matrix = Mat3::from(to_space.matrix3).inverse().transpose();

    let mut indices = Vec::with_capacity(m.num_triangles * 3);
    let mut corner_vertex: HashMap<(u32, u32, u32), u32> = HashMap::new();
    let mut corners: Vec<u32> = Vec::new();
    let mut scratch = vec![0u32; m.max_face_triangles * 3];
    for face in m.faces.iter() {
        if face.num_indices < 3 {
            continue;
        }
        let n = ufbx::triangulate_face(&mut scratch, m, *face) as usize;
        for &corner in &scratch[..n * 3] {
            let c = corner as usize;
            let key = (
                m.vertex_indices[c],
                attr_index(&m.vertex_normal.indices, c),
                attr_index(&m.vertex_uv.indices, c),
            );
            let next = corners.len() as u32;
            let v = *corner_vertex.entry(key).or_insert_with(|| {
                corners.push(corner);
                next
            });
            indices.push(v);
        }
    }
    let mut positions = Vec::with_capacity(corners.len());
    let mut normals = Vec::with_capacity(corners.len());
    let mut uvs = Vec::new();
    for &corner in &corners {
        let c = corner as usize;
        let p = vec3(m.vertex_position[c]);
        positions.push(frame.point(to_space.transform_point3(p)));
        if m.vertex_normal.exists {
            let n = normal_matrix * vec3(m.vertex_normal[c]);
            normals.push(frame.direction(n).normalize_or_zero());
        }
        if m.vertex_uv.exists {
            let uv = m.vertex_uv[c];
            uvs.push([uv.x as f32, 1.0 - uv.y as f32]);
        }
    }
    if positions.iter().chain(&normals).any(|v| !v.is_finite()) {
        return Err(Error::format(
            file,
            element(),
            "has a vertex or normal that is not a finite number",
        ));
    }

    let (skin, influences) = match skin_deformer {
        None => (None, Influences::default()),
        Some(d) => {
            let (skin, influences) =
                skin(file, frame, node, d, node_joint, joint, &corners, m, asset)?;
            (Some(skin), influences)
        }
    };
    let blend_shapes = blend_shapes(frame, m, &corners);
    Ok(Built {
        mesh: SkinnedMesh {
            name,
            node: node_joint,
            mesh: m.element.typed_id as usize,
            primitive: 0,
            skin: skin.as_ref().map(|_| asset.skins.len()),
            positions,
            normals,
            indices,
            influences,
        },
        skin,
        blend_shapes,
        uvs,
        source_positions: corners
            .iter()
            .map(|&c| m.vertex_indices[c as usize])
            .collect(),
    })
}

fn attr_index(indices: &ufbx::List<u32>, corner: usize) -> u32 {
    indices.get(corner).copied().unwrap_or(u32::MAX)
}

/// The palette (one entry per cluster, plus the mesh's node if some vertex no cluster weights)
/// and each vertex's influences.
#[allow(clippy::too_many_arguments)]
fn skin(
    file: &str,
    frame: &Frame,
    node: &ufbx::Node,
    d: &ufbx::SkinDeformer,
    node_joint: usize,
    joint: &dyn Fn(u32) -> Option<usize>,
    corners: &[u32],
    m: &ufbx::Mesh,
    asset: &Asset,
) -> Result<(Skin, Influences)> {
    let name = d.element.name.to_string();
    let element = || format!("skin deformer '{name}' of mesh '{}'", node.element.name);
    if d.clusters.is_empty() {
        return Err(Error::format(file, element(), "has no clusters"));
    }
    let mut joints = Vec::with_capacity(d.clusters.len() + 1);
    let mut inverse_binds = Vec::with_capacity(d.clusters.len() + 1);
    for c in d.clusters.iter() {
        let bone = c.bone_node.as_ref().ok_or_else(|| {
            Error::format(
                file,
                format!("skin cluster '{}'", c.element.name),
                "names no node (its bone is missing from the file)",
            )
        })?;
        let j = joint(bone.element.typed_id).ok_or_else(|| {
            Error::format(
                file,
                format!("skin cluster '{}'", c.element.name),
                format!(
                    "names node '{}', which is not in the scene",
                    bone.element.name
                ),
            )
        })?;
        joints.push(j as u32);
        inverse_binds.push(frame.matrix(affine(&c.geometry_to_bone)));
    }
    // Vertices no cluster weights follow the mesh's node; its palette entry exists only when
    // needed (a skin's joints should share a root, and the mesh node is rarely under it).
    let weights_of = |corner: u32| -> &[ufbx::SkinWeight] {
        let v = m.vertex_indices[corner as usize] as usize;
        let sv = d.vertices.get(v).copied().unwrap_or_default();
        let begin = sv.weight_begin as usize;
        d.weights
            .get(begin..begin + sv.num_weights as usize)
            .unwrap_or(&[])
    };
    let is_unweighted = |list: &[ufbx::SkinWeight]| {
        let sum: f64 = list.iter().map(|w| w.weight).sum();
        // A NaN sum counts as no weight, as a zero one does.
        list.is_empty() || sum.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater)
    };
    let unweighted = joints.len();
    if corners.iter().any(|&c| is_unweighted(weights_of(c))) {
        joints.push(node_joint as u32);
        inverse_binds.push(frame.matrix(affine(&node.geometry_to_node)));
    }
    let skin = Skin::new(name.clone(), joints, inverse_binds, asset.skeleton.len())
        .map_err(|e| e.in_file(file))?;

    let width = d.max_weights_per_vertex.max(1);
    let mut js = Vec::with_capacity(corners.len() * width);
    let mut ws = Vec::with_capacity(corners.len() * width);
    for &corner in corners {
        let list = weights_of(corner);
        if is_unweighted(list) {
            js.push(unweighted as u16);
            ws.push(1.0);
            js.extend(std::iter::repeat_n(0, width - 1));
            ws.extend(std::iter::repeat_n(0.0, width - 1));
            continue;
        }
        for w in list.iter().take(width) {
            js.push(w.cluster_index as u16);
            ws.push(w.weight as f32);
        }
        let pad = width - list.len().min(width);
        js.extend(std::iter::repeat_n(0, pad));
        ws.extend(std::iter::repeat_n(0.0, pad));
    }
    let influences = Influences::new(width, js, ws, skin.len())
        .map_err(|e| Error::format(file, element(), e.to_string()))?;
    Ok((skin, influences))
}

fn blend_shapes(frame: &Frame, m: &ufbx::Mesh, corners: &[u32]) -> Vec<BlendShape> {
    // Position index → the split vertices made from it.
    let mut of_position: HashMap<u32, Vec<u32>> = HashMap::new();
    for (v, &corner) in corners.iter().enumerate() {
        of_position
            .entry(m.vertex_indices[corner as usize])
            .or_default()
            .push(v as u32);
    }
    let mut out = Vec::new();
    for d in m.blend_deformers.iter() {
        for ch in d.channels.iter() {
            for key in ch.keyframes.iter() {
                let shape = &key.shape;
                let mut vertices = Vec::new();
                let mut offsets = Vec::new();
                for (&p, &o) in shape
                    .offset_vertices
                    .iter()
                    .zip(shape.position_offsets.iter())
                {
                    let offset = frame.point(vec3(o));
                    for &v in of_position.get(&p).map(Vec::as_slice).unwrap_or(&[]) {
                        vertices.push(v);
                        offsets.push(offset);
                    }
                }
                out.push(BlendShape {
                    mesh: 0,
                    name: ch.element.name.to_string(),
                    shape: shape.element.name.to_string(),
                    weight: ch.weight as f32,
                    vertices,
                    offsets,
                });
            }
        }
    }
    out
}

/// UVs as glTF pass-through data, so that export writes them; `None` when no mesh has any.
pub(super) fn extras(asset: &Asset, uvs: Vec<Vec<[f32; 2]>>) -> Option<Box<Extras>> {
    if uvs.iter().all(Vec::is_empty) {
        return None;
    }
    let primitives = uvs
        .into_iter()
        .zip(&asset.meshes)
        .map(|(uv, m)| PrimitiveExtras {
            material: None,
            attributes: if uv.len() == m.vertex_count() {
                vec![Attribute {
                    semantic: "TEXCOORD_0".to_string(),
                    components: 2,
                    values: uv.into_iter().flatten().collect(),
                }]
            } else {
                Vec::new()
            },
        })
        .collect();
    Some(Box::new(Extras {
        primitives,
        ..Default::default()
    }))
}
