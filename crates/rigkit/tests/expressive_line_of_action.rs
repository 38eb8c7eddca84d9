//! Line-of-action posing on three characters (CesiumMan, KayKit_Knight, the procedural
//! humanoid): 22 curves (C, S, reversed C, straight; front and side views; spine, limb and
//! head-to-foot lines through the hips). The projected line follows the placed curve within 2%
//! of the character's height in every case, no joint limit is violated, bone lengths and every
//! joint outside the line are kept.

mod common;

use glam::{Affine3A, Vec2, Vec3};
use rigkit::expressive::line_of_action::{Curve, LineOfAction, View};
use rigkit::pose::local_to_model;
use rigkit::Skeleton;

#[derive(Clone, Copy, Debug)]
enum Shape {
    C,
    ReversedC,
    S,
    Straight,
}

/// A curve over the chain's projection: from the root's projection, along the chain's
/// direction, bulging sideways by the shape.
fn draw(shape: Shape, start: Vec2, end: Vec2) -> Curve {
    let dir = end - start;
    let perp = Vec2::new(-dir.y, dir.x);
    let (dir, perp) = match shape {
        Shape::Straight => {
            let (s, c) = 0.35f32.sin_cos();
            (
                Vec2::new(c * dir.x - s * dir.y, s * dir.x + c * dir.y),
                perp,
            )
        }
        _ => (dir, perp),
    };
    let pts: Vec<Vec2> = (0..=48)
        .map(|i| {
            let a = i as f32 / 48.0;
            let bulge = match shape {
                Shape::C => 0.25 * (std::f32::consts::PI * a).sin(),
                Shape::ReversedC => -0.25 * (std::f32::consts::PI * a).sin(),
                Shape::S => 0.18 * (2.0 * std::f32::consts::PI * a).sin(),
                Shape::Straight => 0.0,
            };
            start + dir * a + perp * bulge
        })
        .collect();
    Curve::new(&pts).unwrap()
}

fn height(s: &Skeleton) -> f32 {
    let mut m = vec![Affine3A::IDENTITY; s.len()];
    local_to_model(s, s.rest_pose(), &mut m).unwrap();
    let (lo, hi) = m
        .iter()
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), x| {
            (a.min(x.translation.y), b.max(x.translation.y))
        });
    hi - lo
}

