//! Two-bone analytic IK (hip–knee–ankle, shoulder–elbow–wrist): the law of cosines gives the middle
//! joint's angle, the start joint then turns the end onto the target, and a pole vector chooses the
//! bend plane. Soft reach eases the last stretch to full extension so the knee does not snap straight.
//!
//! One implementation in f32 SIMD types, two doors: [`two_bone`] takes the three model-space
//! matrices a caller already has and returns the two local corrections (what ozz-animation's
//! `IKTwoBoneJob` does), and [`crate::ik::solve`] with [`crate::ik::Solver::TwoBone`] runs the same
//! [`bend`] and [`aim_end`] on a pose, clamping each joint to its limit between the two steps.

use glam::{Affine3A, Mat3A, Quat, Vec3, Vec3A};

use crate::error::{Error, Result};
use crate::ik::chain::{not_finite, unit};
use crate::ik::limits::{rotation_angle, twist_angle, wrap_angle};
use crate::ik::{Chain, Limit, Report, Settings, Target};
use crate::math::Transform;
use crate::skeleton::Skeleton;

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

/// The two-bone problem on model-space matrices.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwoBoneJob {
    /// Model-space transforms of the start (hip), mid (knee) and end (ankle) joints.
    pub start: Affine3A,
    /// Model matrix of the middle joint (the knee or elbow).
    pub mid: Affine3A,
    /// Model matrix of the end joint.
    pub end: Affine3A,
    /// Where the end joint should go, model space.
    pub target: Vec3A,
    /// Pole, soft reach and weight, as for the pose-level solve.
    pub settings: TwoBoneSettings,
    /// The mid joint's bend axis in its own frame (a knee's hinge); `None` bends about the
    /// current bend plane's normal.
    pub mid_axis: Option<Vec3A>,
}

/// The result of [`two_bone`]: rotations to post-multiply onto the start and mid joints' local
/// rotations (`local = local * correction`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwoBoneCorrection {
    /// Model-space rotation to apply to the start joint.
    pub start: Quat,
    /// Model-space rotation to apply to the middle joint.
    pub mid: Quat,
    /// Whether the (soft-reach adjusted) target distance was within the chain's reach.
    pub reached: bool,
}

/// Solves `job`: the local corrections that put the end joint on the target. Allocation-free and
/// limit-free (limits live on a [`Chain`]); errors on non-finite input or a zero-length bone.
pub fn two_bone(job: &TwoBoneJob) -> Result<TwoBoneCorrection> {
    let s = &job.settings;
    check_settings(s)?;
    let scaled = |m: &Mat3A| {
        let l = Vec3A::new(
            m.x_axis.length_squared(),
            m.y_axis.length_squared(),
            m.z_axis.length_squared(),
        );
        l.min_element() > 1e-20
    };
    if !(job.target.is_finite()
        && job.start.is_finite()
        && job.mid.is_finite()
        && job.end.is_finite()
        && scaled(&job.start.matrix3)
        && scaled(&job.mid.matrix3))
    {
        return Err(Error::invalid(
            "two-bone ik",
            "a joint matrix or the target is not finite, or a matrix has a zero column",
        ));
    }
    let [p0, p1, p2] = [job.start, job.mid, job.end].map(|m| m.translation);
    let pole = s.pole.map(Vec3A::from);
    let hinge = job
        .mid_axis
        .and_then(|a| (job.mid.matrix3 * a).try_normalize())
        .map(|axis| Hinge {
            axis,
            ..Hinge::FREE
        });
    let (bend, reach) = bend(p0, p1, p2, job.target, pole, hinge, s.soft_start)?;
    let p2 = p1 + bend * (p2 - p1);
    let turn = aim_end(p0, p1, p2, job.target, pole);
    let w = s.weight.clamp(0.0, 1.0);
    let local = |m: &Affine3A, world: Quat| {
        let c = to_local(&m.matrix3, world);
        if w < 1.0 {
            Quat::IDENTITY.slerp(c, w)
        } else {
            c
        }
    };
    Ok(TwoBoneCorrection {
        start: local(&job.start, turn),
        mid: local(&job.mid, bend),
        reached: reach == Reach::Within,
    })
}

fn check_settings(s: &TwoBoneSettings) -> Result<()> {
    if s.weight.is_finite() && s.soft_start.is_finite() && s.pole.is_none_or(|p| p.is_finite()) {
        Ok(())
    } else {
        Err(Error::invalid(
            "two-bone ik",
            "weight, soft start or pole is not finite",
        ))
    }
}

