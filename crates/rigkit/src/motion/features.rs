//! Matching features: what the search compares, per frame, in the simulation bone's frame.
//!
//! [`FeatureSet::holden`] is the 27-D feature of Holden's reference (orangeduck/Motion-Matching):
//! both feet's positions and velocities, the hips' velocity, and the simulation bone's future
//! positions and facing directions on the ground at +20, +40 and +60 frames of 60 Hz. Each term
//! (group) is normalised as there: minus its per-dimension mean, divided by the mean of its
//! per-dimension standard deviations, times its weight; so the squared distance between
//! normalised features is the matching cost.

use glam::{Quat, Vec3};

use crate::error::{Error, Result};
use crate::motion::database::Database;

/// One group of feature dimensions, with its weight.
#[derive(Clone, Debug, PartialEq)]
pub enum FeatureTerm {
    /// A joint's world position relative to the simulation bone (3 dimensions).
    Position {
        /// The joint.
        joint: usize,
        /// Weight of the term.
        weight: f32,
    },
    /// A joint's world velocity in the simulation bone's frame (3 dimensions).
    Velocity {
        /// The joint.
        joint: usize,
        /// Weight of the term.
        weight: f32,
    },
    /// The simulation bone's ground position `frames` ahead, in its current frame (2 per entry).
    TrajectoryPosition {
        /// Frames ahead, one entry each.
        frames: Vec<usize>,
        /// Weight of the term.
        weight: f32,
    },
    /// Its facing direction on the ground `frames` ahead, in its current frame (2 per entry).
    TrajectoryDirection {
        /// Frames ahead, one entry each.
        frames: Vec<usize>,
        /// Weight of the term.
        weight: f32,
    },
}

impl FeatureTerm {
    /// Number of dimensions the term adds.
    pub fn dims(&self) -> usize {
        match self {
            FeatureTerm::Position { .. } | FeatureTerm::Velocity { .. } => 3,
            FeatureTerm::TrajectoryPosition { frames, .. }
            | FeatureTerm::TrajectoryDirection { frames, .. } => 2 * frames.len(),
        }
    }

    /// The term's weight.
    pub fn weight(&self) -> f32 {
        match self {
            FeatureTerm::Position { weight, .. }
            | FeatureTerm::Velocity { weight, .. }
            | FeatureTerm::TrajectoryPosition { weight, .. }
            | FeatureTerm::TrajectoryDirection { weight, .. } => *weight,
        }
    }
}

/// A user-defined feature: any joints, any trajectory times, any weights.
#[derive(Clone, Debug, PartialEq)]
pub struct FeatureSet {
    /// The terms, in order of their dimensions.
    pub terms: Vec<FeatureTerm>,
}

impl FeatureSet {
    /// Holden's 27-D feature with his weights (feet positions 0.75, velocities 1, hips velocity 1,
    /// trajectory positions 1, directions 1.5), the trajectory at +20/40/60 frames of 60 Hz
    /// (scaled to the database's rate).
    pub fn holden(db: &Database) -> FeatureSet {
        let r = db.roles;
        let k = |f: f32| ((f * db.frame_rate / 60.0).round() as usize).max(1);
        let times = vec![k(20.0), k(40.0), k(60.0)];
        FeatureSet {
            terms: vec![
                FeatureTerm::Position {
                    joint: r.legs[0][2],
                    weight: 0.75,
                },
                FeatureTerm::Position {
                    joint: r.legs[1][2],
                    weight: 0.75,
                },
                FeatureTerm::Velocity {
                    joint: r.legs[0][2],
                    weight: 1.0,
                },
                FeatureTerm::Velocity {
                    joint: r.legs[1][2],
                    weight: 1.0,
                },
                FeatureTerm::Velocity {
                    joint: r.hips,
                    weight: 1.0,
                },
                FeatureTerm::TrajectoryPosition {
                    frames: times.clone(),
                    weight: 1.0,
                },
                FeatureTerm::TrajectoryDirection {
                    frames: times,
                    weight: 1.5,
                },
            ],
        }
    }

    /// Total number of dimensions.
    pub fn dims(&self) -> usize {
        self.terms.iter().map(FeatureTerm::dims).sum()
    }

    /// The furthest trajectory time, frames.
    pub fn horizon(&self) -> usize {
        self.terms
            .iter()
            .filter_map(|t| match t {
                FeatureTerm::TrajectoryPosition { frames, .. }
                | FeatureTerm::TrajectoryDirection { frames, .. } => frames.iter().max().copied(),
                _ => None,
            })
            .max()
            .unwrap_or(0)
    }

