//! A motion-matching controller (Holden's `controller.cpp`, as a library job): a desired
//! velocity from an input script, the future trajectory predicted by critically damped springs,
//! a search every 0.1 s or on a sharp input change, inertialized transitions with the root in
//! world space, the character pulled toward the spring-simulated root, and foot locking by
//! two-bone IK.

use glam::{Affine3A, Quat, Vec2, Vec3, Vec3A};
use serde_json::Value;

use crate::error::{Error, Result};
use crate::ik::{two_bone, TwoBoneJob, TwoBoneSettings};
use crate::math::Transform;
use crate::motion::database::Database;
use crate::motion::features::{FeatureTerm, Features};
use crate::motion::inertialize::{Inertializer, PoseState};
use crate::motion::search::{brute_force, BoxIndex, Match};
use crate::motion::spring::{
    angular_velocity, character_update, decay_spring_exact, rotation_update,
};
use crate::pose::local_to_model;

/// What the character is asked to do.
#[derive(Clone, Debug, PartialEq)]
pub enum Input {
    /// A gamepad-like stick: the desired world velocity (x, z) in m/s for each `dt` seconds.
    Stick {
        /// Seconds each velocity is held.
        dt: f32,
        /// Desired world velocities (x, z), m/s.
        velocity: Vec<Vec2>,
    },
    /// A path on the ground (x, z), followed from its first point at `speed` m/s.
    Path {
        /// The path's points (x, z), metres.
        points: Vec<Vec2>,
        /// Walking speed along it, m/s.
        speed: f32,
    },
}

impl Input {
    /// Reads `{"dt": 0.1, "velocity": [[vx, vz], ...]}` or `{"points": [[x, z], ...], "speed": 1.3}`.
    pub fn from_json(text: &str, file: &str) -> Result<Input> {
        let v: Value = serde_json::from_str(text).map_err(|e| {
            let lower = text.to_ascii_lowercase();
            let problem = if lower.contains("nan") || lower.contains("infinity") {
                format!("NaN or Infinity in the script, which is not a number ({e})")
            } else {
                e.to_string()
            };
            Error::format(file, "JSON", problem)
        })?;
        let pairs = |key: &str| -> Result<Vec<Vec2>> {
            let arr = v[key].as_array().ok_or_else(|| {
                Error::format(file, key, "missing or not an array of [x, z] pairs")
            })?;
            arr.iter()
                .enumerate()
                .map(|(i, p)| {
                    let xy: Vec<f64> = p
                        .as_array()
                        .map(|a| a.iter().filter_map(Value::as_f64).collect())
                        .unwrap_or_default();
                    let n = p.as_array().map_or(0, Vec::len);
                    if n != 2 || xy.len() != 2 {
                        return Err(Error::format(
                            file,
                            format!("{key}[{i}]"),
                            "is not a pair of numbers (NaN is not a number)",
                        ));
                    }
                    let q = Vec2::new(xy[0] as f32, xy[1] as f32);
                    if !q.is_finite() {
                        return Err(Error::format(file, format!("{key}[{i}]"), "is not finite"));
                    }
                    Ok(q)
                })
                .collect()
        };
        let positive = |key: &str| -> Result<f32> {
            let x = v[key].as_f64().ok_or_else(|| {
                Error::format(file, key, "missing or not a number (NaN is not a number)")
            })? as f32;
            if x.is_finite() && x > 0.0 {
                Ok(x)
            } else {
                Err(Error::format(
                    file,
                    key,
                    format!("{x} is not a positive number"),
                ))
            }
        };
        if v.get("velocity").is_some() {
            let velocity = pairs("velocity")?;
            if velocity.is_empty() {
                return Err(Error::format(file, "velocity", "is empty"));
            }
            Ok(Input::Stick {
                dt: positive("dt")?,
                velocity,
            })
        } else if v.get("points").is_some() {
            let points = pairs("points")?;
            if points.len() < 2 {
                return Err(Error::format(
                    file,
                    "points",
                    "a path needs at least two points",
                ));
            }
            Ok(Input::Path {
                points,
                speed: positive("speed")?,
            })
        } else {
            Err(Error::format(
                file,
                "JSON",
                "neither a stick script (\"velocity\") nor a path (\"points\")",
            ))
        }
    }

