//! Key reduction: drop keys while no joint moves by more than a tolerance from where the original
//! clip puts it, measured in model space at every original key time (as ozz-animation's optimiser
//! and engine compressors measure it), so that a hip rotation counts for the whole leg below it.
//!
//! Three stages:
//! 1. Each linear track is decimated greedily: a segment grows from its first key for as long as
//!    the fitted curve stays within a per-track tolerance at every original key it replaces (and
//!    within [`BETWEEN`] times that half-way between them). Errors are in metres: translation
//!    directly, rotation and scale times the joint's reach (the farthest rest-pose descendant,
//!    plus `distance` for the skin around it). With [`Fit::Hermite`] each segment is a cubic
//!    through its two end keys whose two tangents are fitted by least squares to the keys in
//!    between: glTF CUBICSPLINE keys carry separate in and out tangents, so every segment is
//!    fitted on its own, and on noisy capture the fit averages the jitter that tangents taken
//!    from the samples (central differences) would amplify.
//! 2. Errors add up along a chain, so the whole skeleton is then measured by FK of the reduced
//!    clip through the ordinary sampler; wherever a joint is beyond the tolerance, the track that
//!    contributes most there (its own error times its lever to that joint) gets back the original
//!    key nearest that time, and the segments beside it are refitted, until no joint is beyond.
//!    Stage 1 runs at several per-track tolerances ([`FIRST_PASS`]); the fewest keys win.
//! 3. Every kept key is tried once more (its two segments joined and refitted) and stays out when
//!    FK over the joined span holds; stage 2 then measures again through the sampler.
//!
//! Step tracks lose only repeated keys, constant tracks keep one key, cubic-spline tracks are
//! kept as they are.

use std::collections::BTreeMap;

use glam::{Affine3A, Quat, Vec3, Vec3A, Vec4};

use crate::anim::track::hermite;
use crate::anim::{Clip, Interpolation, Keyable, SamplingCache, Track};
use crate::error::{Error, Result};
use crate::math::Transform;
use crate::pose::{local_to_model, rest_model_pose};
use crate::skeleton::Skeleton;

/// How kept keys are joined.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fit {
    /// Straight lines between the kept keys.
    Linear,
    /// Cubic Hermite segments with least-squares tangents (CUBICSPLINE output).
    Hermite,
}

/// What [`reduce`] did.
#[derive(Clone, Debug)]
pub struct Reduction {
    /// The reduced clip.
    pub clip: Clip,
    /// Keys of every track before the reduction.
    pub keys_before: usize,
    /// Keys of every track after the reduction.
    pub keys_after: usize,
    /// Stored values after reduction (three per cubic-spline key).
    pub values_after: usize,
    /// Largest measured position error of any joint (or skin point) at any original key time, m.
    pub max_error: f32,
}

/// How much looser than at the original keys the fit is held half-way between them (against the
/// original's interpolation there, which on jittery capture is itself one guess among many): it
/// keeps a least-squares cubic from swinging between the keys it fits.
const BETWEEN: f32 = 3.0;

/// Per-track tolerances of stage 1, as fractions of the tolerance.
const FIRST_PASS: [f32; 7] = [1.5, 1.0, 0.8, 0.6, 0.45, 0.35, 0.25];

/// Removes keys from `clip` (over `skeleton`) while every joint stays within `tolerance` metres of
/// its original model-space position at every original key time; with `distance > 0`, points at
/// that distance along each joint's axes (the skin) are held to the tolerance too.
pub fn reduce(
    skeleton: &Skeleton,
    clip: &Clip,
    tolerance: f32,
    distance: f32,
    fit: Fit,
) -> Result<Reduction> {
    clip.check_joint_count(skeleton.len())?;
    if !(tolerance.is_finite() && tolerance > 0.0 && distance.is_finite() && distance >= 0.0) {
        return Err(Error::invalid(
            "key reduction",
            format!("tolerance {tolerance} and distance {distance} must be positive"),
        ));
    }
    let rest = rest_model_pose(skeleton);
    let reach = reach(skeleton, &rest, distance);
    let times = key_times(clip);
    let original = model_points(skeleton, clip, &times, distance)?;
    let mut best: Option<(Reducer, Reduction)> = None;
    for fraction in FIRST_PASS {
        let mut r = Reducer::new(clip, fit, &reach, tolerance * fraction);
        let reduction = r.repair(skeleton, &rest, &times, &original, tolerance, distance)?;
        let size = |r: &Reduction| (r.keys_after, r.values_after);
        if best
            .as_ref()
            .is_none_or(|(_, b)| size(&reduction) < size(b))
        {
            best = Some((r, reduction));
        }
    }
    let (mut r, _) = best.ok_or_else(|| Error::invalid("key reduction", "no pass ran"))?;
    r.prune(skeleton, &times, &original, tolerance, distance)?;
    r.repair(skeleton, &rest, &times, &original, tolerance, distance)
}

