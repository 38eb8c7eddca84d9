//! Bone-heat skin weights (Baran & Popović, "Automatic Rigging and Animation of 3D Characters",
//! SIGGRAPH 2007), the method behind Blender's Automatic Weights, made to weight every vertex of
//! a broken mesh.
//!
//! Per bone `j`, the weights solve `(−Δ + H) w_j = H p_j` on the surface: `Δ` the cotangent
//! Laplacian ([`super::laplacian`]), `H_i = n_i / d_i²` with `d_i` the distance from vertex `i`
//! to its nearest bone and `n_i` the number of bones at that distance that the vertex sees (no
//! triangle facing the vertex between it and the bone's nearest point: Blender's ray test),
//! `p_ij = 1 / n_i` for those bones. As in Blender, the distance is divided by
//! `½ (cos + 1.001)`, the cosine between the vertex normal (the normalised sum of its triangles'
//! unit normals) and the direction from the bone, so that a bone behind the surface counts as
//! far; and the Laplacian has Blender's scale, `⅛ Σ cot` per manifold edge over the mixed
//! Voronoi area (Blender's `½ / area` row scale with its `cot / triangles on the edge` weights;
//! on the cylinder `¼` gave 7× farther weights), negative (non-Delaunay) weights kept as
//! Blender keeps them. Multiplied by the areas the system is symmetric positive definite on
//! every connected part that has some heat: one sparse Cholesky factorisation (faer, AMD
//! ordering) serves every bone.
//!
//! A connected part where no vertex sees its nearest bone (a separate eyeball, an armour plate
//! over the body) has no heat and the system is singular there (Blender then fails with "failed
//! to find solution for one or more bones"). Such parts are weighted by the distance fallback
//! instead: [`super::distance_weights`] per vertex, falloff 8 — a documented simplification of
//! geodesic voxel binding (Dionne & de Lasa 2013) that ignores the voxel geodesics. Vertices in
//! no triangle take the same fallback. [`HeatReport`] says which path served how many vertices.
//!
//! Weights are then clamped to `[0, 1]`, those below [`HeatOptions::prune`] dropped (Blender
//! drops below 0.05), the `max_influences` largest kept and normalised to sum 1.

use faer::linalg::solvers::Solve;
use faer::sparse::{SparseColMat, Triplet};
use faer::{Mat, Side};
use glam::Vec3;

use super::laplacian::{cotan_laplacian, CotanLaplacian};
use super::visibility::TriangleBvh;
use super::{distance_weights, BoneSegment, Influences};
use crate::error::{Error, Result};

/// Options of [`heat_weights`].
#[derive(Clone, Copy, Debug)]
pub struct HeatOptions {
    /// Influences kept per vertex (any number ≥ 1; the largest weights win).
    pub max_influences: usize,
    /// Weights below this are dropped before normalising (Blender: 0.05).
    pub prune: f32,
    /// Falloff of the distance fallback (see [`super::distance_weights`]).
    pub fallback_falloff: f32,
}

impl Default for HeatOptions {
    fn default() -> HeatOptions {
        HeatOptions {
            max_influences: 4,
            prune: 0.05,
            fallback_falloff: 8.0,
        }
    }
}

/// What [`heat_weights`] did with a mesh.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct HeatReport {
    /// Vertices of the mesh.
    pub vertices: usize,
    /// Vertices weighted by the heat solve.
    pub heat_vertices: usize,
    /// Vertices weighted by the distance fallback (parts no bone sees, and loose vertices).
    pub fallback_vertices: usize,
    /// Vertices in heated parts that see no bone themselves (weighted by diffusion alone).
    pub unseen_vertices: usize,
    /// Connected parts (through edges of positive weight), and how many took the fallback.
    pub parts: usize,
    /// Connected parts that took the distance fallback.
    pub fallback_parts: usize,
    /// Zero-area triangles left out of the Laplacian.
    pub degenerate_triangles: usize,
    /// Edges with three or more triangles.
    pub nonmanifold_edges: usize,
    /// Edges with one triangle.
    pub boundary_edges: usize,
    /// Negative (non-Delaunay) edge weights clamped to zero: 0 unless the signed operator was
    /// numerically indefinite and the solve fell back to the clamped one (see
    /// [`super::laplacian`]).
    pub clamped_edges: usize,
}