    /// The desired world velocity at time `t` for a character whose simulated root is at `at`.
    pub fn desired_velocity(&self, t: f32, at: Vec2) -> Vec2 {
        match self {
            Input::Stick { dt, velocity } => {
                let i = ((t / dt) as usize).min(velocity.len() - 1);
                velocity[i]
            }
            Input::Path { points, speed } => {
                let (s, _) = closest_on_path(points, at);
                let total = path_length(points);
                if s >= total - 0.05 {
                    return Vec2::ZERO;
                }
                let ahead = point_at(points, (s + 1.0).min(total));
                let d = ahead - at;
                let slow = ((total - s) / 0.5).min(1.0);
                d.normalize_or_zero() * *speed * slow
            }
        }
    }

    /// Where the character starts and which way it faces.
    pub fn start(&self) -> (Vec2, Vec2) {
        match self {
            Input::Stick { velocity, .. } => (
                Vec2::ZERO,
                velocity
                    .iter()
                    .find(|v| v.length() > 1e-3)
                    .map_or(Vec2::Y, |v| v.normalize()),
            ),
            Input::Path { points, .. } => {
                (points[0], (points[1] - points[0]).normalize_or(Vec2::Y))
            }
        }
    }
}

/// Length of a polyline.
pub fn path_length(p: &[Vec2]) -> f32 {
    p.windows(2).map(|w| w[0].distance(w[1])).sum()
}

/// The point at arc length `s` along a polyline.
pub fn point_at(p: &[Vec2], s: f32) -> Vec2 {
    let mut left = s.max(0.0);
    for w in p.windows(2) {
        let l = w[0].distance(w[1]);
        if left <= l && l > 0.0 {
            return w[0] + (w[1] - w[0]) * (left / l);
        }
        left -= l;
    }
    p[p.len() - 1]
}

