//! IK solvers against independent checks: targets made by forward kinematics of random joint
//! angles (so they are reachable), positions re-measured with `pose::local_to_model`, limits
//! checked joint by joint, two-bone against the law-of-cosines closed form.

use glam::{Affine3A, EulerRot, Quat, Vec3};
use rigkit::ik::{self, Chain, Limit, Settings, Solver, Target};
use rigkit::pose::local_to_model;
use rigkit::rng::Rng;
use rigkit::{JointDef, Skeleton, Transform};

/// A straight chain along +Y: `joints` moving joints then a tip, bones of `bone` metres.
fn straight_chain(joints: usize, bone: f32) -> Skeleton {
    rigkit::ik::reference::straight_chain(joints, bone)
        .unwrap()
        .0
}

struct Rig {
    skeleton: Skeleton,
    chain: Chain,
}

/// 8 hinges (axes alternating z, x, each ±100°) and a tip: 2 m.
fn hinge_rig() -> Rig {
    let skeleton = straight_chain(8, 0.25);
    let mut chain = Chain::between(&skeleton, "j0", "tip").unwrap();
    for i in 0..8 {
        let axis = if i % 2 == 0 { Vec3::Z } else { Vec3::X };
        chain
            .set_limit(i, Some(Limit::hinge(axis, -1.745, 1.745).unwrap()))
            .unwrap();
    }
    Rig { skeleton, chain }
}

/// 10 ball joints (swing cone 70° about the bone, twist ±60°) and a tip: 2 m.
fn ball_rig(limited: bool) -> Rig {
    let skeleton = straight_chain(10, 0.2);
    let mut chain = Chain::between(&skeleton, "j0", "tip").unwrap();
    if limited {
        for i in 0..10 {
            chain
                .set_limit(
                    i,
                    Some(Limit::swing_twist(Vec3::Y, 1.22, -1.05, 1.05).unwrap()),
                )
                .unwrap();
        }
    }
    Rig { skeleton, chain }
}

/// A random pose inside the chain's limits.
fn random_pose(rig: &Rig, rng: &mut Rng) -> Vec<Transform> {
    let mut pose = rig.skeleton.rest_pose().to_vec();
    for (i, l) in rig.chain.limits().iter().enumerate() {
        let q = match l {
            Some(Limit::Hinge { axis, min, max }) => {
                Quat::from_axis_angle(*axis, rng.range(*min, *max))
            }
            Some(Limit::SwingTwist {
                twist_axis,
                swing,
                twist_min,
                twist_max,
            }) => {
                let a = rng.range(0.0, std::f32::consts::TAU);
                let axis =
                    Quat::from_axis_angle(*twist_axis, a) * twist_axis.any_orthonormal_vector();
                Quat::from_axis_angle(axis, rng.range(0.0, *swing))
                    * Quat::from_axis_angle(*twist_axis, rng.range(*twist_min, *twist_max))
            }
            _ => Quat::from_euler(
                EulerRot::XYZ,
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
            ),
        };
        pose[rig.chain.joints()[i]].rotation = q;
    }
    pose
}

fn model_positions(s: &Skeleton, pose: &[Transform]) -> Vec<Vec3> {
    let mut m = vec![Affine3A::IDENTITY; s.len()];
    local_to_model(s, pose, &mut m).unwrap();
    m.iter().map(|a| Vec3::from(a.translation)).collect()
}

/// Model-space joint positions in f64 from a (f32) local pose, quaternions taken as they are
/// (one off unit length scales its bones): measures a solved pose without adding f32
/// forward-kinematics rounding to what is being measured.
fn model_positions64(s: &Skeleton, pose: &[Transform]) -> Vec<glam::DVec3> {
    let mut m: Vec<glam::DAffine3> = Vec::with_capacity(s.len());
    for (j, t) in pose.iter().enumerate() {
        let local = glam::DAffine3::from_scale_rotation_translation(
            t.scale.as_dvec3(),
            t.rotation.as_dquat(),
            t.translation.as_dvec3(),
        );
        m.push(s.parent(j).map_or(local, |p| m[p] * local));
    }
    m.iter().map(|a| a.translation).collect()
}

fn targets(rig: &Rig, seed: u64) -> Vec<Vec3> {
    let mut rng = Rng(seed);
    let tip = rig.skeleton.find("tip").unwrap();
    (0..100)
        .map(|_| model_positions(&rig.skeleton, &random_pose(rig, &mut rng))[tip])
        .collect()
}

