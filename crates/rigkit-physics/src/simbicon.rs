//! SIMBICON, "simple biped locomotion control" (Yin, Loken & van de Panne, SIGGRAPH 2007), in 3D on
//! a rapier ragdoll.
//!
//! The controller, as the paper defines it:
//! - a finite-state machine of 4 states per gait: 0 (left stance, timed: `state_seconds`), 1 (left
//!   stance until the right foot touches the ground), 2 and 3 the same with the legs swapped;
//! - per state, target angles for the swing hip, both knees and both ankles and a torso lean;
//! - PD servos on every joint; the torso and the swing hip are tracked in the world frame (their
//!   targets are orientations relative to the heading, not to the parent), the rest locally;
//! - the stance hip takes what the torso needs: τ_stance = −τ_torso − τ_swing, so the net torque
//!   of both hips on the pelvis is the torso's PD torque;
//! - balance feedback on the swing hip, sagittal and coronal: θ_d = θ_d0 + c_d·d + c_v·v, with d the
//!   horizontal offset of the centre of mass from the stance ankle and v the centre of mass'
//!   velocity, each along the heading (sagittal) and across it (coronal).
//!
//! Angles: sagittal hip angles are flexion (the foot forwards) positive, knee angles flexion
//! positive, ankle angles dorsiflexion (toes up) positive, torso lean forwards positive, coronal hip
//! angles abduction (the foot away from the body's midline) positive. The heading starts at the
//! character's rest facing (+Z) and its left is +X; a gait's `turn_rate` turns it about the
//! vertical at a constant rate (the paper's turning: the world-frame targets follow the heading).

use glam::{Quat, Vec3};
use rigkit::{Error, Result, Skeleton, Transform};
use serde::{Deserialize, Serialize};

use crate::description::{RagdollDesc, Shape};
use crate::push::Push;
use crate::ragdoll::{Ragdoll, SimSettings};
use crate::servo::rotation_error;
use crate::track::{Frame, Phase};

/// Targets of one of the two distinct states of a gait (states 0 and 2 share the first, 1 and 3
/// the second, with the legs swapped).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct StateTargets {
    /// Swing hip flexion in the world frame (relative to vertical, along the heading), radians.
    pub swing_hip: f32,
    /// Swing knee flexion, radians.
    pub swing_knee: f32,
    /// Swing ankle dorsiflexion, radians.
    pub swing_ankle: f32,
    /// Stance knee flexion, radians.
    pub stance_knee: f32,
    /// Stance ankle dorsiflexion, radians.
    pub stance_ankle: f32,
    /// Sagittal balance gain on the centre of mass' offset from the stance ankle, rad / m.
    pub cd: f32,
    /// Sagittal balance gain on the centre of mass' velocity, rad s / m.
    pub cv: f32,
}

/// Proportional and derivative gains of one servo, with its torque limit.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Pd {
    /// Stiffness, N m / rad.
    pub kp: f32,
    /// Damping, N m s / rad.
    pub kd: f32,
    /// Largest torque, N m.
    pub max: f32,
}

/// A SIMBICON gait: the state machine's targets, balance feedback and servo gains.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Gait {
    /// Name of the gait.
    pub name: String,
    /// Duration of the timed states 0 and 2, seconds.
    pub state_seconds: f32,
    /// Targets of the timed state (0, 2) and of the contact state (1, 3).
    pub states: [StateTargets; 2],
    /// Torso lean forwards in the world frame, radians.
    pub torso_lean: f32,
    /// Coronal swing hip abduction target, radians.
    pub coronal_hip: f32,
    /// Coronal balance gain on the offset, rad / m.
    pub coronal_cd: f32,
    /// Coronal balance gain on the velocity, rad s / m.
    pub coronal_cv: f32,
    /// Coronal stance ankle target (eversion towards the swing side), radians.
    pub coronal_ankle: f32,
    /// Torso (pelvis) servo, world frame.
    pub torso: Pd,
    /// Hip servos (swing hip in the world frame).
    pub hip: Pd,
    /// Knee servos.
    pub knee: Pd,
    /// Ankle servos.
    pub ankle: Pd,
    /// Spine, neck and head servos.
    pub spine: Pd,
    /// Arm servos (shoulders, elbows, wrists).
    pub arm: Pd,
    /// Turning: the heading the torso and swing hip are tracked against turns at this rate about
    /// the vertical, rad/s (positive: towards the character's left). 0 (the default when a
    /// gait file omits it) walks straight.
    #[serde(default)]
    pub turn_rate: f32,
}

