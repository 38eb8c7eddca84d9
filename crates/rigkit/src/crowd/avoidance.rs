//! When avoidance starts: the step at which each agent first leaves the straight line from its
//! start to its goal by more than a fraction of its radius, and how far the nearest other
//! agent was then; and how far it strayed at most.

use glam::Vec2;

use super::sim::Sim;

/// The moment an agent first left its straight path.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OnsetAt {
    /// Step after which its lateral offset first exceeded the threshold.
    pub step: u64,
    /// Distance between its centre and the nearest other agent's then, metres.
    pub nearest: f32,
    /// How far along its path it had come, metres.
    pub along: f32,
}

/// Sum of a run's onsets ([`Onset::summary`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OnsetSummary {
    /// Agents that left their straight path.
    pub deviated: usize,
    /// Median over those of the nearest-agent distance at onset, metres (NaN: none).
    pub median_nearest: f32,
    /// Mean over all agents of the largest lateral offset, metres.
    pub mean_max_offset: f32,
}

/// Watches each agent's lateral offset from its start–goal line, step by step, until it is
/// within two radii of the end of that line (agents are indexed by id; later ones ignored).
pub struct Onset {
    start: Vec<Vec2>,
    dir: Vec<Vec2>,
    length: Vec<f32>,
    threshold: Vec<f32>,
    onset: Vec<Option<OnsetAt>>,
    max_offset: Vec<f32>,
}

impl Onset {
    /// Starts watching the agents of `sim` as they are now; an agent has deviated once its
    /// offset exceeds `fraction` of its radius.
    pub fn new(sim: &Sim, fraction: f32) -> Onset {
        let a = &sim.agents;
        let ids = a.id.iter().map(|&i| i as usize + 1).max().unwrap_or(0);
        let mut o = Onset {
            start: vec![Vec2::ZERO; ids],
            dir: vec![Vec2::ZERO; ids],
            length: vec![0.0; ids],
            threshold: vec![f32::INFINITY; ids],
            onset: vec![None; ids],
            max_offset: vec![0.0; ids],
        };
        for i in 0..a.len() {
            let id = a.id[i] as usize;
            let path = a.goal[i] - a.position[i];
            o.start[id] = a.position[i];
            o.dir[id] = path.normalize_or_zero();
            o.length[id] = path.length() - 2.0 * a.radius[i];
            o.threshold[id] = fraction * a.radius[i];
        }
        o
    }

    /// Records the state after a step.
    pub fn observe(&mut self, sim: &Sim) {
        let a = &sim.agents;
        for i in 0..a.len() {
            let id = a.id[i] as usize;
            if id >= self.start.len() {
                continue;
            }
            let rel = a.position[i] - self.start[id];
            let along = rel.dot(self.dir[id]);
            if along > self.length[id] {
                continue;
            }
            let offset = rel.perp_dot(self.dir[id]).abs();
            self.max_offset[id] = self.max_offset[id].max(offset);
            if self.onset[id].is_none() && offset > self.threshold[id] {
                let p = a.position[i];
                let nearest = (0..a.len())
                    .filter(|&j| j != i)
                    .map(|j| (a.position[j] - p).length_squared())
                    .fold(f32::INFINITY, f32::min)
                    .sqrt();
                self.onset[id] = Some(OnsetAt {
                    step: sim.step_count(),
                    nearest,
                    along,
                });
            }
        }
    }

    /// The onset of the agent with id `id`, if it has deviated.
    pub fn onset(&self, id: u32) -> Option<OnsetAt> {
        self.onset.get(id as usize).copied().flatten()
    }

    /// The largest lateral offset of agent `id` so far, metres.
    pub fn max_offset(&self, id: u32) -> f32 {
        self.max_offset.get(id as usize).copied().unwrap_or(0.0)
    }

    /// The run's figures so far.
    pub fn summary(&self) -> OnsetSummary {
        let mut d: Vec<f32> = self.onset.iter().flatten().map(|o| o.nearest).collect();
        d.sort_by(f32::total_cmp);
        let n = self.max_offset.len().max(1);
        OnsetSummary {
            deviated: d.len(),
            median_nearest: d.get(d.len() / 2).copied().unwrap_or(f32::NAN),
            mean_max_offset: self.max_offset.iter().sum::<f32>() / n as f32,
        }
    }
}