/// Keys of all tracks of a clip.
pub fn key_count(clip: &Clip) -> usize {
    let t: usize = clip.translations().iter().map(|t| t.times.len()).sum();
    let r: usize = clip.rotations().iter().map(|t| t.times.len()).sum();
    t + r + clip.scales().iter().map(|t| t.times.len()).sum::<usize>()
}

fn value_count(clip: &Clip) -> usize {
    let t: usize = clip.translations().iter().map(|t| t.values.len()).sum();
    let r: usize = clip.rotations().iter().map(|t| t.values.len()).sum();
    t + r + clip.scales().iter().map(|t| t.values.len()).sum::<usize>()
}

/// Per joint: `distance` plus the longest rest-pose distance to any descendant.
fn reach(skeleton: &Skeleton, rest: &[Affine3A], distance: f32) -> Vec<f32> {
    let mut reach = vec![distance; skeleton.len()];
    for j in (0..skeleton.len()).rev() {
        let mut a = skeleton.parent(j);
        while let Some(p) = a {
            let d = (rest[j].translation - rest[p].translation).length() + distance;
            reach[p] = reach[p].max(d);
            a = skeleton.parent(p);
        }
    }
    reach
}

/// Every key time of every track, sorted, once each.
fn key_times(clip: &Clip) -> Vec<f32> {
    let mut t: Vec<f32> = clip
        .translations()
        .iter()
        .flat_map(|t| t.times.iter().copied())
        .collect();
    t.extend(
        clip.rotations()
            .iter()
            .flat_map(|t| t.times.iter().copied()),
    );
    t.extend(clip.scales().iter().flat_map(|t| t.times.iter().copied()));
    t.sort_by(f32::total_cmp);
    t.dedup();
    t
}

/// Points per joint in [`model_points`]: the joint, and with a skin distance three axis points.
fn points_per_joint(distance: f32) -> usize {
    if distance > 0.0 {
        4
    } else {
        1
    }
}

/// Model-space points (joints, and skin points at `distance`) at each time, concatenated.
fn model_points(
    skeleton: &Skeleton,
    clip: &Clip,
    times: &[f32],
    distance: f32,
) -> Result<Vec<Vec3A>> {
    let mut cache = SamplingCache::new(clip);
    let mut local = skeleton.rest_pose().to_vec();
    let mut model = vec![Affine3A::IDENTITY; skeleton.len()];
    let mut points = Vec::with_capacity(times.len() * skeleton.len() * points_per_joint(distance));
    for &t in times {
        local.copy_from_slice(skeleton.rest_pose());
        clip.sample(t, &mut cache, &mut local)?;
        local_to_model(skeleton, &local, &mut model)?;
        for m in &model {
            points.push(m.translation);
            if distance > 0.0 {
                points.extend([m.x_axis, m.y_axis, m.z_axis].map(|a| m.translation + a * distance));
            }
        }
    }
    Ok(points)
}

/// Key values as the fit needs them: four-component arithmetic and a distance.
trait Value: Keyable + PartialEq {
    fn to_vec4(self) -> Vec4;
    fn from_vec4(v: Vec4) -> Self;
    /// How far a point at unit distance moves between `a` and `b`: metres for vectors,
    /// `2 sin(θ/2)` for rotations (computed from the vector part, which keeps the precision that
    /// `acos` of a dot product near 1 loses in f32).
    fn deviation(a: Self, b: Self) -> f32;
    /// `value`, or its equivalent nearest `previous` (quaternion hemisphere).
    fn align(previous: Self, value: Self) -> Self;
}

