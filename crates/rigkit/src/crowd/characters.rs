//! Crowds of animated characters: every agent drives one instance of a character playing its
//! walk cycle at the rate that matches the agent's speed (stride matching), facing its velocity
//! smoothed, with each foot held where it landed by two-bone IK while the clip says it is on
//! the ground.
//!
//! [`Gait::measure`] reads what the walk clip says once: when each foot is down (low in its
//! vertical range), the speed at which a planted foot moves backward under the body (the speed
//! the clip walks at when played at rate 1) and the direction the character faces. A
//! [`CrowdAnimator`] then advances every character per frame from its agent's position and
//! velocity: clip time `+= dt · speed / (gait speed · scale)`, sample, FK, foot locks, FK again,
//! skinning palette. Agents move on the crowd plane `(x, y)`; characters stand in a Y-up world
//! at `(x, 0, -y)` (the plane seen from above, +y away from the viewer).
//!
//! Characters are independent of one another, so the result does not depend on the number of
//! threads; the animator runs on one.

use glam::{Affine3A, Quat, Vec2, Vec3};

use crate::anim::SamplingCache;
use crate::asset::Asset;
use crate::error::{Error, Result};
use crate::ik::foot_planting::{FootPlanter, Leg};
use crate::math::Transform;
use crate::motion::spring::decay_spring_exact;
use crate::pose::{local_to_model, rest_model_pose};
use crate::skin::palette;

/// Samples per cycle at which [`Gait::measure`] reads the clip.
const SAMPLES: usize = 128;

/// A pedestrian's hip height for the crowds' pedestrian radius of 0.3 m (m): the scale that
/// fits a character to an agent makes its hips this high per 0.3 m of radius.
const PEDESTRIAN_HIP_HEIGHT: f32 = 0.9;

/// What a character's walk clip says about its walking, in the character's model space.
#[derive(Clone, Debug)]
pub struct Gait {
    /// The walk clip (index into the asset's clips).
    pub clip: usize,
    /// The two legs, left then right as found.
    pub legs: [Leg; 2],
    /// The joint whose horizontal position is the character's body (the legs' common parent).
    pub pelvis: usize,
    /// Ground speed of the clip played at rate 1 (model units per second): the mean speed at
    /// which a planted foot moves backward.
    pub speed: f32,
    /// Unit horizontal direction the character walks toward (model space).
    pub forward: Vec3,
    /// Height of the hips above the lowest foot in the rest pose (model units).
    pub hip_height: f32,
    /// Whether each foot is down at each of [`SAMPLES`] times over the cycle.
    contacts: [Vec<bool>; 2],
    start: f32,
    duration: f32,
}

