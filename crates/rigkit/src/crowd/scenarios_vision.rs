//! The scenarios added with the vision models: two flows crossing at 90° and a field of
//! pillars to cross (the corridor, the bottleneck and the circle are in [`super::scenarios`]).

use glam::Vec2;

use super::scenarios::{
    model, pedestrian, pedestrian_scenario, pedestrians, sim_params, ModelKind, Options, Rng,
    Scenario,
};
use super::sim::{Sim, SimParams};
use crate::Result;

/// Two groups of pedestrians cross at right angles: one walks along +x, the other along +y,
/// both through the origin, each agent 20 m past its start, in rows 1.5 m apart. With 2 agents: one pair, the +y
/// walker 0.5 m farther from the crossing point (so that the pair is not exactly symmetric
/// and one of them crosses first). Without keep-right bias, so that the path deviates only to
/// avoid.
pub fn crossing(o: &Options) -> Result<Scenario> {
    let mut sim = Sim::new(SimParams {
        keep_right: 0.0,
        ..sim_params(
            o,
            0.1,
            model(o, pedestrians(), (0.3, 1.3), ModelKind::Orca)?,
        )
    })?;
    let per = o.agents.div_ceil(2);
    let rows = (per as f32).sqrt().ceil().clamp(1.0, 6.0) as usize;
    let spacing = 1.5;
    let mut rng = Rng(o.seed + 11);
    for k in 0..o.agents {
        let group = k % 2;
        let slot = k / 2;
        let (col, row) = ((slot / rows) as f32, (slot % rows) as f32);
        let across = (row - (rows - 1) as f32 * 0.5) * spacing;
        let jitter = if o.agents > 2 {
            Vec2::new(rng.symmetric(), rng.symmetric()) * 0.05
        } else {
            Vec2::ZERO
        };
        let back = 10.0 + col * spacing + group as f32 * 0.5;
        let (p, goal) = if group == 0 {
            (Vec2::new(-back, across), Vec2::new(20.0 - back, across))
        } else {
            (Vec2::new(across, -back), Vec2::new(across, 20.0 - back))
        };
        sim.agents.add(&pedestrian(p + jitter, goal + jitter, 0))?;
    }
    Ok(pedestrian_scenario(sim, 3000))
}

/// Pedestrians cross a 30 m field of octagonal pillars (0.4–0.8 m across, on a jittered
/// lattice 4 m apart) from the left to spots of their own on the right.
pub fn field(o: &Options) -> Result<Scenario> {
    let mut sim = Sim::new(sim_params(
        o,
        0.1,
        model(o, pedestrians(), (0.3, 1.3), ModelKind::Orca)?,
    ))?;
    let rows = 16usize;
    let height = rows as f32 * 0.8;
    let mut rng = Rng(o.seed + 13);
    let (x0, x1) = (-12.0f32, 12.0f32);
    let mut x = x0;
    let mut col = 0;
    while x <= x1 {
        let mut y = -height / 2.0 + if col % 2 == 0 { 0.0 } else { 2.0 };
        while y <= height / 2.0 {
            let c = Vec2::new(x, y) + Vec2::new(rng.symmetric(), rng.symmetric()) * 0.8;
            let r = 0.4 + 0.4 * rng.next();
            let ring: Vec<Vec2> = (0..8)
                .map(|k| c + Vec2::from_angle(k as f32 * std::f32::consts::TAU / 8.0) * r)
                .collect();
            sim.obstacles.add_polygon(&ring)?;
            y += 4.0;
        }
        x += 4.0;
        col += 1;
    }
    let cols = o.agents.div_ceil(rows);
    for k in 0..o.agents {
        let (c, r) = ((k / rows) as f32, (k % rows) as f32);
        let y = -height / 2.0 + 0.4 + r * 0.8;
        let p = Vec2::new(-16.0 - c * 0.8, y) + Vec2::new(rng.symmetric(), rng.symmetric()) * 0.05;
        let goal = Vec2::new(16.0 + (cols as f32 - 1.0 - c) * 0.8, y);
        sim.agents.add(&pedestrian(p, goal, 0))?;
    }
    Ok(pedestrian_scenario(sim, 6000))
}
