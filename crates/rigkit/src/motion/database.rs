//! The motion database: clips resampled to one rate, optionally mirrored, with a simulation bone
//! as joint 0, per-frame world positions and velocities, foot contacts, and ranges.
//!
//! Frame `f` of joint `j` is at index `f * joints + j` of every per-joint array. Joint 0 is the
//! simulation bone: the ground projection of the hips, smoothed, turned about Y to the smoothed
//! heading (the hips' side vector crossed with up). Its local transform is its world transform;
//! the source's roots become its children, their local transforms expressed relative to it
//! (Holden's construction in `generate_database.py`). Each range is one clip (or its mirror):
//! velocities, contacts, smoothing and searches never cross a range's ends.

use glam::{Affine3A, Quat, Vec3};

use crate::anim::{Clip, SamplingCache};
use crate::error::{Error, Result};
use crate::math::Transform;
use crate::motion::mirror::{mirror_map, mirror_pose};
use crate::pose::local_to_model;
use crate::skeleton::{JointDef, Skeleton};

/// One clip for [`Database::build`]: its skeleton, the clip, a name and tags.
#[derive(Clone, Copy, Debug)]
pub struct ClipSource<'a> {
    /// Name of the clip.
    pub name: &'a str,
    /// The skeleton the clip animates.
    pub skeleton: &'a Skeleton,
    /// The clip.
    pub clip: &'a Clip,
    /// Labels copied onto the clip's range (and its mirror's): walk, run, idle, turn, ...
    pub tags: &'a [String],
}

/// How [`Database::build`] samples and labels.
#[derive(Clone, Debug)]
pub struct BuildOptions {
    /// Frames per second of the database (60 in Holden's reference).
    pub frame_rate: f32,
    /// Also store every clip mirrored left to right (a second range per clip).
    pub mirror: bool,
    /// A foot is in contact when its contact joint moves slower than this, m/s.
    pub contact_speed: f32,
    /// Width (odd, frames) of the majority filter over the raw contact flags.
    pub contact_filter: usize,
    /// Standard deviation of the Gaussian smoothing of the simulation bone's position, seconds.
    pub position_smoothing: f32,
    /// Standard deviation of the Gaussian smoothing of its heading, seconds.
    pub heading_smoothing: f32,
}

impl Default for BuildOptions {
    fn default() -> Self {
        BuildOptions {
            frame_rate: 60.0,
            mirror: false,
            contact_speed: 0.15,
            contact_filter: 5,
            position_smoothing: 0.1,
            heading_smoothing: 0.2,
        }
    }
}

/// A run of consecutive frames from one clip: `start..end` (end exclusive).
#[derive(Clone, Debug, PartialEq)]
pub struct Range {
    /// Name of the range (its clip's).
    pub name: String,
    /// First frame of the range.
    pub start: usize,
    /// One past the last frame of the range.
    pub end: usize,
    /// Whether the range is a mirrored copy.
    pub mirrored: bool,
    /// Tags of the range.
    pub tags: Vec<String>,
}

impl Range {
    /// Number of frames in the range.
    pub fn len(&self) -> usize {
        self.end - self.start
    }

    /// Whether the range holds no frame.
    pub fn is_empty(&self) -> bool {
        self.end == self.start
    }
}

/// Joints the features, contacts and foot locking use, as indices into the database skeleton.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Roles {
    /// The hips joint.
    pub hips: usize,
    /// Upper leg, knee, ankle and toe (contact joint) of the left then the right leg.
    pub legs: [[usize; 4]; 2],
}

/// Recorded motion at one frame rate, ready for features and search. See the module doc.
#[derive(Clone, Debug)]
pub struct Database {
    /// The source skeleton with the simulation bone added as joint 0.
    pub skeleton: Skeleton,
    /// Frames per second.
    pub frame_rate: f32,
    /// Local transforms, `frames * joints`.
    pub local: Vec<Transform>,
    /// World positions, `frames * joints`.
    pub positions: Vec<Vec3>,
    /// World velocities (central differences inside a range), `frames * joints`, m/s.
    pub velocities: Vec<Vec3>,
    /// Per frame, whether the left and right foot are in contact.
    pub contacts: Vec<[bool; 2]>,
    /// The clips' frame ranges.
    pub ranges: Vec<Range>,
    /// The joints the features read.
    pub roles: Roles,
}

/// Name of the simulation bone (joint 0).
pub const SIMULATION: &str = "Simulation";

impl Database {
    /// Number of frames.
    pub fn frames(&self) -> usize {
        self.contacts.len()
    }