impl Value for Vec3 {
    fn to_vec4(self) -> Vec4 {
        self.extend(0.0)
    }
    fn from_vec4(v: Vec4) -> Self {
        v.truncate()
    }
    fn deviation(a: Self, b: Self) -> f32 {
        a.distance(b)
    }
    fn align(_: Self, value: Self) -> Self {
        value
    }
}

impl Value for Quat {
    fn to_vec4(self) -> Vec4 {
        Vec4::from(self)
    }
    fn from_vec4(v: Vec4) -> Self {
        Quat::from_vec4(v)
    }
    fn deviation(a: Self, b: Self) -> f32 {
        2.0 * (a.conjugate() * b).xyz().length()
    }
    fn align(previous: Self, value: Self) -> Self {
        if previous.dot(value) < 0.0 {
            -value
        } else {
            value
        }
    }
}

/// What [`Curve::put_back`] needs to undo [`Curve::remove`]: the key and the two segments' tangents.
type Undo<T> = (usize, (T, T), (T, T));

/// One track being reduced: the original keys (quaternions on one hemisphere), the kept ones and
/// each kept segment's (out, in) tangents per second. `fixed` tracks are output as they are.
struct Curve<'a, T: Value> {
    source: &'a Track<T>,
    values: Vec<T>,
    fit: Fit,
    /// Error multiplier of stage 1 (1 for translations, the joint's reach otherwise).
    lever: f32,
    kept: Vec<usize>,
    tangents: Vec<(T, T)>,
    fixed: Option<Track<T>>,
}

impl<'a, T: Value> Curve<'a, T> {
    fn new(source: &'a Track<T>, fit: Fit, lever: f32, tolerance: f32) -> Self {
        let n = source.times.len();
        let mut values = source.values.clone();
        let mut curve = Curve {
            source,
            values: Vec::new(),
            fit,
            lever,
            kept: Vec::new(),
            tangents: Vec::new(),
            fixed: None,
        };
        let constant = source.values.iter().all(|&v| v == source.values[0]);
        curve.fixed = match source.interpolation {
            Interpolation::CubicSpline => Some(source.clone()),
            _ if constant => Track::new(
                source.joint,
                Interpolation::Linear,
                vec![source.times[0]],
                vec![source.values[0]],
            )
            .ok(),
            // Only repeated keys go: the kept ones hold exactly as before.
            Interpolation::Step => {
                let keep: Vec<usize> = (0..n)
                    .filter(|&k| k == 0 || k == n - 1 || values[k] != values[k - 1])
                    .collect();
                Track::new(
                    source.joint,
                    Interpolation::Step,
                    keep.iter().map(|&k| source.times[k]).collect(),
                    keep.iter().map(|&k| values[k]).collect(),
                )
                .ok()
            }
            Interpolation::Linear if n <= 2 => Some(source.clone()),
            Interpolation::Linear => None,
        };
        if curve.fixed.is_some() {
            return curve;
        }
        for k in 1..n {
            values[k] = T::align(values[k - 1], values[k]);
        }
        curve.values = values;
        curve.decimate(tolerance);
        curve
    }

    /// Greedy segments from the first key: each grows (by doubling, then bisection) while the
    /// fitted curve stays within `tolerance` of the keys it spans.
    fn decimate(&mut self, tolerance: f32) {
        let n = self.values.len();
        let within = |a: usize, b: usize| {
            let t = self.fitted(a, b);
            self.segment_error(a, b, t) <= tolerance
        };
        let (mut kept, mut a) = (vec![0], 0);
        while a + 1 < n {
            let (mut good, mut probe) = (a + 1, a + 2);
            while probe < n && within(a, probe) {
                good = probe;
                probe = a + 2 * (probe - a);
            }
            let mut bad = probe;
            if probe >= n {
                if good < n - 1 && within(a, n - 1) {
                    good = n - 1;
                }
                bad = n.max(good + 1);
            }
            while bad - good > 1 {
                let mid = (good + bad) / 2;
                if mid < n && within(a, mid) {
                    good = mid;
                } else {
                    bad = mid;
                }
            }
            kept.push(good);
            a = good;
        }
        self.tangents = kept.windows(2).map(|w| self.fitted(w[0], w[1])).collect();
        self.kept = kept;
    }