impl Default for Gait {
    /// A walk after the paper's (state targets and balance gains as recalled from it, in this
    /// module's sign conventions; swing hip, swing ankle and stance ankle differ from the Table 1
    /// transcription in [`Gait::paper_walk`]) with gains and a 0.2 rad forward torso lean tuned by
    /// hand for the procedural humanoid: about 1 m/s.
    fn default() -> Self {
        Gait {
            name: "simbicon walk".into(),
            state_seconds: 0.3,
            states: [
                StateTargets {
                    swing_hip: 0.5,
                    swing_knee: 1.1,
                    swing_ankle: 0.6,
                    stance_knee: 0.05,
                    stance_ankle: 0.0,
                    cd: 0.0,
                    cv: 0.2,
                },
                StateTargets {
                    swing_hip: -0.1,
                    swing_knee: 0.05,
                    swing_ankle: 0.15,
                    stance_knee: 0.1,
                    stance_ankle: 0.0,
                    cd: 2.2,
                    cv: 0.0,
                },
            ],
            torso_lean: 0.2,
            coronal_hip: 0.0,
            coronal_cd: 0.5,
            coronal_cv: 0.2,
            coronal_ankle: 0.0,
            torso: Pd {
                kp: 1000.0,
                kd: 100.0,
                max: 600.0,
            },
            hip: Pd {
                kp: 300.0,
                kd: 30.0,
                max: 300.0,
            },
            knee: Pd {
                kp: 1000.0,
                kd: 100.0,
                max: 500.0,
            },
            ankle: Pd {
                kp: 600.0,
                kd: 60.0,
                max: 200.0,
            },
            spine: Pd {
                kp: 1000.0,
                kd: 100.0,
                max: 600.0,
            },
            arm: Pd {
                kp: 100.0,
                kd: 10.0,
                max: 100.0,
            },
            turn_rate: 0.0,
        }
    }
}

impl Gait {
    /// The paper's walk with its Table 1 values as they are: state duration 0.3 s; state 0 swing
    /// hip 0.4, swing knee 1.1, swing ankle 0.2, stance knee 0.05, stance ankle 0.2, c_d 0, c_v
    /// 0.2; state 1 swing hip −0.7, swing knee 0.05, swing ankle 0.2, stance knee 0.1, stance ankle
    /// 0.2, c_d 2.2, c_v 0; torso upright (0). Read from a third-party transcription of Table 1
    /// (the paper's planar walk, knee flexion there negative), not from the paper itself, and
    /// mapped to this module's signs. Gains, the coronal terms and the servos are [`Gait::default`]'s.
    pub fn paper_walk() -> Gait {
        let d = Gait::default();
        Gait {
            name: "simbicon walk, the paper's Table 1 values".into(),
            state_seconds: 0.3,
            states: [
                StateTargets {
                    swing_hip: 0.4,
                    swing_knee: 1.1,
                    swing_ankle: 0.2,
                    stance_knee: 0.05,
                    stance_ankle: 0.2,
                    cd: 0.0,
                    cv: 0.2,
                },
                StateTargets {
                    swing_hip: -0.7,
                    swing_knee: 0.05,
                    swing_ankle: 0.2,
                    stance_knee: 0.1,
                    stance_ankle: 0.2,
                    cd: 2.2,
                    cv: 0.0,
                },
            ],
            torso_lean: 0.0,
            ..d
        }
    }

