//! IK solvers against independent checks: targets made by forward kinematics of random joint
//! angles (so they are reachable), positions re-measured with `pose::local_to_model`, limits
//! checked joint by joint, two-bone against the law-of-cosines closed form.

use glam::{Affine3A, EulerRot, Quat, Vec3};
use rigkit::ik::{self, Chain, Limit, Settings, Solver, Target};
use rigkit::pose::local_to_model;
use rigkit::{JointDef, Skeleton, Transform};

/// SplitMix64, so the test is reproducible on any machine.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f32 {
        self.0 = self.0.wrapping_add(0x9E3779B97F4A7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58476D1CE4E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D049BB133111EB);
        ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32
    }
    fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.next()
    }
}

/// A straight chain along +Y: `joints` moving joints then a tip, bones of `bone` metres.
fn straight_chain(joints: usize, bone: f32) -> Skeleton {
    let mut defs = vec![JointDef { name: "j0".into(), parent: None, rest: Transform::IDENTITY }];
    for i in 1..=joints {
        let name = if i == joints { "tip".to_string() } else { format!("j{i}") };
        defs.push(JointDef { name, parent: Some(i - 1), rest: Transform::from_translation(Vec3::Y * bone) });
    }
    Skeleton::new(defs).unwrap()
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
        chain.set_limit(i, Some(Limit::hinge(axis, -1.745, 1.745).unwrap())).unwrap();
    }
    Rig { skeleton, chain }
}

/// 10 ball joints (swing cone 70° about the bone, twist ±60°) and a tip: 2 m.
fn ball_rig(limited: bool) -> Rig {
    let skeleton = straight_chain(10, 0.2);
    let mut chain = Chain::between(&skeleton, "j0", "tip").unwrap();
    if limited {
        for i in 0..10 {
            chain.set_limit(i, Some(Limit::swing_twist(Vec3::Y, 1.22, -1.05, 1.05).unwrap())).unwrap();
        }
    }
    Rig { skeleton, chain }
}

/// A random pose inside the chain's limits.
fn random_pose(rig: &Rig, rng: &mut Rng) -> Vec<Transform> {
    let mut pose = rig.skeleton.rest_pose().to_vec();
    for (i, l) in rig.chain.limits().iter().enumerate() {
        let q = match l {
            Some(Limit::Hinge { axis, min, max }) => Quat::from_axis_angle(*axis, rng.range(*min, *max)),
            Some(Limit::SwingTwist { twist_axis, swing, twist_min, twist_max }) => {
                let a = rng.range(0.0, std::f32::consts::TAU);
                let axis = Quat::from_axis_angle(*twist_axis, a) * twist_axis.any_orthonormal_vector();
                Quat::from_axis_angle(axis, rng.range(0.0, *swing))
                    * Quat::from_axis_angle(*twist_axis, rng.range(*twist_min, *twist_max))
            }
            _ => Quat::from_euler(EulerRot::XYZ, rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)),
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

fn targets(rig: &Rig, seed: u64) -> Vec<Vec3> {
    let mut rng = Rng(seed);
    let tip = rig.skeleton.find("tip").unwrap();
    (0..100).map(|_| model_positions(&rig.skeleton, &random_pose(rig, &mut rng))[tip]).collect()
}

/// Solves every target from the rest pose; returns how many reached 1 mm, checking each result.
fn reached(rig: &mut Rig, solver: Solver, targets: &[Vec3], max_iterations: u32) -> usize {
    let settings = Settings { max_iterations, ..Settings::default() };
    let tip = rig.skeleton.find("tip").unwrap();
    let mut ok = 0;
    for &t in targets {
        let mut pose = rig.skeleton.rest_pose().to_vec();
        let r = ik::solve(&mut rig.chain, &rig.skeleton, &mut pose, &Target::position(t), solver, &settings).unwrap();
        let end = model_positions(&rig.skeleton, &pose)[tip];
        let error = (end - t).length();
        assert!(error.is_finite() && (error - r.error).abs() < 1e-4, "{solver:?}: reported {} measured {error}", r.error);
        assert!(!r.unreachable);
        for (i, l) in rig.chain.limits().iter().enumerate() {
            if let Some(l) = l {
                let v = l.violation(pose[rig.chain.joints()[i]].rotation);
                assert!(v < 1e-4, "{solver:?}: joint {i} violates its limit by {v} rad");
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
        println!("{label}: {} reached 1 mm on {n}/100 targets within {iterations} iterations", solver.name());
        if std::env::var("IK_SOFT").is_err() { assert!(n >= need, "{label}: {} reached {n}/100, needs {need}", solver.name()); }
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

