//! The drop test: a ragdoll released from a pose above the ground, simulated until it rests.
//! It says whether the ragdoll explodes (a body faster than a bound, a joint far past its limit)
//! and when it reached the ground and came to rest, for comparison with another engine.

use glam::{Quat, Vec3};
use rigkit::{Result, Skeleton, Transform};

use crate::description::RagdollDesc;
use crate::push::Push;
use crate::ragdoll::{Ragdoll, SimSettings};
use crate::track::{Frame, Phase};

/// Where and how the ragdoll is dropped.
#[derive(Clone, Debug)]
pub struct DropSetup {
    /// Gap between the ground and the lowest point of the ragdoll at release, metres.
    pub height: f32,
    /// Rotation applied to the whole rest pose about the root before release (lying down, tilted).
    pub turn: Quat,
    /// Longest simulated time, seconds.
    pub seconds: f32,
    /// The ragdoll is at rest when no point of it moves faster than this (m/s) ...
    pub rest_speed: f32,
    /// ... for this long (s).
    pub rest_hold: f32,
}

impl Default for DropSetup {
    fn default() -> Self {
        DropSetup {
            height: 0.5,
            turn: Quat::IDENTITY,
            seconds: 8.0,
            rest_speed: 0.05,
            rest_hold: 0.5,
        }
    }
}

/// What a drop test measured.
#[derive(Clone, Debug, serde::Serialize)]
pub struct DropReport {
    /// Bodies in the ragdoll.
    pub bodies: usize,
    /// Total mass, kg.
    pub mass: f32,
    /// First time any body touched the ground (lowest point within 1 mm of it), seconds.
    pub contact_time: Option<f64>,
    /// Time from which the ragdoll stayed at rest, seconds.
    pub rest_time: Option<f64>,
    /// Fastest point speed over the run, m/s.
    pub max_speed: f32,
    /// Largest joint-limit excess over the run, degrees, and the joint's child bone.
    pub worst_limit_excess_deg: f32,
    /// Child bone of the joint with the largest limit excess.
    pub worst_limit_bone: String,
    /// Largest turn the limit projection gave a joint after a step, degrees (how far the solver
    /// alone had carried it past its limits; 0 with the projection off).
    pub worst_projection_deg: f32,
    /// Largest joint-limit excess at the end of the run (at rest), degrees.
    pub final_limit_excess_deg: f32,
    /// Joint angles at the end, degrees (per joint: X, Y, Z).
    pub final_angles_deg: Vec<[f32; 3]>,
    /// Centre of mass at the end.
    pub final_com: [f32; 3],
    /// FNV-1a hash of every body's frame at every step (bit-exact determinism check).
    pub trajectory_hash: u64,
    /// Steps run.
    pub steps: usize,
}

/// The pose the ragdoll is released in: `local` with the root turned by `turn` about the root's
/// origin and everything lifted so that the ragdoll's lowest point is `height` metres above the
/// ground.
pub fn release_pose(
    ragdoll: &mut Ragdoll,
    skeleton: &Skeleton,
    local: &[Transform],
    turn: Quat,
    height: f32,
) -> Result<()> {
    let mut pose = local.to_vec();
    for (j, t) in pose.iter_mut().enumerate() {
        if skeleton.parent(j).is_none() {
            t.rotation = (turn * t.rotation).normalize();
            t.translation = turn * t.translation;
        }
    }
    ragdoll.set_pose(skeleton, &pose, Vec3::ZERO)?;
    let ground = ragdoll.settings().ground.unwrap_or(0.0);
    let lift = ground + height * ragdoll.desc().units_per_metre - ragdoll.lowest_point();
    ragdoll.set_pose(skeleton, &pose, Vec3::new(0.0, lift, 0.0))
}

/// Drops the ragdoll of `desc` from its rest pose as `setup` says.
pub fn drop_test(
    desc: &RagdollDesc,
    skeleton: &Skeleton,
    settings: &SimSettings,
    setup: &DropSetup,
) -> Result<DropReport> {
    Ok(passive(desc, skeleton, settings, setup, &[], None)?.0)
}