    /// Number of joints (the simulation bone included).
    pub fn joints(&self) -> usize {
        self.skeleton.len()
    }

    /// The local pose of frame `f`.
    pub fn pose(&self, f: usize) -> &[Transform] {
        let j = self.joints();
        &self.local[f * j..(f + 1) * j]
    }

    /// The source skeleton, without the simulation bone (joint `j + 1` of the database is its
    /// joint `j`), and `poses` (`frames * joints` local transforms of the database skeleton, as
    /// a run or [`Database::pose`] gives them) moved onto it: each source root's local transform
    /// becomes the simulation bone's times its own, so the world pose is unchanged. This is the
    /// motion as the clips' own skeleton plays it, for retargeting or export.
    pub fn source_motion(&self, poses: &[Transform]) -> Result<(Skeleton, Vec<Transform>)> {
        let n = self.joints();
        if n < 2 || !poses.len().is_multiple_of(n) {
            return Err(Error::invalid(
                "poses",
                format!(
                    "{} transforms is not a whole number of {n}-joint poses",
                    poses.len()
                ),
            ));
        }
        let joints = (1..n)
            .map(|j| JointDef {
                name: self.skeleton.name(j).to_string(),
                parent: self.skeleton.parent(j).filter(|&p| p > 0).map(|p| p - 1),
                rest: self.skeleton.rest_pose()[j],
            })
            .collect();
        let skeleton = Skeleton::new(joints)?;
        if (1..n).any(|j| skeleton.name(j - 1) != self.skeleton.name(j)) {
            return Err(Error::invalid(
                "skeleton",
                "joint order changed without the simulation bone",
            ));
        }
        let mut out = Vec::with_capacity(poses.len() / n * (n - 1));
        for p in poses.chunks_exact(n) {
            for j in 1..n {
                out.push(if self.skeleton.parent(j) == Some(0) {
                    p[0].mul_transform(&p[j])
                } else {
                    p[j]
                });
            }
        }
        Ok((skeleton, out))
    }

    /// Per range, whether it carries one of `tags` (every range when `tags` is empty): the
    /// ranges a search or a graph restricted to those tags uses. An unknown tag, or tags that
    /// leave no frame, are refused (element `tags`).
    pub fn tagged_ranges(&self, tags: &[String]) -> Result<Vec<bool>> {
        if tags.is_empty() {
            return Ok(vec![true; self.ranges.len()]);
        }
        let mut known: Vec<&str> = self
            .ranges
            .iter()
            .flat_map(|r| r.tags.iter().map(String::as_str))
            .collect();
        known.sort_unstable();
        known.dedup();
        if let Some(t) = tags.iter().find(|t| !known.contains(&t.as_str())) {
            return Err(Error::invalid(
                "tags",
                format!(
                    "no range is tagged '{t}' (the database's tags: {})",
                    if known.is_empty() {
                        "none".to_string()
                    } else {
                        known.join(", ")
                    }
                ),
            ));
        }
        let mask: Vec<bool> = self
            .ranges
            .iter()
            .map(|r| r.tags.iter().any(|t| tags.contains(t)))
            .collect();
        let frames: usize = self
            .ranges
            .iter()
            .zip(&mask)
            .filter(|(_, &m)| m)
            .map(|(r, _)| r.len())
            .sum();
        if frames == 0 {
            return Err(Error::invalid(
                "tags",
                format!("the ranges tagged {} hold no frame", tags.join(", ")),
            ));
        }
        Ok(mask)
    }

    /// The range holding frame `f`.
    pub fn range_of(&self, f: usize) -> Option<usize> {
        self.ranges.iter().position(|r| r.start <= f && f < r.end)
    }

