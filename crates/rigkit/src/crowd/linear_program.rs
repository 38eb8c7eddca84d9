//! The small linear programs of ORCA (van den Berg et al. 2011, section 5.2): find the velocity
//! nearest the preferred one inside a disc of radius `max_speed` and on the permitted side of
//! every half-plane; when no velocity satisfies them all, the 3D program finds the one that
//! violates the agent half-planes the least (obstacle half-planes stay hard).

use glam::Vec2;

/// A directed line; the permitted half-plane is on its left.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub struct Line {
    pub point: Vec2,
    pub direction: Vec2,
}

const EPS: f32 = 1e-5;

#[inline]
fn det(a: Vec2, b: Vec2) -> f32 {
    a.perp_dot(b)
}

/// How far `v` is on the forbidden side of `line` (positive: violated).
#[inline]
pub fn violation(line: &Line, v: Vec2) -> f32 {
    det(line.direction, line.point - v)
}

/// Optimises on line `i` subject to lines `0..i` and the disc; `false` when infeasible.
/// (Inlined into [`super::orca::velocity`], so that its AVX2 build covers the programs.)
#[inline(always)]
fn on_line(
    lines: &[Line],
    i: usize,
    radius: f32,
    target: Vec2,
    direction_opt: bool,
    result: &mut Vec2,
) -> bool {
    let line = lines[i];
    let dot = line.point.dot(line.direction);
    let disc = dot * dot + radius * radius - line.point.length_squared();
    if disc < 0.0 {
        return false;
    }
    let sq = disc.sqrt();
    let (mut t_left, mut t_right) = (-dot - sq, -dot + sq);
    // Without branches: which side each line bounds is a coin toss, a branch on it mispredicts
    // half the time. The bounds only tighten, so testing them once at the end fails exactly
    // where the sequential test would, and min/max are exact, so the bits are the same.
    let mut blocked = false;
    for other in &lines[..i] {
        let denominator = det(line.direction, other.direction);
        let numerator = det(other.direction, line.point - other.point);
        let t = numerator / denominator;
        // Parallel: either `other` permits all of `line` or none of it.
        let parallel = denominator.abs() <= EPS;
        blocked |= parallel & (numerator < 0.0);
        let right = !parallel & (denominator >= 0.0);
        let left = !parallel & (denominator < 0.0);
        t_right = if right & (t < t_right) { t } else { t_right };
        t_left = if left & (t > t_left) { t } else { t_left };
    }
    if blocked || t_left > t_right {
        return false;
    }
    let t = if direction_opt {
        if target.dot(line.direction) > 0.0 {
            t_right
        } else {
            t_left
        }
    } else {
        line.direction
            .dot(target - line.point)
            .clamp(t_left, t_right)
    };
    *result = line.point + t * line.direction;
    true
}

/// Randomless incremental 2D program (Seidel's without the shuffle: the lines are few).
/// Returns the number of lines satisfied before failing (`lines.len()` on success).
/// With `direction_opt`, `target` is a unit direction to go furthest along.
/// (Inlined into [`super::orca::velocity`], so that its AVX2 build covers the programs.)
#[inline(always)]
pub fn solve_2d(
    lines: &[Line],
    radius: f32,
    target: Vec2,
    direction_opt: bool,
    result: &mut Vec2,
) -> usize {
    *result = if direction_opt {
        target * radius
    } else if target.length_squared() > radius * radius {
        target.normalize_or_zero() * radius
    } else {
        target
    };
    for i in 0..lines.len() {
        if violation(&lines[i], *result) > 0.0 {
            let previous = *result;
            if !on_line(lines, i, radius, target, direction_opt, result) {
                *result = previous;
                return i;
            }
        }
    }
    lines.len()
}

