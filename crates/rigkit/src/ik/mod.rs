//! Inverse kinematics on a skeleton's local pose: a [`Chain`] from a root joint to an end joint,
//! a [`Target`] (position, optionally orientation) and one [`solve`] entry point over every
//! [`Solver`], so that the CLI, Python and the viewer share it.
//!
//! Solvers write local rotations only and honour the chain's [`Limit`]s after every move.
//! A target farther than the chain's reach makes the chain stretch straight toward it (within
//! limits) and stop: one deterministic pass, no oscillation. Two-bone and aim are closed forms;
//! the others iterate until the end joint is within `tolerance` or `max_iterations` is spent.

mod aim;
mod ccd;
mod chain;
mod fabrik;
pub mod foot_planting;
mod jacobian;
mod limits;
pub mod reference;
mod two_bone;

use glam::{Quat, Vec3};

pub use aim::{aim, AimSettings};
pub use chain::Chain;
pub use fabrik::{Tree, TreeReport};
pub use limits::{rotation_angle, swing_twist, twist_angle, Limit};
pub use two_bone::{reached_distance, two_bone, TwoBoneCorrection, TwoBoneJob, TwoBoneSettings};

use crate::error::{Error, Result};
use crate::math::Transform;
use crate::skeleton::Skeleton;

/// Where the end joint should go, in model space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Target {
    /// Wanted position of the end joint, model space.
    pub position: Vec3,
    /// Model-space rotation wanted for the end joint, if any.
    pub orientation: Option<Quat>,
}

impl Target {
    /// A position target.
    pub fn position(position: Vec3) -> Target {
        Target {
            position,
            orientation: None,
        }
    }

    /// A position and orientation target.
    pub fn pose(position: Vec3, orientation: Quat) -> Target {
        Target {
            position,
            orientation: Some(orientation),
        }
    }
}

/// The chain solvers, all behind [`solve`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Solver {
    /// Law of cosines on a three-joint chain, with pole vector, soft reach and weight.
    TwoBone,
    /// Cyclic coordinate descent, end to root.
    Ccd,
    /// Forward and backward reaching, with limits enforced in the forward pass.
    Fabrik,
    /// Jacobian transpose with Buss's optimal step length.
    JacobianTranspose,
    /// Pseudo-inverse by singular value decomposition.
    PseudoInverse,
    /// Damped least squares (Levenberg–Marquardt step).
    Dls,
    /// Selectively damped least squares (Buss & Kim 2005).
    Sdls,
}

impl Solver {
    /// Every solver, in the order of the command line's list.
    pub const ALL: [Solver; 7] = [
        Solver::TwoBone,
        Solver::Ccd,
        Solver::Fabrik,
        Solver::JacobianTranspose,
        Solver::PseudoInverse,
        Solver::Dls,
        Solver::Sdls,
    ];

    /// The short name used on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Solver::TwoBone => "two-bone",
            Solver::Ccd => "ccd",
            Solver::Fabrik => "fabrik",
            Solver::JacobianTranspose => "jt",
            Solver::PseudoInverse => "pinv",
            Solver::Dls => "dls",
            Solver::Sdls => "sdls",
        }
    }
}

impl std::str::FromStr for Solver {
    type Err = Error;
    fn from_str(s: &str) -> Result<Solver> {
        Solver::ALL
            .into_iter()
            .find(|v| v.name() == s)
            .ok_or_else(|| {
                Error::invalid(
                    format!("solver '{s}'"),
                    "unknown (expected two-bone, ccd, fabrik, jt, pinv, dls or sdls)",
                )
            })
    }
}

/// Settings shared by the solvers (each reads those that concern it).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    /// Stop when the end joint is this close to the target (model units).
    pub tolerance: f32,
    /// And, for orientation targets, within this angle (radians).
    pub angular_tolerance: f32,
    /// Iterations at most (iterative solvers).
    pub max_iterations: u32,
    /// DLS damping λ, as a fraction of the chain's reach.
    pub damping: f32,
    /// Longest end-joint step a Jacobian iteration aims for, as a fraction of the reach.
    pub max_step: f32,
    /// Largest joint rotation per Jacobian iteration (radians); SDLS's γ_max.
    pub max_angle_step: f32,
    /// Weight of orientation error against position error, in reach lengths per radian.
    pub orientation_weight: f32,
    /// Settings of the two-bone solver.
    pub two_bone: TwoBoneSettings,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            tolerance: 1e-3,
            angular_tolerance: 1e-3,
            max_iterations: 100,
            damping: 0.05,
            max_step: 1.0,
            max_angle_step: std::f32::consts::FRAC_PI_4,
            orientation_weight: 0.25,
            two_bone: TwoBoneSettings::default(),
        }
    }
}

