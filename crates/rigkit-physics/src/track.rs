//! Following a clip with the ragdoll: PD or stable-PD servos towards the clip's joint rotations,
//! optional balance help (a virtual force and torque on the root body towards the clip's root,
//! Raibert & Hodgins' "hand of God"), pushes, fall detection, and the active ragdoll: a push
//! above a threshold makes the character limp; when it comes to rest it blends back to the clip.

use glam::{Affine3A, Quat, Vec3};
use rigkit::anim::{Clip, Interpolation, Track};
use rigkit::{Result, Skeleton, Transform};

use crate::description::RagdollDesc;
use crate::push::{facing, Push};
use crate::ragdoll::{Ragdoll, SimSettings};
use crate::servo::{log_map, ServoLaw, Servos};

/// How the tracker behaves.
#[derive(Clone, Debug)]
pub struct TrackSettings {
    /// The servo law of every joint.
    pub law: ServoLaw,
    /// Servo natural frequency (Hz) and damping ratio (see [`Servos::from_frequency`]).
    pub hz: f32,
    /// Servo damping ratio.
    pub zeta: f32,
    /// Torque limit per kilogram below the joint, N m / kg.
    pub max_torque_per_kg: f32,
    /// Root virtual force and torque towards the clip's root (balance help).
    pub root_help: bool,
    /// Natural frequency of the help, Hz.
    pub help_hz: f32,
    /// Fallen when the root body is lower than this fraction of the clip's root height.
    pub fall_fraction: f32,
    /// Active ragdoll: a push at least this strong (N, or N s for impulses) makes it limp.
    pub limp_threshold: Option<f32>,
    /// At rest when no point moves faster than this (m/s) for `rest_hold` seconds.
    pub rest_speed: f32,
    /// How long the ragdoll must stay below `rest_speed`, seconds.
    pub rest_hold: f32,
    /// Facing of the character at rest in model space (+Z for glTF characters).
    pub rest_facing: Vec3,
    /// Frames per second of the recorded motion.
    pub fps: f32,
}

impl Default for TrackSettings {
    fn default() -> Self {
        TrackSettings {
            law: ServoLaw::StablePd,
            hz: 12.0,
            zeta: 1.0,
            max_torque_per_kg: 400.0,
            root_help: true,
            help_hz: 3.0,
            fall_fraction: 0.6,
            limp_threshold: None,
            rest_speed: 0.15,
            rest_hold: 0.3,
            rest_facing: Vec3::Z,
            fps: 30.0,
        }
    }
}

/// What the character is doing.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    /// Servos track the clip.
    Tracking,
    /// Servos off after a strong push: the ragdoll falls.
    Limp,
    /// At rest again, blending back to the clip.
    Blending,
}

/// One recorded frame.
#[derive(Clone, Debug)]
pub struct Frame {
    /// Time of the frame, seconds.
    pub time: f32,
    /// What the character was doing.
    pub phase: Phase,
    /// The character's local pose.
    pub pose: Vec<Transform>,
    /// Centre of mass, model space.
    pub com: Vec3,
    /// Lowest point of the two foot bodies (or of the two lowest leaves) when found.
    pub feet: [Option<Vec3>; 2],
}

