//! Blend spaces: clips placed at parameter values (speed; or direction × speed), and the weights
//! that a parameter value gives them.
//!
//! 1D: linear between the two nearest samples, clamped at the ends. 2D: gradient band
//! interpolation (Johansen 2009, the "freeform Cartesian" blend of Unity's Mecanim): each
//! sample's weight is the smallest of its bands `1 - (p - pᵢ)·(pⱼ - pᵢ)/|pⱼ - pᵢ|²` towards every
//! other sample, clamped at zero, then normalised. It gives weight 1 at each sample, is
//! continuous, and needs no triangulation.

use serde::{Deserialize, Serialize};

use crate::error::{check_len, Error, Result};

/// Clips along one parameter.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BlendSpace1D {
    /// Name of the state-machine parameter that places the blend.
    pub parameter: String,
    /// The clips and their parameter values.
    pub samples: Vec<Sample1D>,
}

/// A clip of a 1D blend space, placed at a parameter value.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sample1D {
    /// Name of the clip.
    pub clip: String,
    /// Parameter value where the clip plays alone.
    pub value: f32,
}

/// Clips on a plane of two parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BlendSpace2D {
    /// Names of the two state-machine parameters that place the blend.
    pub parameters: [String; 2],
    /// The clips and their positions.
    pub samples: Vec<Sample2D>,
}

/// A clip of a 2D blend space, placed at a point of the parameter plane.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sample2D {
    /// Name of the clip.
    pub clip: String,
    /// Point of the parameter plane where the clip plays alone.
    pub position: [f32; 2],
}

impl BlendSpace1D {
    /// Checks for samples, finite values and strictly increasing order.
    pub fn validate(&self) -> Result<()> {
        let element = || format!("blend space on '{}'", self.parameter);
        if self.samples.is_empty() {
            return Err(Error::invalid(element(), "has no samples"));
        }
        if let Some(s) = self.samples.iter().find(|s| !s.value.is_finite()) {
            return Err(Error::invalid(
                element(),
                format!("sample '{}' has a non-finite value", s.clip),
            ));
        }
        if let Some(w) = self.samples.windows(2).find(|w| w[1].value <= w[0].value) {
            return Err(Error::invalid(
                element(),
                format!(
                    "samples '{}' and '{}' are not in increasing order",
                    w[0].clip, w[1].clip
                ),
            ));
        }
        Ok(())
    }

    /// Weight of each sample at `value`, into `out` (one per sample). Allocation-free.
    pub fn weights(&self, value: f32, out: &mut [f32]) -> Result<()> {
        check_len("blend space weights", out.len(), self.samples.len())?;
        if self.samples.is_empty() {
            return Err(Error::invalid(
                format!("blend space on '{}'", self.parameter),
                "has no samples",
            ));
        }
        self.fill_weights(value, out);
        Ok(())
    }

    /// [`BlendSpace1D::weights`] without its checks: `out` has one entry per sample and there is
    /// at least one (what [`BlendSpace1D::validate`] and a buffer of the sample count ensure).
    pub(crate) fn fill_weights(&self, value: f32, out: &mut [f32]) {
        debug_assert!(!self.samples.is_empty() && out.len() == self.samples.len());
        out.fill(0.0);
        let s = &self.samples;
        let k = s.partition_point(|x| x.value <= value);
        match k {
            0 => out[0] = 1.0,
            k if k == s.len() => out[k - 1] = 1.0,
            k => {
                let u = (value - s[k - 1].value) / (s[k].value - s[k - 1].value);
                out[k - 1] = 1.0 - u;
                out[k] = u;
            }
        }
    }
}

impl BlendSpace2D {
    /// Checks for samples, finite and distinct positions.
    pub fn validate(&self) -> Result<()> {
        let element = || {
            format!(
                "blend space on '{}' x '{}'",
                self.parameters[0], self.parameters[1]
            )
        };
        if self.samples.is_empty() {
            return Err(Error::invalid(element(), "has no samples"));
        }
        for (i, a) in self.samples.iter().enumerate() {
            if !a.position.iter().all(|v| v.is_finite()) {
                return Err(Error::invalid(
                    element(),
                    format!("sample '{}' has a non-finite position", a.clip),
                ));
            }
            if let Some(b) = self.samples[..i].iter().find(|b| b.position == a.position) {
                return Err(Error::invalid(
                    element(),
                    format!("samples '{}' and '{}' share a position", b.clip, a.clip),
                ));
            }
        }
        Ok(())
    }

