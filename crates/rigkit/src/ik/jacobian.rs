//! Jacobian solvers: transpose, pseudo-inverse by SVD, damped least squares, and selectively
//! damped least squares (Buss & Kim 2005, "Selectively damped least squares for inverse
//! kinematics").
//!
//! Columns: one per hinge (its axis), three per other joint (base-space x, y, z rotations);
//! rows: the end joint's position, and its orientation (weighted) for orientation targets.
//! The SVD `J = U Σ Vᵀ` comes from nalgebra's symmetric eigendecomposition of the small Gram
//! matrix `J Jᵀ` (3×3 or 6×6, on the stack): `U` and `Σ²` are its, and `vᵢ = Jᵀuᵢ / σᵢ`. Directions with σᵢ below 1e-6 of the
//! reach carry no motion and are dropped.
//!
//! Limits: after a step every joint is clamped; joints the clamp stopped are frozen at their
//! clamped rotation and the step is solved again without their degrees of freedom.

use glam::{Quat, Vec3};
use nalgebra::{Matrix3, Matrix6, SymmetricEigen};

use crate::ik::{Chain, Settings, Solver};

/// Per-chain buffers, sized in [`Chain::new`].
#[derive(Clone, Debug, Default)]
pub(crate) struct Scratch {
    /// Column-major Jacobian, 6 rows per column (unused rows zero).
    j: Vec<f64>,
    /// Base-space axis and chain joint of each column.
    axis: Vec<Vec3>,
    joint: Vec<usize>,
    dtheta: Vec<f64>,
    /// Chain joints frozen at a limit for the rest of this iteration.
    frozen: Vec<bool>,
}

impl Scratch {
    pub(crate) fn new(joints: usize) -> Scratch {
        let cols = 3 * joints;
        Scratch {
            j: vec![0.0; 6 * cols],
            axis: vec![Vec3::ZERO; cols],
            joint: vec![0; cols],
            dtheta: vec![0.0; cols],
            frozen: vec![false; joints],
        }
    }
}

/// One Jacobian step of `solver`, with the saturated-DOF second pass when a limit stops a joint.
pub(crate) fn iterate(
    chain: &mut Chain,
    target: Vec3,
    orientation: Option<Quat>,
    solver: Solver,
    s: &Settings,
) {
    let mut sc = std::mem::take(&mut chain.jacobian);
    let n = chain.len();
    let moving = if orientation.is_some() { n } else { n - 1 };
    sc.frozen.iter_mut().for_each(|f| *f = false);
    chain.saved.copy_from_slice(&chain.local);
    for pass in 0..2 {
        let cols = build(chain, &mut sc, moving, orientation.is_some(), s);
        let rows = if orientation.is_some() { 6 } else { 3 };
        let e = error(chain, target, orientation, s);
        step(
            &sc.j[..6 * cols],
            rows,
            &e,
            solver,
            chain.reach() as f64,
            s,
            &mut sc.dtheta[..cols],
        );
        let mut saturated = false;
        let mut c = 0;
        while c < cols {
            let k = sc.joint[c];
            let stopped = if chain.is_hinge(k) {
                c += 1;
                chain.turn_hinge(k, sc.dtheta[c - 1] as f32)
            } else {
                let mut w = Vec3::ZERO;
                while c < cols && sc.joint[c] == k {
                    w += sc.axis[c] * sc.dtheta[c] as f32;
                    c += 1;
                }
                chain.rotate_world(k, Quat::from_scaled_axis(w))
            };
            if stopped {
                sc.frozen[k] = true;
                saturated = true;
            }
        }
        if !saturated || pass == 1 {
            chain.fk();
            break;
        }
        for k in 0..moving {
            if !sc.frozen[k] {
                chain.local[k] = chain.saved[k];
            }
        }
        chain.fk();
    }
    chain.jacobian = sc;
}