/// Everything a run measured.
#[derive(Clone, Debug, serde::Serialize)]
pub struct TrackReport {
    /// Mean joint-angle error while tracking (degrees, over joints and recorded frames).
    pub mean_error_deg: f32,
    /// Largest joint-angle error while tracking, degrees.
    pub max_error_deg: f32,
    /// Mean error of each joint while tracking (its child bone, degrees), in joint order.
    pub joint_error_deg: Vec<(String, f32)>,
    /// When the character fell while tracking (root below the fall fraction), seconds.
    pub fell_at: Option<f32>,
    /// When the ragdoll went limp, seconds.
    pub limp_at: Option<f32>,
    /// When the limp ragdoll came to rest, seconds.
    pub rest_at: Option<f32>,
    /// When the blend back to the clip finished.
    pub recovered_at: Option<f32>,
    /// Length of the blend back to the clip, seconds.
    pub blend_seconds: f32,
    /// Largest per-frame rotation step of any simulated bone (one with a body) in the clip itself,
    /// and in the recorded motion from rest to the end of the blend (degrees).
    pub clip_step_deg: f32,
    /// Largest per-frame rotation step of a simulated bone in the recorded motion, degrees.
    pub blend_step_deg: f32,
    /// Fastest point speed over the run, m/s.
    pub max_speed: f32,
    /// Simulated time, seconds.
    pub seconds: f32,
    /// Steps run.
    pub steps: usize,
    /// The recorded frames (not serialised).
    #[serde(skip)]
    pub frames: Vec<Frame>,
}

/// The clip sampled as a looping motion: the root keeps the ground it covered in earlier cycles.
pub struct ClipMotion<'a> {
    clip: &'a Clip,
    /// Clip time the motion starts at: the clip's start, or its second key when the first is a
    /// different pose (CMU's BVH files open with a T-pose frame).
    start: f32,
    skeleton: &'a Skeleton,
    roots: Vec<usize>,
    cycle_offset: Vec3,
}

impl<'a> ClipMotion<'a> {
    /// A clip on a skeleton.
    pub fn new(clip: &'a Clip, skeleton: &'a Skeleton) -> Result<Self> {
        clip.check_joint_count(skeleton.len())?;
        let roots: Vec<usize> = (0..skeleton.len())
            .filter(|&j| skeleton.parent(j).is_none())
            .collect();
        let start = leading_jump(clip, skeleton)?.unwrap_or(clip.start());
        let a = clip.sample_pose(skeleton.rest_pose(), start)?;
        let b = clip.sample_pose(skeleton.rest_pose(), clip.end())?;
        // Horizontal ground covered in one cycle, by the first root's child chain's model origin:
        // the deepest joint with a translation track is the hips of most rigs.
        let mut ma = vec![Affine3A::IDENTITY; skeleton.len()];
        let mut mb = ma.clone();
        rigkit::pose::local_to_model(skeleton, &a, &mut ma)?;
        rigkit::pose::local_to_model(skeleton, &b, &mut mb)?;
        let hips = clip
            .translations()
            .iter()
            .map(|t| t.joint as usize)
            .min()
            .unwrap_or(0);
        let d = Vec3::from(mb[hips].translation - ma[hips].translation);
        Ok(ClipMotion {
            clip,
            start,
            skeleton,
            roots,
            cycle_offset: Vec3::new(d.x, 0.0, d.z),
        })
    }

    /// Local pose at time `t` (seconds from the clip's start, any length), with `offset` added to
    /// the roots' translation.
    pub fn pose(&self, t: f32, offset: Vec3) -> Result<Vec<Transform>> {
        let d = self.duration();
        let (cycles, local) = if d > 0.0 {
            let c = (t / d).floor();
            (c, t - c * d)
        } else {
            (0.0, 0.0)
        };
        let mut pose = self
            .clip
            .sample_pose(self.skeleton.rest_pose(), self.start + local)?;
        for &r in &self.roots {
            pose[r].translation += self.cycle_offset * cycles + offset;
        }
        Ok(pose)
    }
}

impl ClipMotion<'_> {
    /// Length of one cycle, seconds.
    pub fn duration(&self) -> f32 {
        self.clip.end() - self.start
    }

    /// Whether the clip's first key was skipped as a different pose.
    pub fn skipped_first_key(&self) -> bool {
        self.start > self.clip.start()
    }
}

