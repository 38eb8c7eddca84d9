//! Centre-of-rotation skinning (Le & Hodgins, "Real-time Skeletal Skinning with Optimized
//! Centers of Rotation", SIGGRAPH 2016): no candy wrapper under twist (LBS's collapse) and no
//! bulge at bent joints (DQS's).
//!
//! Each vertex `i` gets a centre `cᵢ`, the average of the surface weighted by how similar its
//! skin weights are to the vertex's:
//! `cᵢ = Σ_t s̄(wᵢ, t) A_t x_t / Σ_t s̄(wᵢ, t) A_t` over the triangles `t` (area `A_t`, centroid
//! `x_t`, `s̄` the mean similarity to the three corners), with the paper's similarity
//! `s(a, b) = Σ_{j<k} a_j a_k b_j b_k exp(−(a_j b_k − a_k b_j)² / σ²)`, `σ = 0.1`.
//! At run time the vertex turns by the quaternion blend `R` of its bones' rotations about the
//! linearly blended centre: `v' = R (v − c) + Σ w_j M_j c`.
//!
//! The precompute is fast because the sum only depends on the weights: moving each corner's
//! share of `A_t x_t` and `A_t` to the vertex turns the sum over triangles into one over vertices,
//! vertices whose weights agree to 1/[`QUANTUM`] are summed into one group (their centre is
//! computed once), and a group only meets the groups that share a pair of its bones (`s` is zero
//! otherwise). The exact sum over every triangle, [`centres_exact`], is kept for tests.
//! A vertex with one bone (or whose similar surface has no area) is its own centre: any centre
//! gives the same rigid motion there.

use std::collections::HashMap;

use glam::{Affine3A, Mat3A, Quat, Vec3, Vec3A, Vec4};
use rayon::prelude::*;

use super::Influences;
use crate::error::{check_len, Error, Result};

/// Weights equal to within `1 / QUANTUM` share a centre.
pub const QUANTUM: f32 = 256.0;

/// Width of the similarity kernel (the paper's σ).
pub const SIGMA: f32 = 0.1;

/// Vertices per parallel task (fixed, so that the split never depends on the thread count).
const BLOCK: usize = 2048;

