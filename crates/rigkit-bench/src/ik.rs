//! The IK benchmark table: every solver on [`reference::hinge_chain`] and two-bone against
//! ozz-animation's `IKTwoBoneJob`, timed with [`crate::timer::mean_call`].

use glam::{Affine3A, Vec3};

use rigkit::ik::reference::{hinge_chain, hinge_targets, straight_chain, two_bone_targets};
use rigkit::ik::{solve, two_bone, Chain, Settings, Solver, Target, TwoBoneJob, TwoBoneSettings};
use rigkit::pose::local_to_model;
use rigkit::{Result, Skeleton};

use crate::timer::mean_call;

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
        let mut failed = None;
        let dt = mean_call(repeats, &mut || {
            pose.copy_from_slice(rest);
            if let Err(e) =
                std::hint::black_box(solve(chain, skeleton, &mut pose, &target, solver, settings))
            {
                failed = Some(e);
            }
        });
        if let Some(e) = failed {
            return Err(e);
        }
        times.push(dt.as_nanos() as f64);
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
    let model = rigkit::pose::rest_model_pose(skeleton);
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
        let mut failed = None;
        let dt = mean_call(repeats, &mut || {
            if let Err(e) = std::hint::black_box(two_bone(std::hint::black_box(&job))) {
                failed = Some(e);
            }
        });
        if let Some(e) = failed {
            return Err(e);
        }
        times.push(dt.as_nanos() as f64);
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

/// One line of the IK benchmark table.
#[derive(Clone, Debug, PartialEq)]
pub struct BenchRow {
    /// What was solved, as printed.
    pub name: String,
    /// Median over the targets of one solve's wall time.
    pub median_ns: f64,
    /// Targets reached within tolerance, out of `targets`.
    pub reached: usize,
    /// Targets solved.
    pub targets: usize,
    /// Median over the targets of the solver's iteration count.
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
        two_bone: TwoBoneSettings {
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