    /// The (out, in) tangents per second of the segment from key `a` to key `b`: least squares
    /// over the keys between them with both end values fixed, pulled slightly (ridge) towards the
    /// chord, so that a segment with fewer than two keys inside stays a well-posed straight line.
    fn fitted(&self, a: usize, b: usize) -> (T, T) {
        let (times, values) = (&self.source.times, &self.values);
        let (pa, pb) = (values[a].to_vec4(), values[b].to_vec4());
        let dt = times[b] - times[a];
        let chord = pb - pa;
        if self.fit == Fit::Linear {
            return (T::from_vec4(chord / dt), T::from_vec4(chord / dt));
        }
        const RIDGE: f64 = 1e-4;
        let (mut s11, mut s12, mut s22) = (RIDGE, 0.0f64, RIDGE);
        let (mut r1, mut r2) = (chord * RIDGE as f32, chord * RIDGE as f32);
        for k in a + 1..b {
            let u = (times[k] - times[a]) / dt;
            // Tangent terms without the segment duration.
            let [h00, h10, h01, h11] = hermite(u, 1.0);
            let r = values[k].to_vec4() - pa * h00 - pb * h01;
            s11 += (h10 * h10) as f64;
            s12 += (h10 * h11) as f64;
            s22 += (h11 * h11) as f64;
            r1 += r * h10;
            r2 += r * h11;
        }
        let det = s11 * s22 - s12 * s12;
        let (m11, m12, m22) = ((s22 / det) as f32, (-s12 / det) as f32, (s11 / det) as f32);
        let out = (r1 * m11 + r2 * m12) / dt;
        let into = (r1 * m12 + r2 * m22) / dt;
        (T::from_vec4(out), T::from_vec4(into))
    }

    /// The segment from key `a` to key `b` at `time`, computed as [`Track::sample`] does.
    fn value(&self, a: usize, b: usize, tangents: (T, T), time: f32) -> T {
        let (ta, tb) = (self.source.times[a], self.source.times[b]);
        let dt = tb - ta;
        let u = (time - ta) / dt;
        match self.fit {
            Fit::Linear => T::lerp_key(self.values[a], self.values[b], u),
            Fit::Hermite => T::hermite(
                self.values[a],
                tangents.0,
                self.values[b],
                tangents.1,
                hermite(u, dt),
            ),
        }
    }

    /// Largest error (times `lever`) of the segment at the original keys it spans.
    fn segment_error(&self, a: usize, b: usize, tangents: (T, T)) -> f32 {
        let times = &self.source.times;
        let keys = (a + 1..b)
            .map(|k| T::deviation(self.value(a, b, tangents, times[k]), self.values[k]))
            .fold(0.0, f32::max);
        keys.max(self.between_error(a, b, tangents)) * self.lever
    }

    /// Largest error half-way between the original keys of the segment, against the original's
    /// own interpolation there, divided by [`BETWEEN`].
    fn between_error(&self, a: usize, b: usize, tangents: (T, T)) -> f32 {
        let times = &self.source.times;
        (a..b)
            .map(|k| {
                let t = 0.5 * (times[k] + times[k + 1]);
                T::deviation(
                    self.value(a, b, tangents, t),
                    T::lerp_key(self.values[k], self.values[k + 1], 0.5),
                )
            })
            .fold(0.0, f32::max)
            / BETWEEN
    }

    /// The kept segment containing `time`.
    fn segment(&self, time: f32) -> usize {
        let times = &self.source.times;
        let s = self.kept.partition_point(|&k| times[k] <= time);
        s.saturating_sub(1).min(self.kept.len().saturating_sub(2))
    }