/// Arc length and distance of the point of a polyline closest to `q`.
pub fn closest_on_path(p: &[Vec2], q: Vec2) -> (f32, f32) {
    let mut best = (0.0, f32::INFINITY);
    let mut s0 = 0.0;
    for w in p.windows(2) {
        let d = w[1] - w[0];
        let l2 = d.length_squared();
        let t = if l2 > 0.0 {
            ((q - w[0]).dot(d) / l2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let dist = (w[0] + d * t).distance(q);
        if dist < best.1 {
            best = (s0 + t * l2.sqrt(), dist);
        }
        s0 += l2.sqrt();
    }
    best
}

/// Controller settings (Holden's demo values where he has one).
#[derive(Clone, Debug)]
pub struct ControllerSettings {
    /// Seconds between searches.
    pub search_interval: f32,
    /// Also search when the desired velocity changes by more than this (m/s) since the last one.
    pub sharp_change: f32,
    /// Halflife of the inertialization offsets, s.
    pub inertialize_halflife: f32,
    /// Halflives of the simulated root's velocity and rotation springs, s.
    pub velocity_halflife: f32,
    /// Halflife of the simulated root's rotation spring, s.
    pub rotation_halflife: f32,
    /// Halflife of pulling the character toward the simulated root, s, and the largest pull as
    /// a fraction of the character's speed (Holden's adjustment by velocity).
    pub adjust_halflife: f32,
    /// Largest pull toward the simulated root, as a fraction of the character's speed.
    pub adjust_ratio: f32,
    /// The character is kept within this distance of the simulated root, m.
    pub clamp_distance: f32,
    /// Lock feet in contact with two-bone IK.
    pub foot_lock: bool,
    /// Halflife over which a released foot lock fades, s.
    pub unlock_halflife: f32,
    /// Also run the brute-force search on every query and count disagreements.
    pub verify: bool,
    /// For a stick: gain (1/s) pulling the simulated root toward the stick's integral (the
    /// desired trajectory), added to the stick's velocity; 0 follows the velocity alone (a
    /// spring then trails a steady stick by `velocity * 2 / y`, 0.37 m at 1.3 m/s).
    pub position_gain: f32,
}

impl Default for ControllerSettings {
    fn default() -> Self {
        ControllerSettings {
            search_interval: 0.1,
            sharp_change: 0.8,
            inertialize_halflife: 0.1,
            velocity_halflife: 0.2,
            rotation_halflife: 0.2,
            adjust_halflife: 0.1,
            adjust_ratio: 0.5,
            clamp_distance: 0.15,
            foot_lock: true,
            unlock_halflife: 0.1,
            verify: true,
            position_gain: 2.0,
        }
    }
}

/// What a run produced.
#[derive(Clone, Debug, Default)]
pub struct RunReport {
    /// Output local poses at the database rate (`frames * joints`, joint 0 in world space).
    pub poses: Vec<Transform>,
    /// Per frame: the database frame played, the character's root and the simulated root (x, z),
    /// the desired velocity, the character's facing (unit x, z), contact flags.
    pub played: Vec<usize>,
    /// The character's root (x, z) per frame.
    pub root: Vec<Vec2>,
    /// The simulated root (x, z) per frame.
    pub simulated: Vec<Vec2>,
    /// The desired velocity (x, z) per frame, m/s.
    pub desired_velocity: Vec<Vec2>,
    /// The character's facing (unit x, z) per frame.
    pub facing: Vec<Vec2>,
    /// Contact flags of the two feet per frame.
    pub contacts: Vec<[bool; 2]>,
    /// Frames at which a transition started.
    pub transitions: Vec<usize>,
    /// Searches made.
    pub searches: usize,
    /// Queries where the box search and brute force disagreed (with `verify`).
    pub mismatches: usize,
    /// Every query the run made (normalised, `searches * dims`), with the frame playing then
    /// (`None` when its range had ended).
    pub queries: Vec<f32>,
    /// Frame playing at each query (`None` when its range had ended).
    pub query_frames: Vec<Option<usize>>,
}

/// A database prepared for matching: features and their boxes.
pub struct Matcher<'a> {
    /// The database.
    pub db: &'a Database,
    /// Its features.
    pub features: &'a Features,
    /// The boxes over the features.
    pub index: &'a BoxIndex,
}

/// Pose and velocities of database frame `f` (finite differences toward the next frame).
fn pose_state(
    db: &Database,
    f: usize,
    local: &mut [Transform],
    vel: &mut [Vec3],
    ang: &mut [Vec3],
) {
    let n = db.joints();
    let r = db
        .range_of(f)
        .map_or((0, db.frames()), |i| (db.ranges[i].start, db.ranges[i].end));
    let (a, b) = if f + 1 < r.1 {
        (f, f + 1)
    } else {
        (f.saturating_sub(1).max(r.0), f)
    };
    let dt = 1.0 / db.frame_rate;
    local.copy_from_slice(db.pose(f));
    for j in 0..n {
        let (la, lb) = (db.local[a * n + j], db.local[b * n + j]);
        if a == b {
            vel[j] = Vec3::ZERO;
            ang[j] = Vec3::ZERO;
        } else {
            vel[j] = (lb.translation - la.translation) / dt;
            ang[j] = angular_velocity(la.rotation, lb.rotation, dt);
        }
    }
}

fn yaw(v: Vec2) -> Quat {
    Quat::from_rotation_y(v.x.atan2(v.y))
}

fn ground(v: Vec3) -> Vec2 {
    Vec2::new(v.x, v.z)
}

impl Matcher<'_> {
    /// Drives the character for `seconds` by `input` at the database's frame rate: one
    /// [`Controller::step`] per frame, the input's desired velocity read at the simulated root.
    pub fn run(&self, input: &Input, seconds: f32, s: &ControllerSettings) -> Result<RunReport> {
        if self.db.frames() == 0 {
            return Err(Error::invalid("motion database", "is empty"));
        }
        if !(seconds.is_finite() && seconds > 0.0) {
            return Err(Error::invalid(
                "seconds",
                format!("{seconds} is not a positive duration"),
            ));
        }
        let dt = 1.0 / self.db.frame_rate;
        let steps = (seconds * self.db.frame_rate).round() as usize;
        let (p0, dir0) = input.start();
        let gain = match input {
            Input::Stick { .. } => s.position_gain,
            Input::Path { .. } => 0.0,
        };
        let mut c = Controller::new(self, p0, dir0, s.clone(), gain)?;
        let mut report = RunReport::default();
        for step in 0..steps {
            let t = step as f32 * dt;
            let desired = input.desired_velocity(t, c.simulated());
            let info = c.step(self, desired)?;
            if info.searched {
                report.searches += 1;
                report.queries.extend_from_slice(c.query());
                report.query_frames.push(c.query_frame());
                if info.mismatch {
                    report.mismatches += 1;
                }
            }
            if info.transitioned {
                report.transitions.push(step);
            }
            report.poses.extend_from_slice(c.pose());
            report.played.push(info.frame);
            report.root.push(c.root());
            report.simulated.push(c.simulated());
            report.desired_velocity.push(desired);
            report.facing.push(c.facing());
            report.contacts.push(info.contacts);
        }
        Ok(report)
    }
}

