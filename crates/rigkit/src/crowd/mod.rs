//! Crowds: agents on the ground plane steered by boids, pairwise forces or ORCA, around static
//! and moving obstacles, with a limited field of view; scenarios and quality metrics.
//!
//! A step: rebuild the [`grid::Grid`] over the agents, compute preferred velocities from each
//! agent's [`steering::Steering`] program, let the [`sim::Model`] reconcile them with the
//! neighbours, integrate with a fixed time step. Moving obstacles are agents with zero
//! avoidance responsibility: they follow their preferred velocity and everyone else yields.

pub mod agents;
pub mod boids;
pub mod contacts;
pub mod forces;
pub mod fov;
pub mod grid;
pub mod linear_program;
pub mod metrics;
pub mod obstacles;
pub mod orca;
#[cfg(target_arch = "x86_64")]
mod orca_avx2;
pub mod scenarios;
pub mod sim;
pub mod steering;
pub mod team;

pub use agents::{AgentDef, Agents};
pub use metrics::{Metrics, Report};
pub use scenarios::Scenario;
pub use sim::{Model, Sim, SimParams};
