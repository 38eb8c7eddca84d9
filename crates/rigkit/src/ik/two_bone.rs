//! Two-bone analytic IK (hip–knee–ankle, shoulder–elbow–wrist): the law of cosines gives the middle
//! joint's angle, the root then turns the end onto the target, and a pole vector chooses the bend
//! plane. Soft reach eases the last stretch to full extension so the knee does not snap straight.

use glam::{DQuat, DVec3, Quat, Vec3};

use crate::error::{Error, Result};
use crate::ik::{align_end, Chain};

/// Two-bone settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwoBoneSettings {
    /// Model-space point the middle joint bends toward (knee forward, elbow back); `None` keeps
    /// the current bend plane.
    pub pole: Option<Vec3>,
    /// Fraction of full extension where soft reach begins; 1 turns it off. Beyond it the reached
    /// distance follows `s + (L - s)(1 - exp(-(d - s)/(L - s)))`, approaching the length `L`.
    pub soft_start: f32,
    /// 0 keeps the input rotations, 1 applies the solution (blended by slerp).
    pub weight: f32,
}

impl Default for TwoBoneSettings {
    fn default() -> Self {
        TwoBoneSettings {
            pole: None,
            soft_start: 1.0,
            weight: 1.0,
        }
    }
}

/// The distance the end reaches for a target at `d`, with bones `a`, `b` and soft start `soft`.
pub fn reached_distance(d: f64, a: f64, b: f64, soft: f64) -> f64 {
    let l = a + b;
    let s = soft.clamp(0.0, 1.0) * l;
    let d = if soft < 1.0 && d > s {
        s + (l - s) * (1.0 - (-(d - s) / (l - s)).exp())
    } else {
        d
    };
    d.clamp((a - b).abs(), l)
}

/// Solves a three-joint chain for the base-space target `t` (and end orientation `q`).
pub(crate) fn solve(
    chain: &mut Chain,
    t: Vec3,
    q: Option<Quat>,
    s: &TwoBoneSettings,
) -> Result<()> {
    if chain.len() != 3 {
        return Err(Error::invalid(
            "two-bone ik",
            format!("needs a chain of 3 joints, this one has {}", chain.len()),
        ));
    }
    if !(s.weight.is_finite() && s.soft_start.is_finite() && s.pole.is_none_or(|p| p.is_finite())) {
        return Err(Error::invalid(
            "two-bone ik",
            "weight, soft start or pole is not finite",
        ));
    }
    let pole = s.pole.map(|p| chain.point_to_base(p).as_dvec3());
    chain.saved.copy_from_slice(&chain.local);
    // In f64 throughout, so that the result matches the closed form to float precision.
    let [p0, p1, p2] = [0, 1, 2].map(|i| chain.pos[i].as_dvec3());
    let (v1, v2) = (p0 - p1, p2 - p1);
    let (a, b) = (v1.length(), v2.length());
    if a < 1e-9 || b < 1e-9 {
        return Err(Error::invalid("two-bone ik", "a bone has zero length"));
    }
    let to_t = t.as_dvec3() - p0;
    let dir = to_t
        .try_normalize()
        .or((p2 - p0).try_normalize())
        .unwrap_or(DVec3::Y);
    let d = reached_distance(to_t.length(), a, b, s.soft_start as f64);

    let rot0 = chain.rot[0].as_dquat();
    let k = (a * a + b * b - d * d) / 2.0;
    let bend = match chain.hinge_axis(1) {
        // A hinged knee bends about its own axis: solve |p1 + R(n, θ) v2 - p0| = d for θ.
        Some(n) => hinge_bend(chain, n.as_dvec3(), v1, v2, k),
        // Otherwise the law of cosines about the current bend axis.
        None => {
            // Turn by want − cur, from their cosines and sines (no trigonometric calls).
            let (cw, cc, sc) = (
                (k / (a * b)).clamp(-1.0, 1.0),
                v1.dot(v2) / (a * b),
                v1.cross(v2).length() / (a * b),
            );
            let sw = (1.0 - cw * cw).max(0.0).sqrt();
            let axis = v1.cross(v2).try_normalize().unwrap_or_else(|| {
                let hint = pole
                    .map(|p| p - p1)
                    .and_then(|h| v1.cross(h).try_normalize());
                hint.unwrap_or_else(|| v1.any_orthonormal_vector())
            });
            turn_by(axis, cw * cc + sw * sc, sw * cc - cw * sc)
        }
    };
    let local1 = (rot0.conjugate() * bend * rot0 * chain.local[1].as_dquat()).normalize();
    chain.local[1] = local1.as_quat();
    chain.apply_limit(1);
    let p2 = p1 + (rot0 * chain.local[1].as_dquat()) * chain.offset[2].as_dvec3();

    // Root: turn the end onto the target direction, then about that direction toward the pole.
    let mut turn = arc64((p2 - p0).normalize_or(dir), dir);
    if let Some(pole) = pole {
        let flat = |v: DVec3| v - dir * v.dot(dir);
        let (m, p) = (flat(turn * (p1 - p0)), flat(pole - p0));
        if m.length_squared() > 1e-18 && p.length_squared() > 1e-18 {
            turn = turn_by(dir, m.dot(p), dir.dot(m.cross(p))) * turn;
        }
    }
    let parent = chain.parent_rot(0).as_dquat();
    let local0 = parent.conjugate() * turn * parent * chain.local[0].as_dquat();
    chain.local[0] = local0.normalize().as_quat();
    chain.apply_limit(0);
    chain.fk();
    align_end(chain, q);
    let w = s.weight.clamp(0.0, 1.0);
    if w < 1.0 {
        for i in 0..3 {
            chain.local[i] = chain.saved[i].slerp(chain.local[i], w);
            chain.apply_limit(i);
        }
        chain.fk();
    }
    Ok(())
}

