//! `<geometry><mesh>`: triangles, polylist, polygons, trifans and tristrips, triangulated (polygons
//! as fans) and de-indexed into glTF-style vertices, one per distinct (position, normal) index pair.
//! Each vertex keeps the index of the Collada position it came from, which is what skin weights
//! (`<vertex_weights>`) are indexed by.

use std::collections::HashMap;

use glam::Vec3;
use roxmltree::Node;

use super::doc::{child, children, Doc, Source};
use crate::error::Result;

/// One primitive element, in file space.
pub(super) struct Primitive {
    pub positions: Vec<Vec3>,
    /// Empty when the primitive has no normals.
    pub normals: Vec<Vec3>,
    pub indices: Vec<u32>,
    /// Collada position index of each vertex.
    pub source_positions: Vec<u32>,
}

/// Where one corner of a polygon reads its position and normal in the `<p>` index tuple.
struct Layout<'s> {
    stride: usize,
    position_offset: usize,
    positions: &'s Source<f32>,
    /// Offset and source of the normals, when present.
    normals: Option<(usize, &'s Source<f32>)>,
}

/// The primitives of a `<geometry>` (lines and points are skipped: nothing to skin).
pub(super) fn read_geometry(doc: &Doc, geometry: Node) -> Result<Vec<Primitive>> {
    let Some(mesh) = child(geometry, "mesh") else {
        return Err(doc.err(
            geometry,
            "has no <mesh> (only polygon meshes are supported)",
        ));
    };
    let mut sources = HashMap::new();
    let mut out = Vec::new();
    for prim in mesh.children().filter(|c| {
        matches!(
            c.tag_name().name(),
            "triangles" | "polylist" | "polygons" | "trifans" | "tristrips"
        )
    }) {
        let inputs = doc.inputs(prim)?;
        let stride = inputs.iter().map(|i| i.offset + 1).max().unwrap_or(0);
        let vertex = inputs
            .iter()
            .find(|i| i.semantic == "VERTEX")
            .ok_or_else(|| doc.err(prim, "has no VERTEX input"))?;
        if vertex.source.tag_name().name() != "vertices" {
            return Err(doc.err(prim, "its VERTEX input does not name a <vertices>"));
        }
        let shared = doc.inputs(vertex.source)?;
        let position = shared
            .iter()
            .find(|i| i.semantic == "POSITION")
            .ok_or_else(|| doc.err(vertex.source, "has no POSITION input"))?;
        // Normals either share the position index (inside <vertices>) or have their own offset.
        let normal = match shared.iter().find(|i| i.semantic == "NORMAL") {
            Some(n) => Some((vertex.offset, n.source)),
            None => inputs
                .iter()
                .find(|i| i.semantic == "NORMAL")
                .map(|n| (n.offset, n.source)),
        };
        for n in [Some(position.source), normal.map(|n| n.1)]
            .into_iter()
            .flatten()
        {
            if let std::collections::hash_map::Entry::Vacant(e) = sources.entry(n.id()) {
                let s = doc.float_source(n)?;
                if s.stride < 3 {
                    return Err(doc.err(
                        n,
                        format!("has stride {}, expected at least 3 (x, y, z)", s.stride),
                    ));
                }
                e.insert(s);
            }
        }
        let layout = Layout {
            stride,
            position_offset: vertex.offset,
            positions: &sources[&position.source.id()],
            normals: normal.map(|(offset, n)| (offset, &sources[&n.id()])),
        };
        out.push(read_primitive(doc, prim, &layout)?);
    }
    Ok(out)
}