/// Solves every target from the rest pose; returns how many reached 1 mm, checking each result.
fn reached(rig: &mut Rig, solver: Solver, targets: &[Vec3], max_iterations: u32) -> usize {
    let settings = Settings {
        max_iterations,
        ..Settings::default()
    };
    let tip = rig.skeleton.find("tip").unwrap();
    let mut ok = 0;
    for &t in targets {
        let mut pose = rig.skeleton.rest_pose().to_vec();
        let r = ik::solve(
            &mut rig.chain,
            &rig.skeleton,
            &mut pose,
            &Target::position(t),
            solver,
            &settings,
        )
        .unwrap();
        let end = model_positions(&rig.skeleton, &pose)[tip];
        let error = (end - t).length();
        assert!(
            error.is_finite() && (error - r.error).abs() < 1e-4,
            "{solver:?}: reported {} measured {error}",
            r.error
        );
        assert!(!r.unreachable);
        for (i, l) in rig.chain.limits().iter().enumerate() {
            if let Some(l) = l {
                let v = l.violation(pose[rig.chain.joints()[i]].rotation);
                assert!(
                    v < 1e-4,
                    "{solver:?}: joint {i} violates its limit by {v} rad"
                );
            }
        }
        if error <= 1e-3 {
            assert!(r.reached && r.iterations <= max_iterations);
            ok += 1;
        }
    }
    ok
}

fn check_rates(rig: &mut Rig, seed: u64, label: &str) {
    let t = targets(rig, seed);
    for (solver, iterations, need) in [
        (Solver::Fabrik, 100, 100),
        (Solver::PseudoInverse, 100, 100),
        (Solver::Dls, 100, 100),
        (Solver::Sdls, 100, 100),
        (Solver::Ccd, 200, 95),
        (Solver::JacobianTranspose, 200, 95),
    ] {
        let n = reached(rig, solver, &t, iterations);
        println!(
            "{label}: {} reached 1 mm on {n}/100 targets within {iterations} iterations",
            solver.name()
        );
        assert!(
            n >= need,
            "{label}: {} reached {n}/100, needs {need}",
            solver.name()
        );
    }
}

#[test]
fn hinge_chain_reaches_random_reachable_targets() {
    check_rates(&mut hinge_rig(), 1, "8-joint hinge chain");
}

#[test]
fn ball_chain_reaches_random_reachable_targets() {
    check_rates(&mut ball_rig(true), 2, "10-joint ball chain");
}

/// A leg under a rotated, translated parent: base → hip → knee → ankle.
fn leg() -> (Skeleton, Chain) {
    let j = |name: &str, parent: Option<usize>, t: Vec3, r: Quat| JointDef {
        name: name.into(),
        parent,
        rest: Transform::from_translation_rotation(t, r),
    };
    let s = Skeleton::new(vec![
        j(
            "base",
            None,
            Vec3::new(0.3, 1.0, -0.2),
            Quat::from_euler(EulerRot::XYZ, 0.3, -0.7, 0.2),
        ),
        j(
            "hip",
            Some(0),
            Vec3::new(0.1, 0.0, 0.0),
            Quat::from_rotation_z(0.1),
        ),
        j(
            "knee",
            Some(1),
            Vec3::new(0.0, -0.45, 0.02),
            Quat::from_rotation_x(0.2),
        ),
        j("ankle", Some(2), Vec3::new(0.0, -0.4, 0.0), Quat::IDENTITY),
    ])
    .unwrap();
    let chain = Chain::between(&s, "hip", "ankle").unwrap();
    (s, chain)
}

/// A random reachable target for a two-bone chain from `hip` with bones `a` and `b` (2 cm inside
/// both limits), and a random pole near the hip.
fn target_and_pole(rng: &mut Rng, hip: Vec3, a: f64, b: f64) -> (Vec3, Vec3) {
    let dir = Vec3::new(
        rng.range(-1.0, 1.0),
        rng.range(-1.0, 1.0),
        rng.range(-1.0, 1.0),
    )
    .normalize();
    let d = rng.range(((a - b).abs() + 0.02) as f32, (a + b - 0.02) as f32);
    let pole = hip
        + Vec3::new(
            rng.range(-2.0, 2.0),
            rng.range(-2.0, 2.0),
            rng.range(-2.0, 2.0),
        );
    (hip + dir * d, pole)
}