    /// Unscaled error of the reduced curve at `time` (against the original track there); 0 where
    /// no original key could be put back (fixed tracks, segments between neighbouring keys).
    fn error_at(&self, time: f32) -> f32 {
        if self.fixed.is_some() {
            return 0.0;
        }
        let s = self.segment(time);
        if self.kept[s + 1] == self.kept[s] + 1 {
            return 0.0;
        }
        T::deviation(self.at(time), self.source.sample(time, &mut 0))
    }

    /// The reduced curve at `time`, as the sampler will give it.
    fn at(&self, time: f32) -> T {
        if let Some(fixed) = &self.fixed {
            return fixed.sample(time, &mut 0);
        }
        let s = self.segment(time);
        let (a, b) = (self.kept[s], self.kept[s + 1]);
        let t = time.clamp(self.source.times[a], self.source.times[b]);
        self.value(a, b, self.tangents[s], t)
    }

    /// Removes kept key `i` (neither end), joining its two segments into one refitted segment;
    /// returns what [`Curve::put_back`] needs, or `None` when the joined segment swings too far
    /// between the original keys.
    fn remove(&mut self, i: usize, tolerance: f32) -> Option<Undo<T>> {
        let (a, k, b) = (self.kept[i - 1], self.kept[i], self.kept[i + 1]);
        let joined = self.fitted(a, b);
        if self.between_error(a, b, joined) * self.lever > tolerance {
            return None;
        }
        let undo = (k, self.tangents[i - 1], self.tangents[i]);
        self.kept.remove(i);
        self.tangents.remove(i);
        self.tangents[i - 1] = joined;
        Some(undo)
    }

    fn put_back(&mut self, i: usize, (k, left, right): Undo<T>) {
        self.kept.insert(i, k);
        self.tangents[i - 1] = left;
        self.tangents.insert(i, right);
    }

    /// Puts back the original key nearest `time` inside its segment and refits both halves;
    /// `false` when the segment has no key inside.
    fn restore(&mut self, time: f32) -> bool {
        if self.fixed.is_some() {
            return false;
        }
        let s = self.segment(time);
        let (a, b) = (self.kept[s], self.kept[s + 1]);
        if b <= a + 1 {
            return false;
        }
        let times = &self.source.times;
        let k = (a + 1..b)
            .min_by(|&x, &y| (times[x] - time).abs().total_cmp(&(times[y] - time).abs()))
            .unwrap_or(a + 1);
        self.kept.insert(s + 1, k);
        let (left, right) = (self.fitted(a, k), self.fitted(k, b));
        self.tangents[s] = left;
        self.tangents.insert(s + 1, right);
        true
    }

    fn track(&self) -> Result<Track<T>> {
        if let Some(fixed) = &self.fixed {
            return Ok(fixed.clone());
        }
        let times = self.kept.iter().map(|&k| self.source.times[k]).collect();
        match self.fit {
            Fit::Linear => Track::new(
                self.source.joint,
                Interpolation::Linear,
                times,
                self.kept.iter().map(|&k| self.values[k]).collect(),
            ),
            Fit::Hermite => {
                let last = self.tangents.len() - 1;
                let mut v = Vec::with_capacity(3 * self.kept.len());
                for (i, &k) in self.kept.iter().enumerate() {
                    let into = self.tangents[i.saturating_sub(1)].1;
                    let out = self.tangents[i.min(last)].0;
                    v.extend([into, self.values[k], out]);
                }
                Track::new(self.source.joint, Interpolation::CubicSpline, times, v)
            }
        }
    }
}

/// Which curve a repair goes to: translation, rotation or scale, and its index.
#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Which {
    Translation(usize),
    Rotation(usize),
    Scale(usize),
}

/// All curves of a clip being reduced.
struct Reducer<'a> {
    clip: &'a Clip,
    translations: Vec<Curve<'a, Vec3>>,
    rotations: Vec<Curve<'a, Quat>>,
    scales: Vec<Curve<'a, Vec3>>,
    /// Per joint, its curves.
    by_joint: Vec<Vec<Which>>,
}

