//! Arcs: a joint's trajectory, its curvature, and a smoothing that pulls it onto circular arcs.
//!
//! Curvature is `κ = |v × a| / |v|³` by central differences. [`arc_stats`] sums up how arc-like
//! a path is: its mean curvature and the mean change of curvature per unit length (0 on a
//! circle or a line; large on a jittery or kinked path). [`onto_arcs`] replaces each point by a
//! blend toward the least-squares circle of a window around it.

use glam::{DVec3, Vec3};

use crate::error::{Error, Result};

/// Curvature at each point of `path` (samples `dt` apart; 0 where the path stops).
pub fn curvature(path: &[Vec3], dt: f32) -> Vec<f32> {
    let n = path.len();
    if n < 3 {
        return vec![0.0; n];
    }
    let h = dt as f64;
    (0..n)
        .map(|i| {
            let i = i.clamp(1, n - 2);
            let (a, b, c) = (
                path[i - 1].as_dvec3(),
                path[i].as_dvec3(),
                path[i + 1].as_dvec3(),
            );
            let v = (c - a) / (2.0 * h);
            let acc = (c - 2.0 * b + a) / (h * h);
            let s = v.length();
            if s < 1e-12 {
                0.0
            } else {
                (v.cross(acc).length() / (s * s * s)) as f32
            }
        })
        .collect()
}

/// How arc-like a path is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArcStats {
    /// Length of the path.
    pub length: f32,
    /// Mean curvature (1 / units) over the points.
    pub mean_curvature: f32,
    /// Mean `|Δκ| / Δs` over consecutive points (1 / units²): how much the bending changes.
    pub curvature_variation: f32,
}

/// The [`ArcStats`] of a path.
pub fn arc_stats(path: &[Vec3], dt: f32) -> ArcStats {
    let k = curvature(path, dt);
    let mut length = 0.0;
    let mut var = 0.0;
    let mut count = 0usize;
    for i in 1..path.len() {
        let ds = (path[i] - path[i - 1]).length();
        length += ds;
        if ds > 1e-9 {
            var += (k[i] - k[i - 1]).abs() / ds;
            count += 1;
        }
    }
    ArcStats {
        length,
        mean_curvature: if k.is_empty() {
            0.0
        } else {
            k.iter().sum::<f32>() / k.len() as f32
        },
        curvature_variation: if count == 0 { 0.0 } else { var / count as f32 },
    }
}

/// The point nearest to `p` of the least-squares circle (Kåsa's algebraic fit) through
/// `window`, in the plane through the window's centroid spanned by its ends and middle; `None`
/// when the window is (nearly) straight.
fn onto_fitted_circle(window: &[Vec3], p: Vec3) -> Option<DVec3> {
    let pts: Vec<DVec3> = window.iter().map(|v| v.as_dvec3()).collect();
    let m = pts.len();
    let centroid = pts.iter().sum::<DVec3>() / m as f64;
    let (a, b, c) = (pts[0], pts[m / 2], pts[m - 1]);
    let n = (b - a).cross(c - a);
    let chord = (c - a).length();
    if n.length() < 1e-6 * chord * chord || chord < 1e-12 {
        return None;
    }
    let nhat = n.normalize();
    let e1 = (c - a).normalize();
    let e2 = nhat.cross(e1);
    // Solve [Σxx Σxy Σx; Σxy Σyy Σy; Σx Σy m] [D E F]ᵀ = -[Σx r², Σy r², Σ r²].
    let mut ata = [[0.0f64; 3]; 3];
    let mut atb = [0.0f64; 3];
    for q in &pts {
        let d = *q - centroid;
        let (x, y) = (d.dot(e1), d.dot(e2));
        let row = [x, y, 1.0];
        let r2 = x * x + y * y;
        for i in 0..3 {
            for j in 0..3 {
                ata[i][j] += row[i] * row[j];
            }
            atb[i] -= row[i] * r2;
        }
    }
    let mat = glam::DMat3::from_cols_array_2d(&ata).transpose();
    if mat.determinant().abs() < 1e-18 {
        return None;
    }
    let sol = mat.inverse() * DVec3::from_array(atb);
    let (cx, cy) = (-sol.x / 2.0, -sol.y / 2.0);
    let r2 = cx * cx + cy * cy - sol.z;
    if r2.is_nan() || r2 <= 0.0 || r2.sqrt() > 1e3 * chord {
        return None;
    }
    let center = centroid + e1 * cx + e2 * cy;
    let d = p.as_dvec3() - center;
    let inplane = d - nhat * d.dot(nhat);
    let len = inplane.length();
    (len > 1e-12).then(|| center + inplane * (r2.sqrt() / len))
}

/// Pulls each point toward the circle fitted to the `2·half + 1` points around it, by
/// `strength` in `[0, 1]`; the first and last `half` points and straight stretches are kept.
pub fn onto_arcs(path: &[Vec3], half: usize, strength: f32) -> Result<Vec<Vec3>> {
    if half == 0 || !(0.0..=1.0).contains(&strength) {
        return Err(Error::invalid(
            "arcs",
            format!("window half-width {half} must be positive and strength {strength} in [0, 1]"),
        ));
    }
    let n = path.len();
    Ok((0..n)
        .map(|i| {
            if i < half || i + half >= n {
                return path[i];
            }
            match onto_fitted_circle(&path[i - half..=i + half], path[i]) {
                Some(q) => path[i].lerp(q.as_vec3(), strength),
                None => path[i],
            }
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn circle(r: f32, n: usize, noise: f32) -> Vec<Vec3> {
        let mut rng = crate::rng::Rng(7);
        (0..n)
            .map(|i| {
                let t = i as f32 * 0.02;
                let j = Vec3::new(rng.next_f32() - 0.5, rng.next_f32() - 0.5, 0.0) * noise;
                Vec3::new(r * t.cos(), r * t.sin(), 0.0) + j
            })
            .collect()
    }

    #[test]
    fn circle_curvature_is_one_over_radius() {
        let p = circle(2.0, 200, 0.0);
        let k = curvature(&p, 1.0 / 60.0);
        assert!(k.iter().all(|&k| (k - 0.5).abs() < 1e-3), "{:?}", &k[..3]);
        let s = arc_stats(&p, 1.0 / 60.0);
        assert!(s.curvature_variation < 1e-2);
    }

    #[test]
    fn smoothing_pulls_a_noisy_arc_back_onto_it() {
        let p = circle(2.0, 200, 0.01);
        let q = onto_arcs(&p, 10, 1.0).unwrap();
        let err = |v: &[Vec3]| {
            v[10..190]
                .iter()
                .map(|x| (x.length() - 2.0).abs())
                .sum::<f32>()
                / 180.0
        };
        let (before, after) = (err(&p), err(&q));
        assert!(after < 0.5 * before, "{before} -> {after}");
        let dt = 1.0 / 60.0;
        assert!(
            arc_stats(&q[10..190], dt).curvature_variation
                < arc_stats(&p[10..190], dt).curvature_variation
        );
        assert!(onto_arcs(&p, 0, 1.0).is_err());
    }
}
