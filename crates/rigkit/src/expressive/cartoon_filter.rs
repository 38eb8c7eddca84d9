//! The cartoon animation filter (Wang, Drucker, Agrawala & Cohen, "The Cartoon Animation
//! Filter", SIGGRAPH 2006): `x*(t) = x(t) − A · (x ⊗ σ²·LoG_σ)(t)`, where `LoG_σ = G_σ''` is the
//! second derivative of a Gaussian in time. Subtracting a smoothed second derivative adds a
//! counter-motion before each change (anticipation) and an overshoot after it (follow-through).
//!
//! The kernel is scaled by `σ²` so that `A` has no unit: a unit step gains an anticipation and
//! an overshoot of `A·e^{-1/2}/√(2π) ≈ 0.242·A`, `σ` before and after it; a ramp of slope `v`
//! starting at `t₀` gains a dip of `A·v·σ/√(2π)` at `t₀`.
//!
//! The discrete kernel is the exact convolution of `σ²G''` with the piecewise-linear signal
//! through the samples: `w_k = σ²(G((k+1)h) − 2G(kh) + G((k−1)h))/h`, so on any signal that is
//! linear between frames the result at the frames equals the continuous convolution. The
//! signal is extended by its end values, so a clip that starts or ends at rest stays so.
//! Rotations are filtered in the log map around the joint's mean rotation over the clip.

use glam::Vec3;

use crate::error::{Error, Result};
use crate::expressive::{exp_around, log_around, mean_rotation, Frames};
use crate::skeleton::Skeleton;

/// Strength and timing of the filter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CartoonFilter {
    /// Width of the Gaussian, seconds: how long before a change the anticipation comes.
    pub sigma: f32,
    /// Strength `A` (no unit; 0 leaves the motion unchanged).
    pub amplitude: f32,
}

impl Default for CartoonFilter {
    fn default() -> Self {
        CartoonFilter {
            sigma: 0.1,
            amplitude: 1.0,
        }
    }
}

impl CartoonFilter {
    /// Checks `sigma > 0` and finite values.
    pub fn validate(&self) -> Result<()> {
        if !(self.sigma.is_finite() && self.sigma > 0.0 && self.amplitude.is_finite()) {
            return Err(Error::invalid(
                "cartoon filter",
                format!(
                    "sigma {} must be positive and amplitude {} finite",
                    self.sigma, self.amplitude
                ),
            ));
        }
        Ok(())
    }

    /// An automatic strength for carrying a load: a heavier load (`load_ratio` = load mass over
    /// body mass) gives a stronger and slower anticipation, `A = A₀(1 + r)`, `σ = σ₀√(1 + r)`,
    /// the seed's "softer or stronger anticipation for a light or heavy load". This is a chosen
    /// rule, not the paper's.
    pub fn for_load(base: CartoonFilter, load_ratio: f32) -> Result<CartoonFilter> {
        if !(load_ratio.is_finite() && load_ratio >= 0.0) {
            return Err(Error::invalid(
                "cartoon filter load",
                format!("load ratio {load_ratio} must be 0 or more"),
            ));
        }
        let f = CartoonFilter {
            sigma: base.sigma * (1.0 + load_ratio).sqrt(),
            amplitude: base.amplitude * (1.0 + load_ratio),
        };
        f.validate()?;
        Ok(f)
    }

    /// An automatic strength for a jump of `height` (model units) by a character whose legs are
    /// `leg_length` long: `A = A₀ · (1 + height / leg_length)`, so a higher jump gets a
    /// proportionally deeper crouch on top of the filter's own growth with the motion's size.
    /// A chosen rule, not the paper's.
    pub fn for_jump(base: CartoonFilter, height: f32, leg_length: f32) -> Result<CartoonFilter> {
        if !(height.is_finite() && height >= 0.0 && leg_length.is_finite() && leg_length > 0.0) {
            return Err(Error::invalid(
                "cartoon filter jump",
                format!("height {height} must be 0 or more, leg length {leg_length} positive"),
            ));
        }
        let f = CartoonFilter {
            sigma: base.sigma,
            amplitude: base.amplitude * (1.0 + height / leg_length),
        };
        f.validate()?;
        Ok(f)
    }
}

/// The Gaussian `G_σ(t)`, in f64.
fn gauss(sigma: f64, t: f64) -> f64 {
    (-0.5 * (t / sigma).powi(2)).exp() / ((2.0 * std::f64::consts::PI).sqrt() * sigma)
}

