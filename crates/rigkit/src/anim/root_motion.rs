//! Root motion: the root joint's horizontal translation and heading, taken out of a clip (which
//! then plays in place) and handed to the caller as deltas that move the character instead.
//!
//! The horizontal plane is XZ and the heading is the rotation about +Y, both in the root joint's
//! parent space (model space for a root without parent, as in BVH). The heading is the twist of the
//! root's rotation about Y; the swing that remains (pelvis tilt and roll) stays in the clip.
//! Planar frames are f64 so that a character walking for hours accumulates no rounding drift.

use glam::{DVec2, Quat, Vec3};

use crate::anim::{Clip, Interpolation, Track};
use crate::error::{Error, Result};
use crate::math::Transform;

/// A rigid motion of the ground plane: translation in XZ, then rotation `yaw` (radians) about +Y.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Planar {
    /// Position on the ground plane (x, z).
    pub position: DVec2,
    /// Heading about +Y, radians.
    pub yaw: f64,
}

impl Planar {
    /// No move, no turn.
    pub const IDENTITY: Planar = Planar {
        position: DVec2::ZERO,
        yaw: 0.0,
    };

    /// `self ∘ other`: `other` expressed in `self`'s frame.
    pub fn then(&self, other: &Planar) -> Planar {
        Planar {
            position: self.position + rotate(other.position, self.yaw),
            yaw: self.yaw + other.yaw,
        }
    }

    /// The motion that undoes this one.
    pub fn inverse(&self) -> Planar {
        Planar {
            position: -rotate(self.position, -self.yaw),
            yaw: -self.yaw,
        }
    }

    /// `self` applied to a transform of the same space (e.g. an in-place root), in f64 until the end.
    pub fn apply(&self, t: &Transform) -> Transform {
        let p = rotate(
            DVec2::new(t.translation.x as f64, t.translation.z as f64),
            self.yaw,
        ) + self.position;
        Transform {
            translation: Vec3::new(p.x as f32, t.translation.y, p.y as f32),
            rotation: (Quat::from_rotation_y(self.yaw as f32) * t.rotation).normalize(),
            scale: t.scale,
        }
    }

    /// Weighted average of motions (deltas of clips being blended); weights need not sum to 1.
    pub fn blend(parts: &[(Planar, f32)]) -> Planar {
        let total: f64 = parts.iter().map(|&(_, w)| w.max(0.0) as f64).sum();
        if total <= 0.0 {
            return Planar::IDENTITY;
        }
        let mut sum = Planar::IDENTITY;
        for (p, w) in parts {
            let w = w.max(0.0) as f64 / total;
            sum.position += p.position * w;
            sum.yaw += p.yaw * w;
        }
        sum
    }
}

/// `(x, z)` rotated by `yaw` about +Y: `Quat::from_rotation_y(yaw) * (x, 0, z)`.
fn rotate(v: DVec2, yaw: f64) -> DVec2 {
    let (s, c) = yaw.sin_cos();
    DVec2::new(c * v.x + s * v.y, -s * v.x + c * v.y)
}

/// Heading of a rotation: twice the angle of its twist about +Y.
fn heading(q: Quat) -> f64 {
    2.0 * (q.y as f64).atan2(q.w as f64)
}

/// The planar trajectory removed from a clip, on a regular frame grid.
#[derive(Clone, Debug)]
pub struct RootMotion {
    start: f32,
    frame_time: f32,
    /// Motion since the first frame, `m(t_k) = M(t_0)⁻¹ ∘ M(t_k)`, heading unwrapped.
    relative: Vec<Planar>,
    /// The root's planar frame at the first frame.
    origin: Planar,
}

