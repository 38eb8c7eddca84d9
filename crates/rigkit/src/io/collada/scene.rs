//! `<visual_scene>`: the node hierarchy (JOINT and NODE alike, `<instance_node>` expanded) in
//! depth-first pre-order, each node's transform elements in document order, and joint look-up.

use std::collections::{HashMap, HashSet};

use glam::{Mat4, Quat, Vec3};
use roxmltree::{Node, NodeId};

use super::doc::{child, children, row_major, Doc};
use crate::error::Result;

/// Most `<instance_node>` nestings followed (guards against reference cycles).
const MAX_INSTANCE_DEPTH: usize = 64;
/// Most scene nodes built (guards against exponential `<instance_node>` fan-out).
const MAX_NODES: usize = 1 << 20;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Op {
    /// 16 numbers, row-major.
    Matrix,
    Translate,
    /// Axis x y z, angle in degrees.
    Rotate,
    Scale,
    /// Eye, interest, up.
    Lookat,
}

impl Op {
    pub fn len(self) -> usize {
        match self {
            Op::Matrix => 16,
            Op::Translate | Op::Scale => 3,
            Op::Rotate => 4,
            Op::Lookat => 9,
        }
    }
}

/// One transform element of a node.
#[derive(Clone, Debug)]
pub(super) struct TransformOp<'a> {
    pub op: Op,
    pub sid: Option<&'a str>,
    pub values: Vec<f32>,
}

pub(super) struct SceneNode<'a, 'i> {
    pub xml: Node<'a, 'i>,
    pub parent: Option<usize>,
    /// Unique among the scene's nodes: the node's name, else its id, else its sid.
    pub name: String,
    pub ops: Vec<TransformOp<'a>>,
}

pub(super) struct Scene<'a, 'i> {
    pub nodes: Vec<SceneNode<'a, 'i>>,
    /// First scene node built from each `<node>` element.
    by_xml: HashMap<NodeId, usize>,
    /// Scene nodes by `sid`, and by `name` or `id`, in pre-order (for joint look-up).
    by_sid: HashMap<&'a str, Vec<usize>>,
    by_name: HashMap<&'a str, Vec<usize>>,
}

impl<'a, 'i> Scene<'a, 'i> {
    /// Reads the visual scene named by `<scene><instance_visual_scene>`, else the first one.
    pub fn read(doc: &Doc<'a, 'i>, root: Node<'a, 'i>) -> Result<Self> {
        let instance = child(root, "scene").and_then(|s| child(s, "instance_visual_scene"));
        let visual = match instance {
            Some(inst) => Some(doc.resolve_tag(inst, doc.attr(inst, "url")?, "visual_scene")?),
            None => child(root, "library_visual_scenes").and_then(|l| child(l, "visual_scene")),
        };
        let mut scene = Scene {
            nodes: Vec::new(),
            by_xml: HashMap::new(),
            by_sid: HashMap::new(),
            by_name: HashMap::new(),
        };
        let Some(visual) = visual else {
            return Ok(scene);
        };
        let mut names = HashSet::new();
        // (element, parent scene node, <instance_node> depth), popped in document order.
        let mut stack: Vec<(Node, Option<usize>, usize)> =
            children(visual, "node").map(|n| (n, None, 0)).collect();
        stack.reverse();
        while let Some((xml, parent, depth)) = stack.pop() {
            if scene.nodes.len() == MAX_NODES {
                return Err(doc.err(xml, format!("the scene has more than {MAX_NODES} nodes")));
            }
            let index = scene.nodes.len();
            let ops = read_ops(doc, xml)?;
            let base = [
                xml.attribute("name"),
                xml.attribute("id"),
                xml.attribute("sid"),
            ]
            .into_iter()
            .flatten()
            .find(|s| !s.is_empty())
            .map_or_else(|| format!("node{index}"), str::to_string);
            let mut name = base.clone();
            while !names.insert(name.clone()) {
                name = format!("{base}#{}", names.len());
            }
            scene.by_xml.entry(xml.id()).or_insert(index);
            if let Some(sid) = xml.attribute("sid") {
                scene.by_sid.entry(sid).or_default().push(index);
            }
            let (name_attr, id_attr) = (xml.attribute("name"), xml.attribute("id"));
            for key in [name_attr, id_attr.filter(|&id| Some(id) != name_attr)]
                .into_iter()
                .flatten()
            {
                scene.by_name.entry(key).or_default().push(index);
            }
            scene.nodes.push(SceneNode {
                xml,
                parent,
                name,
                ops,
            });
            let mut kids = Vec::new();
            for c in xml.children() {
                match c.tag_name().name() {
                    "node" => kids.push((c, Some(index), depth)),
                    "instance_node" => {
                        if depth == MAX_INSTANCE_DEPTH {
                            return Err(doc.err(c, format!("<instance_node> nests deeper than {MAX_INSTANCE_DEPTH} (a cycle?)")));
                        }
                        let target = doc.resolve_tag(c, doc.attr(c, "url")?, "node")?;
                        kids.push((target, Some(index), depth + 1));
                    }
                    _ => {}
                }
            }
            stack.extend(kids.into_iter().rev());
        }
        Ok(scene)
    }

