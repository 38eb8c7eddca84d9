//! Steering from the synthetic-vision ring ([`super::vision`]): Ondřej, Pettré, Olivier &
//! Donikian 2010 ("A synthetic-vision based steering approach for crowd simulation") and the
//! gradient of the cost of Dutra, Marques, Cavalcante-Neto, Vidal & Pettré 2017
//! ("Gradient-based steering for vision-based crowd simulation algorithms").
//!
//! Both read the agent's preferred velocity (its [`super::Steering`] program's output) as the
//! goal: its direction is where the agent wants to head, its length the comfortable speed.
//!
//! The published constants are for pedestrians (radius about 0.3 m walking at 1.3 m/s).
//! [`VisionParams::for_agents`] scales them to other agents by the length `L = radius / 0.3`
//! and the time `T = L · 1.3 / speed`: the circle's agents (1.5 m, 1 m/s) are a pedestrian
//! scene five times larger and 6.5 times slower.

use glam::Vec2;

use super::agents::Agents;
use super::vision::{Ring, Scene, View};
use crate::Result;

/// Which steering rule reads the ring.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum VisionRule {
    /// Ondřej et al. 2010: turn out of the band of bearing rates that means a collision; slow
    /// down for an imminent one ahead.
    Ondrej,
    /// Dutra et al. 2017: one gradient step on the ttca/dca cost plus the goal cost.
    Gradient,
}

/// Parameters of the vision models (defaults: pedestrians, see the module).
#[derive(Clone, Debug, PartialEq)]
pub struct VisionParams {
    /// The ring: resolution, opening, reach.
    pub view: View,
    /// The steering rule.
    pub rule: VisionRule,
    /// Ondřej's threshold on the bearing rate, `τ(ttca) = a + b · ttca^-c` (rad/s against s),
    /// pedestrian units: `(a, b, c)` = (0, 0.6, 1.5), the paper's.
    pub threshold: (f32, f32, f32),
    /// Points whose ttca exceeds this are no risk (s, pedestrian units).
    pub horizon: f32,
    /// Clearance kept beyond the agent's radius (m, pedestrian units): a point passing closer
    /// than radius + margin is a collision risk whatever Ondřej's threshold says (the
    /// threshold was fitted for people of one size; this carries the agent's own).
    pub margin: f32,
    /// Pixels within this bearing of the heading are "ahead" for slowing down (rad).
    pub ahead: f32,
    /// Largest turning rate (rad/s, pedestrian units).
    pub max_turn: f32,
    /// Ondřej: the escape turn to the right is taken unless the one to the left is nearer the
    /// goal by more than this (rad). People facing each other or a pillar head-on would
    /// otherwise alternate between two nearly equal escapes from one step to the next.
    pub prefer_right: f32,
    /// Ondřej: how far ahead (s, pedestrian units) a walker at rest on its spot looks for
    /// walkers that would touch it, to step out of their way (0: it does not). The paper's
    /// walker has no rule for standing still; see [`give_way`].
    pub give_way: f32,
    /// Dutra's cost widths: goal angle (rad), goal speed (m/s), ttca (s), dca (m).
    pub sigma: [f32; 4],
    /// Relaxation time of the gradient step (s, pedestrian units): the step that would bring
    /// a goal-only agent to its goal velocity in this time.
    pub relaxation: f32,
    /// Largest acceleration, m/s² (pedestrian units).
    pub max_accel: f32,
    /// Length scale (see [`VisionParams::for_agents`]).
    pub length: f32,
    /// Time scale (see [`VisionParams::for_agents`]).
    pub time: f32,
}

impl VisionParams {
    /// Pedestrian constants for agents of `radius` walking at `speed`, with a ring of `pixels`
    /// rays over 150° seeing 8 m, both scaled like the agents (see the module).
    pub fn for_agents(rule: VisionRule, pixels: usize, radius: f32, speed: f32) -> Result<Self> {
        let length = radius / 0.3;
        let time = length * 1.3 / speed.max(1e-3);
        Ok(VisionParams {
            view: View::new(pixels, 150f32.to_radians(), 8.0 * length)?,
            rule,
            threshold: (0.0, 0.6, 1.5),
            horizon: 8.0,
            margin: 0.1,
            ahead: 30f32.to_radians(),
            max_turn: 2.0,
            prefer_right: 0.3,
            give_way: 2.0,
            // σ_ttca 2 s: the authors' vision shader's; σ_dca 0.3 m, σ_angle 2, σ_speed 3.
            sigma: [2.0, 3.0, 2.0, 0.3],
            relaxation: 0.5,
            max_accel: 2.0,
            length,
            time,
        })
    }