impl std::fmt::Display for HeatReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} vertices: {} by heat ({} unseen), {} by distance fallback; {} parts ({} fallback); \
             {} degenerate triangles, {} non-manifold, {} boundary, {} clamped edges",
            self.vertices,
            self.heat_vertices,
            self.unseen_vertices,
            self.fallback_vertices,
            self.parts,
            self.fallback_parts,
            self.degenerate_triangles,
            self.nonmanifold_edges,
            self.boundary_edges,
            self.clamped_edges
        )
    }
}

/// Influences computed by [`heat_weights`], with the report of how.
#[derive(Clone, Debug)]
pub struct HeatWeights {
    /// The weights, as influences.
    pub influences: Influences,
    /// What the solve found about the mesh.
    pub report: HeatReport,
}

/// Bone-heat weights of the mesh `positions` / `indices` (three per triangle) for `bones`.
///
/// Errors name the problem: no triangles, an index out of range, a triangle that repeats a
/// vertex, a non-finite position or bone, no bones, every bone far outside the mesh (farther
/// from its bounding box than ten diagonals and than half the skeleton's extent: wrong units or
/// space), or a solve that failed.
pub fn heat_weights(
    positions: &[Vec3],
    indices: &[u32],
    bones: &[BoneSegment],
    options: &HeatOptions,
) -> Result<HeatWeights> {
    let input_triangles = check_input(positions, indices, bones, options)?;
    let (weld, welded) = weld(positions);
    let mut triangles = Vec::with_capacity(input_triangles.len());
    let mut collapsed = 0;
    for t in &input_triangles {
        let w = t.map(|i| weld[i as usize]);
        if w[0] == w[1] || w[1] == w[2] || w[0] == w[2] {
            collapsed += 1;
        } else {
            triangles.push(w);
        }
    }
    let mut h = heat_welded(&welded, &triangles, bones, options)?;
    h.report.degenerate_triangles += collapsed;
    if welded.len() == positions.len() {
        return Ok(HeatWeights {
            influences: h.influences,
            report: h.report,
        });
    }
    // Back to the input's vertices: each takes the weights of its welded vertex.
    let k = options.max_influences;
    let mut joints = Vec::with_capacity(positions.len() * k);
    let mut weights = Vec::with_capacity(positions.len() * k);
    let mut heat_vertices = 0;
    let mut unseen = 0;
    for &w in &weld {
        let w = w as usize;
        joints.extend_from_slice(&h.influences.joints()[w * k..(w + 1) * k]);
        weights.extend_from_slice(&h.influences.weights()[w * k..(w + 1) * k]);
        heat_vertices += usize::from(h.path[w] != Path::Fallback);
        unseen += usize::from(h.path[w] == Path::Unseen);
    }
    let palette_len = bones
        .iter()
        .map(|b| b.palette_index as usize + 1)
        .max()
        .unwrap_or(0);
    h.report.vertices = positions.len();
    h.report.heat_vertices = heat_vertices;
    h.report.unseen_vertices = unseen;
    h.report.fallback_vertices = positions.len() - heat_vertices;
    Ok(HeatWeights {
        influences: Influences::new(k, joints, weights, palette_len)?,
        report: h.report,
    })
}

/// How a welded vertex was weighted.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Path {
    Heat,
    Unseen,
    Fallback,
}

struct Welded {
    influences: Influences,
    report: HeatReport,
    path: Vec<Path>,
}

