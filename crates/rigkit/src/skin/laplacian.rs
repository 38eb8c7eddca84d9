//! The cotangent Laplacian of a triangle mesh, assembled triangle by triangle so that it is
//! defined on non-manifold and open meshes too.
//!
//! Each triangle adds `cot θ` of each of its corners to the edge opposite, divided by the number
//! of triangles on that edge, as Blender's bone heat does (`meshlaplacian.cc`: "instead of *0.5
//! we divided by the number of faces of the edge"). On a manifold edge that is the usual
//! `½ (cot α + cot β)`; a boundary edge gets its one `cot θ`, an edge of three or more triangles
//! their mean. Negative weights (non-Delaunay edges) are kept: the operator is still the
//! stiffness matrix of linear finite elements, a sum of one positive semi-definite term per
//! triangle, so it is positive semi-definite whatever the signs, with the constants of each
//! triangle-connected part as its null space. (Clamping them to zero, as this module did first,
//! moved rigkit's heat weights up to 0.22 away from Blender's on CesiumMan, where 413 edges are
//! not Delaunay; [`clamped`](CotanLaplacian::clamped) is kept for the solve's fallback.)

use glam::{DVec3, Vec3};

/// A symmetric Laplacian as a list of weighted edges, with a lumped area per vertex.
#[derive(Clone, Debug, Default)]
pub struct CotanLaplacian {
    /// Number of vertices (rows of the operator).
    pub vertex_count: usize,
    /// Edges `(i, j, w)` with `i < j`, sorted, `w` of either sign: the operator is
    /// `Σ w (e_i − e_j)(e_i − e_j)ᵀ`. Every edge of a triangle of positive area is listed.
    pub edges: Vec<(u32, u32, f64)>,
    /// Mixed Voronoi area of each vertex (Meyer et al. 2003); they sum to the mesh's area.
    pub areas: Vec<f64>,
    /// Triangles of zero (or numerically zero) area, left out of the operator.
    pub degenerate_triangles: usize,
    /// Edges with three or more triangles.
    pub nonmanifold_edges: usize,
    /// Edges with one triangle (the rim of a hole or of an open surface).
    pub boundary_edges: usize,
    /// Edges whose summed cotangent weight is negative (not Delaunay).
    pub negative_edges: usize,
}

/// Builds the cotangent Laplacian of `triangles` (vertex indices, already checked to be in range
/// and distinct) over `positions`.
pub fn cotan_laplacian(positions: &[Vec3], triangles: &[[u32; 3]]) -> CotanLaplacian {
    let n = positions.len();
    let mut areas = vec![0.0f64; n];
    // (i, j, cotangent) per triangle side, then summed per edge and divided by the count.
    let mut sides: Vec<(u32, u32, f64)> = Vec::with_capacity(triangles.len() * 3);
    let mut degenerate = 0;
    for t in triangles {
        let p = t.map(|i| positions[i as usize].as_dvec3());
        let cross = (p[1] - p[0]).cross(p[2] - p[0]);
        let twice_area = cross.length();
        let longest = (0..3)
            .map(|k| p[k].distance_squared(p[(k + 1) % 3]))
            .fold(0.0, f64::max);
        // NaN counts as degenerate too.
        let has_area = twice_area > 1e-10 * longest;
        if !has_area {
            degenerate += 1;
            continue;
        }
        let mut cot = [0.0; 3];
        for k in 0..3 {
            let a = p[(k + 1) % 3] - p[k];
            let b = p[(k + 2) % 3] - p[k];
            cot[k] = a.dot(b) / twice_area;
        }
        for k in 0..3 {
            let (i, j) = (t[(k + 1) % 3], t[(k + 2) % 3]);
            sides.push((i.min(j), i.max(j), cot[k]));
        }
        mixed_areas(&p, t, &cot, 0.5 * twice_area, &mut areas);
    }
    sides.sort_by_key(|s| (s.0, s.1));
    let mut edges: Vec<(u32, u32, f64)> = Vec::with_capacity(sides.len() / 2 + 1);
    let (mut nonmanifold, mut boundary, mut negative) = (0, 0, 0);
    let mut s = 0;
    while s < sides.len() {
        let (i, j) = (sides[s].0, sides[s].1);
        let mut w = 0.0;
        let mut count = 0u32;
        while s < sides.len() && sides[s].0 == i && sides[s].1 == j {
            w += sides[s].2;
            count += 1;
            s += 1;
        }
        match count {
            1 => boundary += 1,
            2 => {}
            _ => nonmanifold += 1,
        }
        w /= f64::from(count);
        if w < 0.0 {
            negative += 1;
        }
        edges.push((i, j, w));
    }
    CotanLaplacian {
        vertex_count: n,
        edges,
        areas,
        degenerate_triangles: degenerate,
        nonmanifold_edges: nonmanifold,
        boundary_edges: boundary,
        negative_edges: negative,
    }
}

