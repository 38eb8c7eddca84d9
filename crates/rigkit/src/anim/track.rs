//! Keyframe tracks and their interpolation (step, linear/slerp, cubic Hermite as glTF defines it).

use glam::{Quat, Vec3};

use crate::error::{Error, Result};

/// How values between two keys are computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interpolation {
    /// The earlier key's value until the next key.
    Step,
    /// Linear for vectors, spherical (shortest arc) for rotations.
    Linear,
    /// Cubic Hermite with per-key in/out tangents; values are stored `[in, value, out]` per key.
    CubicSpline,
}

/// What a track animates.
pub trait Keyable: Copy + Sized {
    /// The key kind's name, for messages.
    const NAME: &'static str;
    /// Interpolates between two keys, `t` in [0, 1].
    fn lerp_key(a: Self, b: Self, t: f32) -> Self;
    /// `a*ha + b*hb + c*hc + d*hd`, the Hermite basis combination.
    fn hermite(p0: Self, m0: Self, p1: Self, m1: Self, h: [f32; 4]) -> Self;
    /// Whether every component is finite.
    fn is_finite_key(&self) -> bool;
}

/// Scalar channels (blend parameters, weights, curves of any one value).
impl Keyable for f32 {
    const NAME: &'static str = "scalar";
    #[inline]
    fn lerp_key(a: Self, b: Self, t: f32) -> Self {
        a + (b - a) * t
    }
    #[inline]
    fn hermite(p0: Self, m0: Self, p1: Self, m1: Self, h: [f32; 4]) -> Self {
        p0 * h[0] + m0 * h[1] + p1 * h[2] + m1 * h[3]
    }
    fn is_finite_key(&self) -> bool {
        self.is_finite()
    }
}

impl Keyable for Vec3 {
    const NAME: &'static str = "vec3";
    #[inline]
    fn lerp_key(a: Self, b: Self, t: f32) -> Self {
        a + (b - a) * t
    }
    #[inline]
    fn hermite(p0: Self, m0: Self, p1: Self, m1: Self, h: [f32; 4]) -> Self {
        p0 * h[0] + m0 * h[1] + p1 * h[2] + m1 * h[3]
    }
    fn is_finite_key(&self) -> bool {
        self.is_finite()
    }
}

impl Keyable for Quat {
    const NAME: &'static str = "quat";
    #[inline]
    fn lerp_key(a: Self, b: Self, t: f32) -> Self {
        slerp(a, b, t)
    }
    #[inline]
    fn hermite(p0: Self, m0: Self, p1: Self, m1: Self, h: [f32; 4]) -> Self {
        let v = glam::Vec4::from(p0) * h[0]
            + glam::Vec4::from(m0) * h[1]
            + glam::Vec4::from(p1) * h[2]
            + glam::Vec4::from(m1) * h[3];
        Quat::from_vec4(v).normalize()
    }
    fn is_finite_key(&self) -> bool {
        self.is_finite()
    }
}

/// Shortest-arc spherical interpolation, falling back to normalized lerp when the keys are so close
/// that `sin θ` loses precision (the glTF specification's reference implementation does the same).
/// This is the plain scalar form, for single tracks; [`crate::anim::Clip::sample`] computes the
/// same weights four tracks at a time by a series (`anim::packed`; equal to float precision).
#[inline]
pub fn slerp(a: Quat, mut b: Quat, t: f32) -> Quat {
    let mut d = a.dot(b);
    if d < 0.0 {
        b = -b;
        d = -d;
    }
    let (wa, wb) = if d > 0.9995 {
        (1.0 - t, t)
    } else {
        let theta = d.acos();
        let s = theta.sin().recip();
        (((1.0 - t) * theta).sin() * s, (t * theta).sin() * s)
    };
    Quat::from_vec4(glam::Vec4::from(a) * wa + glam::Vec4::from(b) * wb).normalize()
}

/// Keys of one animated property of one joint.
#[derive(Clone, Debug)]
pub struct Track<T> {
    /// The joint the track animates.
    pub joint: u32,
    /// How values between the keys are found.
    pub interpolation: Interpolation,
    /// Strictly increasing key times, seconds.
    pub times: Vec<f32>,
    /// One value per key, or three (`in`, `value`, `out`) for [`Interpolation::CubicSpline`].
    pub values: Vec<T>,
}

