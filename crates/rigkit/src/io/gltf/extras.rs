//! What an imported glTF file holds that rigkit does not interpret but an export must keep:
//! materials, textures, samplers and images as raw JSON (with the image bytes), each primitive's
//! material and extra vertex attributes (UVs, colours, tangents), and the scenes.

use serde_json::Value;

use super::Doc;
use crate::skin::SkinnedMesh;

/// Pass-through data of a glTF file, kept in [`Asset::extras`](crate::io::Asset::extras).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Extras {
    /// The file's `materials`, `textures` and `samplers` arrays, unchanged.
    pub materials: Vec<Value>,
    /// The document's textures, as JSON.
    pub textures: Vec<Value>,
    /// The document's samplers, as JSON.
    pub samplers: Vec<Value>,
    /// The document's images.
    pub images: Vec<Image>,
    /// `extensionsUsed` / `extensionsRequired` names that the arrays above refer to.
    pub extensions_used: Vec<String>,
    /// `extensionsRequired` names.
    pub extensions_required: Vec<String>,
    /// Parallel to `Asset::meshes`.
    pub primitives: Vec<PrimitiveExtras>,
    /// Root nodes of each scene as file node indices (= `Skeleton::source_index`), and the default.
    pub scenes: Vec<Vec<usize>>,
    /// The default scene.
    pub scene: Option<usize>,
    /// Children of each file node in the file's order (the skeleton keeps only parents).
    pub children: Vec<Vec<usize>>,
    /// Each file node's name as the file gives it (glTF allows duplicates; the skeleton's
    /// names are made unique), by file node index.
    pub node_names: Vec<Option<String>>,
    /// Each file mesh's name, by file mesh index (`SkinnedMesh::mesh`).
    pub mesh_names: Vec<Option<String>>,
}

impl Extras {
    /// Per joint of `skeleton`, the file's name of its node when the skeleton still has the name
    /// the import derived from it (`Head.24` for the second `Head`), else `None` (a joint that
    /// was renamed or added keeps the skeleton's name).
    pub fn file_joint_names(&self, skeleton: &crate::Skeleton) -> Vec<Option<String>> {
        let n = skeleton.len();
        if self.node_names.len() != n {
            return vec![None; n];
        }
        let derived = super::nodes::unique_names(self.node_names.iter().map(|n| n.as_deref()));
        (0..n)
            .map(|j| {
                let k = skeleton.source_index(j);
                match &self.node_names[k] {
                    Some(file) if derived[k] == skeleton.name(j) => Some(file.clone()),
                    _ => None,
                }
            })
            .collect()
    }
}

/// An image: its JSON without `uri` / `bufferView`, and its bytes when they could be read
/// (GLB buffer view, data URI or a file beside the document). `uri` is kept when they could not.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Image {
    /// The image's JSON without `uri` and `bufferView`.
    pub json: Value,
    /// The image's bytes, when they could be read.
    pub bytes: Option<Vec<u8>>,
    /// The image's MIME type, when known.
    pub mime_type: Option<String>,
}

/// What a primitive has beyond positions, normals, indices and influences.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PrimitiveExtras {
    /// Index of the primitive's material in `materials`.
    pub material: Option<usize>,
    /// `TEXCOORD_n`, `COLOR_n` and `TANGENT`, as floats (normalised integers converted).
    pub attributes: Vec<Attribute>,
}

/// A vertex attribute rigkit does not interpret, kept for export.
#[derive(Clone, Debug, PartialEq)]
pub struct Attribute {
    /// The glTF semantic, e.g. `TEXCOORD_0`.
    pub semantic: String,
    /// Components per vertex (2 for UVs, 3 or 4 for colours, 4 for tangents).
    pub components: usize,
    /// The values, `components` per vertex.
    pub values: Vec<f32>,
}

