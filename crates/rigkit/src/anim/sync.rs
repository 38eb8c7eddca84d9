//! Gait phase: where in its cycle a looping clip is, so that two clips (walk and run) can be
//! played at matching phase. Phase runs over `[0, 1)` per loop, either in proportion to time
//! (normalised time) or piecewise linearly between sync markers such as foot contacts, so that
//! marker `i` of one clip meets marker `i` of the other however the steps are spaced in time.

use crate::anim::Clip;
use crate::error::{Error, Result};

/// Maps a looping clip's time to phase and back.
#[derive(Clone, Debug, PartialEq)]
pub struct PhaseMap {
    start: f32,
    duration: f32,
    /// Marker times as offsets from the first marker, increasing, in `[0, duration)`; `[0]` and
    /// `first = 0` for normalised time.
    offsets: Vec<f32>,
    /// Clip time of the first marker (phase 0).
    first: f32,
}

impl PhaseMap {
    /// Phase proportional to time, 0 at the clip's start.
    pub fn normalized(clip: &Clip) -> PhaseMap {
        PhaseMap {
            start: clip.start(),
            duration: clip.duration(),
            offsets: vec![0.0],
            first: clip.start(),
        }
    }

    /// Phase 0 at `markers[0]`, `i / n` at `markers[i]`: the markers (clip times) in the order they
    /// occur from the first one on, wrapping at the loop's end (e.g. left then right touch-down).
    pub fn markers(clip: &Clip, markers: &[f32]) -> Result<PhaseMap> {
        let (start, duration) = (clip.start(), clip.duration());
        if markers.is_empty() || duration <= 0.0 {
            return Err(Error::invalid(
                format!("sync markers of clip '{}'", clip.name),
                "need a clip of positive duration and at least one marker",
            ));
        }
        if let Some(m) = markers.iter().find(|m| !m.is_finite()) {
            return Err(Error::invalid(
                format!("sync markers of clip '{}'", clip.name),
                format!("marker {m} is not finite"),
            ));
        }
        let first = clip.wrap_time(markers[0]);
        let offsets: Vec<f32> = markers
            .iter()
            .map(|&m| (m - first).rem_euclid(duration))
            .collect();
        if offsets.windows(2).any(|w| w[1] <= w[0]) {
            return Err(Error::invalid(
                format!("sync markers of clip '{}'", clip.name),
                format!("{markers:?} are not distinct and in cyclic order within one loop"),
            ));
        }
        Ok(PhaseMap {
            start,
            duration,
            offsets,
            first,
        })
    }

    /// Length of one cycle, seconds.
    pub fn duration(&self) -> f32 {
        self.duration
    }

    /// Time of the first marker, seconds.
    pub fn start(&self) -> f32 {
        self.start
    }

    /// Clip time of any playback clock (the clip loops), wrapped in f64 for long playback.
    pub fn wrap(&self, clock: f64) -> f32 {
        if self.duration <= 0.0 {
            return self.start;
        }
        (self.start as f64 + (clock - self.start as f64).rem_euclid(self.duration as f64)) as f32
    }

    /// Clip seconds from time `a` forward to time `b` (both within the loop), for clocks that
    /// follow a phase: wraps once at the loop's end; a backward step of rounding size stays small.
    pub(crate) fn forward_step(&self, a: f32, b: f32) -> f64 {
        let d = self.duration as f64;
        let mut step = (b - a) as f64;
        if step < -0.5 * d {
            step += d;
        } else if step > 0.5 * d {
            step -= d;
        }
        step
    }

    /// Markers per cycle.
    pub fn marker_count(&self) -> usize {
        self.offsets.len()
    }

    /// Phase in `[0, 1)` of clip time `t` (any time: the clip loops).
    pub fn phase(&self, t: f32) -> f32 {
        if self.duration <= 0.0 {
            return 0.0;
        }
        let off = (t - self.first).rem_euclid(self.duration);
        let n = self.offsets.len();
        let k = self
            .offsets
            .partition_point(|&o| o <= off)
            .saturating_sub(1);
        let next = if k + 1 < n {
            self.offsets[k + 1]
        } else {
            self.duration
        };
        let within = (off - self.offsets[k]) / (next - self.offsets[k]);
        ((k as f32 + within) / n as f32).clamp(0.0, 1.0 - f32::EPSILON)
    }