fn run_character(
    name: &str,
    s: &Skeleton,
    cases: &[(&str, &str, View, Shape)],
    improved: &mut Vec<f32>,
) -> usize {
    let h = height(s);
    let mut m = vec![Affine3A::IDENTITY; s.len()];
    for &(root, end, view, shape) in cases {
        let mut solver = LineOfAction::with_cone_limits(
            s,
            s.find(root).unwrap(),
            s.find(end).unwrap(),
            1.75,
            0.5,
        )
        .unwrap();
        let mut pose = s.rest_pose().to_vec();
        local_to_model(s, &pose, &mut m).unwrap();
        let j = solver.joints().to_vec();
        let p = |k: usize| view.project(Vec3::from(m[j[k]].translation));
        let curve = draw(shape, p(0), p(j.len() - 1));
        let before = pose.clone();
        let mut lengths = Vec::new();
        for w in j.windows(2) {
            lengths.push((m[w[1]].translation - m[w[0]].translation).length());
        }
        let start = std::time::Instant::now();
        let fit = solver.solve(s, &mut pose, &curve, view).unwrap();
        let us = start.elapsed().as_secs_f64() * 1e6;
        local_to_model(s, &pose, &mut m).unwrap();
        let violation = solver.worst_violation(&pose);
        eprintln!(
            "{name:10} {root}..{end} {view:?} {shape:?}: joints {:.2}% of height from the curve, bones {:.2}%, target error {:.3}%, worst limit violation {violation:.1e} rad, {us:.0} us",
            100.0 * fit.mean_curve_distance / h,
            100.0 * fit.mean_line_distance / h,
            100.0 * fit.mean_target_error / h
        );
        assert!(
            fit.mean_curve_distance <= 0.02 * h,
            "{name} {root}..{end} {view:?} {shape:?}: {fit:?}"
        );
        // Along the bones too: every line, the S-curves over the whole body included (they
        // take the head-to-foot line through the hips, whose long spine and leg carry an S).
        assert!(
            fit.mean_line_distance <= 0.02 * h,
            "{name} {root}..{end} {view:?} {shape:?}: {fit:?}"
        );
        let mut joints_on_curve = solver.clone();
        joints_on_curve.whole_line = false;
        let mut p2 = before.clone();
        let old = joints_on_curve.solve(s, &mut p2, &curve, view).unwrap();
        assert!(
            fit.mean_line_distance <= old.mean_line_distance + 1e-3 * h,
            "the whole-line fit is worse than joints on the curve: {fit:?} vs {old:?}"
        );
        // The measure, taken again here from the posed joints: 8 points along every bone of the
        // line (for a line through the hips the pelvis too) against the curve the solver placed,
        // which must be the drawn curve moved and scaled as one piece (no part shifted).
        let placed = solver.placed_curve(s, &pose, &curve, view).unwrap();
        let k = placed.length() / curve.length();
        for (a, b) in placed.points().iter().zip(curve.points()) {
            let want = placed.points()[0] + (*b - curve.points()[0]) * k;
            assert!(
                (*a - want).length() <= 1e-5 * h,
                "placed curve is not the drawn one"
            );
        }
        let uv: Vec<Vec2> = j
            .iter()
            .map(|&q| view.project(Vec3::from(m[q].translation)))
            .collect();
        let mut along = 0.0;
        for w in uv.windows(2) {
            for t in 0..8 {
                along += placed.distance(w[0].lerp(w[1], (t as f32 + 0.5) / 8.0));
            }
        }
        along /= (8 * (uv.len() - 1)) as f32;
        assert!(
            (along - fit.mean_line_distance).abs() <= 1e-5 * h,
            "{name} {root}..{end}: measured {along} here, {} by the solver",
            fit.mean_line_distance
        );
        if solver.is_two_branch() {
            // The hips' rotation chosen with both branches is no worse than the one that aims
            // the spine alone (the leg then starting wherever that puts the thigh).
            let mut sequential = solver.clone();
            sequential.search_hips = false;
            let mut p3 = before.clone();
            let seq = sequential.solve(s, &mut p3, &curve, view).unwrap();
            eprintln!(
                "{name:10} {root}..{end} {view:?} {shape:?}: hips searched {:.2}% of height along the bones, aimed at the spine only {:.2}%",
                100.0 * fit.mean_line_distance / h,
                100.0 * seq.mean_line_distance / h
            );
            assert!(fit.mean_line_distance <= seq.mean_line_distance);
            improved.push(seq.mean_line_distance - fit.mean_line_distance);
        }
        assert!(violation < 1e-4, "limit violated by {violation}");
        for (w, l) in solver.joints().windows(2).zip(&lengths) {
            let now = (m[w[1]].translation - m[w[0]].translation).length();
            assert!(
                (now - l).abs() <= 1e-4 * l.max(1e-3),
                "bone length {l} -> {now}"
            );
        }
        let posed: Vec<usize> = solver.posed_joints().collect();
        for (k, (a, b)) in before.iter().zip(&pose).enumerate() {
            if !posed.contains(&k) {
                assert_eq!(a, b, "joint {} outside the chain changed", s.name(k));
            }
        }
    }
    cases.len()
}

