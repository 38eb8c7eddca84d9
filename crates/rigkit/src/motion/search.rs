//! Nearest-frame search over normalised features: brute force (the oracle) and two levels of
//! axis-aligned boxes (64 and 16 frames) with early-out, as in Holden's reference.
//!
//! Both visit candidate frames in increasing index order and keep a frame only when its cost is
//! strictly below the best so far, so they agree exactly: a box is skipped only when its lower
//! bound (the squared distance from the query to the box) is already at least the best cost,
//! and every frame inside it costs at least that much; a frame's sum is cut short only once its
//! partial sum reaches the best, so a frame that wins is summed fully, in the same order.

use crate::error::{Error, Result};
use crate::motion::features::Features;

/// A search result: the frame and its cost (squared distance of normalised features).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Match {
    /// The frame found.
    pub frame: usize,
    /// Its cost (squared distance of the normalised features).
    pub cost: f32,
}

/// Frames per small box.
pub const SMALL: usize = 16;
/// Frames per large box.
pub const LARGE: usize = 64;

fn check_query(f: &Features, query: &[f32]) -> Result<()> {
    if query.len() != f.dims {
        return Err(Error::invalid(
            "query",
            format!("has {} values, the features {}", query.len(), f.dims),
        ));
    }
    if query.iter().any(|x| !x.is_finite()) {
        return Err(Error::invalid("query", "has a non-finite value"));
    }
    Ok(())
}

/// Cost of `row` against `query` in four lanes (dimension `k` in lane `k % 4`, the lanes added
/// in a fixed order), checked against `best` after every four dimensions and returned once it
/// reaches it. Lanes only grow, so a partial sum that reaches `best` means the full one does;
/// with `best` infinite this is the full sum, so brute force and the box search add alike.
#[inline(always)]
fn cost_until(row: &[f32], query: &[f32], best: f32) -> f32 {
    let mut lanes = [0.0f32; 4];
    let mut rows = row.chunks_exact(4);
    let mut qs = query.chunks_exact(4);
    for (r, q) in (&mut rows).zip(&mut qs) {
        for k in 0..4 {
            let d = r[k] - q[k];
            lanes[k] += d * d;
        }
        let sum = (lanes[0] + lanes[1]) + (lanes[2] + lanes[3]);
        if sum >= best {
            return sum;
        }
    }
    for (k, (r, q)) in rows.remainder().iter().zip(qs.remainder()).enumerate() {
        let d = r - q;
        lanes[k] += d * d;
    }
    (lanes[0] + lanes[1]) + (lanes[2] + lanes[3])
}

/// The matching cost of a normalised feature row against a query, added as the searches add it.
pub fn cost(row: &[f32], query: &[f32]) -> f32 {
    cost_until(row, query, f32::INFINITY)
}

/// The squared distance from `query` to the box `lo..hi`, in the same lanes as [`cost_until`],
/// returned once it reaches `best`. It is at most the cost of any frame inside the box.
#[inline(always)]
fn box_cost(lo: &[f32], hi: &[f32], query: &[f32], best: f32) -> f32 {
    let mut lanes = [0.0f32; 4];
    let n = query.len();
    let mut k = 0;
    while k + 4 <= n {
        for l in 0..4 {
            let q = query[k + l];
            let e = q - q.clamp(lo[k + l], hi[k + l]);
            lanes[l] += e * e;
        }
        let sum = (lanes[0] + lanes[1]) + (lanes[2] + lanes[3]);
        if sum >= best {
            return sum;
        }
        k += 4;
    }
    for l in 0..n - k {
        let q = query[k + l];
        let e = q - q.clamp(lo[k + l], hi[k + l]);
        lanes[l] += e * e;
    }
    (lanes[0] + lanes[1]) + (lanes[2] + lanes[3])
}