/// Largest distance of the solved knee `m[2]` and end `m[3]` from the closed form: the knee at
/// angle α (law of cosines) from the hip-target line, in the half-plane of the pole.
fn closed_form_error(
    m: &[glam::DVec3],
    p0: glam::DVec3,
    a: f64,
    b: f64,
    t: Vec3,
    pole: Vec3,
) -> f64 {
    let (t, pole) = (t.as_dvec3(), pole.as_dvec3());
    let dd = (t - p0).length();
    let u = (t - p0) / dd;
    let v = ((pole - p0) - u * (pole - p0).dot(u)).normalize();
    let alpha = ((a * a + dd * dd - b * b) / (2.0 * a * dd)).acos();
    let knee = p0 + a * (alpha.cos() * u + alpha.sin() * v);
    (m[2] - knee).length().max((m[3] - t).length())
}

#[test]
fn two_bone_matches_the_law_of_cosines() {
    let (s, mut chain) = leg();
    let rest = model_positions(&s, s.rest_pose());
    let rest64 = model_positions64(&s, s.rest_pose());
    let (p0, a, b) = (
        rest64[1],
        (rest64[2] - rest64[1]).length(),
        (rest64[3] - rest64[2]).length(),
    );
    let mut rng = Rng(3);
    let mut worst: f64 = 0.0;
    for n in 0..400 {
        // The second half with the knee as a hinge about x, perpendicular to both bones: the
        // hinge path must give the same answer.
        if n == 200 {
            println!("two-bone: worst over the first 200 (no hinge): {worst:.2e} m");
            chain
                .set_limit(
                    1,
                    Some(
                        Limit::hinge(Vec3::X, -std::f32::consts::PI, std::f32::consts::PI).unwrap(),
                    ),
                )
                .unwrap();
        }
        let (t, pole) = target_and_pole(&mut rng, rest[1], a, b);
        let settings = Settings {
            two_bone: ik::TwoBoneSettings {
                pole: Some(pole),
                ..Default::default()
            },
            ..Settings::default()
        };
        let mut pose = s.rest_pose().to_vec();
        ik::solve(
            &mut chain,
            &s,
            &mut pose,
            &Target::position(t),
            Solver::TwoBone,
            &settings,
        )
        .unwrap();
        let m = model_positions64(&s, &pose);
        worst = worst.max(closed_form_error(&m, p0, a, b, t, pole));
    }
    println!("two-bone: worst distance to the closed form over 400 targets: {worst:.2e} m");
    assert!(worst < 1e-6, "{worst}");
}

/// The model-matrix job (what ozz's IKTwoBoneJob takes) against the same closed form: its two
/// corrections, post-multiplied onto the hip's and knee's local rotations, put the knee and the
/// end where the law of cosines does; the second half bends about the knee's own x axis.
#[test]
fn two_bone_job_matches_the_law_of_cosines() {
    let (s, _) = leg();
    let rest = model_positions(&s, s.rest_pose());
    let rest64 = model_positions64(&s, s.rest_pose());
    let (p0, a, b) = (
        rest64[1],
        (rest64[2] - rest64[1]).length(),
        (rest64[3] - rest64[2]).length(),
    );
    let mut model = vec![Affine3A::IDENTITY; s.len()];
    local_to_model(&s, s.rest_pose(), &mut model).unwrap();
    let mut rng = Rng(4);
    let mut worst: f64 = 0.0;
    for n in 0..400 {
        let (t, pole) = target_and_pole(&mut rng, rest[1], a, b);
        let job = ik::TwoBoneJob {
            start: model[1],
            mid: model[2],
            end: model[3],
            target: t.into(),
            settings: ik::TwoBoneSettings {
                pole: Some(pole),
                ..Default::default()
            },
            mid_axis: (n >= 200).then_some(glam::Vec3A::X),
        };
        let c = ik::two_bone(&job).unwrap();
        assert!(c.reached);
        let mut pose = s.rest_pose().to_vec();
        pose[1].rotation *= c.start;
        pose[2].rotation *= c.mid;
        let m = model_positions64(&s, &pose);
        worst = worst.max(closed_form_error(&m, p0, a, b, t, pole));
    }
    println!("two-bone job: worst distance to the closed form over 400 targets: {worst:.2e} m");
    assert!(worst < 1e-6, "{worst}");
    // Bad input is an error, not a NaN.
    let bad = ik::TwoBoneJob {
        start: model[1],
        mid: model[1],
        end: model[3],
        target: glam::Vec3A::ONE,
        settings: ik::TwoBoneSettings::default(),
        mid_axis: None,
    };
    assert!(ik::two_bone(&bad).is_err());
    let nan = ik::TwoBoneJob {
        target: glam::Vec3A::NAN,
        mid: model[2],
        ..bad
    };
    assert!(ik::two_bone(&nan).is_err());
}

