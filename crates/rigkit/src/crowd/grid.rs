//! Neighbour search: a uniform grid rebuilt every step by a counting sort over hashed cells.
//!
//! Hashing the cell coordinates into a table of about twice as many buckets as points keeps the
//! memory proportional to the agents whatever the extent of the scene (a 100,000-agent circle
//! is 160 km wide). The hash is linear, `cx + stride · cy`, so the cells of a row are adjacent
//! buckets and a query's block of cells is a few runs of slots: memory is read in order instead
//! of one cache miss per cell, and a run needs no test of which cell a point is in (a distant
//! cell sharing a bucket is too far to pass the distance test). Queries reaching farther than
//! three cells visit cells in rings of growing distance instead, each sorted entry keeping
//! its cell key so that cells sharing a bucket are never confused. Either way the search radius
//! shrinks once k neighbours are found (as a k-d tree would, without the tree). Rebuilding
//! costs two passes over the agents.

use glam::Vec2;

/// A neighbour found by a query: squared distance and agent index.
pub type Neighbour = (f32, u32);

// The AVX2 query stores (distance, index) pairs as pairs of 32-bit lanes.
const _: () = assert!(
    std::mem::size_of::<Neighbour>() == 8
        && std::mem::offset_of!(Neighbour, 0) == 0
        && std::mem::offset_of!(Neighbour, 1) == 4
);

/// Which of the points within its radius a [`Grid::k_nearest`] query keeps: those a closure
/// `(index, position, squared distance) -> bool` accepts (a field of view), or [`AllBut`].
pub trait Accept {
    /// The one index left out, when that is all the filter does: the AVX2 scan then keeps
    /// points eight at a time instead of calling the filter for each.
    fn all_but(&self) -> Option<u32> {
        None
    }
    fn accept(&mut self, index: u32, position: Vec2, d2: f32) -> bool;
}

impl<F: FnMut(u32, Vec2, f32) -> bool> Accept for F {
    fn accept(&mut self, index: u32, position: Vec2, d2: f32) -> bool {
        self(index, position, d2)
    }
}

/// Every point but the one of this index: the querying agent's own.
pub struct AllBut(pub u32);

impl Accept for AllBut {
    fn all_but(&self) -> Option<u32> {
        Some(self.0)
    }
    fn accept(&mut self, index: u32, _: Vec2, _: f32) -> bool {
        index != self.0
    }
}

#[derive(Clone, Debug, Default)]
pub struct Grid {
    cell: f32,
    inv_cell: f32,
    /// Buckets − 1 (their count is a power of two).
    mask: u64,
    /// Bucket of cell (cx, cy): `cx + stride · cy` (mod the count).
    stride: u64,
    /// `start[b]..start[b + 1]` are the entries of bucket `b`.
    start: Vec<u32>,
    keys: Vec<u64>,
    /// The points' coordinates by slot, apart so that eight load into one register; `LANES`
    /// entries of padding at the end let the last group load past the last point.
    xs: Vec<f32>,
    ys: Vec<f32>,
    index: Vec<u32>,
    /// `mixed[b]`: bucket `b` holds more than one cell (rare with twice as many buckets as
    /// points); a pure bucket's points need no key test, only its first entry's.
    mixed: Vec<bool>,
    bucket_of: Vec<u32>,
    cursor: Vec<u32>,
    /// The CPU has AVX2 and POPCNT, as every AVX2 CPU does (checked once per build).
    avx2: bool,
}

/// Queries reaching at most this many cells from their own are served by rows of cells
/// ([`Grid::scan_row`]); the stride keeps any two rows of such a block in distinct buckets.
const ROWS: i32 = 3;

/// The hash's row stride for a table of `buckets` (a power of two): odd, about the golden
/// section of the table, so that rows of cells a few apart land far apart (test
/// `stride_keeps_block_rows_apart`).
fn stride(buckets: u64) -> u64 {
    (buckets as f64 * 0.618_034) as u64 | 1
}

/// Points per group of the AVX2 scan.
const LANES: usize = 8;

#[cfg(target_arch = "x86_64")]
#[path = "grid_avx2.rs"]
mod grid_avx2;
#[cfg(target_arch = "x86_64")]
pub(super) use grid_avx2::PACK;

