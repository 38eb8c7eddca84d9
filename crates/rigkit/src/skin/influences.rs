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
    pub fn new(
        width: usize,
        mut joints: Vec<u16>,
        mut weights: Vec<f32>,
        palette_len: usize,
    ) -> Result<Self> {
        if width == 0 {
            return Err(Error::invalid("influences", "width is 0"));
        }
        if joints.len() != weights.len() || !joints.len().is_multiple_of(width) {
            return Err(Error::invalid(
                "influences",
                format!(
                    "{} joint indices and {} weights do not make whole vertices of width {width}",
                    joints.len(),
                    weights.len()
                ),
            ));
        }
        // Zero-weight slots may carry any index in files; point them at joint 0 so that reading
        // them stays in bounds.
        let max_joint = point_unused_at_zero(&mut joints, &weights) as usize;
        if (max_joint >= palette_len && !joints.is_empty()) || !weights_valid(&weights) {
            return Err(first_error(width, &joints, &weights, palette_len));
        }
        normalise(width, &mut weights)?;
        Ok(Influences {
            width,
            joints,
            weights,
            max_joint,
        })
    }

    /// Influences per vertex.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.joints.len().checked_div(self.width).unwrap_or(0)
    }

    /// Whether there are no vertices.
    pub fn is_empty(&self) -> bool {
        self.joints.is_empty()
    }

    /// Palette indices, `width` per vertex.
    pub fn joints(&self) -> &[u16] {
        &self.joints
    }

    /// Weights, `width` per vertex, each vertex's summing to 1.
    pub fn weights(&self) -> &[f32] {
        &self.weights
    }

    /// Largest palette index referenced (0 when empty).
    pub fn max_joint(&self) -> usize {
        self.max_joint
    }
}

/// Sets the joint of every slot without a positive weight to 0; returns the largest joint left.
/// 16 slots at a time, so that it vectorises (this and the next run whenever Python skins
/// unbound influences).
fn point_unused_at_zero(joints: &mut [u16], weights: &[f32]) -> u16 {
    let mut max = [0u16; 16];
    let mut slots = |js: &mut [u16], ws: &[f32]| {
        for ((j, &w), m) in js.iter_mut().zip(ws).zip(max.iter_mut()) {
            *j = if w > 0.0 { *j } else { 0 };
            *m = (*m).max(*j);
        }
    };
    let (mut js, mut ws) = (joints.chunks_exact_mut(16), weights.chunks_exact(16));
    for (j, w) in (&mut js).zip(&mut ws) {
        slots(j, w);
    }
    slots(js.into_remainder(), ws.remainder());
    max.into_iter().max().unwrap_or(0)
}

/// Whether every weight is finite and non-negative: a fold of flags (not `all`) so that it
/// vectorises; NaN fails both comparisons.
fn weights_valid(weights: &[f32]) -> bool {
    !weights
        .iter()
        .fold(false, |bad, &w| bad | !(0.0..f32::INFINITY).contains(&w))
}

/// The first vertex with a problem, checked one by one (only when there is one).
fn first_error(width: usize, joints: &[u16], weights: &[f32], palette_len: usize) -> Error {
    for (v, (js, ws)) in joints
        .chunks_exact(width)
        .zip(weights.chunks_exact(width))
        .enumerate()
    {
        for (&j, &w) in js.iter().zip(ws) {
            if !(w.is_finite() && w >= 0.0) {
                return Error::invalid(
                    format!("vertex {v}"),
                    format!("weight {w} is not a finite non-negative number"),
                );
            }
            if w > 0.0 && j as usize >= palette_len {
                return Error::invalid(
                    format!("vertex {v}"),
                    format!("joint index {j} is beyond the skin's {palette_len} joints"),
                );
            }
        }
        if ws.iter().sum::<f32>() <= 0.0 {
            return zero_sum(v);
        }
    }
    Error::invalid("influences", "invalid weights")
}

fn zero_sum(vertex: usize) -> Error {
    Error::invalid(format!("vertex {vertex}"), "weights sum to zero")
}

/// Scales each vertex's (valid) weights to sum to 1, eight vertices at a time so that their
/// reciprocals vectorise, the widths 3, 4 and 8 compiled as constants.
fn normalise(width: usize, weights: &mut [f32]) -> Result<()> {
    match width {
        3 => normalise_width::<3>(width, weights),
        4 => normalise_width::<4>(width, weights),
        8 => normalise_width::<8>(width, weights),
        _ => normalise_width::<0>(width, weights),
    }
}

/// [`normalise`]; `W` is the width when it is a constant, else 0.
fn normalise_width<const W: usize>(width: usize, weights: &mut [f32]) -> Result<()> {
    let width = if W == 0 { width } else { W };
    for (g, ws) in weights.chunks_mut(8 * width).enumerate() {
        let mut sums = [1.0f32; 8];
        for (i, (sum, w)) in sums.iter_mut().zip(ws.chunks_exact(width)).enumerate() {
            *sum = w.iter().fold(0.0, |s, &w| s + w);
            if *sum <= 0.0 {
                return Err(zero_sum(8 * g + i));
            }
        }
        let inv = sums.map(f32::recip);
        for ((ws, inv), sum) in ws.chunks_exact_mut(width).zip(inv).zip(sums) {
            if sum.is_normal() {
                ws.iter_mut().for_each(|w| *w *= inv);
            } else {
                // A subnormal sum has an infinite reciprocal and an overflowing one a zero one; in
                // f64 neither happens for f32 weights.
                let sum: f64 = ws.iter().map(|&w| w as f64).sum();
                ws.iter_mut().for_each(|w| *w = (*w as f64 / sum) as f32);
            }
        }
    }
    Ok(())
}