impl<'a> Reducer<'a> {
    fn new(clip: &'a Clip, fit: Fit, reach: &[f32], tolerance: f32) -> Self {
        let lever = |j: u32| reach.get(j as usize).copied().unwrap_or(0.0);
        let translations: Vec<_> = clip
            .translations()
            .iter()
            .map(|t| Curve::new(t, fit, 1.0, tolerance))
            .collect();
        let rotations: Vec<_> = clip
            .rotations()
            .iter()
            .map(|t| Curve::new(t, fit, lever(t.joint), tolerance))
            .collect();
        let scales: Vec<_> = clip
            .scales()
            .iter()
            .map(|t| Curve::new(t, fit, lever(t.joint), tolerance))
            .collect();
        let mut by_joint = vec![Vec::new(); reach.len()];
        let joints = translations
            .iter()
            .map(|c| c.source.joint)
            .enumerate()
            .map(|(i, j)| (j, Which::Translation(i)));
        let joints = joints.chain(
            rotations
                .iter()
                .enumerate()
                .map(|(i, c)| (c.source.joint, Which::Rotation(i))),
        );
        for (j, which) in joints.chain(
            scales
                .iter()
                .enumerate()
                .map(|(i, c)| (c.source.joint, Which::Scale(i))),
        ) {
            by_joint[j as usize].push(which);
        }
        Reducer {
            clip,
            translations,
            rotations,
            scales,
            by_joint,
        }
    }

    fn reduced(&self) -> Result<Clip> {
        Clip::new(
            self.clip.name.clone(),
            self.by_joint.len(),
            self.translations
                .iter()
                .map(Curve::track)
                .collect::<Result<_>>()?,
            self.rotations
                .iter()
                .map(Curve::track)
                .collect::<Result<_>>()?,
            self.scales
                .iter()
                .map(Curve::track)
                .collect::<Result<_>>()?,
        )
    }

    fn error_at(&self, which: Which, time: f32) -> f32 {
        match which {
            Which::Translation(i) => self.translations[i].error_at(time),
            Which::Rotation(i) => self.rotations[i].error_at(time),
            Which::Scale(i) => self.scales[i].error_at(time),
        }
    }

    fn restore(&mut self, which: Which, time: f32) -> bool {
        match which {
            Which::Translation(i) => self.translations[i].restore(time),
            Which::Rotation(i) => self.rotations[i].restore(time),
            Which::Scale(i) => self.scales[i].restore(time),
        }
    }

    fn segment(&self, which: Which, time: f32) -> usize {
        match which {
            Which::Translation(i) => self.translations[i].segment(time),
            Which::Rotation(i) => self.rotations[i].segment(time),
            Which::Scale(i) => self.scales[i].segment(time),
        }
    }

    /// The reduced local pose at `time` (components without a track left as they are).
    fn pose(&self, time: f32, local: &mut [Transform]) {
        for c in &self.translations {
            local[c.source.joint as usize].translation = c.at(time);
        }
        for c in &self.rotations {
            local[c.source.joint as usize].rotation = c.at(time);
        }
        for c in &self.scales {
            local[c.source.joint as usize].scale = c.at(time);
        }
    }

    /// Stage 3: tries once more to remove each kept key, joining its two segments, and keeps the
    /// removal when FK at the original key times of the joined segment stays within `tolerance`.
    /// Repair left many keys where a first-pass key on another track did the harm; this takes
    /// back those no longer needed.
    fn prune(
        &mut self,
        skeleton: &Skeleton,
        times: &[f32],
        original: &[Vec3A],
        tolerance: f32,
        distance: f32,
    ) -> Result<()> {
        let per = points_per_joint(distance);
        let mut local = skeleton.rest_pose().to_vec();
        let mut model = vec![Affine3A::IDENTITY; skeleton.len()];
        let mut check = |r: &Reducer, ta: f32, tb: f32| -> Result<bool> {
            let (lo, hi) = (
                times.partition_point(|&t| t < ta),
                times.partition_point(|&t| t <= tb),
            );
            for (i, &time) in times.iter().enumerate().take(hi).skip(lo) {
                local.copy_from_slice(skeleton.rest_pose());
                r.pose(time, &mut local);
                local_to_model(skeleton, &local, &mut model)?;
                let at = i * model.len() * per;
                for (j, m) in model.iter().enumerate() {
                    let p = &original[at + j * per..at + (j + 1) * per];
                    if p[0].distance(m.translation) > tolerance {
                        return Ok(false);
                    }
                    if per > 1 {
                        let axes = [m.x_axis, m.y_axis, m.z_axis];
                        for (q, axis) in p[1..].iter().zip(axes) {
                            if q.distance(m.translation + axis * distance) > tolerance {
                                return Ok(false);
                            }
                        }
                    }
                }
            }
            Ok(true)
        };
        let n = self.translations.len();
        prune_curves(
            self,
            n,
            |r, c| &mut r.translations[c],
            &mut check,
            tolerance,
        )?;
        let n = self.rotations.len();
        prune_curves(self, n, |r, c| &mut r.rotations[c], &mut check, tolerance)?;
        let n = self.scales.len();
        prune_curves(self, n, |r, c| &mut r.scales[c], &mut check, tolerance)
    }