/// Per-vertex centres of rotation of the mesh `positions` / `indices` with `influences`.
pub fn centres(positions: &[Vec3], indices: &[u32], influences: &Influences) -> Result<Vec<Vec3>> {
    check(positions, indices, influences)?;
    let k = influences.width();
    let (area, moment) = corner_shares(positions, indices);
    // Group the vertices by quantised weights: key = the sorted (joint, level) pairs.
    let mut group_of_key: HashMap<Vec<(u16, u16)>, usize> = HashMap::new();
    let mut group = vec![0usize; positions.len()];
    let mut keys: Vec<Vec<(u16, u16)>> = Vec::new();
    for (v, slot) in group.iter_mut().enumerate() {
        let key = quantised(
            &influences.joints()[v * k..(v + 1) * k],
            &influences.weights()[v * k..(v + 1) * k],
        );
        let next = keys.len();
        let g = *group_of_key.entry(key.clone()).or_insert(next);
        if g == next {
            keys.push(key);
        }
        *slot = g;
    }
    // Each group's mean weights (by area, plain mean for zero area), area and moment.
    let groups = keys.len();
    let mut g_area = vec![0.0f64; groups];
    let mut g_moment = vec![[0.0f64; 3]; groups];
    let mut g_count = vec![0u32; groups];
    let mut g_weights: Vec<Vec<(u16, f64)>> = keys
        .iter()
        .map(|key| key.iter().map(|&(j, _)| (j, 0.0)).collect())
        .collect();
    for v in 0..positions.len() {
        let g = group[v];
        g_area[g] += area[v];
        for a in 0..3 {
            g_moment[g][a] += moment[v][a];
        }
        g_count[g] += 1;
        let (js, ws) = (
            &influences.joints()[v * k..(v + 1) * k],
            &influences.weights()[v * k..(v + 1) * k],
        );
        for (j, w) in g_weights[g].iter_mut() {
            let wv: f32 = (0..k).filter(|&s| js[s] == *j).map(|s| ws[s]).sum();
            *w += f64::from(wv);
        }
    }
    for g in 0..groups {
        for (_, w) in g_weights[g].iter_mut() {
            *w /= f64::from(g_count[g]);
        }
    }
    // Groups by bone pair.
    let mut by_pair: HashMap<(u16, u16), Vec<usize>> = HashMap::new();
    for (g, ws) in g_weights.iter().enumerate() {
        for a in 0..ws.len() {
            for b in a + 1..ws.len() {
                by_pair.entry((ws[a].0, ws[b].0)).or_default().push(g);
            }
        }
    }
    let sigma2 = f64::from(SIGMA * SIGMA);
    let weight_of = |ws: &[(u16, f64)], j: u16| ws.iter().find(|x| x.0 == j).map_or(0.0, |x| x.1);
    let group_centre: Vec<Option<Vec3>> = (0..groups)
        .into_par_iter()
        .with_min_len(64)
        .map(|g| {
            let ws = &g_weights[g];
            let (mut num, mut den) = ([0.0f64; 3], 0.0f64);
            for a in 0..ws.len() {
                for b in a + 1..ws.len() {
                    let (ja, wa) = ws[a];
                    let (jb, wb) = ws[b];
                    let Some(others) = by_pair.get(&(ja, jb)) else {
                        continue;
                    };
                    for &h in others {
                        let (va, vb) = (weight_of(&g_weights[h], ja), weight_of(&g_weights[h], jb));
                        let d = wa * vb - wb * va;
                        let s = wa * wb * va * vb * (-d * d / sigma2).exp();
                        den += s * g_area[h];
                        for c in 0..3 {
                            num[c] += s * g_moment[h][c];
                        }
                    }
                }
            }
            (den > 1e-300).then(|| {
                Vec3::new(
                    (num[0] / den) as f32,
                    (num[1] / den) as f32,
                    (num[2] / den) as f32,
                )
            })
        })
        .collect();
    Ok((0..positions.len())
        .map(|v| group_centre[group[v]].unwrap_or(positions[v]))
        .collect())
}

/// The centres by the plain sum over every triangle and every corner, `O(vertices × triangles)`:
/// the reference for [`centres`] on small meshes.
pub fn centres_exact(
    positions: &[Vec3],
    indices: &[u32],
    influences: &Influences,
) -> Result<Vec<Vec3>> {
    check(positions, indices, influences)?;
    let k = influences.width();
    let dense = |v: usize| -> Vec<(u16, f64)> {
        let mut out: Vec<(u16, f64)> = Vec::new();
        for s in 0..k {
            let (j, w) = (
                influences.joints()[v * k + s],
                influences.weights()[v * k + s],
            );
            if w > 0.0 {
                match out.iter_mut().find(|x| x.0 == j) {
                    Some(x) => x.1 += f64::from(w),
                    None => out.push((j, f64::from(w))),
                }
            }
        }
        out
    };
    let sigma2 = f64::from(SIGMA * SIGMA);
    let sim = |a: &[(u16, f64)], b: &[(u16, f64)]| {
        let get = |x: &[(u16, f64)], j: u16| x.iter().find(|e| e.0 == j).map_or(0.0, |e| e.1);
        let mut s = 0.0;
        for p in 0..a.len() {
            for q in p + 1..a.len() {
                let (ja, wa) = a[p];
                let (jb, wb) = a[q];
                let (va, vb) = (get(b, ja), get(b, jb));
                let d = wa * vb - wb * va;
                s += wa * wb * va * vb * (-d * d / sigma2).exp();
            }
        }
        s
    };
    let w: Vec<Vec<(u16, f64)>> = (0..positions.len()).map(dense).collect();
    Ok((0..positions.len())
        .map(|i| {
            let (mut num, mut den) = (glam::DVec3::ZERO, 0.0);
            for t in indices.chunks_exact(3) {
                let p = [0, 1, 2].map(|c| positions[t[c] as usize].as_dvec3());
                let area = 0.5 * (p[1] - p[0]).cross(p[2] - p[0]).length();
                let s = (sim(&w[i], &w[t[0] as usize])
                    + sim(&w[i], &w[t[1] as usize])
                    + sim(&w[i], &w[t[2] as usize]))
                    / 3.0;
                num += s * area * (p[0] + p[1] + p[2]) / 3.0;
                den += s * area;
            }
            if den > 1e-300 {
                (num / den).as_vec3()
            } else {
                positions[i]
            }
        })
        .collect())
}