    /// The scene node built from a `<node>` element (its first instance).
    pub fn of_xml(&self, xml: Node) -> Option<usize> {
        self.by_xml.get(&xml.id()).copied()
    }

    /// Is `node` `root` or below it?
    fn is_under(&self, mut node: usize, root: usize) -> bool {
        loop {
            if node == root {
                return true;
            }
            match self.nodes[node].parent {
                Some(p) => node = p,
                None => return false,
            }
        }
    }

    /// The joint a skin names: by sid under the skeleton roots (Collada's rule), then by name or id
    /// under them, then by id anywhere (files without `<skeleton>` or with loose references).
    pub fn find_joint(&self, roots: &[usize], name: &str) -> Option<usize> {
        let under = |i: &&usize| roots.is_empty() || roots.iter().any(|&r| self.is_under(**i, r));
        let first_under = |map: &HashMap<&str, Vec<usize>>| {
            map.get(name).and_then(|v| v.iter().find(under)).copied()
        };
        first_under(&self.by_sid)
            .or_else(|| first_under(&self.by_name))
            .or_else(|| {
                let by_id = |i: &&usize| self.nodes[**i].xml.attribute("id") == Some(name);
                self.by_name
                    .get(name)
                    .and_then(|v| v.iter().find(by_id))
                    .copied()
            })
    }
}

fn read_ops<'a>(doc: &Doc<'a, '_>, node: Node<'a, '_>) -> Result<Vec<TransformOp<'a>>> {
    let mut ops = Vec::new();
    for c in node.children().filter(Node::is_element) {
        let op = match c.tag_name().name() {
            "matrix" => Op::Matrix,
            "translate" => Op::Translate,
            "rotate" => Op::Rotate,
            "scale" => Op::Scale,
            "lookat" => Op::Lookat,
            "skew" => return Err(doc.err(c, "<skew> transforms are not supported")),
            _ => continue,
        };
        let values = doc.fixed_floats(c, op.len())?;
        if let Some(k) = values.iter().position(|v| !v.is_finite()) {
            return Err(doc.err(c, format!("value {k} is not finite")));
        }
        ops.push(TransformOp {
            op,
            sid: c.attribute("sid"),
            values,
        });
    }
    Ok(ops)
}

/// One transform element as a matrix (file space).
pub(super) fn op_matrix(op: Op, v: &[f32]) -> Mat4 {
    match op {
        Op::Matrix => row_major(v),
        Op::Translate => Mat4::from_translation(Vec3::new(v[0], v[1], v[2])),
        Op::Rotate => {
            let axis = Vec3::new(v[0], v[1], v[2]);
            match axis.try_normalize() {
                Some(axis) => Mat4::from_quat(Quat::from_axis_angle(axis, v[3].to_radians())),
                None => Mat4::IDENTITY,
            }
        }
        Op::Scale => Mat4::from_scale(Vec3::new(v[0], v[1], v[2])),
        Op::Lookat => {
            let (eye, at, up) = (
                Vec3::new(v[0], v[1], v[2]),
                Vec3::new(v[3], v[4], v[5]),
                Vec3::new(v[6], v[7], v[8]),
            );
            // The node is placed like a camera looking from `eye` at `at`: the inverse of a view matrix.
            Mat4::look_at_rh(eye, at, up).inverse()
        }
    }
}

/// The node's local matrix: its transform elements multiplied in document order.
pub(super) fn local_matrix(ops: &[TransformOp]) -> Mat4 {
    ops.iter()
        .fold(Mat4::IDENTITY, |m, o| m * op_matrix(o.op, &o.values))
}
