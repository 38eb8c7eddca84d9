//! Steering behaviours (Reynolds 1999). Each behaviour is a steering force, "desired velocity
//! minus velocity"; a [`Steering`] program sums them with weights into the agent's preferred
//! velocity, which the model (ORCA, boids, forces) then reconciles with the neighbours.

use glam::Vec2;

use super::agents::Agents;
use super::obstacles::Obstacles;

/// A steering behaviour: one term of an agent's preferred velocity.
#[derive(Clone, Debug, PartialEq)]
pub enum Behaviour {
    /// Arrive at the agent's own goal, slowing down within `slowing` metres.
    Goal {
        /// Distance from the goal where the agent starts to slow down, metres.
        slowing: f32,
    },
    /// The same, heading for the corner of the obstacle in the way while the goal is out of
    /// sight (see `detour`).
    GoalAround {
        /// Distance from the goal where the agent starts to slow down, metres.
        slowing: f32,
    },
    /// Head for a point at full preferred speed.
    Seek(Vec2),
    /// Arrive at a point, slowing down within `slowing` metres.
    Arrive {
        /// The point, metres.
        target: Vec2,
        /// Distance where the agent starts to slow down, metres.
        slowing: f32,
    },
    /// Run from `from` while nearer than `panic` metres.
    Flee {
        /// The point fled from, metres.
        from: Vec2,
        /// Distance below which the agent flees, metres.
        panic: f32,
    },
    /// Seek where the agent with id `target` will be, predicting at most `max_prediction` s ahead.
    Pursue {
        /// Id of the agent pursued.
        target: u32,
        /// Longest prediction, seconds.
        max_prediction: f32,
    },
    /// Flee where the agent with id `target` will be, while nearer than `panic` metres.
    Evade {
        /// Id of the agent evaded.
        target: u32,
        /// Longest prediction, seconds.
        max_prediction: f32,
        /// Distance below which the agent evades, metres.
        panic: f32,
    },
    /// Meander: the heading turns at a smooth deterministic noisy rate of at most `strength`
    /// rad/s, varying with frequency `rate`.
    Wander {
        /// Largest turn rate, rad/s.
        strength: f32,
        /// Frequency of the turn-rate noise, Hz.
        rate: f32,
    },
    /// Arrive at the point `behind` metres behind the leader (by id).
    FollowLeader {
        /// Id of the leader.
        leader: u32,
        /// Distance behind the leader, metres.
        behind: f32,
        /// Distance where the agent starts to slow down, metres.
        slowing: f32,
    },
    /// Seek the point `carrot` metres further along the polyline than the agent's projection.
    FollowPath {
        /// The path's vertices, metres.
        path: Vec<Vec2>,
        /// How far ahead along the path the agent aims, metres.
        carrot: f32,
    },
    /// Turn away from obstacle edges ahead within `lookahead` seconds of travel, braking as
    /// they get close.
    AvoidObstacles {
        /// How far ahead obstacles matter, seconds of travel.
        lookahead: f32,
    },
    /// Keep the current heading at the preferred speed (flocks).
    Cruise,
}

/// A weighted sum of behaviours: the agents' "behaviour parameters" (an agent refers to one
/// program by index, so a crowd shares a few programs).
#[derive(Clone, Debug, PartialEq)]
pub struct Steering {
    /// The behaviours summed, each with its weight.
    pub terms: Vec<(Behaviour, f32)>,
}

impl Default for Steering {
    /// RVO2's examples: straight to the goal, slowing within one metre.
    fn default() -> Self {
        Steering {
            terms: vec![(Behaviour::Goal { slowing: 1.0 }, 1.0)],
        }
    }
}

/// What a behaviour may look at.
pub struct World<'a> {
    pub agents: &'a Agents,
    pub obstacles: &'a Obstacles,
    pub time: f32,
    pub dt: f32,
}

impl Steering {
    /// The preferred velocity of agent `i`: its velocity plus the weighted steering forces,
    /// no faster than its preferred speed.
    pub fn preferred_velocity(&self, world: &World, i: usize) -> Vec2 {
        let v = world.agents.velocity[i];
        let force: Vec2 = self
            .terms
            .iter()
            .map(|(b, w)| *w * force(b, world, i))
            .sum();
        (v + force).clamp_length_max(world.agents.pref_speed[i])
    }
}

fn seek(p: Vec2, v: Vec2, target: Vec2, speed: f32) -> Vec2 {
    (target - p).normalize_or_zero() * speed - v
}

