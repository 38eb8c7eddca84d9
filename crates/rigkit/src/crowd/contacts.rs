//! Conservative integration: after the agents move, overlaps left by the model (ORCA's 3D
//! fallback in a jam, a force model's finite stiffness) are projected apart, a few Jacobi
//! sweeps over the pairs in contact, and agents are pushed out of obstacle edges.
//!
//! Every sweep reads the previous positions and writes each agent's own, so the result does
//! not depend on the thread count. The share of each push follows the avoidance
//! responsibilities: a moving obstacle (responsibility 0) is never pushed.

use glam::Vec2;
use rayon::prelude::*;

use super::agents::Agents;
use super::grid::Grid;
use super::obstacles::{segment_distance_sq, Obstacles};

/// Candidates per agent: more bodies than this cannot touch a disc without overlapping each
/// other heavily.
pub const MAX_CONTACTS: usize = 24;

/// Overlapping pairs are pushed to this multiple of the sum of radii: overshooting a little
/// leaves room for the neighbours' pushes of the same sweep.
const SEPARATION: f32 = 1.02;

#[derive(Default)]
pub struct Contacts {
    candidates: Vec<u32>,
    count: Vec<u8>,
    buffer: Vec<Vec2>,
    /// Agents the next sweep evaluates, their new positions, the agents the last sweep moved.
    active: Vec<u32>,
    next: Vec<Vec2>,
    changed: Vec<u32>,
    /// `mark[i] == stamp`: agent `i` is already in `active`.
    mark: Vec<u32>,
    stamp: u32,
    sweeps_done: usize,
}

/// Below this many active agents a sweep runs on one thread: waking a second costs more.
const PARALLEL_SWEEP: usize = 4 * super::sim::CHUNK;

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
    /// Once few agents move, a sweep visits only the agents whose own or whose candidates'
    /// positions changed in the sweep before. The others would compute exactly the position
    /// they already have (a sweep is a function of those positions alone), so the result is
    /// the full Jacobi iteration's, bit for bit; in a jam ~3,000 of 10,000 agents are still
    /// moving after the first sweep, a few dozen early in the jam.
    #[allow(clippy::too_many_arguments)]
    pub fn resolve(
        &mut self,
        agents: &mut Agents,
        grid: &Grid,
        start: &[Vec2],
        reach: f32,
        gathered: bool,
        obstacles: &Obstacles,
        sweeps: usize,
        pool: Option<&rayon::ThreadPool>,
    ) {
        let n = agents.len();
        self.sweeps_done = 0;
        if sweeps == 0 || n == 0 {
            return;
        }
        let max_r = agents.max_radius();
        self.slots(n);
        self.buffer.resize(n, Vec2::ZERO);
        if !gathered {
            par_each(
                pool,
                &mut self.candidates,
                &mut self.count,
                MAX_CONTACTS,
                |i, slots| gather(grid, start[i], i, reach, slots),
            );
        }
        // Stop once no agent moves by more than 0.5% of the largest radius.
        let tol_sq = (0.005 * max_r).powi(2);
        let walls = (!obstacles.is_empty()).then_some(obstacles);

        // A full sweep (everyone, in parallel) while many agents move, active-set sweeps once
        // few do: the active set's bookkeeping runs on one thread, so with a pool it pays
        // only for smaller sets. Both give the same bits.
        let full_above = if pool.is_some() { n / 16 } else { n / 4 };
        // After an active-set sweep, and after a full one below the threshold, `self.changed`
        // lists the agents the sweep changed.
        let mut changed = n;
        for _ in 0..sweeps {
            self.sweeps_done += 1;
            let full = changed > full_above;
            if !full {
                self.collect_active(n);
            }
            let (cand, count, pos) = (&self.candidates, &self.count, &agents.position);
            let moved;
            if full {
                (moved, changed) = par_map(pool, &mut self.buffer, |i| {
                    let q = push(i, pos, agents, cand, count, walls);
                    (
                        q,
                        (q - pos[i]).length_squared() > tol_sq,
                        differs(q, pos[i]),
                    )
                });
                std::mem::swap(&mut agents.position, &mut self.buffer);
                if moved && 0 < changed && changed <= full_above {
                    let moves = (0..n as u32).zip(agents.position.iter().zip(&self.buffer));
                    collect_changed(&mut self.changed, moves);
                }
            } else {
                let (active, next) = (&self.active, &mut self.next);
                next.resize(active.len(), Vec2::ZERO);
                let eval = |k: usize| {
                    let i = active[k] as usize;
                    let q = push(i, pos, agents, cand, count, walls);
                    (q, (q - pos[i]).length_squared() > tol_sq, false)
                };
                (moved, _) = match pool {
                    Some(_) if active.len() >= PARALLEL_SWEEP => par_map(pool, next, eval),
                    _ => par_map(None, next, eval),
                };
                let pos = &agents.position;
                let moves = active
                    .iter()
                    .zip(next.iter())
                    .map(|(&i, q)| (i, (q, &pos[i as usize])));
                collect_changed(&mut self.changed, moves);
                for (&i, &q) in self.active.iter().zip(&self.next) {
                    agents.position[i as usize] = q;
                }
                changed = self.changed.len();
            }
            if !moved || changed == 0 {
                break; // nothing overlaps (much) any more; the sparse case takes one sweep
            }
        }
    }

    /// Fills `active` with the agents the next sweep must evaluate: those that changed and
    /// their candidates. An agent's candidates are the agents within `reach`, a symmetric
    /// relation, except for a list cut at `MAX_CONTACTS`: when a
    /// changed agent's list is full, everyone is evaluated.
    fn collect_active(&mut self, n: usize) {
        self.active.clear();
        self.mark.resize(n, 0);
        if self
            .changed
            .iter()
            .any(|&i| self.count[i as usize] as usize >= MAX_CONTACTS)
        {
            self.active.extend(0..n as u32);
            return;
        }
        self.stamp = self.stamp.wrapping_add(1);
        if self.stamp == 0 {
            self.mark.fill(0);
            self.stamp = 1;
        }
        for &i in &self.changed {
            let i = i as usize;
            let list =
                &self.candidates[i * MAX_CONTACTS..i * MAX_CONTACTS + self.count[i] as usize];
            for &j in std::iter::once(&(i as u32)).chain(list) {
                if self.mark[j as usize] != self.stamp {
                    self.mark[j as usize] = self.stamp;
                    self.active.push(j);
                }
            }
        }
    }
}