/// Each vertex's share of its triangles' areas and area moments (a third of each).
fn corner_shares(positions: &[Vec3], indices: &[u32]) -> (Vec<f64>, Vec<[f64; 3]>) {
    let mut area = vec![0.0f64; positions.len()];
    let mut moment = vec![[0.0f64; 3]; positions.len()];
    for t in indices.chunks_exact(3) {
        let p = [0, 1, 2].map(|c| positions[t[c] as usize].as_dvec3());
        let a = 0.5 * (p[1] - p[0]).cross(p[2] - p[0]).length();
        let x = (p[0] + p[1] + p[2]) / 3.0;
        for &v in t {
            area[v as usize] += a / 3.0;
            for c in 0..3 {
                moment[v as usize][c] += a / 3.0 * x[c];
            }
        }
    }
    (area, moment)
}

/// The vertex's nonzero weights as sorted (joint, level) pairs, level = round(w · QUANTUM).
fn quantised(joints: &[u16], weights: &[f32]) -> Vec<(u16, u16)> {
    let mut key: Vec<(u16, u16)> = Vec::with_capacity(joints.len());
    for (&j, &w) in joints.iter().zip(weights) {
        if w > 0.0 {
            match key.iter_mut().find(|x| x.0 == j) {
                Some(x) => x.1 = x.1.saturating_add((w * QUANTUM).round() as u16),
                None => key.push((j, (w * QUANTUM).round() as u16)),
            }
        }
    }
    key.retain(|x| x.1 > 0);
    key.sort_unstable();
    key
}

fn check(positions: &[Vec3], indices: &[u32], influences: &Influences) -> Result<()> {
    check_len("positions", positions.len(), influences.vertex_count())?;
    if !indices.chunks_exact(3).remainder().is_empty() {
        return Err(Error::invalid(
            "mesh",
            format!("{} indices do not make whole triangles", indices.len()),
        ));
    }
    if let Some(&i) = indices.iter().find(|&&i| i as usize >= positions.len()) {
        return Err(Error::invalid(
            "mesh",
            format!(
                "vertex index {i} is out of range ({} vertices)",
                positions.len()
            ),
        ));
    }
    if let Some(v) = positions.iter().position(|p| !p.is_finite()) {
        return Err(Error::invalid(
            format!("vertex {v}"),
            "position is not finite",
        ));
    }
    Ok(())
}

/// The rotation of each palette matrix, as a unit quaternion (of the matrix with its columns
/// normalised when it scales: exact for scale without shear).
fn rotations(palette: &[Affine3A]) -> Vec<Vec4> {
    palette
        .iter()
        .map(|m| {
            let cols = Mat3A::from_cols(
                m.matrix3.x_axis.normalize_or_zero(),
                m.matrix3.y_axis.normalize_or_zero(),
                m.matrix3.z_axis.normalize_or_zero(),
            );
            let q = Quat::from_mat3a(&cols);
            if q.is_finite() && q.length_squared() > 0.0 {
                Vec4::from(q.normalize())
            } else {
                Vec4::from(Quat::IDENTITY)
            }
        })
        .collect()
}