    /// A backwards walk: [`Gait::paper_walk`] with the stance ankle at −0.2 (plantarflexion)
    /// instead of +0.2 in both states, nothing else changed. Found by trying the other sign of the
    /// ankle (the transcription's ankle sign convention is unsure): on the procedural humanoid it
    /// walks backwards at about 0.7 m/s.
    pub fn backwards() -> Gait {
        let mut g = Gait::paper_walk();
        g.name = "simbicon backwards walk".into();
        for s in &mut g.states {
            s.stance_ankle = -0.2;
        }
        g
    }

    /// Checks the values the controller relies on.
    pub fn validate(&self, source: &str) -> Result<()> {
        let mut values = vec![
            self.state_seconds,
            self.torso_lean,
            self.coronal_hip,
            self.coronal_cd,
            self.coronal_cv,
            self.coronal_ankle,
            self.turn_rate,
        ];
        for s in &self.states {
            values.extend([
                s.swing_hip,
                s.swing_knee,
                s.swing_ankle,
                s.stance_knee,
                s.stance_ankle,
                s.cd,
                s.cv,
            ]);
        }
        let finite = values.iter().all(|v| v.is_finite());
        if !finite {
            return Err(Error::invalid(
                source,
                "a gait value is not a finite number",
            ));
        }
        if self.turn_rate.abs() > 2.0 {
            return Err(Error::invalid(
                format!("{source}: turn_rate"),
                format!("{} is not in [-2, 2] rad/s", self.turn_rate),
            ));
        }
        if !(self.state_seconds > 0.01 && self.state_seconds < 5.0) {
            return Err(Error::invalid(
                format!("{source}: state_seconds"),
                format!("{} is not in (0.01, 5) s", self.state_seconds),
            ));
        }
        for (name, g) in [
            ("torso", self.torso),
            ("hip", self.hip),
            ("knee", self.knee),
            ("ankle", self.ankle),
            ("spine", self.spine),
            ("arm", self.arm),
        ] {
            if !(g.kp >= 0.0 && g.kd >= 0.0 && g.max > 0.0 && g.kp.is_finite() && g.kd.is_finite())
            {
                return Err(Error::invalid(
                    format!("{source}: {name}"),
                    "gains must be finite and not negative, the torque limit positive",
                ));
            }
        }
        Ok(())
    }
}

/// The bodies and joints of a humanoid the controller drives, found by bone name.
#[derive(Clone, Debug)]
pub struct Biped {
    /// Pelvis (root) body.
    pub pelvis: usize,
    /// Thigh, shin and foot bodies, left then right.
    pub thigh: [usize; 2],
    /// Shin bodies.
    pub shin: [usize; 2],
    /// Foot bodies.
    pub foot: [usize; 2],
    /// Joint index of each hip, knee and ankle (left, right).
    pub hip_joint: [usize; 2],
    /// Knee joints.
    pub knee_joint: [usize; 2],
    /// Ankle joints.
    pub ankle_joint: [usize; 2],
    /// Every other joint, with whether it is an arm joint (else spine/neck/toe).
    pub other_joints: Vec<(usize, bool)>,
}