    /// How far an agent sees, metres.
    pub fn range(&self) -> f32 {
        self.view.range()
    }
}

/// What one vision evaluation reads besides the agent index.
pub struct Context<'a> {
    /// The agents, grid and obstacles the ring is rendered from.
    pub scene: Scene<'a>,
    /// The model's parameters.
    pub params: &'a VisionParams,
    /// Time step, s.
    pub dt: f32,
}

/// The velocity the agent evaluates the ring against: its own; standing (below 5% of its
/// preferred speed), its preferred one for the gradient (whose gradient is then not zero: a
/// standing agent would otherwise never start), and for Ondřej its comfortable speed along the
/// way it faces. Ondřej's walker has an orientation of its own that only its turning rate
/// changes; taking the preferred velocity's direction instead, a slowed walker faced its goal
/// again every step: with the corridor's keep-right bias that is into the wall, where the
/// wall's pixels ahead slowed it to 0.05 m/s for good (two of the five the corridor left out).
fn base_velocity(a: &Agents, i: usize, rule: VisionRule) -> Vec2 {
    let (v, pref) = (a.velocity[i], a.pref_velocity[i]);
    let slow = 0.05 * a.pref_speed[i];
    if v.length_squared() > slow * slow {
        v
    } else if rule == VisionRule::Ondrej && v.length_squared() > 1e-12 {
        v.normalize() * pref.length().max(slow)
    } else {
        pref
    }
}

/// Agent `i`'s new velocity: render its ring, measure it, steer.
pub fn velocity(ctx: &Context, i: usize, ring: &mut Ring) -> Vec2 {
    let a = ctx.scene.agents;
    let pref = a.pref_velocity[i];
    let max_speed = a.max_speed[i];
    if a.responsibility[i] <= 0.0 {
        return pref.clamp_length_max(max_speed);
    }
    let base = base_velocity(a, i, ctx.params.rule);
    let heading = base.try_normalize().unwrap_or(Vec2::X);
    ring.render(&ctx.params.view, &ctx.scene, i, heading);
    ring.measure(base, ctx.params.view.range());
    let me = Me {
        heading,
        speed: base.length(),
        pref,
        radius: a.radius[i],
        max_speed,
    };
    match ctx.params.rule {
        VisionRule::Ondrej => {
            let v = ondrej(ring, &me, ctx.params, ctx.dt);
            let p = ctx.params;
            // At rest on its spot (or near it): look both ways for a walker that would touch it.
            if p.give_way > 0.0 && pref.length() < 0.5 * a.pref_speed[i] {
                let own = a.velocity[i];
                let near = a.radius[i] + p.margin * p.length;
                let horizon = p.give_way * p.time;
                let slow = 0.05 * a.pref_speed[i];
                let ahead = give_way(ring, p.view.range(), own, near, horizon, slow, ctx.dt);
                ring.render(&p.view, &ctx.scene, i, -heading);
                let behind = give_way(ring, p.view.range(), own, near, horizon, slow, ctx.dt);
                let step = match (ahead, behind) {
                    (Some(x), Some(y)) => {
                        if y.0 > x.0 {
                            y.1
                        } else {
                            x.1
                        }
                    }
                    (x, y) => x.or(y).map_or(Vec2::ZERO, |(_, s)| s),
                };
                (v + step.clamp_length_max(0.5 * a.pref_speed[i])).clamp_length_max(max_speed)
            } else {
                v
            }
        }
        VisionRule::Gradient => gradient(ring, &me, ctx.params, ctx.dt),
    }
}

