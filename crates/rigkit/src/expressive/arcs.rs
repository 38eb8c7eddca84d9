//! Arcs: a joint's trajectory, its curvature, and a smoothing that pulls it onto circular arcs.
//!
//! Curvature is `κ = |v × a| / |v|³` by central differences. [`arc_stats`] sums up how arc-like
//! a path is: its mean curvature and the mean change of curvature per unit length (0 on a
//! circle or a line; large on a jittery or kinked path). [`onto_arcs`] replaces each point by a
//! blend toward the least-squares circle of a window around it. [`apply_to_joint`] does this to
//! one joint's model-space path in a clip and poses the body so that the joint follows the new
//! path (by its translation where the clip animates it, else by two-bone IK on its parent and
//! grandparent).

use glam::{Affine3A, DVec3, Vec3, Vec3A};

use crate::error::{Error, Result};
use crate::expressive::Frames;
use crate::ik::{two_bone, TwoBoneJob, TwoBoneSettings};
use crate::pose::local_to_model;
use crate::skeleton::Skeleton;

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
/// when the window is (nearly) straight or not an arc (see below).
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
    let r = r2.sqrt();
    // Not an arc at this window's scale: the path turns by more than a quarter circle over the
    // window (a joint stopping and going back), or strays from its circle by more than a
    // twentieth of the chord on average. Such points are kept.
    let length: f64 = pts.windows(2).map(|w| (w[1] - w[0]).length()).sum();
    let residual = pts
        .iter()
        .map(|q| {
            let d = *q - centroid;
            ((d.dot(e1) - cx).hypot(d.dot(e2) - cy) - r).abs()
        })
        .sum::<f64>()
        / m as f64;
    if length / r > std::f64::consts::FRAC_PI_2 || residual > 0.05 * chord {
        return None;
    }
    let center = centroid + e1 * cx + e2 * cy;
    let d = p.as_dvec3() - center;
    let inplane = d - nhat * d.dot(nhat);
    let len = inplane.length();
    (len > 1e-12).then(|| center + inplane * (r / len))
}

/// Pulls each point toward the circle fitted to the `2·half + 1` points around it, by
/// `strength` in `[0, 1]`; the first and last `half` points, straight stretches, and windows
/// that turn by more than a quarter circle or stray from their circle by more than a twentieth
/// of their chord (mean) are kept.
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

/// Mean distance of a path's points to the circle fitted to the `2·half + 1` points around
/// each, over the points where [`onto_arcs`] fits one (0 when it fits none): how far the path
/// strays from local arcs.
pub fn arc_deviation(path: &[Vec3], half: usize) -> f32 {
    let n = path.len();
    let (mut sum, mut count) = (0.0f64, 0usize);
    for i in half..n.saturating_sub(half) {
        if half == 0 {
            break;
        }
        if let Some(q) = onto_fitted_circle(&path[i - half..=i + half], path[i]) {
            sum += (q - path[i].as_dvec3()).length();
            count += 1;
        }
    }
    if count == 0 {
        0.0
    } else {
        (sum / count as f64) as f32
    }
}

/// How [`apply_to_joint`] moved a joint.
#[derive(Clone, Debug, PartialEq)]
pub struct JointArcs {
    /// True when the joint followed by its own translation, false when by two-bone IK.
    pub by_translation: bool,
    /// The joint's model-space path before.
    pub before: Vec<Vec3>,
    /// The path pulled onto arcs ([`onto_arcs`]): where the joint was asked to go.
    pub target: Vec<Vec3>,
    /// The joint's model-space path after.
    pub after: Vec<Vec3>,
}