impl RootMotion {
    /// Splits `clip` into an in-place clip and its root motion. On the frame grid, placing the
    /// in-place root by the accumulated motion gives the original root back exactly (to rounding);
    /// between frames the position still does, the rotation to second order in the per-frame turn. `joint` is the root (e.g. the hips),
    /// `rest` the skeleton's rest pose; the root's tracks are resampled at `fps` (rounded so that
    /// frames fall on the clip's start and end) and the in-place root keeps its first frame's
    /// horizontal position and heading.
    pub fn extract(
        clip: &Clip,
        rest: &[Transform],
        joint: usize,
        fps: f32,
    ) -> Result<(Clip, RootMotion)> {
        clip.check_joint_count(rest.len())?;
        if joint >= rest.len() {
            return Err(Error::invalid(
                "root motion joint",
                format!("{joint} is not below {}", rest.len()),
            ));
        }
        if !(fps.is_finite() && fps > 0.0) {
            return Err(Error::invalid(
                "root motion fps",
                format!("{fps} is not a positive number"),
            ));
        }
        let frames = (clip.duration() as f64 * fps as f64).round().max(1.0);
        if frames > 1e8 {
            return Err(Error::invalid(
                "root motion fps",
                format!("{fps} gives {frames} frames for clip '{}'", clip.name),
            ));
        }
        let frames = frames as usize;
        let frame_time = if clip.duration() > 0.0 {
            clip.duration() / frames as f32
        } else {
            0.0
        };
        let t_track = clip
            .translations()
            .iter()
            .find(|t| t.joint as usize == joint);
        let r_track = clip.rotations().iter().find(|t| t.joint as usize == joint);
        let (mut ct, mut cr) = (0, 0);
        let mut times = Vec::with_capacity(frames + 1);
        let mut absolute = Vec::with_capacity(frames + 1);
        let mut in_place_t = Vec::with_capacity(frames + 1);
        let mut in_place_r = Vec::with_capacity(frames + 1);
        let mut prev_yaw = 0.0f64;
        for k in 0..=frames {
            let t = if k == frames {
                clip.end()
            } else {
                clip.start() + k as f32 * frame_time
            };
            let p = t_track.map_or(rest[joint].translation, |tr| tr.sample(t, &mut ct));
            let q = r_track.map_or(rest[joint].rotation, |tr| tr.sample(t, &mut cr));
            let mut yaw = heading(q);
            if k > 0 {
                yaw -= std::f64::consts::TAU * ((yaw - prev_yaw) / std::f64::consts::TAU).round();
            }
            prev_yaw = yaw;
            let twist = Quat::from_rotation_y(yaw as f32);
            times.push(t);
            absolute.push(Planar {
                position: DVec2::new(p.x as f64, p.z as f64),
                yaw,
            });
            in_place_t.push(p);
            in_place_r.push((twist.conjugate() * q).normalize()); // the swing
        }
        let origin = absolute[0];
        let relative: Vec<Planar> = absolute.iter().map(|m| origin.inverse().then(m)).collect();
        for (k, m) in absolute.iter().enumerate() {
            // In place: origin ∘ M(t)⁻¹ applied to the root, whose planar part is M(t) itself.
            let here = origin.then(&m.inverse());
            let p = rotate(
                DVec2::new(in_place_t[k].x as f64, in_place_t[k].z as f64),
                here.yaw,
            ) + here.position;
            in_place_t[k] = Vec3::new(p.x as f32, in_place_t[k].y, p.y as f32);
            in_place_r[k] = (Quat::from_rotation_y(origin.yaw as f32) * in_place_r[k]).normalize();
        }
        let translations = clip
            .translations()
            .iter()
            .filter(|t| t.joint as usize != joint)
            .cloned();
        let rotations = clip
            .rotations()
            .iter()
            .filter(|t| t.joint as usize != joint)
            .cloned();
        let grid = if frames == 1 && frame_time == 0.0 {
            vec![times[0]]
        } else {
            times
        };
        let n = grid.len();
        let root_t = Track::new(
            joint as u32,
            Interpolation::Linear,
            grid.clone(),
            in_place_t[..n].to_vec(),
        )?;
        let root_r = Track::new(
            joint as u32,
            Interpolation::Linear,
            grid,
            in_place_r[..n].to_vec(),
        )?;
        let in_place = Clip::new(
            format!("{} (in place)", clip.name),
            rest.len(),
            translations.chain([root_t]).collect(),
            rotations.chain([root_r]).collect(),
            clip.scales().to_vec(),
        )?;
        Ok((
            in_place,
            RootMotion {
                start: clip.start(),
                frame_time,
                relative,
                origin,
            },
        ))
    }

