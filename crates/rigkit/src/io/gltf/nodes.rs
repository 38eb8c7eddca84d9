//! The node hierarchy as a skeleton, and the default scene's traversal order.

use std::collections::HashSet;

use glam::{Mat4, Quat, Vec3};

use super::Doc;
use crate::error::Result;
use crate::math::Transform;
use crate::skeleton::{JointDef, Skeleton};

/// Every node as a joint, in file order (see the module docs for naming).
pub(super) fn skeleton(doc: &Doc) -> Result<Skeleton> {
    let nodes = &doc.root.nodes;
    let mut parent: Vec<Option<usize>> = vec![None; nodes.len()];
    for (i, node) in nodes.iter().enumerate() {
        for (k, c) in node.children.iter().flatten().enumerate() {
            let c = c.value();
            if c >= nodes.len() {
                return Err(doc.err(
                    format!("node {i} child {k}"),
                    format!("node {c} is out of range (the file has {})", nodes.len()),
                ));
            }
            if let Some(p) = parent[c] {
                return Err(doc.err(
                    format!("node {c}"),
                    format!("is a child of both node {p} and node {i}"),
                ));
            }
            parent[c] = Some(i);
        }
    }
    let names = unique_names(nodes.iter().map(|n| n.name.as_deref()));
    let mut joints = Vec::with_capacity(nodes.len());
    for (i, (node, name)) in nodes.iter().zip(names).enumerate() {
        joints.push(JointDef {
            name,
            parent: parent[i],
            rest: rest(doc, i, node)?,
        });
    }
    Skeleton::new(joints).map_err(|e| doc.within("node hierarchy", e))
}

/// Names in order, `node{index}` when absent, `.{index}` appended to a name already taken.
pub(super) fn unique_names<'a>(names: impl Iterator<Item = Option<&'a str>>) -> Vec<String> {
    let mut taken = HashSet::new();
    names
        .enumerate()
        .map(|(i, name)| {
            let mut name = name.map_or_else(|| format!("node{i}"), str::to_string);
            while taken.contains(&name) {
                name = format!("{name}.{i}");
            }
            taken.insert(name.clone());
            name
        })
        .collect()
}

fn rest(doc: &Doc, i: usize, node: &gltf::json::Node) -> Result<Transform> {
    let element = || format!("node {i}");
    if let Some(m) = node.matrix {
        if m.iter().any(|x| !x.is_finite()) {
            return Err(doc.err(element(), "matrix has a non-finite entry"));
        }
        if !is_affine(&m) {
            return Err(doc.err(
                element(),
                format!(
                    "matrix is not affine (bottom row {:?})",
                    [m[3], m[7], m[11], m[15]]
                ),
            ));
        }
        return Ok(Transform::from_matrix(Mat4::from_cols_array(&m)));
    }
    let translation = Vec3::from(node.translation.unwrap_or([0.0; 3]));
    let scale = Vec3::from(node.scale.unwrap_or([1.0; 3]));
    let r = Quat::from_array(node.rotation.map_or([0.0, 0.0, 0.0, 1.0], |q| q.0));
    if !(translation.is_finite() && scale.is_finite() && r.is_finite()) {
        return Err(doc.err(
            element(),
            "translation, rotation or scale has a non-finite entry",
        ));
    }
    let Some(rotation) = crate::math::unit_quat(r) else {
        return Err(doc.err(element(), "rotation is a zero quaternion"));
    };
    Ok(Transform {
        translation,
        rotation,
        scale,
    })
}

/// A column-major 4x4 matrix whose bottom row is (0, 0, 0, 1), up to float noise.
pub(super) fn is_affine(m: &[f32; 16]) -> bool {
    const TOL: f32 = 1e-5;
    m[3].abs() <= TOL && m[7].abs() <= TOL && m[11].abs() <= TOL && (m[15] - 1.0).abs() <= TOL
}

/// Node indices in depth-first pre-order of the default scene (scene 0 if none is set; children
/// in array order), each node once.
pub(super) fn default_scene_order(doc: &Doc) -> Result<Vec<usize>> {
    let root = doc.root;
    let scene = match root.scene {
        Some(s) => s.value(),
        None if root.scenes.is_empty() => return Ok(Vec::new()),
        None => 0,
    };
    let scene_json = root.scenes.get(scene).ok_or_else(|| {
        doc.err(
            "scene",
            format!(
                "default scene {scene} is out of range (the file has {})",
                root.scenes.len()
            ),
        )
    })?;
    let mut seen = vec![false; root.nodes.len()];
    let mut order = Vec::new();
    let mut stack: Vec<usize> = Vec::new();
    for (k, n) in scene_json.nodes.iter().enumerate() {
        let n = n.value();
        if n >= root.nodes.len() {
            return Err(doc.err(
                format!("scene {scene} node {k}"),
                format!(
                    "node {n} is out of range (the file has {})",
                    root.nodes.len()
                ),
            ));
        }
        stack.push(n);
        while let Some(i) = stack.pop() {
            if std::mem::replace(&mut seen[i], true) {
                continue;
            }
            order.push(i);
            // Children were range-checked when the skeleton was built.
            stack.extend(
                root.nodes[i]
                    .children
                    .iter()
                    .flatten()
                    .rev()
                    .map(|c| c.value()),
            );
        }
    }
    Ok(order)
}

#[cfg(test)]
mod tests {
    use super::unique_names;

    #[test]
    fn duplicate_and_missing_names_become_unique_in_file_order() {
        let names =
            unique_names([Some("a"), None, Some("a"), Some("a.2"), Some("node1")].into_iter());
        assert_eq!(names, ["a", "node1", "a.2", "a.2.3", "node1.4"]);
    }
}
