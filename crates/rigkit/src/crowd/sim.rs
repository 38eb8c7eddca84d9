//! The simulation loop: grid, preferred velocities, model, fixed-step integration.
//!
//! Each pass reads the previous state and writes only the agent's own slot, so a step is
//! bit-identical whatever the number of threads. The passes are shared by a [`Team`] that
//! lives for the whole [`Sim::run`].

use glam::Vec2;
use std::ops::ControlFlow;

use super::agents::Agents;
use super::boids::{self, BoidsParams};
use super::contacts::{self, Contacts, MAX_CONTACTS};
use super::forces::{self, ForceParams};
use super::fov::Fov;
use super::grid::Grid;
use super::obstacles::Obstacles;
use super::orca::{self, OrcaParams};
use super::steering::{Steering, World};
use super::vision::Ring;
use super::vision_steer::{self, VisionParams};
use crate::threads::{Padded, Rows, Team, CHUNK};
use crate::{Error, Result};

/// How agents reconcile their preferred velocities with their neighbours.
#[derive(Clone, Debug, PartialEq)]
pub enum Model {
    /// Optimal reciprocal collision avoidance (RVO2).
    Orca(OrcaParams),
    /// Reynolds' boids.
    Boids(BoidsParams),
    /// Pairwise social forces.
    Forces(ForceParams),
    /// Synthetic vision ([`super::vision`]), steered by Ondřej et al. or Dutra et al.
    Vision(VisionParams),
}

impl Model {
    fn range(&self) -> f32 {
        match self {
            Model::Orca(p) => p.neighbour_dist,
            Model::Boids(p) => p.range(),
            Model::Forces(p) => p.range,
            Model::Vision(p) => p.range(),
        }
    }
}