impl CotanLaplacian {
    /// The same operator with every negative edge weight set to zero: non-negative weights, so
    /// a heat solve on it obeys the maximum principle (for a system that the signed weights
    /// leave numerically indefinite on a mesh of slivers).
    pub fn clamped(&self) -> CotanLaplacian {
        let mut out = self.clone();
        for e in &mut out.edges {
            e.2 = e.2.max(0.0);
        }
        out
    }
}

/// Adds a triangle's mixed Voronoi areas to its corners: the Voronoi share when no angle is
/// obtuse, else half the area to the obtuse corner and a quarter to each other one.
fn mixed_areas(p: &[DVec3; 3], t: &[u32; 3], cot: &[f64; 3], area: f64, areas: &mut [f64]) {
    let obtuse = (0..3).find(|&k| cot[k] < 0.0);
    for k in 0..3 {
        let share = match obtuse {
            Some(o) if o == k => 0.5 * area,
            Some(_) => 0.25 * area,
            None => {
                // Voronoi: ⅛ Σ over the two sides at k of |side|² cot(opposite angle).
                let b = (k + 1) % 3;
                let c = (k + 2) % 3;
                0.125
                    * (p[k].distance_squared(p[b]) * cot[c] + p[k].distance_squared(p[c]) * cot[b])
            }
        };
        areas[t[k] as usize] += share;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn right_triangle_pair_has_the_textbook_weights() {
        // A unit square split along its diagonal 0-2: the diagonal faces two right angles
        // (cot 90° = 0); the sides, boundary edges, each face one 45° angle and take its whole
        // cot 45° = 1 (Blender's division by the number of triangles on the edge).
        let p = [Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y];
        let l = cotan_laplacian(&p, &[[0, 1, 2], [0, 2, 3]]);
        let w = |i, j| l.edges.iter().find(|e| e.0 == i && e.1 == j).unwrap().2;
        assert!(w(0, 2).abs() < 1e-12);
        assert!((w(0, 1) - 1.0).abs() < 1e-12 && (w(2, 3) - 1.0).abs() < 1e-12);
        assert_eq!(l.boundary_edges, 4);
        assert!((l.areas.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn non_manifold_fin_and_zero_area_triangles_are_counted() {
        let p = [
            Vec3::ZERO,
            Vec3::X,
            Vec3::Y,
            Vec3::Z,
            -Vec3::Y,
            Vec3::X * 2.0,
        ];
        // Three triangles on edge 0-1, and one collinear triangle 0-1-5.
        let l = cotan_laplacian(&p, &[[0, 1, 2], [0, 1, 3], [0, 1, 4], [0, 1, 5]]);
        assert_eq!(l.nonmanifold_edges, 1);
        assert_eq!(l.degenerate_triangles, 1);
        assert!(l.clamped().edges.iter().all(|e| e.2 >= 0.0));
    }
}