/// The second key's time when the clip's first key is a pose of its own: at least two joints turn
/// between the first two keys by more than 20° and more than five times their largest turn over
/// the next four keys (CMU's BVH files open with a T-pose frame).
fn leading_jump(clip: &Clip, skeleton: &Skeleton) -> Result<Option<f32>> {
    let Some(track) = clip.rotations().iter().find(|t| t.times.len() > 5) else {
        return Ok(None);
    };
    let t = &track.times;
    let p: Vec<Vec<Transform>> = (0..6)
        .map(|i| clip.sample_pose(skeleton.rest_pose(), t[i]))
        .collect::<Result<_>>()?;
    let turn =
        |i: usize, j: usize| angle_between(p[i][j].rotation, p[i + 1][j].rotation).to_degrees();
    let jumps = (0..skeleton.len())
        .filter(|&j| {
            let first = turn(0, j);
            let next = (1..5).map(|i| turn(i, j)).fold(0.0f32, f32::max);
            first > 20.0 && first > 5.0 * next
        })
        .count();
    Ok((jumps >= 2).then_some(t[1]))
}

/// Joint targets (child rotation relative to its joint frame) for a local pose.
pub fn pose_targets(
    desc: &RagdollDesc,
    skeleton: &Skeleton,
    local: &[Transform],
    model: &mut [Affine3A],
    out: &mut [Quat],
) -> Result<()> {
    rigkit::pose::local_to_model(skeleton, local, model)?;
    for (k, j) in desc.joints.iter().enumerate() {
        let (_, pr, _) = model[desc.bodies[j.parent].bone_index].to_scale_rotation_translation();
        let (_, cr, _) = model[desc.bodies[j.body].bone_index].to_scale_rotation_translation();
        out[k] = ((pr * j.frame().0).inverse() * cr).normalize();
    }
    Ok(())
}

/// Frames of every body for a local pose: (rotation, origin).
fn body_frames(
    desc: &RagdollDesc,
    skeleton: &Skeleton,
    local: &[Transform],
    model: &mut [Affine3A],
) -> Result<Vec<(Quat, Vec3)>> {
    rigkit::pose::local_to_model(skeleton, local, model)?;
    Ok(desc
        .bodies
        .iter()
        .map(|b| {
            let (_, r, t) = model[b.bone_index].to_scale_rotation_translation();
            (r.normalize(), t)
        })
        .collect())
}

/// Rotation angle between two rotations, radians.
fn angle_between(a: Quat, b: Quat) -> f32 {
    let d = (a.inverse() * b).normalize();
    2.0 * d.w.abs().min(1.0).acos()
}

/// Sets the ragdoll to the pose of `motion` at `t`, with velocities from the clip's change over
/// one step.
fn set_from_clip(
    ragdoll: &mut Ragdoll,
    desc: &RagdollDesc,
    skeleton: &Skeleton,
    motion: &ClipMotion,
    t: f32,
    offset: Vec3,
    model: &mut [Affine3A],
) -> Result<()> {
    let h = 1.0 / 120.0;
    let p0 = motion.pose(t, offset)?;
    let p1 = motion.pose(t + h, offset)?;
    ragdoll.set_pose(skeleton, &p0, Vec3::ZERO)?;
    let f0 = body_frames(desc, skeleton, &p0, model)?;
    let f1 = body_frames(desc, skeleton, &p1, model)?;
    for b in 0..desc.bodies.len() {
        let c0 = f0[b].1 + f0[b].0 * desc.bodies[b].center();
        let c1 = f1[b].1 + f1[b].0 * desc.bodies[b].center();
        let mut dq = (f1[b].0 * f0[b].0.inverse()).normalize();
        if dq.w < 0.0 {
            dq = -dq;
        }
        let (axis, angle) = dq.to_axis_angle();
        let w = if angle.is_finite() {
            axis * angle / h
        } else {
            Vec3::ZERO
        };
        ragdoll.set_velocity(b, (c1 - c0) / h, w);
    }
    Ok(())
}