impl Biped {
    /// Finds pelvis, thighs, shins and feet (bone names with thigh/upleg, shin/calf/lowerleg,
    /// foot/ankle and a left/right mark).
    pub fn find(desc: &RagdollDesc) -> Result<Biped> {
        let side_of = |name: &str| -> Option<usize> {
            let n = name.to_ascii_lowercase();
            if n.ends_with(".l") || n.ends_with("_l") || n.contains("left") {
                Some(0)
            } else if n.ends_with(".r") || n.ends_with("_r") || n.contains("right") {
                Some(1)
            } else {
                None
            }
        };
        let find = |keys: &[&str], side: usize| -> Result<usize> {
            desc.bodies
                .iter()
                .position(|b| {
                    let n = b.bone.to_ascii_lowercase();
                    keys.iter().any(|k| n.contains(k)) && side_of(&b.bone) == Some(side)
                })
                .ok_or_else(|| {
                    Error::invalid(
                        "walker",
                        format!(
                            "no {} {} body (bone names with {})",
                            ["left", "right"][side],
                            keys[0],
                            keys.join("/")
                        ),
                    )
                })
        };
        let mut thigh = [0; 2];
        let mut shin = [0; 2];
        let mut foot = [0; 2];
        for s in 0..2 {
            thigh[s] = find(&["thigh", "upleg", "upperleg"], s)?;
            shin[s] = find(&["shin", "calf", "lowerleg", "leg"], s)?;
            foot[s] = find(&["foot", "ankle"], s)?;
        }
        let joint = |b: usize| {
            desc.joint_of(b)
                .ok_or_else(|| Error::invalid("walker", format!("body {b} has no joint")))
        };
        let mut hip_joint = [0; 2];
        let mut knee_joint = [0; 2];
        let mut ankle_joint = [0; 2];
        for s in 0..2 {
            hip_joint[s] = joint(thigh[s])?;
            knee_joint[s] = joint(shin[s])?;
            ankle_joint[s] = joint(foot[s])?;
        }
        for &h in &hip_joint {
            if desc.joints[h].parent != 0 {
                return Err(Error::invalid(
                    "walker",
                    "the thighs must hang from the root (pelvis) body",
                ));
            }
        }
        let legs: Vec<usize> = hip_joint
            .iter()
            .chain(&knee_joint)
            .chain(&ankle_joint)
            .copied()
            .collect();
        let other_joints = (0..desc.joints.len())
            .filter(|k| !legs.contains(k))
            .map(|k| {
                let n = desc.bodies[desc.joints[k].body].bone.to_ascii_lowercase();
                let arm = ["arm", "hand", "shoulder", "elbow", "wrist", "clavicle"]
                    .iter()
                    .any(|a| n.contains(a));
                (k, arm)
            })
            .collect();
        Ok(Biped {
            pelvis: 0,
            thigh,
            shin,
            foot,
            hip_joint,
            knee_joint,
            ankle_joint,
            other_joints,
        })
    }
}

/// Prepares a fitted humanoid for walking: each foot and its toe become one box foot (the
/// bounding box of both shapes in the foot's frame, same total mass) so the foot has a sole, and
/// the toe bodies are dropped (their bones ride on the foot).
pub fn walker_desc(desc: &RagdollDesc) -> Result<RagdollDesc> {
    let biped = Biped::find(desc)?;
    let mut out = desc.clone();
    let mut drop = vec![false; desc.bodies.len()];
    for &f in &biped.foot {
        // Points of the foot's own shape and of its children's, in the foot's frame.
        let mut lo = Vec3::splat(f32::MAX);
        let mut hi = Vec3::splat(f32::MIN);
        let mut mass = desc.bodies[f].mass;
        let mut add = |r: Quat, t: Vec3, b: &crate::description::BodyDesc| {
            let c = t + r * b.center();
            let o = r * b.orientation();
            let (axis, radius) = match b.shape {
                Shape::Capsule {
                    radius,
                    half_length,
                } => (o * Vec3::Y * half_length, Vec3::splat(radius)),
                Shape::Box { half_extents } => (Vec3::ZERO, Vec3::from_array(half_extents)),
            };
            for p in [c - axis, c + axis] {
                lo = lo.min(p - radius);
                hi = hi.max(p + radius);
            }
        };
        add(Quat::IDENTITY, Vec3::ZERO, &desc.bodies[f]);
        for j in &desc.joints {
            if j.parent == f {
                let (r, t) = j.frame();
                add(r, t, &desc.bodies[j.body]);
                mass += desc.bodies[j.body].mass;
                drop[j.body] = true;
            }
        }
        let half = (hi - lo) * 0.5;
        let centre = (hi + lo) * 0.5;
        // A sole slightly narrower than the capsules' width: a real foot, not a ski.
        let shape = Shape::Box {
            half_extents: [half.x.min(0.05), half.y, half.z],
        };
        let b = &mut out.bodies[f];
        b.shape = shape;
        b.center = centre.to_array();
        b.orientation = [0.0, 0.0, 0.0, 1.0];
        b.mass = mass;
        b.inertia = shape.principal_inertia(mass);
    }
    let dropped: Vec<&str> = desc
        .bodies
        .iter()
        .zip(&drop)
        .filter(|(_, d)| **d)
        .map(|(b, _)| b.bone.as_str())
        .collect();
    Ok(out.without_bodies(|b| dropped.contains(&b.bone.as_str())))
}

