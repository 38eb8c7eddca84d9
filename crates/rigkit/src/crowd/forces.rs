//! Pairwise distance forces (social-force style): each neighbour pushes or pulls along the line
//! between the two agents with a magnitude that depends only on their distance.

use glam::Vec2;

use super::grid::Neighbour;
use super::grid::Neighbourhood;

/// Magnitude of the force as a function of centre distance `d`; positive repels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Profile {
    /// `strength / s^power` with `s` the gap between the two surfaces (floored at 1 cm).
    InverseDistance {
        /// Force at a 1 m gap, m/s².
        strength: f32,
        /// Exponent of the fall-off.
        power: f32,
    },
    /// `amplitude · exp(−d² / 2σ²)`; a negative amplitude attracts.
    Gaussian {
        /// Force at zero distance, m/s².
        amplitude: f32,
        /// Width σ of the bell, metres.
        sigma: f32,
    },
    /// Lennard-Jones-like `24ε/d · (2(σ/d)¹² − (σ/d)⁶)` with σ set so that the force vanishes
    /// at contact (`d = r_i + r_j`): repulsive inside, weakly attractive outside.
    LennardJones {
        /// Strength ε of the force.
        epsilon: f32,
    },
}

impl Profile {
    /// Repulsion magnitude at centre distance `d` for two agents whose radii sum to
    /// `combined_radius`.
    #[inline]
    pub fn magnitude(&self, d: f32, combined_radius: f32) -> f32 {
        match *self {
            Profile::InverseDistance { strength, power } => {
                strength / (d - combined_radius).max(0.01).powf(power)
            }
            Profile::Gaussian { amplitude, sigma } => {
                amplitude * (-(d * d) / (2.0 * sigma * sigma)).exp()
            }
            Profile::LennardJones { epsilon } => {
                let sigma = combined_radius / 2f32.powf(1.0 / 6.0);
                let s6 = (sigma / d.max(0.3 * sigma)).powi(6);
                24.0 * epsilon / d.max(0.3 * sigma) * (2.0 * s6 * s6 - s6)
            }
        }
    }
}

/// Pairwise social forces: each neighbour pushes by the summed profiles.
#[derive(Clone, Debug, PartialEq)]
pub struct ForceParams {
    /// Profiles summed, each with its weight.
    pub profiles: Vec<(Profile, f32)>,
    /// Neighbours farther than this are ignored (m).
    pub range: f32,
    /// At most this many nearest neighbours push.
    pub max_neighbours: usize,
    /// Time to relax towards the preferred velocity (s).
    pub relaxation: f32,
    /// Largest acceleration (m/s²).
    pub max_force: f32,
}

impl Default for ForceParams {
    fn default() -> Self {
        ForceParams {
            profiles: vec![(
                Profile::InverseDistance {
                    strength: 0.6,
                    power: 1.0,
                },
                1.0,
            )],
            range: 4.0,
            max_neighbours: 16,
            relaxation: 0.5,
            max_force: 8.0,
        }
    }
}

/// The acceleration of agent `i`.
pub fn acceleration(
    n: &Neighbourhood,
    i: usize,
    params: &ForceParams,
    neighbours: &mut Vec<Neighbour>,
) -> Vec2 {
    let a = n.agents;
    let p = a.position[i];
    n.neighbours(i, params.range, params.max_neighbours, neighbours);
    let mut acc = (a.pref_velocity[i] - a.velocity[i]) / params.relaxation.max(1e-3);
    for &(d2, j) in neighbours.iter() {
        let j = j as usize;
        let d = d2.sqrt();
        let dir = if d > 0.0 {
            (p - a.position[j]) / d
        } else {
            Vec2::X
        };
        let combined = a.radius[i] + a.radius[j];
        let m: f32 = params
            .profiles
            .iter()
            .map(|(prof, w)| w * prof.magnitude(d, combined))
            .sum();
        acc += m * dir;
    }
    acc.clamp_length_max(params.max_force)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Closed forms: the Lennard-Jones profile vanishes at contact and its minimum (the
    /// attraction peak) is at d = (26/7)^(1/6) σ; the Gaussian halves at d = σ√(2 ln 2).
    #[test]
    fn profiles_closed_forms() {
        let lj = Profile::LennardJones { epsilon: 1.0 };
        assert!(lj.magnitude(1.0, 1.0).abs() < 1e-5);
        assert!(lj.magnitude(0.9, 1.0) > 0.0 && lj.magnitude(1.1, 1.0) < 0.0);
        let sigma = 1.0 / 2f32.powf(1.0 / 6.0);
        let d_min = (26.0f32 / 7.0).powf(1.0 / 6.0) * sigma;
        let f = |d: f32| lj.magnitude(d, 1.0);
        assert!(f(d_min) < f(d_min - 0.01) && f(d_min) < f(d_min + 0.01));
        let g = Profile::Gaussian {
            amplitude: 2.0,
            sigma: 0.5,
        };
        assert!((g.magnitude(0.5 * (2.0 * 2f32.ln()).sqrt(), 0.0) - 1.0).abs() < 1e-5);
        let inv = Profile::InverseDistance {
            strength: 1.0,
            power: 2.0,
        };
        assert!((inv.magnitude(1.5, 1.0) - 4.0).abs() < 1e-5);
    }
}