impl<T: Keyable> Track<T> {
    /// Validates key times (finite, strictly increasing), value count and finiteness.
    pub fn new(
        joint: u32,
        interpolation: Interpolation,
        times: Vec<f32>,
        values: Vec<T>,
    ) -> Result<Self> {
        let element = || format!("{} track of joint {joint}", T::NAME);
        if times.is_empty() {
            return Err(Error::invalid(element(), "has no keys"));
        }
        let per_key = if interpolation == Interpolation::CubicSpline {
            3
        } else {
            1
        };
        if values.len() != times.len() * per_key {
            return Err(Error::invalid(
                element(),
                format!(
                    "{} values for {} keys (expected {})",
                    values.len(),
                    times.len(),
                    times.len() * per_key
                ),
            ));
        }
        if let Some(k) = times.iter().position(|t| !t.is_finite()) {
            return Err(Error::invalid(
                element(),
                format!("key {k} has a non-finite time"),
            ));
        }
        if let Some(k) = times.windows(2).position(|w| w[1] <= w[0]) {
            return Err(Error::invalid(
                element(),
                format!(
                    "key times are not increasing at key {} ({} then {})",
                    k + 1,
                    times[k],
                    times[k + 1]
                ),
            ));
        }
        if let Some(k) = values.iter().position(|v| !v.is_finite_key()) {
            return Err(Error::invalid(
                element(),
                format!("value {k} is not finite"),
            ));
        }
        Ok(Track {
            joint,
            interpolation,
            times,
            values,
        })
    }

    /// Time of the first key, seconds.
    pub fn start(&self) -> f32 {
        self.times[0]
    }

    /// Time of the last key, seconds.
    pub fn end(&self) -> f32 {
        self.times[self.times.len() - 1]
    }

    /// The key value `k` (the middle of the triplet for cubic splines).
    #[inline]
    pub fn key_value(&self, k: usize) -> T {
        match self.interpolation {
            Interpolation::CubicSpline => self.values[3 * k + 1],
            _ => self.values[k],
        }
    }

    /// Value at `time`, holding the first and last keys outside the track's range.
    ///
    /// `cursor` is the key found by the previous call; forward playback then costs a comparison or
    /// two instead of a search.
    #[inline]
    pub fn sample(&self, time: f32, cursor: &mut u32) -> T {
        let times = &self.times;
        let last = times.len() - 1;
        if time <= times[0] || last == 0 {
            *cursor = 0;
            return self.key_value(0);
        }
        if time >= times[last] {
            *cursor = last as u32;
            return self.key_value(last);
        }
        let k = key_before(times, time, *cursor as usize);
        *cursor = k as u32;
        let (t0, t1) = (times[k], times[k + 1]);
        let dt = t1 - t0;
        let u = (time - t0) / dt;
        match self.interpolation {
            Interpolation::Step => self.values[k],
            Interpolation::Linear => T::lerp_key(self.values[k], self.values[k + 1], u),
            Interpolation::CubicSpline => {
                let h = hermite(u, dt);
                let v = &self.values;
                T::hermite(v[3 * k + 1], v[3 * k + 2], v[3 * k + 4], v[3 * k + 3], h)
            }
        }
    }
}

/// The key `k < times.len() - 1` with `times[k] <= time < times[k + 1]`, for a `time` strictly
/// inside the keys, searched from `guess` (the previous key, or an estimate): playback forward
/// usually finds the same or the next key, one back is checked too (a small step back), else a
/// binary search (a seek or a loop wrap). The key found does not depend on the guess.
#[inline]
pub(crate) fn key_before(times: &[f32], time: f32, guess: usize) -> usize {
    let last = times.len() - 1;
    let mut k = guess.min(last - 1);
    if times[k] > time {
        if k > 0 && times[k - 1] <= time {
            k - 1
        } else {
            times.partition_point(|&t| t <= time) - 1
        }
    } else {
        // `time < times[last]` keeps `k + 1 <= last`.
        let mut steps = 0;
        while times[k + 1] <= time {
            k += 1;
            steps += 1;
            if steps == 8 {
                return times.partition_point(|&t| t <= time) - 1;
            }
        }
        k
    }
}

/// Hermite basis at `u` over a key interval of `dt` (glTF's CUBICSPLINE): weights of the first
/// value, its out-tangent, the second value and its in-tangent (`dt = 1` leaves the tangent
/// terms without the duration, exactly).
#[inline]
pub(crate) fn hermite(u: f32, dt: f32) -> [f32; 4] {
    let (u2, u3) = (u * u, u * u * u);
    [
        2.0 * u3 - 3.0 * u2 + 1.0,
        (u3 - 2.0 * u2 + u) * dt,
        -2.0 * u3 + 3.0 * u2,
        (u3 - u2) * dt,
    ]
}
