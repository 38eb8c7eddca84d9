//! Quality metrics of a crowd run, observed step by step: arrival, path efficiency, overlaps
//! (penetration depth as a fraction of the two radii), stalls.

use glam::Vec2;

use super::grid::Grid;
use super::sim::Sim;

/// How the metrics judge the run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MetricParams {
    /// An agent has arrived once within this distance of its goal; `None`: within its radius
    /// (RVO2's circle example).
    pub goal_tolerance: Option<f32>,
    /// An agent stalls when it gets closer to its goal by less than `stall_speed · stall_time`
    /// over `stall_time` seconds.
    pub stall_speed: f32,
    /// How long below `stall_speed` counts as a stall, seconds.
    pub stall_time: f32,
}

impl Default for MetricParams {
    fn default() -> Self {
        MetricParams {
            goal_tolerance: None,
            stall_speed: 0.05,
            stall_time: 10.0,
        }
    }
}

/// The figures of a run.
#[derive(Clone, Debug, PartialEq)]
pub struct Report {
    /// Number of agents at the start.
    pub agents: usize,
    /// Steps run.
    pub steps: u64,
    /// First step after which all / 50% / 90% / 99% of the agents had arrived.
    pub all_arrived: Option<u64>,
    /// First step after which half of the agents had arrived.
    pub arrived_50: Option<u64>,
    /// First step after which 90% of the agents had arrived.
    pub arrived_90: Option<u64>,
    /// First step after which 99% of the agents had arrived.
    pub arrived_99: Option<u64>,
    /// Agents that arrived.
    pub arrived: usize,
    /// Straight-line distance ÷ distance travelled until arrival, over the arrived agents.
    pub mean_path_efficiency: f32,
    /// Lowest path efficiency of an arrived agent.
    pub min_path_efficiency: f32,
    /// Arrival time ÷ (straight distance ÷ preferred speed), over the arrived agents.
    pub mean_time_ratio: f32,
    /// Largest time ratio of an arrived agent.
    pub max_time_ratio: f32,
    /// Pair-steps whose overlap exceeds 0%, 5% and 10% of the sum of the radii.
    pub overlap_pair_steps: [u64; 3],
    /// Deepest overlap seen, as a fraction of the sum of the radii.
    pub max_penetration: f32,
    /// Agents that stalled at least once before arriving.
    pub stalled: usize,
}

/// Measures a run step by step; [`Metrics::report`] sums it up.
pub struct Metrics {
    params: MetricParams,
    dt: f32,
    start: Vec<Vec2>,
    last: Vec<Vec2>,
    travelled: Vec<f32>,
    arrival: Vec<Option<u64>>,
    /// Distance to goal and step at the start of the current stall window.
    anchor: Vec<(f32, u64)>,
    stalled: Vec<bool>,
    arrivals_by_step: Vec<u64>,
    overlaps: [u64; 3],
    max_penetration: f32,
    steps: u64,
    grid: Grid,
}

impl Metrics {
    /// Starts observing the agents of `sim` as they are now (indexed by agent id; agents added
    /// later are ignored).
    pub fn new(sim: &Sim, params: MetricParams) -> Metrics {
        let a = &sim.agents;
        let ids = a.id.iter().map(|&i| i as usize + 1).max().unwrap_or(0);
        let mut m = Metrics {
            params,
            dt: sim.params().dt,
            start: vec![Vec2::ZERO; ids],
            last: vec![Vec2::ZERO; ids],
            travelled: vec![0.0; ids],
            arrival: vec![None; ids],
            anchor: vec![(0.0, 0); ids],
            stalled: vec![false; ids],
            arrivals_by_step: Vec::new(),
            overlaps: [0; 3],
            max_penetration: 0.0,
            steps: sim.step_count(),
            grid: Grid::default(),
        };
        for i in 0..a.len() {
            let id = a.id[i] as usize;
            m.start[id] = a.position[i];
            m.last[id] = a.position[i];
            m.anchor[id] = ((a.goal[i] - a.position[i]).length(), m.steps);
            m.arrival[id] = None;
        }
        m.mark_arrivals(sim);
        m
    }

    /// Whether every observed agent has arrived.
    pub fn all_arrived(&self) -> bool {
        self.arrival.iter().all(|a| a.is_some())
    }

    fn tolerance(&self, radius: f32) -> f32 {
        self.params.goal_tolerance.unwrap_or(radius)
    }

    fn mark_arrivals(&mut self, sim: &Sim) {
        let a = &sim.agents;
        for i in 0..a.len() {
            let id = a.id[i] as usize;
            if id < self.arrival.len()
                && self.arrival[id].is_none()
                && (a.position[i] - a.goal[i]).length() <= self.tolerance(a.radius[i])
            {
                self.arrival[id] = Some(sim.step_count());
            }
        }
    }