/// The discrete kernel `w_{-K..=K}` for frames `dt` apart (`K = ⌈6σ/dt⌉ + 1`).
pub fn kernel(sigma: f32, dt: f32) -> Vec<f64> {
    let (s, h) = (sigma as f64, dt as f64);
    let k = (6.0 * s / h).ceil() as i64 + 1;
    (-k..=k)
        .map(|i| {
            let t = i as f64 * h;
            s * s * (gauss(s, t + h) - 2.0 * gauss(s, t) + gauss(s, t - h)) / h
        })
        .collect()
}

/// `A · (x ⊗ σ²G'')` at every sample of `x` (frames `dt` apart, ends extended).
pub fn response(x: &[f64], dt: f32, filter: &CartoonFilter) -> Vec<f64> {
    let w = kernel(filter.sigma, dt);
    let k = (w.len() / 2) as i64;
    let n = x.len() as i64;
    let a = filter.amplitude as f64;
    (0..n)
        .map(|i| {
            let mut sum = 0.0;
            for (m, wm) in (-k..=k).zip(&w) {
                let j = (i - m).clamp(0, n - 1);
                // The full kernel sums to zero; differences keep constants exact when truncated.
                sum += wm * (x[j as usize] - x[i as usize]);
            }
            a * sum
        })
        .collect()
}

/// The filtered signal `x − A·(x ⊗ σ²G'')`.
pub fn filter_signal(x: &[f64], dt: f32, filter: &CartoonFilter) -> Vec<f64> {
    response(x, dt, filter)
        .iter()
        .zip(x)
        .map(|(r, v)| v - r)
        .collect()
}

fn filter_vec3(values: &[Vec3], dt: f32, filter: &CartoonFilter) -> Vec<Vec3> {
    let mut out = vec![Vec3::ZERO; values.len()];
    for c in 0..3 {
        let x: Vec<f64> = values.iter().map(|v| v[c] as f64).collect();
        for (o, y) in out.iter_mut().zip(filter_signal(&x, dt, filter)) {
            o[c] = y as f32;
        }
    }
    out
}

/// Which channels the filter changes.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Selection {
    /// Joints whose local rotation is filtered.
    pub rotations: Vec<usize>,
    /// Joints whose local translation is filtered (usually the root).
    pub translations: Vec<usize>,
}

impl Selection {
    /// Every joint's rotation and the translation of `root`.
    pub fn all(skeleton: &Skeleton, root: usize) -> Selection {
        Selection {
            rotations: (0..skeleton.len()).collect(),
            translations: vec![root],
        }
    }
}

