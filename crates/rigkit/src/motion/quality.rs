//! How well a controlled run did: distance to the desired trajectory, facing error, foot
//! sliding in contact, joint accelerations against the source's, spacing of transitions.

use glam::{Affine3A, Vec2, Vec3};

use crate::error::Result;
use crate::motion::controller::{closest_on_path, Input, RunReport};
use crate::motion::database::Database;
use crate::pose::local_to_model;

/// Figures of one run (see [`measure`]).
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct Quality {
    /// Mean distance of the character's root from the desired trajectory, m: for a path, from
    /// the path; for a stick, from the integral of the stick's velocity.
    pub desired_distance_mean: f32,
    /// Mean distance of the character's root from the spring-simulated root (the trajectory the
    /// controller asks the search for), m.
    pub simulated_distance_mean: f32,
    /// Median angle between the character's facing and the desired velocity (frames where the
    /// desired speed is above 0.2 m/s), degrees.
    pub facing_error_median_deg: f32,
    /// Mean horizontal motion per frame of a contact joint while the played frame marks contact, m.
    pub foot_sliding_mean: f32,
    /// Largest joint acceleration in the output and in the source ranges, m/s².
    pub max_acceleration: f32,
    /// Largest joint acceleration in the source ranges, m/s².
    pub source_max_acceleration: f32,
    /// Shortest time between two transitions, s (infinite with fewer than two).
    pub min_transition_interval: f32,
    /// Transitions made.
    pub transitions: usize,
    /// Searches made.
    pub searches: usize,
    /// Queries where the box search and brute force disagreed.
    pub search_mismatches: usize,
}

/// Largest second difference of world joint positions inside the database's ranges, m/s².
pub fn source_max_acceleration(db: &Database) -> f32 {
    let n = db.joints();
    let dt = 1.0 / db.frame_rate;
    let mut worst = 0.0f32;
    for r in &db.ranges {
        for f in r.start + 1..r.end.saturating_sub(1) {
            for j in 1..n {
                let a = db.positions[(f - 1) * n + j] - 2.0 * db.positions[f * n + j]
                    + db.positions[(f + 1) * n + j];
                worst = worst.max(a.length() / (dt * dt));
            }
        }
    }
    worst
}

/// Measures a run of `input`.
pub fn measure(db: &Database, input: &Input, run: &RunReport) -> Result<Quality> {
    let n = db.joints();
    let dt = 1.0 / db.frame_rate;
    let frames = run.root.len();
    let mut q = Quality {
        transitions: run.transitions.len(),
        searches: run.searches,
        search_mismatches: run.mismatches,
        ..Default::default()
    };
    if frames == 0 {
        return Ok(q);
    }
    // Desired trajectory.
    let mut desired = Vec::with_capacity(frames);
    let mut p = input.start().0;
    let mut d = 0.0;
    for f in 0..frames {
        match input {
            Input::Path { points, .. } => d += closest_on_path(points, run.root[f]).1,
            Input::Stick { .. } => {
                desired.push(p);
                p += run.desired_velocity[f] * dt;
                d += desired[f].distance(run.root[f]);
            }
        }
    }
    q.desired_distance_mean = d / frames as f32;
    q.simulated_distance_mean = run
        .root
        .iter()
        .zip(&run.simulated)
        .map(|(a, b)| a.distance(*b))
        .sum::<f32>()
        / frames as f32;
    let mut angles: Vec<f32> = (0..frames)
        .filter(|&f| run.desired_velocity[f].length() > 0.2)
        .map(|f| {
            let a = run.facing[f];
            let b = run.desired_velocity[f].normalize();
            a.angle_to(b).abs().to_degrees()
        })
        .collect();
    angles.sort_by(f32::total_cmp);
    q.facing_error_median_deg = angles.get(angles.len() / 2).copied().unwrap_or(0.0);
    // World positions of the output.
    let mut model = vec![Affine3A::IDENTITY; n];
    let mut world: Vec<Vec3> = Vec::with_capacity(frames * n);
    for f in 0..frames {
        local_to_model(&db.skeleton, &run.poses[f * n..(f + 1) * n], &mut model)?;
        world.extend(model.iter().map(|m| Vec3::from(m.translation)));
    }
    let mut slide = 0.0;
    let mut count = 0;
    for f in 1..frames {
        for side in 0..2 {
            if run.contacts[f][side] && run.contacts[f - 1][side] {
                let j = db.roles.legs[side][3];
                let m = world[f * n + j] - world[(f - 1) * n + j];
                slide += Vec2::new(m.x, m.z).length();
                count += 1;
            }
        }
    }
    q.foot_sliding_mean = if count > 0 { slide / count as f32 } else { 0.0 };
    let mut worst = 0.0f32;
    for f in 1..frames.saturating_sub(1) {
        for j in 1..n {
            let a = world[(f - 1) * n + j] - 2.0 * world[f * n + j] + world[(f + 1) * n + j];
            worst = worst.max(a.length() / (dt * dt));
        }
    }
    q.max_acceleration = worst;
    q.source_max_acceleration = source_max_acceleration(db);
    q.min_transition_interval = run
        .transitions
        .windows(2)
        .map(|w| (w[1] - w[0]) as f32 * dt)
        .fold(f32::INFINITY, f32::min);
    Ok(q)
}