/// Collects the pass-through data. Unreadable extra attributes are dropped rather than failing the
/// import: they are not needed for animation.
pub(super) fn extras(
    doc: &Doc,
    raw: super::container::RawArrays,
    meshes: &[SkinnedMesh],
    external: &super::container::External,
) -> Extras {
    let (materials, textures, samplers) = (raw.materials, raw.textures, raw.samplers);
    let images = raw
        .images
        .into_iter()
        .map(|j| image(doc, j, external))
        .collect();
    // Extensions the kept arrays mention (the others, e.g. on nodes or meshes, are not exported).
    let kept = serde_json::to_string(&[&materials, &textures, &samplers]).unwrap_or_default();
    let mentioned = |names: &[String]| {
        names
            .iter()
            .filter(|e| kept.contains(&format!("\"{e}\"")))
            .cloned()
            .collect()
    };
    let primitives = meshes.iter().map(|m| primitive(doc, m)).collect();
    let scenes = doc
        .root
        .scenes
        .iter()
        .map(|s| s.nodes.iter().map(|n| n.value()).collect())
        .collect();
    Extras {
        materials,
        textures,
        samplers,
        images,
        extensions_used: mentioned(&doc.root.extensions_used),
        extensions_required: mentioned(&doc.root.extensions_required),
        primitives,
        scenes,
        scene: doc.root.scene.map(|s| s.value()),
        children: doc
            .root
            .nodes
            .iter()
            .map(|n| n.children.iter().flatten().map(|c| c.value()).collect())
            .collect(),
        node_names: doc.root.nodes.iter().map(|n| n.name.clone()).collect(),
        mesh_names: doc.root.meshes.iter().map(|m| m.name.clone()).collect(),
    }
}

fn image(doc: &Doc, mut json: Value, external: &super::container::External) -> Image {
    let mime_type = json
        .get("mimeType")
        .and_then(Value::as_str)
        .map(str::to_string);
    let bytes = if let Some(v) = json.get("bufferView").and_then(Value::as_u64) {
        view_bytes(doc, v as usize)
    } else if let Some(uri) = json.get("uri").and_then(Value::as_str) {
        if uri.starts_with("data:") {
            gltf::buffer::Data::from_source(gltf::buffer::Source::Uri(uri), None)
                .ok()
                .map(|d| d.0)
        } else {
            external.read(uri).ok()
        }
    } else {
        None
    };
    if let (Some(_), Some(map)) = (&bytes, json.as_object_mut()) {
        map.remove("uri");
        map.remove("bufferView");
    }
    Image {
        json,
        bytes,
        mime_type,
    }
}

fn view_bytes(doc: &Doc, view: usize) -> Option<Vec<u8>> {
    let v = doc.root.buffer_views.get(view)?;
    let start = v.byte_offset.map_or(0, |o| o.0) as usize;
    let end = start.checked_add(v.byte_length.0 as usize)?;
    doc.buffers
        .get(v.buffer.value())?
        .get(start..end)
        .map(<[u8]>::to_vec)
}

fn primitive(doc: &Doc, m: &SkinnedMesh) -> PrimitiveExtras {
    use gltf::json::accessor::Type;
    use gltf::json::mesh::Semantic;
    use gltf::json::validation::Checked;
    let Some(prim) = doc
        .root
        .meshes
        .get(m.mesh)
        .and_then(|mesh| mesh.primitives.get(m.primitive))
    else {
        return PrimitiveExtras::default();
    };
    let mut attributes = Vec::new();
    for (semantic, accessor) in &prim.attributes {
        let (name, types): (String, &[(Type, usize)]) = match semantic {
            Checked::Valid(Semantic::TexCoords(n)) => (format!("TEXCOORD_{n}"), &[(Type::Vec2, 2)]),
            Checked::Valid(Semantic::Colors(n)) => {
                (format!("COLOR_{n}"), &[(Type::Vec3, 3), (Type::Vec4, 4)])
            }
            Checked::Valid(Semantic::Tangents) => ("TANGENT".into(), &[(Type::Vec4, 4)]),
            _ => continue,
        };
        let ty = doc
            .root
            .accessors
            .get(accessor.value())
            .and_then(|a| match a.type_ {
                Checked::Valid(t) => types.iter().find(|(ty, _)| *ty == t).copied(),
                Checked::Invalid => None,
            });
        let Some((ty, components)) = ty else { continue };
        let what = format!("mesh {} primitive {} {name}", m.mesh, m.primitive);
        match doc.read_f32(accessor.value(), &what, ty, super::accessor::Floats::Any) {
            Ok(values)
                if values.len() == components * m.vertex_count()
                    && values.iter().all(|x| x.is_finite()) =>
            {
                attributes.push(Attribute {
                    semantic: name,
                    components,
                    values,
                })
            }
            _ => {}
        }
    }
    PrimitiveExtras {
        material: prim.material.map(|i| i.value()),
        attributes,
    }
}
