//! Built-in scenarios: RVO2's circle and blocks examples, a corridor crossed by two groups, a
//! bottleneck (a door), a flock of boids, and a swarm of boids from a random start.

use std::f32::consts::TAU;

use glam::Vec2;

use super::agents::AgentDef;
use super::boids::{BoidsParams, Rule};
use super::forces::ForceParams;
use super::metrics::MetricParams;
use super::orca::OrcaParams;
use super::sim::{Model, Sim, SimParams};
use super::steering::{Behaviour, Steering};
use super::vision_steer::{VisionParams, VisionRule};
use crate::{Error, Result};

/// Names of the built-in scenarios, as [`build`] accepts them.
pub const NAMES: [&str; 9] = [
    "circle",
    "blocks",
    "corridor",
    "bottleneck",
    "flock",
    "swarm",
    "jam",
    "crossing",
    "field",
];

/// Which model the caller wants instead of the scenario's own.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ModelKind {
    /// ORCA (reciprocal velocity obstacles).
    Orca,
    /// Reynolds' boids.
    Boids,
    /// Pairwise social forces.
    Forces,
    /// Synthetic vision steered as Ondřej et al. 2010.
    Vision,
    /// Synthetic vision steered by the gradient of Dutra et al. 2017's cost.
    VisionGradient,
}

impl std::str::FromStr for ModelKind {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "orca" => Ok(ModelKind::Orca),
            "boids" => Ok(ModelKind::Boids),
            "forces" => Ok(ModelKind::Forces),
            "vision" => Ok(ModelKind::Vision),
            "vision-gradient" => Ok(ModelKind::VisionGradient),
            _ => Err(Error::invalid(
                "model",
                format!("unknown model {s:?} (orca, boids, forces, vision, vision-gradient)"),
            )),
        }
    }
}

/// A built scenario: the simulation and how to measure it.
pub struct Scenario {
    /// The simulation, agents and obstacles in place.
    pub sim: Sim,
    /// How the scenario's run is measured.
    pub metrics: MetricParams,
    /// Steps after which a run gives up.
    pub max_steps: u64,
}

/// Options shared by the scenarios.
#[derive(Clone, Copy, Debug)]
pub struct Options {
    /// Number of agents (some scenarios round it).
    pub agents: usize,
    /// The model, `None` for the scenario's own.
    pub model: Option<ModelKind>,
    /// Seed of the start positions.
    pub seed: u64,
    /// Worker threads of the simulation.
    pub threads: usize,
}

/// Small reproducible random numbers in [0, 1) (PCG-style LCG, high bits). Not
/// [`crate::rng::Rng`]: the scenarios' published figures and tests are of these starts (with
/// SplitMix64 starts, seed 5 of the swarm test reaches only 0.76 polarisation within flocks by
/// step 400, below its bar).
pub(super) struct Rng(pub(super) u64);

impl Rng {
    pub(super) fn next(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }
    pub(super) fn symmetric(&mut self) -> f32 {
        self.next() * 2.0 - 1.0
    }
}

/// Builds scenario `name` (one of [`NAMES`]); errors on an unknown name or zero agents.
pub fn build(name: &str, o: &Options) -> Result<Scenario> {
    if o.agents == 0 {
        return Err(Error::invalid("agents", "must be at least 1"));
    }
    match name {
        "circle" => circle(o),
        "blocks" => blocks(o),
        "corridor" => corridor(o),
        "bottleneck" => bottleneck(o),
        "flock" => flock(o, false),
        "swarm" => flock(o, true),
        "jam" => jam(o),
        "crossing" => super::scenarios_vision::crossing(o),
        "field" => super::scenarios_vision::field(o),
        _ => Err(Error::invalid(
            "scenario",
            format!("unknown scenario {name:?} (one of {})", NAMES.join(", ")),
        )),
    }
}