#[test]
fn two_bone_soft_reach_and_weight() {
    let (s, mut chain) = leg();
    let rest = model_positions(&s, s.rest_pose());
    let (a, b) = ((rest[2] - rest[1]).length(), (rest[3] - rest[2]).length());
    let far = rest[1] + Vec3::new(0.2, -1.0, 0.1).normalize() * (a + b);
    let soft = Settings {
        two_bone: ik::TwoBoneSettings {
            soft_start: 0.9,
            ..Default::default()
        },
        ..Settings::default()
    };
    let mut pose = s.rest_pose().to_vec();
    ik::solve(
        &mut chain,
        &s,
        &mut pose,
        &Target::position(far),
        Solver::TwoBone,
        &soft,
    )
    .unwrap();
    let reached = (model_positions(&s, &pose)[3] - rest[1]).length();
    // Soft IK (Nicholas): with soft start s = 0.9 L, a target at L is reached at s + 0.1 L (1 - e⁻¹).
    let l = a + b;
    let expect = 0.9 * l + 0.1 * l * (1.0 - (-1.0f32).exp());
    assert!((reached - expect).abs() < 1e-5, "{reached} vs {expect}");

    let t = rest[1] + Vec3::new(0.3, -0.5, 0.2);
    let full = {
        let mut p = s.rest_pose().to_vec();
        ik::solve(
            &mut chain,
            &s,
            &mut p,
            &Target::position(t),
            Solver::TwoBone,
            &Settings::default(),
        )
        .unwrap();
        p
    };
    for w in [0.0, 0.5] {
        let mut p = s.rest_pose().to_vec();
        let set = Settings {
            two_bone: ik::TwoBoneSettings {
                weight: w,
                ..Default::default()
            },
            ..Settings::default()
        };
        ik::solve(
            &mut chain,
            &s,
            &mut p,
            &Target::position(t),
            Solver::TwoBone,
            &set,
        )
        .unwrap();
        for j in 1..3 {
            let expect = s.rest_pose()[j].rotation.slerp(full[j].rotation, w);
            assert!(
                p[j].rotation.dot(expect).abs() > 1.0 - 1e-6,
                "weight {w} joint {j}"
            );
        }
    }
}

/// Angle of a rotation, by atan2 (acos of a quaternion's w cannot resolve below 1e-3 rad in f32).
fn rotation_angle(q: Quat) -> f32 {
    2.0 * glam::Vec3::new(q.x, q.y, q.z).length().atan2(q.w.abs())
}

/// Every bone's direction against the root-to-target direction.
fn worst_alignment(s: &Skeleton, chain: &Chain, pose: &[Transform], t: Vec3) -> f32 {
    let m = model_positions(s, pose);
    let j = chain.joints();
    let dir = (t - m[j[0]]).normalize();
    j.windows(2)
        .map(|w| {
            // atan2 rather than acos: acos of a dot product cannot resolve angles below 5e-4 in f32.
            let b = (m[w[1]] - m[w[0]]).normalize();
            b.cross(dir).length().atan2(b.dot(dir))
        })
        .fold(0.0, f32::max)
}