impl Gait {
    /// Measures the walk clip `clip` of `asset` with the legs found by name (see
    /// [`find_legs`]). Errors when the clip is empty, moves the body along (an in-place walk is
    /// expected) or keeps a foot down all the time.
    pub fn measure(asset: &Asset, clip: usize) -> Result<Gait> {
        let legs = find_legs(asset)?;
        let c = asset.clips.get(clip).ok_or_else(|| {
            Error::format(
                &asset.source,
                format!("clip {clip}"),
                format!("no such clip (the file has {})", asset.clips.len()),
            )
        })?;
        let (start, duration) = (c.start(), c.duration());
        let element = || format!("clip '{}'", c.name);
        if duration.is_nan() || duration <= 0.0 {
            return Err(Error::format(&asset.source, element(), "has no duration"));
        }
        let sk = &asset.skeleton;
        let pelvis = sk.parent(legs[0].hip).unwrap_or(legs[0].hip);
        let mut pose = sk.rest_pose().to_vec();
        let mut model = vec![Affine3A::IDENTITY; sk.len()];
        let mut cache = SamplingCache::new(c);
        let mut feet = [Vec::new(), Vec::new()];
        let mut body = Vec::new();
        let dt = duration / SAMPLES as f32;
        for k in 0..=SAMPLES {
            c.sample(start + k as f32 * dt, &mut cache, &mut pose)?;
            local_to_model(sk, &pose, &mut model)?;
            for (f, leg) in feet.iter_mut().zip(&legs) {
                f.push(Vec3::from(model[leg.ankle].translation));
            }
            body.push(Vec3::from(model[pelvis].translation));
        }
        let flat = |v: Vec3| Vec3::new(v.x, 0.0, v.z);
        // A foot is down in the lowest fifth of its vertical range.
        let contacts = feet.clone().map(|f| {
            let lo = f.iter().map(|p| p.y).fold(f32::INFINITY, f32::min);
            let hi = f.iter().map(|p| p.y).fold(f32::NEG_INFINITY, f32::max);
            let cut = lo + 0.2 * (hi - lo);
            f[..SAMPLES]
                .iter()
                .map(|p| p.y <= cut)
                .collect::<Vec<bool>>()
        });
        // The planted feet's mean velocity, relative to the body: backward at the walk speed.
        let mut sum = Vec3::ZERO;
        let mut count = 0usize;
        for (f, flags) in feet.iter().zip(&contacts) {
            for k in 0..SAMPLES {
                if flags[k] && flags[(k + 1) % SAMPLES] {
                    sum += flat((f[k + 1] - body[k + 1]) - (f[k] - body[k])) / dt;
                    count += 1;
                }
            }
        }
        let all_down = contacts.iter().any(|c| c.iter().all(|&d| d));
        if count == 0 || all_down {
            return Err(Error::format(
                &asset.source,
                element(),
                "is not a walk: a foot never or always touches the ground",
            ));
        }
        let back = sum / count as f32;
        let speed = back.length();
        let travel = flat(body[SAMPLES] - body[0]).length();
        if speed <= 0.0 || travel > 0.25 * speed * duration {
            return Err(Error::format(
                &asset.source,
                element(),
                format!(
                    "moves its body {travel:.3} units over the cycle: an in-place walk is expected"
                ),
            ));
        }
        let rest = rest_model_pose(sk);
        let foot_y = rest[legs[0].ankle]
            .translation
            .y
            .min(rest[legs[1].ankle].translation.y);
        let hip_height = rest[legs[0].hip].translation.y - foot_y;
        if hip_height.is_nan() || hip_height <= 0.0 {
            return Err(Error::format(
                &asset.source,
                element(),
                "the hips are not above the feet in the rest pose (Y up expected)",
            ));
        }
        Ok(Gait {
            clip,
            legs,
            pelvis,
            speed,
            forward: -back / speed,
            hip_height,
            contacts,
            start,
            duration,
        })
    }

    /// Length of the cycle, s.
    pub fn duration(&self) -> f32 {
        self.duration
    }

    /// Whether foot `leg` is down at clip time `time` (any time; the cycle wraps).
    pub fn contact(&self, leg: usize, time: f32) -> bool {
        let u = ((time - self.start) / self.duration).rem_euclid(1.0);
        let k = ((u * SAMPLES as f32) as usize).min(SAMPLES - 1);
        self.contacts[leg][k]
    }

    /// Fraction of the cycle foot `leg` is down.
    pub fn duty(&self, leg: usize) -> f32 {
        self.contacts[leg].iter().filter(|&&c| c).count() as f32 / SAMPLES as f32
    }

    /// The uniform scale that fits the character to an agent of `radius` (crowd units): hips
    /// [`PEDESTRIAN_HIP_HEIGHT`] high per 0.3 of radius.
    pub fn scale_for(&self, radius: f32) -> f32 {
        radius / 0.3 * PEDESTRIAN_HIP_HEIGHT / self.hip_height
    }
}

/// The two legs of a character: each joint named `foot` (any case, not an IK or control
/// helper) whose parent and grandparent make the knee and the hip, left (`l`/`left` in the
/// name) first. Errors unless exactly two are found.
pub fn find_legs(asset: &Asset) -> Result<[Leg; 2]> {
    let sk = &asset.skeleton;
    let mut legs = Vec::new();
    for j in 0..sk.len() {
        let name = sk.name(j).to_ascii_lowercase();
        if !name.contains("foot") || name.contains("ik") || name.contains("control") {
            continue;
        }
        if let Some(knee) = sk.parent(j) {
            if let Some(hip) = sk.parent(knee) {
                legs.push((
                    name,
                    Leg {
                        hip,
                        knee,
                        ankle: j,
                    },
                ));
            }
        }
    }
    if legs.len() != 2 {
        return Err(Error::format(
            &asset.source,
            "skeleton",
            format!(
                "found {} joints named 'foot' with a knee and a hip above, need 2",
                legs.len()
            ),
        ));
    }
    let left = |n: &str| n.ends_with(".l") || n.ends_with("_l") || n.contains("left");
    if left(&legs[1].0) && !left(&legs[0].0) {
        legs.swap(0, 1);
    }
    Ok([legs[0].1, legs[1].1])
}