/// Foot bodies (left, right): by name (foot/ankle/toe, left and right), else none.
pub fn foot_bodies(desc: &RagdollDesc) -> [Option<usize>; 2] {
    let mut feet = [None, None];
    for (i, b) in desc.bodies.iter().enumerate() {
        let n = b.bone.to_ascii_lowercase();
        if n.contains("foot") || n.contains("ankle") {
            let left =
                n.starts_with('l') || n.contains("left") || n.contains("_l") || n.contains(".l");
            let slot = if left { 0 } else { 1 };
            if feet[slot].is_none() {
                feet[slot] = Some(i);
            }
        }
    }
    feet
}

/// Runs the tracker for `seconds` with `pushes`. The ground is placed under the lowest point the
/// ragdoll reaches over the clip, so the clip's feet stand on it.
pub fn track(
    desc: &RagdollDesc,
    skeleton: &Skeleton,
    clip: &Clip,
    sim: &SimSettings,
    settings: &TrackSettings,
    pushes: &[Push],
    seconds: f32,
) -> Result<TrackReport> {
    let motion = ClipMotion::new(clip, skeleton)?;
    let mut model = vec![Affine3A::IDENTITY; skeleton.len()];
    // Ground height: the lowest the clip takes the ragdoll's shapes.
    let mut probe = Ragdoll::new(
        desc,
        skeleton,
        &SimSettings {
            ground: None,
            ..sim.clone()
        },
    )?;
    let mut ground = f32::MAX;
    let samples = ((motion.duration() * 20.0).ceil() as usize).max(1);
    for i in 0..samples {
        let p = motion.pose(motion.duration() * i as f32 / samples as f32, Vec3::ZERO)?;
        probe.set_pose(skeleton, &p, Vec3::ZERO)?;
        ground = ground.min(probe.lowest_point());
    }
    let sim = SimSettings {
        ground: Some(ground),
        ..sim.clone()
    };
    let mut ragdoll = Ragdoll::new(desc, skeleton, &sim)?;
    let servos = Servos::from_frequency(
        desc,
        settings.law,
        settings.hz,
        settings.zeta,
        settings.max_torque_per_kg,
    );
    set_from_clip(
        &mut ragdoll,
        desc,
        skeleton,
        &motion,
        0.0,
        Vec3::ZERO,
        &mut model,
    )?;
    let help_on = |r: &mut Ragdoll| {
        let w = 2.0 * std::f32::consts::PI * settings.help_hz;
        let m = desc.total_mass();
        let i = m * 0.05 * desc.units_per_metre.powi(2);
        r.set_help(
            m * w * w,
            2.0 * m * w,
            i * w * w,
            2.0 * i * w,
            20.0 * m * 9.81,
            20.0 * m * 9.81,
        );
    };
    if settings.root_help {
        help_on(&mut ragdoll);
    }

    let nj = desc.joints.len();
    let mut targets = vec![Quat::IDENTITY; nj];
    let mut prev_targets = vec![Quat::IDENTITY; nj];
    let mut prev_valid = false;
    let mut velocities = vec![Vec3::ZERO; nj];
    let mut torques = vec![Vec3::ZERO; nj];
    let mut pose = skeleton.rest_pose().to_vec();
    let dt = sim.dt;
    let steps = (seconds / dt).round() as usize;
    let frame_every = ((1.0 / settings.fps) / dt).round().max(1.0) as usize;
    let feet = foot_bodies(desc);
    let pushed: Vec<Option<usize>> = pushes
        .iter()
        .map(|p| {
            p.bone
                .as_ref()
                .map(|name| desc.bodies.iter().position(|b| &b.bone == name))
        })
        .map(|o| o.flatten())
        .collect();
    for (p, b) in pushes.iter().zip(&pushed) {
        if let (Some(name), None) = (&p.bone, b) {
            return Err(rigkit::Error::invalid(
                format!("--push bone '{name}'"),
                "no body of the ragdoll drives that bone",
            ));
        }
    }
    // Default pushed body: the one whose centre is nearest the rest centre of mass.
    let torso = {
        let mut r = Ragdoll::new(
            desc,
            skeleton,
            &SimSettings {
                ground: None,
                ..sim.clone()
            },
        )?;
        r.set_pose(skeleton, skeleton.rest_pose(), Vec3::ZERO)?;
        let c = r.com();
        (0..desc.bodies.len())
            .min_by(|&a, &b| {
                (r.body_com(a) - c)
                    .length()
                    .total_cmp(&(r.body_com(b) - c).length())
            })
            .unwrap_or(0)
    };

    let mut report = TrackReport {
        mean_error_deg: 0.0,
        max_error_deg: 0.0,
        joint_error_deg: Vec::new(),
        fell_at: None,
        limp_at: None,
        rest_at: None,
        recovered_at: None,
        blend_seconds: 0.0,
        clip_step_deg: 0.0,
        blend_step_deg: 0.0,
        max_speed: 0.0,
        seconds,
        steps,
        frames: Vec::new(),
    };
    let (mut err_sum, mut err_n) = (0.0f64, 0usize);
    let mut joint_sum = vec![0.0f64; nj];
    let mut phase = Phase::Tracking;
    let mut offset = Vec3::ZERO; // clip root offset after a recovery
    let mut clip_time = 0.0f32; // the clip's clock (it pauses while limp)
    let mut calm_since: Option<f32> = None;
    let mut blend: Option<(f32, Vec<Transform>, f32)> = None; // (start, rest pose, duration)
                                                              // The clip's own largest per-frame step at the recording rate.
    {
        let n = (motion.duration() * settings.fps).floor() as usize;
        let mut prev = motion.pose(0.0, Vec3::ZERO)?;
        for f in 1..=n {
            let cur = motion.pose(f as f32 / settings.fps, Vec3::ZERO)?;
            for j in desc.bodies.iter().map(|b| b.bone_index) {
                report.clip_step_deg = report
                    .clip_step_deg
                    .max(angle_between(prev[j].rotation, cur[j].rotation).to_degrees());
            }
            prev = cur;
        }
    }

    for step in 0..steps {
        let t = step as f32 * dt;
        // Pushes and the limp switch.
        for (p, b) in pushes.iter().zip(&pushed) {
            if p.active(t, dt) {
                let body = b.unwrap_or(torso);
                let (r, _) = ragdoll.body_frame(0);
                let rest_r = {
                    let f = crate::fit::rest_frames(skeleton)?;
                    f[desc.bodies[0].bone_index].0
                };
                let face = facing(r * rest_r.inverse(), settings.rest_facing);
                let f = p.force(t, dt, face) * desc.units_per_metre;
                let at = ragdoll.body_com(body);
                ragdoll.add_force_at(body, f, at);
                if phase == Phase::Tracking {
                    if let Some(th) = settings.limp_threshold {
                        let strength = if p.duration == 0.0 {
                            p.impulse()
                        } else {
                            p.magnitude
                        };
                        if strength >= th {
                            Servos::release(&mut ragdoll);
                            prev_valid = false;
                            ragdoll.clear_help();
                            phase = Phase::Limp;
                            report.limp_at = Some(t);
                            calm_since = None;
                        }
                    }
                }
            }
        }
        match phase {
            Phase::Tracking => {
                // The targets at the end of the step (where the implicit servo's spring acts),
                // and their velocity over the step.
                if !prev_valid {
                    let now_pose = motion.pose(clip_time, offset)?;
                    pose_targets(desc, skeleton, &now_pose, &mut model, &mut prev_targets)?;
                }
                let next_pose = motion.pose(clip_time + dt, offset)?;
                pose_targets(desc, skeleton, &next_pose, &mut model, &mut targets)?;
                for ((v, p), q) in velocities.iter_mut().zip(&prev_targets).zip(&targets) {
                    *v = log_map(p.inverse() * *q) / dt;
                }
                prev_targets.copy_from_slice(&targets);
                prev_valid = true;
                servos.drive_tracking(&mut ragdoll, &targets, Some(&velocities), &mut torques);
                if settings.root_help {
                    let next = body_frames(desc, skeleton, &next_pose, &mut model)?;
                    ragdoll.set_help_target(next[0].0, next[0].1);
                }
                clip_time += dt;
            }
            // Limp: no servo, only the ragdoll's passive joint damping.
            Phase::Limp => {}
            Phase::Blending => {}
        }
        if phase != Phase::Blending {
            ragdoll.step();
        }
        let now = t + dt;
        let speed = ragdoll.max_speed();
        report.max_speed = report.max_speed.max(speed);
        if phase == Phase::Tracking && report.fell_at.is_none() {
            let target_pose = motion.pose(clip_time, offset)?;
            let want = body_frames(desc, skeleton, &target_pose, &mut model)?[0]
                .1
                .y
                - ground;
            let have = ragdoll.body_frame(0).1.y - ground;
            if have < settings.fall_fraction * want {
                report.fell_at = Some(now);
            }
        }
        if phase == Phase::Limp {
            if speed < settings.rest_speed {
                let since = *calm_since.get_or_insert(now);
                if now - since >= settings.rest_hold {
                    phase = Phase::Blending;
                    report.rest_at = Some(now);
                    let mut rest_pose = skeleton.rest_pose().to_vec();
                    ragdoll.write_pose(
                        skeleton,
                        &motion.pose(clip_time, offset)?,
                        &mut rest_pose,
                    )?;
                    // The clip resumes where the character lies.
                    let lying = ragdoll.body_frame(0).1;
                    let clip_root = body_frames(
                        desc,
                        skeleton,
                        &motion.pose(clip_time, Vec3::ZERO)?,
                        &mut model,
                    )?[0]
                        .1;
                    offset = Vec3::new(lying.x - clip_root.x, 0.0, lying.z - clip_root.z);
                    // Long enough that the blend's own step stays within half the clip's step.
                    let target = motion.pose(clip_time, offset)?;
                    let far = (0..skeleton.len())
                        .map(|j| {
                            angle_between(rest_pose[j].rotation, target[j].rotation).to_degrees()
                        })
                        .fold(0.0f32, f32::max);
                    let frames = 2.0 * far / report.clip_step_deg.max(1e-3);
                    let duration = (frames / settings.fps).clamp(0.5, 2.0);
                    report.blend_seconds = duration;
                    blend = Some((now, rest_pose, duration));
                }
            } else {
                calm_since = None;
            }
        }
        if phase == Phase::Blending {
            clip_time += dt;
            let (start, _, duration) = blend.as_ref().expect("blend set when blending");
            if now - start >= *duration {
                set_from_clip(
                    &mut ragdoll,
                    desc,
                    skeleton,
                    &motion,
                    clip_time,
                    offset,
                    &mut model,
                )?;
                if settings.root_help {
                    help_on(&mut ragdoll);
                }
                phase = Phase::Tracking;
                report.recovered_at = Some(now);
            }
        }
        if (step + 1) % frame_every == 0 {
            let base = motion.pose(clip_time, offset)?;
            if phase == Phase::Blending {
                let (start, from, duration) = blend.as_ref().expect("blend set when blending");
                let a = ((now - start) / duration).clamp(0.0, 1.0);
                for j in 0..skeleton.len() {
                    pose[j] = Transform {
                        rotation: from[j].rotation.slerp(base[j].rotation, a).normalize(),
                        translation: from[j].translation.lerp(base[j].translation, a),
                        scale: from[j].scale.lerp(base[j].scale, a),
                    };
                }
            } else {
                ragdoll.write_pose(skeleton, &base, &mut pose)?;
            }
            if phase == Phase::Tracking
                && report
                    .limp_at
                    .is_none_or(|l| report.recovered_at.is_some_and(|r| r > l))
            {
                pose_targets(desc, skeleton, &base, &mut model, &mut targets)?;
                for (k, j) in desc.joints.iter().enumerate() {
                    let (pr, _) = ragdoll.body_frame(j.parent);
                    let (cr, _) = ragdoll.body_frame(j.body);
                    let actual = ((pr * j.frame().0).inverse() * cr).normalize();
                    let e = angle_between(actual, targets[k]).to_degrees();
                    err_sum += e as f64;
                    err_n += 1;
                    joint_sum[k] += e as f64;
                    report.max_error_deg = report.max_error_deg.max(e);
                }
            }
            // While blending the written pose is the blend, not the resting ragdoll: the centre
            // of mass and the feet are those of the written pose then.
            let (com, feet_at) = if phase == Phase::Blending {
                let frames = body_frames(desc, skeleton, &pose, &mut model)?;
                let at = |b: usize| frames[b].1 + frames[b].0 * desc.bodies[b].center();
                let weighted: Vec3 = desc
                    .bodies
                    .iter()
                    .enumerate()
                    .map(|(b, d)| at(b) * d.mass)
                    .sum();
                (weighted / desc.total_mass(), feet.map(|f| f.map(at)))
            } else {
                (ragdoll.com(), feet.map(|f| f.map(|b| ragdoll.body_com(b))))
            };
            report.frames.push(Frame {
                time: now,
                phase,
                pose: pose.clone(),
                com,
                feet: feet_at,
            });
        }
    }
    let per_joint = err_n / nj.max(1);
    report.joint_error_deg = desc
        .joints
        .iter()
        .zip(&joint_sum)
        .map(|(j, s)| {
            let mean = if per_joint > 0 {
                *s / per_joint as f64
            } else {
                0.0
            };
            (desc.bodies[j.body].bone.clone(), mean as f32)
        })
        .collect();
    report.mean_error_deg = if err_n > 0 {
        (err_sum / err_n as f64) as f32
    } else {
        0.0
    };
    // The largest per-frame step from rest to the end of the blend.
    if let (Some(rest), Some(done)) = (report.rest_at, report.recovered_at) {
        let fr = &report.frames;
        for w in fr.windows(2) {
            if w[0].time >= rest - 1e-6 && w[1].time <= done + 1.0 / settings.fps + 1e-6 {
                for j in desc.bodies.iter().map(|b| b.bone_index) {
                    report.blend_step_deg = report.blend_step_deg.max(
                        angle_between(w[0].pose[j].rotation, w[1].pose[j].rotation).to_degrees(),
                    );
                }
            }
        }
    }
    Ok(report)
}

/// The recorded frames as a clip (linear keys for every joint) named `name`.
pub fn frames_to_clip(name: &str, skeleton: &Skeleton, frames: &[Frame]) -> Result<Clip> {
    let times: Vec<f32> = frames.iter().map(|f| f.time - frames[0].time).collect();
    let mut translations = Vec::new();
    let mut rotations = Vec::new();
    let mut scales = Vec::new();
    for j in 0..skeleton.len() {
        let mut r: Vec<Quat> = frames.iter().map(|f| f.pose[j].rotation).collect();
        for i in 1..r.len() {
            if r[i].dot(r[i - 1]) < 0.0 {
                r[i] = -r[i];
            }
        }
        translations.push(Track::new(
            j as u32,
            Interpolation::Linear,
            times.clone(),
            frames.iter().map(|f| f.pose[j].translation).collect(),
        )?);
        rotations.push(Track::new(
            j as u32,
            Interpolation::Linear,
            times.clone(),
            r,
        )?);
        scales.push(Track::new(
            j as u32,
            Interpolation::Linear,
            times.clone(),
            frames.iter().map(|f| f.pose[j].scale).collect(),
        )?);
    }
    Clip::new(name, skeleton.len(), translations, rotations, scales)
}