fn arrive(p: Vec2, v: Vec2, target: Vec2, speed: f32, slowing: f32) -> Vec2 {
    let offset = target - p;
    let d = offset.length();
    if d <= 0.0 {
        return -v;
    }
    let s = (speed * d / slowing.max(1e-6)).min(speed);
    offset * (s / d) - v
}

/// Where `target` will be when the agent at `p` could reach it.
fn predict(agents: &Agents, i: usize, target: u32, max_prediction: f32) -> Option<Vec2> {
    let j = agents.index_of(target)?;
    let (q, u) = (agents.position[j], agents.velocity[j]);
    let speed = agents.pref_speed[i].max(1e-6);
    let t = ((q - agents.position[i]).length() / speed).min(max_prediction);
    Some(q + u * t)
}

/// The steering force of one behaviour for agent `i`.
pub fn force(b: &Behaviour, world: &World, i: usize) -> Vec2 {
    let a = world.agents;
    let (p, v, speed) = (a.position[i], a.velocity[i], a.pref_speed[i]);
    match b {
        Behaviour::Goal { slowing } => arrive(p, v, a.goal[i], speed, *slowing),
        Behaviour::GoalAround { slowing } => {
            let target = detour(world.obstacles, p, a.goal[i], a.radius[i]);
            arrive(
                p,
                v,
                target,
                speed,
                if target == a.goal[i] { *slowing } else { 1e-3 },
            )
        }
        Behaviour::Seek(t) => seek(p, v, *t, speed),
        Behaviour::Arrive { target, slowing } => arrive(p, v, *target, speed, *slowing),
        Behaviour::Flee { from, panic } => {
            if (p - *from).length_squared() < panic * panic {
                (p - *from).normalize_or_zero() * speed - v
            } else {
                Vec2::ZERO
            }
        }
        Behaviour::Pursue {
            target,
            max_prediction,
        } => match predict(a, i, *target, *max_prediction) {
            Some(q) => seek(p, v, q, speed),
            None => Vec2::ZERO,
        },
        Behaviour::Evade {
            target,
            max_prediction,
            panic,
        } => match predict(a, i, *target, *max_prediction) {
            Some(q) if (q - p).length_squared() < panic * panic => {
                (p - q).normalize_or_zero() * speed - v
            }
            _ => Vec2::ZERO,
        },
        Behaviour::Wander { strength, rate } => {
            let phase = a.id[i] as f32 * 2.399_963; // golden angle: agents out of step
            let t = world.time * rate;
            let rate_now =
                strength * ((t + phase).sin() * 0.6 + (2.3 * t + 1.7 * phase).sin() * 0.4);
            let turn = rate_now * world.dt;
            let h = super::fov::heading(v, a.pref_velocity[i]);
            Vec2::from_angle(turn).rotate(h) * speed - v
        }
        Behaviour::FollowLeader {
            leader,
            behind,
            slowing,
        } => match a.index_of(*leader) {
            Some(j) if j != i => {
                // Arrive in the leader's frame: match its velocity, close the gap to the slot.
                let u = a.velocity[j];
                let h = super::fov::heading(u, a.pref_velocity[j]);
                arrive(p, v - u, a.position[j] - h * *behind, speed, *slowing)
            }
            _ => Vec2::ZERO,
        },
        Behaviour::FollowPath { path, carrot } => match path_carrot(path, p, *carrot) {
            Some(t) => arrive(p, v, t, speed, 1.0),
            None => Vec2::ZERO,
        },
        Behaviour::AvoidObstacles { lookahead } => {
            avoid_obstacles(world.obstacles, p, v, a.radius[i], speed, *lookahead)
        }
        Behaviour::Cruise => super::fov::heading(v, a.pref_velocity[i]) * speed - v,
    }
}