#[test]
fn unreachable_targets_stretch_the_chain_straight_and_stop() {
    let mut rng = Rng(4);
    let mut ball = ball_rig(false);
    let mut hinge = hinge_rig();
    for solver in Solver::ALL.into_iter().filter(|&s| s != Solver::TwoBone) {
        for _ in 0..10 {
            let d3 = Vec3::new(
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
            )
            .normalize();
            let phi = rng.range(-1.5, 1.5);
            let d2 = Quat::from_rotation_z(phi) * Vec3::Y;
            for (rig, t) in [(&mut ball, d3 * 6.0), (&mut hinge, d2 * 6.0)] {
                let mut pose = rig.skeleton.rest_pose().to_vec();
                let target = Target::position(t);
                let r = ik::solve(
                    &mut rig.chain,
                    &rig.skeleton,
                    &mut pose,
                    &target,
                    solver,
                    &Settings::default(),
                )
                .unwrap();
                assert!(
                    r.unreachable && r.error.is_finite() && (r.error - 4.0).abs() < 1e-4,
                    "{solver:?} {r:?}"
                );
                let a = worst_alignment(&rig.skeleton, &rig.chain, &pose, t);
                assert!(
                    a < 1e-4,
                    "{solver:?}: a bone is {a} rad off the target direction"
                );
                // Solving again from the result changes nothing: the chain has stopped.
                let again = pose.clone();
                let mut p2 = pose.clone();
                ik::solve(
                    &mut rig.chain,
                    &rig.skeleton,
                    &mut p2,
                    &target,
                    solver,
                    &Settings::default(),
                )
                .unwrap();
                let moved = p2
                    .iter()
                    .zip(&again)
                    .map(|(x, y)| rotation_angle(x.rotation.conjugate() * y.rotation))
                    .fold(0.0, f32::max);
                assert!(
                    moved < 1e-4,
                    "{solver:?}: a second solve moved a joint by {moved} rad"
                );
            }
        }
    }
    let (s, mut chain) = leg();
    let mut pose = s.rest_pose().to_vec();
    let t = Vec3::new(3.0, -2.0, 1.0);
    ik::solve(
        &mut chain,
        &s,
        &mut pose,
        &Target::position(t),
        Solver::TwoBone,
        &Settings::default(),
    )
    .unwrap();
    let a = worst_alignment(&s, &chain, &pose, t);
    assert!(
        a < 1e-4,
        "two-bone: a bone is {a} rad off the target direction"
    );
}

#[test]
fn position_and_orientation_targets_are_reached() {
    let mut rig = ball_rig(false);
    let mut rng = Rng(5);
    let tip = rig.skeleton.find("tip").unwrap();
    for solver in [
        Solver::Ccd,
        Solver::Fabrik,
        Solver::PseudoInverse,
        Solver::Dls,
        Solver::Sdls,
        Solver::JacobianTranspose,
    ] {
        let mut ok = 0;
        for _ in 0..20 {
            let goal = random_pose(&rig, &mut rng);
            let mut m = vec![Affine3A::IDENTITY; rig.skeleton.len()];
            local_to_model(&rig.skeleton, &goal, &mut m).unwrap();
            let (_, q, p) = m[tip].to_scale_rotation_translation();
            let mut pose = rig.skeleton.rest_pose().to_vec();
            let settings = Settings {
                max_iterations: 200,
                ..Settings::default()
            };
            let r = ik::solve(
                &mut rig.chain,
                &rig.skeleton,
                &mut pose,
                &Target::pose(p, q),
                solver,
                &settings,
            )
            .unwrap();
            local_to_model(&rig.skeleton, &pose, &mut m).unwrap();
            let (_, q2, p2) = m[tip].to_scale_rotation_translation();
            if (p2 - p).length() <= 1e-3 && rotation_angle(q2.conjugate() * q) <= 1.01e-3 {
                ok += 1;
            } else {
                assert!(!r.reached, "{solver:?} reported reached but is off");
            }
        }
        println!("position + orientation, {}: {ok}/20", solver.name());
        assert!(ok >= 19, "{solver:?} reached {ok}/20 pose targets");
    }
}

