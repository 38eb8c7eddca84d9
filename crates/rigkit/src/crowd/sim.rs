//! The simulation loop: grid, preferred velocities, model, fixed-step integration.
//!
//! Each pass reads the previous state and writes only the agent's own slot, so a step is
//! bit-identical whatever the number of threads. Parallel passes hand rayon a few large chunks
//! per thread: workers find work at once or go to sleep, they do not spin on tiny tasks (an
//! oversubscribed machine then loses no time to busy-waiting).

use glam::Vec2;
use rayon::prelude::*;
use std::ops::ControlFlow;

use super::agents::Agents;
use super::boids::{self, BoidsParams};
use super::contacts::{self, Contacts};
use super::forces::{self, ForceParams};
use super::fov::{self, Fov};
use super::grid::{Grid, Neighbour};
use super::obstacles::Obstacles;
use super::orca::{self, OrcaParams};
use super::steering::{Steering, World};
use crate::{Error, Result};

#[derive(Clone, Debug, PartialEq)]
pub enum Model {
    Orca(OrcaParams),
    Boids(BoidsParams),
    Forces(ForceParams),
}

impl Model {
    fn range(&self) -> f32 {
        match self {
            Model::Orca(p) => p.neighbour_dist,
            Model::Boids(p) => p.range(),
            Model::Forces(p) => p.range,
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct SimParams {
    /// Fixed time step (s).
    pub dt: f32,
    pub model: Model,
    pub fov: Option<Fov>,
    /// Worker threads; 1 runs on the calling thread.
    pub threads: usize,
    /// Deterministic perturbation of the preferred velocities (m/s) that breaks the perfect
    /// symmetries where ORCA would otherwise deadlock (head-on pairs, crossing groups). Every
    /// agent turns the same small angle to its right and gets a tiny jitter from its id and
    /// the step number.
    pub keep_right: f32,
    pub jitter: f32,
    /// Jacobi sweeps projecting overlapping agents apart after each step (0: the model alone).
    pub contact_sweeps: usize,
}

impl Default for SimParams {
    fn default() -> Self {
        SimParams {
            dt: 0.25,
            model: Model::Orca(OrcaParams::default()),
            fov: None,
            threads: 1,
            keep_right: 0.0,
            jitter: 0.0,
            contact_sweeps: 0,
        }
    }
}

/// What the boids and force models read: the agents, the grid over them, the field of view.
pub struct Neighbourhood<'a> {
    pub agents: &'a Agents,
    pub grid: &'a Grid,
    pub fov: Option<&'a Fov>,
}

impl Neighbourhood<'_> {
    /// The nearest `k` visible neighbours of agent `i` within `range`.
    pub fn neighbours(&self, i: usize, range: f32, k: usize, out: &mut Vec<Neighbour>) {
        let a = self.agents;
        let p = a.position[i];
        let h = fov::heading(a.velocity[i], a.pref_velocity[i]);
        self.grid.k_nearest(
            p,
            range,
            k,
            0.0,
            |j, q, d2| j as usize != i && self.fov.is_none_or(|f| f.sees(p, h, q, d2)),
            out,
        );
    }
}

pub struct Sim {
    pub agents: Agents,
    pub obstacles: Obstacles,
    /// Steering programs; `agents.steering[i]` indexes this table.
    pub steering: Vec<Steering>,
    params: SimParams,
    grid: Grid,
    new_velocity: Vec<Vec2>,
    /// ORCA's velocities with each agent's next search radius ([`orca::velocity`]), by index:
    /// after a removal the hints are stale for a step, which costs time, not exactness.
    orca_out: Vec<(Vec2, f32)>,
    hint: Vec<f32>,
    scratch: orca::Scratch,
    contacts: Contacts,
    start: Vec<Vec2>,
    pool: Option<rayon::ThreadPool>,
    step: u64,
}

/// Agents per parallel task: big enough that scheduling is negligible.
pub(crate) const CHUNK: usize = 256;

impl Sim {
    pub fn new(params: SimParams) -> Result<Sim> {
        if !(params.dt > 0.0 && params.dt.is_finite()) {
            return Err(Error::invalid(
                "dt",
                format!("must be positive, got {}", params.dt),
            ));
        }
        if params.threads == 0 {
            return Err(Error::invalid("threads", "must be at least 1"));
        }
        let range = params.model.range();
        if !(range > 0.0 && range.is_finite()) {
            return Err(Error::invalid(
                "model range",
                format!("must be positive, got {range}"),
            ));
        }
        let pool = if params.threads > 1 {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(params.threads)
                .build()
                .map_err(|e| Error::invalid("threads", e.to_string()))?;
            Some(pool)
        } else {
            None
        };
        Ok(Sim {
            agents: Agents::default(),
            obstacles: Obstacles::default(),
            steering: vec![Steering::default()],
            params,
            grid: Grid::default(),
            new_velocity: Vec::new(),
            orca_out: Vec::new(),
            hint: Vec::new(),
            scratch: orca::Scratch::default(),
            contacts: Contacts::default(),
            start: Vec::new(),
            pool,
            step: 0,
        })
    }