/// When the 2D program fails at line `begin`: minimises the largest violation of lines
/// `obstacle_lines..` (the agent ones), keeping the first `obstacle_lines` hard. `scratch` is
/// reused between calls.
/// (Inlined into [`super::orca::velocity`], so that its AVX2 build covers the programs.)
#[inline(always)]
pub fn solve_3d(
    lines: &[Line],
    obstacle_lines: usize,
    begin: usize,
    radius: f32,
    result: &mut Vec2,
    scratch: &mut Vec<Line>,
) {
    let mut distance = 0.0f32;
    // The hard lines open every projected program: copied once, kept by each truncation.
    scratch.clear();
    scratch.extend_from_slice(&lines[..obstacle_lines]);
    for i in begin..lines.len() {
        if violation(&lines[i], *result) <= distance {
            continue;
        }
        scratch.truncate(obstacle_lines);
        for j in obstacle_lines..i {
            let determinant = det(lines[i].direction, lines[j].direction);
            let point = if determinant.abs() <= EPS {
                if lines[i].direction.dot(lines[j].direction) > 0.0 {
                    continue; // same direction: j is implied by i
                }
                0.5 * (lines[i].point + lines[j].point)
            } else {
                lines[i].point
                    + (det(lines[j].direction, lines[i].point - lines[j].point) / determinant)
                        * lines[i].direction
            };
            let direction = (lines[j].direction - lines[i].direction).normalize_or_zero();
            scratch.push(Line { point, direction });
        }
        let previous = *result;
        let toward = lines[i].direction.perp();
        if solve_2d(scratch, radius, toward, true, result) < scratch.len() {
            // Only floating-point error gets here; the previous answer is the best one known.
            *result = previous;
        }
        distance = violation(&lines[i], *result);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(px: f32, py: f32, dx: f32, dy: f32) -> Line {
        Line {
            point: Vec2::new(px, py),
            direction: Vec2::new(dx, dy).normalize(),
        }
    }

    /// Closed forms: no lines gives the clamped target; one line gives the projection of the
    /// target on it; the corner of two lines.
    #[test]
    fn closed_forms() {
        let mut v = Vec2::ZERO;
        assert_eq!(solve_2d(&[], 2.0, Vec2::new(3.0, 4.0), false, &mut v), 0);
        assert!((v - Vec2::new(1.2, 1.6)).length() < 1e-6);
        // Permitted: y >= 1 (line pointing -x has its left at +y... direction (1,0): left is +y).
        let l = [line(0.0, 1.0, 1.0, 0.0)];
        assert_eq!(solve_2d(&l, 5.0, Vec2::new(0.5, 0.0), false, &mut v), 1);
        assert!((v - Vec2::new(0.5, 1.0)).length() < 1e-6);
        // y >= 1 and x <= -1 (direction (0,1): left is -x).
        let l = [line(0.0, 1.0, 1.0, 0.0), line(-1.0, 0.0, 0.0, 1.0)];
        assert_eq!(solve_2d(&l, 5.0, Vec2::ZERO, false, &mut v), 2);
        assert!((v - Vec2::new(-1.0, 1.0)).length() < 1e-6);
    }

    /// Brute force over a fine lattice agrees with the 2D program.
    #[test]
    fn matches_lattice_search() {
        let mut s = 12345u64;
        let mut rnd = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 40) as f32 / (1u64 << 24) as f32 * 2.0 - 1.0
        };
        for _ in 0..200 {
            let lines: Vec<Line> = (0..4)
                .map(|_| {
                    let p = Vec2::new(rnd(), rnd()) * 0.8;
                    Line {
                        point: p,
                        direction: Vec2::new(rnd(), rnd()).normalize_or(Vec2::X),
                    }
                })
                .collect();
            let target = Vec2::new(rnd(), rnd()) * 1.5;
            let mut v = Vec2::ZERO;
            let ok = solve_2d(&lines, 1.0, target, false, &mut v) == lines.len();
            let mut best: Option<(f32, Vec2)> = None;
            let n = 400;
            for a in 0..=n {
                for b in 0..=n {
                    let c = Vec2::new(
                        a as f32 / n as f32 * 2.0 - 1.0,
                        b as f32 / n as f32 * 2.0 - 1.0,
                    );
                    if c.length() <= 1.0 && lines.iter().all(|l| violation(l, c) <= 0.0) {
                        let d = (c - target).length();
                        if best.is_none_or(|(e, _)| d < e) {
                            best = Some((d, c));
                        }
                    }
                }
            }
            if let Some((d, _)) = best {
                assert!(ok, "lattice found a feasible point the program missed");
                assert!((v - target).length() <= d + 1e-4, "not optimal");
                assert!(lines.iter().all(|l| violation(l, v) <= 1e-4) && v.length() <= 1.0 + 1e-4);
            }
            if !ok {
                // The 3D program returns the least-violating velocity: no lattice point is better.
                let mut scratch = Vec::new();
                let mut w = v;
                solve_3d(
                    &lines,
                    0,
                    solve_2d(&lines, 1.0, target, false, &mut w),
                    1.0,
                    &mut w,
                    &mut scratch,
                );
                let worst = |c: Vec2| {
                    lines
                        .iter()
                        .map(|l| violation(l, c))
                        .fold(f32::MIN, f32::max)
                };
                let mut lattice_best = f32::MAX;
                for a in 0..=n {
                    for b in 0..=n {
                        let c = Vec2::new(
                            a as f32 / n as f32 * 2.0 - 1.0,
                            b as f32 / n as f32 * 2.0 - 1.0,
                        );
                        if c.length() <= 1.0 {
                            lattice_best = lattice_best.min(worst(c));
                        }
                    }
                }
                assert!(
                    worst(w) <= lattice_best + 1e-3,
                    "3D: {} vs lattice {}",
                    worst(w),
                    lattice_best
                );
            }
        }
    }
}