#[inline]
fn cell_coords(p: Vec2, inv_cell: f32) -> (i32, i32) {
    // `as` saturates, so far-away or non-finite points land in an edge cell instead of panicking.
    // Floor by hand: without SSE4.1 `f32::floor` is a library call.
    let floor = |x: f32| {
        let t = x as i32;
        t - ((t as f32) > x) as i32
    };
    (floor(p.x * inv_cell), floor(p.y * inv_cell))
}

/// The larger of two numbers, one instruction (`f32::max` spends three on NaN, which cannot
/// occur here or only makes a cell be scanned).
#[inline]
fn max(a: f32, b: f32) -> f32 {
    if a > b {
        a
    } else {
        b
    }
}

/// Sorts by (distance, index). The bits of a non-negative f32 order as integers, so each
/// neighbour is one u64; a short list is placed by rank (m² compares, none mispredicted:
/// a query's list is ~10–15 long; four at a time with AVX2), a long one sorted.
fn sort_neighbours(out: &mut [Neighbour], avx2: bool) {
    let key = |&(d2, i): &Neighbour| ((d2.to_bits() as u64) << 32) | i as u64;
    if out.len() > SHORT {
        out.sort_unstable_by_key(key);
        return;
    }
    // Past the list: above every key (a distance's bits stay below 2^31), so never counted.
    let mut keys = [i64::MAX as u64; SHORT];
    for (k, n) in keys.iter_mut().zip(out.iter()) {
        *k = key(n);
    }
    #[cfg(target_arch = "x86_64")]
    if avx2 {
        // SAFETY: the CPU has AVX2.
        unsafe { grid_avx2::place_by_rank(out, &keys) };
        return;
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = avx2;
    for &key in &keys[..out.len()] {
        out[keys[..out.len()].iter().filter(|&&k| k < key).count()] = unkey(key);
    }
}

/// The neighbour a [`sort_neighbours`] key encodes (the ranks are placed from the keys, so
/// the list needs no copy).
#[inline]
fn unkey(key: u64) -> Neighbour {
    (f32::from_bits((key >> 32) as u32), key as u32)
}

/// Lists up to this long are sorted by rank.
const SHORT: usize = 24;

/// Whether the AVX2 scans can run (always false off x86-64).
fn avx2() -> bool {
    crate::cpu::avx2()
}

#[inline]
fn cell_key(cx: i32, cy: i32) -> u64 {
    ((cx as u32 as u64) << 32) | cy as u32 as u64
}

impl Grid {
    /// Rebuilds the grid over `points` with square cells of side `cell` (clamped to be positive).
    ///
    /// Cells as wide as the query range beat finer ones on RVO2's circle at 100,000 agents
    /// (rows of a few points each cost more than the points) and lose ~5% in a dense jam
    /// (~20 agents in a 15 m cell, queries of ~6.5 m).
    pub fn build(&mut self, points: &[Vec2], cell: f32) {
        let cell = if cell.is_finite() && cell > 1e-6 {
            cell
        } else {
            1.0
        };
        let n = points.len();
        let buckets = (2 * n).next_power_of_two().max(128);
        self.mask = buckets as u64 - 1;
        self.stride = stride(buckets as u64);
        self.count_cells(points, cell, buckets);
        for b in 0..buckets {
            self.start[b + 1] += self.start[b];
        }
        // Scatter in agent order: stable, hence deterministic.
        self.keys.resize(n, 0);
        self.xs.clear();
        self.xs.resize(n + LANES, f32::INFINITY);
        self.ys.clear();
        self.ys.resize(n + LANES, f32::INFINITY);
        self.index.resize(n, 0);
        self.cursor.clear();
        self.cursor.extend_from_slice(&self.start[..buckets]);
        for (i, (&p, &b)) in points.iter().zip(&self.bucket_of).enumerate() {
            let slot = self.cursor[b as usize] as usize;
            self.cursor[b as usize] += 1;
            let (cx, cy) = cell_coords(p, self.inv_cell);
            self.keys[slot] = cell_key(cx, cy);
            self.xs[slot] = p.x;
            self.ys[slot] = p.y;
            self.index[slot] = i as u32;
        }
        self.mixed.clear();
        self.mixed.extend(self.start.windows(2).map(|w| {
            let keys = &self.keys[w[0] as usize..w[1] as usize];
            keys.iter().any(|&k| k != keys[0])
        }));
        self.avx2 = avx2();
    }

    /// Sets the cell size and counts the points of each bucket into `start[b + 1]`.
    fn count_cells(&mut self, points: &[Vec2], cell: f32, buckets: usize) {
        self.cell = cell;
        self.inv_cell = 1.0 / cell;
        self.start.clear();
        self.start.resize(buckets + 1, 0);
        self.bucket_of.clear();
        for &p in points {
            let (cx, cy) = cell_coords(p, self.inv_cell);
            let b = self.bucket(cell_key(cx, cy));
            self.bucket_of.push(b);
            self.start[b as usize + 1] += 1;
        }
    }

    #[inline]
    fn bucket(&self, key: u64) -> u32 {
        let (cx, cy) = ((key >> 32) as u32 as i32, key as u32 as i32);
        ((cx as i64 as u64).wrapping_add((cy as i64 as u64).wrapping_mul(self.stride)) & self.mask)
            as u32
    }

    /// Number of points in the grid.
    pub fn len(&self) -> usize {
        self.index.len()
    }

    pub fn is_empty(&self) -> bool {
        self.index.is_empty()
    }

    /// Squared distance from `p` to the box of cell (cx, cy).
    #[inline]
    fn box_sq(&self, p: Vec2, cx: i32, cy: i32) -> f32 {
        let x0 = cx as f32 * self.cell;
        let y0 = cy as f32 * self.cell;
        let dx = max(max(x0 - p.x, p.x - x0 - self.cell), 0.0);
        let dy = max(max(y0 - p.y, p.y - y0 - self.cell), 0.0);
        dx * dx + dy * dy
    }

    /// Calls `visit(index, position, squared distance)` for every point of cell (cx, cy) that is
    /// within `sq` of `p`, skipping the cell when its box is farther.
    #[inline]
    fn scan_cell(
        &self,
        p: Vec2,
        cx: i32,
        cy: i32,
        sq: f32,
        visit: &mut impl FnMut(u32, Vec2, f32),
    ) {
        if self.box_sq(p, cx, cy) > sq {
            return;
        }
        let key = cell_key(cx, cy);
        let b = self.bucket(key) as usize;
        let (s, e) = (self.start[b] as usize, self.start[b + 1] as usize);
        if s == e {
            return;
        }
        let mixed = self.mixed[b];
        if !mixed && self.keys[s] != key {
            return; // the bucket holds another cell only
        }
        if !mixed {
            self.scan_slots(p, s, e, sq, visit);
            return;
        }
        for k in s..e {
            let d2 = self.point(k).distance_squared(p);
            if self.keys[k] == key && d2 <= sq {
                visit(self.index[k], self.point(k), d2);
            }
        }
    }

    /// Calls `visit` for every point of slots `s..e` within `sq` of `p`, whatever its cell.
    #[inline]
    fn scan_slots(
        &self,
        p: Vec2,
        s: usize,
        e: usize,
        sq: f32,
        visit: &mut impl FnMut(u32, Vec2, f32),
    ) {
        #[cfg(target_arch = "x86_64")]
        if self.avx2 {
            // SAFETY: the CPU has AVX2, and `xs`/`ys` have `LANES` entries past every slot.
            unsafe { self.scan_avx2(p, s, e, sq, visit) };
            return;
        }
        // Two phases, so that the scan has no branch to mispredict: the slots of the points
        // within `sq` are gathered branch-free, then visited.
        let mut hits = [(0u32, 0.0f32); 32];
        for base in (s..e).step_by(hits.len()) {
            let end = e.min(base + hits.len());
            let mut m = 0;
            for k in base..end {
                let d2 = self.point(k).distance_squared(p);
                hits[m] = (k as u32, d2);
                m += (d2 <= sq) as usize;
            }
            for &(k, d2) in &hits[..m] {
                visit(self.index[k as usize], self.point(k as usize), d2);
            }
        }
    }

    /// Calls `run(first slot, end slot, sq)` for the slots of the cells (cx - m..=cx + m, cy)
    /// whose boxes are within `sq` of `p`: with the linear hash those cells' buckets are
    /// adjacent, so their points are one run of slots (two where the row wraps around the end
    /// of the table), to be scanned for the points within `sq` without a cell test. Sound when
    /// `sq` is at most (m cells)², so that a point of another cell sharing those buckets
    /// (outside the query's block of cells) is never within it, and when the block's rows are
    /// in distinct buckets (the stride's choice, for m up to [`ROWS`]).
    #[inline(always)]
    fn scan_row(
        &self,
        p: Vec2,
        cx: i32,
        cy: i32,
        m: i32,
        sq: f32,
        run: &mut impl FnMut(usize, usize, f32),
    ) -> bool {
        if self.box_sq(p, cx, cy) > sq {
            return false;
        }
        // The columns within `sq` on each side (box distances grow away from the own column).
        let (mut lo, mut hi) = (0, 0);
        while lo < m && self.box_sq(p, cx.saturating_sub(lo + 1), cy) <= sq {
            lo += 1;
        }
        while hi < m && self.box_sq(p, cx.saturating_add(hi + 1), cy) <= sq {
            hi += 1;
        }
        let first = self.bucket(cell_key(cx, cy)) as u64;
        let a = (first.wrapping_sub(lo as u64) & self.mask) as usize;
        let b = (first.wrapping_add(hi as u64) & self.mask) as usize;
        if a <= b {
            run(self.start[a] as usize, self.start[b + 1] as usize, sq);
        } else {
            // The row wraps around the end of the table.
            let end = self.start.len() - 1;
            run(self.start[a] as usize, self.start[end] as usize, sq);
            run(0, self.start[b + 1] as usize, sq);
        }
        true
    }

    /// [`Grid::scan_row`] over the rows of the block around cell (cx, cy), own row first, then
    /// outwards while a row is within `bound` (read anew for each row: a query shrinks it).
    #[inline(always)]
    fn scan_rows(
        &self,
        p: Vec2,
        cx: i32,
        cy: i32,
        m: i32,
        bound: impl Fn() -> f32,
        run: &mut impl FnMut(usize, usize, f32),
    ) {
        self.scan_row(p, cx, cy, m, bound(), run);
        for d in 1..=m {
            let below = self.scan_row(p, cx, cy.saturating_sub(d), m, bound(), run);
            let above = self.scan_row(p, cx, cy.saturating_add(d), m, bound(), run);
            if !below && !above {
                break; // the rows farther out are farther still
            }
        }
    }

    /// The block half-width in cells that a query of `range` needs when the row scan can
    /// serve it.
    #[inline]
    fn rows_for(&self, range: f32) -> Option<i32> {
        let m = (range * self.inv_cell).ceil();
        (m <= ROWS as f32).then_some(m.max(1.0) as i32)
    }

    #[inline]
    fn point(&self, slot: usize) -> Vec2 {
        Vec2::new(self.xs[slot], self.ys[slot])
    }

    /// Calls `visit(index, position, squared distance)` for every point within `range` of `p`.
    pub fn for_each_within(&self, p: Vec2, range: f32, mut visit: impl FnMut(u32, Vec2, f32)) {
        if self.index.is_empty() {
            return;
        }
        let sq = range * range;
        let (cx, cy) = cell_coords(p, self.inv_cell);
        if let Some(m) = self.rows_for(range) {
            let mut run = |s, e, sq| self.scan_slots(p, s, e, sq, &mut visit);
            self.scan_rows(p, cx, cy, m, || sq, &mut run);
            return;
        }
        let reach = (range * self.inv_cell).ceil().min(1e6) as i32;
        for dy in -reach..=reach {
            for dx in -reach..=reach {
                self.scan_cell(
                    p,
                    cx.saturating_add(dx),
                    cy.saturating_add(dy),
                    sq,
                    &mut visit,
                );
            }
        }
    }

    /// The `k` nearest points within `range` of `p` that `accept` keeps, nearest first (ties by
    /// index), into `out`; points closer than `sqrt(keep_sq)` are all kept even beyond `k`.
    pub fn k_nearest(
        &self,
        p: Vec2,
        range: f32,
        k: usize,
        keep_sq: f32,
        mut accept: impl Accept,
        out: &mut Vec<Neighbour>,
    ) {
        out.clear();
        if self.index.is_empty() || k == 0 && keep_sq <= 0.0 {
            return;
        }
        let range_sq = range * range;
        // The search radius, shrinking as neighbours are found (read by the ring loop too).
        // Hits are appended unsorted and sorted in batches: a small sort is branch-free, an
        // insertion per hit mispredicts where it stops.
        let bound = std::cell::Cell::new(range_sq);
        let batch = 2 * k.max(8);
        let trim = |out: &mut Vec<Neighbour>| {
            // By (distance, index): the bits of a non-negative f32 order as integers, and the
            // result does not depend on the order the cells are visited in.
            sort_neighbours(out, self.avx2);
            if out.len() >= k {
                let keep = out[k..].partition_point(|&(d2, _)| d2 <= keep_sq);
                out.truncate(k + keep);
                if let Some(&(last, _)) = out.get(k.wrapping_sub(1)) {
                    bound.set(max(last, keep_sq).min(range_sq));
                }
            }
        };
        let (cx, cy) = cell_coords(p, self.inv_cell);
        #[cfg(target_arch = "x86_64")]
        if let (Some(m), Some(me), true) = (self.rows_for(range), accept.all_but(), self.avx2) {
            let mut keep = grid_avx2::Keep {
                p,
                me,
                bound: &bound,
                limit: batch + k,
                out,
                trim: &trim,
            };
            let mut run = |s, e, _| {
                // SAFETY: the CPU has AVX2, and `xs`/`ys` have `LANES` entries past every slot.
                unsafe { self.keep_avx2(&mut keep, s, e) }
            };
            self.scan_rows(p, cx, cy, m, || bound.get(), &mut run);
            trim(out);
            return;
        }
        let mut visit = |i: u32, q: Vec2, d2: f32| {
            if d2 > bound.get() || !accept.accept(i, q, d2) {
                return;
            }
            out.push((d2, i));
            if out.len() >= batch + k {
                trim(out);
            }
        };
        if let Some(m) = self.rows_for(range) {
            let mut run = |s, e, sq| self.scan_slots(p, s, e, sq, &mut visit);
            self.scan_rows(p, cx, cy, m, || bound.get(), &mut run);
            trim(out);
            return;
        }
        let max_ring = (range * self.inv_cell).ceil().min(1e6) as i32 + 1;
        for d in 0..=max_ring {
            let lower = (d - 1).max(0) as f32 * self.cell;
            if lower * lower >= bound.get() {
                break;
            }
            if d == 0 {
                self.scan_cell(p, cx, cy, bound.get(), &mut visit);
                continue;
            }
            for dx in -d..=d {
                self.scan_cell(
                    p,
                    cx.saturating_add(dx),
                    cy.saturating_sub(d),
                    bound.get(),
                    &mut visit,
                );
                self.scan_cell(
                    p,
                    cx.saturating_add(dx),
                    cy.saturating_add(d),
                    bound.get(),
                    &mut visit,
                );
            }
            for dy in (1 - d)..d {
                self.scan_cell(
                    p,
                    cx.saturating_sub(d),
                    cy.saturating_add(dy),
                    bound.get(),
                    &mut visit,
                );
                self.scan_cell(
                    p,
                    cx.saturating_add(d),
                    cy.saturating_add(dy),
                    bound.get(),
                    &mut visit,
                );
            }
        }
        trim(out);
    }
}

/// What the boids and force models read: the agents, the grid over them, the field of view.
pub struct Neighbourhood<'a> {
    /// The agents, as the grid was built over them.
    pub agents: &'a super::agents::Agents,
    /// The grid over `agents`' positions.
    pub grid: &'a Grid,
    /// What an agent sees, if not everything around it.
    pub fov: Option<&'a super::fov::Fov>,
}

