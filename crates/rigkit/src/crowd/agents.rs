//! The agents, structure-of-arrays: one `Vec` per attribute so that each pass of a step reads
//! only what it needs, contiguously.

use glam::Vec2;

use crate::{Error, Result};

/// What one agent is when it is added. Positions are on the ground plane (x, z as `Vec2`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AgentDef {
    /// Start position on the ground plane, metres.
    pub position: Vec2,
    /// Start velocity, m/s.
    pub velocity: Vec2,
    /// Where the agent is going, metres.
    pub goal: Vec2,
    /// Radius of the agent's disc, metres.
    pub radius: f32,
    /// Speed the agent would like to walk at (m/s).
    pub pref_speed: f32,
    /// Speed it may never exceed (m/s).
    pub max_speed: f32,
    /// Share of a collision the agent avoids (ORCA): 0.5 for a peer, 0 for a moving obstacle that
    /// ignores everyone (it walks at its preferred velocity), 1 for an agent that yields fully.
    pub responsibility: f32,
    /// Index into the simulation's table of steering programs.
    pub steering: u32,
}

impl Default for AgentDef {
    fn default() -> Self {
        AgentDef {
            position: Vec2::ZERO,
            velocity: Vec2::ZERO,
            goal: Vec2::ZERO,
            radius: 0.5,
            pref_speed: 1.3,
            max_speed: 2.0,
            responsibility: 0.5,
            steering: 0,
        }
    }
}

/// All agents of a simulation. Indices change when an agent is removed (swap-remove);
/// `id` is the stable name of each agent.
#[derive(Clone, Debug, Default)]
pub struct Agents {
    /// Stable id of each agent (indices change when an agent is removed).
    pub id: Vec<u32>,
    /// Positions, metres.
    pub position: Vec<Vec2>,
    /// Velocities, m/s.
    pub velocity: Vec<Vec2>,
    /// Preferred velocities of the current step, m/s.
    pub pref_velocity: Vec<Vec2>,
    /// Goals, metres.
    pub goal: Vec<Vec2>,
    /// Disc radii, metres.
    pub radius: Vec<f32>,
    /// Preferred speeds, m/s.
    pub pref_speed: Vec<f32>,
    /// Largest speeds, m/s.
    pub max_speed: Vec<f32>,
    /// Share of avoidance each agent takes on (0: it never yields).
    pub responsibility: Vec<f32>,
    /// Index of each agent's steering program in the simulation's table.
    pub steering: Vec<u32>,
    /// Index of each id ever issued (`u32::MAX` once removed).
    slot: Vec<u32>,
}

impl Agents {
    /// Number of agents.
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// Whether there are no agents.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Adds an agent and returns its stable id.
    pub fn add(&mut self, def: &AgentDef) -> Result<u32> {
        let finite = def.position.is_finite() && def.velocity.is_finite() && def.goal.is_finite();
        if !finite {
            return Err(Error::invalid(
                "agent",
                "position, velocity and goal must be finite",
            ));
        }
        if !(def.radius > 0.0 && def.radius.is_finite()) {
            return Err(Error::invalid(
                "agent.radius",
                format!("must be positive, got {}", def.radius),
            ));
        }
        if !(def.max_speed >= 0.0
            && def.max_speed.is_finite()
            && def.pref_speed >= 0.0
            && def.pref_speed.is_finite())
        {
            return Err(Error::invalid(
                "agent.max_speed",
                "speeds must be finite and non-negative",
            ));
        }
        if !(0.0..=1.0).contains(&def.responsibility) {
            return Err(Error::invalid(
                "agent.responsibility",
                format!("must be in [0, 1], got {}", def.responsibility),
            ));
        }
        let id = self.slot.len() as u32;
        self.slot.push(self.len() as u32);
        self.id.push(id);
        self.position.push(def.position);
        self.velocity.push(def.velocity);
        self.pref_velocity.push(Vec2::ZERO);
        self.goal.push(def.goal);
        self.radius.push(def.radius);
        self.pref_speed.push(def.pref_speed);
        self.max_speed.push(def.max_speed.max(def.pref_speed));
        self.responsibility.push(def.responsibility);
        self.steering.push(def.steering);
        Ok(id)
    }

    /// Removes the agent at `index`; the last agent takes its place.
    pub fn remove(&mut self, index: usize) -> Result<()> {
        if index >= self.len() {
            return Err(Error::invalid(
                "agent index",
                format!("{index} out of range (have {})", self.len()),
            ));
        }
        self.slot[self.id[index] as usize] = u32::MAX;
        self.id.swap_remove(index);
        if let Some(&moved) = self.id.get(index) {
            self.slot[moved as usize] = index as u32;
        }
        self.position.swap_remove(index);
        self.velocity.swap_remove(index);
        self.pref_velocity.swap_remove(index);
        self.goal.swap_remove(index);
        self.radius.swap_remove(index);
        self.pref_speed.swap_remove(index);
        self.max_speed.swap_remove(index);
        self.responsibility.swap_remove(index);
        self.steering.swap_remove(index);
        Ok(())
    }

    /// Index of the agent with stable id `id`.
    pub fn index_of(&self, id: u32) -> Option<usize> {
        self.slot
            .get(id as usize)
            .filter(|&&s| s != u32::MAX)
            .map(|&s| s as usize)
    }

    /// Agent `i`'s share of avoiding (or undoing) a collision with `j`: its part of their
    /// responsibilities, half when neither yields. Equal responsibilities, the common case,
    /// give the half without a division (one per neighbour in ORCA's half-planes and in the
    /// contact pushes; the quotient would be exactly 0.5 too).
    #[inline]
    pub fn share(&self, i: usize, j: usize) -> f32 {
        let (ri, rj) = (self.responsibility[i], self.responsibility[j]);
        if ri == rj || ri + rj <= 0.0 {
            0.5
        } else {
            ri / (ri + rj)
        }
    }

    /// The largest radius, 0 without agents.
    pub fn max_radius(&self) -> f32 {
        self.radius.iter().fold(0.0, |m, &r| m.max(r))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn add_remove_keeps_ids() {
        let mut a = Agents::default();
        for k in 0..4 {
            a.add(&AgentDef {
                position: Vec2::splat(k as f32),
                ..Default::default()
            })
            .unwrap();
        }
        a.remove(1).unwrap();
        assert_eq!(a.len(), 3);
        assert_eq!(a.index_of(1), None);
        let i = a.index_of(3).unwrap();
        assert_eq!(a.position[i], Vec2::splat(3.0));
        assert!(a.remove(7).is_err());
        assert!(a
            .add(&AgentDef {
                radius: -1.0,
                ..Default::default()
            })
            .is_err());
        assert!(a
            .add(&AgentDef {
                position: Vec2::NAN,
                ..Default::default()
            })
            .is_err());
    }
}