fn read_primitive(doc: &Doc, prim: Node, layout: &Layout) -> Result<Primitive> {
    let stride = layout.stride;
    // Triangles as corners of `stride` indices each.
    let mut triangle_corners: Vec<u32> = Vec::new();
    let whole = |p: &Vec<u32>, n: Node| {
        if p.len().is_multiple_of(stride) {
            Ok(())
        } else {
            Err(doc.err(
                n,
                format!(
                    "has {} indices, not a multiple of the {stride} inputs per corner",
                    p.len()
                ),
            ))
        }
    };
    match prim.tag_name().name() {
        "triangles" => {
            let p = match child(prim, "p") {
                Some(p) => (doc.indices(p)?, p),
                None => (Vec::new(), prim),
            };
            let count = doc.usize_attr(prim, "count", p.0.len() / (3 * stride).max(1))?;
            let needed = count.saturating_mul(3 * stride);
            if p.0.len() < needed {
                return Err(doc.err(
                    p.1,
                    format!("has {} indices, {count} triangles need {needed}", p.0.len()),
                ));
            }
            triangle_corners = p.0[..needed].to_vec();
        }
        "polylist" => {
            let p_node = doc.child(prim, "p")?;
            let p = doc.indices(p_node)?;
            let vcount_node = doc.child(prim, "vcount")?;
            let vcount = doc.indices(vcount_node)?;
            let mut at = 0usize;
            for (k, &n) in vcount.iter().enumerate() {
                let end = (n as usize)
                    .checked_mul(stride)
                    .and_then(|len| len.checked_add(at));
                match end {
                    Some(end) if end <= p.len() => {
                        fan(&p[at..end], stride, &mut triangle_corners);
                        at = end;
                    }
                    _ => {
                        return Err(doc.err(
                            vcount_node,
                            format!("polygon {k} runs past the end of <p> ({} indices)", p.len()),
                        ))
                    }
                }
            }
        }
        "polygons" => {
            for p_node in
                children(prim, "p").chain(children(prim, "ph").filter_map(|ph| child(ph, "p")))
            {
                let p = doc.indices(p_node)?;
                whole(&p, p_node)?;
                fan(&p, stride, &mut triangle_corners);
            }
        }
        // trifans, tristrips: each <p> is one fan or strip.
        strip_or_fan => {
            for p_node in children(prim, "p") {
                let p = doc.indices(p_node)?;
                whole(&p, p_node)?;
                let corners = p.len() / stride;
                for k in 2..corners {
                    let (a, b, c) = if strip_or_fan == "trifans" {
                        (0, k - 1, k)
                    } else if k % 2 == 0 {
                        (k - 2, k - 1, k)
                    } else {
                        (k - 1, k - 2, k)
                    };
                    for v in [a, b, c] {
                        triangle_corners.extend_from_slice(&p[v * stride..(v + 1) * stride]);
                    }
                }
            }
        }
    }
    deindex(doc, prim, layout, &triangle_corners)
}

/// A polygon's corners as a fan of triangles from its first corner.
fn fan(polygon: &[u32], stride: usize, out: &mut Vec<u32>) {
    let corner = |k: usize| &polygon[k * stride..(k + 1) * stride];
    for k in 2..polygon.len() / stride {
        for v in [0, k - 1, k] {
            out.extend_from_slice(corner(v));
        }
    }
}

/// One vertex per distinct (position, normal) index pair, in order of first use.
fn deindex(doc: &Doc, prim: Node, layout: &Layout, corners: &[u32]) -> Result<Primitive> {
    let mut out = Primitive {
        positions: Vec::new(),
        normals: Vec::new(),
        indices: Vec::new(),
        source_positions: Vec::new(),
    };
    let mut seen: HashMap<(u32, u32), u32> = HashMap::new();
    let vec3 = |s: &Source<f32>, i: u32, what: &str| -> Result<Vec3> {
        match s.get(i as usize) {
            Some(v) => Ok(Vec3::new(v[0], v[1], v[2])),
            None => Err(doc.err(
                prim,
                format!(
                    "{what} index {i} is out of range (the source has {})",
                    s.count()
                ),
            )),
        }
    };
    for corner in corners.chunks_exact(layout.stride) {
        let p = corner[layout.position_offset];
        let n = layout
            .normals
            .map_or(u32::MAX, |(offset, _)| corner[offset]);
        let next = out.positions.len() as u32;
        let v = *seen.entry((p, n)).or_insert(next);
        if v == next {
            out.positions.push(vec3(layout.positions, p, "position")?);
            if let Some((_, normals)) = layout.normals {
                out.normals.push(vec3(normals, n, "normal")?);
            }
            out.source_positions.push(p);
        }
        out.indices.push(v);
    }
    if let Some(k) = out
        .positions
        .iter()
        .chain(&out.normals)
        .position(|v| !v.is_finite())
    {
        return Err(doc.err(
            prim,
            format!(
                "vertex {} has a non-finite position or normal",
                k % out.positions.len().max(1)
            ),
        ));
    }
    Ok(out)
}
