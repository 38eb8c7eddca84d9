//! Controllers found by optimisation: CMA-ES ([`crate::cma_es`]) over a SIMBICON gait's
//! parameters, each candidate judged by simulated walks (rollouts) of the procedural humanoid.
//!
//! The search runs in scaled offsets from a base gait (each parameter's offset times its scale in
//! [`PARAMETERS`]), so one step size σ fits all. The cost of a gait is the squared error of its
//! flat-ground mean speed to the target (per (m/s)²) and its sideways drift, plus for every
//! rollout that falls (the flat one or a pushed one, see [`random_pushes`]) a penalty that
//! shrinks the later the fall comes. Rollouts run in parallel (rayon) and a seed gives the same
//! gait at any thread count.

use rigkit::{Result, Skeleton};
use serde::Serialize;

use crate::cma_es::{CmaEs, Generation, Rng, Stop};
use crate::description::RagdollDesc;
use crate::push::{Direction, Push};
use crate::ragdoll::SimSettings;
use crate::simbicon::{walk, Gait};

/// Name and scale (radians, seconds or gain units per unit of search offset) of each optimised
/// parameter, in the order of the search vector.
pub const PARAMETERS: [(&str, f32); 13] = [
    ("state_seconds", 0.05),
    ("torso_lean", 0.05),
    ("states[0].swing_hip", 0.1),
    ("states[0].swing_knee", 0.2),
    ("states[0].swing_ankle", 0.2),
    ("states[0].cv", 0.1),
    ("states[1].swing_hip", 0.1),
    ("states[1].stance_knee", 0.1),
    ("states[1].cd", 0.3),
    ("states[1].cv", 0.1),
    ("coronal_hip", 0.05),
    ("coronal_cd", 0.2),
    ("coronal_cv", 0.1),
];

/// The gait at search offset `x` from `base`.
pub fn gait_at(base: &Gait, x: &[f64]) -> Gait {
    let mut g = base.clone();
    let v = |i: usize| x.get(i).copied().unwrap_or(0.0) as f32 * PARAMETERS[i].1;
    g.state_seconds = (g.state_seconds + v(0)).max(0.1);
    g.torso_lean += v(1);
    g.states[0].swing_hip += v(2);
    g.states[0].swing_knee += v(3);
    g.states[0].swing_ankle += v(4);
    g.states[0].cv += v(5);
    g.states[1].swing_hip += v(6);
    g.states[1].stance_knee += v(7);
    g.states[1].cd += v(8);
    g.states[1].cv += v(9);
    g.coronal_hip += v(10);
    g.coronal_cd += v(11);
    g.coronal_cv += v(12);
    g
}

/// The paper's push protocol at random phases: for each of front, back, left and right,
/// `per_direction` pushes of `newtons` for `duration` s on the torso (pelvis), each starting at
/// `start` + U(0, `window`) s, drawn in that order from a generator seeded by `seed`. One entry
/// (one rollout) per push.
pub fn random_pushes(
    newtons: f32,
    duration: f32,
    start: f32,
    window: f32,
    per_direction: usize,
    seed: u64,
) -> Vec<Vec<Push>> {
    let mut rng = Rng::new(seed);
    let mut out = Vec::new();
    for direction in [
        Direction::Front,
        Direction::Back,
        Direction::Left,
        Direction::Right,
    ] {
        for _ in 0..per_direction {
            out.push(vec![Push {
                magnitude: newtons,
                at: start + window * rng.uniform() as f32,
                direction,
                duration,
                bone: None,
            }]);
        }
    }
    out
}

/// What the optimiser aims for.
#[derive(Clone, Debug)]
pub struct Objective {
    /// Target mean speed along the heading, m/s.
    pub speed: f32,
    /// Seconds of the flat-ground rollout.
    pub seconds: f32,
    /// Extra rollouts, one per entry, each with these pushes (the flat walk always runs).
    pub pushed: Vec<Vec<Push>>,
    /// Seconds of each pushed rollout.
    pub push_seconds: f32,
}

/// What one rollout set gave a gait.
#[derive(Clone, Debug, Serialize)]
pub struct Score {
    /// The cost (smaller is better).
    pub cost: f64,
    /// Mean speed of the flat walk, m/s.
    pub speed: f32,
    /// Rollouts that fell (flat and pushed).
    pub falls: usize,
    /// Pushed rollouts that fell.
    pub push_falls: usize,
}

/// Cost of a gait: 10 × (speed − target)² + 0.1 × drift of the flat walk, and for every rollout
/// that falls 10 + 10 × the share of the rollout left after the fall.
pub fn score(
    desc: &RagdollDesc,
    skeleton: &Skeleton,
    gait: &Gait,
    sim: &SimSettings,
    objective: &Objective,
) -> Score {
    let none: Vec<Push> = Vec::new();
    let mut cost = 0.0f64;
    let mut falls = 0;
    let mut push_falls = 0;
    let mut speed = 0.0;
    for (i, pushes) in std::iter::once(&none)
        .chain(objective.pushed.iter())
        .enumerate()
    {
        let seconds = if i == 0 {
            objective.seconds
        } else {
            objective.push_seconds
        };
        let Ok(r) = walk(desc, skeleton, gait, sim, pushes, seconds, None) else {
            return Score {
                cost: f64::INFINITY,
                speed: 0.0,
                falls: 1,
                push_falls: 0,
            };
        };
        if i == 0 {
            speed = r.mean_speed;
            cost += 10.0 * ((r.mean_speed - objective.speed) as f64).powi(2) + 0.1 * r.drift as f64;
        }
        if let Some(t) = r.fell_at {
            falls += 1;
            if i > 0 {
                push_falls += 1;
            }
            cost += 10.0 + 10.0 * (1.0 - (t / seconds) as f64);
        }
    }
    Score {
        cost,
        speed,
        falls,
        push_falls,
    }
}

/// The result of [`optimise`].
#[derive(Clone, Debug, Serialize)]
pub struct Optimised {
    /// The best gait found.
    #[serde(skip)]
    pub gait: Gait,
    /// Its score.
    pub score: Score,
    /// Rollouts (simulated walks) run.
    pub rollouts: usize,
    /// Generations run.
    pub generations: usize,
}

/// Optimises `base` for `objective` with CMA-ES (population `lambda`, None: the default),
/// `generations` generations from `seed`, calling `progress` after each with the generation and
/// the rollouts it ran.
#[allow(clippy::too_many_arguments)]
pub fn optimise(
    desc: &RagdollDesc,
    skeleton: &Skeleton,
    base: &Gait,
    sim: &SimSettings,
    objective: &Objective,
    generations: usize,
    lambda: Option<usize>,
    seed: u64,
    mut progress: impl FnMut(&Generation, usize),
) -> Result<Optimised> {
    base.validate("base gait")?;
    let per_eval = 1 + objective.pushed.len();
    let mut es = CmaEs::new(&[0.0; PARAMETERS.len()], 1.0, lambda, seed);
    let stop = Stop {
        target: f64::NEG_INFINITY,
        max_evaluations: generations * es.lambda(),
        tol_x: 1e-6,
    };
    let out = es.minimise(
        |x| score(desc, skeleton, &gait_at(base, x), sim, objective).cost,
        &stop,
        |g| progress(g, g.evaluations * per_eval),
    );
    let mut gait = gait_at(base, &out.x);
    gait.name = format!("optimised for {:.2} m/s", objective.speed);
    let s = score(desc, skeleton, &gait, sim, objective);
    Ok(Optimised {
        gait,
        score: s,
        rollouts: out.evaluations * per_eval,
        generations: out.generations,
    })
}