/// Fills the Jacobian columns of the joints not frozen; returns the column count.
fn build(chain: &Chain, sc: &mut Scratch, moving: usize, orient: bool, s: &Settings) -> usize {
    let end = chain.end();
    let w = (s.orientation_weight * chain.reach()) as f64;
    let mut c = 0;
    for k in (0..moving).filter(|&k| !sc.frozen[k]) {
        let r = end - chain.pos[k];
        let mut push = |axis: Vec3| {
            let d = axis.cross(r);
            let col = &mut sc.j[6 * c..6 * c + 6];
            col[..3].copy_from_slice(&[d.x as f64, d.y as f64, d.z as f64]);
            let o = if orient {
                [axis.x as f64 * w, axis.y as f64 * w, axis.z as f64 * w]
            } else {
                [0.0; 3]
            };
            col[3..].copy_from_slice(&o);
            sc.axis[c] = axis;
            sc.joint[c] = k;
            c += 1;
        };
        match chain.hinge_axis(k) {
            Some(a) => push(a),
            None => [Vec3::X, Vec3::Y, Vec3::Z].into_iter().for_each(&mut push),
        }
    }
    c
}

/// The error the step aims to remove, clamped to `max_step` (position) and `max_angle_step`.
fn error(chain: &Chain, target: Vec3, orientation: Option<Quat>, s: &Settings) -> [f64; 6] {
    let reach = chain.reach();
    let d = (target - chain.end()).clamp_length_max(s.max_step * reach);
    let mut e = [d.x as f64, d.y as f64, d.z as f64, 0.0, 0.0, 0.0];
    if let Some(q) = orientation {
        let mut r = q * chain.rot[chain.len() - 1].conjugate();
        if r.w < 0.0 {
            r = -r;
        }
        let v =
            r.to_scaled_axis().clamp_length_max(s.max_angle_step) * s.orientation_weight * reach;
        e[3..].copy_from_slice(&[v.x as f64, v.y as f64, v.z as f64]);
    }
    e
}

/// Joint steps `dtheta` for the error `e`, from the column-major `rows`×cols Jacobian `j`.
fn step(
    j: &[f64],
    rows: usize,
    e: &[f64; 6],
    solver: Solver,
    reach: f64,
    s: &Settings,
    dtheta: &mut [f64],
) {
    let col = |c: usize| &j[6 * c..6 * c + 6];
    let dot = |a: &[f64], b: &[f64]| {
        a[..rows]
            .iter()
            .zip(&b[..rows])
            .map(|(x, y)| x * y)
            .sum::<f64>()
    };
    let max_angle = s.max_angle_step as f64;
    dtheta.iter_mut().for_each(|d| *d = 0.0);
    if solver == Solver::JacobianTranspose {
        // Buss's step length: the α minimising |e - α J Jᵀ e| for the linearised chain.
        let mut jjte = [0.0; 6];
        for (c, d) in dtheta.iter_mut().enumerate() {
            *d = dot(col(c), e);
            jjte.iter_mut().zip(col(c)).for_each(|(v, x)| *v += x * *d);
        }
        let den = dot(&jjte, &jjte);
        let alpha = if den > 1e-30 {
            dot(e, &jjte) / den
        } else {
            0.0
        };
        dtheta.iter_mut().for_each(|d| *d *= alpha);
        clamp_max_abs(dtheta, max_angle);
        return;
    }
    let mut g = [0.0; 36];
    for c in 0..dtheta.len() {
        let v = col(c);
        for r in 0..rows {
            for q in 0..rows {
                g[r * 6 + q] += v[r] * v[q];
            }
        }
    }
    let mut u = [0.0; 36];
    let mut sigma2 = [0.0; 6];
    gram_svd(&g, rows, &mut u, &mut sigma2);
    let floor = (1e-6 * reach).powi(2);
    let lambda2 = (s.damping as f64 * reach).powi(2);
    // ρⱼ for SDLS: norms of column j's position and orientation blocks.
    let rho = |c: usize| {
        let v = col(c);
        let p = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        let o = if rows == 6 {
            (v[3] * v[3] + v[4] * v[4] + v[5] * v[5]).sqrt()
        } else {
            0.0
        };
        p + o
    };
    for i in 0..rows {
        let ui: [f64; 6] = std::array::from_fn(|r| if r < rows { u[r * 6 + i] } else { 0.0 });
        let s2 = sigma2[i];
        let alpha = dot(&ui, e);
        match solver {
            Solver::PseudoInverse | Solver::Dls => {
                let coef = if solver == Solver::Dls {
                    alpha / (s2 + lambda2)
                } else if s2 > floor {
                    alpha / s2
                } else {
                    continue;
                };
                for (c, d) in dtheta.iter_mut().enumerate() {
                    *d += coef * dot(col(c), &ui);
                }
            }
            Solver::Sdls => {
                if s2 <= floor {
                    continue;
                }
                let sigma = s2.sqrt();
                let n_i = if rows == 6 {
                    ui[..3].iter().map(|x| x * x).sum::<f64>().sqrt()
                        + ui[3..].iter().map(|x| x * x).sum::<f64>().sqrt()
                } else {
                    1.0
                };
                // vᵢ = Jᵀuᵢ/σᵢ; Mᵢ = σᵢ⁻¹ Σⱼ |vⱼᵢ| ρⱼ; φᵢ = (αᵢ/σᵢ) vᵢ clamped to γᵢ.
                let mut m_i = 0.0;
                let mut phi_max: f64 = 0.0;
                for c in 0..dtheta.len() {
                    let v = dot(col(c), &ui) / sigma;
                    m_i += v.abs() * rho(c);
                    phi_max = phi_max.max((alpha / sigma * v).abs());
                }
                m_i /= sigma;
                let gamma = (n_i / m_i).min(1.0) * max_angle;
                let scale = if phi_max > gamma {
                    gamma / phi_max
                } else {
                    1.0
                };
                for (c, d) in dtheta.iter_mut().enumerate() {
                    *d += scale * alpha / s2 * dot(col(c), &ui);
                }
            }
            Solver::JacobianTranspose | Solver::Ccd | Solver::Fabrik | Solver::TwoBone => {}
        }
    }
    clamp_max_abs(dtheta, max_angle);
}