/// Where to head for `goal`: the goal itself when in sight, else the obstacle corner (pushed
/// out by the agent's radius and a margin) in sight of the agent that makes the shortest
/// two-leg route; a visibility graph one hop deep, enough to go round convex obstacles.
pub fn detour(obs: &Obstacles, p: Vec2, goal: Vec2, r: f32) -> Vec2 {
    if obs.is_empty() || visible(obs, p, goal) {
        return goal;
    }
    let mut best: Option<(f32, Vec2)> = None;
    for k in 0..obs.point.len() {
        if !obs.convex[k] {
            continue;
        }
        let (prev, next) = (obs.direction[obs.prev[k] as usize], obs.direction[k]);
        // Outward bisector of the corner (edges run counter-clockwise, outside on the right).
        let out = (-prev.perp() - next.perp()).normalize_or(-next.perp());
        let c = obs.point[k] + out * (r * 1.5 + 0.1);
        if visible(obs, p, c) {
            let cost = (c - p).length() + (goal - c).length();
            if best.is_none_or(|(b, _)| cost < b - 1e-4) {
                best = Some((cost, c));
            }
        }
    }
    best.map_or(goal, |(_, c)| c)
}

/// Whether the segment `a`–`b` crosses no obstacle edge.
fn visible(obs: &Obstacles, a: Vec2, b: Vec2) -> bool {
    let d = b - a;
    (0..obs.point.len()).all(|e| {
        let (p, q) = (obs.point[e], obs.point[obs.next[e] as usize]);
        let (e1, e2) = (d.perp_dot(p - a), d.perp_dot(q - a));
        let (e3, e4) = ((q - p).perp_dot(a - p), (q - p).perp_dot(b - p));
        !(e1 * e2 < 0.0 && e3 * e4 < 0.0)
    })
}

/// The point `carrot` metres along `path` beyond the projection of `p` (the end when past it).
pub fn path_carrot(path: &[Vec2], p: Vec2, carrot: f32) -> Option<Vec2> {
    if path.len() < 2 {
        return path.first().copied();
    }
    let (mut best, mut at_seg, mut at_t) = (f32::INFINITY, 0, 0.0);
    for k in 0..path.len() - 1 {
        let (a, b) = (path[k], path[k + 1]);
        let ab = b - a;
        let t = if ab.length_squared() > 0.0 {
            ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let d = (p - (a + t * ab)).length_squared();
        if d < best {
            (best, at_seg, at_t) = (d, k, t);
        }
    }
    let mut left = carrot;
    let mut k = at_seg;
    let mut from = path[k] + at_t * (path[k + 1] - path[k]);
    loop {
        let seg = path[k + 1] - from;
        let len = seg.length();
        if len >= left {
            return Some(from + seg * (left / len.max(1e-9)));
        }
        left -= len;
        k += 1;
        if k + 1 >= path.len() {
            return path.last().copied();
        }
        from = path[k];
    }
}

/// Reynolds' feeler: the nearest obstacle point inside the corridor swept by the agent's disc
/// over `lookahead` seconds; steer sideways away from it and brake, harder the closer it is.
fn avoid_obstacles(obs: &Obstacles, p: Vec2, v: Vec2, r: f32, speed: f32, lookahead: f32) -> Vec2 {
    let h = match v.try_normalize() {
        Some(h) => h,
        None => return Vec2::ZERO,
    };
    let reach = v.length() * lookahead + r;
    let margin = 1.5 * r;
    let mut threat: Option<(f32, Vec2)> = None;
    for e in 0..obs.point.len() {
        let (a, b) = (obs.point[e], obs.point[obs.next[e] as usize]);
        // Sample the edge's point nearest the feeler's axis: clip the edge to the corridor.
        for k in 0..=8 {
            let c = a + (b - a) * (k as f32 / 8.0);
            let ahead = (c - p).dot(h);
            let side = (c - p).perp_dot(h);
            if ahead > -r
                && ahead < reach
                && side.abs() < margin
                && threat.is_none_or(|(t, _)| ahead < t)
            {
                threat = Some((ahead, c));
            }
        }
        // The edge point nearest p, too (a long edge can pass between samples).
        let d2 = super::obstacles::segment_distance_sq(p, a, b);
        if d2 < margin * margin {
            let ab = b - a;
            let t = ((p - a).dot(ab) / ab.length_squared().max(1e-12)).clamp(0.0, 1.0);
            let c = a + t * ab;
            let ahead = (c - p).dot(h);
            if ahead > -r && threat.is_none_or(|(t, _)| ahead < t) {
                threat = Some((ahead, c));
            }
        }
    }
    match threat {
        Some((ahead, c)) => {
            let urgency = 1.0 - (ahead.max(0.0) / reach).min(1.0);
            let side = (p - c) - h * (p - c).dot(h);
            let away = side.try_normalize().unwrap_or(h.perp());
            (away * speed * (1.0 + urgency) - h * v.length() * urgency) * 2.0
        }
        None => Vec2::ZERO,
    }
}