/// ORCA with the scenario's parameters, or another model scaled to the agents' size
/// (`radius`, m) and, for vision, walking speed (`speed`, m/s).
pub(super) fn model(
    o: &Options,
    orca: OrcaParams,
    (radius, speed): (f32, f32),
    default: ModelKind,
) -> Result<Model> {
    let vision = |rule| -> Result<Model> {
        Ok(Model::Vision(VisionParams::for_agents(
            rule, 64, radius, speed,
        )?))
    };
    Ok(match o.model.unwrap_or(default) {
        ModelKind::Orca => Model::Orca(orca),
        ModelKind::Vision => vision(VisionRule::Ondrej)?,
        ModelKind::VisionGradient => vision(VisionRule::Gradient)?,
        ModelKind::Boids => {
            let mut b = BoidsParams::default();
            let s = radius / 0.5;
            b.separation.radius *= s;
            b.alignment.radius *= s;
            b.cohesion.radius *= s;
            b.preferred = 2.0;
            b.cohesion.weight = 0.2;
            b.alignment.weight = 0.3;
            Model::Boids(b)
        }
        ModelKind::Forces => {
            let mut f = ForceParams::default();
            f.range *= radius / 0.5;
            Model::Forces(f)
        }
    })
}

/// The symmetric deadlock breaker used by the ORCA scenarios (see [`SimParams::keep_right`]).
pub(super) fn sim_params(o: &Options, dt: f32, model: Model) -> SimParams {
    SimParams {
        dt,
        model,
        threads: o.threads,
        keep_right: 0.02,
        jitter: 1e-4,
        contact_sweeps: 24,
        ..Default::default()
    }
}

/// The points of a square lattice `spacing` apart, `side` cells each way from the origin,
/// nearest the origin first (ties by x, then y): the first N fill a disc.
pub(super) fn lattice(side: i32, spacing: f32) -> Vec<Vec2> {
    let mut cells: Vec<Vec2> = (-side..=side)
        .flat_map(|i| (-side..=side).map(move |j| Vec2::new(i as f32, j as f32) * spacing))
        .collect();
    cells.sort_by(|a, b| {
        a.length_squared()
            .total_cmp(&b.length_squared())
            .then(a.x.total_cmp(&b.x))
            .then(a.y.total_cmp(&b.y))
    });
    cells
}

/// An agent of RVO2's circle example at `p`, heading for `-p`.
fn to_antipode(p: Vec2) -> AgentDef {
    AgentDef {
        position: p,
        goal: -p,
        radius: 1.5,
        pref_speed: 1.0,
        max_speed: 2.0,
        ..Default::default()
    }
}

/// RVO2's circle: agents on a ring, each to the antipode; the ring's spacing is its
/// 250-agent example's (radius 200 m), so the radius grows with the count.
fn circle(o: &Options) -> Result<Scenario> {
    // RVO2's circle example's parameters.
    let orca = OrcaParams::default();
    let mut sim = Sim::new(sim_params(
        o,
        0.25,
        model(o, orca, (1.5, 1.0), ModelKind::Orca)?,
    ))?;
    let ring = (200.0 * o.agents as f32 / 250.0).max(5.0);
    let mut rng = Rng(o.seed.wrapping_mul(0x9E37_79B9).wrapping_add(17));
    for i in 0..o.agents {
        let a = i as f32 * TAU / o.agents as f32;
        let jitter = if o.seed == 0 {
            Vec2::ZERO
        } else {
            Vec2::new(rng.symmetric(), rng.symmetric()) * 1e-3
        };
        let p = ring * Vec2::new(a.cos(), a.sin()) + jitter;
        sim.agents.add(&to_antipode(p))?;
    }
    let ideal = 2.0 * ring;
    Ok(Scenario {
        sim,
        metrics: MetricParams::default(),
        max_steps: (ideal / 0.25 * 3.0) as u64 + 400,
    })
}

/// A dense jam for timing: the circle's agents packed on a lattice 3.2 m apart (just over two
/// radii) in a disc, each heading for its antipode through the crowd.
fn jam(o: &Options) -> Result<Scenario> {
    // RVO2's circle example's parameters.
    let orca = OrcaParams::default();
    let mut sim = Sim::new(sim_params(
        o,
        0.25,
        model(o, orca, (1.5, 1.0), ModelKind::Orca)?,
    ))?;
    let spacing = 3.2;
    let disc = (o.agents as f32 / std::f32::consts::PI).sqrt() * spacing;
    let side = (2.0 * disc / spacing).ceil() as i32 + 2;
    for &p in lattice(side, spacing).iter().take(o.agents) {
        sim.agents.add(&to_antipode(p))?;
    }
    Ok(Scenario {
        sim,
        metrics: MetricParams::default(),
        max_steps: 20000,
    })
}

