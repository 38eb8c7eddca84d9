//! Neighbour search: a uniform grid rebuilt every step by a counting sort over hashed cells.
//!
//! Hashing the cell coordinates into a table of about twice as many buckets as points keeps the
//! memory proportional to the agents whatever the extent of the scene (a 100,000-agent circle
//! is 160 km wide). Each sorted entry keeps its cell key, so that two cells sharing a bucket are
//! never confused. Rebuilding costs two passes over the agents, and queries visit cells in rings
//! of growing distance, shrinking the search radius once k neighbours are found (as a k-d tree
//! would, without the tree).

use glam::Vec2;

/// A neighbour found by a query: squared distance and agent index.
pub type Neighbour = (f32, u32);

#[derive(Clone, Debug, Default)]
pub struct Grid {
    cell: f32,
    inv_cell: f32,
    shift: u32,
    /// `start[b]..start[b + 1]` are the entries of bucket `b`.
    start: Vec<u32>,
    keys: Vec<u64>,
    points: Vec<Vec2>,
    index: Vec<u32>,
    bucket_of: Vec<u32>,
}

#[inline]
fn cell_coords(p: Vec2, inv_cell: f32) -> (i32, i32) {
    // `as` saturates, so far-away or non-finite points land in an edge cell instead of panicking.
    ((p.x * inv_cell).floor() as i32, (p.y * inv_cell).floor() as i32)
}

#[inline]
fn cell_key(cx: i32, cy: i32) -> u64 {
    ((cx as u32 as u64) << 32) | cy as u32 as u64
}

impl Grid {
    /// Rebuilds the grid over `points` with square cells of side `cell` (clamped to be positive).
    pub fn build(&mut self, points: &[Vec2], cell: f32) {
        let cell = if cell.is_finite() && cell > 1e-6 { cell } else { 1.0 };
        let n = points.len();
        let buckets = (2 * n).next_power_of_two().max(16);
        self.cell = cell;
        self.inv_cell = 1.0 / cell;
        self.shift = 64 - buckets.trailing_zeros();
        self.start.clear();
        self.start.resize(buckets + 1, 0);
        self.bucket_of.clear();
        self.keys.resize(n, 0);
        self.points.resize(n, Vec2::ZERO);
        self.index.resize(n, 0);
        for &p in points {
            let (cx, cy) = cell_coords(p, self.inv_cell);
            let b = self.bucket(cell_key(cx, cy));
            self.bucket_of.push(b);
            self.start[b as usize + 1] += 1;
        }
        for b in 0..buckets {
            self.start[b + 1] += self.start[b];
        }
        // Scatter in agent order: stable, hence deterministic.
        let mut fill: Vec<u32> = std::mem::take(&mut self.bucket_of);
        let mut cursor = self.start[..buckets].to_vec();
        for (i, (&p, b)) in points.iter().zip(fill.iter_mut()).enumerate() {
            let slot = cursor[*b as usize] as usize;
            cursor[*b as usize] += 1;
            let (cx, cy) = cell_coords(p, self.inv_cell);
            self.keys[slot] = cell_key(cx, cy);
            self.points[slot] = p;
            self.index[slot] = i as u32;
            *b = slot as u32;
        }
        self.bucket_of = fill;
    }

    #[inline]
    fn bucket(&self, key: u64) -> u32 {
        (key.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> self.shift) as u32
    }

    pub fn cell_size(&self) -> f32 {
        self.cell
    }

    /// Calls `visit(index, position, squared distance)` for every point of cell (cx, cy) that is
    /// within `sq` of `p`, skipping the cell when its box is farther.
    #[inline]
    fn scan_cell(&self, p: Vec2, cx: i32, cy: i32, sq: f32, visit: &mut impl FnMut(u32, Vec2, f32)) {
        let x0 = cx as f32 * self.cell;
        let y0 = cy as f32 * self.cell;
        let dx = (x0 - p.x).max(p.x - x0 - self.cell).max(0.0);
        let dy = (y0 - p.y).max(p.y - y0 - self.cell).max(0.0);
        if dx * dx + dy * dy > sq {
            return;
        }
        let key = cell_key(cx, cy);
        let b = self.bucket(key) as usize;
        let (s, e) = (self.start[b] as usize, self.start[b + 1] as usize);
        for slot in s..e {
            if self.keys[slot] == key {
                let q = self.points[slot];
                let d2 = (q - p).length_squared();
                if d2 <= sq {
                    visit(self.index[slot], q, d2);
                }
            }
        }
    }

    /// Calls `visit(index, position, squared distance)` for every point within `range` of `p`.
    pub fn for_each_within(&self, p: Vec2, range: f32, mut visit: impl FnMut(u32, Vec2, f32)) {
        if self.points.is_empty() {
            return;
        }
        let sq = range * range;
        let (cx, cy) = cell_coords(p, self.inv_cell);
        let reach = (range * self.inv_cell).ceil().min(1e6) as i32;
        for dy in -reach..=reach {
            for dx in -reach..=reach {
                self.scan_cell(p, cx.saturating_add(dx), cy.saturating_add(dy), sq, &mut visit);
            }
        }
    }

