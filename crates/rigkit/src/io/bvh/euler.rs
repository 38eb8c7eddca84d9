//! Euler angles about BVH channel axes: composing them into a rotation and decomposing a
//! rotation back, robustly near gimbal lock and continuously from frame to frame.

use std::f64::consts::{PI, TAU};

use glam::{DMat3, DQuat, DVec3};

fn unit(axis: usize) -> DVec3 {
    DVec3::AXES[axis]
}

/// Rotation by `degrees` about `axis` (0 = X, 1 = Y, 2 = Z).
pub fn axis_rotation(axis: usize, degrees: f64) -> DQuat {
    DQuat::from_axis_angle(unit(axis), degrees.to_radians())
}

/// Element `row, col` of a matrix (glam stores columns).
fn at(m: &DMat3, row: usize, col: usize) -> f64 {
    m.col(col)[row]
}

/// Angle (radians) of `m` about `axis`, exact when `m` is a rotation about that axis alone.
fn angle_about(m: &DMat3, axis: usize) -> f64 {
    let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
    (at(m, v, u) - at(m, u, v)).atan2(at(m, u, u) + at(m, v, v))
}

/// `angle + 2πk` nearest to `near`.
fn unwrap(angle: f64, near: f64) -> f64 {
    angle + ((near - angle) / TAU).round() * TAU
}

/// Angles `[a, b, c]` (degrees) with `rotation = R_i(a) * R_j(b) * R_k(c)` for three different
/// axes `[i, j, k]`.
///
/// Of the two solutions, and of their 360° turns, returns the one nearest `previous` (the last
/// frame's angles), so that exported curves do not jump. Near gimbal lock (`b` = ±90°) only `a ± c`
/// is defined: `c` is taken from `previous` (0 without) and `a` is solved from what is left, which
/// keeps the composed rotation exact however close to the lock.
pub fn decompose(rotation: DQuat, [i, j, k]: [usize; 3], previous: Option<[f64; 3]>) -> [f64; 3] {
    let m = DMat3::from_quat(rotation.normalize());
    // Sign of the permutation (i, j, k): +1 for XYZ, YZX, ZXY.
    let s = if j == (i + 1) % 3 { 1.0 } else { -1.0 };
    let prev = previous.map(|p| p.map(f64::to_radians));
    let cos_b = at(&m, i, i).hypot(at(&m, i, j));
    let b = (s * at(&m, i, k)).atan2(cos_b);
    // Below f32 noise the matrix holds no information on `c` alone; any `c` is then exact to
    // ~1e-7 rad because `a` absorbs the rest.
    let c = if cos_b > 1e-7 {
        (-s * at(&m, i, j)).atan2(at(&m, i, i))
    } else {
        prev.map_or(0.0, |p| p[2])
    };
    // Residual rotation about i once c and b are undone.
    let a_of = |b: f64, c: f64| {
        let rest = m * DMat3::from_axis_angle(unit(k), -c) * DMat3::from_axis_angle(unit(j), -b);
        angle_about(&rest, i)
    };
    let first = [a_of(b, c), b, c];
    let Some(p) = prev else {
        return first.map(f64::to_degrees);
    };
    // The other solution: R_i(a + π) R_j(π - b) R_k(c + π) is the same rotation.
    let (b2, c2) = (PI - b, c + PI);
    let second = [a_of(b2, c2), b2, c2];
    let near = |sol: [f64; 3]| {
        let u = [
            unwrap(sol[0], p[0]),
            unwrap(sol[1], p[1]),
            unwrap(sol[2], p[2]),
        ];
        let distance = (u[0] - p[0]).abs() + (u[1] - p[1]).abs() + (u[2] - p[2]).abs();
        (u, distance)
    };
    let (u1, d1) = near(first);
    let (u2, d2) = near(second);
    let best = if d2 < d1 { u2 } else { u1 };
    best.map(f64::to_degrees)
}

/// Angle (degrees) of the part of `rotation` about `axis`, nearest `previous`.
pub fn twist(rotation: DQuat, axis: usize, previous: Option<f64>) -> f64 {
    let q = rotation.normalize();
    let angle = 2.0 * q.xyz()[axis].atan2(q.w);
    unwrap(angle, previous.unwrap_or(0.0).to_radians()).to_degrees()
}

#[cfg(test)]
mod tests {
    use super::*;

    const ORDERS: [[usize; 3]; 6] = [
        [0, 1, 2],
        [0, 2, 1],
        [1, 0, 2],
        [1, 2, 0],
        [2, 0, 1],
        [2, 1, 0],
    ];

    fn compose(axes: [usize; 3], deg: [f64; 3]) -> DQuat {
        axis_rotation(axes[0], deg[0])
            * axis_rotation(axes[1], deg[1])
            * axis_rotation(axes[2], deg[2])
    }

    #[test]
    fn matches_glam_intrinsic_euler_order() {
        // glam's EulerRot::ZXY is intrinsic Rz * Rx * Ry: an independent statement of the product.
        let q = compose([2, 0, 1], [30.0, -50.0, 120.0]);
        let g = DQuat::from_euler(
            glam::EulerRot::ZXY,
            30f64.to_radians(),
            (-50f64).to_radians(),
            120f64.to_radians(),
        );
        assert!(q.dot(g).abs() > 1.0 - 1e-12);
    }

    #[test]
    fn round_trips_every_order_including_gimbal_lock() {
        for axes in ORDERS {
            for b in [-90.0, -89.9999, -89.0, -45.0, 0.0, 30.0, 89.99, 90.0] {
                for (a, c) in [(10.0, -20.0), (170.0, 95.0), (-135.0, 0.0)] {
                    let q = compose(axes, [a, b, c]);
                    let back = compose(axes, decompose(q, axes, None));
                    assert!(q.dot(back).abs() > 1.0 - 1e-12, "{axes:?} {a} {b} {c}");
                    // Continuity: starting from the true angles gives them back (away from the lock).
                    if f64::abs(b) < 89.0 {
                        let d = decompose(q, axes, Some([a + 0.1, b - 0.1, c + 0.1]));
                        for (x, y) in d.iter().zip([a, b, c]) {
                            assert!((x - y).abs() < 1e-7, "{axes:?}: {d:?} vs {a} {b} {c}");
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn follows_a_curve_through_the_lock_without_jumps() {
        // Middle angle sweeps through -90°: the decomposed curve stays continuous and exact.
        let axes = [2, 1, 0];
        let mut prev = None;
        for f in 0..=200 {
            let t = f as f64 / 200.0;
            let truth = [-30.0 + 40.0 * t, -80.0 - 20.0 * t, 5.0 + 10.0 * t];
            let q = compose(axes, truth);
            let d = decompose(q, axes, prev);
            assert!(q.dot(compose(axes, d)).abs() > 1.0 - 1e-12);
            if let Some(p) = prev {
                for (x, y) in d.iter().zip(p) {
                    assert!((x - y).abs() < 5.0, "frame {f}: {d:?} after {p:?}");
                }
            }
            prev = Some(d);
        }
    }

    #[test]
    fn twist_about_one_axis() {
        for axis in 0..3 {
            let q = axis_rotation(axis, 200.0);
            assert!((twist(q, axis, None) - -160.0).abs() < 1e-9);
            assert!((twist(q, axis, Some(190.0)) - 200.0).abs() < 1e-9);
        }
    }
}
