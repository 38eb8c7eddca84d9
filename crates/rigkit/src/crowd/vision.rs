//! Synthetic vision: each agent renders a 1D ring of rays over its field of view, on the CPU,
//! and measures per pixel what the visible point does relative to it.
//!
//! The ring is a depth buffer of `pixels` rays spread evenly over the field of view around the
//! agent's heading. The other agents are discs: each disc within range, found through the
//! grid, is rasterised into the pixels its angular extent covers (ray–circle intersection per
//! covered pixel, nearest wins), and covers at least its nearest pixel so that a small far
//! disc never falls between two rays. Obstacle edges facing the agent within range are
//! intersected with every ray. Each pixel then keeps the visible point (depth along its ray)
//! and that point's velocity: the other agent's, or zero for an obstacle.
//!
//! [`Ring::measure`] turns that into the four per-pixel quantities of Ondřej et al. 2010 and
//! Dutra et al. 2017, for the visible point `r` (relative position) moving at `w` relative to
//! the agent:
//! - time to closest approach `ttca = -(r · w) / |w|²` (infinite when `w` is zero),
//! - distance of closest approach `dca = |r + ttca w|`,
//! - bearing angle, the pixel's angle from the heading (positive to the left),
//! - its time derivative `(r × w) / |r|²` (world frame: turning on the spot does not change it).
//!
//! Each pass over the pixels is a plain loop over structure-of-arrays with selects instead of
//! branches, which the compiler vectorises.

use glam::Vec2;

use super::agents::Agents;
use super::grid::Grid;
use super::obstacles::{segment_distance_sq, Obstacles};
use crate::{Error, Result};

/// The ring's resolution, opening and reach.
#[derive(Clone, Debug, PartialEq)]
pub struct View {
    pixels: usize,
    fov: f32,
    range: f32,
    /// Cosine and sine of each pixel's bearing.
    cos: Vec<f32>,
    sin: Vec<f32>,
}

impl View {
    /// A ring of `pixels` rays over `fov` radians (up to 2π) centred on the heading, seeing
    /// `range` metres. Errors on zero pixels, an opening outside (0, 2π] or a non-positive range.
    pub fn new(pixels: usize, fov: f32, range: f32) -> Result<View> {
        if pixels == 0 || pixels > 4096 {
            return Err(Error::invalid(
                "vision.pixels",
                format!("must be in 1..=4096, got {pixels}"),
            ));
        }
        if !(fov > 0.0 && fov <= std::f32::consts::TAU) {
            return Err(Error::invalid(
                "vision.fov",
                format!("must be in (0, 2π], got {fov}"),
            ));
        }
        if !(range > 0.0 && range.is_finite()) {
            return Err(Error::invalid(
                "vision.range",
                format!("must be positive, got {range}"),
            ));
        }
        let step = fov / pixels as f32;
        let bearing = |k: usize| -0.5 * fov + (k as f32 + 0.5) * step;
        Ok(View {
            pixels,
            fov,
            range,
            cos: (0..pixels).map(|k| bearing(k).cos()).collect(),
            sin: (0..pixels).map(|k| bearing(k).sin()).collect(),
        })
    }

    /// Number of rays.
    pub fn pixels(&self) -> usize {
        self.pixels
    }

    /// Total opening, radians.
    pub fn fov(&self) -> f32 {
        self.fov
    }

    /// How far the rays reach, metres.
    pub fn range(&self) -> f32 {
        self.range
    }

    /// Angle between two neighbouring rays, radians.
    pub fn step(&self) -> f32 {
        self.fov / self.pixels as f32
    }

    /// Bearing of pixel `k` from the heading, radians (positive to the left).
    pub fn bearing(&self, k: usize) -> f32 {
        -0.5 * self.fov + (k as f32 + 0.5) * self.step()
    }
}

/// What an agent's ring is rendered from.
pub struct Scene<'a> {
    /// The agents, as the grid was built over them.
    pub agents: &'a Agents,
    /// The grid over `agents`' positions (cells at least as wide as the view's range is
    /// fastest; any cell size finds the same discs).
    pub grid: &'a Grid,
    /// The static obstacles.
    pub obstacles: &'a Obstacles,
    /// The largest agent radius ([`Agents::max_radius`], once per step: it is a pass over
    /// all agents).
    pub max_radius: f32,
}