/// The best candidate frame by visiting every one (the oracle for [`BoxIndex::search`]).
/// `initial` is a frame to beat (the one playing), or `None`.
pub fn brute_force(f: &Features, query: &[f32], initial: Option<Match>) -> Result<Option<Match>> {
    check_query(f, query)?;
    let mut best = initial;
    let mut best_cost = initial.map_or(f32::INFINITY, |m| m.cost);
    for &(s, e) in &f.spans {
        for i in s..e {
            let c = cost_until(&f.data[i * f.dims..(i + 1) * f.dims], query, f32::INFINITY);
            if c < best_cost {
                best_cost = c;
                best = Some(Match { frame: i, cost: c });
            }
        }
    }
    Ok(best)
}

/// Bounding boxes of the candidate frames: every span cut into blocks of [`LARGE`] frames and
/// those into blocks of [`SMALL`], each with the per-dimension minimum and maximum.
#[derive(Clone, Debug)]
pub struct BoxIndex {
    dims: usize,
    /// Per large box: first frame, end frame, and index of its first small box.
    large: Vec<(u32, u32, u32)>,
    small: Vec<(u32, u32)>,
    large_min: Vec<f32>,
    large_max: Vec<f32>,
    small_min: Vec<f32>,
    small_max: Vec<f32>,
}

impl BoxIndex {
    /// Builds the boxes of `f`'s candidate spans.
    pub fn new(f: &Features) -> BoxIndex {
        let d = f.dims;
        let mut ix = BoxIndex {
            dims: d,
            large: Vec::new(),
            small: Vec::new(),
            large_min: Vec::new(),
            large_max: Vec::new(),
            small_min: Vec::new(),
            small_max: Vec::new(),
        };
        let bounds = |s: usize, e: usize, lo: &mut Vec<f32>, hi: &mut Vec<f32>| {
            let mut mn = vec![f32::INFINITY; d];
            let mut mx = vec![f32::NEG_INFINITY; d];
            for i in s..e {
                for k in 0..d {
                    let x = f.data[i * d + k];
                    mn[k] = mn[k].min(x);
                    mx[k] = mx[k].max(x);
                }
            }
            lo.extend_from_slice(&mn);
            hi.extend_from_slice(&mx);
        };
        for &(s, e) in &f.spans {
            let mut l = s;
            while l < e {
                let le = (l + LARGE).min(e);
                ix.large.push((l as u32, le as u32, ix.small.len() as u32));
                bounds(l, le, &mut ix.large_min, &mut ix.large_max);
                let mut m = l;
                while m < le {
                    let me = (m + SMALL).min(le);
                    ix.small.push((m as u32, me as u32));
                    bounds(m, me, &mut ix.small_min, &mut ix.small_max);
                    m = me;
                }
                l = le;
            }
        }
        ix
    }

    /// The best candidate frame, equal to [`brute_force`]'s (frame and cost).
    pub fn search(
        &self,
        f: &Features,
        query: &[f32],
        initial: Option<Match>,
    ) -> Result<Option<Match>> {
        check_query(f, query)?;
        if f.dims != self.dims {
            return Err(Error::invalid("box index", "was built for other features"));
        }
        let d = self.dims;
        let mut best = initial;
        let mut best_cost = initial.map_or(f32::INFINITY, |m| m.cost);
        for (b, &(_, le, s0)) in self.large.iter().enumerate() {
            if box_cost(
                &self.large_min[b * d..(b + 1) * d],
                &self.large_max[b * d..(b + 1) * d],
                query,
                best_cost,
            ) >= best_cost
            {
                continue;
            }
            let mut sb = s0 as usize;
            while sb < self.small.len() && self.small[sb].0 < le {
                let (ms, me) = self.small[sb];
                if box_cost(
                    &self.small_min[sb * d..(sb + 1) * d],
                    &self.small_max[sb * d..(sb + 1) * d],
                    query,
                    best_cost,
                ) < best_cost
                {
                    for i in ms as usize..me as usize {
                        let c = cost_until(&f.data[i * d..(i + 1) * d], query, best_cost);
                        if c < best_cost {
                            best_cost = c;
                            best = Some(Match { frame: i, cost: c });
                        }
                    }
                }
                sb += 1;
            }
        }
        Ok(best)
    }
}
