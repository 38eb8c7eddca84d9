//! Mesh primitives as triangle lists with positions, normals and joint influences.

use std::collections::BTreeSet;

use glam::Vec3;
use gltf::json::accessor::{ComponentType, Type};
use gltf::json::mesh::{Mode, Primitive, Semantic};
use gltf::json::validation::Checked;

use super::accessor::Floats;
use super::nodes::default_scene_order;
use super::Doc;
use crate::error::Result;
use crate::skeleton::Skeleton;
use crate::skin::{Influences, Skin, SkinnedMesh};

/// Every triangle primitive of every mesh node: default scene first (pre-order), then the rest.
pub(super) fn meshes(doc: &Doc, skeleton: &Skeleton, skins: &[Skin]) -> Result<Vec<SkinnedMesh>> {
    let mut order = default_scene_order(doc)?;
    let mut in_scene = vec![false; doc.root.nodes.len()];
    order.iter().for_each(|&n| in_scene[n] = true);
    order.extend((0..doc.root.nodes.len()).filter(|&n| !in_scene[n]));
    let mut out = Vec::new();
    for n in order {
        let node = &doc.root.nodes[n];
        let Some(m) = node.mesh.map(|m| m.value()) else {
            continue;
        };
        let mesh = doc.root.meshes.get(m).ok_or_else(|| {
            doc.err(
                format!("node {n}"),
                format!(
                    "mesh {m} is out of range (the file has {})",
                    doc.root.meshes.len()
                ),
            )
        })?;
        let skin = match node.skin.map(|s| s.value()) {
            Some(s) if s >= skins.len() => {
                return Err(doc.err(
                    format!("node {n}"),
                    format!("skin {s} is out of range (the file has {})", skins.len()),
                ))
            }
            s => s,
        };
        for (p, prim) in mesh.primitives.iter().enumerate() {
            let element = format!("mesh {m} primitive {p}");
            if !is_triangles(doc, &element, prim)? {
                continue;
            }
            let positions = read_vec3(doc, prim, &Semantic::Positions, &element)?
                .ok_or_else(|| doc.err(&element, "has no POSITION attribute"))?;
            let normals = read_vec3(doc, prim, &Semantic::Normals, &element)?.unwrap_or_default();
            if !normals.is_empty() && normals.len() != positions.len() {
                return Err(doc.err(
                    &element,
                    format!(
                        "{} normals for {} positions",
                        normals.len(),
                        positions.len()
                    ),
                ));
            }
            let indices = read_indices(doc, &element, prim, positions.len())?;
            let indices = triangles(doc, &element, prim, indices, positions.len())?;
            let influences = match skin {
                Some(s) => influences(doc, &element, prim, positions.len(), s, skins[s].len())?,
                None => Influences::default(),
            };
            out.push(SkinnedMesh {
                name: skeleton.name(skeleton.joint_of_source(n)).to_string(),
                node: skeleton.joint_of_source(n),
                mesh: m,
                primitive: p,
                skin,
                positions,
                normals,
                indices,
                influences,
            });
        }
    }
    Ok(out)
}

/// Whether the primitive is made of triangles (lists, strips, fans); points and lines are skipped.
fn is_triangles(doc: &Doc, element: &str, prim: &Primitive) -> Result<bool> {
    match prim.mode {
        Checked::Valid(Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan) => Ok(true),
        Checked::Valid(_) => Ok(false),
        Checked::Invalid => Err(doc.err(element, "invalid mode")),
    }
}

/// The index list, or `0..vertices` for a primitive without indices.
fn read_indices(doc: &Doc, element: &str, prim: &Primitive, vertices: usize) -> Result<Vec<u32>> {
    let Some(a) = prim.indices else {
        return Ok((0..vertices as u32).collect());
    };
    let allowed = [ComponentType::U8, ComponentType::U16, ComponentType::U32];
    doc.read_u32(
        a.value(),
        &format!("{element} indices"),
        Type::Scalar,
        &allowed,
    )
}

fn read_vec3(
    doc: &Doc,
    prim: &Primitive,
    semantic: &Semantic,
    element: &str,
) -> Result<Option<Vec<Vec3>>> {
    let Some(a) = prim.attributes.get(&Checked::Valid(semantic.clone())) else {
        return Ok(None);
    };
    let what = format!("{element} {}", semantic_name(semantic));
    let flat = doc.read_f32(a.value(), &what, Type::Vec3, Floats::Any)?;
    if let Some(i) = flat.iter().position(|x| !x.is_finite()) {
        return Err(doc.err(format!("{what} vertex {}", i / 3), "is not finite"));
    }
    Ok(Some(
        flat.chunks_exact(3)
            .map(|c| Vec3::new(c[0], c[1], c[2]))
            .collect(),
    ))
}

fn semantic_name(s: &Semantic) -> String {
    match s {
        Semantic::Positions => "POSITION".into(),
        Semantic::Normals => "NORMAL".into(),
        Semantic::Joints(n) => format!("JOINTS_{n}"),
        Semantic::Weights(n) => format!("WEIGHTS_{n}"),
        other => format!("{other:?}"),
    }
}