/// Merges vertices at bit-identical positions (UV and normal seams, non-indexed meshes): the
/// index of each input vertex's merged vertex, and the merged positions in order of first use.
fn weld(positions: &[Vec3]) -> (Vec<u32>, Vec<Vec3>) {
    let mut first: std::collections::HashMap<[u32; 3], u32> =
        std::collections::HashMap::with_capacity(positions.len());
    let mut welded = Vec::with_capacity(positions.len());
    let map = positions
        .iter()
        .map(|p| {
            // -0.0 and 0.0 are the same point.
            let key = (*p + Vec3::ZERO).to_array().map(f32::to_bits);
            *first.entry(key).or_insert_with(|| {
                welded.push(*p);
                welded.len() as u32 - 1
            })
        })
        .collect();
    (map, welded)
}

/// [`heat_weights`] on a welded mesh.
fn heat_welded(
    positions: &[Vec3],
    triangles: &[[u32; 3]],
    bones: &[BoneSegment],
    options: &HeatOptions,
) -> Result<Welded> {
    let n = positions.len();
    let laplacian = cotan_laplacian(positions, triangles);
    let normals = vertex_normals(positions, triangles);
    let bvh = TriangleBvh::new(positions, triangles);

    // Heat: nearest bones, and which of them the vertex sees.
    let mut heat = vec![0.0f64; n];
    let mut sources: Vec<Vec<u16>> = vec![Vec::new(); n];
    let mut near: Vec<(f32, usize)> = Vec::with_capacity(bones.len());
    for v in 0..n {
        let p = positions[v];
        near.clear();
        near.extend(bones.iter().enumerate().map(|(b, bone)| {
            let q = closest_on_segment(p, bone.head, bone.tail);
            let d = p.distance(q);
            let cosine = if d > 0.0 {
                ((p - q) / d).dot(normals[v])
            } else {
                1.0
            };
            (d / (0.5 * (cosine + 1.001)), b)
        }));
        let min = near.iter().map(|x| x.0).fold(f32::INFINITY, f32::min);
        for &(d, b) in &near {
            if d - min <= min * 1e-4 {
                let q = closest_on_segment(p, bones[b].head, bones[b].tail);
                if !bvh.blocked(p, q, v as u32) {
                    sources[v].push(b as u16);
                }
            }
        }
        if !sources[v].is_empty() {
            let d = f64::from(min.max(1e-4));
            heat[v] = sources[v].len() as f64 / (d * d);
        }
    }

    // Parts through the triangles' edges; a part with no heat takes the fallback.
    let part = parts(n, &laplacian);
    let part_count = part.iter().map(|&p| p as usize + 1).max().unwrap_or(0);
    let mut part_heated = vec![false; part_count];
    let mut part_size = vec![0usize; part_count];
    for v in 0..n {
        part_size[part[v] as usize] += 1;
        if heat[v] > 0.0 && laplacian.areas[v] > 0.0 {
            part_heated[part[v] as usize] = true;
        }
    }
    // A vertex is solved for when its part is heated and it has area (is in some triangle).
    let mut row = vec![u32::MAX; n];
    let mut solved = Vec::new();
    for v in 0..n {
        if part_heated[part[v] as usize] && laplacian.areas[v] > 0.0 {
            row[v] = solved.len() as u32;
            solved.push(v);
        }
    }

    let mut report = HeatReport {
        vertices: n,
        heat_vertices: solved.len(),
        fallback_vertices: n - solved.len(),
        unseen_vertices: solved.iter().filter(|&&v| heat[v] == 0.0).count(),
        parts: part_count,
        fallback_parts: (0..part_count)
            .filter(|&p| !part_heated[p] && part_size[p] > 0)
            .count(),
        degenerate_triangles: laplacian.degenerate_triangles,
        nonmanifold_edges: laplacian.nonmanifold_edges,
        boundary_edges: laplacian.boundary_edges,
        clamped_edges: 0,
    };

    let k = options.max_influences;
    let mut joints = vec![0u16; n * k];
    let mut weights = vec![0.0f32; n * k];
    if !solved.is_empty() {
        // The signed operator, as Blender solves it; should slivers leave it numerically
        // indefinite, the clamped one (non-negative weights, positive definite on every heated
        // part), and the report says how many edges were clamped.
        let solution = match solve(&laplacian, &heat, &sources, &row, &solved, bones.len()) {
            Ok(s) => s,
            Err(_) => {
                report.clamped_edges = laplacian.negative_edges;
                solve(
                    &laplacian.clamped(),
                    &heat,
                    &sources,
                    &row,
                    &solved,
                    bones.len(),
                )?
            }
        };
        let m = solved.len();
        let mut pairs: Vec<(f32, u16)> = Vec::with_capacity(bones.len());
        for (r, &v) in solved.iter().enumerate() {
            pairs.clear();
            for (b, bone) in bones.iter().enumerate() {
                let w = solution[b * m + r];
                if !w.is_finite() {
                    return Err(Error::invalid(
                        format!("vertex {v}"),
                        "the heat solve gave a non-finite weight",
                    ));
                }
                pairs.push(((w as f32).clamp(0.0, 1.0), bone.palette_index));
            }
            keep_largest(
                &mut pairs,
                options.prune,
                &mut joints[v * k..(v + 1) * k],
                &mut weights[v * k..(v + 1) * k],
            );
        }
    }
    let fallback: Vec<usize> = (0..n).filter(|&v| row[v] == u32::MAX).collect();
    if !fallback.is_empty() {
        let points: Vec<Vec3> = fallback.iter().map(|&v| positions[v]).collect();
        let width = k.min(bones.len());
        let inf = distance_weights(&points, None, bones, width, options.fallback_falloff)?;
        let mut pairs: Vec<(f32, u16)> = Vec::with_capacity(width);
        for (i, &v) in fallback.iter().enumerate() {
            pairs.clear();
            let s = i * inf.width()..(i + 1) * inf.width();
            pairs.extend(
                inf.weights()[s.clone()]
                    .iter()
                    .copied()
                    .zip(inf.joints()[s].iter().copied()),
            );
            keep_largest(
                &mut pairs,
                options.prune,
                &mut joints[v * k..(v + 1) * k],
                &mut weights[v * k..(v + 1) * k],
            );
        }
    }
    let palette_len = bones
        .iter()
        .map(|b| b.palette_index as usize + 1)
        .max()
        .unwrap_or(0);
    let influences = Influences::new(k, joints, weights, palette_len)?;
    let path = (0..n)
        .map(|v| match (row[v] == u32::MAX, heat[v] == 0.0) {
            (true, _) => Path::Fallback,
            (false, true) => Path::Unseen,
            (false, false) => Path::Heat,
        })
        .collect();
    Ok(Welded {
        influences,
        report,
        path,
    })
}