    pub fn params(&self) -> &SimParams {
        &self.params
    }

    pub fn step_count(&self) -> u64 {
        self.step
    }

    pub fn time(&self) -> f32 {
        self.step as f32 * self.params.dt
    }

    /// Contact sweeps the last step took (0 without the contact pass).
    pub fn contact_sweeps_done(&self) -> usize {
        self.contacts.sweeps_done()
    }

    /// The grid as built at the start of the last step.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// Advances one time step ([`Sim::run`] for many).
    pub fn step(&mut self) -> Result<()> {
        self.run(1, |_| ControlFlow::Continue(()))
    }

    /// Advances up to `steps` time steps, calling `each` after every one (to record or report);
    /// `each` returning `Break` ends the run after that step.
    ///
    /// With a pool, all the steps run inside it: one hand-over from the calling thread per run
    /// instead of one per step (on the 2-vCPU development VM the two measured the same,
    /// docs/bench/crowd.md).
    pub fn run(&mut self, steps: u64, mut each: impl FnMut(&Sim) -> ControlFlow<()> + Send) -> Result<()> {
        let pool = self.pool.take();
        let mut all = |sim: &mut Sim, p: Option<&rayon::ThreadPool>| {
            for _ in 0..steps {
                sim.step_in(p)?;
                if each(sim).is_break() {
                    break;
                }
            }
            Ok(())
        };
        let r = match &pool {
            Some(p) => p.install(|| all(self, Some(p))),
            None => all(self, None),
        };
        self.pool = pool;
        r
    }

    fn step_in(&mut self, pool: Option<&rayon::ThreadPool>) -> Result<()> {
        let n = self.agents.len();
        if let Some(&bad) = self
            .agents
            .steering
            .iter()
            .find(|&&s| s as usize >= self.steering.len())
        {
            return Err(Error::invalid(
                "agent.steering",
                format!("program {bad} does not exist"),
            ));
        }
        let range = self.params.model.range();
        // Cells as wide as the search range: a query touches the 3 × 3 block around the agent
        // at most, fewer once the k nearest shrink the radius (empty cells cost a hash each).
        self.grid.build(&self.agents.position, range);
        self.preferred_velocities(pool);

        self.new_velocity.resize(n, Vec2::ZERO);
        let dt = self.params.dt;
        let mut out = std::mem::take(&mut self.new_velocity);
        // Contact candidates: agents within this of each start can touch it by the step's end.
        let contact_reach = (self.params.contact_sweeps > 0).then(|| {
            let max_v = self.agents.max_speed.iter().fold(0.0f32, |m, &s| m.max(s));
            2.5 * self.agents.max_radius() + 2.0 * max_v * dt
        });
        let mut gathered = false;
        {
            let agents = &self.agents;
            let grid = &self.grid;
            let obstacles = &self.obstacles;
            let fov = self.params.fov.as_ref();
            match &self.params.model {
                Model::Orca(p) => {
                    let max_r = agents.max_radius();
                    let max_v = agents.max_speed.iter().fold(0.0f32, |m, &s| m.max(s));
                    let contact = 2.0 * max_r + 2.0 * max_v * dt;
                    let ctx = orca::Context {
                        agents,
                        grid,
                        obstacles,
                        params: p,
                        fov,
                        dt,
                        contact_sq: contact * contact,
                        hint: &self.hint,
                        slack: 0.2 * max_v * dt,
                    };
                    self.orca_out.resize(n, (Vec2::ZERO, 0.0));
                    if let Some(reach) = contact_reach {
                        // One neighbour query for both: the contact candidates come from ORCA's
                        // list when it provably holds everyone within reach, else from the grid.
                        let reach_sq = reach * reach;
                        let (slots, count) = self.contacts.slots(n);
                        run_with_slots(
                            pool,
                            &mut self.orca_out,
                            slots,
                            count,
                            &mut self.scratch,
                            |i, s, slots| {
                                let out = orca::velocity(&ctx, i, s);
                                let found = if reach_sq < s.covered_sq() {
                                    contacts::gather_from(s.neighbours(), reach_sq, slots)
                                } else {
                                    contacts::gather(grid, agents.position[i], i, reach, slots)
                                };
                                (out, found)
                            },
                        );
                        gathered = true;
                    } else {
                        run(pool, &mut self.orca_out, &mut self.scratch, |i, s| {
                            orca::velocity(&ctx, i, s)
                        });
                    }
                    self.hint.resize(n, 0.0);
                    for ((o, h), &(v, r)) in out.iter_mut().zip(&mut self.hint).zip(&self.orca_out)
                    {
                        (*o, *h) = (v, r);
                    }
                }
                Model::Boids(p) => {
                    let nb = Neighbourhood { agents, grid, fov };
                    run(pool, &mut out, &mut self.scratch, |i, s| {
                        let acc = boids::acceleration(&nb, i, p, s.neighbours());
                        (agents.velocity[i] + acc * dt).clamp_length_max(agents.max_speed[i])
                    });
                }
                Model::Forces(p) => {
                    let nb = Neighbourhood { agents, grid, fov };
                    run(pool, &mut out, &mut self.scratch, |i, s| {
                        let acc = forces::acceleration(&nb, i, p, s.neighbours());
                        (agents.velocity[i] + acc * dt).clamp_length_max(agents.max_speed[i])
                    });
                }
            }
        }
        self.start.clear();
        self.start.extend_from_slice(&self.agents.position);
        for i in 0..n {
            let v = out[i];
            self.agents.velocity[i] = v;
            self.agents.position[i] += v * dt;
        }
        if let Some(reach) = contact_reach {
            let sweeps = self.params.contact_sweeps;
            self.contacts.resolve(
                &mut self.agents,
                &self.grid,
                &self.start,
                reach,
                gathered,
                &self.obstacles,
                sweeps,
                pool,
            );
            // The velocity is what the agent actually did: ORCA's next half-planes must see it.
            for i in 0..n {
                self.agents.velocity[i] = (self.agents.position[i] - self.start[i]) / dt;
            }
        }
        self.new_velocity = out;
        self.step += 1;
        Ok(())
    }

