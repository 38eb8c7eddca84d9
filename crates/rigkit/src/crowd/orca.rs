//! ORCA, optimal reciprocal collision avoidance (van den Berg, Guy, Lin, Manocha 2011): each
//! neighbour and each nearby obstacle edge forbids a half-plane of velocities; the new velocity
//! is the one nearest the preferred velocity that all half-planes permit.

use glam::Vec2;

use super::agents::Agents;
use super::fov::Fov;
use super::grid::{AllBut, Grid, Neighbour};
use super::linear_program::{solve_2d, solve_3d, violation, Line};
use super::obstacles::Obstacles;

/// RVO2's agent parameters; the defaults are its circle example's.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrcaParams {
    /// Other agents farther than this are ignored (m).
    pub neighbour_dist: f32,
    /// At most this many nearest agents are considered, plus every agent close enough to touch
    /// within one step (a cap must never hide an imminent collision).
    pub max_neighbours: usize,
    /// Velocities are collision-free with other agents for this long (s).
    pub time_horizon: f32,
    /// ... and with obstacles for this long (s).
    pub time_horizon_obst: f32,
}

impl Default for OrcaParams {
    fn default() -> Self {
        OrcaParams {
            neighbour_dist: 15.0,
            max_neighbours: 10,
            time_horizon: 10.0,
            time_horizon_obst: 10.0,
        }
    }
}

/// Per-thread buffers, reused from agent to agent.
#[derive(Default)]
pub struct Scratch {
    lines: Vec<Line>,
    projected: Vec<Line>,
    neighbours: Vec<Neighbour>,
    edges: Vec<(f32, u32)>,
    covered_sq: f32,
}

impl Scratch {
    /// The neighbour buffer, for the models that need only that.
    pub fn neighbours(&mut self) -> &mut Vec<Neighbour> {
        &mut self.neighbours
    }

    /// After [`velocity`]: its neighbour list holds every other agent nearer than the square
    /// root of this (0 when it proves nothing), so the contact pass can reuse the query.
    pub fn covered_sq(&self) -> f32 {
        self.covered_sq
    }
}

/// What one ORCA evaluation reads besides the agent index.
pub struct Context<'a> {
    pub agents: &'a Agents,
    pub grid: &'a Grid,
    pub obstacles: &'a Obstacles,
    pub params: &'a OrcaParams,
    pub fov: Option<&'a Fov>,
    pub dt: f32,
    /// Agents nearer than this are always neighbours (squared, m²).
    pub contact_sq: f32,
    /// Each agent's search radius from the previous step (see [`velocity`]); missing or stale
    /// entries only cost time.
    pub hint: &'a [f32],
    /// Margin on the previous k-th distance for the first search (m). The k-th neighbour can
    /// recede by 2 v_max dt in a step but in a crowd rarely does; a miss costs the full-range
    /// search, never exactness.
    pub slack: f32,
}

/// The new velocity of agent `i`, and the radius worth searching first at the next step.
///
/// The neighbour query first tries the previous step's k-th distance plus a margin; when that
/// radius holds k neighbours they are exactly the k nearest within the full range, otherwise
/// the full range is searched. A jam's query then scans a few cells instead of
/// everything within the neighbour distance.
pub fn velocity(ctx: &Context, i: usize, scratch: &mut Scratch) -> (Vec2, f32) {
    #[cfg(target_arch = "x86_64")]
    if crate::cpu::avx2() {
        // SAFETY: the CPU has AVX2.
        return unsafe { velocity_avx2(ctx, i, scratch) };
    }
    velocity_in::<false>(ctx, i, scratch)
}

/// [`velocity`] with the agent half-planes built eight at a time ([`super::orca_avx2`]) and
/// the linear programs compiled for AVX2 (three-operand instructions, blends for the selects).
/// The same operations: no fused multiply-add (Rust never contracts), so the same bits as the
/// baseline build.
///
/// # Safety
/// The CPU must have AVX2 and POPCNT.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,popcnt")]
unsafe fn velocity_avx2(ctx: &Context, i: usize, scratch: &mut Scratch) -> (Vec2, f32) {
    velocity_in::<true>(ctx, i, scratch)
}

