//! Exaggeration: each joint's deviation from a smoothed version of the clip, scaled.
//!
//! `x' = x̄ + k·(x − x̄)`, where `x̄` is the clip smoothed by a Gaussian of `sigma` seconds (ends
//! extended); rotations in the log map around the joint's mean rotation, translations of the
//! chosen joints as vectors. `k = 1` leaves the clip unchanged, `k > 1` exaggerates, `k < 1`
//! tones down. On `sin(ωt)` the result's amplitude is `g + k(1 − g)`, `g = exp(−ω²σ²/2)`.

use glam::Vec3;

use crate::error::{Error, Result};
use crate::expressive::cartoon_filter::Selection;
use crate::expressive::{exp_around, log_around, mean_rotation, Frames};

/// A Gaussian smoothing of `x` (samples `dt` apart, ends extended), in f64.
pub fn smooth(x: &[f64], dt: f32, sigma: f32) -> Vec<f64> {
    let (s, h) = (sigma as f64, dt as f64);
    let k = (4.0 * s / h).ceil() as i64;
    let w: Vec<f64> = (-k..=k)
        .map(|i| (-0.5 * (i as f64 * h / s).powi(2)).exp())
        .collect();
    let total: f64 = w.iter().sum();
    let n = x.len() as i64;
    (0..n)
        .map(|i| {
            (-k..=k)
                .zip(&w)
                .map(|(m, wm)| wm * x[(i - m).clamp(0, n - 1) as usize])
                .sum::<f64>()
                / total
        })
        .collect()
}

/// `x̄ + k·(x − x̄)` on one signal.
pub fn exaggerate_signal(x: &[f64], dt: f32, sigma: f32, k: f32) -> Vec<f64> {
    let s = smooth(x, dt, sigma);
    x.iter()
        .zip(&s)
        .map(|(v, m)| m + k as f64 * (v - m))
        .collect()
}

fn exaggerate_vec3(values: &[Vec3], dt: f32, sigma: f32, k: f32) -> Vec<Vec3> {
    let mut out = vec![Vec3::ZERO; values.len()];
    for c in 0..3 {
        let x: Vec<f64> = values.iter().map(|v| v[c] as f64).collect();
        for (o, y) in out.iter_mut().zip(exaggerate_signal(&x, dt, sigma, k)) {
            o[c] = y as f32;
        }
    }
    out
}

/// Exaggerates the selected channels of `frames` by `k` around their `sigma`-smoothed version.
pub fn apply(frames: &mut Frames, selection: &Selection, sigma: f32, k: f32) -> Result<()> {
    if !(sigma.is_finite() && sigma > 0.0 && k.is_finite()) {
        return Err(Error::invalid(
            "exaggerate",
            format!("sigma {sigma} must be positive and the factor {k} finite"),
        ));
    }
    let j = frames.joint_count;
    if let Some(&bad) = selection
        .rotations
        .iter()
        .chain(&selection.translations)
        .find(|&&b| b >= j)
    {
        return Err(Error::invalid(
            "exaggerate",
            format!("joint {bad} is out of range ({j} joints)"),
        ));
    }
    let dt = frames.frame_time;
    for &joint in &selection.rotations {
        let mut col = frames.column(joint);
        let qs: Vec<_> = col.iter().map(|t| t.rotation).collect();
        let mean = mean_rotation(&qs);
        let logs: Vec<Vec3> = qs.iter().map(|&q| log_around(mean, q)).collect();
        for (t, v) in col.iter_mut().zip(exaggerate_vec3(&logs, dt, sigma, k)) {
            t.rotation = exp_around(mean, v);
        }
        frames.set_column(joint, &col);
    }
    for &joint in &selection.translations {
        let mut col = frames.column(joint);
        let ps: Vec<Vec3> = col.iter().map(|t| t.translation).collect();
        for (t, p) in col.iter_mut().zip(exaggerate_vec3(&ps, dt, sigma, k)) {
            t.translation = p;
        }
        frames.set_column(joint, &col);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sinusoid_amplitude_follows_the_closed_form() {
        let dt = 1.0 / 240.0;
        let (sigma, k) = (0.1f32, 2.0f32);
        let w = 2.0 * std::f64::consts::PI * 1.5;
        let x: Vec<f64> = (0..2400)
            .map(|i| (w * i as f64 * dt as f64).sin())
            .collect();
        let y = exaggerate_signal(&x, dt, sigma, k);
        let g = (-0.5 * (w * sigma as f64).powi(2)).exp();
        let want = g + k as f64 * (1.0 - g);
        for i in 400..2000 {
            assert!(
                (y[i] - want * x[i]).abs() < 2e-3,
                "{i}: {} vs {}",
                y[i],
                want * x[i]
            );
        }
        assert_eq!(exaggerate_signal(&x, dt, sigma, 1.0).len(), x.len());
        let same = exaggerate_signal(&x, dt, sigma, 1.0);
        assert!(same.iter().zip(&x).all(|(a, b)| (a - b).abs() < 1e-12));
    }
}