/// When a walker counts as fallen.
#[derive(Clone, Copy, Debug)]
pub struct FallBounds {
    /// Pelvis height below this fraction of its starting height.
    pub height_fraction: f32,
    /// Pelvis tilt from upright above this, degrees.
    pub tilt_deg: f32,
}

impl Default for FallBounds {
    fn default() -> Self {
        FallBounds {
            height_fraction: 0.7,
            tilt_deg: 45.0,
        }
    }
}

/// What a walk measured.
#[derive(Clone, Debug, Serialize)]
pub struct WalkReport {
    /// Simulated time, seconds (up to the fall when there was one).
    pub seconds: f32,
    /// When the walker fell (pelvis too low or tilted), seconds.
    pub fell_at: Option<f32>,
    /// Why it fell ("height" or "tilt").
    pub fall_reason: Option<String>,
    /// Distance travelled along the heading by the centre of mass (summed step by step, so along
    /// the path of a turning walk), metres.
    pub distance: f32,
    /// Mean speed along the heading after the first 2 s (distance / time), m/s.
    pub mean_speed: f32,
    /// Largest sideways drift of the centre of mass from its start, across the heading, metres
    /// (meaningful for straight walks).
    pub drift: f32,
    /// How far the pelvis' facing turned about the vertical, degrees (positive: to the left).
    pub turned_deg: f32,
    /// Steps taken (stance changes).
    pub steps: usize,
    /// Mean step duration, seconds.
    pub mean_step_seconds: f32,
    /// Pushes applied (those whose start was before the end).
    pub pushes: usize,
    /// Physics steps run.
    pub physics_steps: usize,
    /// Recorded frames (not serialised).
    #[serde(skip)]
    pub frames: Vec<Frame>,
    /// Stance foot (0 left, 1 right) at every recorded frame.
    #[serde(skip)]
    pub stance: Vec<usize>,
}

/// A SIMBICON walker: the ragdoll, the controller's state and its buffers.
pub struct Walker {
    ragdoll: Ragdoll,
    biped: Biped,
    gait: Gait,
    /// FSM state 0..4.
    state: usize,
    state_time: f32,
    /// Foot sole corners in each foot's frame (box feet).
    soles: [Vec<Vec3>; 2],
    heading: Quat,
    /// Heading angle about +Y from the rest facing, radians.
    yaw: f32,
    start_pelvis_height: f32,
    rest_local: Vec<Quat>,
}

impl Walker {
    /// A walker standing in `skeleton`'s rest pose with its lowest point on the ground (y = 0),
    /// moving forwards at `initial_speed`, in state 0 (left stance).
    pub fn new(
        desc: &RagdollDesc,
        skeleton: &Skeleton,
        gait: &Gait,
        sim: &SimSettings,
        initial_speed: f32,
    ) -> Result<Walker> {
        gait.validate("gait")?;
        let biped = Biped::find(desc)?;
        let mut ragdoll = Ragdoll::new(desc, skeleton, sim)?;
        let low = ragdoll.lowest_point() - sim.ground.unwrap_or(0.0);
        ragdoll.set_pose(
            skeleton,
            skeleton.rest_pose(),
            Vec3::new(0.0, -low + 0.002, 0.0),
        )?;
        for b in 0..ragdoll.body_count() {
            ragdoll.set_velocity(b, Vec3::Z * initial_speed, Vec3::ZERO);
        }
        let soles = biped.foot.map(|f| match desc.bodies[f].shape {
            Shape::Box { half_extents: h } => {
                let c = desc.bodies[f].center();
                let o = desc.bodies[f].orientation();
                [(-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0)]
                    .iter()
                    .map(|(x, z)| c + o * Vec3::new(x * h[0], -h[1], z * h[2]))
                    .collect()
            }
            Shape::Capsule { .. } => vec![desc.bodies[f].center()],
        });
        let start_pelvis_height = ragdoll.body_frame(0).1.y;
        let rest_local = vec![Quat::IDENTITY; desc.joints.len()];
        Ok(Walker {
            ragdoll,
            biped,
            gait: gait.clone(),
            state: 0,
            state_time: 0.0,
            soles,
            heading: Quat::IDENTITY,
            yaw: 0.0,
            start_pelvis_height,
            rest_local,
        })
    }