/// One foot's lock between frames (world frame): the foot is shown at the animated ankle plus
/// `offset`. While it is held, the offset is the lock minus the animated ankle; once let go,
/// the offset decays to zero on a critically damped spring that starts with the velocity the
/// offset had (inertialization), so the foot leaves its lock without a jump.
#[derive(Clone, Copy, Debug, Default)]
struct FootLock {
    /// Where the foot is held, while it is down and held.
    at: Option<Vec3>,
    /// Shown ankle minus animated ankle.
    offset: Vec3,
    /// Rate of change of `offset`, per second.
    velocity: Vec3,
    /// Let go while still down (the leg could not reach): the offset decays until it is small,
    /// then the foot is held again where it is shown.
    replant: bool,
}

/// One character's state between frames.
#[derive(Clone, Copy, Debug)]
struct Walker {
    /// Clip time.
    time: f32,
    /// Unit direction faced on the crowd plane.
    facing: Vec2,
    /// Each foot's lock.
    locks: [FootLock; 2],
}

/// Per-character choices made once: scale and where in the cycle it starts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Variation {
    /// Uniform scale of the character (see [`Gait::scale_for`]).
    pub scale: f32,
    /// Clip time at the start, s.
    pub offset: f32,
}

/// Settings of a [`CrowdAnimator`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AnimatorSettings {
    /// Time constant of the facing's approach to the velocity's direction, s.
    pub facing_time: f32,
    /// Largest turning rate of the facing, rad/s.
    pub max_turn: f32,
    /// Below this speed (crowd units/s) the facing holds.
    pub min_speed: f32,
    /// Hold planted feet with two-bone IK (otherwise they follow the clip).
    pub foot_lock: bool,
    /// A lock farther than this fraction of the hip height from the animated foot is let go
    /// (the leg could not reach it) and taken again once the foot has moved back near the
    /// animated one (the re-plant). 0.5: on the pedestrian circle of 100
    /// (tests/crowd_characters.rs) planted feet slide 16.0 mm a frame on average (16.2 mm
    /// when a let-go foot snapped to the animation); 0.35 gave 21.4 mm, 0.8 gave 9.6 mm with
    /// legs stretched well past the clip's stride, 1.2 gave 4.2 mm (all before the re-plant).
    pub release: f32,
    /// Halflife of the spring that takes a let-go foot from its lock to the animated foot, s
    /// (when the clip lifts it, or in a re-plant). 0.1: on the pedestrian circle of 100 no
    /// ankle moves more than 0.243 m in a frame (the clip's own largest step walking straight
    /// at 1.3 m/s is 0.150 m); snapping in one frame (halflife 1e-6) moved one 0.694 m.
    pub release_halflife: f32,
    /// A re-planting foot is held again once it is within this fraction of the hip height of
    /// the animated foot.
    pub replant: f32,
    /// Largest playback rate.
    pub max_rate: f32,
}

impl Default for AnimatorSettings {
    fn default() -> Self {
        AnimatorSettings {
            facing_time: 0.15,
            max_turn: 6.0,
            min_speed: 0.05,
            foot_lock: true,
            release: 0.5,
            release_halflife: 0.1,
            replant: 0.05,
            max_rate: 3.0,
        }
    }
}

/// What one frame of a [`CrowdAnimator`] wrote, per character, in the world frame.
#[derive(Clone, Debug, Default)]
pub struct CrowdFrame {
    /// Each character's root placement (scale, facing, position on the ground).
    pub roots: Vec<Affine3A>,
    /// Each character's ankles after the foot locks.
    pub feet: Vec<[Vec3; 2]>,
    /// Whether each foot is down this frame (the clip's contact at the character's time).
    pub contacts: Vec<[bool; 2]>,
    /// Each character's pelvis.
    pub pelvis: Vec<Vec3>,
    /// Each character's clip time.
    pub times: Vec<f32>,
    /// Skinning palettes of the asset's first skin, model space, `skin.len()` per character.
    pub palettes: Vec<Affine3A>,
    /// Each character's local pose after the foot locks, `skeleton.len()` joints per character.
    pub locals: Vec<Transform>,
}