/// Checks indices against the vertex count and turns strips and fans into a triangle list, with
/// the vertex orders the specification gives (so that winding is kept).
fn triangles(
    doc: &Doc,
    element: &str,
    prim: &Primitive,
    idx: Vec<u32>,
    vertices: usize,
) -> Result<Vec<u32>> {
    if let Some(k) = idx.iter().position(|&i| i as usize >= vertices) {
        return Err(doc.err(
            format!("{element} indices"),
            format!("index {k} is {}, beyond the {vertices} vertices", idx[k]),
        ));
    }
    let tri =
        |n: usize, f: &dyn Fn(usize) -> [u32; 3]| (0..n.saturating_sub(2)).flat_map(f).collect();
    Ok(match prim.mode {
        Checked::Valid(Mode::TriangleStrip) => tri(idx.len(), &|i| {
            [idx[i], idx[i + 1 + i % 2], idx[i + 2 - i % 2]]
        }),
        Checked::Valid(Mode::TriangleFan) => tri(idx.len(), &|i| [idx[i + 1], idx[i + 2], idx[0]]),
        _ => {
            if !idx.len().is_multiple_of(3) {
                return Err(doc.err(
                    format!("{element} indices"),
                    format!("{} indices do not make whole triangles", idx.len()),
                ));
            }
            idx
        }
    })
}

/// Every JOINTS_n / WEIGHTS_n set concatenated, 4 influences per set, checked per vertex.
fn influences(
    doc: &Doc,
    element: &str,
    prim: &Primitive,
    vertices: usize,
    skin: usize,
    skin_len: usize,
) -> Result<Influences> {
    let sets = |f: fn(&Semantic) -> Option<u32>| -> BTreeSet<u32> {
        prim.attributes
            .keys()
            .filter_map(|k| {
                if let Checked::Valid(s) = k {
                    f(s)
                } else {
                    None
                }
            })
            .collect()
    };
    let joint_sets = sets(|s| {
        if let Semantic::Joints(n) = s {
            Some(*n)
        } else {
            None
        }
    });
    let weight_sets = sets(|s| {
        if let Semantic::Weights(n) = s {
            Some(*n)
        } else {
            None
        }
    });
    if joint_sets != weight_sets {
        return Err(doc.err(
            element,
            format!("JOINTS sets {joint_sets:?} and WEIGHTS sets {weight_sets:?} do not match"),
        ));
    }
    if joint_sets.is_empty() {
        return Err(doc.err(
            element,
            format!("is instanced with skin {skin} but has no JOINTS_0/WEIGHTS_0"),
        ));
    }
    let width = 4 * joint_sets.len();
    let mut joints = vec![0u16; vertices * width];
    let mut weights = vec![0f32; vertices * width];
    for (s, &set) in joint_sets.iter().enumerate() {
        let ja = prim.attributes[&Checked::Valid(Semantic::Joints(set))].value();
        let wa = prim.attributes[&Checked::Valid(Semantic::Weights(set))].value();
        let (jwhat, wwhat) = (
            format!("{element} JOINTS_{set}"),
            format!("{element} WEIGHTS_{set}"),
        );
        let j = doc.read_u32(
            ja,
            &jwhat,
            Type::Vec4,
            &[ComponentType::U8, ComponentType::U16],
        )?;
        let w = doc.read_f32(wa, &wwhat, Type::Vec4, Floats::Normalized)?;
        for (what, got) in [(&jwhat, j.len() / 4), (&wwhat, w.len() / 4)] {
            if got != vertices {
                return Err(doc.err(
                    what,
                    format!("has {got} elements for {vertices} vertices (POSITION)"),
                ));
            }
        }
        for v in 0..vertices {
            for c in 0..4 {
                let (jv, wv) = (j[4 * v + c], w[4 * v + c]);
                if !(wv.is_finite() && wv >= 0.0) {
                    return Err(doc.err(
                        format!("{wwhat} vertex {v}"),
                        format!("weight {wv} is not a finite non-negative number"),
                    ));
                }
                if wv > 0.0 && jv as usize >= skin_len {
                    return Err(doc.err(
                        format!("{jwhat} vertex {v}"),
                        format!("joint index {jv} is beyond skin {skin}'s {skin_len} joints"),
                    ));
                }
                joints[v * width + 4 * s + c] = jv as u16;
                weights[v * width + 4 * s + c] = wv;
            }
        }
    }
    if let Some(v) = weights
        .chunks_exact(width)
        .position(|w| w.iter().sum::<f32>() <= 0.0)
    {
        let names: Vec<String> = joint_sets.iter().map(|s| format!("WEIGHTS_{s}")).collect();
        return Err(doc.err(
            format!("{element} {} vertex {v}", names.join("+")),
            "weights sum to zero",
        ));
    }
    Influences::new(width, joints, weights, skin_len).map_err(|e| doc.within(element, e))
}