/// Pixel value of a ray that hit nothing.
pub const NOTHING: u32 = u32::MAX;
/// Pixel value of a ray that hit an obstacle edge.
pub const OBSTACLE: u32 = u32::MAX - 1;

/// One agent's rendered ring, structure-of-arrays, reused from agent to agent: the render
/// (depth, what was hit, its velocity) and the measures ([`Ring::measure`]).
#[derive(Clone, Debug, Default)]
pub struct Ring {
    /// Ray directions, world frame.
    ex: Vec<f32>,
    ey: Vec<f32>,
    depth: Vec<f32>,
    object: Vec<u32>,
    ux: Vec<f32>,
    uy: Vec<f32>,
    ttca: Vec<f32>,
    dca: Vec<f32>,
    rate: Vec<f32>,
    /// |w| / |r|² per pixel: with a distance `d`, `d · reach` is the bearing rate at which the
    /// point passes `d` from the agent's centre.
    reach: Vec<f32>,
    heading: Vec2,
}

impl Ring {
    /// Depth of each pixel's visible point along its ray, metres (the view's range: nothing).
    pub fn depth(&self) -> &[f32] {
        &self.depth
    }

    /// What each pixel sees: an agent index, [`OBSTACLE`] or [`NOTHING`].
    pub fn object(&self) -> &[u32] {
        &self.object
    }

    /// Time to closest approach of each pixel's point, seconds (negative: receding; infinite:
    /// nothing seen or no relative motion). After [`Ring::measure`].
    pub fn ttca(&self) -> &[f32] {
        &self.ttca
    }

    /// Distance of closest approach of each pixel's point to the agent's centre, metres
    /// (infinite: nothing seen). After [`Ring::measure`].
    pub fn dca(&self) -> &[f32] {
        &self.dca
    }

    /// Time derivative of each pixel's bearing angle, rad/s, positive counter-clockwise
    /// (0: nothing seen). After [`Ring::measure`].
    pub fn bearing_rate(&self) -> &[f32] {
        &self.rate
    }

    /// |w| / |r|² of each pixel (0: nothing seen): the bearing rate of a point passing at
    /// distance `d` is `d` times this. After [`Ring::measure`].
    pub fn reach(&self) -> &[f32] {
        &self.reach
    }

    /// The heading the ring was rendered around (unit).
    pub fn heading(&self) -> Vec2 {
        self.heading
    }

    /// Direction of ray `k`, world frame (unit).
    pub fn ray(&self, k: usize) -> Vec2 {
        Vec2::new(self.ex[k], self.ey[k])
    }

    /// Velocity of the point pixel `k` sees (zero for an obstacle or nothing).
    pub fn point_velocity(&self, k: usize) -> Vec2 {
        Vec2::new(self.ux[k], self.uy[k])
    }

    /// Renders agent `i`'s view: agent `i` at its position, looking along unit `heading`.
    pub fn render(&mut self, view: &View, scene: &Scene, i: usize, heading: Vec2) {
        let n = view.pixels;
        let range = view.range;
        for v in [
            &mut self.ex,
            &mut self.ey,
            &mut self.depth,
            &mut self.ux,
            &mut self.uy,
            &mut self.ttca,
            &mut self.dca,
            &mut self.rate,
            &mut self.reach,
        ] {
            v.resize(n, 0.0);
        }
        self.object.clear();
        self.object.resize(n, NOTHING);
        self.heading = heading;
        let (hx, hy) = (heading.x, heading.y);
        for k in 0..n {
            let (c, s) = (view.cos[k], view.sin[k]);
            self.ex[k] = hx * c - hy * s;
            self.ey[k] = hy * c + hx * s;
            self.depth[k] = range;
            self.ux[k] = 0.0;
            self.uy[k] = 0.0;
        }
        let a = scene.agents;
        let p = a.position[i];
        let step = view.step();
        let half = 0.5 * view.fov;
        let wraps = view.fov >= std::f32::consts::TAU;
        // Neighbours whose disc reaches into the range.
        let reach = range + scene.max_radius;
        scene.grid.for_each_within(p, reach, |j, q, d2| {
            let j = j as usize;
            if j == i {
                return;
            }
            let c = q - p;
            let rho = a.radius[j];
            let inside = d2 <= rho * rho;
            let phi = heading.perp_dot(c).atan2(heading.dot(c));
            let beta = if inside {
                std::f32::consts::FRAC_PI_2
            } else {
                (rho / d2.sqrt()).asin()
            };
            // Pixels whose centres lie within the disc's angular extent.
            let lo = ((phi - beta + half) / step - 0.5).ceil();
            let hi = ((phi + beta + half) / step - 0.5).floor();
            let (lo, hi) = if lo <= hi {
                (lo as i64, hi as i64)
            } else {
                // Narrower than a pixel: its nearest pixel.
                let k = ((phi + half) / step - 0.5).round() as i64;
                (k, k)
            };
            let u = a.velocity[j];
            let c2 = d2 - rho * rho;
            for k in lo..=hi {
                let k = if wraps {
                    k.rem_euclid(n as i64) as usize
                } else if (0..n as i64).contains(&k) {
                    k as usize
                } else {
                    continue;
                };
                let b = self.ex[k] * c.x + self.ey[k] * c.y;
                let t = if inside {
                    0.0
                } else {
                    (b - (b * b - c2).max(0.0).sqrt()).max(0.0)
                };
                if t < self.depth[k] {
                    self.depth[k] = t;
                    self.object[k] = j as u32;
                    self.ux[k] = u.x;
                    self.uy[k] = u.y;
                }
            }
        });
        self.render_obstacles(scene.obstacles, p, range);
    }