/// Plays one character's walk on every agent of a crowd.
pub struct CrowdAnimator<'a> {
    asset: &'a Asset,
    gait: Gait,
    settings: AnimatorSettings,
    variations: Vec<Variation>,
    walkers: Vec<Walker>,
    pose: Vec<Transform>,
    model: Vec<Affine3A>,
    /// One key cursor set per character: each plays at its own time, so a shared one would
    /// search from another character's keys every time.
    caches: Vec<SamplingCache>,
    planter: FootPlanter,
    /// The frame written by the last [`CrowdAnimator::update`].
    pub frame: CrowdFrame,
}

/// Direction `d` on the crowd plane as a world vector (Y up, plane `y` toward -Z).
fn world_dir(d: Vec2) -> Vec3 {
    Vec3::new(d.x, 0.0, -d.y)
}

impl<'a> CrowdAnimator<'a> {
    /// An animator for one character per variation, facing `facing[i]` at the start (unit
    /// vectors on the crowd plane). Errors when the asset has no skin or the lengths differ.
    pub fn new(
        asset: &'a Asset,
        gait: Gait,
        settings: AnimatorSettings,
        variations: Vec<Variation>,
        facing: &[Vec2],
    ) -> Result<CrowdAnimator<'a>> {
        crate::error::check_len("facings", facing.len(), variations.len())?;
        if asset.skins.is_empty() {
            return Err(Error::format(&asset.source, "skins", "the file has none"));
        }
        if let Some(v) = variations
            .iter()
            .find(|v| !(v.scale > 0.0 && v.scale.is_finite() && v.offset.is_finite()))
        {
            return Err(Error::invalid(
                "character variation",
                format!(
                    "scale {} and offset {} must be finite, scale positive",
                    v.scale, v.offset
                ),
            ));
        }
        let clip = &asset.clips[gait.clip];
        let walkers = variations
            .iter()
            .zip(facing)
            .map(|(v, &f)| Walker {
                time: clip.wrap_time(gait.start + v.offset),
                facing: f.try_normalize().unwrap_or(Vec2::X),
                locks: [FootLock::default(); 2],
            })
            .collect();
        let sk = &asset.skeleton;
        Ok(CrowdAnimator {
            planter: FootPlanter::new(sk, &gait.legs)?,
            caches: vec![SamplingCache::new(clip); variations.len()],
            asset,
            gait,
            settings,
            variations,
            walkers,
            pose: sk.rest_pose().to_vec(),
            model: vec![Affine3A::IDENTITY; sk.len()],
            frame: CrowdFrame::default(),
        })
    }

    /// The gait the characters walk with.
    pub fn gait(&self) -> &Gait {
        &self.gait
    }

    /// Number of characters.
    pub fn len(&self) -> usize {
        self.walkers.len()
    }

    /// Whether there are no characters.
    pub fn is_empty(&self) -> bool {
        self.walkers.is_empty()
    }

    /// Animates one crowd step from `before` to `after` (positions at its start and end, `dt`
    /// s apart) in `frames` frames on positions interpolated between the two, at the step's
    /// velocity; calls `each` after every frame with the positions it was animated to.
    pub fn follow_step(
        &mut self,
        before: &[Vec2],
        after: &[Vec2],
        dt: f32,
        frames: usize,
        mut each: impl FnMut(&CrowdFrame, &[Vec2]),
    ) -> Result<()> {
        crate::error::check_len("positions after the step", after.len(), before.len())?;
        if frames == 0 || dt.is_nan() || dt <= 0.0 {
            return Err(Error::invalid(
                "crowd animation",
                format!("{frames} frames over a step of {dt} s: need at least one frame and a positive step"),
            ));
        }
        let velocity: Vec<Vec2> = before
            .iter()
            .zip(after)
            .map(|(a, b)| (*b - *a) / dt)
            .collect();
        let mut p = before.to_vec();
        for f in 1..=frames {
            let u = f as f32 / frames as f32;
            for (q, (a, b)) in p.iter_mut().zip(before.iter().zip(after)) {
                *q = a.lerp(*b, u);
            }
            self.update(dt / frames as f32, &p, &velocity)?;
            each(&self.frame, &p);
        }
        Ok(())
    }

    /// Advances every character by `dt` seconds to its agent at `position[i]` moving at
    /// `velocity[i]` (crowd plane), and writes [`CrowdAnimator::frame`].
    pub fn update(&mut self, dt: f32, position: &[Vec2], velocity: &[Vec2]) -> Result<()> {
        let n = self.walkers.len();
        crate::error::check_len("positions", position.len(), n)?;
        crate::error::check_len("velocities", velocity.len(), n)?;
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(Error::invalid(
                "frame time",
                format!("{dt} must be positive"),
            ));
        }
        let asset = self.asset;
        let sk = &asset.skeleton;
        let skin = &asset.skins[0];
        let clip = &asset.clips[self.gait.clip];
        let s = &self.settings;
        let f = &mut self.frame;
        f.roots.resize(n, Affine3A::IDENTITY);
        f.feet.resize(n, [Vec3::ZERO; 2]);
        f.contacts.resize(n, [false; 2]);
        f.pelvis.resize(n, Vec3::ZERO);
        f.times.resize(n, 0.0);
        f.palettes.resize(n * skin.len(), Affine3A::IDENTITY);
        let joints = sk.len();
        f.locals.resize(n * joints, Transform::IDENTITY);
        let follow = 1.0 - (-dt / s.facing_time).exp();
        let max_turn = s.max_turn * dt;
        for i in 0..n {
            let w = &mut self.walkers[i];
            let var = self.variations[i];
            let (p, v) = (position[i], velocity[i]);
            let speed = v.length();
            // Stride matching: the planted foot moves back under the body as fast as the agent
            // moves forward.
            let rate = (speed / (self.gait.speed * var.scale)).min(s.max_rate);
            w.time = clip.wrap_time(w.time + rate * dt);
            if speed > s.min_speed {
                let turn = w.facing.angle_to(v / speed);
                let turn = (turn * follow).clamp(-max_turn, max_turn);
                w.facing = Vec2::from_angle(turn).rotate(w.facing).normalize();
            }
            let yaw = Quat::from_rotation_arc(self.gait.forward, world_dir(w.facing));
            let root = Affine3A::from_scale_rotation_translation(
                Vec3::splat(var.scale),
                yaw,
                Vec3::new(p.x, 0.0, -p.y),
            );
            self.pose.copy_from_slice(sk.rest_pose());
            clip.sample(w.time, &mut self.caches[i], &mut self.pose)?;
            local_to_model(sk, &self.pose, &mut self.model)?;
            let contact = [self.gait.contact(0, w.time), self.gait.contact(1, w.time)];
            if s.foot_lock {
                let to_model = root.inverse();
                let hips = self.gait.hip_height * var.scale;
                let (reach, settle) = (s.release * hips, s.replant * hips);
                let mut targets = [None; 2];
                let mut any = false;
                for (leg, l) in w.locks.iter_mut().enumerate() {
                    let ankle = Vec3::from(self.model[self.gait.legs[leg].ankle].translation);
                    let here = root.transform_point3(ankle);
                    if contact[leg] && !l.replant {
                        // Down: held where it is shown when it lands (the offset left by an
                        // earlier release, if it is still fading).
                        let at = *l.at.get_or_insert(here + l.offset);
                        let offset = at - here;
                        l.velocity = (offset - l.offset) / dt;
                        l.offset = offset;
                        if offset.length() > reach {
                            l.at = None;
                            l.replant = true;
                        }
                    } else {
                        l.at = None;
                        l.replant &= contact[leg];
                        decay_spring_exact(&mut l.offset, &mut l.velocity, s.release_halflife, dt);
                        if l.replant && l.offset.length() <= settle {
                            l.replant = false;
                        }
                    }
                    if l.at.is_some() || l.offset.length_squared() > 1e-6 * hips * hips {
                        targets[leg] = Some(to_model.transform_point3(here + l.offset));
                        any = true;
                    } else {
                        l.offset = Vec3::ZERO;
                        l.velocity = Vec3::ZERO;
                    }
                }
                if any {
                    self.planter.apply(sk, &mut self.pose, &targets)?;
                    local_to_model(sk, &self.pose, &mut self.model)?;
                }
            }
            for (leg, out) in f.feet[i].iter_mut().enumerate() {
                let ankle = Vec3::from(self.model[self.gait.legs[leg].ankle].translation);
                *out = root.transform_point3(ankle);
            }
            f.pelvis[i] =
                root.transform_point3(Vec3::from(self.model[self.gait.pelvis].translation));
            f.contacts[i] = contact;
            f.locals[i * joints..(i + 1) * joints].copy_from_slice(&self.pose);
            f.roots[i] = root;
            f.times[i] = w.time;
            let k = skin.len();
            palette(skin, &self.model, &mut f.palettes[i * k..(i + 1) * k])?;
        }
        Ok(())
    }
}