#[inline(always)]
fn velocity_in<const AVX2: bool>(ctx: &Context, i: usize, scratch: &mut Scratch) -> (Vec2, f32) {
    let a = ctx.agents;
    let (p, v, r, max_speed) = (a.position[i], a.velocity[i], a.radius[i], a.max_speed[i]);
    let pref = a.pref_velocity[i];
    scratch.covered_sq = 0.0;
    if a.responsibility[i] <= 0.0 {
        return (pref.clamp_length_max(max_speed), f32::INFINITY);
    }
    let Scratch {
        lines,
        projected,
        neighbours,
        edges,
        covered_sq,
    } = scratch;
    lines.clear();
    let obstacle_query = ObstacleQuery {
        position: p,
        velocity: v,
        radius: r,
        max_speed,
        horizon: ctx.params.time_horizon_obst,
    };
    obstacle_lines(ctx.obstacles, &obstacle_query, edges, lines);
    let obstacle_count = lines.len();

    let (range, k) = (ctx.params.neighbour_dist, ctx.params.max_neighbours);
    let query = |radius: f32, out: &mut Vec<Neighbour>| match ctx.fov {
        None => ctx
            .grid
            .k_nearest(p, radius, k, ctx.contact_sq, AllBut(i as u32), out),
        Some(f) => {
            let heading = super::fov::heading(v, pref);
            let sees = |j: u32, q: Vec2, d2: f32| j as usize != i && f.sees(p, heading, q, d2);
            ctx.grid.k_nearest(p, radius, k, ctx.contact_sq, sees, out)
        }
    };
    // The first radius must hold every contact neighbour, which are kept beyond k.
    let guess = ctx
        .hint
        .get(i)
        .copied()
        .unwrap_or(f32::INFINITY)
        .max(ctx.contact_sq.sqrt());
    let near_first = guess < range;
    if near_first {
        query(guess, neighbours);
    }
    if !near_first || neighbours.len() < k {
        query(range, neighbours);
    }
    let kth = k.checked_sub(1).and_then(|last| neighbours.get(last));
    let hint = match kth {
        Some(&(d2, _)) => d2.sqrt() + ctx.slack,
        None => f32::INFINITY,
    };
    // Everything nearer than the k-th is in the list, everything within the range when fewer
    // than k were found, everything within the keep radius always; a field of view hides some.
    if ctx.fov.is_none() {
        let found = match kth {
            Some(&(d2, _)) => d2,
            None if neighbours.len() < k => range * range,
            None => 0.0,
        };
        *covered_sq = found.max(ctx.contact_sq.min(range * range));
    }
    let inv_horizon = 1.0 / ctx.params.time_horizon;
    let inv_dt = 1.0 / ctx.dt;
    // Safety half-planes first: neighbours that could touch within this step get a half-plane
    // with the time step as horizon, kept hard when the full program is infeasible. The 3D
    // fallback then trades off far neighbours, never the contact ones (plain ORCA relaxes both
    // alike, which is where its overlaps in dense crowds come from).
    let me = Agent {
        index: i,
        inv_horizon,
        inv_dt,
        dt: ctx.dt,
    };
    match () {
        // SAFETY: the caller checked AVX2 and POPCNT; the neighbours are agents.
        #[cfg(target_arch = "x86_64")]
        _ if AVX2 => unsafe { super::orca_avx2::agent_lines(a, &me, neighbours, lines) },
        _ => agent_lines(a, &me, neighbours, lines),
    }
    let hard = lines.len() - neighbours.len();

    let mut result = Vec2::ZERO;
    let failed = solve_2d(lines, max_speed, pref, false, &mut result);
    if failed < hard {
        // Even the contact half-planes conflict: violate them least, obstacles hard.
        solve_3d(
            &lines[..hard],
            obstacle_count,
            failed,
            max_speed,
            &mut result,
            projected,
        );
    } else if failed < lines.len() {
        solve_3d(lines, hard, failed, max_speed, &mut result, projected);
    }
    (result, hint)
}