/// Deforms bind-pose `positions` (and `normals`, which may be empty) by centre-of-rotation
/// skinning with the `centres` from [`centres`]: with `threads` ≤ 1 on the calling thread, else
/// on the current rayon pool. Same output whatever the count: each vertex is computed alone, in
/// fixed blocks. Quaternions are blended with the running-sum hemisphere rule (each one's sign
/// chosen by its dot with the sum so far), as DQS does.
#[allow(clippy::too_many_arguments)]
pub fn deform_cor(
    threads: usize,
    palette: &[Affine3A],
    influences: &Influences,
    centres: &[Vec3],
    positions: &[Vec3],
    normals: &[Vec3],
    out_positions: &mut [Vec3],
    out_normals: &mut [Vec3],
) -> Result<()> {
    let n = influences.vertex_count();
    check_len("positions", positions.len(), n)?;
    check_len("centres of rotation", centres.len(), n)?;
    check_len("output positions", out_positions.len(), n)?;
    if !normals.is_empty() {
        check_len("normals", normals.len(), n)?;
    }
    check_len("output normals", out_normals.len(), normals.len())?;
    if n == 0 {
        return Ok(());
    }
    if influences.max_joint() >= palette.len() {
        return Err(Error::invalid(
            "palette",
            format!(
                "has {} matrices, the influences use joint {}",
                palette.len(),
                influences.max_joint()
            ),
        ));
    }
    if let Some(i) = palette.iter().position(|m| !m.is_finite()) {
        return Err(Error::invalid(
            format!("palette matrix {i}"),
            "is not finite",
        ));
    }
    let k = influences.width();
    let threads = threads.clamp(1, rayon::current_num_threads());
    if let Some(rigid) = rigid_joints(palette) {
        #[cfg(target_arch = "x86_64")]
        let rows = super::cor_avx2::rows(&rigid);
        let job = RigidCor {
            joints: &rigid,
            #[cfg(target_arch = "x86_64")]
            rows: &rows,
            influences,
            centres,
            positions,
            normals,
        };
        if threads == 1 || n <= BLOCK {
            for start in (0..n).step_by(BLOCK) {
                let end = (start + BLOCK).min(n);
                let on = if out_normals.is_empty() {
                    &mut [][..]
                } else {
                    &mut out_normals[start..end]
                };
                job.block(start, &mut out_positions[start..end], on);
            }
        } else if out_normals.is_empty() {
            out_positions
                .par_chunks_mut(BLOCK)
                .enumerate()
                .for_each(|(b, p)| job.block(b * BLOCK, p, &mut []));
        } else {
            out_positions
                .par_chunks_mut(BLOCK)
                .zip(out_normals.par_chunks_mut(BLOCK))
                .enumerate()
                .for_each(|(b, (p, nn))| job.block(b * BLOCK, p, nn));
        }
        return Ok(());
    }
    let q = rotations(palette);
    let job = CorJob {
        palette,
        q: &q,
        influences,
        centres,
        positions,
        normals,
    };
    let kernel = |start: usize, out_p: &mut [Vec3], out_n: &mut [Vec3]| match k {
        4 => job.range::<4>(start, out_p, out_n),
        _ => job.range::<0>(start, out_p, out_n),
    };
    if threads == 1 || n <= BLOCK {
        kernel(0, out_positions, out_normals);
        return Ok(());
    }
    if out_normals.is_empty() {
        out_positions
            .par_chunks_mut(BLOCK)
            .enumerate()
            .for_each(|(b, p)| kernel(b * BLOCK, p, &mut []));
    } else {
        out_positions
            .par_chunks_mut(BLOCK)
            .zip(out_normals.par_chunks_mut(BLOCK))
            .enumerate()
            .for_each(|(b, (p, nn))| kernel(b * BLOCK, p, nn));
    }
    Ok(())
}

/// How far from orthonormal (largest entry of `MᵀM − I`) a palette matrix may be and still be
/// skinned as a rotation and translation (DQS's tolerance).
const RIGID_TOLERANCE: f32 = 1e-5;

/// One joint of a rigid palette: its rotation as a unit quaternion (x, y, z, w) and its
/// translation, halved (a scale by a power of two: exact but for subnormals) because the blend
/// of [`rigid_vertex`] doubles its sum once at the end.
#[derive(Clone, Copy, Debug)]
pub(super) struct RigidJoint {
    pub(super) q: [f32; 4],
    pub(super) h: [f32; 3],
}