    /// Records the state after a step.
    pub fn observe(&mut self, sim: &Sim) {
        let a = &sim.agents;
        self.steps = sim.step_count();
        let window = (self.params.stall_time / self.dt).round().max(1.0) as u64;
        for i in 0..a.len() {
            let id = a.id[i] as usize;
            if id >= self.arrival.len() {
                continue;
            }
            let p = a.position[i];
            if self.arrival[id].is_none() {
                self.travelled[id] += (p - self.last[id]).length();
                let d = (a.goal[i] - p).length();
                let (d0, s0) = self.anchor[id];
                if self.steps - s0 >= window {
                    if d0 - d < self.params.stall_speed * self.params.stall_time {
                        self.stalled[id] = true;
                    }
                    self.anchor[id] = (d, self.steps);
                }
            }
            self.last[id] = p;
        }
        self.mark_arrivals(sim);
        let arrived = self.arrival.iter().filter(|x| x.is_some()).count() as u64;
        self.arrivals_by_step.push(arrived);

        let max_r = a.max_radius();
        self.grid.build(&a.position, (2.0 * max_r).max(1e-3));
        let (grid, overlaps, max_pen) = (&self.grid, &mut self.overlaps, &mut self.max_penetration);
        for i in 0..a.len() {
            let (p, r) = (a.position[i], a.radius[i]);
            grid.for_each_within(p, r + max_r, |j, q, _| {
                let j = j as usize;
                if j <= i {
                    return;
                }
                let sum = r + a.radius[j];
                let depth = (sum - (q - p).length()) / sum;
                if depth > 0.0 {
                    overlaps[0] += 1;
                    overlaps[1] += (depth > 0.05) as u64;
                    overlaps[2] += (depth > 0.10) as u64;
                    *max_pen = max_pen.max(depth);
                }
            });
        }
    }

    /// The figures so far.
    pub fn report(&self, sim: &Sim) -> Report {
        let n = self.arrival.len();
        let first = self.steps + 1 - self.arrivals_by_step.len() as u64;
        let reach = |frac: f64| {
            let need = (frac * n as f64).ceil() as u64;
            self.arrivals_by_step
                .iter()
                .position(|&c| c >= need)
                .map(|k| first + k as u64)
        };
        let mut pref_speed = vec![0.0f32; n];
        let mut goal = vec![Vec2::ZERO; n];
        for i in 0..sim.agents.len() {
            let id = sim.agents.id[i] as usize;
            if id < n {
                pref_speed[id] = sim.agents.pref_speed[i];
                goal[id] = sim.agents.goal[i];
            }
        }
        let (mut eff, mut ratio) = (Vec::new(), Vec::new());
        for id in 0..n {
            if let Some(step) = self.arrival[id] {
                let straight = (goal[id] - self.start[id]).length();
                if straight > 0.0 && self.travelled[id] > 0.0 {
                    eff.push((straight / self.travelled[id]).min(1.0));
                    if pref_speed[id] > 0.0 {
                        ratio.push(step as f32 * self.dt / (straight / pref_speed[id]));
                    }
                }
            }
        }
        let mean = |v: &[f32]| {
            if v.is_empty() {
                0.0
            } else {
                v.iter().map(|&x| x as f64).sum::<f64>() as f32 / v.len() as f32
            }
        };
        Report {
            agents: n,
            steps: self.steps,
            all_arrived: reach(1.0),
            arrived_50: reach(0.5),
            arrived_90: reach(0.9),
            arrived_99: reach(0.99),
            arrived: self.arrival.iter().filter(|a| a.is_some()).count(),
            mean_path_efficiency: mean(&eff),
            min_path_efficiency: eff.iter().copied().fold(f32::INFINITY, f32::min).min(1.0),
            mean_time_ratio: mean(&ratio),
            max_time_ratio: ratio.iter().copied().fold(0.0, f32::max),
            overlap_pair_steps: self.overlaps,
            max_penetration: self.max_penetration,
            stalled: self.stalled.iter().filter(|&&s| s).count(),
        }
    }
}

/// Polarisation of a flock: the length of the mean unit velocity (1 when all head the same
/// way, near 0 when disordered). Agents standing still count as disordered.
pub fn polarisation(velocity: &[Vec2]) -> f32 {
    if velocity.is_empty() {
        return 0.0;
    }
    let sum: Vec2 = velocity.iter().map(|v| v.normalize_or_zero()).sum();
    sum.length() / velocity.len() as f32
}

/// The connected groups of agents (flocks): two agents are in the same group when a chain of
/// agents each within `radius` of the next links them. Largest group first, ties by smallest
/// index; each group lists its agents by index.
pub fn connected_groups(position: &[Vec2], radius: f32) -> Vec<Vec<usize>> {
    let n = position.len();
    let mut grid = Grid::default();
    grid.build(position, radius);
    // Union-find; the root is always the smaller index, so the labels are deterministic.
    let mut parent: Vec<usize> = (0..n).collect();
    fn root(parent: &mut [usize], mut x: usize) -> usize {
        while parent[x] != x {
            parent[x] = parent[parent[x]];
            x = parent[x];
        }
        x
    }
    for (i, &p) in position.iter().enumerate() {
        grid.for_each_within(p, radius, |j, _, _| {
            let (a, b) = (root(&mut parent, i), root(&mut parent, j as usize));
            parent[a.max(b)] = a.min(b);
        });
    }
    let mut groups: Vec<Vec<usize>> = Vec::new();
    let mut slot = vec![usize::MAX; n];
    for i in 0..n {
        let r = root(&mut parent, i);
        if slot[r] == usize::MAX {
            slot[r] = groups.len();
            groups.push(Vec::new());
        }
        groups[slot[r]].push(i);
    }
    groups.sort_by(|a, b| b.len().cmp(&a.len()).then(a[0].cmp(&b[0])));
    groups
}

/// Polarisation of a population that has split into `groups` (see [`connected_groups`]): each
/// group's polarisation, weighted by its size. Flocks heading different ways cancel in the
/// plain [`polarisation`] however well each is aligned; this measures the alignment within
/// flocks.
pub fn group_polarisation(velocity: &[Vec2], groups: &[Vec<usize>]) -> f32 {
    let total: usize = groups.iter().map(Vec::len).sum();
    if total == 0 {
        return 0.0;
    }
    let weighted: f32 = groups
        .iter()
        .map(|g| {
            let sum: Vec2 = g.iter().map(|&i| velocity[i].normalize_or_zero()).sum();
            sum.length()
        })
        .sum();
    weighted / total as f32
}
