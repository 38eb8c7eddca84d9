//! The chains and targets the tests, benchmarks, CLI plot and the ikpy comparison share, so that
//! every figure is about the same problem: an 8-hinge chain and a 10-ball-joint chain, 2 m long,
//! straight along +Y at rest, with targets made by forward kinematics of seeded random joint
//! angles inside the limits (so they are reachable).

use std::time::Instant;

use glam::{Affine3A, Quat, Vec3};

use crate::error::Result;
use crate::ik::{
    solve, two_bone, Chain, Limit, Settings, Solver, Target, TwoBoneJob, TwoBoneSettings,
};
use crate::math::Transform;
use crate::pose::local_to_model;
use crate::rng::Rng;
use crate::skeleton::{JointDef, Skeleton};

/// A skeleton `j0 … j{n-1}, tip`, bones of `bone` metres along +Y, and its chain `j0 → tip`.
pub fn straight_chain(joints: usize, bone: f32) -> Result<(Skeleton, Chain)> {
    let mut defs = vec![JointDef {
        name: "j0".into(),
        parent: None,
        rest: Transform::IDENTITY,
    }];
    for i in 1..=joints {
        let name = if i == joints {
            "tip".to_string()
        } else {
            format!("j{i}")
        };
        defs.push(JointDef {
            name,
            parent: Some(i - 1),
            rest: Transform::from_translation(Vec3::Y * bone),
        });
    }
    let skeleton = Skeleton::new(defs)?;
    let chain = Chain::new(&skeleton, 0, joints)?;
    Ok((skeleton, chain))
}

/// Hinge axis of joint `i` of [`hinge_chain`]: z, x, z, x, …
pub fn hinge_axis(i: usize) -> Vec3 {
    if i.is_multiple_of(2) {
        Vec3::Z
    } else {
        Vec3::X
    }
}

/// Hinge range of [`hinge_chain`]'s joints: ±100°.
pub const HINGE_RANGE: f32 = 1.745;

/// 8 hinges (axes alternating z and x, ±100°) and a tip, 0.25 m bones.
pub fn hinge_chain() -> Result<(Skeleton, Chain)> {
    let (s, mut c) = straight_chain(8, 0.25)?;
    for i in 0..8 {
        c.set_limit(
            i,
            Some(Limit::hinge(hinge_axis(i), -HINGE_RANGE, HINGE_RANGE)?),
        )?;
    }
    Ok((s, c))
}

/// 10 ball joints and a tip, 0.2 m bones; `limited`: swing cone 70° about the bone, twist ±60°.
pub fn ball_chain(limited: bool) -> Result<(Skeleton, Chain)> {
    let (s, mut c) = straight_chain(10, 0.2)?;
    if limited {
        for i in 0..10 {
            c.set_limit(i, Some(Limit::swing_twist(Vec3::Y, 1.22, -1.05, 1.05)?))?;
        }
    }
    Ok((s, c))
}

/// Joint angles and end positions of `count` random poses of [`hinge_chain`] (angles uniform in
/// the hinge range).
pub fn hinge_targets(count: usize, seed: u64) -> Result<(Vec<[f32; 8]>, Vec<Vec3>)> {
    let (s, c) = hinge_chain()?;
    let mut rng = Rng(seed);
    let mut angles = Vec::with_capacity(count);
    let mut targets = Vec::with_capacity(count);
    let mut model = vec![Affine3A::IDENTITY; s.len()];
    for _ in 0..count {
        let a: [f32; 8] = std::array::from_fn(|_| rng.range(-HINGE_RANGE, HINGE_RANGE));
        let mut pose = s.rest_pose().to_vec();
        for (i, &x) in a.iter().enumerate() {
            pose[c.joints()[i]].rotation = Quat::from_axis_angle(hinge_axis(i), x);
        }
        local_to_model(&s, &pose, &mut model)?;
        angles.push(a);
        targets.push(Vec3::from(model[s.len() - 1].translation));
    }
    Ok((angles, targets))
}

/// Targets for a two-bone chain `straight_chain(2, 1.0)`: random directions, distances between
/// 0.2 m and the 2 m reach.
pub fn two_bone_targets(count: usize, seed: u64) -> Vec<Vec3> {
    let mut rng = Rng(seed);
    (0..count)
        .map(|_| {
            let d = Vec3::new(
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
            );
            d.normalize_or(Vec3::X) * rng.range(0.2, 1.95)
        })
        .collect()
}

