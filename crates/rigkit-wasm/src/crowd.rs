//! A crowd scenario stepped from JavaScript; positions come back as `x, z` pairs on the ground.

use rigkit::crowd::scenarios::{self, ModelKind, Options};
use rigkit::crowd::Sim;
use wasm_bindgen::prelude::*;

use crate::js;

#[wasm_bindgen]
pub struct Crowd {
    sim: Sim,
}

#[wasm_bindgen]
impl Crowd {
    /// One of `scenario_names()` with `agents` agents; `model` is `orca`, `boids`, `forces` or
    /// empty for the scenario's own.
    #[wasm_bindgen(constructor)]
    pub fn new(scenario: &str, agents: usize, model: &str, seed: u64) -> Result<Crowd, JsError> {
        let model = match model {
            "" => None,
            m => Some(m.parse::<ModelKind>().map_err(js)?),
        };
        let options = Options {
            agents,
            model,
            seed,
            threads: 1,
        };
        Ok(Crowd {
            sim: scenarios::build(scenario, &options).map_err(js)?.sim,
        })
    }

    pub fn scenario_names() -> Vec<String> {
        scenarios::NAMES.iter().map(|s| s.to_string()).collect()
    }

    pub fn step(&mut self) -> Result<(), JsError> {
        self.sim.step().map_err(js)
    }

    pub fn len(&self) -> usize {
        self.sim.agents.len()
    }

    pub fn is_empty(&self) -> bool {
        self.sim.agents.is_empty()
    }

    /// Simulated seconds.
    pub fn time(&self) -> f32 {
        self.sim.time()
    }

    pub fn dt(&self) -> f32 {
        self.sim.params().dt
    }

    /// `x, y` per agent (the viewer maps y to its ground axis).
    pub fn positions(&self) -> Vec<f32> {
        self.sim
            .agents
            .position
            .iter()
            .flat_map(|p| [p.x, p.y])
            .collect()
    }

    pub fn velocities(&self) -> Vec<f32> {
        self.sim
            .agents
            .velocity
            .iter()
            .flat_map(|v| [v.x, v.y])
            .collect()
    }

    pub fn radii(&self) -> Vec<f32> {
        self.sim.agents.radius.clone()
    }

    /// Obstacle outlines as line segments `x0, y0, x1, y1`.
    pub fn obstacle_segments(&self) -> Vec<f32> {
        let mut out = Vec::new();
        for (vertices, closed) in &self.sim.obstacles.shapes {
            let n = vertices.len();
            let edges = if *closed { n } else { n.saturating_sub(1) };
            for i in 0..edges {
                let (a, b) = (vertices[i], vertices[(i + 1) % n]);
                out.extend_from_slice(&[a.x, a.y, b.x, b.y]);
            }
        }
        out
    }
}