/// What one [`Controller::step`] did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepInfo {
    /// The database frame played after the step.
    pub frame: usize,
    /// Whether the step searched (its query and result are then [`Controller::query`] and
    /// [`Controller::best`]).
    pub searched: bool,
    /// Whether the step started a transition.
    pub transitioned: bool,
    /// With `verify`, whether the search's box and brute-force results disagreed.
    pub mismatch: bool,
    /// The played frame's foot contacts.
    pub contacts: [bool; 2],
}

/// The motion-matching controller stepped one database frame at a time: the desired world
/// velocity in, the pose (and the last query and its best match) out. [`Matcher::run`] is a loop
/// over it; a game or the viewer calls [`Controller::step`] once per frame with its stick. It
/// holds no reference: each step is given the [`Matcher`] it was made with.
pub struct Controller {
    s: ControllerSettings,
    gain: f32,
    /// Trajectory times of the feature set, frames.
    times: Vec<usize>,
    frame: usize,
    inert: Inertializer,
    out: Vec<Transform>,
    sim_x: Vec3,
    sim_v: Vec3,
    sim_a: Vec3,
    sim_q: Quat,
    sim_w: Vec3,
    desired_q: Quat,
    last_search_velocity: Vec2,
    since_search: f32,
    since_transition: f32,
    prev_root: Transform,
    src: (Vec<Transform>, Vec<Vec3>, Vec<Vec3>),
    dst: (Vec<Transform>, Vec<Vec3>, Vec<Vec3>),
    query: Vec<f32>,
    /// Root translation and heading the last query was made from.
    query_root: (Vec3, Quat),
    query_frame: Option<usize>,
    best: Option<Match>,
    model: Vec<Affine3A>,
    lock: [FootLock; 2],
    /// The stick's integral (where the character is asked to be), as `quality` measures it.
    goal: Vec2,
    steps: usize,
}

impl Controller {
    /// A controller at `start` (x, z) facing `facing` (x, z) on the first candidate frame of the
    /// first candidate range; `position_gain` (1/s) pulls the simulated root toward the
    /// integral of the desired velocity (what [`Matcher::run`] uses for a stick; 0 for a path).
    pub fn new(
        m: &Matcher<'_>,
        start: Vec2,
        facing: Vec2,
        s: ControllerSettings,
        position_gain: f32,
    ) -> Result<Controller> {
        let (db, fs) = (m.db, m.features);
        if db.frames() == 0 || fs.spans.is_empty() {
            return Err(Error::invalid("motion database", "is empty"));
        }
        if !(start.is_finite() && facing.is_finite() && position_gain.is_finite()) {
            return Err(Error::invalid(
                "controller",
                "start, facing and gain must be finite",
            ));
        }
        let n = db.joints();
        let times: Vec<usize> = fs
            .set
            .terms
            .iter()
            .find_map(|t| match t {
                FeatureTerm::TrajectoryPosition { frames, .. }
                | FeatureTerm::TrajectoryDirection { frames, .. } => Some(frames.clone()),
                _ => None,
            })
            .unwrap_or_default();
        let frame = fs.spans[0].0;
        let start_root =
            Transform::from_translation_rotation(Vec3::new(start.x, 0.0, start.y), yaw(facing));
        let inert = Inertializer::new(n, s.inertialize_halflife, start_root, db.pose(frame)[0]);
        let mut out = db.pose(frame).to_vec();
        out[0] = start_root;
        let buffers = || {
            (
                vec![Transform::IDENTITY; n],
                vec![Vec3::ZERO; n],
                vec![Vec3::ZERO; n],
            )
        };
        Ok(Controller {
            gain: position_gain,
            times,
            frame,
            inert,
            sim_x: start_root.translation,
            sim_v: Vec3::ZERO,
            sim_a: Vec3::ZERO,
            sim_q: start_root.rotation,
            sim_w: Vec3::ZERO,
            desired_q: start_root.rotation,
            last_search_velocity: Vec2::ZERO,
            since_search: f32::INFINITY,
            since_transition: f32::INFINITY,
            prev_root: out[0],
            out,
            src: buffers(),
            dst: buffers(),
            query: vec![0.0; fs.dims],
            query_root: (start_root.translation, start_root.rotation),
            query_frame: None,
            best: None,
            model: vec![Affine3A::IDENTITY; n],
            lock: [FootLock::default(); 2],
            goal: start,
            steps: 0,
            s,
        })
    }