    /// The simulated ragdoll.
    pub fn ragdoll(&self) -> &Ragdoll {
        &self.ragdoll
    }

    /// The state machine's state (0..4): 0 and 1 left stance, 2 and 3 right stance.
    pub fn state(&self) -> usize {
        self.state
    }

    /// Stance foot: 0 left, 1 right.
    pub fn stance(&self) -> usize {
        if self.state < 2 {
            0
        } else {
            1
        }
    }

    /// The heading the controller tracks (rotation about +Y from the rest facing +Z).
    pub fn heading(&self) -> Quat {
        self.heading
    }

    /// Height above the ground of foot `s`'s lowest sole corner.
    pub fn foot_height(&self, s: usize) -> f32 {
        let (r, t) = self.ragdoll.body_frame(self.biped.foot[s]);
        let ground = self.ragdoll.settings().ground.unwrap_or(0.0);
        self.soles[s]
            .iter()
            .map(|p| (t + r * *p).y)
            .fold(f32::MAX, f32::min)
            - ground
    }

    /// Lowest point of foot `s`'s sole (world).
    pub fn foot_point(&self, s: usize) -> Vec3 {
        let (r, t) = self.ragdoll.body_frame(self.biped.foot[s]);
        let pts: Vec<Vec3> = self.soles[s].iter().map(|p| t + r * *p).collect();
        let sum: Vec3 = pts.iter().copied().sum();
        sum / pts.len() as f32
    }

    fn in_contact(&self, s: usize) -> bool {
        self.foot_height(s) < 0.01
    }