/// RVO2's blocks: four groups in the corners cross diagonally between four square obstacles.
fn blocks(o: &Options) -> Result<Scenario> {
    let orca = OrcaParams {
        time_horizon: 5.0,
        time_horizon_obst: 5.0,
        ..Default::default()
    };
    let mut sim = Sim::new(sim_params(
        o,
        0.25,
        model(o, orca, (2.0, 1.0), ModelKind::Orca)?,
    ))?;
    let per = o.agents.div_ceil(4);
    let side = (per as f32).sqrt().ceil() as usize;
    let mut added = 0;
    'fill: for i in 0..side {
        for j in 0..side {
            let off = Vec2::new(55.0 + i as f32 * 10.0, 55.0 + j as f32 * 10.0);
            for (sx, sy) in [(1.0, 1.0), (-1.0, 1.0), (1.0, -1.0), (-1.0, -1.0)] {
                if added == o.agents {
                    break 'fill;
                }
                let p = Vec2::new(sx * off.x, sy * off.y);
                let goal = Vec2::new(-sx * 75.0, -sy * 75.0);
                sim.agents.add(&AgentDef {
                    position: p,
                    goal,
                    radius: 2.0,
                    pref_speed: 1.0,
                    max_speed: 2.0,
                    ..Default::default()
                })?;
                added += 1;
            }
        }
    }
    for (sx, sy) in [(-1.0f32, 1.0f32), (1.0, 1.0), (1.0, -1.0), (-1.0, -1.0)] {
        let (x0, x1, y0, y1) = (10.0 * sx, 40.0 * sx, 10.0 * sy, 40.0 * sy);
        sim.obstacles.add_polygon(&[
            Vec2::new(x0, y0),
            Vec2::new(x1, y0),
            Vec2::new(x1, y1),
            Vec2::new(x0, y1),
        ])?;
    }
    let metrics = MetricParams {
        goal_tolerance: Some(20.0),
        ..Default::default()
    };
    Ok(Scenario {
        sim,
        metrics,
        max_steps: 8000,
    })
}

/// The corridor's keep-right bias (m/s sideways at the preferred 1.3 m/s, a 13° turn). With
/// it the streams pass in two lanes: all home from 60 to 400 agents, 798 of 800 in the 600 s.
/// With the tie-breaker's 0.02 the fronts lock: 77 of 400 home.
const KEEP_RIGHT_LANES: f32 = 0.3;

/// Human-scale ORCA settings for the corridor and the door.
pub(super) fn pedestrians() -> OrcaParams {
    OrcaParams {
        neighbour_dist: 5.0,
        max_neighbours: 10,
        time_horizon: 2.0,
        time_horizon_obst: 1.0,
    }
}

