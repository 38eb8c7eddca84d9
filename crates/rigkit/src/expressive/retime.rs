//! Timing and spacing: move a clip's keys in time without changing their poses.
//!
//! A [`TimeMap`] says, for each time of the new clip, which time of the old clip it shows: a
//! list of segments, each mapping a new interval onto an old one through an [`Easing`] (a hold is
//! a segment whose old interval is a single instant). [`apply`] writes the new clip: every key
//! lands on the new time that shows it, with its value unchanged, and eased or resized segments
//! get extra keys on a regular grid so that the spacing between keys follows the easing.

use glam::{Quat, Vec3};

use crate::anim::{Clip, Easing, Interpolation, Keyable, Track};
use crate::error::{Error, Result};

/// One piece of a [`TimeMap`]: new times `new.0..new.1` show old times `old.0..old.1`, with
/// old progress `easing(new progress)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    /// The segment's span in the new timing, seconds.
    pub new: (f32, f32),
    /// The span of the original it plays, seconds.
    pub old: (f32, f32),
    /// How the original's time moves across the span.
    pub easing: Easing,
}

impl Segment {
    fn is_shift(&self) -> bool {
        self.easing == Easing::Linear
            && (self.new.1 - self.new.0 - (self.old.1 - self.old.0)).abs() < 1e-7
    }
}

/// A monotone map from new clip time to old clip time, as contiguous segments in new time.
#[derive(Clone, Debug, PartialEq)]
pub struct TimeMap {
    segments: Vec<Segment>,
}

/// Refuses easings that run time backwards somewhere (a CSS Bézier whose y leaves `[0, 1]`).
fn check_monotone(e: &Easing) -> Result<()> {
    e.validate()?;
    let mut last = 0.0f32;
    for k in 1..=512 {
        let v = e.apply(k as f32 / 512.0);
        if v < last - 1e-6 {
            return Err(Error::invalid(
                "easing",
                format!(
                    "{e:?} decreases near u = {:.3}: time would run backwards",
                    k as f32 / 512.0
                ),
            ));
        }
        last = v;
    }
    Ok(())
}

impl TimeMap {
    /// Builds a map from segments that follow each other in both new and old time.
    pub fn new(segments: Vec<Segment>) -> Result<TimeMap> {
        if segments.is_empty() {
            return Err(Error::invalid("time map", "has no segments"));
        }
        for (i, s) in segments.iter().enumerate() {
            check_monotone(&s.easing)?;
            let ok = [s.new.0, s.new.1, s.old.0, s.old.1]
                .iter()
                .all(|v| v.is_finite())
                && s.new.1 >= s.new.0
                && s.old.1 >= s.old.0
                && (s.new.1 > s.new.0 || s.old.1 == s.old.0);
            if !ok {
                return Err(Error::invalid(
                    format!("time map segment {i}"),
                    format!(
                        "new {:?} / old {:?} is not a forward interval pair",
                        s.new, s.old
                    ),
                ));
            }
            if i > 0 {
                let p = segments[i - 1];
                if (p.new.1 - s.new.0).abs() > 1e-6 || (p.old.1 - s.old.0).abs() > 1e-6 {
                    return Err(Error::invalid(
                        format!("time map segment {i}"),
                        "does not start where the previous one ends",
                    ));
                }
            }
        }
        Ok(TimeMap { segments })
    }

