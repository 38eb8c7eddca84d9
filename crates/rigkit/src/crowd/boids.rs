//! Boids (Reynolds 1987): separation, alignment and cohesion, each a steering force computed
//! from the neighbours within its own radius and combined with weights.

use glam::Vec2;

use super::grid::Neighbour;
use super::grid::Neighbourhood;

/// One rule: how strongly it steers and how far it looks (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rule {
    /// How strongly the rule steers.
    pub weight: f32,
    /// How far the rule looks, metres.
    pub radius: f32,
}

/// Reynolds' boids: separation, alignment and cohesion, plus the pull of the preferred velocity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoidsParams {
    /// Steering away from close neighbours.
    pub separation: Rule,
    /// Steering toward the neighbours' mean velocity.
    pub alignment: Rule,
    /// Steering toward the neighbours' centre.
    pub cohesion: Rule,
    /// Steering towards the preferred velocity (goal, cruise, steering behaviours).
    pub preferred: f32,
    /// Largest steering acceleration (m/s²).
    pub max_force: f32,
    /// Topological cap: only the nearest this many neighbours count (starlings use ~7).
    pub max_neighbours: usize,
}

impl Default for BoidsParams {
    fn default() -> Self {
        BoidsParams {
            separation: Rule {
                weight: 3.0,
                radius: 1.0,
            },
            alignment: Rule {
                weight: 2.0,
                radius: 8.0,
            },
            cohesion: Rule {
                weight: 0.6,
                radius: 6.0,
            },
            preferred: 0.5,
            max_force: 4.0,
            max_neighbours: 16,
        }
    }
}

impl BoidsParams {
    /// The farthest any rule looks, metres.
    pub fn range(&self) -> f32 {
        self.separation
            .radius
            .max(self.alignment.radius)
            .max(self.cohesion.radius)
    }
}

/// Reynolds' "desired velocity minus velocity", with the desired speed at `speed`.
#[inline]
fn steer(desired_dir: Vec2, speed: f32, v: Vec2, max_force: f32) -> Vec2 {
    match desired_dir.try_normalize() {
        Some(d) => (d * speed - v).clamp_length_max(max_force),
        None => Vec2::ZERO,
    }
}

/// The acceleration of agent `i`.
pub fn acceleration(
    n: &Neighbourhood,
    i: usize,
    params: &BoidsParams,
    neighbours: &mut Vec<Neighbour>,
) -> Vec2 {
    let a = n.agents;
    let (p, v) = (a.position[i], a.velocity[i]);
    let speed = a.max_speed[i];
    n.neighbours(i, params.range(), params.max_neighbours, neighbours);
    let (mut away, mut heading, mut centre) = (Vec2::ZERO, Vec2::ZERO, Vec2::ZERO);
    let (mut n_align, mut n_coh) = (0u32, 0u32);
    let sep_r = params.separation.radius;
    for &(d2, j) in neighbours.iter() {
        let j = j as usize;
        let q = a.position[j];
        // Separation measured between surfaces, so that bigger agents keep further apart.
        let surface = (d2.sqrt() - a.radius[i] - a.radius[j]).max(1e-3);
        if surface < sep_r {
            away += (p - q).normalize_or_zero() * (sep_r / surface - 1.0);
        }
        if d2 <= params.alignment.radius.powi(2) {
            heading += a.velocity[j].normalize_or_zero();
            n_align += 1;
        }
        if d2 <= params.cohesion.radius.powi(2) {
            centre += q;
            n_coh += 1;
        }
    }
    let mf = params.max_force;
    let mut acc = params.preferred * (a.pref_velocity[i] - v).clamp_length_max(mf);
    if away != Vec2::ZERO {
        // Separation grows without bound as boids close in: it must win over the other rules.
        acc += params.separation.weight
            * (away.normalize() * speed - v).clamp_length_max(mf)
            * away.length().max(1.0);
    }
    if n_align > 0 {
        acc += params.alignment.weight * steer(heading, speed, v, mf);
    }
    if n_coh > 0 {
        acc += params.cohesion.weight * steer(centre / n_coh as f32 - p, speed, v, mf);
    }
    acc
}
