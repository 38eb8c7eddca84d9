//! Nearest-frame search over normalised features: brute force (the oracle) and two levels of
//! axis-aligned boxes (64 and 16 frames) with early-out, as in Holden's reference.
//!
//! They agree exactly (frame and cost). Both add a frame's squared differences in the same four
//! accumulators in the same order, so a frame summed fully costs the same bit for bit; brute
//! force keeps the first frame of lowest cost in index order, and the box search, which visits
//! the most promising large box first, keeps the lowest cost and, among equal costs, the lowest
//! index (the frame to beat wins ties). A box is skipped only when its lower bound (the squared
//! distance from the query to the box, added the same way, at most the cost of any frame inside)
//! cannot win, and a block of frames is cut short only once every frame's partial sum exceeds
//! the best, which their full sums then do too.
//!
//! The box search keeps its own copy of the frames, [`SMALL`] per small box in blocks of eight
//! laid out dimension by dimension, so eight frames (or four small boxes, or eight large boxes)
//! are costed at once in plain loops the compiler turns into SIMD.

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

/// Frames per lane block: the box search costs this many frames at once.
const LANES: usize = 8;
/// Large boxes bounded at once.
const GROUP: usize = 8;
/// Small boxes per large box.
const PER_LARGE: usize = LARGE / SMALL;

/// Per lane `l`, the cost of row `l` of `soa` (dimension `k` of row `l` at `soa[k * W + l]`)
/// against `query`, added as [`cost_until`] adds it (dimension `k` in accumulator `k % 4`, the
/// four added in the same order), so a lane summed fully equals [`cost`] bit for bit. Returns
/// early, with partial sums, once every lane's sum exceeds `best`; a partial sum above `best`
/// means the full one is.
#[inline(always)]
fn lane_costs<const W: usize>(soa: &[f32], query: &[f32], best: f32) -> [f32; W] {
    let n = query.len();
    let soa = &soa[..n * W];
    let mut acc = [[0.0f32; W]; 4];
    let mut out = [0.0f32; W];
    let mut k = 0;
    while k + 8 <= n {
        for j in 0..8 {
            let q = query[k + j];
            let row = &soa[(k + j) * W..(k + j + 1) * W];
            for l in 0..W {
                let d = row[l] - q;
                acc[j % 4][l] += d * d;
            }
        }
        let mut over = true;
        for l in 0..W {
            out[l] = (acc[0][l] + acc[1][l]) + (acc[2][l] + acc[3][l]);
            over &= out[l] > best;
        }
        if over {
            return out;
        }
        k += 8;
    }
    while k < n {
        let q = query[k];
        let row = &soa[k * W..(k + 1) * W];
        for l in 0..W {
            let d = row[l] - q;
            acc[k % 4][l] += d * d;
        }
        k += 1;
    }
    for l in 0..W {
        out[l] = (acc[0][l] + acc[1][l]) + (acc[2][l] + acc[3][l]);
    }
    out
}

/// Per lane `l`, the squared distance from `query` to box `l` (`lo`/`hi` lane-wise as in
/// [`lane_costs`]), added in the same accumulators, so it is at most the cost of any frame
/// inside the box. Padding lanes (bounds infinite) come out infinite.
#[inline(always)]
fn lane_box_costs<const W: usize>(lo: &[f32], hi: &[f32], query: &[f32], best: f32) -> [f32; W] {
    let n = query.len();
    let (lo, hi) = (&lo[..n * W], &hi[..n * W]);
    let mut acc = [[0.0f32; W]; 4];
    let mut out = [0.0f32; W];
    for k in 0..n {
        let q = query[k];
        let (a, b) = (&lo[k * W..(k + 1) * W], &hi[k * W..(k + 1) * W]);
        for l in 0..W {
            let e = q - q.max(a[l]).min(b[l]);
            acc[k % 4][l] += e * e;
        }
        if k % 8 == 7 && k + 1 < n {
            let mut over = true;
            for l in 0..W {
                out[l] = (acc[0][l] + acc[1][l]) + (acc[2][l] + acc[3][l]);
                over &= out[l] > best;
            }
            if over {
                return out;
            }
        }
    }
    for l in 0..W {
        out[l] = (acc[0][l] + acc[1][l]) + (acc[2][l] + acc[3][l]);
    }
    out
}

/// Bounding boxes of the candidate frames: every span cut into blocks of [`LARGE`] frames and
/// those into blocks of [`SMALL`], each with the per-dimension minimum and maximum, and the
/// frames copied lane-wise ([`SMALL`] frames per small box, dimension-major) for costing
/// several at once.
#[derive(Clone, Debug)]
pub struct BoxIndex {
    dims: usize,
    /// Per large box: first frame.
    large_start: Vec<u32>,
    /// Large-box bounds, [`GROUP`] boxes lane-wise per group (`dims * GROUP` each).
    large_lo: Vec<f32>,
    large_hi: Vec<f32>,
    /// Small-box bounds, the [`PER_LARGE`] small boxes of each large box lane-wise.
    small_lo: Vec<f32>,
    small_hi: Vec<f32>,
    /// Per small box (`PER_LARGE` per large box, padding included): first frame and count.
    small: Vec<(u32, u32)>,
    /// The frames, [`SMALL`] per small box in blocks of [`LANES`] lane-wise (`dims * LANES`
    /// each), padded with infinity.
    frames: Vec<f32>,
}

/// The best so far: its cost and its rank, the frame index or -1 for the frame to beat.
/// A frame wins with a lower cost, or the same cost and a lower rank, so the result is the
/// lowest-cost frame of lowest index whatever the visiting order, as brute force finds it.
#[derive(Clone, Copy)]
struct Best {
    cost: f32,
    rank: i64,
}