/// What a solve did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Report {
    /// Iterations used (1 for closed forms and for the stretch toward an unreachable target).
    pub iterations: u32,
    /// Final distance from the end joint to the target (model units).
    pub error: f32,
    /// Final angle between the end joint's rotation and the target's (0 without orientation).
    pub orientation_error: f32,
    /// Whether the tolerances were met.
    pub reached: bool,
    /// Whether the target lay beyond the chain's reach.
    pub unreachable: bool,
}

/// Solves `chain` toward `target` on `pose` (local transforms of `skeleton`) and writes the
/// solved local rotations back into `pose`.
pub fn solve(
    chain: &mut Chain,
    skeleton: &Skeleton,
    pose: &mut [Transform],
    target: &Target,
    solver: Solver,
    settings: &Settings,
) -> Result<Report> {
    solve_inner(chain, skeleton, pose, target, solver, settings, None)
}

/// [`solve`], also pushing the position error before the first iteration and after each one
/// onto `trace` (for convergence plots).
pub fn solve_traced(
    chain: &mut Chain,
    skeleton: &Skeleton,
    pose: &mut [Transform],
    target: &Target,
    solver: Solver,
    settings: &Settings,
    trace: &mut Vec<f32>,
) -> Result<Report> {
    solve_inner(chain, skeleton, pose, target, solver, settings, Some(trace))
}

fn solve_inner(
    chain: &mut Chain,
    skeleton: &Skeleton,
    pose: &mut [Transform],
    target: &Target,
    solver: Solver,
    settings: &Settings,
    mut trace: Option<&mut Vec<f32>>,
) -> Result<Report> {
    if !target.position.is_finite()
        || target
            .orientation
            .is_some_and(|q| !q.is_finite() || q.length() < 1e-6)
    {
        return Err(Error::invalid(
            "ik target",
            "position or orientation is not finite",
        ));
    }
    let target = Target {
        orientation: target.orientation.map(Quat::normalize),
        ..*target
    };
    if solver == Solver::TwoBone {
        return two_bone::solve_pose(chain, skeleton, pose, &target, settings, trace);
    }
    chain.load(skeleton, pose)?;
    let (t, q) = chain.to_base(&target);
    let scale = chain.base_scale;
    let errors = |c: &Chain| {
        let e = (t - c.end()).length() * scale;
        let a = q.map_or(0.0, |q| {
            limits::rotation_angle(q * c.rot[c.len() - 1].conjugate())
        });
        (e, a)
    };
    let done = |(e, a): (f32, f32)| e <= settings.tolerance && a <= settings.angular_tolerance;
    let mut record = |c: &Chain| {
        if let Some(tr) = trace.as_deref_mut() {
            tr.push(errors(c).0);
        }
    };
    record(chain);
    let unreachable = (t - chain.pos[0]).length_squared() > chain.reach() * chain.reach();
    let mut iterations = 0;
    if unreachable {
        stretch(chain, t, q);
        iterations = 1;
        record(chain);
    } else if !done(errors(chain)) {
        while iterations < settings.max_iterations {
            match solver {
                Solver::Ccd => ccd::iterate(chain, t, q),
                Solver::Fabrik => fabrik::iterate(chain, t, q),
                Solver::JacobianTranspose | Solver::PseudoInverse | Solver::Dls | Solver::Sdls => {
                    jacobian::iterate(chain, t, q, solver, settings)
                }
                Solver::TwoBone => unreachable!("solved by two_bone::solve_pose"),
            }
            iterations += 1;
            record(chain);
            if done(errors(chain)) {
                break;
            }
        }
    }
    chain.store(pose);
    let (error, orientation_error) = errors(chain);
    Ok(Report {
        iterations,
        error,
        orientation_error,
        reached: done((error, orientation_error)),
        unreachable,
    })
}

/// Points every bone at `t`, root first (each joint within its limit), then turns the end joint
/// to `q`: the answer to a target out of reach.
fn stretch(chain: &mut Chain, t: Vec3, q: Option<Quat>) {
    let n = chain.len();
    for i in 0..n - 1 {
        chain.turn_toward(i, chain.pos[i + 1], t);
        chain.fk_from(i);
    }
    align_end(chain, q);
}

/// Turns the end joint (whose rotation does not move its position) to the wanted orientation.
pub(crate) fn align_end(chain: &mut Chain, q: Option<Quat>) {
    if let Some(q) = q {
        let end = chain.len() - 1;
        chain.set_world_rotation(end, q);
        chain.fk_from(end);
    }
}