    /// Stage 2: measures the reduced clip by FK at `times` and puts keys back where a joint is
    /// beyond `tolerance`, until none is. Each round restores, per segment of each curve, the key
    /// nearest its worst violation.
    fn repair(
        &mut self,
        skeleton: &Skeleton,
        rest: &[Affine3A],
        times: &[f32],
        original: &[Vec3A],
        tolerance: f32,
        distance: f32,
    ) -> Result<Reduction> {
        let per = points_per_joint(distance);
        let joints = skeleton.len();
        loop {
            let clip = self.reduced()?;
            let points = model_points(skeleton, &clip, times, distance)?;
            let mut max_error = 0.0f32;
            let mut requests: BTreeMap<(Which, usize), (f32, f32)> = BTreeMap::new();
            for (i, &time) in times.iter().enumerate() {
                for j in 0..joints {
                    let at = (i * joints + j) * per;
                    let e = (at..at + per)
                        .map(|p| original[p].distance(points[p]))
                        .fold(0.0, f32::max);
                    max_error = max_error.max(e);
                    if e <= tolerance {
                        continue;
                    }
                    // The curve on the chain from the root to `j` that moves it most here.
                    let mut worst: Option<(f32, Which)> = None;
                    let mut k = Some(j);
                    while let Some(a) = k {
                        let arm = (rest[j].translation - rest[a].translation).length() + distance;
                        for &which in &self.by_joint[a] {
                            let lever = match which {
                                Which::Translation(_) => 1.0,
                                _ => arm,
                            };
                            let c = self.error_at(which, time) * lever;
                            if c > 0.0 && worst.is_none_or(|(w, _)| c > w) {
                                worst = Some((c, which));
                            }
                        }
                        k = skeleton.parent(a);
                    }
                    if let Some((_, which)) = worst {
                        let key = (which, self.segment(which, time));
                        let entry = requests.entry(key).or_insert((e, time));
                        if e > entry.0 {
                            *entry = (e, time);
                        }
                    }
                }
            }
            let mut restored = false;
            for (&(which, _), &(_, time)) in requests.iter().rev() {
                restored |= self.restore(which, time);
            }
            if max_error <= tolerance || !restored {
                let keys_after = key_count(&clip);
                return Ok(Reduction {
                    keys_before: key_count(self.clip),
                    keys_after,
                    values_after: value_count(&clip),
                    clip,
                    max_error,
                });
            }
        }
    }
}