impl Best {
    #[inline(always)]
    fn beaten_by(&self, cost: f32, rank: i64) -> bool {
        cost < self.cost || (cost == self.cost && rank < self.rank)
    }
    /// Whether a box whose frames start at `start` and cost at least `bound` can hold a winner.
    #[inline(always)]
    fn box_may_win(&self, bound: f32, start: u32) -> bool {
        bound < self.cost || (bound == self.cost && (start as i64) < self.rank)
    }
}

impl BoxIndex {
    /// Builds the boxes of `f`'s candidate spans.
    pub fn new(f: &Features) -> BoxIndex {
        let d = f.dims;
        let mut ix = BoxIndex {
            dims: d,
            large_start: Vec::new(),
            large_lo: Vec::new(),
            large_hi: Vec::new(),
            small_lo: Vec::new(),
            small_hi: Vec::new(),
            small: Vec::new(),
            frames: Vec::new(),
        };
        let bounds = |s: usize, e: usize| {
            let mut mn = vec![f32::INFINITY; d];
            let mut mx = vec![f32::INFINITY; d];
            if s < e {
                mx.fill(f32::NEG_INFINITY);
            }
            for i in s..e {
                for k in 0..d {
                    let x = f.data[i * d + k];
                    mn[k] = mn[k].min(x);
                    mx[k] = mx[k].max(x);
                }
            }
            (mn, mx)
        };
        // Lane-wise blocks: `w` boxes' bounds interleaved per dimension.
        let interleave =
            |boxes: &[(Vec<f32>, Vec<f32>)], w: usize, lo: &mut Vec<f32>, hi: &mut Vec<f32>| {
                for k in 0..d {
                    for l in 0..w {
                        let (a, b) = boxes
                            .get(l)
                            .map_or((f32::INFINITY, f32::INFINITY), |(a, b)| (a[k], b[k]));
                        lo.push(a);
                        hi.push(b);
                    }
                }
            };
        let mut large_bounds = Vec::new();
        for &(s, e) in &f.spans {
            let mut l = s;
            while l < e {
                let le = (l + LARGE).min(e);
                ix.large_start.push(l as u32);
                large_bounds.push(bounds(l, le));
                let mut smalls = Vec::new();
                for j in 0..PER_LARGE {
                    let m = (l + j * SMALL).min(le);
                    let me = (m + SMALL).min(le);
                    ix.small.push((m as u32, (me - m) as u32));
                    smalls.push(bounds(m, me));
                    for h in (m..m + SMALL).step_by(LANES) {
                        for k in 0..d {
                            for i in h..h + LANES {
                                ix.frames.push(if i < me {
                                    f.data[i * d + k]
                                } else {
                                    f32::INFINITY
                                });
                            }
                        }
                    }
                }
                interleave(&smalls, PER_LARGE, &mut ix.small_lo, &mut ix.small_hi);
                l = le;
            }
        }
        for g in large_bounds.chunks(GROUP) {
            interleave(g, GROUP, &mut ix.large_lo, &mut ix.large_hi);
        }
        ix
    }

    /// The best candidate frame, equal to [`brute_force`]'s (frame and cost). `initial` is a
    /// frame to beat (the one playing), or `None`; it is kept unless a frame costs strictly less.
    ///
    /// It bounds every large box first, searches the one with the lowest bound (so the best
    /// cost so far is small early), then the others in order, skipping a box whose bound
    /// cannot win and cutting a block of frames short once all of them cost more than the best.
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
        let mut best = Best {
            cost: initial.map_or(f32::INFINITY, |m| m.cost),
            rank: -1,
        };
        let nl = self.large_start.len();
        let mut bound = vec![0.0f32; nl.div_ceil(GROUP) * GROUP];
        let mut first = 0;
        for (g, out) in bound.chunks_exact_mut(GROUP).enumerate() {
            let r = g * d * GROUP..(g + 1) * d * GROUP;
            let c = lane_box_costs::<GROUP>(
                &self.large_lo[r.clone()],
                &self.large_hi[r],
                query,
                f32::INFINITY,
            );
            out.copy_from_slice(&c);
        }
        for b in 1..nl {
            if bound[b] < bound[first] {
                first = b;
            }
        }
        if nl > 0 {
            self.scan_large(first, query, &mut best);
        }
        for (b, (&lb, &start)) in bound.iter().zip(&self.large_start).enumerate() {
            if b != first && best.box_may_win(lb, start) {
                self.scan_large(b, query, &mut best);
            }
        }
        Ok(if best.rank < 0 {
            initial
        } else {
            Some(Match {
                frame: best.rank as usize,
                cost: best.cost,
            })
        })
    }

    /// Searches large box `b`'s small boxes.
    #[inline(always)]
    fn scan_large(&self, b: usize, query: &[f32], best: &mut Best) {
        let d = self.dims;
        let r = b * d * PER_LARGE..(b + 1) * d * PER_LARGE;
        let sb = lane_box_costs::<PER_LARGE>(
            &self.small_lo[r.clone()],
            &self.small_hi[r],
            query,
            best.cost,
        );
        for (j, &bound) in sb.iter().enumerate() {
            let s = b * PER_LARGE + j;
            let (start, count) = self.small[s];
            if count == 0 || !best.box_may_win(bound, start) {
                continue;
            }
            let block = &self.frames[s * d * SMALL..(s + 1) * d * SMALL];
            for h in 0..SMALL / LANES {
                let half = &block[h * d * LANES..(h + 1) * d * LANES];
                let c = lane_costs::<LANES>(half, query, best.cost);
                for (l, &c) in c.iter().enumerate() {
                    let i = start as usize + h * LANES + l;
                    if best.beaten_by(c, i as i64) {
                        best.cost = c;
                        best.rank = i as i64;
                    }
                }
            }
        }
    }
}