/// The shortest rotation taking unit `a` to unit `b`, in f64: `(a × b, 1 + a·b)` normalised.
fn arc64(a: DVec3, b: DVec3) -> DQuat {
    let w = 1.0 + a.dot(b);
    if w < 1e-12 {
        return DQuat::from_axis_angle(a.any_orthonormal_vector(), std::f64::consts::PI);
    }
    let c = a.cross(b);
    DQuat::from_xyzw(c.x, c.y, c.z, w).normalize()
}

/// The rotation about unit `axis` by the angle whose cosine and sine are proportional to `cos`
/// and `sin`, by half-angle formulas (each chosen where it is accurate).
fn turn_by(axis: DVec3, cos: f64, sin: f64) -> DQuat {
    let r = (cos * cos + sin * sin).sqrt();
    if r < 1e-300 {
        return DQuat::IDENTITY;
    }
    let (c, s) = (cos / r, sin / r);
    let ch = ((1.0 + c) / 2.0).max(0.0).sqrt();
    let sh = if ch > 0.5 {
        s / (2.0 * ch)
    } else {
        ((1.0 - c) / 2.0).max(0.0).sqrt().copysign(s)
    };
    let v = axis * sh;
    DQuat::from_xyzw(v.x, v.y, v.z, ch)
}

/// The rotation about the base-space hinge axis `n` that puts the end at distance √(a² + b² − 2k)
/// from the root (`v1` = root − mid, `v2` = end − mid): `u·R(θ)v2 = k` has the form
/// `A + B cos θ + C sin θ = k`. Of its two roots, the one inside the hinge's limit (else the
/// smaller turn) wins; out of reach, the nearest extreme.
fn hinge_bend(chain: &Chain, n: DVec3, v1: DVec3, v2: DVec3, k: f64) -> DQuat {
    let along = n * n.dot(v2);
    let perp = v2 - along;
    let (a, b, c) = (v1.dot(along), v1.dot(perp), v1.dot(n.cross(perp)));
    let r = (b * b + c * c).sqrt();
    if r < 1e-12 {
        return DQuat::IDENTITY;
    }
    let phi = c.atan2(b);
    let spread = ((k - a) / r).clamp(-1.0, 1.0).acos();
    let violation = |theta: f64| {
        let turned = (DQuat::from_axis_angle(n, theta) * chain.rot[1].as_dquat()).as_quat();
        let local = (chain.parent_rot(1).conjugate() * turned).normalize();
        match &chain.limits[1] {
            Some(l) => l.violation(chain.rest[1].conjugate() * local),
            None => 0.0,
        }
    };
    let wrap = |t: f64| {
        (t + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
    };
    let (t1, t2) = (wrap(phi + spread), wrap(phi - spread));
    let key = |t: f64| (violation(t) > 1e-6, t.abs());
    let theta = if key(t1) <= key(t2) { t1 } else { t2 };
    DQuat::from_axis_angle(n, theta)
}
