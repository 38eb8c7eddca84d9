//! Conservative integration: after the agents move, overlaps left by the model (ORCA's 3D
//! fallback in a jam, a force model's finite stiffness) are projected apart, a few Jacobi
//! sweeps over the pairs in contact, and agents are pushed out of obstacle edges.
//!
//! Every sweep reads the previous positions and writes each agent's own, so the result does
//! not depend on the thread count. The share of each push follows the avoidance
//! responsibilities: a moving obstacle (responsibility 0) is never pushed.

use std::ops::Range;
use std::sync::atomic::{AtomicBool, AtomicU32, AtomicUsize, Ordering::Relaxed};

use glam::Vec2;

use super::agents::Agents;
use super::grid::Grid;
use super::obstacles::{segment_distance_sq, Obstacles};
use crate::threads::{Rows, Team, CHUNK};

/// Candidates per agent: more bodies than this cannot touch a disc without overlapping each
/// other heavily.
pub const MAX_CONTACTS: usize = 24;
const _: () = assert!(MAX_CONTACTS <= 32, "push's overlap mask is a u32");

/// Overlapping pairs are pushed to this multiple of the sum of radii: overshooting a little
/// leaves room for the neighbours' pushes of the same sweep.
const SEPARATION: f32 = 1.02;

/// What one [`Contacts::resolve`] works on besides the agents.
#[derive(Clone, Copy)]
pub struct Sweep<'a> {
    /// The grid built over the agents' start positions.
    pub grid: &'a Grid,
    /// Each agent's position at the start of the step.
    pub start: &'a [Vec2],
    /// Contact candidates are the agents within this distance of each start.
    pub reach: f32,
    /// Whether the candidates are already in [`Contacts::slots`].
    pub gathered: bool,
    /// Walls the agents are pushed out of.
    pub obstacles: &'a Obstacles,
    /// Jacobi sweeps at most.
    pub sweeps: usize,
}

#[derive(Default)]
pub struct Contacts {
    candidates: Vec<u32>,
    count: Vec<u8>,
    /// Positions after the sweep under way (before it: those before the last sweep).
    next: Vec<Vec2>,
    /// `mark[s % 2][i] == s`: sweep `s` evaluates agent `i`; `live[s % 2][c] == s`: it
    /// evaluates some agent of chunk `c`. Written by whichever thread finds the reason, hence
    /// atomic (relaxed: the passes are ordered by the team).
    mark: [Vec<AtomicU32>; 2],
    live: [Vec<AtomicU32>; 2],
    /// The last sweep's number, counted across steps so the marks need no clearing.
    stamp: u32,
    sweeps_done: usize,
}

impl Contacts {
    /// Per-agent candidate slots (`MAX_CONTACTS` each) and counts for `n` agents, for a pass
    /// that finds the candidates itself (ORCA's neighbour query, [`Contacts::resolve`] with
    /// `gathered`).
    pub fn slots(&mut self, n: usize) -> (&mut [u32], &mut [u8]) {
        self.candidates.resize(n * MAX_CONTACTS, 0);
        self.count.resize(n, 0);
        (&mut self.candidates, &mut self.count)
    }

    /// Sweeps the last [`Contacts::resolve`] took before nothing moved (or the limit).
    pub fn sweeps_done(&self) -> usize {
        self.sweeps_done
    }