/// The palette as rotations and translations, when every matrix is a rotation (within
/// [`RIGID_TOLERANCE`], positive determinant); `None` when one scales or shears.
pub(super) fn rigid_joints(palette: &[Affine3A]) -> Option<Vec<RigidJoint>> {
    palette
        .iter()
        .map(|m| {
            let d = m.matrix3.transpose() * m.matrix3 - Mat3A::IDENTITY;
            let dev = d
                .x_axis
                .abs()
                .max(d.y_axis.abs())
                .max(d.z_axis.abs())
                .max_element();
            (dev <= RIGID_TOLERANCE && m.matrix3.determinant() > 0.0).then(|| {
                let q = Quat::from_mat3a(&m.matrix3).normalize();
                RigidJoint {
                    q: q.to_array(),
                    h: (m.translation * 0.5).to_array(),
                }
            })
        })
        .collect()
}

/// `a × b` with one fused multiply-subtract per component: `a.y b.z − (a.z b.y)` with the
/// second product rounded and the rest rounded once, ...
#[inline(always)]
fn cross_fused(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [
        a[1].mul_add(b[2], -(a[2] * b[1])),
        a[2].mul_add(b[0], -(a[0] * b[2])),
        a[0].mul_add(b[1], -(a[1] * b[0])),
    ]
}

/// One vertex by a rigid palette, in the operations and order the AVX2 and AVX-512 lanes repeat
/// (`Turn` of the lane template, `lanes.rs`), so all give the same bits: fused multiply-adds
/// (`mul_add`, exactly rounded on every target) wherever a product is summed. Joint `j` (unit
/// quaternion `(u, w)`, half translation `h`) moves the centre `c` to `R_j c + t_j = c + 2 s_j`
/// with `s_j = w (u × c) + u × (u × c) + h`; the moved centres are blended linearly as
/// `l = c + 2 Σ w_j s_j` (the weights sum to 1, [`Influences`] normalises them; the 2 and the `c`
/// once per vertex instead of once per influence), the quaternions by the running-sum hemisphere
/// rule (the first as it is). With `s = 2 / |q|²` (0 when the sum is zero),
/// `R v = v + s (w e + u × e)`, `e = u × v`; the vertex goes to `l + R (p − c)`, its normal to
/// `R n`.
#[inline(always)]
pub(super) fn rigid_vertex(
    joints: &[RigidJoint],
    js: &[u16],
    ws: &[f32],
    c: [f32; 3],
    p: [f32; 3],
    n: Option<[f32; 3]>,
) -> ([f32; 3], Option<[f32; 3]>) {
    let mut q = [0.0f32; 4];
    let mut e = [0.0f32; 3];
    for (k, (&j, &w)) in js.iter().zip(ws).enumerate() {
        let jt = &joints[j as usize];
        let u = [jt.q[0], jt.q[1], jt.q[2]];
        let a = cross_fused(u, c);
        let b = cross_fused(u, a);
        let sj: [f32; 3] = std::array::from_fn(|i| a[i].mul_add(jt.q[3], b[i]) + jt.h[i]);
        if k == 0 {
            q = jt.q.map(|x| x * w);
            e = sj.map(|x| x * w);
            continue;
        }
        let dot = q[1].mul_add(jt.q[1], q[0] * jt.q[0]) + q[3].mul_add(jt.q[3], q[2] * jt.q[2]);
        let signed = w.copysign(dot);
        q = std::array::from_fn(|i| jt.q[i].mul_add(signed, q[i]));
        e = std::array::from_fn(|i| sj[i].mul_add(w, e[i]));
    }
    let l: [f32; 3] = std::array::from_fn(|i| e[i].mul_add(2.0, c[i]));
    let n2 = q[1].mul_add(q[1], q[0] * q[0]) + q[3].mul_add(q[3], q[2] * q[2]);
    let s = if n2 > 0.0 { 2.0 / n2 } else { 0.0 };
    let u = [q[0], q[1], q[2]];
    let rotate = |v: [f32; 3]| -> [f32; 3] {
        let e = cross_fused(u, v);
        let ue = cross_fused(u, e);
        std::array::from_fn(|i| e[i].mul_add(q[3], ue[i]).mul_add(s, v[i]))
    };
    let d: [f32; 3] = std::array::from_fn(|i| p[i] - c[i]);
    let r = rotate(d);
    (std::array::from_fn(|i| l[i] + r[i]), n.map(rotate))
}