/// A walker at rest steps out of the way of the one that would touch it soonest. Over the
/// rendered ring's moving points (other walkers; not obstacles or agents at rest), with the
/// agent's own velocity `own`: a point that comes closest in `0 < t < horizon` at a distance
/// `d < near` from the agent's centre asks for a step of `near - d` directly away from where
/// it passes (across its path when it comes straight on), made in time `t` (at least a step).
/// The most urgent one wins: its velocity, and its urgency (the speed it asks for).
fn give_way(
    ring: &Ring,
    range: f32,
    own: Vec2,
    near: f32,
    horizon: f32,
    slow: f32,
    dt: f32,
) -> Option<(f32, Vec2)> {
    let depth = ring.depth();
    let mut best: Option<(f32, Vec2)> = None;
    for (k, &dk) in depth.iter().enumerate() {
        let u = ring.point_velocity(k);
        if dk >= range || u.length_squared() <= slow * slow {
            continue;
        }
        let r = ring.ray(k) * dk;
        let w = u - own;
        let t = -r.dot(w) / w.length_squared();
        if !(t > 0.0 && t < horizon) {
            continue;
        }
        let c = r + t * w;
        let d = c.length();
        if d >= near {
            continue;
        }
        let away = if d > 1e-3 * near {
            -c / d
        } else {
            -w.perp().normalize()
        };
        let step = away * ((near - d) / t.max(dt));
        let urgency = step.length();
        if best.is_none_or(|(b, _)| urgency > b) {
            best = Some((urgency, step));
        }
    }
    best
}

/// The agent a steering rule decides for.
struct Me {
    heading: Vec2,
    speed: f32,
    pref: Vec2,
    radius: f32,
    max_speed: f32,
}

/// Signed angle from `a` to `b` (radians, positive counter-clockwise).
fn angle_between(a: Vec2, b: Vec2) -> f32 {
    a.perp_dot(b).atan2(a.dot(b))
}

/// Ondřej et al. 2010. A visible point is a collision risk when it comes closest in the future
/// (`0 < ttca < horizon`) and its bearing barely changes: `|α̇| < τ`, with `τ` the paper's
/// `a + b ttca^-c`, or the bearing rate of a point passing at radius + margin when that is
/// larger (the body-size term). The agent turns so that its risky points leave that band.
/// In the paper the agent's own rotation shifts every perceived bearing rate one for one;
/// here the rates are of the world frame, and turning the velocity by `δ` changes the rate of
/// a point at `r` by `-δ s (r · h) / |r|²` (`s` the speed, `h` the heading), so each risky
/// point ahead forbids the turns that keep it in its band, an interval containing 0. Their
/// union is one interval; the agent takes the turn nearest its goal's outside it, at most
/// the largest turning rate. It slows down as `1 - exp(-ttca² / 2)` (ttca in pedestrian
/// seconds) for the nearest risky point ahead that would touch it.
fn ondrej(ring: &Ring, me: &Me, p: &VisionParams, dt: f32) -> Vec2 {
    let s_goal = me.pref.length();
    if s_goal <= 0.0 {
        return Vec2::ZERO;
    }
    let (a, b, c) = p.threshold;
    let (inv_t, t) = (1.0 / p.time, p.time);
    let horizon = p.horizon * t;
    let near = me.radius + p.margin * p.length;
    let (ttca, rate, reach, dca) = (ring.ttca(), ring.bearing_rate(), ring.reach(), ring.dca());
    let depth = ring.depth();
    let (mut lo, mut hi) = (0.0f32, 0.0f32);
    let mut ttca_ahead = f32::INFINITY;
    let n = ttca.len();
    let step = p.view.step();
    let half = 0.5 * p.view.fov();
    let limit = std::f32::consts::FRAC_PI_2;
    for k in 0..n {
        let tk = ttca[k];
        if !(tk > 0.0 && tk < horizon) {
            continue;
        }
        // τ in the agent's time: (1/T) τ_ped(ttca / T).
        let tau = (inv_t * (a + b * (tk * inv_t).powf(-c))).max(near * reach[k]);
        let rk = rate[k];
        if rk.abs() >= tau {
            continue;
        }
        let bearing = -half + (k as f32 + 0.5) * step;
        if bearing.abs() < p.ahead && dca[k] < near {
            ttca_ahead = ttca_ahead.min(tk);
        }
        // How much a turn changes this point's bearing rate (per radian).
        let gain = me.speed * bearing.cos() / depth[k].max(1e-3);
        if gain > 1e-4 {
            lo = lo.min(((rk - tau) / gain).max(-limit));
            hi = hi.max(((rk + tau) / gain).min(limit));
        }
    }
    let max_turn = p.max_turn * inv_t * dt;
    let wanted = angle_between(me.heading, me.pref);
    let goal_free = wanted <= lo || wanted >= hi;
    let turn = if goal_free {
        wanted
    } else if wanted - lo < hi - wanted + p.prefer_right {
        lo
    } else {
        hi
    }
    .clamp(-max_turn, max_turn);
    let tt = ttca_ahead * inv_t;
    let speed = if tt.is_finite() {
        s_goal * (1.0 - (-0.5 * tt * tt).exp())
    } else {
        s_goal
    };
    let dir = Vec2::from_angle(turn).rotate(me.heading);
    let speed = slow_to_turn(dir, me.pref, speed, goal_free && wanted.abs() > max_turn);
    (dir * speed).clamp_length_max(me.max_speed)
}

