//! A player's clock: the clip that plays, its playback time (looping or held at the ends), and
//! a [`Crossfade`] to the next clip with its hand-over, as a player (the web viewer, a game's
//! animation component) keeps them between frames.
//!
//! Each frame: [`Playback::advance`] by the elapsed time, then sample the
//! [`Playback::contributions`] (one clip, or the two of a crossfade with their weights) and
//! blend them. When a crossfade ends, the incoming clip becomes the playing one and keeps its
//! clock, so playback runs on without a jump.

use crate::anim::{Clip, Contribution, Crossfade, CrossfadeOptions, PhaseMap};
use crate::error::{Error, Result};

/// The playing clip's clock and the crossfade in progress, over a list of clips the caller keeps.
#[derive(Clone, Debug)]
pub struct Playback {
    clip: Option<usize>,
    /// Seconds on the playing clip's axis; unbounded when looping (f64 so that long playback
    /// keeps its precision).
    clock: f64,
    /// The playing clip's `(start, end)`.
    range: (f32, f32),
    looping: bool,
    /// The incoming clip, its range, and the crossfade.
    fade: Option<(usize, (f32, f32), Crossfade)>,
}

fn range(clip: &Clip) -> (f32, f32) {
    (clip.start(), clip.end())
}

fn check(clips: &[Clip], clip: usize) -> Result<()> {
    if clip < clips.len() {
        Ok(())
    } else {
        Err(Error::invalid(
            format!("clip {clip}"),
            format!("there are {} clips", clips.len()),
        ))
    }
}

impl Playback {
    /// Plays the first of `clips` from its start, looping; nothing when there is none.
    pub fn new(clips: &[Clip]) -> Playback {
        let first = clips.first().map(range);
        Playback {
            clip: first.map(|_| 0),
            clock: first.map_or(0.0, |r| r.0 as f64),
            range: first.unwrap_or((0.0, 0.0)),
            looping: true,
            fade: None,
        }
    }

    /// Plays `clip` of `clips` from its start (`None`: no clip), ending any crossfade.
    pub fn play(&mut self, clips: &[Clip], clip: Option<usize>) -> Result<()> {
        if let Some(c) = clip {
            check(clips, c)?;
        }
        self.fade = None;
        self.clip = clip;
        if let Some(c) = clip {
            self.range = range(&clips[c]);
            self.clock = self.range.0 as f64;
        }
        Ok(())
    }

    /// The playing clip (the outgoing one during a crossfade).
    pub fn clip(&self) -> Option<usize> {
        self.clip
    }

    /// Whether the clip wraps around at its end (else it holds its last pose).
    pub fn looping(&self) -> bool {
        self.looping
    }

    /// Sets [`Playback::looping`].
    pub fn set_looping(&mut self, looping: bool) {
        self.looping = looping;
    }

    /// Moves the clock to `time` (seconds on the playing clip's axis), ending any crossfade.
    pub fn seek(&mut self, time: f64) {
        self.finish_fade();
        self.clock = time;
    }

    /// The time the playing clip is sampled at: the clock wrapped into the clip when looping,
    /// clamped to it otherwise; during a crossfade, the outgoing clip's time (always wrapped).
    pub fn time(&self) -> f32 {
        if self.clip.is_none() {
            return 0.0;
        }
        let (start, end) = self.range;
        match &self.fade {
            Some((_, _, f)) => f.times().0,
            None if self.looping => {
                let d = end - start;
                let t = self.clock as f32;
                if d <= 0.0 || !t.is_finite() {
                    start
                } else {
                    start + (t - start).rem_euclid(d)
                }
            }
            None => (self.clock as f32).clamp(start, end),
        }
    }

    /// Starts blending from the playing clip to `to` with `options` (the incoming clip starts
    /// at its beginning unless `options.sync`). Without a playing clip, just plays `to`. A
    /// crossfade in progress is first handed over to its incoming clip.
    pub fn crossfade_to(
        &mut self,
        clips: &[Clip],
        to: usize,
        options: CrossfadeOptions,
    ) -> Result<()> {
        check(clips, to)?;
        self.finish_fade();
        let Some(from) = self.clip else {
            return self.play(clips, Some(to));
        };
        let fade = Crossfade::new(
            PhaseMap::normalized(&clips[from]),
            self.clock,
            PhaseMap::normalized(&clips[to]),
            options,
        )?;
        self.fade = Some((to, range(&clips[to]), fade));
        Ok(())
    }