    /// Weight of each sample at `p`, into `out`. Allocation-free; O(n²) in the samples.
    pub fn weights(&self, p: [f32; 2], out: &mut [f32]) -> Result<()> {
        check_len("blend space weights", out.len(), self.samples.len())?;
        if self.samples.is_empty() {
            return Err(Error::invalid(
                format!(
                    "blend space on '{}' x '{}'",
                    self.parameters[0], self.parameters[1]
                ),
                "has no samples",
            ));
        }
        self.fill_weights(p, out);
        Ok(())
    }

    /// [`BlendSpace2D::weights`] without its checks: `out` has one entry per sample and there is
    /// at least one (what [`BlendSpace2D::validate`] and a buffer of the sample count ensure).
    pub(crate) fn fill_weights(&self, p: [f32; 2], out: &mut [f32]) {
        debug_assert!(!self.samples.is_empty() && out.len() == self.samples.len());
        let at = |i: usize| glam::Vec2::from(self.samples[i].position);
        let p = glam::Vec2::from(p);
        let mut total = 0.0;
        for (i, w) in out.iter_mut().enumerate() {
            let pi = at(i);
            let mut h = 1.0f32;
            for j in (0..self.samples.len()).filter(|&j| j != i) {
                let d = at(j) - pi;
                h = h.min(1.0 - (p - pi).dot(d) / d.length_squared());
            }
            *w = h.max(0.0);
            total += *w;
        }
        if total > 0.0 {
            out.iter_mut().for_each(|w| *w /= total);
        } else {
            out.fill(1.0 / out.len() as f32);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_dimension_is_piecewise_linear_and_clamped() {
        let space: BlendSpace1D = serde_json::from_str(
            r#"{"parameter": "speed", "samples": [{"clip": "Idle", "value": 0}, {"clip": "Walk", "value": 1.5}, {"clip": "Run", "value": 4}]}"#,
        )
        .unwrap();
        space.validate().unwrap();
        let mut w = [0.0; 3];
        space.weights(2.75, &mut w).unwrap();
        assert_eq!(w, [0.0, 0.5, 0.5]);
        space.weights(-1.0, &mut w).unwrap();
        assert_eq!(w, [1.0, 0.0, 0.0]);
        space.weights(9.0, &mut w).unwrap();
        assert_eq!(w, [0.0, 0.0, 1.0]);
        let bad = BlendSpace1D {
            samples: space.samples.iter().rev().cloned().collect(),
            ..space.clone()
        };
        assert!(bad.validate().is_err());
    }

    #[test]
    fn two_dimensions_interpolate_the_samples_and_respect_symmetry() {
        let s = |clip: &str, x: f32, y: f32| Sample2D {
            clip: clip.into(),
            position: [x, y],
        };
        let space = BlendSpace2D {
            parameters: ["strafe".into(), "forward".into()],
            samples: vec![
                s("idle", 0.0, 0.0),
                s("walk", 0.0, 1.5),
                s("left", -1.5, 0.0),
                s("right", 1.5, 0.0),
                s("back", 0.0, -1.5),
            ],
        };
        space.validate().unwrap();
        let mut w = [0.0; 5];
        for (i, sample) in space.samples.iter().enumerate() {
            space.weights(sample.position, &mut w).unwrap();
            assert!((w[i] - 1.0).abs() < 1e-6, "{w:?}");
        }
        // Half-way to "walk": idle and walk share it; left/right symmetric.
        space.weights([0.0, 0.75], &mut w).unwrap();
        assert!((w[0] - 0.5).abs() < 1e-6 && (w[1] - 0.5).abs() < 1e-6 && w[2] == w[3]);
        space.weights([0.4, 0.9], &mut w).unwrap();
        assert!(
            (w.iter().sum::<f32>() - 1.0).abs() < 1e-6
                && w.iter().all(|&x| x >= 0.0)
                && w[3] > w[2]
        );
    }
}