/// Keeps the `out_joints.len()` largest weights of `pairs` that are at least `prune` (the
/// largest one at any rate), normalised to sum 1; unused slots get weight 0.
fn keep_largest(
    pairs: &mut [(f32, u16)],
    prune: f32,
    out_joints: &mut [u16],
    out_weights: &mut [f32],
) {
    // Largest first; ties by palette index so that the order is fixed.
    pairs.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    let k = out_joints.len();
    let kept = pairs
        .iter()
        .take(k)
        .enumerate()
        .take_while(|(i, p)| *i == 0 || p.0 >= prune)
        .count();
    let sum: f32 = pairs[..kept].iter().map(|p| p.0).sum();
    for s in 0..k {
        if s < kept && sum > 0.0 {
            out_joints[s] = pairs[s].1;
            out_weights[s] = pairs[s].0 / sum;
        } else if s == 0 {
            // Every weight was zero: the nearest-listed bone takes the vertex.
            out_joints[0] = pairs.first().map_or(0, |p| p.1);
            out_weights[0] = 1.0;
        } else {
            out_joints[s] = out_joints[0];
            out_weights[s] = 0.0;
        }
    }
}

/// Factorises `A = L + diag(area · H)` over the solved vertices once and solves
/// `A w_j = area · H · p_j` for every bone; returns the solutions bone-major.
fn solve(
    laplacian: &CotanLaplacian,
    heat: &[f64],
    sources: &[Vec<u16>],
    row: &[u32],
    solved: &[usize],
    bone_count: usize,
) -> Result<Vec<f64>> {
    let m = solved.len();
    // Blender's scale: its row `i` is `½ / a_i` times the edge weights, with `a_i` twice the
    // mixed area (its `varea`), i.e. a quarter of the edge weight over the mixed area: ⅛ Σ cot on
    // a manifold edge (on the 10,050-vertex cylinder ¼ Σ cot gave mean |Δw| 0.032, ½ Σ cot 0.069).
    let mut diagonal: Vec<f64> = solved
        .iter()
        .map(|&v| laplacian.areas[v] * heat[v])
        .collect();
    let mut triplets = Vec::with_capacity(laplacian.edges.len() + m);
    for &(i, j, w) in &laplacian.edges {
        let (ri, rj) = (row[i as usize], row[j as usize]);
        if ri == u32::MAX || rj == u32::MAX || w == 0.0 {
            continue;
        }
        let w = 0.25 * w;
        diagonal[ri as usize] += w;
        diagonal[rj as usize] += w;
        // Lower triangle: row > column.
        let (r, c) = if ri > rj { (ri, rj) } else { (rj, ri) };
        triplets.push(Triplet::new(r as usize, c as usize, -w));
    }
    triplets.extend(
        diagonal
            .iter()
            .enumerate()
            .map(|(r, &d)| Triplet::new(r, r, d)),
    );
    let matrix = SparseColMat::<usize, f64>::try_new_from_triplets(m, m, &triplets)
        .map_err(|e| Error::invalid("heat system", format!("could not be assembled: {e:?}")))?;
    let llt = matrix.sp_cholesky(Side::Lower).map_err(|e| {
        Error::invalid(
            "heat system",
            format!("is not positive definite ({e:?}): a degenerate mesh part"),
        )
    })?;
    let mut rhs = Mat::<f64>::zeros(m, bone_count);
    for (r, &v) in solved.iter().enumerate() {
        let share = laplacian.areas[v] * heat[v] / sources[v].len().max(1) as f64;
        for &b in &sources[v] {
            rhs[(r, b as usize)] = share;
        }
    }
    llt.solve_in_place(rhs.as_mut());
    let mut out = Vec::with_capacity(m * bone_count);
    for b in 0..bone_count {
        out.extend((0..m).map(|r| rhs[(r, b)]));
    }
    Ok(out)
}