/// A model-space rotation seen from the frame of a joint whose model matrix is `m` (columns
/// possibly scaled, not sheared): the axis in the joint's frame is `Rᵀv`, and `rᵢ·v` is
/// `(colᵢ·v)/|colᵢ|`, so no quaternion need be extracted from the matrix.
fn to_local(m: &Mat3A, q: Quat) -> Quat {
    let v = Vec3A::new(q.x, q.y, q.z);
    let (x, y, z) = (m.x_axis, m.y_axis, m.z_axis);
    let l = Vec3A::new(
        x.dot(v) / x.length(),
        y.dot(v) / y.length(),
        z.dot(v) / z.length(),
    );
    Quat::from_xyzw(l.x, l.y, l.z, q.w)
}

/// The distance the end reaches for a target at `d`, with bones `a`, `b` and soft start `soft`.
pub fn reached_distance(d: f32, a: f32, b: f32, soft: f32) -> f32 {
    let l = a + b;
    let s = soft.clamp(0.0, 1.0) * l;
    let d = if soft < 1.0 && d > s {
        s + (l - s) * (1.0 - (-(d - s) / (l - s)).exp())
    } else {
        d
    };
    d.clamp((a - b).abs(), l)
}

/// A mid-joint hinge for [`bend`]: its axis (same frame as the points), its current angle and
/// allowed range. Of the two bends that reach, the one inside the range (else the smaller) wins.
#[derive(Clone, Copy, Debug)]
struct Hinge {
    axis: Vec3A,
    angle: f32,
    min: f32,
    max: f32,
}

impl Hinge {
    const FREE: Hinge = Hinge {
        axis: Vec3A::Z,
        angle: 0.0,
        min: -std::f32::consts::PI,
        max: std::f32::consts::PI,
    };
}

/// The rotation of the mid joint (about `p1`, same frame as the points) that puts the end at the
/// distance from `p0` the target `t` asks for (after soft reach); also where the target lies
/// against the chain's reach.
fn bend(
    p0: Vec3A,
    p1: Vec3A,
    p2: Vec3A,
    t: Vec3A,
    pole: Option<Vec3A>,
    hinge: Option<Hinge>,
    soft: f32,
) -> Result<(Quat, Reach)> {
    let (v1, v2) = (p0 - p1, p2 - p1);
    let (a, b) = (v1.length(), v2.length());
    if a < 1e-9 || b < 1e-9 {
        return Err(Error::invalid("two-bone ik", "a bone has zero length"));
    }
    let want = (t - p0).length();
    let d = reached_distance(want, a, b, soft);
    let reach = if want > a + b {
        Reach::TooFar
    } else if want < (a - b).abs() {
        Reach::TooClose
    } else {
        Reach::Within
    };
    let k = (a * a + b * b - d * d) * 0.5;
    let q = match hinge {
        // A hinged knee bends about its own axis: solve |p1 + R(n, θ) v2 - p0| = d for θ.
        Some(h) => hinge_bend(h, v1, v2, k),
        // Otherwise the law of cosines about the current bend axis, turning by want − current
        // from their cosines and sines (no trigonometric calls; both pairs are unit).
        None => {
            let inv_ab = 1.0 / (a * b);
            let c = v1.cross(v2);
            let len_c = c.length();
            let (cw, cc, sc) = (
                (k * inv_ab).clamp(-1.0, 1.0),
                v1.dot(v2) * inv_ab,
                len_c * inv_ab,
            );
            let sw = (1.0 - cw * cw).max(0.0).sqrt();
            let axis = if len_c > 0.0 && len_c.is_finite() {
                c / len_c
            } else {
                let hint = pole.and_then(|p| v1.cross(p - p1).try_normalize());
                hint.unwrap_or_else(|| v1.any_orthonormal_vector())
            };
            turn_by(axis, cw * cc + sw * sc, sw * cc - cw * sc)
        }
    };
    Ok((q, reach))
}

/// Where a target lies against a two-bone chain's reach.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Reach {
    Within,
    TooFar,
    TooClose,
}

/// The rotation of the start joint (about `p0`) that turns the end `p2` onto the direction of
/// `t` and, with a pole, the mid joint `p1` toward the pole about that direction: in one step,
/// the rotation taking the frame (end direction, knee off the end line) onto (target direction,
/// pole off the target line). No half-way quaternion near opposite directions, few square roots.
fn aim_end(p0: Vec3A, p1: Vec3A, p2: Vec3A, t: Vec3A, pole: Option<Vec3A>) -> Quat {
    let end = (p2 - p0).try_normalize();
    let dir = (t - p0).try_normalize().or(end).unwrap_or(Vec3A::Y);
    let Some(e) = end else {
        return Quat::IDENTITY;
    };
    if let Some(pole) = pole {
        let off = |v: Vec3A, axis: Vec3A| v - axis * v.dot(axis);
        let (m, p) = (off(p1 - p0, e), off(pole - p0, dir));
        if m.length_squared() > 1e-12 && p.length_squared() > 1e-12 {
            let (m, p) = (m.normalize(), p.normalize());
            let from = Mat3A::from_cols(e, m, e.cross(m));
            let to = Mat3A::from_cols(dir, p, dir.cross(p));
            return Quat::from_mat3a(&(to * from.transpose())).normalize();
        }
    }
    arc(e, dir)
}