    /// The root's planar frame at the clip's first frame: where a character playing the in-place
    /// clip from the start stands (see [`RootMotion::place`]).
    pub fn origin(&self) -> Planar {
        self.origin
    }

    /// Length of the extracted motion, seconds.
    pub fn duration(&self) -> f64 {
        self.frame_time as f64 * (self.relative.len() - 1) as f64
    }

    /// Motion over one whole loop.
    pub fn loop_delta(&self) -> Planar {
        self.relative[self.relative.len() - 1]
    }

    /// Per-frame deltas on the extraction grid: delta `k` moves from frame `k` to `k + 1`.
    pub fn frame_deltas(&self) -> impl Iterator<Item = Planar> + '_ {
        self.relative.windows(2).map(|w| w[0].inverse().then(&w[1]))
    }

    /// Motion since the first frame at clip time `t` (clamped to the clip), interpolated linearly.
    fn relative_at(&self, t: f64) -> Planar {
        let last = self.relative.len() - 1;
        if self.frame_time <= 0.0 || last == 0 {
            return self.relative[0];
        }
        let u = ((t - self.start as f64) / self.frame_time as f64).clamp(0.0, last as f64);
        let k = (u.floor() as usize).min(last - 1);
        let f = u - k as f64;
        let (a, b) = (self.relative[k], self.relative[k + 1]);
        Planar {
            position: a.position.lerp(b.position, f),
            yaw: a.yaw + (b.yaw - a.yaw) * f,
        }
    }

    /// Motion from playback time `from` to `to` (seconds on the clip's axis, unbounded: each whole
    /// duration past the end is one more loop), in the character's frame at `from`. Deltas of
    /// consecutive intervals compose to the delta of their union, across loop wraps, so an
    /// accumulator ([`Planar::then`]) does not drift whatever the time step.
    pub fn delta(&self, from: f64, to: f64) -> Planar {
        let d = self.duration();
        if d <= 0.0 {
            return Planar::IDENTITY;
        }
        let split = |t: f64| {
            let loops = ((t - self.start as f64) / d).floor();
            (loops as i64, t - loops * d)
        };
        let ((k0, t0), (k1, t1)) = (split(from), split(to));
        let step = if k1 >= k0 {
            self.loop_delta()
        } else {
            self.loop_delta().inverse()
        };
        let mut m = self.relative_at(t0).inverse();
        for _ in 0..(k1 - k0).unsigned_abs() {
            m = m.then(&step);
        }
        m.then(&self.relative_at(t1))
    }

    /// Places the in-place root of frame time `t` for a character whose accumulated planar frame is
    /// `mover` (start it at [`RootMotion::origin`] to reproduce the clip's own path).
    pub fn place(&self, mover: &Planar, in_place_root: &Transform) -> Transform {
        mover.then(&self.origin.inverse()).apply(in_place_root)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::anim::SamplingCache;
    use glam::{DMat4, DQuat, DVec3};
    use proptest::prelude::*;

    fn dmat(t: &Transform) -> DMat4 {
        DMat4::from_rotation_translation(
            DQuat::from_xyzw(
                t.rotation.x as f64,
                t.rotation.y as f64,
                t.rotation.z as f64,
                t.rotation.w as f64,
            ),
            DVec3::new(
                t.translation.x as f64,
                t.translation.y as f64,
                t.translation.z as f64,
            ),
        )
    }

    /// A root that walks along a curve, turning, with bob and tilt: keys at 30 Hz.
    fn walking_clip(speed: f32, turn: f32, duration: f32, phase: f32) -> Clip {
        let n = (duration * 30.0).round() as usize;
        let times: Vec<f32> = (0..=n).map(|k| k as f32 * duration / n as f32).collect();
        let tr: Vec<Vec3> = times
            .iter()
            .map(|&t| {
                let yaw = turn * t;
                Vec3::new(
                    speed * t * yaw.cos() + 0.3,
                    0.9 + 0.02 * (t * 12.0 + phase).sin(),
                    speed * t * yaw.sin() - 0.2,
                )
            })
            .collect();
        let rot: Vec<Quat> = times
            .iter()
            .map(|&t| {
                Quat::from_rotation_y(turn * t + 0.4)
                    * Quat::from_rotation_x(0.1 * (t * 6.0 + phase).sin())
            })
            .collect();
        let t = Track::new(0, Interpolation::Linear, times.clone(), tr).unwrap();
        let r = Track::new(0, Interpolation::Linear, times, rot).unwrap();
        Clip::new("walk", 2, vec![t], vec![r], vec![]).unwrap()
    }

    proptest! {
        #[test]
        fn extraction_then_reapplication_rebuilds_ten_loops(
            speed in 0.0f32..3.0, turn in -2.0f32..2.0, duration in 0.5f32..2.0, phase in 0.0f32..6.0,
            steps in proptest::collection::vec(0.001f64..0.05, 1..4),
        ) {
            let clip = walking_clip(speed, turn, duration, phase);
            let rest = [Transform::IDENTITY; 2];
            let (in_place, motion) = RootMotion::extract(&clip, &rest, 0, 30.0).unwrap();
            let (d, start, end) = (clip.duration() as f64, clip.start(), clip.end());
            // Loop k of the original path: the clip carried by (end frame ∘ start frame⁻¹)^k, in matrices.
            let frame = |t: &Transform| {
                let yaw = heading(t.rotation);
                DMat4::from_translation(DVec3::new(t.translation.x as f64, 0.0, t.translation.z as f64))
                    * DMat4::from_rotation_y(yaw)
            };
            let (first, last) = (clip.sample_pose(&rest, start).unwrap()[0], clip.sample_pose(&rest, end).unwrap()[0]);
            let carry = frame(&last) * frame(&first).inverse();
            let mut mover = motion.origin();
            let (mut time, mut i) = (start as f64, 0);
            let mut cache = SamplingCache::new(&in_place);
            let mut pose = rest;
            while time < start as f64 + 10.0 * d {
                let next = time + steps[i % steps.len()];
                i += 1;
                mover = mover.then(&motion.delta(time, next));
                time = next;
                let loops = ((time - start as f64) / d).floor();
                let local = (time - loops * d) as f32;
                in_place.sample(local, &mut cache, &mut pose).unwrap();
                let rebuilt = dmat(&motion.place(&mover, &pose[0]));
                let original = carry.powi_rigid(loops as u32) * dmat(&clip.sample_pose(&rest, local).unwrap()[0]);
                let err = (rebuilt.w_axis - original.w_axis).length();
                let scale = original.w_axis.truncate().length().max(1.0);
                prop_assert!(err <= 1e-5 * scale, "error {err} at time {time} (loop {loops})");
                // Between frames the heading is interpolated apart from the swing: second order in
                // the per-frame turn (here up to 0.07 rad) times the tilt (0.1 rad).
                prop_assert!((rebuilt.x_axis - original.x_axis).length() < 2e-3);
            }
        }
    }

    trait PowRigid {
        fn powi_rigid(&self, n: u32) -> DMat4;
    }

    impl PowRigid for DMat4 {
        fn powi_rigid(&self, n: u32) -> DMat4 {
            (0..n).fold(DMat4::IDENTITY, |m, _| m * *self)
        }
    }

    #[test]
    fn in_place_root_stays_at_its_start_and_deltas_sum_to_the_loop() {
        let clip = walking_clip(1.5, 0.7, 1.0, 0.0);
        let rest = [Transform::IDENTITY; 2];
        let (in_place, motion) = RootMotion::extract(&clip, &rest, 0, 30.0).unwrap();
        let p0 = in_place.sample_pose(&rest, 0.0).unwrap()[0];
        for k in 0..=60 {
            let p = in_place.sample_pose(&rest, k as f32 / 60.0).unwrap()[0];
            assert!(
                (p.translation.x - p0.translation.x).abs() < 1e-5
                    && (p.translation.z - p0.translation.z).abs() < 1e-5
            );
            assert!((heading(p.rotation) - heading(p0.rotation)).abs() < 1e-5);
        }
        let sum = motion
            .frame_deltas()
            .fold(Planar::IDENTITY, |a, d| a.then(&d));
        assert!((sum.position - motion.loop_delta().position).length() < 1e-9);
        assert!(RootMotion::extract(&clip, &rest, 5, 30.0).is_err());
        assert!(RootMotion::extract(&clip, &rest, 0, 0.0).is_err());
    }
}