/// Foot sliding and body placement over the frames of a crowd's animation.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SlideStats {
    /// Sum of the ankles' horizontal moves over frames a foot was down in this and the last.
    pub slide_sum: f64,
    /// Number of such foot-frames.
    pub contact_frames: u64,
    /// Largest horizontal move of a planted foot in one frame.
    pub slide_max: f32,
    /// Largest move of an ankle in one frame, planted or not (3D).
    pub step_max: f32,
    /// Largest horizontal distance from a character's pelvis to its agent.
    pub body_offset_max: f32,
    /// Sum of those distances, and their count, for the mean.
    body_offset_sum: f64,
    frames: u64,
    last: Vec<([Vec3; 2], [bool; 2])>,
}

impl SlideStats {
    /// Reads one frame, with the agents' positions it was animated to.
    // The frame's four arrays, the last frame's and the positions are indexed together.
    #[allow(clippy::needless_range_loop)]
    pub fn observe(&mut self, frame: &CrowdFrame, position: &[Vec2]) {
        let first = self.last.is_empty();
        self.last
            .resize(frame.feet.len(), ([Vec3::ZERO; 2], [false; 2]));
        for i in 0..frame.feet.len() {
            let (feet, contact) = (frame.feet[i], frame.contacts[i]);
            let (last_feet, last_contact) = self.last[i];
            for leg in 0..2 {
                if !first {
                    self.step_max = self.step_max.max(feet[leg].distance(last_feet[leg]));
                }
                if !first && contact[leg] && last_contact[leg] {
                    let d = feet[leg] - last_feet[leg];
                    let h = Vec2::new(d.x, d.z).length();
                    self.slide_sum += h as f64;
                    self.slide_max = self.slide_max.max(h);
                    self.contact_frames += 1;
                }
            }
            self.last[i] = (feet, contact);
            let b = frame.pelvis[i];
            let off = Vec2::new(b.x, -b.z).distance(position[i]);
            self.body_offset_max = self.body_offset_max.max(off);
            self.body_offset_sum += off as f64;
            self.frames += 1;
        }
    }