/// Agent `i`'s position after one sweep: pushed out of every candidate it overlaps (by its
/// share of the overlap) and out of the obstacle edges.
#[inline]
fn push(
    i: usize,
    pos: &[Vec2],
    agents: &Agents,
    cand: &[u32],
    count: &[u8],
    walls: Option<&Obstacles>,
) -> Vec2 {
    let (radius, resp) = (&agents.radius, &agents.responsibility);
    let p = pos[i];
    let mut correction = Vec2::ZERO;
    for &j in &cand[i * MAX_CONTACTS..i * MAX_CONTACTS + count[i] as usize] {
        let j = j as usize;
        let d = p - pos[j];
        let sum = radius[i] + radius[j];
        let dist_sq = d.length_squared();
        if dist_sq < sum * sum {
            let dist = dist_sq.sqrt();
            // Coincident agents separate along a direction fixed by their order.
            let normal = if dist > 1e-6 {
                d / dist
            } else if i < j {
                Vec2::X
            } else {
                -Vec2::X
            };
            let (ri, rj) = (resp[i], resp[j]);
            let share = if ri + rj > 0.0 { ri / (ri + rj) } else { 0.5 };
            correction += normal * (SEPARATION * sum - dist) * share;
        }
    }
    match walls {
        Some(o) if resp[i] > 0.0 => push_out(o, p + correction, radius[i]),
        _ => p + correction,
    }
}

/// Whether two positions differ bit for bit (the exactness argument of [`Contacts::resolve`]
/// is about bits).
#[inline]
fn differs(q: Vec2, p: Vec2) -> bool {
    q.x.to_bits() != p.x.to_bits() || q.y.to_bits() != p.y.to_bits()
}

/// `changed` = the agents whose new position differs from the old one, collected branch-free
/// (a branch per agent would be mispredicted as often as not).
fn collect_changed<'a>(
    changed: &mut Vec<u32>,
    moves: impl ExactSizeIterator<Item = (u32, (&'a Vec2, &'a Vec2))>,
) {
    changed.resize(moves.len(), 0);
    let mut m = 0;
    for (i, (q, p)) in moves {
        changed[m] = i;
        m += differs(*q, *p) as usize;
    }
    changed.truncate(m);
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

/// The same candidates taken from a neighbour list (squared distance, index) that holds every
/// agent within `reach` (squared: `reach_sq`) of the agent.
pub fn gather_from(neighbours: &[(f32, u32)], reach_sq: f32, slots: &mut [u32]) -> u8 {
    let mut k = 0;
    for &(d2, j) in neighbours {
        if d2 <= reach_sq && k < MAX_CONTACTS {
            slots[k] = j;
            k += 1;
        }
    }
    slots[..k].sort_unstable();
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

/// `out[i] = f(i).0` for every agent; whether any `f(i).1` holds and how many `f(i).2` do
/// (the checks are part of the parallel pass: a sequential scan between sweeps would cap the
/// speed-up).
fn par_map(
    pool: Option<&rayon::ThreadPool>,
    out: &mut [Vec2],
    f: impl Fn(usize) -> (Vec2, bool, bool) + Sync,
) -> (bool, usize) {
    let chunk = super::sim::CHUNK;
    let fill = |c: usize, part: &mut [Vec2]| {
        let (mut any, mut count) = (false, 0);
        for (k, o) in part.iter_mut().enumerate() {
            let (v, flag, counted) = f(c * chunk + k);
            *o = v;
            any |= flag;
            count += counted as usize;
        }
        (any, count)
    };
    match pool {
        None => fill(0, out),
        Some(pool) => pool.install(|| {
            out.par_chunks_mut(chunk)
                .enumerate()
                .map(|(c, part)| fill(c, part))
                .reduce(|| (false, 0), |a, b| (a.0 || b.0, a.1 + b.1))
        }),
    }
}

fn par_each(
    pool: Option<&rayon::ThreadPool>,
    slots: &mut [u32],
    count: &mut [u8],
    width: usize,
    f: impl Fn(usize, &mut [u32]) -> u8 + Sync,
) {
    let chunk = super::sim::CHUNK;
    match pool {
        None => slots
            .chunks_mut(width)
            .zip(count.iter_mut())
            .enumerate()
            .for_each(|(i, (s, c))| *c = f(i, s)),
        Some(pool) => pool.install(|| {
            slots
                .par_chunks_mut(width * chunk)
                .zip(count.par_chunks_mut(chunk))
                .enumerate()
                .for_each(|(b, (s, c))| {
                    for (k, (s, c)) in s.chunks_mut(width).zip(c.iter_mut()).enumerate() {
                        *c = f(b * chunk + k, s);
                    }
                })
        }),
    }
}