/// Median wall time of one solve (nanoseconds) over `targets`, each solved from the rest pose
/// `repeats` times; also how many targets were reached and the median iteration count.
pub fn median_solve_ns(
    skeleton: &Skeleton,
    chain: &mut Chain,
    targets: &[Vec3],
    solver: Solver,
    settings: &Settings,
    repeats: u32,
) -> Result<(f64, usize, u32)> {
    let rest = skeleton.rest_pose();
    let mut iterations = Vec::with_capacity(targets.len());
    let mut pose = rest.to_vec();
    let mut times = Vec::with_capacity(targets.len());
    let mut reached = 0;
    for &t in targets {
        let target = Target::position(t);
        let start = Instant::now();
        for _ in 0..repeats {
            pose.copy_from_slice(rest);
            std::hint::black_box(solve(
                chain, skeleton, &mut pose, &target, solver, settings,
            )?);
        }
        times.push(start.elapsed().as_nanos() as f64 / repeats as f64);
        pose.copy_from_slice(rest);
        let report = solve(chain, skeleton, &mut pose, &target, solver, settings)?;
        reached += report.reached as usize;
        iterations.push(report.iterations);
    }
    times.sort_by(f64::total_cmp);
    iterations.sort_unstable();
    Ok((
        times[times.len() / 2],
        reached,
        iterations[iterations.len() / 2],
    ))
}

/// [`two_bone`] on the rest model matrices of `skeleton` (a two-bone chain `j0, j1, tip`): the
/// median over `targets` of one solve, what compares with ozz's `IKTwoBoneJob`, which takes the
/// same inputs. Reached counts end points within 1 mm once the corrections are applied.
fn two_bone_job_row(
    skeleton: &Skeleton,
    targets: &[Vec3],
    settings: &TwoBoneSettings,
    repeats: u32,
) -> Result<BenchRow> {
    let model = crate::pose::rest_model_pose(skeleton);
    let mut times = Vec::with_capacity(targets.len());
    let mut reached = 0;
    for &t in targets {
        let job = TwoBoneJob {
            start: model[0],
            mid: model[1],
            end: model[2],
            target: t.into(),
            settings: *settings,
            mid_axis: None,
        };
        let start = Instant::now();
        for _ in 0..repeats {
            std::hint::black_box(two_bone(std::hint::black_box(&job))?);
        }
        times.push(start.elapsed().as_nanos() as f64 / repeats as f64);
        let c = two_bone(&job)?;
        let mut pose = skeleton.rest_pose().to_vec();
        pose[0].rotation *= c.start;
        pose[1].rotation *= c.mid;
        let mut m = vec![Affine3A::IDENTITY; skeleton.len()];
        local_to_model(skeleton, &pose, &mut m)?;
        reached += ((Vec3::from(m[2].translation) - t).length() <= 1e-3) as usize;
    }
    times.sort_by(f64::total_cmp);
    Ok(BenchRow {
        name: "ik two-bone job (matrices)".into(),
        median_ns: times[times.len() / 2],
        reached,
        targets: targets.len(),
        median_iterations: 1,
    })
}

/// ozz-animation's `IKTwoBoneJob`, one solve, measured on the development machine (ns).
pub const OZZ_TWO_BONE_NS: f64 = 341.0;

/// One line of the IK benchmark table.
#[derive(Clone, Debug, PartialEq)]
pub struct BenchRow {
    pub name: String,
    /// Median over the targets of one solve's wall time.
    pub median_ns: f64,
    /// Targets reached within tolerance, out of `targets`.
    pub reached: usize,
    pub targets: usize,
    pub median_iterations: u32,
}

/// The IK benchmark: every solver on [`hinge_chain`] to 1 mm over 100 [`hinge_targets`] (seed 1;
/// 100 iterations, 200 for CCD and Jacobian transpose), and two-bone on a 2 m two-bone chain.
pub fn bench_rows(repeats: u32) -> Result<Vec<BenchRow>> {
    let (skeleton, mut chain) = hinge_chain()?;
    let (_, targets) = hinge_targets(100, 1)?;
    let mut rows = Vec::new();
    for solver in Solver::ALL.into_iter().filter(|&s| s != Solver::TwoBone) {
        let slow = matches!(solver, Solver::Ccd | Solver::JacobianTranspose);
        let settings = Settings {
            max_iterations: if slow { 200 } else { 100 },
            ..Settings::default()
        };
        let (ns, reached, its) =
            median_solve_ns(&skeleton, &mut chain, &targets, solver, &settings, repeats)?;
        rows.push(BenchRow {
            name: format!("ik {} 8-hinge chain", solver.name()),
            median_ns: ns,
            reached,
            targets: 100,
            median_iterations: its,
        });
    }
    let (skeleton, mut chain) = straight_chain(2, 1.0)?;
    let targets = two_bone_targets(100, 2);
    let settings = Settings {
        two_bone: crate::ik::TwoBoneSettings {
            pole: Some(Vec3::Z),
            ..Default::default()
        },
        ..Settings::default()
    };
    let (ns, reached, its) = median_solve_ns(
        &skeleton,
        &mut chain,
        &targets,
        Solver::TwoBone,
        &settings,
        repeats * 20,
    )?;
    rows.push(BenchRow {
        name: "ik two-bone".into(),
        median_ns: ns,
        reached,
        targets: 100,
        median_iterations: its,
    });
    rows.push(two_bone_job_row(
        &skeleton,
        &targets,
        &settings.two_bone,
        repeats * 20,
    )?);
    Ok(rows)
}