    /// The output local pose (joint 0, the simulation bone, in world space).
    pub fn pose(&self) -> &[Transform] {
        &self.out
    }

    /// The database frame playing.
    pub fn frame(&self) -> usize {
        self.frame
    }

    /// The character's root on the ground (x, z).
    pub fn root(&self) -> Vec2 {
        ground(self.out[0].translation)
    }

    /// The character's facing on the ground (unit x, z).
    pub fn facing(&self) -> Vec2 {
        ground(self.out[0].rotation * Vec3::Z).normalize_or(Vec2::Y)
    }

    /// The spring-simulated root on the ground (x, z).
    pub fn simulated(&self) -> Vec2 {
        ground(self.sim_x)
    }

    /// Steps taken.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// The last query (normalised features), all zeros before the first search.
    pub fn query(&self) -> &[f32] {
        &self.query
    }

    /// The root translation and heading the last query was made from (its features are in
    /// that frame: see [`Features::row_in_world`]).
    pub fn query_root(&self) -> (Vec3, Quat) {
        self.query_root
    }

    /// The frame playing when the last query was made (`None` when its range had ended).
    pub fn query_frame(&self) -> Option<usize> {
        self.query_frame
    }

    /// The last search's best frame and cost (`None` before the first search).
    pub fn best(&self) -> Option<Match> {
        self.best
    }