/// Scales `v` so that its largest entry is at most `max` in magnitude (direction kept).
fn clamp_max_abs(v: &mut [f64], max: f64) {
    let m = v.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    if m > max {
        v.iter_mut().for_each(|x| *x *= max / m);
    }
}

/// SVD of `J` from its Gram matrix, the symmetric positive semi-definite `rows`×`rows` block of
/// `g = J Jᵀ` (row-major, stride 6): nalgebra's symmetric eigendecomposition gives the left
/// singular vectors (into `u`, column i = uᵢ) and σᵢ² (into `s`). This is the route nalgebra's own
/// 3×3 SVD takes (eigenvectors of AᵀA); taking it on `J Jᵀ` directly squares σ once, not twice.
fn gram_svd(g: &[f64; 36], rows: usize, u: &mut [f64; 36], s: &mut [f64; 6]) {
    // Converged to 1e-12 of the largest entry: J comes from f32 vectors, so tighter buys nothing
    // but QR sweeps. (It always converges; should it not, no singular value means no step.)
    const EPS: f64 = 1e-12;
    if rows == 3 {
        let Some(e) = SymmetricEigen::try_new(Matrix3::from_fn(|r, c| g[r * 6 + c]), EPS, 0) else {
            s.fill(0.0);
            return;
        };
        for r in 0..3 {
            for c in 0..3 {
                u[r * 6 + c] = e.eigenvectors[(r, c)];
            }
            s[r] = e.eigenvalues[r].max(0.0);
        }
    } else {
        let Some(e) = SymmetricEigen::try_new(Matrix6::from_fn(|r, c| g[r * 6 + c]), EPS, 0) else {
            s.fill(0.0);
            return;
        };
        for r in 0..6 {
            for c in 0..6 {
                u[r * 6 + c] = e.eigenvectors[(r, c)];
            }
            s[r] = e.eigenvalues[r].max(0.0);
        }
    }
}