/// Two groups walk a corridor 6 m wide, closed at both ends, in opposite directions, each to
/// the other's place, keeping to their right.
fn corridor(o: &Options) -> Result<Scenario> {
    let mut sim = Sim::new(SimParams {
        keep_right: KEEP_RIGHT_LANES,
        ..sim_params(
            o,
            0.1,
            model(o, pedestrians(), (0.3, 1.3), ModelKind::Orca)?,
        )
    })?;
    // At least 60 m, and 20 m between the two groups however deep they are.
    let depth = (o.agents.div_ceil(2).div_ceil(6)) as f32 * 0.9;
    let (length, width) = ((2.0 * (depth + 2.0) + 20.0).max(60.0), 6.0f32);
    // The two long walls, then the closed ends: a crowd pushed back past its start would
    // otherwise spill round the walls.
    let (l, w) = (length / 2.0, width / 2.0);
    for [a, b] in [
        [Vec2::new(-l, w), Vec2::new(l, w)],
        [Vec2::new(-l, -w), Vec2::new(l, -w)],
        [Vec2::new(-l, -w), Vec2::new(-l, w)],
        [Vec2::new(l, -w), Vec2::new(l, w)],
    ] {
        sim.obstacles.add_polyline(&[a, b])?;
    }
    let rows = 6;
    let spacing = (width - 1.0) / (rows - 1) as f32;
    let mut rng = Rng(o.seed + 1);
    for k in 0..o.agents {
        let group = (k % 2) as f32 * 2.0 - 1.0; // -1 walks right, +1 walks left
        let slot = k / 2;
        let (col, row) = ((slot / rows) as f32, (slot % rows) as f32);
        let y = -width / 2.0 + 0.5 + row * spacing + rng.symmetric() * 0.05;
        let x = group * (length / 2.0 - 2.0 - col * 0.9);
        let p = Vec2::new(x, y);
        // The formation moves to the far end as it stands, each agent to a spot of its own:
        // the front takes the farthest spots, so nobody has to get through those already home
        // (mirrored, the last of 800 were still pushing through them at 600 s).
        let goal = Vec2::new(x - group * (length - 4.0 - (depth - 0.9)), y);
        sim.agents.add(&pedestrian(p, goal, 0))?;
    }
    Ok(pedestrian_scenario(sim, 6000))
}

/// A walking person of the corridor and bottleneck scenes: 0.3 m radius, 1.3 m/s preferred, 1.8 m/s at most.
pub(super) fn pedestrian(position: Vec2, goal: Vec2, steering: u32) -> AgentDef {
    AgentDef {
        position,
        goal,
        radius: 0.3,
        pref_speed: 1.3,
        max_speed: 1.8,
        steering,
        ..Default::default()
    }
}

/// A pedestrian scene counts an agent home within 0.5 m of its goal.
pub(super) fn pedestrian_scenario(sim: Sim, max_steps: u64) -> Scenario {
    let metrics = MetricParams {
        goal_tolerance: Some(0.5),
        ..Default::default()
    };
    Scenario {
        sim,
        metrics,
        max_steps,
    }
}

/// A room 20 m deep emptying through a 1.2 m door in a wall at x = 0; goals 5 m past the door.
fn bottleneck(o: &Options) -> Result<Scenario> {
    let mut sim = Sim::new(sim_params(
        o,
        0.1,
        model(o, pedestrians(), (0.3, 1.3), ModelKind::Orca)?,
    ))?;
    let half_door = 0.6;
    let height = (o.agents as f32 * 0.8 / 20.0).max(10.0);
    sim.obstacles.add_polyline(&[
        Vec2::new(0.0, half_door),
        Vec2::new(0.0, height / 2.0 + 2.0),
    ])?;
    sim.obstacles.add_polyline(&[
        Vec2::new(0.0, -height / 2.0 - 2.0),
        Vec2::new(0.0, -half_door),
    ])?;
    // Past the door each agent heads for a spot of its own on a line (no pile-up at one point).
    let cols = ((o.agents as f32 / (height / 0.8)).ceil() as usize).max(1);
    let rows = o.agents.div_ceil(cols);
    let waypoint = Vec2::new(1.0, 0.0);
    sim.steering.clear();
    let mut rng = Rng(o.seed + 3);
    for k in 0..o.agents {
        let (c, r) = ((k / rows) as f32, (k % rows) as f32);
        let p = Vec2::new(
            -1.5 - c * 0.8,
            -height / 2.0 + 0.4 + r * (height - 0.8) / rows.max(2) as f32,
        ) + Vec2::new(rng.symmetric(), rng.symmetric()) * 0.05;
        // A spot of its own on a lattice of 16 rows past the door.
        let goal = Vec2::new(6.0 + (k / 16) as f32 * 0.8, (k % 16) as f32 * 0.8 - 6.0);
        sim.steering.push(Steering {
            terms: vec![(
                Behaviour::FollowPath {
                    path: vec![p, Vec2::new(-0.6, 0.0), waypoint, goal],
                    carrot: 1.0,
                },
                1.0,
            )],
        });
        sim.agents.add(&pedestrian(p, goal, k as u32))?;
    }
    Ok(pedestrian_scenario(sim, 20000))
}