    /// The `k` nearest points within `range` of `p` accepted by `accept(index, position, d2)`,
    /// nearest first, into `out`; points closer than `sqrt(keep_sq)` are all kept even beyond `k`.
    pub fn k_nearest(
        &self,
        p: Vec2,
        range: f32,
        k: usize,
        keep_sq: f32,
        mut accept: impl FnMut(u32, Vec2, f32) -> bool,
        out: &mut Vec<Neighbour>,
    ) {
        out.clear();
        if self.points.is_empty() || k == 0 && keep_sq <= 0.0 {
            return;
        }
        let range_sq = range * range;
        // The search radius, shrinking as neighbours are found (read by the ring loop too).
        let bound = std::cell::Cell::new(range_sq);
        let (cx, cy) = cell_coords(p, self.inv_cell);
        let mut visit = |i: u32, q: Vec2, d2: f32| {
            if d2 > bound.get() || !accept(i, q, d2) {
                return;
            }
            let at = out.partition_point(|&(e, _)| e <= d2);
            out.insert(at, (d2, i));
            while out.len() > k && out.last().is_some_and(|&(e, _)| e > keep_sq) {
                out.pop();
            }
            if out.len() >= k {
                if let Some(&(last, _)) = out.last() {
                    bound.set(last.max(keep_sq).min(range_sq));
                }
            }
        };
        let max_ring = (range * self.inv_cell).ceil().min(1e6) as i32 + 1;
        for d in 0..=max_ring {
            let lower = (d - 1).max(0) as f32 * self.cell;
            if lower * lower > bound.get() {
                break;
            }
            if d == 0 {
                self.scan_cell(p, cx, cy, bound.get(), &mut visit);
                continue;
            }
            for dx in -d..=d {
                self.scan_cell(p, cx.saturating_add(dx), cy.saturating_sub(d), bound.get(), &mut visit);
                self.scan_cell(p, cx.saturating_add(dx), cy.saturating_add(d), bound.get(), &mut visit);
            }
            for dy in (1 - d)..d {
                self.scan_cell(p, cx.saturating_sub(d), cy.saturating_add(dy), bound.get(), &mut visit);
                self.scan_cell(p, cx.saturating_add(d), cy.saturating_add(dy), bound.get(), &mut visit);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn points(n: usize, seed: u64) -> Vec<Vec2> {
        let mut s = seed;
        (0..n)
            .map(|_| {
                s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                let x = (s >> 40) as f32 / (1u64 << 24) as f32;
                s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                let y = (s >> 40) as f32 / (1u64 << 24) as f32;
                Vec2::new(x * 100.0 - 50.0, y * 60.0 - 30.0)
            })
            .collect()
    }

    /// Brute force is the reference: same sets, same order (ties broken the same way).
    #[test]
    fn queries_match_brute_force() {
        let pts = points(2000, 7);
        for cell in [0.7f32, 3.0, 15.0] {
            let mut grid = Grid::default();
            grid.build(&pts, cell);
            let mut out = Vec::new();
            for (qi, &q) in pts.iter().enumerate().step_by(37) {
                let range = 6.0;
                let mut brute: Vec<(f32, u32)> = pts
                    .iter()
                    .enumerate()
                    .filter(|&(i, _)| i != qi)
                    .map(|(i, &p)| ((p - q).length_squared(), i as u32))
                    .filter(|&(d2, _)| d2 <= range * range)
                    .collect();
                brute.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                let mut within = Vec::new();
                grid.for_each_within(q, range, |i, _, d2| {
                    if i as usize != qi {
                        within.push((d2, i))
                    }
                });
                within.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                assert_eq!(within, brute);
                grid.k_nearest(q, range, 10, 0.0, |i, _, _| i as usize != qi, &mut out);
                let d_out: Vec<f32> = out.iter().map(|e| e.0).collect();
                let d_brute: Vec<f32> = brute.iter().take(10).map(|e| e.0).collect();
                assert_eq!(d_out, d_brute, "cell {cell} query {qi}");
                // keep_sq keeps everything nearer than 2 m beyond k = 1.
                grid.k_nearest(q, range, 1, 4.0, |i, _, _| i as usize != qi, &mut out);
                let near = brute.iter().filter(|e| e.0 <= 4.0).count().max(brute.len().min(1));
                assert_eq!(out.len(), near);
            }
        }
    }

    #[test]
    fn far_apart_points_do_not_panic() {
        let pts = vec![Vec2::new(1e30, -1e30), Vec2::new(f32::NAN, 0.0), Vec2::ZERO];
        let mut grid = Grid::default();
        grid.build(&pts, 1.0);
        let mut out = Vec::new();
        grid.k_nearest(Vec2::ZERO, 5.0, 3, 0.0, |_, _, _| true, &mut out);
        assert_eq!(out.len(), 1);
    }
}