/// What one CoR call with a rigid palette reads, shared by its blocks.
struct RigidCor<'a> {
    joints: &'a [RigidJoint],
    /// The joints as the AVX2 lanes read them (`cor_avx2::rows`).
    #[cfg(target_arch = "x86_64")]
    rows: &'a [[f32; 8]],
    influences: &'a Influences,
    centres: &'a [Vec3],
    positions: &'a [Vec3],
    normals: &'a [Vec3],
}

impl RigidCor<'_> {
    /// Skins the vertices from `start` into `out_p` (and `out_n` unless empty): sixteen at a
    /// time in AVX-512 lanes where the CPU and the block allow, else eight at a time in AVX2
    /// lanes, else one by one, to the same bits.
    fn block(&self, start: usize, out_p: &mut [Vec3], out_n: &mut [Vec3]) {
        let len = out_p.len();
        let k = self.influences.width();
        let js = &self.influences.joints()[start * k..(start + len) * k];
        let ws = &self.influences.weights()[start * k..(start + len) * k];
        let ps = &self.positions[start..start + len];
        let cs = &self.centres[start..start + len];
        let ns = if out_n.is_empty() {
            &[][..]
        } else {
            &self.normals[start..start + len]
        };
        #[cfg(target_arch = "x86_64")]
        {
            let b = super::deform::Block {
                width: k,
                joints: js,
                weights: ws,
                positions: ps,
                out_positions: out_p,
                normals: ns,
                out_normals: out_n,
            };
            if super::cor_avx512::fits(self.joints, &b) {
                // SAFETY: `fits` checked that the CPU has AVX-512F.
                unsafe { super::cor_avx512::rigid_block(self.joints, cs, b) };
                return;
            }
            if super::cor_avx2::fits(&b) {
                // SAFETY: `fits` checked that the CPU has AVX2.
                unsafe { super::cor_avx2::rigid_block(self.rows, cs, b) };
                return;
            }
            let super::deform::Block {
                out_positions: out_p,
                out_normals: out_n,
                ..
            } = b;
            self.scalar(js, ws, ps, cs, ns, out_p, out_n);
        }
        #[cfg(not(target_arch = "x86_64"))]
        self.scalar(js, ws, ps, cs, ns, out_p, out_n);
    }

    /// [`rigid_vertex`] for each vertex of a block (the slices are the block's).
    #[allow(clippy::too_many_arguments)]
    fn scalar(
        &self,
        js: &[u16],
        ws: &[f32],
        ps: &[Vec3],
        cs: &[Vec3],
        ns: &[Vec3],
        out_p: &mut [Vec3],
        out_n: &mut [Vec3],
    ) {
        let k = self.influences.width();
        for i in 0..out_p.len() {
            let n = (!out_n.is_empty()).then(|| ns[i].to_array());
            let (p, n) = rigid_vertex(
                self.joints,
                &js[i * k..(i + 1) * k],
                &ws[i * k..(i + 1) * k],
                cs[i].to_array(),
                ps[i].to_array(),
                n,
            );
            out_p[i] = Vec3::from_array(p);
            if let Some(n) = n {
                out_n[i] = Vec3::from_array(n);
            }
        }
    }
}

/// What one CoR call reads, shared by its blocks.
struct CorJob<'a> {
    palette: &'a [Affine3A],
    q: &'a [Vec4],
    influences: &'a Influences,
    centres: &'a [Vec3],
    positions: &'a [Vec3],
    normals: &'a [Vec3],
}

impl CorJob<'_> {
    /// Skins the vertices from `start` into `out_p` (and `out_n` unless empty). `K` is the
    /// influence width when known at compile time (so the blend unrolls), 0 when not.
    #[inline(always)]
    fn range<const K: usize>(&self, start: usize, out_p: &mut [Vec3], out_n: &mut [Vec3]) {
        let k = if K == 0 { self.influences.width() } else { K };
        let (joints, weights) = (self.influences.joints(), self.influences.weights());
        for i in 0..out_p.len() {
            let v = start + i;
            let js = &joints[v * k..(v + 1) * k];
            let ws = &weights[v * k..(v + 1) * k];
            let (r, t) = blend(self.palette, self.q, js, ws, Vec3A::from(self.centres[v]));
            out_p[i] = Vec3::from(r * Vec3A::from(self.positions[v]) + t);
            if !out_n.is_empty() {
                out_n[i] = Vec3::from((r * Vec3A::from(self.normals[v])).normalize_or_zero());
            }
        }
    }
}