/// The agent whose half-planes [`agent_lines`] builds, with the time step that makes a line
/// hard.
pub(crate) struct Agent {
    pub index: usize,
    pub inv_horizon: f32,
    pub inv_dt: f32,
    pub dt: f32,
}

/// Appends to `lines` the hard half-planes (horizon `dt`) of the `neighbours` that could touch
/// agent `me` within one step, then the soft ones (horizon `1 / inv_horizon`) of every
/// neighbour, each in list order.
pub(crate) fn agent_lines(a: &Agents, me: &Agent, neighbours: &[Neighbour], lines: &mut Vec<Line>) {
    let i = me.index;
    let (p, v, r, max_speed) = (a.position[i], a.velocity[i], a.radius[i], a.max_speed[i]);
    for &(d2, j) in neighbours {
        let j = j as usize;
        let combined = r + a.radius[j];
        let reach = combined + (max_speed + a.max_speed[j]) * me.dt;
        if d2 < reach * reach {
            let (rel_pos, rel_vel) = (a.position[j] - p, v - a.velocity[j]);
            let share = a.share(i, j);
            lines.push(agent_line(rel_pos, rel_vel, combined, me.inv_dt, v, share));
        }
    }
    lines.extend(neighbours.iter().map(|&(_, j)| {
        let j = j as usize;
        let (rel_pos, rel_vel) = (a.position[j] - p, v - a.velocity[j]);
        let combined = r + a.radius[j];
        agent_line(rel_pos, rel_vel, combined, me.inv_horizon, v, a.share(i, j))
    }));
}

/// The half-plane of velocities that avoid one neighbour for the time horizon, taking `share`
/// of the needed change (section 4 of the paper). When the two already overlap, the paper asks
/// for separation within one time step; that is infeasible for everyone at once in a jam, so
/// the half-plane here only forbids approaching further and the contact projection separates.
#[inline(always)]
pub fn agent_line(
    rel_pos: Vec2,
    rel_vel: Vec2,
    combined: f32,
    inv_horizon: f32,
    v: Vec2,
    share: f32,
) -> Line {
    let dist_sq = rel_pos.length_squared();
    let combined_sq = combined * combined;
    let (direction, u);
    if dist_sq > combined_sq {
        let w = rel_vel - inv_horizon * rel_pos;
        let w_len_sq = w.length_squared();
        let dot1 = w.dot(rel_pos);
        if dot1 < 0.0 && dot1 * dot1 > combined_sq * w_len_sq {
            // Nearest boundary point is on the cut-off disc.
            let w_len = w_len_sq.sqrt();
            let unit_w = w / w_len;
            direction = Vec2::new(unit_w.y, -unit_w.x);
            u = (combined * inv_horizon - w_len) * unit_w;
        } else {
            // ... on one of the legs of the cone.
            let leg = (dist_sq - combined_sq).sqrt();
            direction = if rel_pos.perp_dot(w) > 0.0 {
                Vec2::new(
                    rel_pos.x * leg - rel_pos.y * combined,
                    rel_pos.x * combined + rel_pos.y * leg,
                ) / dist_sq
            } else {
                -Vec2::new(
                    rel_pos.x * leg + rel_pos.y * combined,
                    -rel_pos.x * combined + rel_pos.y * leg,
                ) / dist_sq
            };
            u = rel_vel.dot(direction) * direction - rel_vel;
        }
    } else {
        // Overlapping: stop approaching (always feasible for all agents at once, unlike
        // separating within one step); the contact projection separates them.
        let n = rel_pos.normalize_or(Vec2::X);
        direction = Vec2::new(n.y, -n.x);
        u = -rel_vel.dot(n).max(0.0) * n;
    }
    Line {
        point: v + share * u,
        direction,
    }
}