    /// Mean horizontal move of a planted foot per frame.
    pub fn slide_mean(&self) -> f32 {
        (self.slide_sum / self.contact_frames.max(1) as f64) as f32
    }

    /// Mean horizontal distance from a character's pelvis to its agent.
    pub fn body_offset_mean(&self) -> f32 {
        (self.body_offset_sum / self.frames.max(1) as f64) as f32
    }
}

/// An animator's frames kept for export ([`crate::io::gltf::crowd_to_glb`]): per frame, each
/// character's root placement and the local rotations and translations of the joints its walk
/// animates.
#[derive(Clone, Debug, Default)]
pub struct Recording {
    /// The joints whose rotations are kept.
    pub rotated: Vec<usize>,
    /// The joints whose translations are kept.
    pub translated: Vec<usize>,
    /// Root placements, characters per frame.
    pub roots: Vec<Affine3A>,
    /// Rotations, `characters × rotated.len()` per frame.
    pub rotations: Vec<Quat>,
    /// Translations, `characters × translated.len()` per frame.
    pub translations: Vec<Vec3>,
    /// Frames kept.
    pub frames: usize,
}

impl Recording {
    /// A recording of the joints `asset`'s clip `clip` animates.
    pub fn new(asset: &Asset, clip: usize) -> Recording {
        let (rotated, translated) = crate::io::gltf::animated_joints(asset, &[clip]);
        Recording {
            rotated,
            translated,
            ..Default::default()
        }
    }

    /// Keeps one frame.
    pub fn push(&mut self, frame: &CrowdFrame) {
        let n = frame.roots.len();
        let joints = frame.locals.len() / n.max(1);
        self.roots.extend_from_slice(&frame.roots);
        for i in 0..n {
            let pose = &frame.locals[i * joints..(i + 1) * joints];
            self.rotations
                .extend(self.rotated.iter().map(|&j| pose[j].rotation));
            self.translations
                .extend(self.translated.iter().map(|&j| pose[j].translation));
        }
        self.frames += 1;
    }

    /// The recording as the crowd export's input, frames `frame_time` s apart.
    pub fn bake(&self, frame_time: f32) -> crate::io::gltf::CrowdBake<'_> {
        crate::io::gltf::CrowdBake {
            instances: self.roots.len() / self.frames.max(1),
            frame_time,
            roots: &self.roots,
            rotated: &self.rotated,
            translated: &self.translated,
            rotations: &self.rotations,
            translations: &self.translations,
        }
    }
}