    /// Whether the walker has fallen, and why.
    pub fn fallen(&self, bounds: &FallBounds) -> Option<&'static str> {
        let (r, t) = self.ragdoll.body_frame(self.biped.pelvis);
        if t.y < bounds.height_fraction * self.start_pelvis_height {
            return Some("height");
        }
        let up = r * Vec3::Y;
        if up.y.clamp(-1.0, 1.0).acos().to_degrees() > bounds.tilt_deg {
            return Some("tilt");
        }
        None
    }

    /// One control step and one physics step, with `external` force on body `pushed`.
    pub fn step(&mut self, pushed: usize, external: Vec3) {
        let dt = self.ragdoll.settings().dt;
        // State machine: timed states 0 and 2, contact states 1 and 3.
        self.state_time += dt;
        let swing = 1 - self.stance();
        let next = match self.state {
            0 | 2 if self.state_time >= self.gait.state_seconds => Some(self.state + 1),
            1 | 3 if self.in_contact(swing) => Some((self.state + 1) % 4),
            _ => None,
        };
        if let Some(s) = next {
            self.state = s;
            self.state_time = 0.0;
        }
        if self.gait.turn_rate != 0.0 {
            self.yaw += self.gait.turn_rate * dt;
            self.heading = Quat::from_rotation_y(self.yaw);
        }
        self.control();
        if external != Vec3::ZERO {
            self.ragdoll.add_force(pushed, external);
        }
        self.ragdoll.step();
    }

    fn control(&mut self) {
        let g = self.gait.clone();
        let b = self.biped.clone();
        let stance = self.stance();
        let swing = 1 - stance;
        let targets = &g.states[self.state % 2];
        let fwd = self.heading * Vec3::Z;
        let left = self.heading * Vec3::X;
        // Balance feedback from the stance ankle.
        let com = self.ragdoll.com();
        let vel = self.ragdoll.com_velocity();
        let (_, ankle) = self.ragdoll.body_frame(b.foot[stance]);
        let d = com - ankle;
        let sag = targets.swing_hip + targets.cd * d.dot(fwd) + targets.cv * vel.dot(fwd);
        // Abduction of the swing leg: left leg (swing 0) abducts towards +X.
        let side = if swing == 0 { 1.0 } else { -1.0 };
        let cor_feedback = g.coronal_cd * d.dot(left) + g.coronal_cv * vel.dot(left);
        let cor = side * g.coronal_hip + cor_feedback;
        // World-frame targets: thigh rotation (foot forwards: −X rotation; foot to +X: +Z).
        let swing_target = self.heading * Quat::from_rotation_z(cor) * Quat::from_rotation_x(-sag);
        let torso_target = self.heading * Quat::from_rotation_x(g.torso_lean);
        let world_pd = |rd: &Ragdoll, body: usize, target: Quat, pd: Pd| -> Vec3 {
            let (r, _) = rd.body_frame(body);
            let (_, w) = rd.body_velocity(body);
            (pd.kp * rotation_error(Quat::IDENTITY, r, target) - pd.kd * w).clamp_length_max(pd.max)
        };
        let tau_torso = world_pd(&self.ragdoll, b.pelvis, torso_target, g.torso);
        let tau_swing = world_pd(&self.ragdoll, b.thigh[swing], swing_target, g.hip);
        let tau_stance = (-tau_torso - tau_swing).clamp_length_max(g.hip.max);
        for (s, tau) in [(swing, tau_swing), (stance, tau_stance)] {
            self.ragdoll.add_torque(b.thigh[s], tau);
            self.ragdoll.add_torque(b.pelvis, -tau);
        }
        // Local servos on knees, ankles and the rest: rapier's implicit joint motors (stable at
        // any gain; the light feet make explicit PD unstable at this step).
        let knee = |k: f32| Quat::from_rotation_x(k);
        let ankle_q = |a: f32, c: f32| Quat::from_rotation_z(c) * Quat::from_rotation_x(-a);
        let stance_side = if stance == 0 { 1.0 } else { -1.0 };
        for (k, q, pd) in [
            (b.knee_joint[swing], knee(targets.swing_knee), g.knee),
            (b.knee_joint[stance], knee(targets.stance_knee), g.knee),
            (
                b.ankle_joint[swing],
                ankle_q(targets.swing_ankle, 0.0),
                g.ankle,
            ),
            (
                b.ankle_joint[stance],
                ankle_q(targets.stance_ankle, stance_side * g.coronal_ankle),
                g.ankle,
            ),
        ] {
            self.ragdoll.set_motor(k, q, pd.kp, pd.kd, pd.max);
        }
        let set =
            |rd: &mut Ragdoll, k: usize, q: Quat, pd: Pd| rd.set_motor(k, q, pd.kp, pd.kd, pd.max);
        for &(k, arm) in &b.other_joints {
            let pd = if arm { g.arm } else { g.spine };
            set(&mut self.ragdoll, k, self.rest_local[k], pd);
        }
    }
}