#[test]
fn twenty_one_curves_on_three_characters() {
    use Shape::*;
    use View::*;
    let body = rigkit::procedural::humanoid(Default::default()).unwrap();
    let mut improved = Vec::new();
    let mut total = run_character(
        "humanoid",
        &body.skeleton,
        &[
            ("hips", "head", Front, C),
            ("hips", "head", Front, S),
            ("hips", "head", Side, ReversedC),
            ("hips", "head", Front, Straight),
            ("upper_arm.l", "hand.l", Front, C),
            ("head", "toe.r", Side, S),
            ("head", "foot.l", Front, S),
            ("thigh.r", "toe.r", Side, ReversedC),
        ],
        &mut improved,
    );
    let (Some(cesium), Some(knight)) = (
        common::data_file("gltf/CesiumMan.glb"),
        common::data_file("gltf/KayKit_Knight.glb"),
    ) else {
        println!("SKIP: CesiumMan and KayKit_Knight not found; 8 curves on the humanoid only");
        return;
    };
    let a = rigkit::io::load(&cesium, &Default::default()).unwrap();
    total += run_character(
        "CesiumMan",
        &a.skeleton,
        &[
            ("Skeleton_torso_joint_1", "Skeleton_neck_joint_2", Front, C),
            (
                "Skeleton_torso_joint_1",
                "Skeleton_neck_joint_2",
                Front,
                ReversedC,
            ),
            ("Skeleton_torso_joint_1", "Skeleton_neck_joint_2", Side, S),
            (
                "Skeleton_torso_joint_1",
                "Skeleton_neck_joint_2",
                Side,
                Straight,
            ),
            ("leg_joint_R_1", "leg_joint_R_5", Side, C),
            ("Skeleton_neck_joint_2", "leg_joint_R_5", Front, S),
            (
                "Skeleton_arm_joint_L__4_",
                "Skeleton_arm_joint_L__2_",
                Front,
                ReversedC,
            ),
        ],
        &mut improved,
    );
    let k = rigkit::io::load(&knight, &Default::default()).unwrap();
    total += run_character(
        "Knight",
        &k.skeleton,
        &[
            ("hips", "head", Front, C),
            ("hips", "head", Front, S),
            ("hips", "head", Side, ReversedC),
            ("hips", "head", Side, Straight),
            ("head", "toes.l", Side, S),
            ("upperleg.l", "toes.l", Front, C),
            ("upperarm.r", "hand.r", Front, Straight),
        ],
        &mut improved,
    );
    assert_eq!(total, 22);
    // On the lines through the hips, searching the hips' rotation gains on 3 of the 4 at least.
    eprintln!("hips search gains (model units): {improved:?}");
    assert!(
        improved.iter().filter(|&&g| g > 0.0).count() >= 3,
        "{improved:?}"
    );
}

#[test]
fn tight_limits_clamp_and_hold() {
    let body = rigkit::procedural::humanoid(Default::default()).unwrap();
    let s = &body.skeleton;
    let (root, end) = (s.find("hips").unwrap(), s.find("head").unwrap());
    let mut m = vec![Affine3A::IDENTITY; s.len()];
    local_to_model(s, s.rest_pose(), &mut m).unwrap();
    let p = |j: usize| View::Front.project(Vec3::from(m[j].translation));
    let curve = draw(Shape::C, p(root), p(end));
    let mut free = LineOfAction::new(s, root, end).unwrap();
    let mut tight = LineOfAction::with_cone_limits(s, root, end, 0.15, 0.1).unwrap();
    let (mut a, mut b) = (s.rest_pose().to_vec(), s.rest_pose().to_vec());
    let fa = free.solve(s, &mut a, &curve, View::Front).unwrap();
    let fb = tight.solve(s, &mut b, &curve, View::Front).unwrap();
    eprintln!(
        "free: {fa:?}\ntight (0.15 rad cones): {fb:?}, violation {}",
        tight.worst_violation(&b)
    );
    assert!(tight.worst_violation(&b) < 1e-4);
    assert!(
        fb.mean_target_error > fa.mean_target_error + 1e-3,
        "the limits never bound"
    );
}