    fn check(&self, joints: usize) -> Result<()> {
        if self.terms.is_empty() {
            return Err(Error::invalid("feature set", "has no terms"));
        }
        for (i, t) in self.terms.iter().enumerate() {
            let w = t.weight();
            if !(w.is_finite() && w >= 0.0) {
                return Err(Error::invalid(
                    format!("feature term {i}"),
                    format!("weight {w} is not a finite non-negative number"),
                ));
            }
            match t {
                FeatureTerm::Position { joint, .. } | FeatureTerm::Velocity { joint, .. }
                    if *joint >= joints =>
                {
                    return Err(Error::invalid(
                        format!("feature term {i}"),
                        format!("joint {joint} out of range ({joints} joints)"),
                    ));
                }
                FeatureTerm::TrajectoryPosition { frames, .. }
                | FeatureTerm::TrajectoryDirection { frames, .. }
                    if frames.is_empty() =>
                {
                    return Err(Error::invalid(
                        format!("feature term {i}"),
                        "has no trajectory times",
                    ));
                }
                _ => {}
            }
        }
        Ok(())
    }
}

/// Normalised features of every frame of a database, and the frames a search may return.
#[derive(Clone, Debug)]
pub struct Features {
    /// The feature set.
    pub set: FeatureSet,
    /// Dimensions per frame.
    pub dims: usize,
    /// Normalised features, `frames * dims`, row-major.
    pub data: Vec<f32>,
    /// Per dimension: the mean subtracted and the scale divided by (std / weight).
    pub mean: Vec<f32>,
    /// Per dimension, the scale divided by (standard deviation / weight).
    pub scale: Vec<f32>,
    /// Candidate spans `start..end`: each range without its last `ignore_end` frames, so that
    /// playback from a match has that many frames before the range ends.
    pub spans: Vec<(usize, usize)>,
}

impl Features {
    /// Computes and normalises the features of every frame. Searches skip the last
    /// `ignore_end` frames of each range (Holden skips 20).
    pub fn new(db: &Database, set: FeatureSet, ignore_end: usize) -> Result<Features> {
        if db.frames() == 0 || db.ranges.is_empty() {
            return Err(Error::invalid("motion database", "is empty"));
        }
        set.check(db.joints())?;
        let dims = set.dims();
        let mut data = vec![0.0; db.frames() * dims];
        for (r, range) in db.ranges.iter().enumerate() {
            let _ = r;
            for f in range.start..range.end {
                raw_feature(db, &set, f, range.end, &mut data[f * dims..(f + 1) * dims]);
            }
        }
        // Per-group normalisation.
        let frames = db.frames() as f64;
        let mut mean = vec![0.0f32; dims];
        let mut scale = vec![1.0f32; dims];
        let mut o = 0;
        for t in &set.terms {
            let d = t.dims();
            let mut stds = 0.0f64;
            for k in o..o + d {
                let m = (0..db.frames())
                    .map(|f| data[f * dims + k] as f64)
                    .sum::<f64>()
                    / frames;
                let var = (0..db.frames())
                    .map(|f| (data[f * dims + k] as f64 - m).powi(2))
                    .sum::<f64>()
                    / frames;
                mean[k] = m as f32;
                stds += var.sqrt();
            }
            let std = (stds / d as f64) as f32;
            let s = if std > 1e-8 { std } else { 1.0 };
            let w = t.weight();
            for sk in &mut scale[o..o + d] {
                *sk = if w > 0.0 { s / w } else { f32::INFINITY };
            }
            o += d;
        }
        for f in 0..db.frames() {
            for k in 0..dims {
                let x = &mut data[f * dims + k];
                *x = normalise(*x, mean[k], scale[k]);
            }
        }
        let spans = db
            .ranges
            .iter()
            .map(|r| (r.start, r.end.saturating_sub(ignore_end).max(r.start + 1)))
            .collect();
        Ok(Features {
            set,
            dims,
            data,
            mean,
            scale,
            spans,
        })
    }

    /// Restricts the candidate spans to the ranges carrying one of `tags`
    /// ([`Database::tagged_ranges`]; nothing changes when `tags` is empty). The normalisation
    /// stays that of the whole database, so a query costs every frame the same as unrestricted;
    /// a search (and a [`crate::motion::BoxIndex`] built after this) returns only those frames.
    pub fn restrict_to_tags(&mut self, db: &Database, tags: &[String]) -> Result<()> {
        let mask = db.tagged_ranges(tags)?;
        if mask.len() != self.spans.len() {
            return Err(Error::invalid(
                "tags",
                "the features were not computed from this database's ranges",
            ));
        }
        let mut keep = mask.iter();
        self.spans.retain(|_| *keep.next().unwrap_or(&false));
        Ok(())
    }

    /// Number of frames.
    pub fn frames(&self) -> usize {
        self.data.len() / self.dims
    }

    /// The normalised feature of frame `f`.
    pub fn row(&self, f: usize) -> &[f32] {
        &self.data[f * self.dims..(f + 1) * self.dims]
    }

    /// Normalises a raw feature in place.
    pub fn normalise(&self, raw: &mut [f32]) {
        for (k, x) in raw.iter_mut().enumerate() {
            *x = normalise(*x, self.mean[k], self.scale[k]);
        }
    }

    /// Un-normalises a feature in place.
    pub fn denormalise(&self, x: &mut [f32]) {
        for (k, v) in x.iter_mut().enumerate() {
            *v = if self.scale[k].is_finite() {
                *v * self.scale[k] + self.mean[k]
            } else {
                self.mean[k]
            };
        }
    }