/// The shortest rotation taking unit `a` to unit `b`. Near-opposite directions go through a
/// direction perpendicular to `a` (two well-conditioned turns): a single half-way quaternion
/// `(a × b, 1 + a·b)` loses f32 digits to the cancellation in `1 + a·b` there.
fn arc(a: Vec3A, b: Vec3A) -> Quat {
    let half_way = |a: Vec3A, b: Vec3A| {
        let c = a.cross(b);
        Quat::from_xyzw(c.x, c.y, c.z, 1.0 + a.dot(b)).normalize()
    };
    let d = a.dot(b);
    if d >= 0.0 {
        return half_way(a, b);
    }
    let c = (b - a * d)
        .try_normalize()
        .unwrap_or_else(|| a.any_orthonormal_vector());
    half_way(c, b) * half_way(a, c)
}

/// The rotation about unit `axis` by the angle whose cosine and sine are `cos` and `sin` (a unit
/// pair), by half-angle formulas: cos θ/2 from `1 + cos θ` or sin θ/2 from `1 - cos θ`, whichever
/// has no cancellation, the other from `sin θ = 2 sin θ/2 cos θ/2`.
fn turn_by(axis: Vec3A, cos: f32, sin: f32) -> Quat {
    let (ch, sh) = if cos >= 0.0 {
        let ch = ((1.0 + cos) * 0.5).sqrt();
        (ch, sin * 0.5 / ch)
    } else {
        let sh = ((1.0 - cos) * 0.5).sqrt().copysign(sin);
        (sin * 0.5 / sh, sh)
    };
    let v = axis * sh;
    Quat::from_xyzw(v.x, v.y, v.z, ch)
}

/// The rotation `q` (given in the frame where `frame` is a joint's rotation) seen from the
/// joint's own frame, `frame⁻¹ · q · frame`: the axis turned back, the angle kept.
fn in_frame(frame: Quat, q: Quat) -> Quat {
    let v = frame.conjugate() * Vec3A::new(q.x, q.y, q.z);
    Quat::from_xyzw(v.x, v.y, v.z, q.w)
}

/// The rotation about the hinge axis `n` that puts the end at distance √(a² + b² − 2k) from the
/// root (`v1` = root − mid, `v2` = end − mid): `v1·R(θ)v2 = k` has the form
/// `A + B cos θ + C sin θ = k`. Of its two roots, the one inside the hinge's range (else the
/// smaller turn) wins; out of reach, the nearest extreme. In f64: in f32 these differences of
/// products put the knee up to 1.7e-6 m off the closed form (measured by the two-bone test),
/// in f64 under 7e-7 m; the lean path (no hinge) stays f32.
fn hinge_bend(h: Hinge, v1: Vec3A, v2: Vec3A, k: f32) -> Quat {
    let (n, v1, v2, k) = (h.axis.as_dvec3(), v1.as_dvec3(), v2.as_dvec3(), k as f64);
    let along = n * n.dot(v2);
    let perp = v2 - along;
    let (a, b, c) = (v1.dot(along), v1.dot(perp), v1.dot(n.cross(perp)));
    let r = (b * b + c * c).sqrt();
    if r < 1e-12 {
        return Quat::IDENTITY;
    }
    let (cp, sp) = (b / r, c / r);
    let cs = ((k - a) / r).clamp(-1.0, 1.0);
    let ss = (1.0 - cs * cs).max(0.0).sqrt();
    let roots = [
        (cp * cs - sp * ss, sp * cs + cp * ss),
        (cp * cs + sp * ss, sp * cs - cp * ss),
    ];
    let key = |(cos, sin): (f64, f64)| {
        let angle = wrap_angle(h.angle + sin.atan2(cos) as f32);
        (angle < h.min - 1e-6 || angle > h.max + 1e-6, -cos)
    };
    let (cos, sin) = if key(roots[0]) <= key(roots[1]) {
        roots[0]
    } else {
        roots[1]
    };
    // (cos, sin) is a unit pair: the half-angle formulas of `turn_by`, in f64.
    let (ch, sh) = if cos >= 0.0 {
        let ch = ((1.0 + cos) * 0.5).sqrt();
        (ch, sin / (2.0 * ch))
    } else {
        let sh = ((1.0 - cos) * 0.5).sqrt().copysign(sin);
        (sin / (2.0 * sh), sh)
    };
    let v = n * sh;
    Quat::from_xyzw(v.x as f32, v.y as f32, v.z as f32, ch as f32)
}