/// The drop test with pushes (the default body: the one nearest the centre of mass; facing +Z at
/// rest), recording the local pose every `1 / fps` seconds when `fps` is given. With pushes or a
/// recording the run lasts `setup.seconds` instead of stopping at rest.
pub fn passive(
    desc: &RagdollDesc,
    skeleton: &Skeleton,
    settings: &SimSettings,
    setup: &DropSetup,
    pushes: &[Push],
    fps: Option<f32>,
) -> Result<(DropReport, Vec<Frame>)> {
    let run_on = !pushes.is_empty() || fps.is_some();
    let mut frames = Vec::new();
    let frame_every = fps.map(|f| ((1.0 / f) / settings.dt).round().max(1.0) as usize);
    let mut pose = skeleton.rest_pose().to_vec();
    let pushed: Vec<usize> = pushes
        .iter()
        .map(|p| match &p.bone {
            Some(name) => desc
                .bodies
                .iter()
                .position(|b| &b.bone == name)
                .ok_or_else(|| {
                    rigkit::Error::invalid(
                        format!("--push bone '{name}'"),
                        "no body of the ragdoll drives that bone",
                    )
                }),
            None => Ok(0),
        })
        .collect::<Result<_>>()?;
    let mut ragdoll = Ragdoll::new(desc, skeleton, settings)?;
    release_pose(
        &mut ragdoll,
        skeleton,
        skeleton.rest_pose(),
        setup.turn,
        setup.height,
    )?;
    let ground = settings.ground.unwrap_or(f32::MIN);
    let steps = (setup.seconds / settings.dt).ceil() as usize;
    let mut report = DropReport {
        bodies: desc.bodies.len(),
        mass: desc.total_mass(),
        contact_time: None,
        rest_time: None,
        max_speed: 0.0,
        worst_limit_excess_deg: 0.0,
        worst_limit_bone: String::new(),
        worst_projection_deg: 0.0,
        final_limit_excess_deg: 0.0,
        final_angles_deg: Vec::new(),
        final_com: [0.0; 3],
        trajectory_hash: 0xcbf2_9ce4_8422_2325,
        steps: 0,
    };
    let mut calm_since: Option<f64> = None;
    let torso = {
        let c = ragdoll.com();
        (0..desc.bodies.len())
            .min_by(|&a, &b| {
                (ragdoll.body_com(a) - c)
                    .length()
                    .total_cmp(&(ragdoll.body_com(b) - c).length())
            })
            .unwrap_or(0)
    };
    let feet = crate::track::foot_bodies(desc);
    for step in 0..steps {
        let t = ragdoll.time() as f32;
        for (p, &b) in pushes.iter().zip(&pushed) {
            let body = if p.bone.is_some() { b } else { torso };
            let f = p.force(t, settings.dt, setup.turn * Vec3::Z) * desc.units_per_metre;
            if f != Vec3::ZERO {
                let at = ragdoll.body_com(body);
                ragdoll.add_force_at(body, f, at);
            }
        }
        ragdoll.step();
        if let Some(every) = frame_every {
            if (step + 1) % every == 0 {
                ragdoll.write_pose(skeleton, skeleton.rest_pose(), &mut pose)?;
                frames.push(Frame {
                    time: ragdoll.time() as f32,
                    phase: Phase::Limp,
                    pose: pose.clone(),
                    com: ragdoll.com(),
                    feet: feet.map(|f| f.map(|b| ragdoll.body_com(b))),
                });
            }
        }
        report.steps += 1;
        let t = ragdoll.time();
        for b in 0..ragdoll.body_count() {
            let (r, p) = ragdoll.body_frame(b);
            for v in r.to_array().into_iter().chain(p.to_array()) {
                for byte in v.to_bits().to_le_bytes() {
                    report.trajectory_hash =
                        (report.trajectory_hash ^ byte as u64).wrapping_mul(0x0100_0000_01b3);
                }
            }
        }
        if report.contact_time.is_none()
            && ragdoll.lowest_point() <= ground + 1e-3 * desc.units_per_metre
        {
            report.contact_time = Some(t);
        }
        let speed = ragdoll.max_speed();
        report.max_speed = report.max_speed.max(speed);
        report.worst_projection_deg = report
            .worst_projection_deg
            .max(ragdoll.last_projection_deg());
        let (excess, k) = ragdoll.worst_limit_excess_deg();
        if excess > report.worst_limit_excess_deg {
            report.worst_limit_excess_deg = excess;
            report.worst_limit_bone = desc.bodies[desc.joints[k].body].bone.clone();
        }
        if speed < setup.rest_speed && report.contact_time.is_some() {
            let since = *calm_since.get_or_insert(t);
            if t - since >= setup.rest_hold as f64 && report.rest_time.is_none() {
                report.rest_time = Some(since);
                if !run_on {
                    break;
                }
            }
        } else {
            calm_since = None;
        }
    }
    report.final_angles_deg = (0..desc.joints.len())
        .map(|k| ragdoll.joint_angles(k).map(f32::to_degrees))
        .collect();
    report.final_com = ragdoll.com().to_array();
    report.final_limit_excess_deg = ragdoll.worst_limit_excess_deg().0;
    Ok((report, frames))
}
