//! Crossfades between looping clips: the outgoing clip's weight eases to 0 while the incoming one's
//! rises to 1, optionally at matching gait phase and with both clips time-warped to a common cycle.
//!
//! Without sync the incoming clip starts at its beginning and both play at their own speed, so a
//! walk's left step may blend with a run's right step. With sync the incoming clip starts at the
//! outgoing one's phase; with warping as well, both then advance one shared phase at a rate whose
//! cycle length moves from the outgoing clip's to the incoming one's with the blend weight (the
//! registration of Kovar and Gleicher's blends, on the [`PhaseMap`]'s markers).

use crate::anim::{Easing, PhaseMap};
use crate::error::{Error, Result};

/// Settings of one crossfade.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CrossfadeOptions {
    /// Seconds from all-outgoing to all-incoming.
    pub duration: f32,
    /// Start the incoming clip at the outgoing clip's phase.
    pub sync: bool,
    /// With `sync`: keep the phases together during the blend by warping both clips' time.
    pub warp: bool,
    /// Curve of the incoming weight over the crossfade.
    pub easing: Easing,
}

/// A crossfade in progress: playback clocks of both clips and the incoming clip's weight.
#[derive(Clone, Debug)]
pub struct Crossfade {
    from: PhaseMap,
    to: PhaseMap,
    options: CrossfadeOptions,
    elapsed: f64,
    /// Unbounded playback clocks (seconds on each clip's axis; each loop adds one duration), for
    /// root-motion deltas across wraps; f64 so that long playback keeps its precision.
    from_clock: f64,
    to_clock: f64,
    /// Shared phase when warping.
    phase: f64,
}

impl Crossfade {
    /// Starts a crossfade from a clip at playback clock `from_clock` to another. The phase maps say
    /// where each clip's cycle begins (normalised time or markers; unused without `sync`).
    pub fn new(
        from: PhaseMap,
        from_clock: f64,
        to: PhaseMap,
        options: CrossfadeOptions,
    ) -> Result<Crossfade> {
        if !options.duration.is_finite() || options.duration < 0.0 || !from_clock.is_finite() {
            return Err(Error::invalid(
                "crossfade",
                format!(
                    "duration {} or start time {from_clock} is not usable",
                    options.duration
                ),
            ));
        }
        if options.sync && from.marker_count() != to.marker_count() {
            return Err(Error::invalid(
                "crossfade",
                format!(
                    "cannot sync {} markers with {} markers",
                    from.marker_count(),
                    to.marker_count()
                ),
            ));
        }
        options.easing.validate()?;
        let phase = from.phase(from.wrap(from_clock)) as f64;
        let to_clock = if options.sync {
            to.time(phase as f32)
        } else {
            to.start()
        } as f64;
        Ok(Crossfade {
            from,
            to,
            options,
            elapsed: 0.0,
            from_clock,
            to_clock,
            phase,
        })
    }

    /// Advances by `dt` seconds of wall time.
    pub fn advance(&mut self, dt: f32) {
        let dt = if dt.is_finite() { dt.max(0.0) } else { 0.0 };
        if self.options.sync && self.options.warp && !self.finished() {
            let w = self.weight();
            let p = self.phase as f32;
            let cycle =
                (1.0 - w) * self.from.seconds_per_phase(p) + w * self.to.seconds_per_phase(p);
            let before = (self.from.time(p), self.to.time(p));
            self.phase += if cycle > 0.0 {
                (dt / cycle) as f64
            } else {
                0.0
            };
            let p = self.phase as f32;
            // Phase steps are far below half a loop, so each step is the short way round.
            self.from_clock += self.from.forward_step(before.0, self.from.time(p));
            self.to_clock += self.to.forward_step(before.1, self.to.time(p));
        } else {
            self.from_clock += dt as f64;
            self.to_clock += dt as f64;
        }
        self.elapsed += dt as f64;
    }