/// The agent an [`obstacle_lines`] query is for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObstacleQuery {
    /// Position, metres.
    pub position: Vec2,
    /// Current velocity, metres per second.
    pub velocity: Vec2,
    /// Radius, metres.
    pub radius: f32,
    /// Largest speed, metres per second (with `horizon`, how far edges matter).
    pub max_speed: f32,
    /// Time horizon against obstacles, seconds (positive).
    pub horizon: f32,
}

/// Half-planes for the obstacle edges near the agent of `query`, appended to `lines` nearest
/// first; an edge whose velocity obstacle is already excluded by earlier half-planes adds none
/// (section 5.1 of the paper). `edges` is scratch space.
pub fn obstacle_lines(
    obs: &Obstacles,
    query: &ObstacleQuery,
    edges: &mut Vec<(f32, u32)>,
    lines: &mut Vec<Line>,
) {
    let ObstacleQuery {
        position: p,
        velocity: v,
        radius: r,
        max_speed,
        horizon,
    } = *query;
    if obs.is_empty() {
        return;
    }
    let range = horizon * max_speed + r;
    edges.clear();
    for e in 0..obs.point.len() {
        let (a, b) = (obs.point[e], obs.point[obs.next[e] as usize]);
        // Only edges facing the agent (the agent on their right side).
        if (b - a).perp_dot(p - a) < 0.0 {
            let d2 = super::obstacles::segment_distance_sq(p, a, b);
            if d2 < range * range {
                edges.push((d2, e as u32));
            }
        }
    }
    edges.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));

    let inv = 1.0 / horizon;
    let r_sq = r * r;
    for &(_, e) in edges.iter() {
        let mut o1 = e as usize;
        let mut o2 = obs.next[o1] as usize;
        let rel1 = obs.point[o1] - p;
        let rel2 = obs.point[o2] - p;
        // Skip the edge when its whole velocity obstacle is already forbidden by a half-plane:
        // both cut-off centres at least r / horizon deep on a forbidden side.
        let covered = lines.iter().any(|l| {
            violation(l, inv * rel1) >= inv * r - 1e-5 && violation(l, inv * rel2) >= inv * r - 1e-5
        });
        if covered {
            continue;
        }
        let (d1, d2) = (rel1.length_squared(), rel2.length_squared());
        let edge = obs.point[o2] - obs.point[o1];
        let s = (-rel1).dot(edge) / edge.length_squared();
        let dist_line = (-rel1 - s * edge).length_squared();

        // Already touching: push straight out.
        if s < 0.0 && d1 <= r_sq {
            if obs.convex[o1] {
                lines.push(Line {
                    point: Vec2::ZERO,
                    direction: Vec2::new(-rel1.y, rel1.x).normalize_or_zero(),
                });
            }
            continue;
        }
        if s > 1.0 && d2 <= r_sq {
            if obs.convex[o2] && rel2.perp_dot(obs.direction[o2]) >= 0.0 {
                lines.push(Line {
                    point: Vec2::ZERO,
                    direction: Vec2::new(-rel2.y, rel2.x).normalize_or_zero(),
                });
            }
            continue;
        }
        if (0.0..=1.0).contains(&s) && dist_line <= r_sq {
            lines.push(Line {
                point: Vec2::ZERO,
                direction: -obs.direction[o1],
            });
            continue;
        }

        // The legs of the truncated cone of the edge (or of one vertex seen end-on).
        let left_of = |rel: Vec2, d: f32| {
            let leg = (d - r_sq).max(0.0).sqrt();
            Vec2::new(rel.x * leg - rel.y * r, rel.x * r + rel.y * leg) / d
        };
        let right_of = |rel: Vec2, d: f32| {
            let leg = (d - r_sq).max(0.0).sqrt();
            Vec2::new(rel.x * leg + rel.y * r, -rel.x * r + rel.y * leg) / d
        };
        let (mut left_leg, mut right_leg);
        if s < 0.0 && dist_line <= r_sq {
            if !obs.convex[o1] {
                continue;
            }
            o2 = o1;
            left_leg = left_of(rel1, d1);
            right_leg = right_of(rel1, d1);
        } else if s > 1.0 && dist_line <= r_sq {
            if !obs.convex[o2] {
                continue;
            }
            o1 = o2;
            left_leg = left_of(rel2, d2);
            right_leg = right_of(rel2, d2);
        } else {
            left_leg = if obs.convex[o1] {
                left_of(rel1, d1)
            } else {
                -obs.direction[o1]
            };
            right_leg = if obs.convex[o2] {
                right_of(rel2, d2)
            } else {
                obs.direction[o1]
            };
        }
        // A leg pointing into the neighbouring edge is replaced by that edge (and is "foreign").
        let left_neighbour = obs.prev[o1] as usize;
        let mut left_foreign = false;
        let mut right_foreign = false;
        if obs.convex[o1] && left_leg.perp_dot(-obs.direction[left_neighbour]) >= 0.0 {
            left_leg = -obs.direction[left_neighbour];
            left_foreign = true;
        }
        if obs.convex[o2] && right_leg.perp_dot(obs.direction[o2]) <= 0.0 {
            right_leg = obs.direction[o2];
            right_foreign = true;
        }

        let left_cut = inv * (obs.point[o1] - p);
        let right_cut = inv * (obs.point[o2] - p);
        let cut = right_cut - left_cut;
        let same = o1 == o2;
        let t = if same {
            0.5
        } else {
            (v - left_cut).dot(cut) / cut.length_squared()
        };
        let t_left = (v - left_cut).dot(left_leg);
        let t_right = (v - right_cut).dot(right_leg);

        if (t < 0.0 && t_left < 0.0) || (same && t_left < 0.0 && t_right < 0.0) {
            let w = (v - left_cut).normalize_or_zero();
            lines.push(Line {
                point: left_cut + r * inv * w,
                direction: Vec2::new(w.y, -w.x),
            });
            continue;
        }
        if t > 1.0 && t_right < 0.0 {
            let w = (v - right_cut).normalize_or_zero();
            lines.push(Line {
                point: right_cut + r * inv * w,
                direction: Vec2::new(w.y, -w.x),
            });
            continue;
        }
        // Not `!(0.0..=1.0).contains(&t)`: a NaN `t` must not take this branch.
        #[allow(clippy::manual_range_contains)]
        let d_cut = if t < 0.0 || t > 1.0 || same {
            f32::INFINITY
        } else {
            (v - (left_cut + t * cut)).length_squared()
        };
        let d_left = if t_left < 0.0 {
            f32::INFINITY
        } else {
            (v - (left_cut + t_left * left_leg)).length_squared()
        };
        let d_right = if t_right < 0.0 {
            f32::INFINITY
        } else {
            (v - (right_cut + t_right * right_leg)).length_squared()
        };
        if d_cut <= d_left && d_cut <= d_right {
            let direction = -obs.direction[o1];
            lines.push(Line {
                point: left_cut + r * inv * Vec2::new(-direction.y, direction.x),
                direction,
            });
        } else if d_left <= d_right {
            if !left_foreign {
                let direction = left_leg;
                lines.push(Line {
                    point: left_cut + r * inv * Vec2::new(-direction.y, direction.x),
                    direction,
                });
            }
        } else if !right_foreign {
            let direction = -right_leg;
            lines.push(Line {
                point: right_cut + r * inv * Vec2::new(-direction.y, direction.x),
                direction,
            });
        }
    }
}