    /// A normalised feature row (a query or a database row) placed in the world as seen from a
    /// simulation bone at `root` turned by `heading` (the inverse of [`Features::set_trajectory`]
    /// and of the feature's own frame): the trajectory's ground positions and facing directions
    /// in order of the set's times, and each `Position` term's joint position. Terms of weight 0
    /// (which normalise to nothing) come back at their mean. For drawing a query and its match.
    pub fn row_in_world(
        &self,
        row: &[f32],
        root: Vec3,
        heading: Quat,
        positions: &mut Vec<Vec3>,
        directions: &mut Vec<Vec3>,
        joints: &mut Vec<Vec3>,
    ) {
        positions.clear();
        directions.clear();
        joints.clear();
        let mut raw = row.to_vec();
        self.denormalise(&mut raw);
        let mut o = 0;
        for t in &self.set.terms {
            match t {
                FeatureTerm::Position { .. } => {
                    joints.push(root + heading * Vec3::new(raw[o], raw[o + 1], raw[o + 2]));
                }
                FeatureTerm::Velocity { .. } => {}
                FeatureTerm::TrajectoryPosition { frames, .. } => {
                    for i in 0..frames.len() {
                        let p = Vec3::new(raw[o + 2 * i], 0.0, raw[o + 2 * i + 1]);
                        positions.push(root + heading * p);
                    }
                }
                FeatureTerm::TrajectoryDirection { frames, .. } => {
                    for i in 0..frames.len() {
                        let d = Vec3::new(raw[o + 2 * i], 0.0, raw[o + 2 * i + 1]);
                        directions.push(heading * d);
                    }
                }
            }
            o += t.dims();
        }
    }

    /// Writes the normalised trajectory part of a query: future ground positions and facing
    /// directions (world space, for each trajectory time of the set in order) seen from a
    /// simulation bone at `root` turned by `heading`. Other dimensions are left as they are.
    pub fn set_trajectory(
        &self,
        root: Vec3,
        heading: Quat,
        positions: &[Vec3],
        directions: &[Vec3],
        query: &mut [f32],
    ) {
        let inv = heading.inverse();
        let mut o = 0;
        for t in &self.set.terms {
            match t {
                FeatureTerm::TrajectoryPosition { frames, .. } => {
                    for (i, _) in frames.iter().enumerate() {
                        let p = inv * (positions[i.min(positions.len() - 1)] - root);
                        query[o + 2 * i] =
                            normalise(p.x, self.mean[o + 2 * i], self.scale[o + 2 * i]);
                        query[o + 2 * i + 1] =
                            normalise(p.z, self.mean[o + 2 * i + 1], self.scale[o + 2 * i + 1]);
                    }
                }
                FeatureTerm::TrajectoryDirection { frames, .. } => {
                    for (i, _) in frames.iter().enumerate() {
                        let d = inv * directions[i.min(directions.len() - 1)];
                        query[o + 2 * i] =
                            normalise(d.x, self.mean[o + 2 * i], self.scale[o + 2 * i]);
                        query[o + 2 * i + 1] =
                            normalise(d.z, self.mean[o + 2 * i + 1], self.scale[o + 2 * i + 1]);
                    }
                }
                _ => {}
            }
            o += t.dims();
        }
    }
}

fn normalise(x: f32, mean: f32, scale: f32) -> f32 {
    if scale.is_finite() {
        (x - mean) / scale
    } else {
        0.0
    }
}

/// The raw (unnormalised) feature of frame `f`, whose range ends (exclusive) at `end`.
pub fn raw_feature(db: &Database, set: &FeatureSet, f: usize, end: usize, out: &mut [f32]) {
    let n = db.joints();
    let sim = db.local[f * n];
    let inv = sim.rotation.inverse();
    let mut o = 0;
    for t in &set.terms {
        match t {
            FeatureTerm::Position { joint, .. } => {
                let p = inv * (db.positions[f * n + joint] - sim.translation);
                out[o..o + 3].copy_from_slice(&p.to_array());
            }
            FeatureTerm::Velocity { joint, .. } => {
                let v = inv * db.velocities[f * n + joint];
                out[o..o + 3].copy_from_slice(&v.to_array());
            }
            FeatureTerm::TrajectoryPosition { frames, .. } => {
                for (i, &k) in frames.iter().enumerate() {
                    let g = (f + k).min(end - 1);
                    let p = inv * (db.local[g * n].translation - sim.translation);
                    out[o + 2 * i] = p.x;
                    out[o + 2 * i + 1] = p.z;
                }
            }
            FeatureTerm::TrajectoryDirection { frames, .. } => {
                for (i, &k) in frames.iter().enumerate() {
                    let g = (f + k).min(end - 1);
                    let d = inv * (db.local[g * n].rotation * Vec3::Z);
                    out[o + 2 * i] = d.x;
                    out[o + 2 * i + 1] = d.z;
                }
            }
        }
        o += t.dims();
    }
}