    /// Builds a database from clips of one skeleton (same joint names and parents in the same
    /// order; bone lengths may differ, each frame keeps its own clip's offsets).
    pub fn build(clips: &[ClipSource<'_>], options: &BuildOptions) -> Result<Database> {
        let first = clips
            .first()
            .ok_or_else(|| Error::invalid("motion database", "no clips given (empty database)"))?;
        check_options(options)?;
        let maps = clips
            .iter()
            .map(|c| joint_map(first, c))
            .collect::<Result<Vec<_>>>()?;
        let source = first.skeleton;
        let skeleton = with_simulation_bone(source)?;
        let roles = find_roles(&skeleton)?;
        let mirror = mirror_map(source);
        let n = skeleton.len();
        let dt = 1.0 / options.frame_rate;

        let mut db = Database {
            skeleton,
            frame_rate: options.frame_rate,
            local: Vec::new(),
            positions: Vec::new(),
            velocities: Vec::new(),
            contacts: Vec::new(),
            ranges: Vec::new(),
            roles,
        };
        for (c, map) in clips.iter().zip(&maps) {
            c.clip
                .check_joint_count(c.skeleton.len())
                .map_err(|e| e.in_file(c.name))?;
            let frames = (c.clip.duration() * options.frame_rate + 1e-3).floor() as usize + 1;
            if frames < 2 {
                return Err(Error::format(
                    c.name,
                    format!("clip '{}'", c.clip.name),
                    "shorter than two database frames",
                ));
            }
            // The source poses at the database rate.
            let mut cache = SamplingCache::new(c.clip);
            let mut poses = Vec::with_capacity(frames * source.len());
            let mut pose = c.skeleton.rest_pose().to_vec();
            for f in 0..frames {
                pose.copy_from_slice(c.skeleton.rest_pose());
                let t = (c.clip.start() + f as f32 * dt).min(c.clip.end());
                c.clip.sample(t, &mut cache, &mut pose)?;
                poses.extend(map.iter().map(|&k| pose[k]));
            }
            if let Some(k) = poses.iter().position(|t| !t.is_finite()) {
                return Err(Error::format(
                    c.name,
                    format!("joint '{}'", source.name(k % source.len())),
                    format!("non-finite transform at frame {}", k / source.len()),
                ));
            }
            db.push_range(source, c, &poses, false, options, n)?;
            if options.mirror {
                let mut mirrored = poses.clone();
                let j = source.len();
                for f in 0..frames {
                    mirror_pose(
                        &mirror,
                        &poses[f * j..(f + 1) * j],
                        &mut mirrored[f * j..(f + 1) * j],
                    );
                }
                db.push_range(source, c, &mirrored, true, options, n)?;
            }
        }
        Ok(db)
    }

    /// Appends one range from source-skeleton poses (`frames * source joints`).
    fn push_range(
        &mut self,
        source: &Skeleton,
        c: &ClipSource<'_>,
        poses: &[Transform],
        mirrored: bool,
        options: &BuildOptions,
        n: usize,
    ) -> Result<()> {
        let sj = n - 1;
        let frames = poses.len() / sj;
        let dt = 1.0 / options.frame_rate;
        let roles = self.roles;
        let skeleton = source;
        // World matrices of the source skeleton (without the simulation bone).
        let mut world = vec![Affine3A::IDENTITY; frames * sj];
        for f in 0..frames {
            local_to_model(
                skeleton,
                &poses[f * sj..(f + 1) * sj],
                &mut world[f * sj..(f + 1) * sj],
            )?;
        }
        let src = |j: usize| j - 1; // database joint to source joint
                                    // Simulation bone: smoothed ground projection of the hips and smoothed heading.
        let hips: Vec<Vec3> = (0..frames)
            .map(|f| Vec3::from(world[f * sj + src(roles.hips)].translation))
            .collect();
        let ground: Vec<Vec3> = hips.iter().map(|p| Vec3::new(p.x, 0.0, p.z)).collect();
        let ground = gaussian_smooth(&ground, options.position_smoothing * options.frame_rate);
        let facing: Vec<Vec3> = (0..frames)
            .map(|f| {
                let l = Vec3::from(world[f * sj + src(roles.legs[0][0])].translation);
                let r = Vec3::from(world[f * sj + src(roles.legs[1][0])].translation);
                let side = l - r;
                let fwd = side.cross(Vec3::Y);
                Vec3::new(fwd.x, 0.0, fwd.z).normalize_or(Vec3::Z)
            })
            .collect();
        let facing = gaussian_smooth(&facing, options.heading_smoothing * options.frame_rate);
        let start = self.frames();
        let joint_roots: Vec<usize> = (0..sj).filter(|&j| source.parent(j).is_none()).collect();
        for f in 0..frames {
            let fwd = Vec3::new(facing[f].x, 0.0, facing[f].z).normalize_or(Vec3::Z);
            let rot = Quat::from_rotation_y(fwd.x.atan2(fwd.z));
            let sim = Transform::from_translation_rotation(ground[f], rot);
            let inv = sim.inverse();
            self.local.push(sim);
            for j in 0..sj {
                let l = poses[f * sj + j];
                self.local.push(if joint_roots.contains(&j) {
                    let mut t = inv.mul_transform(&l);
                    t.scale = l.scale;
                    t
                } else {
                    l
                });
            }
            self.positions.push(ground[f]);
            for j in 0..sj {
                self.positions
                    .push(Vec3::from(world[f * sj + j].translation));
            }
        }
        // Velocities: central differences inside the range, one-sided at its ends.
        for f in 0..frames {
            let (a, b) = (f.saturating_sub(1), (f + 1).min(frames - 1));
            let span = (b - a) as f32 * dt;
            for j in 0..n {
                let pa = self.positions[(start + a) * n + j];
                let pb = self.positions[(start + b) * n + j];
                self.velocities.push((pb - pa) / span);
            }
        }
        // Contacts: contact joint slower than the threshold, then a majority filter.
        let mut raw = vec![[false; 2]; frames];
        for (f, r) in raw.iter_mut().enumerate() {
            for (flag, leg) in r.iter_mut().zip(&roles.legs) {
                let v = self.velocities[(start + f) * n + leg[3]];
                *flag = v.length() < options.contact_speed;
            }
        }
        let half = options.contact_filter / 2;
        for f in 0..frames {
            let (a, b) = (f.saturating_sub(half), (f + half).min(frames - 1));
            let mut out = [false; 2];
            for (side, o) in out.iter_mut().enumerate() {
                let on = (a..=b).filter(|&k| raw[k][side]).count();
                *o = 2 * on > b - a + 1;
            }
            self.contacts.push(out);
        }
        self.ranges.push(Range {
            name: if mirrored {
                format!("{} (mirrored)", c.name)
            } else {
                c.name.to_string()
            },
            start,
            end: start + frames,
            mirrored,
            tags: c.tags.to_vec(),
        });
        Ok(())
    }
}

fn check_options(o: &BuildOptions) -> Result<()> {
    let bad = |what: &str| {
        Err(Error::invalid(
            format!("motion database: {what}"),
            "must be a positive finite number",
        ))
    };
    if !(o.frame_rate.is_finite() && o.frame_rate > 0.0) {
        return bad("frame rate");
    }
    if !(o.contact_speed.is_finite() && o.contact_speed > 0.0) {
        return bad("contact speed");
    }
    if !(o.position_smoothing.is_finite() && o.position_smoothing >= 0.0) {
        return bad("position smoothing");
    }
    if !(o.heading_smoothing.is_finite() && o.heading_smoothing >= 0.0) {
        return bad("heading smoothing");
    }
    Ok(())
}

/// For each joint of `a`'s skeleton, the joint of `b`'s: by index when the two skeletons have
/// the same parents (one hierarchy, joints renamed: CMU's subjects name the same joints
/// `LeftUpLeg` or `LeftHip`), else by name, each joint's parent mapping onto its parent.
/// Anything else is refused: clips of different skeletons need a joint map.
pub fn joint_map(a: &ClipSource<'_>, b: &ClipSource<'_>) -> Result<Vec<usize>> {
    let (sa, sb) = (a.skeleton, b.skeleton);
    let same_tree = sa.parents() == sb.parents();
    let mut map = Vec::with_capacity(sa.len());
    for j in 0..sa.len() {
        let by_name = if same_tree {
            Some(j)
        } else {
            sb.find(sa.name(j))
        };
        let k = match by_name {
            Some(k) => k,
            None => {
                return Err(Error::format(
                    b.name,
                    "skeleton",
                    format!(
                        "has no joint '{}' ({} has it) and a different hierarchy: clips of different skeletons need a joint map (retarget them first)",
                        sa.name(j),
                        a.name
                    ),
                ))
            }
        };
        let pa = sa.parent(j);
        let pb = sb.parent(k);
        if pa.map(|p| map[p]) != pb {
            return Err(Error::format(
                b.name,
                format!("joint '{}'", sb.name(k)),
                format!(
                    "its parent differs from {}'s: clips of different skeletons need a joint map (retarget them first)",
                    a.name
                ),
            ));
        }
        map.push(k);
    }
    Ok(map)
}

/// The source skeleton under a new root, the simulation bone; source joint `j` becomes `j + 1`.
fn with_simulation_bone(source: &Skeleton) -> Result<Skeleton> {
    if source.find(SIMULATION).is_some() {
        return Err(Error::invalid(
            "skeleton",
            format!("already has a joint named '{SIMULATION}'"),
        ));
    }
    let mut joints = vec![JointDef {
        name: SIMULATION.to_string(),
        parent: None,
        rest: Transform::IDENTITY,
    }];
    for j in 0..source.len() {
        joints.push(JointDef {
            name: source.name(j).to_string(),
            parent: Some(source.parent(j).map_or(0, |p| p + 1)),
            rest: source.rest_pose()[j],
        });
    }
    let s = Skeleton::new(joints)?;
    debug_assert!((0..source.len()).all(|j| s.name(j + 1) == source.name(j)));
    Ok(s)
}

/// Finds hips and legs by name (`Hips`/`pelvis`; `*UpLeg`/`thigh`, `*Leg`/`knee`/`calf`,
/// `*Foot`/`ankle`, `*Toe*`/`ball` with a left/right marker).
pub fn find_roles(s: &Skeleton) -> Result<Roles> {
    let lower: Vec<String> = s.names().iter().map(|n| n.to_ascii_lowercase()).collect();
    let side_of = |j: usize| -> Option<usize> {
        let n = &s.names()[j];
        let l = &lower[j];
        let b = n.as_bytes();
        if l.contains("left")
            || l.ends_with("_l")
            || l.ends_with(".l")
            || (b.len() > 1 && b[0] == b'L' && b[1].is_ascii_uppercase())
        {
            Some(0)
        } else if l.contains("right")
            || l.ends_with("_r")
            || l.ends_with(".r")
            || (b.len() > 1 && b[0] == b'R' && b[1].is_ascii_uppercase())
        {
            Some(1)
        } else {
            None
        }
    };
    let hips = (1..s.len())
        .find(|&j| lower[j].contains("hips") || lower[j].contains("pelvis"))
        .or_else(|| (1..s.len()).find(|&j| s.parent(j) == Some(0)))
        .ok_or_else(|| Error::invalid("skeleton", "no hips joint"))?;
    let kinds: [&dyn Fn(&str) -> bool; 4] = [
        &|l: &str| l.contains("upleg") || l.contains("thigh") || l.contains("upperleg"),
        &|l: &str| {
            (l.ends_with("leg") && !l.contains("up"))
                || l.contains("knee")
                || l.contains("calf")
                || l.contains("shin")
                || l.contains("lowerleg")
        },
        &|l: &str| (l.contains("foot") || l.contains("ankle")) && !l.contains("toe"),
        &|l: &str| l.contains("toe") || l.contains("ball"),
    ];
    let mut legs = [[usize::MAX; 4]; 2];
    for (j, l) in lower.iter().enumerate().skip(1) {
        if let Some(side) = side_of(j) {
            for (k, is) in kinds.iter().enumerate() {
                if legs[side][k] == usize::MAX && is(l) && !l.ends_with("_end") {
                    legs[side][k] = j;
                }
            }
        }
    }
    for (side, leg) in legs.iter_mut().enumerate() {
        // Without a toe the ankle is the contact joint.
        if leg[3] == usize::MAX {
            leg[3] = leg[2];
        }
        if let Some(k) = leg.iter().position(|&j| j == usize::MAX) {
            return Err(Error::invalid(
                "skeleton",
                format!(
                    "no {} {} joint found by name",
                    ["left", "right"][side],
                    ["upper leg", "knee", "ankle", "toe"][k]
                ),
            ));
        }
        // The chain must be a chain: knee under the upper leg, ankle under the knee.
        if s.chain(leg[0], leg[2]).is_none() {
            return Err(Error::invalid(
                "skeleton",
                format!("{} leg joints do not form a chain", ["left", "right"][side]),
            ));
        }
    }
    Ok(Roles { hips, legs })
}

/// Gaussian smoothing with standard deviation `sigma` frames, clamped at the ends.
fn gaussian_smooth(x: &[Vec3], sigma: f32) -> Vec<Vec3> {
    if sigma <= 0.0 {
        return x.to_vec();
    }
    let r = (3.0 * sigma).ceil() as isize;
    let w: Vec<f32> = (-r..=r)
        .map(|k| (-0.5 * (k as f32 / sigma).powi(2)).exp())
        .collect();
    let n = x.len() as isize;
    (0..n)
        .map(|i| {
            let mut sum = Vec3::ZERO;
            let mut ws = 0.0;
            for k in -r..=r {
                let j = (i + k).clamp(0, n - 1);
                let wk = w[(k + r) as usize];
                sum += x[j as usize] * wk;
                ws += wk;
            }
            sum / ws
        })
        .collect()
}

/// Tags read from a clip's file name: each of walk, run, idle, turn, start, stop, jump, left,
/// right that appears in it (`cmu_16_19_walk_90deg_right_turn` gives walk, turn, right).
pub fn tags_from_name(name: &str) -> Vec<String> {
    let lower = name.to_ascii_lowercase();
    [
        "walk", "run", "idle", "turn", "start", "stop", "jump", "left", "right",
    ]
    .iter()
    .filter(|t| lower.contains(*t))
    .map(|t| t.to_string())
    .collect()
}