/// The pose-level solve behind [`crate::ik::solve`] with [`crate::ik::Solver::TwoBone`]: only
/// the three joints' base-space frames (the root's ancestors once, then two local products), the
/// same [`bend`] and [`aim_end`] as the job with the knee clamped to its limit before the start
/// joint aims, then the end orientation and the weight. Writes back the two solved rotations
/// (and the end joint's, for an orientation target), each normalised once.
pub(crate) fn solve_pose(
    chain: &mut Chain,
    skeleton: &Skeleton,
    pose: &mut [Transform],
    target: &Target,
    settings: &Settings,
    mut trace: Option<&mut Vec<f32>>,
) -> Result<Report> {
    if chain.len() != 3 {
        return Err(Error::invalid(
            "two-bone ik",
            format!("needs a chain of 3 joints, this one has {}", chain.len()),
        ));
    }
    let s = &settings.two_bone;
    check_settings(s)?;
    chain.load_base(skeleton, pose)?;
    let j = [chain.joints[0], chain.joints[1], chain.joints[2]];
    let x = j.map(|j| pose[j]);
    if let Some(k) = (0..3).find(|&k| !x[k].is_finite()) {
        return Err(not_finite(skeleton, j[k]));
    }
    let (t, q) = chain.to_base(target);
    let t = Vec3A::from(t);
    let pole = s.pole.map(|p| Vec3A::from(chain.point_to_base(p)));
    let o1 = Vec3A::from(x[0].scale * x[1].translation);
    let o2 = Vec3A::from(x[0].scale * x[1].scale * x[2].translation);
    let input = x.map(|x| unit(x.rotation));
    let r0 = input[0];
    let p0 = Vec3A::from(x[0].translation);
    let p1 = p0 + r0 * o1;
    let p2 = p1 + (r0 * input[1]) * o2;
    let scale = chain.base_scale;
    if let Some(tr) = trace.as_deref_mut() {
        tr.push((t - p2).length() * scale);
    }
    let hinge = match chain.limits[1] {
        Some(Limit::Hinge { axis, min, max }) => Some(Hinge {
            axis: (r0 * chain.rest[1]) * Vec3A::from(axis),
            angle: twist_angle(chain.rest[1].conjugate() * input[1], axis),
            min,
            max,
        }),
        _ => None,
    };
    let (bend, reach) = bend(p0, p1, p2, t, pole, hinge, s.soft_start)?;
    let mut local = input;
    local[1] = chain.limited(1, (in_frame(r0, bend) * input[1]).normalize());
    // Where the end went: turned by the bend about the knee, unless the limit moved the knee.
    let p2 = match chain.limits[1] {
        None => p1 + bend * (p2 - p1),
        Some(_) => p1 + (r0 * local[1]) * o2,
    };
    let turn = aim_end(p0, p1, p2, t, pole);
    // The root's parent is the base frame, so its base-space turn pre-multiplies its local rotation.
    local[0] = chain.limited(0, (turn * input[0]).normalize());
    let written = if q.is_some() { 3 } else { 2 };
    if let Some(q) = q {
        local[2] = chain.limited(2, ((local[0] * local[1]).conjugate() * q).normalize());
    }
    let w = s.weight.clamp(0.0, 1.0);
    if w < 1.0 {
        for i in 0..written {
            local[i] = chain.limited(i, input[i].slerp(local[i], w));
        }
    }
    for i in 0..written {
        pose[j[i]].rotation = local[i];
    }
    // The solved joints, for the report and for `Chain::model_position`: when the start joint
    // turned by exactly `turn`, the knee and end turned with it about `p0`.
    let pos = if w == 1.0 && chain.limits[0].is_none() {
        [p0, p0 + turn * (p1 - p0), p0 + turn * (p2 - p0)]
    } else {
        let p1 = p0 + local[0] * o1;
        [p0, p1, p1 + (local[0] * local[1]) * o2]
    };
    for i in 0..3 {
        chain.local[i] = local[i];
        chain.pos[i] = pos[i].into();
    }
    let error = (t - pos[2]).length() * scale;
    if let Some(tr) = trace {
        tr.push(error);
    }
    let orientation_error = q.map_or(0.0, |q| {
        rotation_angle(q * (local[0] * local[1] * local[2]).conjugate())
    });
    Ok(Report {
        iterations: 1,
        error,
        orientation_error,
        reached: error <= settings.tolerance && orientation_error <= settings.angular_tolerance,
        unreachable: reach == Reach::TooFar,
    })
}