/// [`Reducer::prune`] over one kind of curve, reached through `curve`.
fn prune_curves<'a, T: Value>(
    r: &mut Reducer<'a>,
    count: usize,
    curve: for<'r> fn(&'r mut Reducer<'a>, usize) -> &'r mut Curve<'a, T>,
    check: &mut dyn FnMut(&Reducer<'a>, f32, f32) -> Result<bool>,
    tolerance: f32,
) -> Result<()> {
    for c in 0..count {
        let mut i = 1;
        while i + 1 < curve(r, c).kept.len() {
            let cv = curve(r, c);
            let times = &cv.source.times;
            let (ta, tb) = (times[cv.kept[i - 1]], times[cv.kept[i + 1]]);
            let Some(undo) = cv.remove(i, tolerance) else {
                i += 1;
                continue;
            };
            if !check(r, ta, tb)? {
                curve(r, c).put_back(i, undo);
                i += 1;
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::skeleton::JointDef;

    #[test]
    fn reduces_a_dense_smooth_clip_within_the_tolerance() {
        // A 5-joint chain of 0.3 m bones, each swinging smoothly, keyed at 120 Hz for 2 s.
        let joints = (0..5usize).map(|i| JointDef {
            name: format!("j{i}"),
            parent: i.checked_sub(1),
            rest: Transform::from_translation(if i == 0 {
                Vec3::ZERO
            } else {
                Vec3::new(0.0, 0.3, 0.0)
            }),
        });
        let s = Skeleton::new(joints.collect()).unwrap();
        let times: Vec<f32> = (0..=240).map(|k| k as f32 / 120.0).collect();
        let rot = |j: usize| {
            let v = times
                .iter()
                .map(|&t| Quat::from_rotation_z(0.5 * (t * (1.0 + j as f32)).sin()))
                .collect();
            Track::new(j as u32, Interpolation::Linear, times.clone(), v).unwrap()
        };
        let still = Track::new(
            0,
            Interpolation::Linear,
            times.clone(),
            vec![Vec3::ONE; times.len()],
        )
        .unwrap();
        let clip = Clip::new("swing", 5, vec![], (0..5).map(rot).collect(), vec![still]).unwrap();
        for fit in [Fit::Linear, Fit::Hermite] {
            let r = reduce(&s, &clip, 1e-3, 0.0, fit).unwrap();
            assert_eq!(r.keys_before, 6 * 241);
            assert!(
                r.max_error <= 1e-3 && r.keys_after * 4 < r.keys_before,
                "{fit:?}: {} -> {} keys, {} m",
                r.keys_before,
                r.keys_after,
                r.max_error
            );
            // Checked independently of `max_error`: FK of both clips at every key time, and
            // half-way between them with a little more room (the original is linear there).
            let (mut a, mut b) = (vec![Affine3A::IDENTITY; 5], vec![Affine3A::IDENTITY; 5]);
            for k in 0..=480 {
                let t = k as f32 / 240.0;
                local_to_model(&s, &clip.sample_pose(s.rest_pose(), t).unwrap(), &mut a).unwrap();
                local_to_model(&s, &r.clip.sample_pose(s.rest_pose(), t).unwrap(), &mut b).unwrap();
                let limit = if k % 2 == 0 { 1e-3 } else { 1.2e-3 };
                for (x, y) in a.iter().zip(&b) {
                    assert!(
                        x.translation.distance(y.translation) <= limit,
                        "{fit:?} at {t}"
                    );
                }
            }
        }
        // The smooth swing needs far fewer cubic keys than linear ones.
        let linear = reduce(&s, &clip, 1e-3, 0.0, Fit::Linear).unwrap();
        let cubic = reduce(&s, &clip, 1e-3, 0.0, Fit::Hermite).unwrap();
        assert!(cubic.keys_after * 2 < linear.keys_after);
        // Skin points 0.2 m along each joint's axes are held too: the leaf's own rotation counts.
        let skin = reduce(&s, &clip, 1e-3, 0.2, Fit::Hermite).unwrap();
        assert!(skin.keys_after > cubic.keys_after && skin.keys_after * 3 < skin.keys_before);
        let (mut a, mut b) = (vec![Affine3A::IDENTITY; 5], vec![Affine3A::IDENTITY; 5]);
        for &t in &times {
            local_to_model(&s, &clip.sample_pose(s.rest_pose(), t).unwrap(), &mut a).unwrap();
            local_to_model(
                &s,
                &skin.clip.sample_pose(s.rest_pose(), t).unwrap(),
                &mut b,
            )
            .unwrap();
            for (x, y) in a.iter().zip(&b) {
                for axis in [Vec3A::X, Vec3A::Y, Vec3A::Z] {
                    let d = x.transform_point3a(axis * 0.2) - y.transform_point3a(axis * 0.2);
                    assert!(d.length() <= 1e-3, "skin point at {t}");
                }
            }
        }
        assert!(reduce(&s, &clip, 0.0, 0.0, Fit::Linear).is_err());
    }
}