    fn preferred_velocities(&mut self, pool: Option<&rayon::ThreadPool>) {
        let world = World {
            agents: &self.agents,
            obstacles: &self.obstacles,
            time: self.time(),
            dt: self.params.dt,
        };
        let (keep_right, jitter, step) = (self.params.keep_right, self.params.jitter, self.step);
        let steering = &self.steering;
        let mut out = std::mem::take(&mut self.new_velocity);
        out.resize(self.agents.len(), Vec2::ZERO);
        run(pool, &mut out, &mut self.scratch, |i, _| {
            let mut v = steering[world.agents.steering[i] as usize].preferred_velocity(&world, i);
            if world.agents.responsibility[i] <= 0.0 {
                return v; // a moving obstacle keeps its course exactly
            }
            if keep_right != 0.0 {
                v += v.normalize_or_zero().perp() * -keep_right;
            }
            if jitter != 0.0 {
                let h = hash(world.agents.id[i] as u64, step);
                // Uniform in the square [-jitter, jitter]²: cheaper than an angle, as good.
                let unit = |bits: u64| (bits & 0xFFFF) as f32 / 32768.0 - 1.0;
                v += Vec2::new(unit(h), unit(h >> 16)) * jitter;
            }
            v
        });
        self.agents.pref_velocity.copy_from_slice(&out);
        self.new_velocity = out;
    }
}

/// SplitMix64 of the pair: a reproducible pseudo-random number per agent and step.
fn hash(a: u64, b: u64) -> u64 {
    let mut z = a.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ b.wrapping_add(0xD1B5_4A32_D192_ED03);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// `(out[i], count[i]) = f(i, scratch, slots of i)` for every agent, the slots `slots.len() /
/// out.len()` wide, in parallel chunks when a pool exists.
fn run_with_slots<T: Send, F>(
    pool: Option<&rayon::ThreadPool>,
    out: &mut [T],
    slots: &mut [u32],
    count: &mut [u8],
    scratch: &mut orca::Scratch,
    f: F,
) where
    F: Fn(usize, &mut orca::Scratch, &mut [u32]) -> (T, u8) + Sync,
{
    let width = slots.len() / out.len().max(1);
    let fill =
        |c: usize, out: &mut [T], slots: &mut [u32], count: &mut [u8], s: &mut orca::Scratch| {
            let rows = out.iter_mut().zip(slots.chunks_mut(width)).zip(count);
            for (k, ((o, slot), n)) in rows.enumerate() {
                (*o, *n) = f(c * CHUNK + k, s, slot);
            }
        };
    match pool {
        None => fill(0, out, slots, count, scratch),
        Some(pool) => pool.install(|| {
            out.par_chunks_mut(CHUNK)
                .zip(slots.par_chunks_mut(CHUNK * width))
                .zip(count.par_chunks_mut(CHUNK))
                .enumerate()
                .for_each_init(orca::Scratch::default, |s, (c, ((o, sl), n))| {
                    fill(c, o, sl, n, s)
                })
        }),
    }
}

/// `out[i] = f(i, scratch)` for every agent, in parallel chunks when a pool exists.
fn run<T: Send, F>(
    pool: Option<&rayon::ThreadPool>,
    out: &mut [T],
    scratch: &mut orca::Scratch,
    f: F,
) where
    F: Fn(usize, &mut orca::Scratch) -> T + Sync,
{
    match pool {
        None => {
            for (i, o) in out.iter_mut().enumerate() {
                *o = f(i, scratch);
            }
        }
        Some(pool) => pool.install(|| {
            out.par_chunks_mut(CHUNK).enumerate().for_each_init(
                orca::Scratch::default,
                |s, (c, chunk)| {
                    for (k, o) in chunk.iter_mut().enumerate() {
                        *o = f(c * CHUNK + k, s);
                    }
                },
            )
        }),
    }
}