    /// Incoming clip's weight; the outgoing clip's is `1 - weight`.
    pub fn weight(&self) -> f32 {
        if self.options.duration <= 0.0 {
            return 1.0;
        }
        self.options
            .easing
            .apply((self.elapsed / self.options.duration as f64) as f32)
    }

    /// Whether the fade is over (the target clip plays alone).
    pub fn finished(&self) -> bool {
        self.elapsed >= self.options.duration as f64 - 1e-9
    }

    /// Playback clocks (unbounded; see [`crate::anim::RootMotion::delta`]).
    pub fn clocks(&self) -> (f64, f64) {
        (self.from_clock, self.to_clock)
    }

    /// Times to sample the two clips at, within their ranges.
    pub fn times(&self) -> (f32, f32) {
        (self.from.wrap(self.from_clock), self.to.wrap(self.to_clock))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::anim::{Clip, Interpolation, Track};
    use glam::Vec3;

    fn clip(duration: f32) -> Clip {
        let t = Track::new(
            0,
            Interpolation::Linear,
            vec![0.0, duration],
            vec![Vec3::ZERO, Vec3::X],
        )
        .unwrap();
        Clip::new("c", 1, vec![t], vec![], vec![]).unwrap()
    }

    #[test]
    fn warped_sync_keeps_phases_equal_and_cycle_length_moves_between_the_clips() {
        let (walk, run) = (clip(1.2), clip(0.7));
        // Walk steps at 0.1 and 0.7 (unevenly spaced), run at 0.3 and 0.62.
        let from = PhaseMap::markers(&walk, &[0.1, 0.7]).unwrap();
        let to = PhaseMap::markers(&run, &[0.3, 0.62]).unwrap();
        let options = CrossfadeOptions {
            duration: 2.0,
            sync: true,
            warp: true,
            easing: Easing::Linear,
        };
        let mut x = Crossfade::new(from.clone(), 5.0 * 1.2 + 0.4, to.clone(), options).unwrap();
        assert!((to.phase(x.times().1) - from.phase(x.times().0)).abs() < 1e-5);
        let (c0, d0) = x.clocks();
        let mut prev = x.clocks();
        for _ in 0..120 {
            x.advance(1.0 / 60.0);
            let (a, b) = x.times();
            let d = (to.phase(b) - from.phase(a)).abs();
            assert!(
                !(1e-4..=1.0 - 1e-4).contains(&d),
                "phases {} vs {}",
                from.phase(a),
                to.phase(b)
            );
            assert!(x.clocks().0 > prev.0 && x.clocks().1 > prev.1);
            prev = x.clocks();
        }
        assert!(x.finished() && x.weight() == 1.0);
        assert!(x.clocks().0 - c0 > 2.0 && x.clocks().1 - d0 < 2.0);
        // On normalised time, as the shared cycle shortens from 1.2 s to 0.7 s, the walk plays faster
        // than real time and the run slower: with a linear weight the phase rate is 1 / (1.2 - 0.25 t).
        let (nf, nt) = (PhaseMap::normalized(&walk), PhaseMap::normalized(&run));
        let mut z = Crossfade::new(nf, 0.3, nt, options).unwrap();
        (0..1200).for_each(|_| z.advance(2.0 / 1200.0));
        let phases = (1.2f64 / 0.7).ln() / 0.25; // ∫₀² dt / (1.2 - 0.25 t)
        assert!(
            (z.clocks().0 - 0.3 - 1.2 * phases).abs() < 1e-3,
            "{}",
            z.clocks().0
        );
        assert!(
            (z.clocks().1 - 0.7 * 0.3 / 1.2 - 0.7 * phases).abs() < 1e-3,
            "{}",
            z.clocks().1
        );
        // Unsynced: the incoming clip starts at its beginning and runs at real time.
        let plain = CrossfadeOptions {
            sync: false,
            ..options
        };
        let mut y = Crossfade::new(from, 0.4, to, plain).unwrap();
        assert_eq!(y.times().1, 0.0);
        y.advance(0.5);
        assert!((y.times().1 - 0.5).abs() < 1e-6 && (y.weight() - 0.25).abs() < 1e-6);
    }
}