impl Neighbourhood<'_> {
    /// The nearest `k` visible neighbours of agent `i` within `range`.
    pub fn neighbours(&self, i: usize, range: f32, k: usize, out: &mut Vec<Neighbour>) {
        let a = self.agents;
        let p = a.position[i];
        match self.fov {
            None => self.grid.k_nearest(p, range, k, 0.0, AllBut(i as u32), out),
            Some(f) => {
                let h = super::fov::heading(a.velocity[i], a.pref_velocity[i]);
                let sees = |j: u32, q: Vec2, d2: f32| j as usize != i && f.sees(p, h, q, d2);
                self.grid.k_nearest(p, range, k, 0.0, sees, out)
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
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let x = (s >> 40) as f32 / (1u64 << 24) as f32;
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let y = (s >> 40) as f32 / (1u64 << 24) as f32;
                Vec2::new(x * 100.0 - 50.0, y * 60.0 - 30.0)
            })
            .collect()
    }

    /// Each bucket lists its points in agent order, as a stable sort by bucket does (the
    /// queries downstream, hence the trajectories, depend on that order).
    #[test]
    fn build_is_a_stable_sort_by_bucket() {
        for n in [0, 1, 5, 300, 2000, 5001] {
            let mut pts = points(n, 11);
            // Coincident points and far-away ones too.
            pts.iter_mut()
                .step_by(7)
                .for_each(|p| *p = Vec2::new(1.0, 2.0));
            pts.iter_mut()
                .step_by(13)
                .for_each(|p| *p = Vec2::splat(1e30));
            let mut grid = Grid::default();
            grid.build(&pts, 3.0);
            let key = |i: usize| {
                let (cx, cy) = cell_coords(pts[i], grid.inv_cell);
                cell_key(cx, cy)
            };
            let mut order: Vec<usize> = (0..n).collect();
            order.sort_by_key(|&i| grid.bucket(key(i)));
            let index: Vec<usize> = grid.index.iter().map(|&i| i as usize).collect();
            assert_eq!(index, order, "{n} points");
            for (slot, &i) in order.iter().enumerate() {
                assert_eq!(grid.keys[slot], key(i));
                assert_eq!(grid.point(slot), pts[i]);
                let b = grid.bucket(key(i)) as usize;
                assert!((grid.start[b]..grid.start[b + 1]).contains(&(slot as u32)));
            }
            assert_eq!(grid.start.last(), Some(&(n as u32)));
            for (b, &m) in grid.mixed.iter().enumerate() {
                let keys = &grid.keys[grid.start[b] as usize..grid.start[b + 1] as usize];
                assert_eq!(m, keys.iter().any(|&k| k != keys[0]));
            }
        }
    }

    /// Every point of `pts` within `range` of point `qi` but itself, by (distance, index).
    fn brute_force(pts: &[Vec2], qi: usize, range: f32) -> Vec<Neighbour> {
        let q = pts[qi];
        let mut brute: Vec<Neighbour> = pts
            .iter()
            .enumerate()
            .filter(|&(i, _)| i != qi)
            .map(|(i, &p)| ((p - q).length_squared(), i as u32))
            .filter(|&(d2, _)| d2 <= range * range)
            .collect();
        brute.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        brute
    }

    /// Checks both queries of point `qi` against [`brute_force`]: the radius query's set, and
    /// the `k` nearest. Returns the brute-force list.
    fn check_queries(grid: &Grid, pts: &[Vec2], qi: usize, range: f32, k: usize) -> Vec<Neighbour> {
        let brute = brute_force(pts, qi, range);
        let mut within = Vec::new();
        grid.for_each_within(pts[qi], range, |i, _, d2| {
            if i as usize != qi {
                within.push((d2, i))
            }
        });
        within.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        assert_eq!(within, brute, "query {qi}, range {range}");
        // The filter as a closure, and as `AllBut` (the AVX2 scan's packed path where it runs).
        let mut out = Vec::new();
        grid.k_nearest(pts[qi], range, k, 0.0, |i, _, _| i as usize != qi, &mut out);
        assert_eq!(
            out,
            brute[..brute.len().min(k)],
            "query {qi}, range {range}"
        );
        grid.k_nearest(pts[qi], range, k, 0.0, AllBut(qi as u32), &mut out);
        assert_eq!(
            out,
            brute[..brute.len().min(k)],
            "query {qi}, range {range}, AllBut"
        );
        brute
    }

    /// Brute force is the reference: same sets, same order (ties broken the same way).
    #[test]
    fn queries_match_brute_force() {
        let pts = points(2000, 7);
        // The scalar scan too, where the CPU would take the AVX2 one.
        // Cells of 0.7 take the ring scan; of 2, 3 and 15 the row scan (3, 2 and 1 cells out).
        for (cell, scalar) in [
            (0.7f32, false),
            (2.0, false),
            (3.0, false),
            (15.0, false),
            (3.0, true),
        ] {
            let mut grid = Grid::default();
            grid.build(&pts, cell);
            grid.avx2 &= !scalar;
            let mut out = Vec::new();
            for (qi, &q) in pts.iter().enumerate().step_by(37) {
                let range = 6.0;
                let brute = check_queries(&grid, &pts, qi, range, 10);
                // keep_sq keeps everything nearer than 2 m beyond k = 1.
                let near = brute
                    .iter()
                    .filter(|e| e.0 <= 4.0)
                    .count()
                    .max(brute.len().min(1));
                grid.k_nearest(q, range, 1, 4.0, |i, _, _| i as usize != qi, &mut out);
                assert_eq!(out, brute[..near]);
                grid.k_nearest(q, range, 1, 4.0, AllBut(qi as u32), &mut out);
                assert_eq!(out, brute[..near]);
            }
        }
    }

    /// Both rank placements (and the long-list sort) order as a plain sort by (distance, index).
    #[test]
    fn batch_sort_orders_by_distance_then_index() {
        let pts = points(30, 3);
        for len in [0, 1, 5, 13, 24, 25, 30] {
            // Repeated distances, so that the index decides ties.
            let list: Vec<Neighbour> = (0..len)
                .map(|i| ((pts[i].x.abs() * 0.1).round(), (len - i) as u32 * 7 % 31))
                .collect();
            let mut expected = list.clone();
            expected.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            for simd in [false, avx2()] {
                let mut out = list.clone();
                sort_neighbours(&mut out, simd);
                assert_eq!(out, expected, "len {len}, simd {simd}");
            }
        }
    }

    /// Clusters scattered over 200 km: far more cells than buckets, so buckets are shared by
    /// distant cells, rows of cells run past the end of the table, and the row scans (range up
    /// to one cell) must still find exactly the brute-force sets, each point once.
    #[test]
    fn shared_buckets_match_brute_force() {
        let centres = points(60, 5);
        let pts: Vec<Vec2> = centres
            .iter()
            .flat_map(|&c| {
                points(6, c.x.to_bits() as u64)
                    .into_iter()
                    .map(move |d| c * 2000.0 + d * 0.2)
            })
            .collect();
        let mut grid = Grid::default();
        grid.build(&pts, 15.0);
        assert!(
            grid.mixed.iter().any(|&m| m),
            "no bucket is shared: the test proves nothing"
        );
        for scalar in [false, true] {
            grid.avx2 = avx2() && !scalar;
            for qi in 0..pts.len() {
                for range in [4.0f32, 15.0] {
                    check_queries(&grid, &pts, qi, range, 4);
                }
            }
        }
    }

    /// The row scan's soundness: for every table size, the rows of a block of up to `ROWS`
    /// cells each way land in buckets at least a row's width apart.
    #[test]
    fn stride_keeps_block_rows_apart() {
        for bits in 7..=32 {
            let buckets = 1u64 << bits;
            let grid = Grid {
                mask: buckets - 1,
                stride: stride(buckets),
                ..Grid::default()
            };
            let row = 2 * ROWS as u64 + 1;
            for d in 1..row as i32 {
                let b = grid.bucket(cell_key(0, d)) as u64;
                assert!(
                    b.min(buckets - b) >= row,
                    "{buckets} buckets, rows {d} apart"
                );
            }
        }
    }

    /// Cell (0, 0) has bucket 0 and its left neighbour the last bucket: that row's run of
    /// slots wraps around the table.
    #[test]
    fn row_across_the_table_end() {
        let pts = [
            (1.0, 1.0),
            (-1.0, 1.0),
            (-13.0, 3.0),
            (-16.0, 3.0),
            (14.0, -2.0),
            (3.0, 15.0),
        ]
        .map(|(x, y)| Vec2::new(x, y));
        let mut grid = Grid::default();
        grid.build(&pts, 15.0);
        assert_eq!(grid.bucket(cell_key(0, 0)), 0);
        assert_eq!(grid.bucket(cell_key(-1, 0)) as u64, grid.mask);
        let mut found = Vec::new();
        grid.for_each_within(pts[0], 15.0, |i, _, _| found.push(i));
        found.sort();
        assert_eq!(found, [0, 1, 2, 4, 5]);
        let mut out = Vec::new();
        grid.k_nearest(pts[0], 15.0, 3, 0.0, |i, _, _| i != 0, &mut out);
        assert_eq!(out.iter().map(|n| n.1).collect::<Vec<_>>(), [1, 4, 2]); // 2 and 5 tie: by index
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
