//! Timing curves: map a normalised time `u ∈ [0, 1]` to an eased progress, for key interpolation,
//! crossfade weights or any scalar channel.
//!
//! The CSS keywords are the cubic Béziers that CSS Easing Functions Level 1 defines; the Bézier
//! is solved for `x(s) = u` by Newton's method with a bisection fallback, as browsers do.

use serde::{Deserialize, Serialize};

use crate::anim::Keyable;
use crate::error::{Error, Result};

/// A timing curve with `f(0) = 0` and `f(1) = 1`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Easing {
    /// No easing: the identity.
    Linear,
    /// CSS `ease-in`: `cubic-bezier(0.42, 0, 1, 1)`.
    EaseIn,
    /// CSS `ease-out`: `cubic-bezier(0, 0, 0.58, 1)`.
    EaseOut,
    /// CSS `ease-in-out`: `cubic-bezier(0.42, 0, 0.58, 1)`.
    EaseInOut,
    /// The animator's slow-in/slow-out: the cubic Hermite with zero end tangents, `3u² - 2u³`.
    SlowInSlowOut,
    /// CSS `cubic-bezier(x1, y1, x2, y2)`; build it with [`Easing::cubic_bezier`], which checks
    /// that `x1, x2 ∈ [0, 1]` (so that time never runs backwards).
    CubicBezier([f32; 4]),
}

impl Easing {
    /// A CSS-style cubic Bézier from (0, 0) to (1, 1) with control points (x1, y1), (x2, y2); x1
    /// and x2 must lie in [0, 1].
    pub fn cubic_bezier(x1: f32, y1: f32, x2: f32, y2: f32) -> Result<Easing> {
        let e = Easing::CubicBezier([x1, y1, x2, y2]);
        e.validate()?;
        Ok(e)
    }

    /// Checks a curve read from a file.
    pub fn validate(&self) -> Result<()> {
        if let Easing::CubicBezier(p) = self {
            if !p.iter().all(|v| v.is_finite())
                || !(0.0..=1.0).contains(&p[0])
                || !(0.0..=1.0).contains(&p[2])
            {
                return Err(Error::invalid(
                    "cubic-bezier",
                    format!("{p:?}: x1 and x2 must lie in [0, 1]"),
                ));
            }
        }
        Ok(())
    }

    /// Eased progress at `u`, which is clamped to `[0, 1]`.
    pub fn apply(&self, u: f32) -> f32 {
        let u = if u.is_nan() { 0.0 } else { u.clamp(0.0, 1.0) };
        match *self {
            Easing::Linear => u,
            Easing::EaseIn => bezier(0.42, 0.0, 1.0, 1.0, u),
            Easing::EaseOut => bezier(0.0, 0.0, 0.58, 1.0, u),
            Easing::EaseInOut => bezier(0.42, 0.0, 0.58, 1.0, u),
            Easing::SlowInSlowOut => u * u * (3.0 - 2.0 * u),
            Easing::CubicBezier([x1, y1, x2, y2]) => bezier(x1, y1, x2, y2, u),
        }
    }

    /// Interpolates two keys (or scalar values) with eased progress.
    pub fn interpolate<T: Keyable>(&self, a: T, b: T, u: f32) -> T {
        T::lerp_key(a, b, self.apply(u))
    }
}

/// One coordinate of the Bézier `(0, p1, p2, 1)` at parameter `s`, in f64.
fn coord(p1: f64, p2: f64, s: f64) -> f64 {
    let r = 1.0 - s;
    3.0 * r * r * s * p1 + 3.0 * r * s * s * p2 + s * s * s
}

fn bezier(x1: f32, y1: f32, x2: f32, y2: f32, u: f32) -> f32 {
    let (x1, y1, x2, y2, u) = (x1 as f64, y1 as f64, x2 as f64, y2 as f64, u as f64);
    let mut s = u;
    for _ in 0..8 {
        let err = coord(x1, x2, s) - u;
        if err.abs() < 1e-9 {
            return coord(y1, y2, s) as f32;
        }
        let r = 1.0 - s;
        let dx = 3.0 * r * r * x1 + 6.0 * r * s * (x2 - x1) + 3.0 * s * s * (1.0 - x2);
        if dx.abs() < 1e-9 {
            break;
        }
        s = (s - err / dx).clamp(0.0, 1.0);
    }
    // x(s) is monotonic for x1, x2 in [0, 1]: bisection always converges.
    let (mut lo, mut hi) = (0.0, 1.0);
    for _ in 0..60 {
        s = 0.5 * (lo + hi);
        if coord(x1, x2, s) < u {
            lo = s;
        } else {
            hi = s;
        }
    }
    coord(y1, y2, s) as f32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn curves_pass_through_the_bezier_they_define() {
        // The forward map s -> (x(s), y(s)) is the definition; `apply` must invert it.
        let curves = [
            (0.42, 0.0, 1.0, 1.0, Easing::EaseIn),
            (0.0, 0.0, 0.58, 1.0, Easing::EaseOut),
            (0.42, 0.0, 0.58, 1.0, Easing::EaseInOut),
        ];
        let custom = Easing::cubic_bezier(0.1, 0.9, 0.2, -0.5).unwrap();
        for (x1, y1, x2, y2, e) in curves.into_iter().chain([(0.1, 0.9, 0.2, -0.5, custom)]) {
            for k in 0..=100 {
                let s = k as f64 / 100.0;
                let (x, y) = (coord(x1, x2, s), coord(y1, y2, s));
                assert!(
                    (e.apply(x as f32) as f64 - y).abs() < 1e-5,
                    "{e:?} at x={x}"
                );
            }
        }
        // cubic-bezier(1/3, 1/3, 2/3, 2/3) is the straight line; ease-in-out is symmetric.
        let line = Easing::cubic_bezier(1.0 / 3.0, 1.0 / 3.0, 2.0 / 3.0, 2.0 / 3.0).unwrap();
        for k in 0..=20 {
            let u = k as f32 / 20.0;
            assert!((line.apply(u) - u).abs() < 1e-6);
            assert!(
                (Easing::EaseInOut.apply(u) + Easing::EaseInOut.apply(1.0 - u) - 1.0).abs() < 1e-6
            );
            assert!(
                (Easing::SlowInSlowOut.apply(u) + Easing::SlowInSlowOut.apply(1.0 - u) - 1.0).abs()
                    < 1e-6
            );
        }
        assert_eq!(Easing::EaseIn.interpolate(2.0f32, 4.0, 1.0), 4.0);
        assert!(Easing::cubic_bezier(1.5, 0.0, 0.5, 1.0).is_err());
        let parsed: Easing =
            serde_json::from_str(r#"{"cubic-bezier": [0.25, 0.1, 0.25, 1.0]}"#).unwrap();
        assert_eq!(parsed, Easing::CubicBezier([0.25, 0.1, 0.25, 1.0]));
    }
}