    /// Projects `agents.position` apart; `grid` was built at the start of the step, when every
    /// agent was within `reach` of anything it can touch now. With `gathered`, the candidates
    /// are already in [`Contacts::slots`] (every agent within `reach` of each start).
    ///
    /// Once few agents move, a sweep visits only the agents that moved in the sweep before and
    /// the candidates of a mover that overlapped it before or overlap it after its move. Any
    /// other agent would compute exactly the position it already has: its position is
    /// unchanged, and so is each push it receives (a candidate that moved without touching it
    /// pushed it neither time), so the result is the full Jacobi iteration's, bit for bit. In
    /// the jam of 10,000 agents a sweep after the first visits ~2,500 (~3,200 when every
    /// candidate of a mover was visited), a few dozen early in the jam.
    pub fn resolve(&mut self, agents: &mut Agents, sweep: &Sweep<'_>, team: &Team) {
        let Sweep {
            grid,
            start,
            reach,
            gathered,
            obstacles,
            sweeps,
        } = *sweep;
        let n = agents.len();
        self.sweeps_done = 0;
        if sweeps == 0 || n == 0 {
            return;
        }
        let max_r = agents.max_radius();
        self.slots(n);
        if !gathered {
            let (slots, count) = (
                Rows::new(&mut self.candidates, MAX_CONTACTS),
                Rows::new(&mut self.count, 1),
            );
            team.run(n, |_, r| {
                // SAFETY: the rows of the task's own chunk.
                let (slots, count) = unsafe { (slots.get(r.clone()), count.get(r.clone())) };
                for (i, (s, c)) in r.zip(slots.chunks_mut(MAX_CONTACTS).zip(count)) {
                    *c = gather(grid, start[i], i, reach, s);
                }
            });
        }
        // Stop once no agent moves by more than 0.5% of the largest radius.
        let tol_sq = (0.005 * max_r).powi(2);
        let walls = (!obstacles.is_empty()).then_some(obstacles);
        self.next.resize(n, Vec2::ZERO);
        for (mark, live) in self.mark.iter_mut().zip(&mut self.live) {
            mark.resize_with(n, AtomicU32::default);
            live.resize_with(n.div_ceil(CHUNK), AtomicU32::default);
        }

        // The first sweep visits everyone, and so does a sweep after one that changed more
        // than a quarter of the agents (marking them would cost more than it saves) or an
        // agent whose candidate list is full (the candidate relation, "within reach", is
        // symmetric except for a list cut at `MAX_CONTACTS`).
        let (mut all, mut changed) = (true, n);
        for _ in 0..sweeps {
            self.sweeps_done += 1;
            if self.stamp >= u32::MAX - 1 {
                self.mark
                    .iter_mut()
                    .chain(&mut self.live)
                    .flatten()
                    .for_each(|m| *m.get_mut() = 0);
                self.stamp = 0;
            }
            self.stamp += 1;
            let (s, cur, nxt) = (
                self.stamp,
                self.stamp as usize % 2,
                (self.stamp as usize + 1) % 2,
            );
            let marking = changed <= n / 4;
            let (moved, count_changed, full) = (
                AtomicBool::new(false),
                AtomicUsize::new(0),
                AtomicBool::new(false),
            );
            let (pos, cand, count) = (&agents.position, &self.candidates, &self.count);
            let radius = &agents.radius;
            let (mark, live) = (&self.mark, &self.live);
            let visits = |i: usize| all || mark[cur][i].load(Relaxed) == s;
            let next = Rows::new(&mut self.next, 1);
            team.run(n, |_, r| {
                if !all && live[cur][r.start / CHUNK].load(Relaxed) != s {
                    return;
                }
                // SAFETY: the rows of the task's own chunk.
                let next = unsafe { next.get(r.clone()) };
                let (mut any, mut m, mut full_list) = (false, 0, false);
                let mut list = [0; CHUNK];
                let k = visited(r.clone(), visits, &mut list);
                for &i in &list[..k] {
                    let (i, q) = (i as usize, &mut next[i as usize - r.start]);
                    let list = &cand[i * MAX_CONTACTS..i * MAX_CONTACTS + count[i] as usize];
                    let over;
                    (*q, over) = push(i, pos, agents, list, walls);
                    any |= (*q - pos[i]).length_squared() > tol_sq;
                    if !differs(*q, pos[i]) {
                        continue;
                    }
                    m += 1;
                    full_list |= list.len() >= MAX_CONTACTS;
                    if !marking {
                        continue;
                    }
                    // The agent itself, and the candidates whose push from it may change:
                    // those it overlapped before and those it overlaps now. (A candidate
                    // that moved in this sweep too marks itself.)
                    let touches = |(k, &j): (usize, &u32)| {
                        let (j, sum) = (j as usize, radius[i] + radius[j as usize]);
                        over >> k & 1 == 1 || (*q - pos[j]).length_squared() < sum * sum
                    };
                    let near = list.iter().enumerate().filter(|&c| touches(c));
                    for (_, &j) in std::iter::once((0, &(i as u32))).chain(near) {
                        let j = j as usize;
                        for flag in [&mark[nxt][j], &live[nxt][j / CHUNK]] {
                            // Read first: the chunks' flags share cache lines.
                            if flag.load(Relaxed) != s + 1 {
                                flag.store(s + 1, Relaxed);
                            }
                        }
                    }
                }
                if any {
                    moved.store(true, Relaxed);
                }
                if full_list {
                    full.store(true, Relaxed);
                }
                count_changed.fetch_add(m, Relaxed);
            });
            // `next` now holds every agent's new position: the visited ones were written, and
            // `next` held the positions from before the last sweep, in which the others did not
            // change (an agent that changed is visited). So the buffers swap, with no copy.
            std::mem::swap(&mut agents.position, &mut self.next);
            changed = count_changed.into_inner();
            if !moved.into_inner() || changed == 0 {
                break; // nothing overlaps (much) any more; the sparse case takes one sweep
            }
            all = !marking || full.into_inner();
        }
    }
}