/// The body line for a stroke, as Guay et al. and the issue pose it: from the body root (the
/// hips) along the spine or a limb to an extremity, whichever has its ends nearest the stroke's
/// ends, drawn either way.
#[test]
fn the_chain_is_chosen_from_the_hips_to_the_extremity_under_the_stroke() {
    use rigkit::expressive::line_of_action::{body_root, choose_chain};
    let body = rigkit::procedural::humanoid(Default::default()).unwrap();
    let mut rigs = vec![(
        "humanoid",
        body.skeleton,
        "hips",
        vec!["head", "hand.l", "foot.r"],
    )];
    if let (Some(c), Some(k)) = (
        common::data_file("gltf/CesiumMan.glb"),
        common::data_file("gltf/KayKit_Knight.glb"),
    ) {
        let c = rigkit::io::load(&c, &Default::default()).unwrap();
        let k = rigkit::io::load(&k, &Default::default()).unwrap();
        rigs.push((
            "CesiumMan",
            c.skeleton,
            "Skeleton_torso_joint_1",
            vec![
                "Skeleton_neck_joint_2",
                "leg_joint_R_5",
                "Skeleton_arm_joint_L__2_",
            ],
        ));
        rigs.push((
            "Knight",
            k.skeleton,
            "hips",
            vec!["head", "hand.r", "toes.l"],
        ));
    } else {
        println!("SKIP: CesiumMan and KayKit_Knight not found; the humanoid only");
    }
    for (name, s, root, ends) in &rigs {
        let r = body_root(s);
        assert_eq!(s.name(r), *root, "{name}: body root");
        let mut m = vec![Affine3A::IDENTITY; s.len()];
        local_to_model(s, s.rest_pose(), &mut m).unwrap();
        for view in [View::Front, View::Side] {
            for end in ends {
                let e = s.find(end).unwrap();
                let p = |j: usize| view.project(Vec3::from(m[j].translation));
                let forward = draw(Shape::C, p(r), p(e));
                for (curve, reversed) in [(forward.clone(), false), (forward.reversed(), true)] {
                    let (cr, ce, rev) = choose_chain(s, s.rest_pose(), &curve, view).unwrap();
                    // Seen from the side, a left limb hides its right twin: either will do.
                    let twin = (0..s.len())
                        .filter(|&j| s.chain(e, j).is_some())
                        .map(|j| p(j).distance(p(ce)))
                        .fold(f32::INFINITY, f32::min)
                        < 0.01 * height(s);
                    // A prop on the body's end (the Knight's cape at its neck) may end the line
                    // where it projects within 5% of the height of the stroke's end.
                    let near = p(ce).distance(p(e)) < 0.05 * height(s);
                    let below = s.chain(e, ce).is_some() || (view == View::Side && twin) || near;
                    eprintln!(
                        "{name:10} {view:?} stroke to {end}{}: {}..{} reversed {rev}",
                        if reversed { " (drawn back)" } else { "" },
                        s.name(cr),
                        s.name(ce)
                    );
                    assert_eq!(cr, r, "{name} {end}");
                    assert!(below, "{name} {view:?} {end}: chose {}", s.name(ce));
                    assert_eq!(rev, reversed, "{name} {view:?} {end}");
                }
            }
        }
    }
}

/// A stroke over the whole body, head to foot, takes the body line through the hips (Guay et
/// al.'s head-to-foot line), drawn either way.
#[test]
fn a_stroke_over_the_whole_body_takes_the_head_to_foot_line() {
    use rigkit::expressive::line_of_action::{body_root, choose_chain};
    let body = rigkit::procedural::humanoid(Default::default()).unwrap();
    let s = &body.skeleton;
    let mut m = vec![Affine3A::IDENTITY; s.len()];
    local_to_model(s, s.rest_pose(), &mut m).unwrap();
    for view in [View::Front, View::Side] {
        let p = |j: usize| view.project(Vec3::from(m[j].translation));
        let (head, foot) = (s.find("head").unwrap(), s.find("toe.l").unwrap());
        let stroke = draw(Shape::S, p(head), p(foot));
        for (curve, first) in [(stroke.clone(), "head"), (stroke.reversed(), "toe")] {
            let (a, b, rev) = choose_chain(s, s.rest_pose(), &curve, view).unwrap();
            eprintln!(
                "humanoid {view:?} whole-body stroke from the {first}: {}..{} reversed {rev}",
                s.name(a),
                s.name(b)
            );
            assert!(s.name(a).starts_with(first), "{view:?}: {}", s.name(a));
            assert!(!rev);
            let line = LineOfAction::new(s, a, b).unwrap();
            assert!(line.is_two_branch());
            assert!(line.joints().contains(&body_root(s)));
        }
    }
}