/// Filters the selected channels of `frames` in place (rotations in the log map around each
/// joint's mean rotation over the frames).
pub fn apply(frames: &mut Frames, selection: &Selection, filter: &CartoonFilter) -> Result<()> {
    filter.validate()?;
    let j = frames.joint_count;
    if let Some(&bad) = selection
        .rotations
        .iter()
        .chain(&selection.translations)
        .find(|&&b| b >= j)
    {
        return Err(Error::invalid(
            "cartoon filter",
            format!("joint {bad} is out of range ({j} joints)"),
        ));
    }
    let dt = frames.frame_time;
    for &joint in &selection.rotations {
        let mut col = frames.column(joint);
        let qs: Vec<_> = col.iter().map(|t| t.rotation).collect();
        let mean = mean_rotation(&qs);
        let logs: Vec<Vec3> = qs.iter().map(|&q| log_around(mean, q)).collect();
        for (t, v) in col.iter_mut().zip(filter_vec3(&logs, dt, filter)) {
            t.rotation = exp_around(mean, v);
        }
        frames.set_column(joint, &col);
    }
    for &joint in &selection.translations {
        let mut col = frames.column(joint);
        let ps: Vec<Vec3> = col.iter().map(|t| t.translation).collect();
        for (t, p) in col.iter_mut().zip(filter_vec3(&ps, dt, filter)) {
            t.translation = p;
        }
        frames.set_column(joint, &col);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const H: f32 = 1.0 / 1000.0;

    /// The analytic response to a unit step at `t0`: `A σ² G'(t − t0)`.
    fn step_response(f: &CartoonFilter, t: f64) -> f64 {
        let s = f.sigma as f64;
        f.amplitude as f64 * s * s * (-t / (s * s)) * gauss(s, t)
    }

    /// Parabola through three samples: (offset of the extremum in samples, its value).
    fn vertex(y0: f64, y1: f64, y2: f64) -> (f64, f64) {
        let d = y0 - 2.0 * y1 + y2;
        let off = 0.5 * (y0 - y2) / d;
        (off, y1 - 0.25 * (y0 - y2) * off)
    }

    #[test]
    fn ramp_matches_the_analytic_convolution() {
        // x = v·max(0, t): x'' = v δ(t), so the response is A v σ² G(t), peak A v σ/√(2π) at 0.
        let f = CartoonFilter {
            sigma: 0.08,
            amplitude: 1.5,
        };
        let v = 2.0;
        let n = 2001i64;
        let t: Vec<f64> = (0..n).map(|i| (i - 1000) as f64 * H as f64).collect();
        let x: Vec<f64> = t.iter().map(|&t| v * t.max(0.0)).collect();
        let r = response(&x, H, &f);
        let s = f.sigma as f64;
        for (i, &ti) in t.iter().enumerate().skip(500).take(1000) {
            let want = f.amplitude as f64 * v * s * s * gauss(s, ti);
            assert!((r[i] - want).abs() < 1e-4, "t = {ti}: {} vs {want}", r[i]);
        }
        // The dip of the filtered ramp: a kink at t = 0 (the response's peak, where the ramp
        // starts), depth A v σ/√(2π).
        let y = filter_signal(&x, H, &f);
        let i = (0..y.len()).min_by(|&a, &b| y[a].total_cmp(&y[b])).unwrap();
        let want_depth = -(f.amplitude as f64) * v * s / (2.0 * std::f64::consts::PI).sqrt();
        assert_eq!(i, 1000);
        assert!((y[i] - want_depth).abs() < 1e-4, "{} vs {want_depth}", y[i]);
    }

    #[test]
    fn step_matches_the_analytic_convolution() {
        // A step from 0 to 1 at t0 = -h/2 (between two frames): anticipation
        // -A e^{-1/2}/√(2π) at t0 - σ and overshoot 1 + the same at t0 + σ.
        let f = CartoonFilter {
            sigma: 0.1,
            amplitude: 1.0,
        };
        let n = 2001i64;
        let t0 = -0.5 * H as f64;
        let t: Vec<f64> = (0..n).map(|i| (i - 1000) as f64 * H as f64).collect();
        let x: Vec<f64> = t.iter().map(|&t| if t > t0 { 1.0 } else { 0.0 }).collect();
        let y = filter_signal(&x, H, &f);
        for (i, &ti) in t.iter().enumerate() {
            let want = x[i] - step_response(&f, ti - t0);
            assert!((y[i] - want).abs() < 1e-4, "t = {ti}: {} vs {want}", y[i]);
        }
        let peak = f.amplitude as f64 * (-0.5f64).exp() / (2.0 * std::f64::consts::PI).sqrt();
        let lo = (0..1000).min_by(|&a, &b| y[a].total_cmp(&y[b])).unwrap();
        let hi = (1000..2001).max_by(|&a, &b| y[a].total_cmp(&y[b])).unwrap();
        let (o1, v1) = vertex(y[lo - 1], y[lo], y[lo + 1]);
        let (o2, v2) = vertex(y[hi - 1], y[hi], y[hi + 1]);
        assert!((v1 + peak).abs() < 1e-4, "anticipation {v1} vs {}", -peak);
        assert!((v2 - 1.0 - peak).abs() < 1e-4, "overshoot {v2}");
        let s = f.sigma as f64;
        assert!((t[lo] + o1 * H as f64 - (t0 - s)).abs() < 1e-4);
        assert!((t[hi] + o2 * H as f64 - (t0 + s)).abs() < 1e-4);
    }

    #[test]
    fn constants_are_unchanged_and_zero_strength_is_identity() {
        let f = CartoonFilter::default();
        let x = vec![3.0; 50];
        assert!(filter_signal(&x, 1.0 / 30.0, &f)
            .iter()
            .all(|v| (v - 3.0).abs() < 1e-9));
        let z = CartoonFilter {
            amplitude: 0.0,
            ..f
        };
        let x: Vec<f64> = (0..50).map(|i| (i as f64).sin()).collect();
        assert_eq!(filter_signal(&x, 1.0 / 30.0, &z), x);
        assert!(CartoonFilter {
            sigma: 0.0,
            amplitude: 1.0
        }
        .validate()
        .is_err());
        assert!(CartoonFilter::for_load(f, -1.0).is_err());
        let heavy = CartoonFilter::for_load(f, 0.5).unwrap();
        assert!(heavy.amplitude > f.amplitude && heavy.sigma > f.sigma);
        let high = CartoonFilter::for_jump(f, 0.5, 1.0).unwrap();
        let low = CartoonFilter::for_jump(f, 0.1, 1.0).unwrap();
        assert!(high.amplitude > low.amplitude);
    }
}
