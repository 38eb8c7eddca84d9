//! Segment-against-mesh occlusion tests, for "can this vertex see that bone": a bounding volume
//! hierarchy over the triangles (median split on the longest axis) and the Möller–Trumbore
//! ray-triangle test. As in Blender's bone heat, only a triangle that faces the vertex (its
//! normal, by the winding, against the direction to the bone) blocks: a ray that leaves the
//! surface from inside on its way to the bone passes. Counting those exits too, as this module
//! did first, left 173 of CesiumMan's 3,273 vertices seeing no bone where Blender sees one.

use glam::Vec3;

/// Triangles per leaf at most.
const LEAF: usize = 4;

#[derive(Clone, Copy, Debug)]
struct Node {
    min: Vec3,
    max: Vec3,
    /// Leaf: first triangle in `order`; inner: index of the second child (the first follows).
    start: u32,
    /// Triangles in the leaf; 0 for an inner node.
    count: u32,
}

/// A bounding volume hierarchy over a triangle list.
pub(crate) struct TriangleBvh {
    nodes: Vec<Node>,
    /// Triangles in leaf order.
    order: Vec<u32>,
    triangles: Vec<[u32; 3]>,
    corners: Vec<[Vec3; 3]>,
    /// Unit normal of each triangle by its winding (zero when it has no area).
    normals: Vec<Vec3>,
}

impl TriangleBvh {
    /// Builds the hierarchy over `triangles` (indices into `positions`, in range).
    pub fn new(positions: &[Vec3], triangles: &[[u32; 3]]) -> TriangleBvh {
        let corners: Vec<[Vec3; 3]> = triangles
            .iter()
            .map(|t| t.map(|i| positions[i as usize]))
            .collect();
        let centroids: Vec<Vec3> = corners.iter().map(|c| (c[0] + c[1] + c[2]) / 3.0).collect();
        let mut order: Vec<u32> = (0..triangles.len() as u32).collect();
        let mut nodes = Vec::with_capacity(2 * triangles.len() / LEAF + 1);
        if !triangles.is_empty() {
            build(&corners, &centroids, &mut order, 0, &mut nodes);
        }
        let normals = corners
            .iter()
            .map(|c| (c[1] - c[0]).cross(c[2] - c[0]).normalize_or_zero())
            .collect();
        TriangleBvh {
            nodes,
            order,
            triangles: triangles.to_vec(),
            corners,
            normals,
        }
    }

    /// Whether some triangle not touching vertex `skip` and facing `from` (unit normal · unit
    /// direction < −1e-5, Blender's test) crosses the segment from `from` to `to` strictly
    /// between its ends (the ends moved in by `1e-5` of the length, as Blender does).
    pub fn blocked(&self, from: Vec3, to: Vec3, skip: u32) -> bool {
        if self.nodes.is_empty() {
            return false;
        }
        let d = to - from;
        let dir = d.normalize_or_zero();
        let inv = d.recip();
        let (t_min, t_max) = (1e-5f32, 1.0 - 1e-5f32);
        let mut stack = [0u32; 64];
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let index = stack[top];
            let node = self.nodes[index as usize];
            if !slab(node.min, node.max, from, inv, t_min, t_max) {
                continue;
            }
            if node.count == 0 {
                // Inner node: its first child follows it, `start` names the second.
                if top + 2 > stack.len() {
                    // Deeper than a median split of 2^60 triangles: cannot happen.
                    return true;
                }
                stack[top] = index + 1;
                stack[top + 1] = node.start;
                top += 2;
                continue;
            }
            for &t in &self.order[node.start as usize..(node.start + node.count) as usize] {
                if self.triangles[t as usize].contains(&skip)
                    || self.normals[t as usize].dot(dir) >= -1e-5
                {
                    continue;
                }
                if let Some(t_hit) = intersect(from, d, &self.corners[t as usize]) {
                    if t_hit > t_min && t_hit < t_max {
                        return true;
                    }
                }
            }
        }
        false
    }
}

/// Appends the node for `order[..]` (which starts at `offset` in the whole order) and its
/// subtree; returns the node's index.
fn build(
    corners: &[[Vec3; 3]],
    centroids: &[Vec3],
    order: &mut [u32],
    offset: usize,
    nodes: &mut Vec<Node>,
) -> usize {
    let (mut min, mut max) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    let (mut cmin, mut cmax) = (min, max);
    for &t in order.iter() {
        for c in &corners[t as usize] {
            min = min.min(*c);
            max = max.max(*c);
        }
        cmin = cmin.min(centroids[t as usize]);
        cmax = cmax.max(centroids[t as usize]);
    }
    let index = nodes.len();
    nodes.push(Node {
        min,
        max,
        start: offset as u32,
        count: order.len() as u32,
    });
    if order.len() <= LEAF {
        return index;
    }
    let extent = cmax - cmin;
    let axis = if extent.x >= extent.y && extent.x >= extent.z {
        0
    } else if extent.y >= extent.z {
        1
    } else {
        2
    };
    let mid = order.len() / 2;
    // Ties by triangle index, so that the tree does not depend on the selection algorithm.
    order.select_nth_unstable_by(mid, |&a, &b| {
        centroids[a as usize][axis]
            .total_cmp(&centroids[b as usize][axis])
            .then(a.cmp(&b))
    });
    let (left, right) = order.split_at_mut(mid);
    build(corners, centroids, left, offset, nodes);
    let second = build(corners, centroids, right, offset + mid, nodes);
    nodes[index].start = second as u32;
    nodes[index].count = 0;
    index
}

/// Whether the segment `from + t d`, `t ∈ [t0, t1]`, meets the box (`inv` is `1 / d`).
#[inline]
fn slab(min: Vec3, max: Vec3, from: Vec3, inv: Vec3, t0: f32, t1: f32) -> bool {
    let a = (min - from) * inv;
    let b = (max - from) * inv;
    let near = a.min(b).max_element().max(t0);
    let far = a.max(b).min_element().min(t1);
    // NaN (a zero direction component on the box's plane) compares false: counted as a hit.
    near.partial_cmp(&far) != Some(std::cmp::Ordering::Greater)
}

/// Möller–Trumbore: the parameter `t` at which `from + t d` meets the triangle, if it does.
#[inline]
fn intersect(from: Vec3, d: Vec3, c: &[Vec3; 3]) -> Option<f32> {
    let e1 = c[1] - c[0];
    let e2 = c[2] - c[0];
    let p = d.cross(e2);
    let det = e1.dot(p);
    if det.abs() < 1e-12 {
        return None;
    }
    let inv = 1.0 / det;
    let s = from - c[0];
    let u = s.dot(p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = d.dot(q) * inv;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    Some(e2.dot(q) * inv)
}