    /// The segments, in order.
    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }

    /// First and last new time.
    pub fn new_range(&self) -> (f32, f32) {
        (
            self.segments[0].new.0,
            self.segments[self.segments.len() - 1].new.1,
        )
    }

    /// The old time shown at new time `t` (clamped to the map's range).
    pub fn old_time(&self, t: f32) -> f32 {
        let s = self
            .segments
            .iter()
            .find(|s| t <= s.new.1)
            .unwrap_or(&self.segments[self.segments.len() - 1]);
        let len = s.new.1 - s.new.0;
        if len <= 0.0 {
            return s.old.0;
        }
        let u = ((t - s.new.0) / len).clamp(0.0, 1.0);
        s.old.0 + (s.old.1 - s.old.0) * s.easing.apply(u)
    }

    /// Every new time that shows old time `t`: one per segment whose old interval holds it, two
    /// (its ends) for a hold at `t`. Eased segments are inverted by bisection.
    pub fn new_times(&self, t: f32) -> Vec<f32> {
        let mut out: Vec<f32> = Vec::new();
        for s in &self.segments {
            if t < s.old.0 || t > s.old.1 {
                continue;
            }
            let times = if s.old.1 == s.old.0 {
                vec![s.new.0, s.new.1]
            } else {
                let target = (t - s.old.0) / (s.old.1 - s.old.0);
                let (mut lo, mut hi) = (0.0f32, 1.0f32);
                for _ in 0..40 {
                    let mid = 0.5 * (lo + hi);
                    if s.easing.apply(mid) < target {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                vec![s.new.0 + (s.new.1 - s.new.0) * hi]
            };
            for n in times {
                if out.last().is_none_or(|&l| n - l > 1e-6) {
                    out.push(n);
                }
            }
        }
        out
    }
}

/// Keys of one track written through `map`: original keys at their new times (values kept),
/// and samples every `1/fps` seconds inside segments that are not plain shifts.
fn map_track<T: Keyable>(track: &Track<T>, map: &TimeMap, fps: f32) -> Result<Track<T>> {
    let step = track.interpolation == Interpolation::Step;
    let cubic = track.interpolation == Interpolation::CubicSpline;
    let mut keys: Vec<(f32, T, bool)> = Vec::new();
    for (k, &t) in track.times.iter().enumerate() {
        for n in map.new_times(t) {
            keys.push((n, track.key_value(k), true));
        }
    }
    if !step {
        let mut cursor = 0u32;
        for s in map.segments() {
            let boundary = [s.new.0, s.new.1];
            let grid = if s.is_shift() && !cubic {
                0
            } else {
                ((s.new.1 - s.new.0) * fps).ceil() as usize
            };
            let inner = (1..grid).map(|i| s.new.0 + (s.new.1 - s.new.0) * i as f32 / grid as f32);
            for t in boundary.into_iter().chain(inner) {
                let old = map.old_time(t);
                if old >= track.start() && old <= track.end() {
                    keys.push((t, track.sample(old, &mut cursor), false));
                }
            }
        }
    }
    // Sort by time; where two land within a microsecond, keep an original key.
    keys.sort_by(|a, b| a.0.total_cmp(&b.0).then(b.2.cmp(&a.2)));
    let mut times: Vec<f32> = Vec::with_capacity(keys.len());
    let mut values: Vec<T> = Vec::with_capacity(keys.len());
    for (t, v, _) in keys {
        if times.last().is_some_and(|&l| t - l <= 1e-6) {
            continue;
        }
        times.push(t);
        values.push(v);
    }
    let interpolation = if step {
        Interpolation::Step
    } else {
        Interpolation::Linear
    };
    Track::new(track.joint, interpolation, times, values)
}

/// The clip `clip` played through `map`: same tracks and values, new times. Cubic tracks become
/// linear ones sampled at `fps`; linear tracks get grid keys only where the map is not a shift.
pub fn apply(clip: &Clip, map: &TimeMap, fps: f32) -> Result<Clip> {
    if !(fps.is_finite() && fps > 0.0) {
        return Err(Error::invalid(
            "retime",
            format!("rate {fps} is not positive"),
        ));
    }
    let tr: Vec<Track<Vec3>> = clip
        .translations()
        .iter()
        .map(|t| map_track(t, map, fps))
        .collect::<Result<_>>()?;
    let rot: Vec<Track<Quat>> = clip
        .rotations()
        .iter()
        .map(|t| map_track(t, map, fps))
        .collect::<Result<_>>()?;
    let sc: Vec<Track<Vec3>> = clip
        .scales()
        .iter()
        .map(|t| map_track(t, map, fps))
        .collect::<Result<_>>()?;
    let joints = joint_count(clip);
    Clip::new(clip.name.clone(), joints, tr, rot, sc)
}

fn joint_count(clip: &Clip) -> usize {
    let a = clip.translations().iter().map(|t| t.joint);
    let b = clip.rotations().iter().map(|t| t.joint);
    let c = clip.scales().iter().map(|t| t.joint);
    a.chain(b).chain(c).max().map_or(0, |j| j as usize + 1)
}

fn check_range(clip: &Clip, from: f32, to: f32) -> Result<()> {
    if !(from.is_finite()
        && to.is_finite()
        && from < to
        && from >= clip.start() - 1e-6
        && to <= clip.end() + 1e-6)
    {
        return Err(Error::invalid(
            format!("clip '{}'", clip.name),
            format!(
                "key range {from}..{to} is not a forward range inside the clip ({}..{})",
                clip.start(),
                clip.end()
            ),
        ));
    }
    Ok(())
}

/// The map that plays old `from..to` in `duration` seconds with `easing`, everything before
/// unchanged and everything after shifted by the change of length.
pub fn range_map(
    clip: &Clip,
    from: f32,
    to: f32,
    duration: f32,
    easing: Easing,
) -> Result<TimeMap> {
    check_range(clip, from, to)?;
    if !(duration.is_finite() && duration > 0.0) {
        return Err(Error::invalid(
            "retime",
            format!("duration {duration} is not positive"),
        ));
    }
    let (s, e) = (clip.start(), clip.end());
    let mut segments = Vec::new();
    if from > s {
        segments.push(Segment {
            new: (s, from),
            old: (s, from),
            easing: Easing::Linear,
        });
    }
    segments.push(Segment {
        new: (from, from + duration),
        old: (from, to),
        easing,
    });
    if to < e {
        let n = from + duration;
        segments.push(Segment {
            new: (n, n + e - to),
            old: (to, e),
            easing: Easing::Linear,
        });
    }
    TimeMap::new(segments)
}

/// Plays old `from..to` in `duration` seconds with `easing` (keys keep their poses); the clip
/// grows or shrinks by `duration - (to - from)`.
pub fn retime(
    clip: &Clip,
    from: f32,
    to: f32,
    duration: f32,
    easing: Easing,
    fps: f32,
) -> Result<Clip> {
    apply(clip, &range_map(clip, from, to, duration, easing)?, fps)
}

/// Slow-in/slow-out on `from..to`: the same duration, spacing eased by `3u² − 2u³`.
pub fn slow_in_slow_out(clip: &Clip, from: f32, to: f32, fps: f32) -> Result<Clip> {
    retime(clip, from, to, to - from, Easing::SlowInSlowOut, fps)
}

/// Holds the pose at old time `at` for `duration` seconds; what follows starts `duration` later.
pub fn hold(clip: &Clip, at: f32, duration: f32, fps: f32) -> Result<Clip> {
    if !(at.is_finite() && at >= clip.start() && at <= clip.end()) {
        return Err(Error::invalid(
            format!("clip '{}'", clip.name),
            format!(
                "hold time {at} is outside the clip ({}..{})",
                clip.start(),
                clip.end()
            ),
        ));
    }
    if !(duration.is_finite() && duration > 0.0) {
        return Err(Error::invalid(
            "hold",
            format!("duration {duration} is not positive"),
        ));
    }
    let (s, e) = (clip.start(), clip.end());
    let mut segments = Vec::new();
    if at > s {
        segments.push(Segment {
            new: (s, at),
            old: (s, at),
            easing: Easing::Linear,
        });
    }
    segments.push(Segment {
        new: (at, at + duration),
        old: (at, at),
        easing: Easing::Linear,
    });
    if at < e {
        segments.push(Segment {
            new: (at + duration, e + duration),
            old: (at, e),
            easing: Easing::Linear,
        });
    }
    apply(clip, &TimeMap::new(segments)?, fps)
}

/// The clip with every key moved `offset` seconds later.
pub fn shift(clip: &Clip, offset: f32) -> Result<Clip> {
    let (s, e) = (clip.start(), clip.end());
    let map = TimeMap::new(vec![Segment {
        new: (s + offset, e + offset),
        old: (s, e),
        easing: Easing::Linear,
    }])?;
    apply(clip, &map, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp() -> Clip {
        let t = Track::new(
            0,
            Interpolation::Linear,
            vec![0.0, 1.0, 2.0],
            vec![Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0)],
        )
        .unwrap();
        let r = Track::new(
            0,
            Interpolation::Linear,
            vec![0.0, 2.0],
            vec![Quat::IDENTITY, Quat::from_rotation_y(1.0)],
        )
        .unwrap();
        Clip::new("ramp", 1, vec![t], vec![r], vec![]).unwrap()
    }

    fn at(clip: &Clip, t: f32) -> crate::math::Transform {
        clip.sample_pose(&[crate::math::Transform::IDENTITY], t)
            .unwrap()[0]
    }

    #[test]
    fn retime_keeps_key_poses_and_moves_later_keys() {
        let c = ramp();
        let r = retime(&c, 0.0, 1.0, 2.0, Easing::Linear, 60.0).unwrap();
        assert!((r.duration() - 3.0).abs() < 1e-6);
        assert_eq!(at(&r, 2.0).translation, Vec3::X);
        assert_eq!(at(&r, 3.0).translation, Vec3::new(1.0, 1.0, 0.0));
        assert!((at(&r, 1.0).translation.x - 0.5).abs() < 1e-6);
        // The rotation track spans the range's end: it shows old time 1 at new time 2.
        let q = at(&r, 2.0).rotation;
        assert!(q.angle_between(Quat::from_rotation_y(0.5)) < 1e-4);
    }

    #[test]
    fn slow_in_slow_out_follows_the_smoothstep() {
        let c = ramp();
        let r = slow_in_slow_out(&c, 0.0, 1.0, 240.0).unwrap();
        assert_eq!(r.duration(), c.duration());
        for u in [0.1f32, 0.25, 0.5, 0.8] {
            let want = u * u * (3.0 - 2.0 * u);
            assert!((at(&r, u).translation.x - want).abs() < 1e-4, "u = {u}");
        }
        assert_eq!(at(&r, 1.0).translation, Vec3::X);
        assert_eq!(at(&r, 2.0).translation, Vec3::new(1.0, 1.0, 0.0));
    }

    #[test]
    fn hold_freezes_then_resumes() {
        let c = ramp();
        let h = hold(&c, 0.5, 0.25, 60.0).unwrap();
        assert!((h.duration() - 2.25).abs() < 1e-6);
        for t in [0.5f32, 0.6, 0.75] {
            assert!((at(&h, t).translation.x - 0.5).abs() < 1e-6);
        }
        assert!((at(&h, 1.25).translation - Vec3::X).length() < 1e-6);
        assert!((at(&h, 2.25).translation - Vec3::new(1.0, 1.0, 0.0)).length() < 1e-6);
    }

    #[test]
    fn bad_ranges_and_easings_are_refused() {
        let c = ramp();
        assert!(retime(&c, 1.0, 0.5, 1.0, Easing::Linear, 60.0).is_err());
        assert!(retime(&c, 0.0, 3.0, 1.0, Easing::Linear, 60.0).is_err());
        assert!(retime(&c, 0.0, 1.0, -1.0, Easing::Linear, 60.0).is_err());
        let back = Easing::cubic_bezier(0.5, -1.0, 0.5, 2.0).unwrap();
        assert!(retime(&c, 0.0, 1.0, 1.0, back, 60.0).is_err());
        assert!(hold(&c, 5.0, 1.0, 60.0).is_err());
    }

    #[test]
    fn retime_is_deterministic() {
        let c = ramp();
        let a = retime(&c, 0.2, 1.7, 0.9, Easing::EaseInOut, 60.0).unwrap();
        let b = retime(&c, 0.2, 1.7, 0.9, Easing::EaseInOut, 60.0).unwrap();
        assert_eq!(a.translations()[0].times, b.translations()[0].times);
        assert_eq!(a.rotations()[0].values, b.rotations()[0].values);
    }
}