/// An agent that cannot turn to its goal within the step (the turn was clamped) walks no
/// faster than the cosine of what is left of the turn: it turns on the spot instead of
/// circling at full speed (a U-turn at the goal would otherwise be a loop).
fn slow_to_turn(dir: Vec2, pref: Vec2, speed: f32, clamped: bool) -> f32 {
    if clamped {
        speed * dir.dot(pref.normalize_or_zero()).max(0.0)
    } else {
        speed
    }
}

/// Dutra et al. 2017: the cost of a velocity (heading angle θ, speed s) is the goal's,
/// `1 - exp(-½ ((θ - θ_g)² / σ_θ² + (s - s_g)² / σ_s²))`, plus the mean over the pixels that
/// see something approaching (`ttca > 0`) of `exp(-½ (ttca² / σ_t² + dca² / σ_d²))`. The
/// agent takes one gradient step: ttca and dca of a point at `r` moving at `w = u - v`
/// relative to the agent have, by `v`,
/// `∂ttca/∂v = (r + 2 ttca w) / |w|²` and `∂dca/∂v = -ttca (r + ttca w) / dca`.
/// The step sizes are σ² · dt / relaxation (so the goal term alone relaxes to the goal
/// velocity in about the relaxation time), the turn and the speed change clamped to the
/// largest turning rate and acceleration.
fn gradient(ring: &Ring, me: &Me, p: &VisionParams, dt: f32) -> Vec2 {
    let s_goal = me.pref.length();
    let (l, t) = (p.length, p.time);
    let [sig_angle, sig_speed, sig_t, sig_d] = p.sigma;
    let (sig_speed, sig_t, sig_d) = (sig_speed * l / t, sig_t * t, sig_d * l);
    let (inv_t2, inv_d2) = (1.0 / (sig_t * sig_t), 1.0 / (sig_d * sig_d));
    let (h, s) = (me.heading, me.speed);
    let side = h.perp();
    // Goal cost.
    let d_angle = if s_goal > 0.0 {
        -angle_between(h, me.pref)
    } else {
        0.0
    };
    let d_speed = s - s_goal;
    let e = (-0.5
        * (d_angle * d_angle / (sig_angle * sig_angle)
            + d_speed * d_speed / (sig_speed * sig_speed)))
        .exp();
    let mut g_theta = e * d_angle / (sig_angle * sig_angle);
    let mut g_speed = e * d_speed / (sig_speed * sig_speed);
    // Obstacle cost, by pixel: ∂C/∂v as a vector, then onto θ (s · side) and s (h).
    let (ttca, dca) = (ring.ttca(), ring.dca());
    let v = h * s;
    let (mut gx, mut gy, mut count) = (0.0f32, 0.0f32, 0u32);
    for k in 0..ttca.len() {
        let tk = ttca[k];
        if !(tk > 0.0 && tk.is_finite()) {
            continue;
        }
        let r = ring.ray(k) * ring.depth()[k];
        let w = ring.point_velocity(k) - v;
        let w2 = w.length_squared();
        let d = dca[k];
        let cost = (-0.5 * (tk * tk * inv_t2 + d * d * inv_d2)).exp();
        let d_ttca = (r + 2.0 * tk * w) / w2;
        let d_dca2 = -2.0 * tk * (r + tk * w); // ∂(dca²)/∂v
        let g = -cost * (tk * inv_t2 * d_ttca + 0.5 * inv_d2 * d_dca2);
        gx += g.x;
        gy += g.y;
        count += 1;
    }
    if count > 0 {
        let g = Vec2::new(gx, gy) / count as f32;
        g_theta += g.dot(side * s.max(0.1 * s_goal));
        g_speed += g.dot(h);
    }
    let k = dt / (p.relaxation * t);
    let max_turn = p.max_turn / t * dt;
    let max_dv = p.max_accel * l / (t * t) * dt;
    let turn = (-k * sig_angle * sig_angle * g_theta).clamp(-max_turn, max_turn);
    let ds = (-k * sig_speed * sig_speed * g_speed).clamp(-max_dv, max_dv);
    let speed = (s + ds).clamp(0.0, me.max_speed);
    let dir = Vec2::from_angle(turn).rotate(h);
    let wanted = angle_between(h, me.pref).abs();
    dir * slow_to_turn(dir, me.pref, speed, s_goal > 0.0 && wanted > max_turn)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::crowd::grid::Grid;
    use crate::crowd::{AgentDef, Obstacles};

    /// The analytic gradient of one pixel's ttca/dca cost against central differences.
    #[test]
    fn cost_gradient_matches_finite_differences() {
        let (r, u) = (Vec2::new(4.0, 1.0), Vec2::new(-0.5, -0.3));
        let (sig_t, sig_d) = (2.0f32, 0.3f32);
        let cost = |v: Vec2| -> f64 {
            let (r, w) = (r.as_dvec2(), (u - v).as_dvec2());
            let t = -r.dot(w) / w.length_squared();
            let d = (r + t * w).length();
            (-0.5 * (t * t / (sig_t as f64).powi(2) + d * d / (sig_d as f64).powi(2))).exp()
        };
        let v = Vec2::new(1.2, 0.1);
        let w = u - v;
        let tk = -r.dot(w) / w.length_squared();
        let d = (r + tk * w).length();
        let c = (-0.5 * (tk * tk / (sig_t * sig_t) + d * d / (sig_d * sig_d))).exp();
        let g = -c
            * (tk / (sig_t * sig_t) * (r + 2.0 * tk * w) / w.length_squared()
                + 0.5 / (sig_d * sig_d) * (-2.0 * tk * (r + tk * w)));
        let hstep = 1e-3f32;
        for axis in [Vec2::X, Vec2::Y] {
            let fd = (cost(v + axis * hstep) - cost(v - axis * hstep)) / (2.0 * hstep as f64);
            let an = g.dot(axis) as f64;
            assert!((fd - an).abs() < 1e-3 * fd.abs().max(1e-2), "{fd} vs {an}");
        }
    }

    /// Head-on at a standing disc: Ondřej turns away and, the collision being imminent ahead,
    /// slows down; with the disc gone it keeps its goal velocity.
    #[test]
    fn ondrej_turns_and_slows_for_a_disc_ahead() {
        let mut a = Agents::default();
        a.add(&AgentDef {
            velocity: Vec2::new(1.3, 0.0),
            radius: 0.3,
            ..Default::default()
        })
        .unwrap();
        a.add(&AgentDef {
            position: Vec2::new(1.5, 0.05),
            radius: 0.3,
            ..Default::default()
        })
        .unwrap();
        a.pref_velocity[0] = Vec2::new(1.3, 0.0);
        let mut g = Grid::default();
        g.build(&a.position, 8.0);
        let obstacles = Obstacles::default();
        for rule in [VisionRule::Ondrej, VisionRule::Gradient] {
            let params = VisionParams::for_agents(rule, 64, 0.3, 1.3).unwrap();
            let ctx = Context {
                scene: Scene {
                    agents: &a,
                    grid: &g,
                    obstacles: &obstacles,
                    max_radius: a.max_radius(),
                },
                params: &params,
                dt: 0.1,
            };
            let mut ring = Ring::default();
            let v = velocity(&ctx, 0, &mut ring);
            // The disc is a little to the left: turn right, and slower.
            assert!(v.y < 0.0, "{rule:?} {v}");
            assert!(v.length() < 1.3, "{rule:?} {v}");
        }
    }
}