/// Connected parts through the edges of triangles of positive area, whatever their weight (the
/// null space of the operator: see [`super::laplacian`]), by union-find; part ids in order of
/// first vertex.
fn parts(n: usize, laplacian: &CotanLaplacian) -> Vec<u32> {
    let mut parent: Vec<u32> = (0..n as u32).collect();
    fn find(parent: &mut [u32], mut x: u32) -> u32 {
        while parent[x as usize] != x {
            let up = parent[parent[x as usize] as usize];
            parent[x as usize] = up;
            x = up;
        }
        x
    }
    for &(i, j, _) in &laplacian.edges {
        let (a, b) = (find(&mut parent, i), find(&mut parent, j));
        if a != b {
            parent[a.max(b) as usize] = a.min(b);
        }
    }
    let mut id = vec![u32::MAX; n];
    let mut next = 0;
    let mut out = vec![0u32; n];
    for (v, o) in out.iter_mut().enumerate() {
        let r = find(&mut parent, v as u32) as usize;
        if id[r] == u32::MAX {
            id[r] = next;
            next += 1;
        }
        *o = id[r];
    }
    out
}

fn closest_on_segment(p: Vec3, a: Vec3, b: Vec3) -> Vec3 {
    let ab = b - a;
    let len2 = ab.length_squared();
    let t = if len2 > 0.0 {
        ((p - a).dot(ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    a + ab * t
}

/// Vertex normals as Blender's bone heat computes them: the sum of the unit normals of the
/// vertex's triangles, normalised (not weighted by area; zero for a vertex in no triangle of
/// positive area).
fn vertex_normals(positions: &[Vec3], triangles: &[[u32; 3]]) -> Vec<Vec3> {
    let mut normals = vec![Vec3::ZERO; positions.len()];
    for t in triangles {
        let [a, b, c] = t.map(|i| positions[i as usize]);
        let n = (b - a).cross(c - a).normalize_or_zero();
        for &i in t {
            normals[i as usize] += n;
        }
    }
    for n in &mut normals {
        *n = n.normalize_or_zero();
    }
    normals
}

fn check_input(
    positions: &[Vec3],
    indices: &[u32],
    bones: &[BoneSegment],
    options: &HeatOptions,
) -> Result<Vec<[u32; 3]>> {
    if options.max_influences == 0 {
        return Err(Error::invalid("max influences", "is 0"));
    }
    if !(options.prune.is_finite() && (0.0..1.0).contains(&options.prune)) {
        return Err(Error::invalid(
            "prune",
            format!("{} is not in [0, 1)", options.prune),
        ));
    }
    if bones.is_empty() {
        return Err(Error::invalid("bones", "no bone segments given"));
    }
    if let Some(i) = bones
        .iter()
        .position(|b| !(b.head.is_finite() && b.tail.is_finite()))
    {
        return Err(Error::invalid(format!("bone {i}"), "segment is not finite"));
    }
    if indices.is_empty() {
        return Err(Error::invalid("mesh", "has no triangles"));
    }
    if !indices.chunks_exact(3).remainder().is_empty() {
        return Err(Error::invalid(
            "mesh",
            format!("{} indices do not make whole triangles", indices.len()),
        ));
    }
    if let Some(v) = positions.iter().position(|p| !p.is_finite()) {
        return Err(Error::invalid(
            format!("vertex {v}"),
            "position is not finite",
        ));
    }
    let mut triangles = Vec::with_capacity(indices.len() / 3);
    for (t, c) in indices.chunks_exact(3).enumerate() {
        let tri = [c[0], c[1], c[2]];
        if let Some(&i) = tri.iter().find(|&&i| i as usize >= positions.len()) {
            return Err(Error::invalid(
                format!("triangle {t}"),
                format!(
                    "vertex index {i} is out of range ({} vertices)",
                    positions.len()
                ),
            ));
        }
        if tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2] {
            return Err(Error::invalid(
                format!("triangle {t}"),
                format!(
                    "is degenerate: it repeats a vertex ({} {} {})",
                    tri[0], tri[1], tri[2]
                ),
            ));
        }
        triangles.push(tri);
    }
    let (min, max) = positions.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    );
    let diagonal = (max - min).length();
    let outside = |p: Vec3| (p - p.clamp(min, max)).length();
    // The segment's distance to the box, sampled at nine points (enough to tell "near" from
    // "many diagonals away").
    let distance = |b: &BoneSegment| {
        (0..=8)
            .map(|s| outside(b.head.lerp(b.tail, s as f32 / 8.0)))
            .fold(f32::INFINITY, f32::min)
    };
    let nearest = bones.iter().map(distance).fold(f32::INFINITY, f32::min);
    let (bmin, bmax) = bones.iter().fold((min, max), |(lo, hi), b| {
        (lo.min(b.head).min(b.tail), hi.max(b.head).max(b.tail))
    });
    let skeleton = (bmax - bmin).length();
    // Far from a small part (an eye, a buckle) is normal; many times the mesh's size away and
    // beyond the skeleton's own extent is a mesh and skeleton in different spaces or units.
    if nearest > 10.0 * diagonal && nearest > 0.5 * skeleton {
        return Err(Error::invalid(
            "bones",
            format!(
                "all {} lie outside the mesh: the nearest is {nearest} from its bounding box, \
                 whose diagonal is {diagonal} (mesh and skeleton in different spaces or units?)",
                bones.len()
            ),
        ));
    }
    Ok(triangles)
}
