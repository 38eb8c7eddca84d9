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
    pub fn new(width: usize, mut joints: Vec<u16>, mut weights: Vec<f32>, palette_len: usize) -> Result<Self> {
        if width == 0 {
            return Err(Error::invalid("influences", "width is 0"));
        }
        if joints.len() != weights.len() || joints.len() % width != 0 {
            return Err(Error::invalid(
                "influences",
                format!("{} joint indices and {} weights do not make whole vertices of width {width}", joints.len(), weights.len()),
            ));
        }
        if !all_valid(&joints, &weights, palette_len) {
            return Err(first_error(width, &joints, &weights, palette_len));
        }
        let max_joint = match width {
            3 => normalise::<3>(width, &mut joints, &mut weights),
            4 => normalise::<4>(width, &mut joints, &mut weights),
            8 => normalise::<8>(width, &mut joints, &mut weights),
            _ => normalise::<0>(width, &mut joints, &mut weights),
        }?;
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

/// Whether every weight is finite and non-negative and every weighted joint below `palette_len`:
/// flat branch-free passes that vectorise (they run whenever Python skins unbound influences).
fn all_valid(joints: &[u16], weights: &[f32], palette_len: usize) -> bool {
    // NaN fails both comparisons; written as a fold of flags (not `all`) so that it vectorises.
    let weights_bad = weights.iter().fold(false, |bad, &w| bad | !((w >= 0.0) & (w < f32::INFINITY)));
    let limit = palette_len.min(u16::MAX as usize + 1) as u32;
    let joints_bad = joints.iter().zip(weights).fold(false, |bad, (&j, &w)| bad | ((w > 0.0) & (j as u32 >= limit)));
    !(weights_bad | joints_bad)
}

/// The first vertex with a problem, checked one by one (only when there is one).
fn first_error(width: usize, joints: &[u16], weights: &[f32], palette_len: usize) -> Error {
    for (v, (js, ws)) in joints.chunks_exact(width).zip(weights.chunks_exact(width)).enumerate() {
        for (&j, &w) in js.iter().zip(ws) {
            if !(w.is_finite() && w >= 0.0) {
                return Error::invalid(format!("vertex {v}"), format!("weight {w} is not a finite non-negative number"));
            }
            if w > 0.0 && j as usize >= palette_len {
                return Error::invalid(format!("vertex {v}"), format!("joint index {j} is beyond the skin's {palette_len} joints"));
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

/// Scales each vertex's (valid) weights to sum to 1 and points zero-weight slots at joint 0
/// (files may put any index there; reading them must stay in bounds); returns the largest joint
/// index. Eight vertices at a time, so that their reciprocals vectorise. `W` is the width when
/// it is a constant, else 0.
fn normalise<const W: usize>(width: usize, joints: &mut [u16], weights: &mut [f32]) -> Result<usize> {
    let width = if W == 0 { width } else { W };
    let mut max = 0u16;
    for (g, (js, ws)) in joints.chunks_mut(8 * width).zip(weights.chunks_mut(8 * width)).enumerate() {
        let mut sums = [1.0f32; 8];
        for (i, (sum, w)) in sums.iter_mut().zip(ws.chunks_exact(width)).enumerate() {
            *sum = w.iter().fold(0.0, |s, &w| s + w);
            if *sum <= 0.0 {
                return Err(zero_sum(8 * g + i));
            }
        }
        let inv = sums.map(f32::recip);
        for ((js, ws), inv) in js.chunks_exact_mut(width).zip(ws.chunks_exact_mut(width)).zip(inv) {
            for (j, w) in js.iter_mut().zip(ws) {
                *w *= inv;
                *j = if *w > 0.0 { *j } else { 0 };
                max = max.max(*j);
            }
        }
    }
    Ok(max as usize)
}