/// Parameters of a simulation.
#[derive(Clone, Debug, PartialEq)]
pub struct SimParams {
    /// Fixed time step (s).
    pub dt: f32,
    /// The avoidance model.
    pub model: Model,
    /// The agents' field of view; `None` sees all around.
    pub fov: Option<Fov>,
    /// Worker threads; 1 runs on the calling thread.
    pub threads: usize,
    /// Deterministic perturbation of the preferred velocities that breaks the perfect
    /// symmetries where ORCA would otherwise deadlock (head-on pairs, crossing groups). Every
    /// agent turns to its right by the angle whose tangent is `keep_right` ÷ its preferred
    /// speed (so `keep_right` is the sideways m/s at that speed, less when it slows), and
    /// gets a jitter of up to `jitter` m/s from its id and the step number. A small
    /// `keep_right` (0.02) only breaks ties; a larger one (0.3 at 1.3 m/s) makes two
    /// opposite streams keep to their right and form lanes.
    pub keep_right: f32,
    /// Largest deterministic jitter of the preferred velocities, m/s (see `keep_right`).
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

pub use super::grid::Neighbourhood;

/// A crowd simulation: agents, obstacles and steering, stepped at a fixed time step.
pub struct Sim {
    /// The agents, in structure-of-arrays layout.
    pub agents: Agents,
    /// The static obstacles.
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
    /// One per member of the team.
    scratch: Vec<Padded<orca::Scratch>>,
    /// One vision ring per member of the team.
    rings: Vec<Padded<Ring>>,
    contacts: Contacts,
    start: Vec<Vec2>,
    /// The team's helpers (`threads - 1`); none for one thread.
    pool: Option<rayon::ThreadPool>,
    step: u64,
}

impl Sim {
    /// A simulation without agents; errors on a non-positive `dt`, zero threads or model range.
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
        // The calling thread is one of the team: the pool holds the others.
        let pool = if params.threads > 1 {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(params.threads - 1)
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
            scratch: Vec::new(),
            rings: Vec::new(),
            contacts: Contacts::default(),
            start: Vec::new(),
            pool,
            step: 0,
        })
    }

    /// The parameters it was made with.
    pub fn params(&self) -> &SimParams {
        &self.params
    }

    /// Steps run so far.
    pub fn step_count(&self) -> u64 {
        self.step
    }

    /// Simulated time, seconds (steps × dt).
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
    /// With more than one thread, the calling thread and the pool's form a team for the
    /// whole run: every pass of every step is shared without a hand-over to rayon.
    pub fn run(
        &mut self,
        steps: u64,
        mut each: impl FnMut(&Sim) -> ControlFlow<()> + Send,
    ) -> Result<()> {
        let pool = self.pool.take();
        let r = Team::with(pool.as_ref(), |team| {
            for _ in 0..steps {
                self.step_in(team)?;
                if each(self).is_break() {
                    break;
                }
            }
            Ok(())
        });
        self.pool = pool;
        r
    }

    fn step_in(&mut self, team: &Team) -> Result<()> {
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
        self.scratch.resize_with(team.members(), Padded::default);
        self.grid_and_preferred_velocities(team);

        self.new_velocity.resize(n, Vec2::ZERO);
        let dt = self.params.dt;
        let max_r = self.agents.max_radius();
        let max_v = self.agents.max_speed.iter().fold(0.0f32, |m, &s| m.max(s));
        // Contact candidates: agents within this of each start can touch it by the step's end.
        let contact_reach =
            (self.params.contact_sweeps > 0).then_some(2.5 * max_r + 2.0 * max_v * dt);
        let mut gathered = false;
        let agents = &self.agents;
        let grid = &self.grid;
        let obstacles = &self.obstacles;
        let fov = self.params.fov.as_ref();
        let scratch = Rows::new(&mut self.scratch, 1);
        // SAFETY (every `get` below): the rows of the task's own chunk, or its member's scratch.
        let scratch = |m: usize| unsafe { &mut scratch.get(m..m + 1)[0].0 };
        match &self.params.model {
            Model::Orca(p) => {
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
                    let out = Rows::new(&mut self.orca_out, 1);
                    let (slots, count) = (Rows::new(slots, MAX_CONTACTS), Rows::new(count, 1));
                    team.run(n, |m, r| {
                        let s = scratch(m);
                        // SAFETY: the rows of the task's own chunk.
                        let (out, slots, count) = unsafe {
                            (
                                out.get(r.clone()),
                                slots.get(r.clone()),
                                count.get(r.clone()),
                            )
                        };
                        let rows = out
                            .iter_mut()
                            .zip(slots.chunks_mut(MAX_CONTACTS))
                            .zip(count);
                        for (i, ((o, slots), c)) in r.zip(rows) {
                            *o = orca::velocity(&ctx, i, s);
                            *c = if reach_sq < s.covered_sq() {
                                contacts::gather_from(s.neighbours(), reach_sq, slots)
                            } else {
                                contacts::gather(grid, agents.position[i], i, reach, slots)
                            };
                        }
                    });
                    gathered = true;
                } else {
                    team.map(&mut self.orca_out, |m, i| {
                        orca::velocity(&ctx, i, scratch(m))
                    });
                }
            }
            Model::Boids(p) => {
                let nb = Neighbourhood { agents, grid, fov };
                team.map(&mut self.new_velocity, |m, i| {
                    let acc = boids::acceleration(&nb, i, p, scratch(m).neighbours());
                    (agents.velocity[i] + acc * dt).clamp_length_max(agents.max_speed[i])
                });
            }
            Model::Forces(p) => {
                let nb = Neighbourhood { agents, grid, fov };
                team.map(&mut self.new_velocity, |m, i| {
                    let acc = forces::acceleration(&nb, i, p, scratch(m).neighbours());
                    (agents.velocity[i] + acc * dt).clamp_length_max(agents.max_speed[i])
                });
            }
            Model::Vision(p) => {
                self.rings.resize_with(team.members(), Padded::default);
                let rings = Rows::new(&mut self.rings, 1);
                let ctx = vision_steer::Context {
                    scene: super::vision::Scene {
                        agents,
                        grid,
                        obstacles,
                        max_radius: max_r,
                    },
                    params: p,
                    dt,
                };
                team.map(&mut self.new_velocity, |m, i| {
                    // SAFETY: the member's own ring.
                    let ring = unsafe { &mut rings.get(m..m + 1)[0].0 };
                    vision_steer::velocity(&ctx, i, ring)
                });
            }
        }
        // Integrate: remember the starts, move, keep ORCA's search radii for the next step.
        self.start.resize(n, Vec2::ZERO);
        self.hint.resize(n, 0.0);
        let orca = matches!(self.params.model, Model::Orca(_));
        let (orca_out, new_velocity) = (&self.orca_out, &self.new_velocity);
        let start = Rows::new(&mut self.start, 1);
        let hint = Rows::new(&mut self.hint, 1);
        let position = Rows::new(&mut self.agents.position, 1);
        let velocity = Rows::new(&mut self.agents.velocity, 1);
        team.run(n, |_, r| {
            // SAFETY: the rows of the task's own chunk.
            let (s, h, p, v) = unsafe {
                (
                    start.get(r.clone()),
                    hint.get(r.clone()),
                    position.get(r.clone()),
                    velocity.get(r.clone()),
                )
            };
            for (k, i) in r.enumerate() {
                v[k] = if orca {
                    let (vel, radius) = orca_out[i];
                    h[k] = radius;
                    vel
                } else {
                    new_velocity[i]
                };
                s[k] = p[k];
                p[k] += v[k] * dt;
            }
        });
        if let Some(reach) = contact_reach {
            let sweeps = self.params.contact_sweeps;
            let sweep = contacts::Sweep {
                grid: &self.grid,
                start: &self.start,
                reach,
                gathered,
                obstacles: &self.obstacles,
                sweeps,
            };
            self.contacts.resolve(&mut self.agents, &sweep, team);
            // The velocity is what the agent actually did: ORCA's next half-planes must see it.
            let (position, start) = (&self.agents.position, &self.start);
            team.map(&mut self.agents.velocity, |_, i| {
                (position[i] - start[i]) / dt
            });
        }
        self.step += 1;
        Ok(())
    }

    /// Rebuilds the grid and computes the preferred velocities in one pass: the build is the
    /// pass's first chunk, one thread's sequential counting sort while the others steer
    /// (steering does not read the grid).
    fn grid_and_preferred_velocities(&mut self, team: &Team) {
        let n = self.agents.len();
        let world = World {
            agents: &self.agents,
            obstacles: &self.obstacles,
            time: self.time(),
            dt: self.params.dt,
        };
        let (keep_right, jitter, step) = (self.params.keep_right, self.params.jitter, self.step);
        let steering = &self.steering;
        let range = self.params.model.range();
        let grid = Rows::new(std::slice::from_mut(&mut self.grid), 1);
        self.new_velocity.resize(n, Vec2::ZERO);
        let out = Rows::new(&mut self.new_velocity, 1);
        team.run(CHUNK + n, |_, r| {
            if r.start == 0 {
                // Cells as wide as the search range: a query touches the 3 × 3 block around
                // the agent at most, fewer once the k nearest shrink the radius (empty cells
                // cost a hash each).
                // SAFETY: only chunk 0 touches the grid.
                unsafe { &mut grid.get(0..1)[0] }.build(&world.agents.position, range);
                return;
            }
            let r = r.start - CHUNK..r.end - CHUNK;
            // SAFETY: the rows of the task's own chunk (shifted past the grid's chunk 0).
            for (i, o) in r.clone().zip(unsafe { out.get(r) }) {
                let mut v =
                    steering[world.agents.steering[i] as usize].preferred_velocity(&world, i);
                if world.agents.responsibility[i] > 0.0 {
                    // (a moving obstacle keeps its course exactly)
                    let speed = world.agents.pref_speed[i];
                    if keep_right != 0.0 && speed > 0.0 {
                        // A fixed angle, not a fixed offset: the bias fades as the agent slows
                        // to its goal, where an offset would keep it circling.
                        v += v.perp() * (-keep_right / speed);
                    }
                    if jitter != 0.0 {
                        let h = hash(world.agents.id[i] as u64, step);
                        // Uniform in the square [-jitter, jitter]²: cheaper than an angle, as good.
                        let unit = |bits: u64| (bits & 0xFFFF) as f32 / 32768.0 - 1.0;
                        v += Vec2::new(unit(h), unit(h >> 16)) * jitter;
                    }
                }
                *o = v;
            }
        });
        // Every slot was written: the old preferred velocities become the buffer.
        std::mem::swap(&mut self.agents.pref_velocity, &mut self.new_velocity);
    }
}

/// SplitMix64 of the pair: a reproducible pseudo-random number per agent and step.
fn hash(a: u64, b: u64) -> u64 {
    let mut z = a.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ b.wrapping_add(0xD1B5_4A32_D192_ED03);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}