/// The agents of chunk `r` that `visits`, gathered branch-free (a branch per agent would be
/// mispredicted as often as not).
#[inline]
fn visited(r: Range<usize>, visits: impl Fn(usize) -> bool, list: &mut [u32; CHUNK]) -> usize {
    let mut k = 0;
    for i in r {
        list[k] = i as u32;
        k += visits(i) as usize;
    }
    k
}

/// Agent `i`'s position after one sweep: pushed out of every candidate in `cand` it overlaps
/// (by its share of the overlap) and out of the obstacle edges; with the candidates it
/// overlapped, bit `k` for `cand[k]`.
#[inline]
fn push(
    i: usize,
    pos: &[Vec2],
    agents: &Agents,
    cand: &[u32],
    walls: Option<&Obstacles>,
) -> (Vec2, u32) {
    let (radius, resp) = (&agents.radius, &agents.responsibility);
    let p = pos[i];
    let mut correction = Vec2::ZERO;
    let mut over = 0;
    for (k, &j) in cand.iter().enumerate() {
        let j = j as usize;
        let d = p - pos[j];
        let sum = radius[i] + radius[j];
        let dist_sq = d.length_squared();
        if dist_sq < sum * sum {
            over |= 1 << k;
            let dist = dist_sq.sqrt();
            // Coincident agents separate along a direction fixed by their order.
            let normal = if dist > 1e-6 {
                d / dist
            } else if i < j {
                Vec2::X
            } else {
                -Vec2::X
            };
            correction += normal * (SEPARATION * sum - dist) * agents.share(i, j);
        }
    }
    let q = match walls {
        Some(o) if resp[i] > 0.0 => push_out(o, p + correction, radius[i]),
        _ => p + correction,
    };
    (q, over)
}

/// Whether two positions differ bit for bit (the exactness argument of [`Contacts::resolve`]
/// is about bits).
#[inline]
fn differs(q: Vec2, p: Vec2) -> bool {
    q.x.to_bits() != p.x.to_bits() || q.y.to_bits() != p.y.to_bits()
}

/// Agent `i`'s contact candidates: every other agent within `reach` of `p`, by index.
pub fn gather(grid: &Grid, p: Vec2, i: usize, reach: f32, slots: &mut [u32]) -> u8 {
    let mut k = 0;
    grid.for_each_within(p, reach, |j, _, _| {
        if j as usize != i && k < MAX_CONTACTS {
            slots[k] = j;
            k += 1;
        }
    });
    // By index: the pushes then add up in an order independent of the grid's cells.
    slots[..k].sort_unstable();
    k as u8
}

/// The same candidates taken from a neighbour list sorted by (squared distance, index) that
/// holds every agent within `reach` (squared: `reach_sq`) of the agent. They stay in the
/// list's order: like the index order of [`gather`], it does not depend on the grid's cells,
/// and a list cut at `MAX_CONTACTS` keeps the nearest.
pub fn gather_from(neighbours: &[(f32, u32)], reach_sq: f32, slots: &mut [u32]) -> u8 {
    let k = neighbours
        .partition_point(|&(d2, _)| d2 <= reach_sq)
        .min(MAX_CONTACTS);
    for (slot, &(_, j)) in slots.iter_mut().zip(&neighbours[..k]) {
        *slot = j;
    }
    k as u8
}

/// Moves a disc of radius `r` at `p` out of the obstacle edges it overlaps.
pub fn push_out(obstacles: &Obstacles, mut p: Vec2, r: f32) -> Vec2 {
    for e in 0..obstacles.point.len() {
        let (a, b) = (
            obstacles.point[e],
            obstacles.point[obstacles.next[e] as usize],
        );
        let d2 = segment_distance_sq(p, a, b);
        // Edges face right: only the side the agent is on (or on the edge itself) pushes.
        if d2 < r * r && (b - a).perp_dot(p - a) <= 0.0 {
            let ab = b - a;
            let t = ((p - a).dot(ab) / ab.length_squared().max(1e-12)).clamp(0.0, 1.0);
            let c = a + t * ab;
            let away = (p - c)
                .try_normalize()
                .unwrap_or(-ab.perp().normalize_or_zero());
            p = c + away * r;
        }
    }
    p
}