/// The blended rotation `R` and the translation `Σ w_j M_j c − R c` of one vertex.
#[inline(always)]
fn blend(palette: &[Affine3A], q: &[Vec4], js: &[u16], ws: &[f32], c: Vec3A) -> (Mat3A, Vec3A) {
    let mut sum = Vec4::ZERO;
    let mut lbs = Vec3A::ZERO;
    for (&j, &w) in js.iter().zip(ws) {
        let qj = q[j as usize];
        // The hemisphere rule without a branch (random signs would mispredict).
        let signed = w.copysign(sum.dot(qj));
        sum += qj * signed;
        lbs += palette[j as usize].transform_point3a(c) * w;
    }
    let len = sum.length();
    let r = if len > 0.0 {
        Mat3A::from_quat(Quat::from_vec4(sum / len))
    } else {
        Mat3A::IDENTITY
    };
    (r, lbs - r * c)
}

/// Deforms every skinned primitive of `asset` for the local pose of its whole skeleton by
/// centre-of-rotation skinning, like [`crate::io::Asset::skin_meshes`] (world space, in the
/// order of `meshes`); each mesh's centres are computed from its weights first.
pub fn skin_asset(
    asset: &crate::io::Asset,
    local_pose: &[crate::math::Transform],
) -> Result<Vec<crate::io::SkinnedOutput>> {
    let mut world = vec![Affine3A::IDENTITY; asset.skeleton.len()];
    crate::pose::local_to_model(&asset.skeleton, local_pose, &mut world)?;
    let mut out = Vec::new();
    for (index, mesh) in asset.meshes.iter().enumerate() {
        let Some(s) = mesh.skin else { continue };
        let element = || {
            format!(
                "mesh {} primitive {} ('{}')",
                mesh.mesh, mesh.primitive, mesh.name
            )
        };
        let skin = asset.skins.get(s).ok_or_else(|| {
            Error::format(
                &asset.source,
                element(),
                format!("uses skin {s} of {}", asset.skins.len()),
            )
        })?;
        let mut pal = vec![Affine3A::IDENTITY; skin.len()];
        super::palette(skin, &world, &mut pal)?;
        let wrap = |e: Error| Error::format(&asset.source, element(), e.to_string());
        let cs = centres(&mesh.positions, &mesh.indices, &mesh.influences).map_err(wrap)?;
        let mut positions = vec![Vec3::ZERO; mesh.positions.len()];
        let mut normals = vec![Vec3::ZERO; mesh.normals.len()];
        deform_cor(
            rayon::current_num_threads(),
            &pal,
            &mesh.influences,
            &cs,
            &mesh.positions,
            &mesh.normals,
            &mut positions,
            &mut normals,
        )
        .map_err(wrap)?;
        out.push(crate::io::SkinnedOutput {
            mesh: index,
            positions,
            normals,
        });
    }
    Ok(out)
}

#[cfg(test)]
pub(super) mod tests {
    use glam::{Affine3A, Quat, Vec3};

    /// Random cases of the lanes' bit-for-bit tests (`cor_avx2`, `cor_avx512`): 300, or
    /// `PROPTEST_CASES` when set (as the proptests of the other kernels take it).
    pub(in crate::skin) fn cases() -> usize {
        std::env::var("PROPTEST_CASES")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(300)
    }

    /// Uniform numbers in `[0, 1)` (24 bits) from a xorshift64 stream seeded with `seed`: the
    /// random inputs of the CoR tests here and of the lanes' tests.
    pub(in crate::skin) fn unit_stream(seed: u64) -> impl Fn() -> f32 {
        let state = std::cell::Cell::new(seed);
        move || {
            let mut s = state.get();
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            state.set(s);
            (s >> 40) as f32 / (1u64 << 24) as f32
        }
    }

    use super::{rigid_joints, rigid_vertex, RigidJoint};

