//! Crowds: agents on the ground plane steered by boids, pairwise forces or ORCA, around static
//! and moving obstacles, with a limited field of view; scenarios and quality metrics.
//!
//! A step: rebuild the grid over the agents, compute preferred velocities from each
//! agent's [`Steering`] program, let the [`Model`] reconcile them with the
//! neighbours, integrate with a fixed time step. Moving obstacles are agents with zero
//! avoidance responsibility: they follow their preferred velocity and everyone else yields.

mod agents;
mod avoidance;
mod boids;
pub mod characters;
mod contacts;
mod forces;
mod fov;
mod grid;
mod linear_program;
mod metrics;
mod obstacles;
mod orca;
#[cfg(target_arch = "x86_64")]
mod orca_avx2;
pub mod scenarios;
mod scenarios_vision;
mod sim;
mod steering;
pub mod vision;
pub mod vision_steer;

pub use agents::{AgentDef, Agents};
pub use avoidance::{Onset, OnsetAt, OnsetSummary};
pub use boids::{BoidsParams, Rule};
pub use forces::{ForceParams, Profile};
pub use fov::Fov;
pub use metrics::{
    connected_groups, group_polarisation, polarisation, MetricParams, Metrics, Report,
};
pub use obstacles::{segment_distance_sq, Obstacles};
pub use orca::OrcaParams;
pub use scenarios::Scenario;
pub use sim::{Model, Sim, SimParams};
pub use steering::{Behaviour, Steering};
pub use vision_steer::{VisionParams, VisionRule};
