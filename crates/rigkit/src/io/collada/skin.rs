//! `<controller><skin>`: bind shape matrix, joint names, inverse bind matrices and
//! `<vertex_weights>` (any number of influences per Collada position).

use glam::Mat4;
use roxmltree::Node;

use super::doc::{child, row_major, Doc};
use crate::error::Result;

/// Most controllers followed from an instance to its geometry (`<skin source>` may name a morph).
const MAX_CONTROLLER_CHAIN: usize = 8;

pub(super) struct SkinData<'a> {
    /// The `<geometry>` the skin deforms.
    pub geometry: Node<'a, 'a>,
    /// File space, row-major parsed.
    pub bind_shape: Mat4,
    pub joint_names: Vec<&'a str>,
    pub inverse_binds: Vec<Mat4>,
    /// Influences of Collada position `p` are `influences[starts[p]..starts[p + 1]]`.
    pub starts: Vec<usize>,
    /// (palette index, weight); influences on the bind shape itself (joint -1) are dropped.
    pub influences: Vec<(u16, f32)>,
}

/// The geometry under a chain of controllers (`<morph>` controllers contribute their base mesh).
pub(super) fn base_geometry<'a>(
    doc: &Doc<'a, 'a>,
    mut from: Node<'a, 'a>,
    mut url: &'a str,
) -> Result<Node<'a, 'a>> {
    for _ in 0..MAX_CONTROLLER_CHAIN {
        let target = doc.resolve(from, url)?;
        match target.tag_name().name() {
            "geometry" => return Ok(target),
            "controller" => {
                let inner = target
                    .children()
                    .find(|c| matches!(c.tag_name().name(), "skin" | "morph"))
                    .ok_or_else(|| doc.err(target, "has neither <skin> nor <morph>"))?;
                from = inner;
                url = doc.attr(inner, "source")?;
            }
            other => {
                return Err(doc.err(
                    from,
                    format!(
                        "reference '{url}' names a <{other}>, expected a geometry or controller"
                    ),
                ))
            }
        }
    }
    Err(doc.err(
        from,
        format!("more than {MAX_CONTROLLER_CHAIN} controllers chained (a cycle?)"),
    ))
}

pub(super) fn read_skin<'a>(doc: &Doc<'a, 'a>, controller: Node<'a, 'a>) -> Result<SkinData<'a>> {
    let skin = doc.child(controller, "skin")?;
    let geometry = base_geometry(doc, skin, doc.attr(skin, "source")?)?;
    let bind_shape = match child(skin, "bind_shape_matrix") {
        Some(n) => row_major(&doc.fixed_floats(n, 16)?),
        None => Mat4::IDENTITY,
    };
    let joints = doc.child(skin, "joints")?;
    let joint_inputs = doc.inputs(joints)?;
    let find = |inputs: &[super::doc::Input<'a, 'a>], semantic: &str, owner: Node<'a, 'a>| {
        inputs
            .iter()
            .find(|i| i.semantic == semantic)
            .map(|i| i.source)
            .ok_or_else(|| doc.err(owner, format!("has no {semantic} input")))
    };
    let names = doc.name_source(find(&joint_inputs, "JOINT", joints)?)?;
    let joint_names = names.values.clone();
    if joint_names.len() > u16::MAX as usize {
        return Err(doc.err(
            joints,
            format!(
                "{} joints is more than the 65,535 supported",
                joint_names.len()
            ),
        ));
    }
    let ibm_source = find(&joint_inputs, "INV_BIND_MATRIX", joints)?;
    let ibm = doc.float_source(ibm_source)?;
    if ibm.stride != 16 || ibm.count() != joint_names.len() {
        return Err(doc.err(
            ibm_source,
            format!(
                "has {} elements of stride {}, expected {} matrices of 16",
                ibm.count(),
                ibm.stride,
                joint_names.len()
            ),
        ));
    }
    let inverse_binds = ibm.values.chunks_exact(16).map(row_major).collect();

    let vw = doc.child(skin, "vertex_weights")?;
    let vw_inputs = doc.inputs(vw)?;
    let stride = vw_inputs.iter().map(|i| i.offset + 1).max().unwrap_or(0);
    let joint_offset = vw_inputs
        .iter()
        .find(|i| i.semantic == "JOINT")
        .map(|i| i.offset);
    let weight_offset = vw_inputs
        .iter()
        .find(|i| i.semantic == "WEIGHT")
        .map(|i| i.offset);
    let (Some(joint_offset), Some(weight_offset)) = (joint_offset, weight_offset) else {
        return Err(doc.err(vw, "needs a JOINT and a WEIGHT input"));
    };
    // The weights' JOINT source is normally the <joints> one; map by name in case it is not.
    let vw_joint_source = find(&vw_inputs, "JOINT", vw)?;
    let palette: Vec<u16> = if vw_joint_source == find(&joint_inputs, "JOINT", joints)? {
        (0..joint_names.len() as u16).collect()
    } else {
        doc.name_source(vw_joint_source)?
            .values
            .iter()
            .map(|n| {
                joint_names
                    .iter()
                    .position(|j| j == n)
                    .map(|p| p as u16)
                    .ok_or_else(|| {
                        doc.err(
                            vw_joint_source,
                            format!("joint '{n}' is not among the skin's <joints>"),
                        )
                    })
            })
            .collect::<Result<_>>()?
    };
    let weight_source = find(&vw_inputs, "WEIGHT", vw)?;
    let weights = doc.float_source(weight_source)?;
    let vcount_node = doc.child(vw, "vcount")?;
    let vcount = doc.indices(vcount_node)?;
    let v_node = doc.child(vw, "v")?;
    let v = doc.ints(v_node)?;
    let total: usize = vcount.iter().map(|&c| c as usize).sum();
    if total.checked_mul(stride).is_none_or(|n| n > v.len()) {
        return Err(doc.err(
            v_node,
            format!(
                "has {} indices, <vcount> needs {total} pairs of {stride}",
                v.len()
            ),
        ));
    }
    let mut starts = Vec::with_capacity(vcount.len() + 1);
    let mut influences = Vec::with_capacity(total);
    let mut at = 0;
    for (p, &count) in vcount.iter().enumerate() {
        starts.push(influences.len());
        for _ in 0..count {
            let (j, w) = (v[at + joint_offset], v[at + weight_offset]);
            at += stride;
            let weight = usize::try_from(w)
                .ok()
                .and_then(|w| weights.get(w))
                .map(|w| w[0])
                .ok_or_else(|| {
                    doc.err(
                        v_node,
                        format!(
                            "position {p}: weight index {w} is out of range ({} weights)",
                            weights.count()
                        ),
                    )
                })?;
            if j == -1 {
                continue;
            }
            let joint = usize::try_from(j)
                .ok()
                .and_then(|j| palette.get(j))
                .ok_or_else(|| {
                    doc.err(
                        v_node,
                        format!(
                            "position {p}: joint index {j} is out of range ({} joints)",
                            palette.len()
                        ),
                    )
                })?;
            influences.push((*joint, weight));
        }
    }
    starts.push(influences.len());
    Ok(SkinData {
        geometry,
        bind_shape,
        joint_names,
        inverse_binds,
        starts,
        influences,
    })
}