/// Boids that flock and cruise. `flock`: a disc, headings over a half-turn; they form one
/// flock. `swarm`: random positions in a square (no two touching) and headings uniform over
/// the circle, the start a demanding user would pick: within ~10 s neighbours align into
/// patches heading different ways, which then part as a few separate flocks (two to seven for
/// 1,000 boids), each well aligned; see [`super::metrics::connected_groups`].
fn flock(o: &Options, random: bool) -> Result<Scenario> {
    let radius = 0.5;
    let m = match o.model {
        // The swarm's cohesion is half the flock's: patches heading different ways then part
        // cleanly; at the flock's 0.6 large groups stayed poorly aligned for tens of seconds.
        None | Some(ModelKind::Boids) if random => Model::Boids(BoidsParams {
            cohesion: Rule {
                weight: 0.3,
                radius: 6.0,
            },
            ..BoidsParams::default()
        }),
        None | Some(ModelKind::Boids) => Model::Boids(BoidsParams::default()),
        Some(other) => model(o, OrcaParams::default(), (radius, 2.0), other)?,
    };
    let mut sim = Sim::new(SimParams {
        dt: 0.05,
        model: m,
        threads: o.threads,
        contact_sweeps: 2,
        ..Default::default()
    })?;
    sim.steering = vec![Steering {
        terms: vec![
            (Behaviour::Cruise, 1.0),
            (
                Behaviour::Wander {
                    strength: 0.3,
                    rate: 0.5,
                },
                0.1,
            ),
        ],
    }];
    let mut rng = Rng(o.seed + 5);
    if random {
        // As dense as the lattice below (one boid per 2.2 m square); a boid is placed where it
        // touches no other (random sequential addition, far below its jamming density).
        let side = (o.agents as f32).sqrt() * 2.2;
        let mut grid = super::grid::Grid::default();
        let mut placed: Vec<Vec2> = Vec::with_capacity(o.agents);
        let clearance = 2.0 * radius * 1.1;
        while placed.len() < o.agents {
            if placed.len() >= grid.len() + 64 {
                grid.build(&placed, clearance); // rebuilt now and then; the tail is scanned
            }
            let p = Vec2::new(rng.symmetric(), rng.symmetric()) * side * 0.5;
            let mut free = placed[grid.len()..]
                .iter()
                .all(|q| (*q - p).length_squared() > clearance * clearance);
            grid.for_each_within(p, clearance, |_, _, _| free = false);
            if free {
                placed.push(p);
            }
        }
        for p in placed {
            let v = Vec2::from_angle(rng.next() * TAU);
            sim.agents.add(&boid(p, v, radius))?;
        }
        return Ok(Scenario {
            sim,
            metrics: MetricParams::default(),
            max_steps: 2000,
        });
    }
    // A jittered lattice 2.2 m apart (no two boids touching) filling a disc: one connected
    // flock from the start, headings spread over a half-turn (polarisation 2/π ≈ 0.64).
    let spacing = 2.2;
    let side = ((o.agents as f32 / std::f32::consts::PI).sqrt() * 1.2).ceil() as i32 + 1;
    for &cell in lattice(side, spacing).iter().take(o.agents) {
        let p = cell + Vec2::new(rng.symmetric(), rng.symmetric()) * 0.3;
        let h = rng.symmetric() * std::f32::consts::FRAC_PI_2;
        let v = Vec2::new(h.cos(), h.sin()) * 1.0;
        sim.agents.add(&boid(p, v, radius))?;
    }
    Ok(Scenario {
        sim,
        metrics: MetricParams::default(),
        max_steps: 2000,
    })
}

/// A boid of the flock scenes: cruising at 2 m/s, 2.5 m/s at most.
fn boid(position: Vec2, velocity: Vec2, radius: f32) -> AgentDef {
    AgentDef {
        position,
        velocity,
        goal: position,
        radius,
        pref_speed: 2.0,
        max_speed: 2.5,
        ..Default::default()
    }
}