    /// Clip time (within the clip's range) at `phase` (any real: whole numbers are loops).
    pub fn time(&self, phase: f32) -> f32 {
        let n = self.offsets.len();
        let p = phase.rem_euclid(1.0) * n as f32;
        let k = (p.floor() as usize).min(n - 1);
        let next = if k + 1 < n {
            self.offsets[k + 1]
        } else {
            self.duration
        };
        let off = self.offsets[k] + (p - k as f32) * (next - self.offsets[k]);
        self.start
            + (self.first - self.start + off).rem_euclid(self.duration.max(f32::MIN_POSITIVE))
    }

    /// Seconds the clip spends per unit of phase around `phase`: the local cycle length, which
    /// with markers varies from one marker interval to the next.
    pub fn seconds_per_phase(&self, phase: f32) -> f32 {
        let n = self.offsets.len();
        let k = ((phase.rem_euclid(1.0) * n as f32).floor() as usize).min(n - 1);
        let next = if k + 1 < n {
            self.offsets[k + 1]
        } else {
            self.duration
        };
        (next - self.offsets[k]) * n as f32
    }
}

/// Times at which a foot touches down in a looping clip, from its height curve `heights` sampled
/// at `times` (one loop): the first sample of each run below `min + 0.2 (max - min)`, the run
/// being taken cyclically so that a contact spanning the loop point counts once.
pub fn touch_downs(times: &[f32], heights: &[f32]) -> Vec<f32> {
    let n = heights.len().min(times.len());
    if n < 2 {
        return Vec::new();
    }
    let (lo, hi) = heights[..n]
        .iter()
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), &h| {
            (a.min(h), b.max(h))
        });
    let level = lo + 0.2 * (hi - lo);
    let below = |i: usize| heights[i % n] <= level;
    (0..n)
        .filter(|&i| below(i) && !below(i + n - 1))
        .map(|i| times[i])
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::anim::{Interpolation, Track};
    use glam::Vec3;

    fn clip(start: f32, end: f32) -> Clip {
        let t = Track::new(
            0,
            Interpolation::Linear,
            vec![start, end],
            vec![Vec3::ZERO, Vec3::X],
        )
        .unwrap();
        Clip::new("c", 1, vec![t], vec![], vec![]).unwrap()
    }

    #[test]
    fn phase_and_time_are_inverse_and_markers_align() {
        let c = clip(1.0, 3.0);
        let n = PhaseMap::normalized(&c);
        assert!((n.phase(2.0) - 0.5).abs() < 1e-6 && (n.phase(4.0) - 0.5).abs() < 1e-6);
        // Markers at 2.6 (phase 0) and 1.4 (phase 1/2): the loop wraps between them.
        let m = PhaseMap::markers(&c, &[2.6, 1.4]).unwrap();
        assert!(m.phase(2.6).abs() < 1e-6 && (m.phase(1.4) - 0.5).abs() < 1e-6);
        assert!((m.phase(1.0) - 0.4 / 0.8 * 0.5).abs() < 1e-6);
        for k in 0..50 {
            let p = k as f32 / 50.0;
            assert!((m.phase(m.time(p)) - p).abs() < 1e-5, "{p}");
            assert!((n.phase(n.time(p)) - p).abs() < 1e-5);
        }
        assert!(
            (m.seconds_per_phase(0.1) - 1.6).abs() < 1e-6
                && (m.seconds_per_phase(0.7) - 2.4).abs() < 1e-6
        );
        assert!(PhaseMap::markers(&c, &[1.4, 2.6, 1.5]).is_err());
        assert!(PhaseMap::markers(&c, &[]).is_err());
    }

    #[test]
    fn touch_downs_find_each_contact_once() {
        let times: Vec<f32> = (0..100).map(|i| i as f32 / 100.0).collect();
        // Two steps per loop; the second contact spans the loop point.
        let h: Vec<f32> = times
            .iter()
            .map(|t| (std::f32::consts::TAU * 2.0 * (t - 0.05)).sin().max(0.0))
            .collect();
        let td = touch_downs(&times, &h);
        assert_eq!(td.len(), 2, "{td:?}");
    }
}