#[test]
fn aim_points_the_axis_with_up_and_twist() {
    let (s, _) = leg();
    let knee = 2;
    let mut rng = Rng(6);
    for _ in 0..50 {
        let t = Vec3::new(
            rng.range(-3.0, 3.0),
            rng.range(-3.0, 3.0),
            rng.range(-3.0, 3.0),
        );
        let twist = rng.range(-1.0, 1.0);
        let set = ik::AimSettings {
            forward: Vec3::new(0.0, -1.0, 0.0),
            local_up: Vec3::Z,
            twist,
            ..Default::default()
        };
        let mut pose = s.rest_pose().to_vec();
        let err = ik::aim(&s, &mut pose, knee, t, &set, None).unwrap();
        let mut m = vec![Affine3A::IDENTITY; s.len()];
        local_to_model(&s, &pose, &mut m).unwrap();
        let d = (t - Vec3::from(m[knee].translation)).normalize();
        let fwd = Vec3::from(m[knee].matrix3 * glam::Vec3A::NEG_Y).normalize();
        assert!(fwd.angle_between(d) < 1e-3 && err < 1e-3, "{fwd} vs {d}");
        // Up axis: in the plane of d and model up, rotated by `twist` about d.
        let up = Vec3::from(m[knee].matrix3 * glam::Vec3A::Z).normalize();
        let up0 = (Vec3::Y - d * Vec3::Y.dot(d)).normalize();
        let angle = d.dot(up0.cross(up)).atan2(up0.dot(up));
        assert!((angle - twist).abs() < 1e-3, "twist {angle} vs {twist}");
    }
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let (s, mut chain) = leg();
    let mut pose = s.rest_pose().to_vec();
    let nan = Target::position(Vec3::NAN);
    assert!(ik::solve(
        &mut chain,
        &s,
        &mut pose,
        &nan,
        Solver::Ccd,
        &Settings::default()
    )
    .is_err());
    assert!(ik::solve(
        &mut chain,
        &s,
        &mut pose[..2],
        &Target::position(Vec3::ONE),
        Solver::Ccd,
        &Settings::default()
    )
    .is_err());
    let mut long = Chain::between(&s, "base", "ankle").unwrap();
    let two = ik::solve(
        &mut long,
        &s,
        &mut pose,
        &Target::position(Vec3::ONE),
        Solver::TwoBone,
        &Settings::default(),
    );
    assert!(two.unwrap_err().to_string().contains("3 joints"));
    assert!(Chain::between(&s, "ankle", "hip").is_err());
    // A chain used with a smaller skeleton than the one it was built for.
    let small = Skeleton::new(vec![JointDef {
        name: "a".into(),
        parent: None,
        rest: Transform::IDENTITY,
    }])
    .unwrap();
    let mut p1 = small.rest_pose().to_vec();
    assert!(ik::solve(
        &mut chain,
        &small,
        &mut p1,
        &Target::position(Vec3::ONE),
        Solver::Ccd,
        &Settings::default()
    )
    .is_err());
    assert!(Chain::between(&s, "hip", "nope").is_err());
    assert!("simplex".parse::<Solver>().is_err());
}

#[test]
fn fabrik_sub_bases_reach_two_end_effectors() {
    // A spine of 3 bones splitting into two arms of 4 bones; targets from FK of random poses.
    let mut defs = vec![JointDef {
        name: "root".into(),
        parent: None,
        rest: Transform::IDENTITY,
    }];
    for i in 1..=3 {
        defs.push(JointDef {
            name: format!("spine{i}"),
            parent: Some(i - 1),
            rest: Transform::from_translation(Vec3::Y * 0.2),
        });
    }
    for (side, x) in [("l", 1.0f32), ("r", -1.0)] {
        let mut parent = 3;
        for i in 1..=4 {
            let offset = if i == 1 {
                Vec3::new(0.15 * x, 0.05, 0.0)
            } else {
                Vec3::X * (0.2 * x)
            };
            defs.push(JointDef {
                name: format!("{side}{i}"),
                parent: Some(parent),
                rest: Transform::from_translation(offset),
            });
            parent = defs.len() - 1;
        }
    }
    let s = Skeleton::new(defs).unwrap();
    let ends = [s.find("l4").unwrap(), s.find("r4").unwrap()];
    let mut tree = ik::Tree::new(&s, 0, &ends).unwrap();
    assert_eq!(tree.joints().len(), s.len());
    let mut rng = Rng(7);
    let mut ok = 0;
    for _ in 0..50 {
        let mut goal = s.rest_pose().to_vec();
        for t in goal.iter_mut().skip(1) {
            t.rotation = Quat::from_euler(
                EulerRot::XYZ,
                rng.range(-0.6, 0.6),
                rng.range(-0.6, 0.6),
                rng.range(-0.6, 0.6),
            );
        }
        let m = model_positions(&s, &goal);
        let targets = [m[ends[0]], m[ends[1]]];
        let mut pose = s.rest_pose().to_vec();
        let r = tree
            .solve(&s, &mut pose, &targets, &Settings::default())
            .unwrap();
        let got = model_positions(&s, &pose);
        let err = ends
            .iter()
            .zip(&targets)
            .map(|(&e, t)| (got[e] - *t).length())
            .fold(0.0, f32::max);
        assert!(
            (err - r.max_error).abs() < 1e-4,
            "reported {} measured {err}",
            r.max_error
        );
        ok += (err <= 1e-3) as usize;
    }
    println!("FABRIK with sub-bases, two arms: both ends within 1 mm on {ok}/50 targets");
    assert!(ok >= 48, "{ok}/50");
}