/// Pulls `joint`'s model-space path in `frames` onto arcs ([`onto_arcs`] with `half` and
/// `strength`) and poses each frame so that the joint follows it. A joint whose local
/// translation the clip animates (a root or hips) moves by that translation and carries the
/// body with it; any other joint is reached by two-bone IK on its parent and grandparent (an
/// arm for a hand, a leg for a foot), its own model-space rotation kept. Only those joints'
/// local transforms change.
pub fn apply_to_joint(
    frames: &mut Frames,
    skeleton: &Skeleton,
    joint: usize,
    half: usize,
    strength: f32,
) -> Result<JointArcs> {
    if joint >= frames.joint_count || frames.joint_count != skeleton.len() {
        return Err(Error::invalid(
            "arcs",
            format!(
                "joint {joint} is out of range, or the frames' {} joints are not the skeleton's {}",
                frames.joint_count,
                skeleton.len()
            ),
        ));
    }
    let n = frames.len();
    let j = frames.joint_count;
    let model = frames.model(skeleton)?;
    let before: Vec<Vec3> = (0..n)
        .map(|k| Vec3::from(model[k * j + joint].translation))
        .collect();
    let target = onto_arcs(&before, half, strength)?;
    // Animated translation: moving by more than a thousandth of its offset (baked clips carry
    // constant translation keys with rounding noise).
    let t0 = frames.pose(0)[joint].translation;
    let by_translation = (0..n)
        .any(|k| (frames.pose(k)[joint].translation - t0).length() > 1e-3 * t0.length().max(1e-6));
    let parent = skeleton.parent(joint);
    let grandparent = parent.and_then(|p| skeleton.parent(p));
    let mut world = vec![Affine3A::IDENTITY; j];
    for k in 0..n {
        let want = target[k];
        let pose = frames.pose_mut(k);
        let m = &model[k * j..(k + 1) * j];
        match (by_translation, parent, grandparent) {
            (true, _, _) | (false, None, _) => {
                let parent_model = parent.map_or(Affine3A::IDENTITY, |p| m[p]);
                pose[joint].translation = parent_model.inverse().transform_point3(want);
            }
            (false, Some(_), None) => {
                return Err(Error::invalid(
                    format!("arcs on '{}'", skeleton.name(joint)),
                    "the clip does not translate it and it has no grandparent for two-bone IK",
                ));
            }
            (false, Some(p), Some(g)) => {
                let job = TwoBoneJob {
                    start: m[g],
                    mid: m[p],
                    end: m[joint],
                    target: Vec3A::from(want),
                    settings: TwoBoneSettings::default(),
                    mid_axis: None,
                };
                let c = two_bone(&job)?;
                let rotation = m[joint].to_scale_rotation_translation().1;
                pose[g].rotation = (pose[g].rotation * c.start).normalize();
                pose[p].rotation = (pose[p].rotation * c.mid).normalize();
                // Keep the joint's own model rotation: its new parent frame, undone.
                local_to_model(skeleton, pose, &mut world)?;
                let parent_rot = world[p].to_scale_rotation_translation().1;
                pose[joint].rotation = (parent_rot.inverse() * rotation).normalize();
            }
        }
    }
    let model = frames.model(skeleton)?;
    let after = (0..n)
        .map(|k| Vec3::from(model[k * j + joint].translation))
        .collect();
    Ok(JointArcs {
        by_translation: by_translation || parent.is_none(),
        before,
        target,
        after,
    })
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

    /// A root (translated) and a two-bone arm: shoulder, elbow, hand, bones of 0.3 and 0.25.
    fn arm() -> Skeleton {
        use crate::math::Transform;
        let joint = |name: &str, parent, t: Vec3| crate::skeleton::JointDef {
            name: name.into(),
            parent,
            rest: Transform::from_translation(t),
        };
        Skeleton::new(vec![
            joint("root", None, Vec3::ZERO),
            joint("shoulder", Some(0), Vec3::new(0.0, 1.0, 0.0)),
            joint("elbow", Some(1), Vec3::new(0.3, 0.0, 0.0)),
            joint("hand", Some(2), Vec3::new(0.25, 0.0, 0.0)),
        ])
        .unwrap()
    }

    fn radial_error(path: &[Vec3], center: Vec3, r: f32, skip: usize) -> f32 {
        let inner = &path[skip..path.len() - skip];
        inner
            .iter()
            .map(|p| ((*p - center).length() - r).abs())
            .sum::<f32>()
            / inner.len() as f32
    }

    #[test]
    fn a_translated_root_and_an_ik_hand_move_onto_their_circles() {
        use glam::Quat;
        let s = arm();
        let (n, half) = (240, 20);
        let mut rng = crate::rng::Rng(11);
        let rest = s.rest_pose().to_vec();
        let mut frames = Frames {
            joint_count: 4,
            frame_time: 1.0 / 60.0,
            start: 0.0,
            poses: Vec::new(),
        };
        let beta0 = 0.6f32;
        for k in 0..n {
            let t = k as f32 / 60.0;
            let mut pose = rest.clone();
            // The root on a circle of radius 2 about the origin, jittered radially by ±5 mm.
            let radius = 2.0 + 0.01 * (rng.next_f32() - 0.5);
            let root_at = Vec3::new(t.cos(), 0.0, t.sin()) * radius;
            pose[0].translation = root_at;
            // The shoulder turns at 1 rad/s, the elbow bends by beta0 ± 0.05 rad.
            pose[1].rotation = Quat::from_rotation_z(t);
            pose[2].rotation = Quat::from_rotation_z(beta0 + 0.1 * (rng.next_f32() - 0.5));
            frames.poses.extend(pose);
        }
        // Closed form: the hand's distance from the shoulder is |0.3 + 0.25 e^{iβ}| (law of
        // cosines), so with β = beta0 it runs on that circle about the shoulder.
        let r_hand = (0.3f32 * 0.3 + 0.25 * 0.25 + 2.0 * 0.3 * 0.25 * beta0.cos()).sqrt();
        let lengths = |f: &Frames| {
            let m = f.model(&s).unwrap();
            (0..f.len())
                .map(|k| {
                    let p = |j: usize| Vec3::from(m[k * 4 + j].translation);
                    ((p(2) - p(1)).length(), (p(3) - p(2)).length(), m[k * 4 + 3])
                })
                .collect::<Vec<_>>()
        };
        let original = lengths(&frames);

        // The arm alone (the root held at the origin), so the hand's model path is its circle.
        let mut hand = frames.clone();
        for k in 0..n {
            hand.pose_mut(k)[0].translation = Vec3::ZERO;
        }
        let moved = apply_to_joint(&mut hand, &s, 3, half, 1.0).unwrap();
        assert!(!moved.by_translation);
        let m = hand.model(&s).unwrap();
        let rel = |path: &[Vec3], model: &[Affine3A]| -> Vec<Vec3> {
            path.iter()
                .enumerate()
                .map(|(k, p)| *p - Vec3::from(model[k * 4 + 1].translation))
                .collect()
        };
        let (before, after) = (rel(&moved.before, &m), rel(&moved.after, &m));
        let (eb, ea) = (
            radial_error(&before, Vec3::ZERO, r_hand, half),
            radial_error(&after, Vec3::ZERO, r_hand, half),
        );
        let et = radial_error(&rel(&moved.target, &m), Vec3::ZERO, r_hand, half);
        eprintln!("hand: radial error {eb:.5} -> {ea:.5} (target {et:.5}, radius {r_hand:.4})");
        assert!(ea < 0.5 * eb, "{eb} -> {ea}");
        // Reached (the targets are within reach), bones and the hand's rotation kept.
        for ((a, b), (o, l)) in moved
            .after
            .iter()
            .zip(&moved.target)
            .zip(original.iter().zip(lengths(&hand)))
        {
            assert!(a.distance(*b) < 1e-4, "{a} vs {b}");
            assert!((o.0 - l.0).abs() < 1e-5 && (o.1 - l.1).abs() < 1e-5);
            let (ro, rl) = (
                o.2.to_scale_rotation_translation().1,
                l.2.to_scale_rotation_translation().1,
            );
            assert!(ro.angle_between(rl) < 2e-3, "{}", ro.angle_between(rl));
        }
        let mut root = frames.clone();
        let moved = apply_to_joint(&mut root, &s, 0, half, 1.0).unwrap();
        assert!(moved.by_translation);
        let (eb, ea) = (
            radial_error(&moved.before, Vec3::ZERO, 2.0, half),
            radial_error(&moved.after, Vec3::ZERO, 2.0, half),
        );
        eprintln!("root: radial error {eb:.5} -> {ea:.5} (radius 2)");
        assert!(arc_deviation(&moved.after, half) < 0.5 * arc_deviation(&moved.before, half));
        assert!(ea < 0.5 * eb, "{eb} -> {ea}");
        // Closed form: the mean curvature of a circle is 1 / radius (2%) once on it.
        let k = curvature(&moved.after, 1.0 / 60.0);
        let mean_k = k[half..n - half].iter().sum::<f32>() / (n - 2 * half) as f32;
        let k0 = curvature(&moved.before, 1.0 / 60.0)[half..n - half]
            .iter()
            .sum::<f32>()
            / (n - 2 * half) as f32;
        eprintln!("root: mean curvature {k0:.3} -> {mean_k:.4} (1/R = 0.5)");
        assert!(
            (mean_k * 2.0 - 1.0).abs() < 0.02,
            "mean curvature {mean_k} vs 0.5"
        );
        for k in 0..n {
            assert!(moved.after[k].distance(moved.target[k]) < 1e-5);
            assert_eq!(root.pose(k)[1..], frames.pose(k)[1..]);
        }

        // On an exact circle the operator changes nothing.
        let clean: Vec<Vec3> = (0..n)
            .map(|k| {
                let t = k as f32 / 60.0;
                Vec3::new(2.0 * t.cos(), 0.0, 2.0 * t.sin())
            })
            .collect();
        let same = onto_arcs(&clean, half, 1.0).unwrap();
        assert!(clean.iter().zip(&same).all(|(a, b)| a.distance(*b) < 1e-5));
        // A path that stops and goes back is kept where it turns.
        let back: Vec<Vec3> = (0..60)
            .map(|k| Vec3::new((k as f32 / 60.0 * 6.0).sin(), 0.0, 0.0))
            .collect();
        let kept = onto_arcs(&back, half, 1.0).unwrap();
        assert!(back.iter().zip(&kept).all(|(a, b)| a.distance(*b) < 1e-5));
        assert!(apply_to_joint(&mut root, &s, 9, half, 1.0).is_err());
    }
}