    /// Intersects every ray with the obstacle edges facing `p` within `range`.
    fn render_obstacles(&mut self, obs: &Obstacles, p: Vec2, range: f32) {
        let range_sq = range * range;
        for e in 0..obs.point.len() {
            let (a, b) = (obs.point[e], obs.point[obs.next[e] as usize]);
            let ab = b - a;
            // The free side of an edge is its right; a polyline has one edge per side.
            if ab.perp_dot(p - a) >= 0.0 || segment_distance_sq(p, a, b) >= range_sq {
                continue;
            }
            let ap = a - p;
            let num_t = ap.perp_dot(ab);
            for k in 0..self.depth.len() {
                let e = Vec2::new(self.ex[k], self.ey[k]);
                let den = e.perp_dot(ab);
                // Ray p + t e meets a + s ab: t = (ap × ab) / (e × ab), s = (ap × e) / (e × ab).
                let (t, s) = (num_t / den, ap.perp_dot(e) / den);
                if den != 0.0 && t >= 0.0 && (0.0..=1.0).contains(&s) && t < self.depth[k] {
                    self.depth[k] = t;
                    self.object[k] = OBSTACLE;
                    self.ux[k] = 0.0;
                    self.uy[k] = 0.0;
                }
            }
        }
    }

    /// Per pixel: ttca, dca, bearing rate and reach of the visible point relative to an agent
    /// moving at `velocity` (see the module's formulas). Pixels that see nothing get an
    /// infinite ttca and dca and zero rates.
    pub fn measure(&mut self, velocity: Vec2, range: f32) {
        let n = self.depth.len();
        let (vx, vy) = (velocity.x, velocity.y);
        let (ex, ey, depth) = (&self.ex[..n], &self.ey[..n], &self.depth[..n]);
        let (ux, uy) = (&self.ux[..n], &self.uy[..n]);
        let (ttca, dca) = (&mut self.ttca[..n], &mut self.dca[..n]);
        let (rate, reach) = (&mut self.rate[..n], &mut self.reach[..n]);
        for k in 0..n {
            let seen = depth[k] < range;
            let (rx, ry) = (depth[k] * ex[k], depth[k] * ey[k]);
            let (wx, wy) = (ux[k] - vx, uy[k] - vy);
            let w2 = wx * wx + wy * wy;
            let moving = w2 > 1e-12;
            let t = if moving {
                -(rx * wx + ry * wy) / w2
            } else {
                0.0
            };
            let (dx, dy) = (rx + t * wx, ry + t * wy);
            let r2 = (rx * rx + ry * ry).max(1e-12);
            ttca[k] = if seen && moving { t } else { f32::INFINITY };
            dca[k] = if seen {
                (dx * dx + dy * dy).sqrt()
            } else {
                f32::INFINITY
            };
            rate[k] = if seen { (rx * wy - ry * wx) / r2 } else { 0.0 };
            reach[k] = if seen { w2.sqrt() / r2 } else { 0.0 };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::crowd::AgentDef;

    fn scene_of(defs: &[AgentDef]) -> (Agents, Grid) {
        let mut a = Agents::default();
        for d in defs {
            a.add(d).unwrap();
        }
        let mut g = Grid::default();
        g.build(&a.position, 5.0);
        (a, g)
    }

    /// A disc straight ahead: the covered pixels are those within asin(ρ/d) of the heading,
    /// their depths the ray–circle distances, and the measures match closed forms.
    #[test]
    fn disc_ahead_depth_and_measures() {
        let me = AgentDef {
            position: Vec2::ZERO,
            velocity: Vec2::new(1.0, 0.0),
            ..Default::default()
        };
        let other = AgentDef {
            position: Vec2::new(10.0, 0.0),
            velocity: Vec2::new(-1.0, 0.5),
            radius: 1.0,
            ..Default::default()
        };
        let (a, g) = scene_of(&[me, other]);
        let obstacles = Obstacles::default();
        let scene = Scene {
            agents: &a,
            grid: &g,
            obstacles: &obstacles,
            max_radius: a.max_radius(),
        };
        let view = View::new(64, std::f32::consts::PI, 20.0).unwrap();
        let mut ring = Ring::default();
        ring.render(&view, &scene, 0, Vec2::X);
        ring.measure(a.velocity[0], view.range());
        let half = (1.0f32 / 10.0).asin();
        for k in 0..64 {
            let bearing = view.bearing(k);
            let covered = bearing.abs() <= half;
            assert_eq!(ring.object()[k] == 1, covered, "pixel {k} at {bearing}");
            if !covered {
                assert_eq!(ring.depth()[k], 20.0);
                assert!(ring.ttca()[k].is_infinite() && ring.bearing_rate()[k] == 0.0);
                continue;
            }
            // Ray-circle by the law of cosines: t² - 2 t d cos b + d² - ρ² = 0.
            let (d, rho) = (10.0f64, 1.0f64);
            let b = bearing as f64;
            let t = d * b.cos() - (rho * rho - d * d * b.sin().powi(2)).sqrt();
            assert!((ring.depth()[k] as f64 - t).abs() < 1e-4, "depth {k}");
            let r = Vec2::from_angle(bearing) * t as f32;
            let w = Vec2::new(-2.0, 0.5);
            let ttca = -r.dot(w) / w.length_squared();
            assert!((ring.ttca()[k] - ttca).abs() < 1e-4);
            assert!((ring.dca()[k] - (r + ttca * w).length()).abs() < 1e-4);
            assert!((ring.bearing_rate()[k] - r.perp_dot(w) / r.length_squared()).abs() < 1e-5);
        }
    }

    /// A wall across the view: every ray hits it at distance / cos(bearing); a disc behind the
    /// wall is hidden.
    #[test]
    fn wall_occludes() {
        let me = AgentDef::default();
        let behind = AgentDef {
            position: Vec2::new(6.0, 0.0),
            ..Default::default()
        };
        let (a, g) = scene_of(&[me, behind]);
        let mut obstacles = Obstacles::default();
        obstacles
            .add_polyline(&[Vec2::new(4.0, -50.0), Vec2::new(4.0, 50.0)])
            .unwrap();
        let scene = Scene {
            agents: &a,
            grid: &g,
            obstacles: &obstacles,
            max_radius: a.max_radius(),
        };
        let view = View::new(32, 2.0, 20.0).unwrap();
        let mut ring = Ring::default();
        ring.render(&view, &scene, 0, Vec2::X);
        for k in 0..32 {
            assert_eq!(ring.object()[k], OBSTACLE);
            let t = 4.0 / view.bearing(k).cos();
            assert!((ring.depth()[k] - t).abs() < 1e-4);
        }
        ring.measure(Vec2::new(2.0, 0.0), view.range());
        // Walking straight at a wall: every point reaches its closest approach when the agent
        // is level with it, dca its lateral offset.
        for k in 0..32 {
            let r = ring.ray(k) * ring.depth()[k];
            assert!((ring.ttca()[k] - r.x / 2.0).abs() < 1e-4);
            assert!((ring.dca()[k] - r.y.abs()).abs() < 1e-4);
        }
    }

    #[test]
    fn refuses_bad_views() {
        assert!(View::new(0, 1.0, 1.0).is_err());
        assert!(View::new(8, 7.0, 1.0).is_err());
        assert!(View::new(8, 1.0, f32::NAN).is_err());
        assert!(View::new(8, std::f32::consts::TAU, 1.0).is_ok());
    }
}