    /// `rigid_vertex` as it was before the fused multiply-adds (one rounding per product and
    /// per sum), the reference the fused version is held to.
    fn unfused(
        joints: &[RigidJoint],
        js: &[u16],
        ws: &[f32],
        c: [f32; 3],
        p: [f32; 3],
    ) -> [f32; 3] {
        let cross = |a: [f32; 3], b: [f32; 3]| {
            [
                a[1] * b[2] - a[2] * b[1],
                a[2] * b[0] - a[0] * b[2],
                a[0] * b[1] - a[1] * b[0],
            ]
        };
        let (mut q, mut e) = ([0.0f32; 4], [0.0f32; 3]);
        for (k, (&j, &w)) in js.iter().zip(ws).enumerate() {
            let jt = &joints[j as usize];
            let u = [jt.q[0], jt.q[1], jt.q[2]];
            let a = cross(u, c);
            let b = cross(u, a);
            let sj: [f32; 3] = std::array::from_fn(|i| (a[i] * jt.q[3] + b[i]) + jt.h[i]);
            if k == 0 {
                q = jt.q.map(|x| x * w);
                e = sj.map(|x| x * w);
                continue;
            }
            let dot = (q[0] * jt.q[0] + q[1] * jt.q[1]) + (q[2] * jt.q[2] + q[3] * jt.q[3]);
            let signed = w.copysign(dot);
            q = std::array::from_fn(|i| q[i] + jt.q[i] * signed);
            e = std::array::from_fn(|i| e[i] + sj[i] * w);
        }
        let l: [f32; 3] = std::array::from_fn(|i| c[i] + (e[i] + e[i]));
        let n2 = (q[0] * q[0] + q[1] * q[1]) + (q[2] * q[2] + q[3] * q[3]);
        let s = if n2 > 0.0 { 2.0 / n2 } else { 0.0 };
        let u = [q[0], q[1], q[2]];
        let d: [f32; 3] = std::array::from_fn(|i| p[i] - c[i]);
        let ed = cross(u, d);
        let ue = cross(u, ed);
        std::array::from_fn(|i| l[i] + (d[i] + (ed[i] * q[3] + ue[i]) * s))
    }

    /// The fused arithmetic moves no vertex by more than a few units in the last place of the
    /// mesh's size from the unfused one (random rigid palettes of 64 joints, 4 influences,
    /// points and centres within 3 of the origin, translations within 1, rotations up to 180°):
    /// the two differ only in rounding. Prints the largest difference.
    #[test]
    fn fused_arithmetic_stays_within_rounding_of_the_unfused() {
        let unit = unit_stream(0x9E37_79B9_7F4A_7C15u64);
        let v3 = || Vec3::new(unit() * 2.0 - 1.0, unit() * 2.0 - 1.0, unit() * 2.0 - 1.0);
        let palette: Vec<Affine3A> = (0..64)
            .map(|_| {
                let axis = v3().normalize_or(Vec3::Z);
                Affine3A::from_rotation_translation(Quat::from_axis_angle(axis, 3.2 * unit()), v3())
            })
            .collect();
        let joints = rigid_joints(&palette).expect("a rigid palette");
        let mut worst = 0.0f32;
        for _ in 0..100_000 {
            let js: Vec<u16> = (0..4).map(|_| (unit() * 63.99) as u16).collect();
            let raw: Vec<f32> = (0..4).map(|_| unit() + 1e-3).collect();
            let sum: f32 = raw.iter().sum();
            let ws: Vec<f32> = raw.iter().map(|w| w / sum).collect();
            let (c, p) = ((v3() * 3.0).to_array(), (v3() * 3.0).to_array());
            let (fused, _) = rigid_vertex(&joints, &js, &ws, c, p, None);
            let old = unfused(&joints, &js, &ws, c, p);
            let d = (Vec3::from_array(fused) - Vec3::from_array(old))
                .abs()
                .max_element();
            worst = worst.max(d);
        }
        println!("fused against unfused CoR: largest coordinate difference {worst:.3e}");
        // Coordinates up to ~7 in size: an ulp there is 4.8e-7.
        assert!(worst < 1e-5, "largest difference {worst:e}");
    }
}