    /// Advances one database frame (1 / frame rate seconds) of `m` (the matcher the controller
    /// was made with) with the desired world velocity
    /// (x, z) in m/s: searches when due, transitions (inertialized) to a better frame, plays on,
    /// moves the simulated root and pulls the character toward it, locks the feet.
    pub fn step(&mut self, m: &Matcher<'_>, desired: Vec2) -> Result<StepInfo> {
        if !desired.is_finite() {
            return Err(Error::invalid(
                "desired velocity",
                format!("{desired} is not finite"),
            ));
        }
        let (db, fs) = (m.db, m.features);
        if fs.dims != self.query.len() || db.joints() != self.out.len() {
            return Err(Error::invalid(
                "controller",
                "stepped with another database than it was made with",
            ));
        }
        let s = &self.s;
        let dt = 1.0 / db.frame_rate;
        let gain = self.gain;
        let mut info = StepInfo {
            frame: self.frame,
            searched: false,
            transitioned: false,
            mismatch: false,
            contacts: [false; 2],
        };
        // The velocity the simulated root is driven toward: the stick's, plus a pull toward
        // the goal position (which moves on at the stick's velocity in the prediction).
        let command = |goal: Vec2, at: Vec3| -> Vec3 {
            let c = desired + gain * (goal - ground(at));
            Vec3::new(c.x, 0.0, c.y)
        };
        if desired.length() > 0.05 {
            self.desired_q = yaw(desired);
        }
        // Search.
        let range_end = db
            .range_of(self.frame)
            .map_or(db.frames(), |r| db.ranges[r].end);
        let at_end = self.frame + 1 >= range_end;
        let sharp = (desired - self.last_search_velocity).length() > s.sharp_change;
        if at_end
            || (self.since_transition >= s.search_interval - 1e-4
                && (self.since_search >= s.search_interval - 1e-4 || sharp))
        {
            self.since_search = 0.0;
            self.last_search_velocity = desired;
            info.searched = true;
            // Predicted trajectory from the spring, from the character's current root.
            let (mut px, mut pv, mut pa) = (self.sim_x, self.sim_v, self.sim_a);
            let (mut pq, mut pw) = (self.sim_q, self.sim_w);
            let mut positions = Vec::with_capacity(self.times.len());
            let mut dirs = Vec::with_capacity(self.times.len());
            let mut done = 0;
            let mut pgoal = self.goal;
            for &k in &self.times {
                for _ in done..k {
                    let c = command(pgoal, px);
                    character_update(&mut px, &mut pv, &mut pa, c, s.velocity_halflife, dt);
                    pgoal += desired * dt;
                    rotation_update(&mut pq, &mut pw, self.desired_q, s.rotation_halflife, dt);
                }
                done = k;
                // Relative to the simulated root, applied at the character's root.
                positions.push(px - self.sim_x + self.out[0].translation);
                dirs.push(pq * Vec3::Z);
            }
            let frame = self.frame;
            self.query
                .copy_from_slice(fs.row(frame.min(fs.frames() - 1)));
            let facing = ground(self.out[0].rotation * Vec3::Z).normalize_or(Vec2::Y);
            self.query_root = (self.out[0].translation, yaw(facing));
            fs.set_trajectory(
                self.out[0].translation,
                yaw(facing),
                &positions,
                &dirs,
                &mut self.query,
            );
            let current = if at_end {
                None
            } else {
                let row = fs.row(frame);
                let cost = crate::motion::search::cost(row, &self.query);
                Some(Match { frame, cost })
            };
            let best = m.index.search(fs, &self.query, current)?;
            self.query_frame = current.map(|m| m.frame);
            self.best = best;
            if s.verify {
                let oracle = brute_force(fs, &self.query, current)?;
                info.mismatch = oracle != best;
            }
            if let Some(m) = best {
                let same_clip =
                    db.range_of(m.frame) == db.range_of(frame) && m.frame.abs_diff(frame) < 20;
                if m.frame != frame && (!same_clip || at_end) {
                    let (src_l, src_v, src_w) = &mut self.src;
                    let (dst_l, dst_v, dst_w) = &mut self.dst;
                    pose_state(db, frame, src_l, src_v, src_w);
                    pose_state(db, m.frame, dst_l, dst_v, dst_w);
                    let root_v = (self.out[0].translation - self.prev_root.translation) / dt;
                    let root_w =
                        angular_velocity(self.prev_root.rotation, self.out[0].rotation, dt);
                    self.inert.transition(
                        &PoseState {
                            local: src_l,
                            velocity: src_v,
                            angular: src_w,
                        },
                        &PoseState {
                            local: dst_l,
                            velocity: dst_v,
                            angular: dst_w,
                        },
                        &self.out,
                        root_v,
                        root_w,
                    )?;
                    self.frame = m.frame;
                    self.since_transition = 0.0;
                    info.transitioned = true;
                }
            }
        }
        // Advance the animation and the simulated root.
        let range_end = db
            .range_of(self.frame)
            .map_or(db.frames(), |r| db.ranges[r].end);
        if self.frame + 1 < range_end {
            self.frame += 1;
        }
        let frame = self.frame;
        self.prev_root = self.out[0];
        let prev_root = self.prev_root;
        self.inert.update(db.pose(frame), dt, &mut self.out)?;
        let c = command(self.goal, self.sim_x);
        character_update(
            &mut self.sim_x,
            &mut self.sim_v,
            &mut self.sim_a,
            c,
            s.velocity_halflife,
            dt,
        );
        self.goal += desired * dt;
        rotation_update(
            &mut self.sim_q,
            &mut self.sim_w,
            self.desired_q,
            s.rotation_halflife,
            dt,
        );
        let (sim_x, sim_q) = (self.sim_x, self.sim_q);
        let out = &mut self.out;
        // Pull the character toward the simulated root, limited by its own speed.
        let base = self.inert.base();
        let speed = (out[0].translation - prev_root.translation).length() / dt;
        let diff = Vec3::new(
            sim_x.x - out[0].translation.x,
            0.0,
            sim_x.z - out[0].translation.z,
        );
        let pull = diff * (1.0 - (-std::f32::consts::LN_2 * dt / s.adjust_halflife).exp());
        let pull = pull.clamp_length_max(s.adjust_ratio * speed.max(0.1) * dt);
        let turn = crate::motion::spring::quat_abs((sim_q * out[0].rotation.inverse()).normalize());
        let turn_angle = 2.0 * turn.w.clamp(-1.0, 1.0).acos();
        let fraction = 1.0 - (-std::f32::consts::LN_2 * dt / s.adjust_halflife).exp();
        // Turned at most by the ratio of the character's own turning speed (plus 0.1 rad/s).
        let spin = angular_velocity(prev_root.rotation, out[0].rotation, dt).length();
        let max_turn = s.adjust_ratio * (spin + 0.1) * dt;
        let wanted = turn_angle * fraction;
        let f = if wanted > max_turn && wanted > 0.0 {
            fraction * max_turn / wanted
        } else {
            fraction
        };
        let turn_step = Quat::IDENTITY.slerp(turn, f);
        let mut moved = Transform {
            translation: base.translation + pull,
            rotation: (turn_step * base.rotation).normalize(),
            scale: base.scale,
        };
        // Clamp to the simulated root.
        let root_after = moved.translation + (out[0].translation - base.translation);
        let gap = Vec3::new(root_after.x - sim_x.x, 0.0, root_after.z - sim_x.z);
        if gap.length() > s.clamp_distance {
            moved.translation -= gap - gap.normalize() * s.clamp_distance;
        }
        let delta_t = moved.translation - base.translation;
        let delta_q = moved.rotation * base.rotation.inverse();
        self.inert.set_base(moved);
        out[0].translation += delta_t;
        out[0].rotation = (delta_q * out[0].rotation).normalize();
        // Foot locking.
        let contacts = db.contacts[frame];
        if s.foot_lock {
            let model = &mut self.model;
            local_to_model(&db.skeleton, out, model)?;
            for ((l, &[up, knee, ankle, toe]), &contact) in
                self.lock.iter_mut().zip(&db.roles.legs).zip(&contacts)
            {
                let toe_at = Vec3::from(model[toe].translation);
                if contact {
                    if !l.locked {
                        l.locked = true;
                        l.position = toe_at + l.offset;
                    }
                    let new_offset = l.position - toe_at;
                    l.velocity = (new_offset - l.offset) / dt;
                    l.offset = new_offset;
                    if l.offset.length() > 0.25 {
                        l.locked = false;
                    }
                } else {
                    l.locked = false;
                    decay_spring_exact(&mut l.offset, &mut l.velocity, s.unlock_halflife, dt);
                }
                if l.offset.length() > 1e-5 {
                    let job = TwoBoneJob {
                        start: model[up],
                        mid: model[knee],
                        end: model[ankle],
                        target: Vec3A::from(Vec3::from(model[ankle].translation) + l.offset),
                        settings: TwoBoneSettings {
                            soft_start: 0.98,
                            ..Default::default()
                        },
                        mid_axis: None,
                    };
                    if let Ok(c) = two_bone(&job) {
                        out[up].rotation = (out[up].rotation * c.start).normalize();
                        out[knee].rotation = (out[knee].rotation * c.mid).normalize();
                        local_to_model(&db.skeleton, out, model)?;
                    }
                }
            }
        }
        self.since_search += dt;
        self.since_transition += dt;
        self.steps += 1;
        info.frame = frame;
        info.contacts = contacts;
        Ok(info)
    }
}

#[derive(Clone, Copy, Debug, Default)]
struct FootLock {
    locked: bool,
    position: Vec3,
    offset: Vec3,
    velocity: Vec3,
}