    /// The incoming clip and its weight while a crossfade runs.
    pub fn fade(&self) -> Option<(usize, f32)> {
        self.fade.as_ref().map(|(c, _, f)| (*c, f.weight()))
    }

    /// Advances by `dt` seconds of playback (the caller multiplies by the speed). A crossfade
    /// that finishes hands over to its incoming clip; without looping the clock stays within
    /// the clip.
    pub fn advance(&mut self, dt: f32) {
        if let Some((_, _, fade)) = &mut self.fade {
            fade.advance(dt);
            if fade.finished() {
                self.finish_fade();
            }
            return;
        }
        self.clock += dt as f64;
        if self.clip.is_some() && !self.looping {
            let (start, end) = self.range;
            self.clock = self.clock.clamp(start as f64, end as f64);
        }
    }

    fn finish_fade(&mut self) {
        if let Some((to, range, fade)) = self.fade.take() {
            self.clip = Some(to);
            self.range = range;
            self.clock = fade.clocks().1;
        }
    }

    /// The clips to sample now, into `out` (cleared first): the playing clip at
    /// [`Playback::time`] with weight 1, or during a crossfade the outgoing clip with
    /// `1 - w` then the incoming one with `w`; none without a playing clip.
    pub fn contributions(&self, out: &mut Vec<Contribution>) {
        out.clear();
        let Some(clip) = self.clip else { return };
        match &self.fade {
            Some((to, _, f)) => {
                let (a, b) = f.times();
                let w = f.weight();
                out.push(Contribution {
                    clip,
                    time: a,
                    weight: 1.0 - w,
                });
                out.push(Contribution {
                    clip: *to,
                    time: b,
                    weight: w,
                });
            }
            None => out.push(Contribution {
                clip,
                time: self.time(),
                weight: 1.0,
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::anim::{Easing, Interpolation, Track};
    use glam::Vec3;

    fn clip(start: f32, duration: f32) -> Clip {
        let t = Track::new(
            0,
            Interpolation::Linear,
            vec![start, start + duration],
            vec![Vec3::ZERO, Vec3::X],
        )
        .unwrap();
        Clip::new("c", 1, vec![t], vec![], vec![]).unwrap()
    }

    const LINEAR: CrossfadeOptions = CrossfadeOptions {
        duration: 1.0,
        sync: false,
        warp: false,
        easing: Easing::Linear,
    };

    #[test]
    fn loops_with_the_clips_wrap_and_holds_without_looping() {
        let clips = [clip(0.5, 2.0)];
        let mut p = Playback::new(&clips);
        assert_eq!((p.clip(), p.time()), (Some(0), 0.5));
        p.advance(2.3);
        assert_eq!(p.time(), clips[0].wrap_time(0.5 + 2.3));
        p.set_looping(false);
        p.seek(0.5);
        p.advance(5.0);
        assert_eq!(p.time(), 2.5);
        p.advance(-9.0);
        assert_eq!(p.time(), 0.5);
        p.play(&clips, None).unwrap();
        let mut out = vec![];
        p.contributions(&mut out);
        assert!(out.is_empty() && p.time() == 0.0);
        assert!(p.play(&clips, Some(1)).is_err());
    }

    #[test]
    fn crossfade_weights_then_hand_over_keeps_the_incoming_clock() {
        let clips = [clip(0.0, 1.2), clip(0.3, 0.7)];
        let mut p = Playback::new(&clips);
        p.seek(0.2);
        p.crossfade_to(&clips, 1, LINEAR).unwrap();
        p.advance(0.4);
        let mut out = vec![];
        p.contributions(&mut out);
        let w = out[1].weight;
        assert!((w - 0.4).abs() < 1e-6 && (out[0].weight - (1.0 - w)).abs() < 1e-7);
        assert_eq!((out[0].clip, out[1].clip), (0, 1));
        assert!((out[0].time - 0.6).abs() < 1e-6 && (out[1].time - 0.7).abs() < 1e-6);
        assert_eq!(p.fade().map(|f| f.0), Some(1));
        p.advance(0.7);
        assert_eq!((p.clip(), p.fade()), (Some(1), None));
        // The incoming clip started at 0.3 and has played 1.1 s: wrapped into its 0.7 s.
        assert!((p.time() - clips[1].wrap_time(0.3 + 1.1)).abs() < 1e-6);
        p.contributions(&mut out);
        assert_eq!(out.len(), 1);
        // Seeking during a crossfade hands over first.
        p.crossfade_to(&clips, 0, LINEAR).unwrap();
        p.seek(0.1);
        assert_eq!((p.clip(), p.time()), (Some(0), 0.1));
    }
}
