//! Per-vertex joint influences, a fixed number per vertex so that the deformers index without
//! per-vertex offsets (4 and 8 have unrolled fast paths).

use crate::error::{Error, Result};

/// `width` (palette index, weight) pairs per vertex, unused slots padded with weight 0.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Influences {
    width: usize,
    joints: Vec<u16>,
    weights: Vec<f32>,
    /// Cached so that deformers can check their palette without a pass over every vertex.
    max_joint: usize,
}

impl Influences {
    /// Builds influences from flat arrays of `vertex_count * width` entries.
    ///
    /// Checks what would make a deformer read out of bounds or divide by zero: every joint index
    /// below `palette_len`, finite non-negative weights, and a positive weight sum per vertex.
    /// Weights are normalised to sum to 1 (as three.js and Blender do for malformed assets).
    pub fn new(width: usize, joints: Vec<u16>, mut weights: Vec<f32>, palette_len: usize) -> Result<Self> {
        if width == 0 {
            return Err(Error::invalid("influences", "width is 0"));
        }
        if joints.len() != weights.len() || joints.len() % width != 0 {
            return Err(Error::invalid(
                "influences",
                format!("{} joint indices and {} weights do not make whole vertices of width {width}", joints.len(), weights.len()),
            ));
        }
        for (v, (js, ws)) in joints.chunks_exact(width).zip(weights.chunks_exact_mut(width)).enumerate() {
            let mut sum = 0.0f32;
            for (&j, &w) in js.iter().zip(ws.iter()) {
                if !(w.is_finite() && w >= 0.0) {
                    return Err(Error::invalid(format!("vertex {v}"), format!("weight {w} is not a finite non-negative number")));
                }
                if w > 0.0 && j as usize >= palette_len {
                    return Err(Error::invalid(
                        format!("vertex {v}"),
                        format!("joint index {j} is beyond the skin's {palette_len} joints"),
                    ));
                }
                sum += w;
            }
            if sum <= 0.0 {
                return Err(Error::invalid(format!("vertex {v}"), "weights sum to zero"));
            }
            if sum.is_normal() && sum.is_finite() {
                let inv = sum.recip();
                ws.iter_mut().for_each(|w| *w *= inv);
            } else {
                // A subnormal sum has an infinite reciprocal and an overflowing one a zero one; in
                // f64 neither happens for f32 weights.
                let sum: f64 = ws.iter().map(|&w| w as f64).sum();
                ws.iter_mut().for_each(|w| *w = (*w as f64 / sum) as f32);
            }
        }
        // Zero-weight slots may carry any index in files; point them at joint 0 so that reading
        // them stays in bounds.
        let joints: Vec<u16> = joints.iter().zip(&weights).map(|(&j, &w)| if w > 0.0 { j } else { 0 }).collect();
        let max_joint = joints.iter().copied().max().unwrap_or(0) as usize;
        Ok(Influences { width, joints, weights, max_joint })
    }

    pub fn width(&self) -> usize {
        self.width
    }

    pub fn vertex_count(&self) -> usize {
        if self.width == 0 { 0 } else { self.joints.len() / self.width }
    }

    pub fn is_empty(&self) -> bool {
        self.joints.is_empty()
    }

    pub fn joints(&self) -> &[u16] {
        &self.joints
    }

    pub fn weights(&self) -> &[f32] {
        &self.weights
    }

    /// Largest palette index referenced (0 when empty).
    pub fn max_joint(&self) -> usize {
        self.max_joint
    }
}