/// Runs a walk for `seconds` (stopping at a fall), with pushes on the pelvis body (or the body of
/// each push's bone), recording frames at `fps` when given.
pub fn walk(
    desc: &RagdollDesc,
    skeleton: &Skeleton,
    gait: &Gait,
    sim: &SimSettings,
    pushes: &[Push],
    seconds: f32,
    fps: Option<f32>,
) -> Result<WalkReport> {
    let mut w = Walker::new(desc, skeleton, gait, sim, 0.0)?;
    let mut pushed = Vec::with_capacity(pushes.len());
    for p in pushes {
        pushed.push(match &p.bone {
            None => w.biped.pelvis,
            Some(bone) => desc
                .bodies
                .iter()
                .position(|b| &b.bone == bone)
                .ok_or_else(|| {
                    Error::invalid(
                        format!("--push bone '{bone}'"),
                        "has no body in the ragdoll",
                    )
                })?,
        });
    }
    let dt = sim.dt;
    let n = (seconds / dt).round() as usize;
    let bounds = FallBounds::default();
    let start = w.ragdoll.com();
    let mut frames = Vec::new();
    let mut stance_log = Vec::new();
    let mut next_frame = 0.0f32;
    let base: Vec<Transform> = skeleton.rest_pose().to_vec();
    let mut pose = base.clone();
    let mut steps = 0usize;
    let mut last_stance = w.stance();
    let mut fell = None;
    let mut drift = 0.0f32;
    let mut at_2s = None;
    // Travel along the (possibly turning) heading, summed step by step, and the pelvis' facing
    // change, unwrapped.
    let mut along = 0.0f32;
    let mut prev_com = start;
    let facing = |w: &Walker| {
        let f = w.ragdoll.body_frame(w.biped.pelvis).0 * Vec3::Z;
        f.x.atan2(f.z)
    };
    let mut last_facing = facing(&w);
    let mut turned = 0.0f32;
    let mut i = 0;
    while i < n {
        let t = i as f32 * dt;
        if let Some(fps) = fps {
            if t >= next_frame {
                w.ragdoll.write_pose(skeleton, &base, &mut pose)?;
                frames.push(Frame {
                    time: t,
                    phase: Phase::Tracking,
                    pose: pose.clone(),
                    com: w.ragdoll.com(),
                    feet: [Some(w.foot_point(0)), Some(w.foot_point(1))],
                });
                stance_log.push(w.stance());
                next_frame += 1.0 / fps;
            }
        }
        let mut per_body: Vec<(usize, Vec3)> = Vec::new();
        for (p, &body) in pushes.iter().zip(&pushed) {
            let f = p.force(t, dt, w.heading * Vec3::Z);
            if f != Vec3::ZERO {
                per_body.push((body, f));
            }
        }
        let (body, force) = per_body.first().copied().unwrap_or((0, Vec3::ZERO));
        for &(b2, f2) in per_body.iter().skip(1) {
            w.ragdoll.add_force(b2, f2);
        }
        w.step(body, force);
        if w.stance() != last_stance {
            steps += 1;
            last_stance = w.stance();
        }
        let com = w.ragdoll.com();
        along += (com - prev_com).dot(w.heading * Vec3::Z);
        prev_com = com;
        let f = facing(&w);
        let mut df = f - last_facing;
        if df > std::f32::consts::PI {
            df -= std::f32::consts::TAU;
        } else if df < -std::f32::consts::PI {
            df += std::f32::consts::TAU;
        }
        turned += df;
        last_facing = f;
        drift = drift.max(((com - start).dot(w.heading * Vec3::X)).abs());
        if at_2s.is_none() && t >= 2.0 {
            at_2s = Some((t, along));
        }
        i += 1;
        if let Some(reason) = w.fallen(&bounds) {
            fell = Some(((i as f32) * dt, reason));
            break;
        }
    }
    let end_t = i as f32 * dt;
    let mean_speed = match at_2s {
        Some((t0, a0)) if end_t > t0 + 0.5 => (along - a0) / (end_t - t0),
        _ => 0.0,
    };
    Ok(WalkReport {
        seconds: end_t,
        fell_at: fell.map(|f| f.0),
        fall_reason: fell.map(|f| f.1.to_string()),
        distance: along,
        mean_speed,
        drift,
        turned_deg: turned.to_degrees(),
        steps,
        mean_step_seconds: if steps > 0 { end_t / steps as f32 } else { 0.0 },
        pushes: pushes.iter().filter(|p| p.at < end_t).count(),
        physics_steps: i,
        frames,
        stance: stance_log,
    })
}
