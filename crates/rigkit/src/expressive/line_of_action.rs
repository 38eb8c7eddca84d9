//! Line-of-action posing (Guay, Cani & Ronfard, "The Line of Action: an Intuitive Interface for
//! Expressive Character Posing", SIGGRAPH Asia 2013): a chain of the skeleton is posed so that
//! its projection in a view follows a 2D curve, with the bones in arc-length order along it,
//! and the rest of the body kept (every other joint's local transform is unchanged).
//!
//! The curve is first placed on the chain: translated so that it starts at the chain root's
//! projection and scaled about that point so that its length equals the chain's length. The
//! chain's projected line is then matched to the curve by arc length over its whole length, as
//! Guay et al. do (not only at the joints): each bone's points, at arc length `s` along the
//! chain, should project onto the curve point at `s`. Minimising the squared distance over
//! every bone (weighted by its length) is a linear least-squares problem in the joints' view
//! positions, tridiagonal in the joint index, solved exactly; a few bones thus straddle an S
//! or a C (joints just outside the bends) instead of cutting its corners with chords through
//! points on it. Projected bones longer than their bone are shortened, root to tip. Since a
//! bone's projection is never longer than the bone, each target is then reached exactly by
//! giving the bone the depth that makes up its length (keeping the side of the view plane it
//! //! was on). Of this polyline and the joints on the curve at their arc-length fractions, the
//! solve keeps the one nearer the curve (mean distance of points along the bones);
//! [`LineOfAction::whole_line`] off always puts the joints on the curve.
//! The solve is a block coordinate descent over the chain's local rotations, root to tip:
//! each joint takes the rotation that puts its child on its target (the smallest turn from
//! where it points), projected into the joint's [`Limit`] — so no limit is ever violated — and
//! repeated sweeps let later joints make up for clamped ones. [`LineOfAction::solve`] allocates
//! only the placed curve (and its two parts for a line through the hips).
//!
//! A line may also run from one extremity to another through the hips (Guay et al.'s body
//! line, head to foot): [`LineOfAction::new`] makes it from two branches of their common
//! ancestor, and [`LineOfAction::solve`] poses both on the one placed curve, the leg starting
//! beside it by the pelvis, and searches the hips' rotation with both (see there). The fit is
//! always measured against the curve as placed ([`LineOfAction::placed_curve`]), in one piece.
//!
//! [`space_time`] poses a clip from a sequence of curves over time (Guay et al. 2015's moving
//! line), warm-starting each frame from the last.

use glam::{Affine3A, Quat, Vec2, Vec3};
use serde::Deserialize;

use crate::error::{Error, Result};
use crate::expressive::Frames;
use crate::ik::Limit;
use crate::math::Transform;
use crate::pose::local_to_model;
use crate::skeleton::Skeleton;

/// The view the curve is drawn in: front (`u = x, v = y`, depth `z`) or side (`u = z, v = y`,
/// depth `x`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum View {
    /// Seen from the front (the X–Y plane).
    Front,
    /// Seen from the side (the Z–Y plane).
    Side,
}

impl View {
    /// The view-plane coordinates of `p`.
    pub fn project(self, p: Vec3) -> Vec2 {
        match self {
            View::Front => Vec2::new(p.x, p.y),
            View::Side => Vec2::new(p.z, p.y),
        }
    }

    /// Depth of `p` along the viewing axis.
    pub fn depth(self, p: Vec3) -> f32 {
        match self {
            View::Front => p.z,
            View::Side => p.x,
        }
    }

    /// The point with view coordinates `uv` at `depth`.
    pub fn unproject(self, uv: Vec2, depth: f32) -> Vec3 {
        match self {
            View::Front => Vec3::new(uv.x, uv.y, depth),
            View::Side => Vec3::new(depth, uv.y, uv.x),
        }
    }
}

impl std::str::FromStr for View {
    type Err = Error;
    fn from_str(s: &str) -> Result<View> {
        match s {
            "front" => Ok(View::Front),
            "side" => Ok(View::Side),
            _ => Err(Error::invalid(
                format!("view '{s}'"),
                "expected front or side",
            )),
        }
    }
}

/// A 2D polyline in the view plane (model units), with its cumulative arc length.
#[derive(Clone, Debug, PartialEq)]
pub struct Curve {
    points: Vec<Vec2>,
    arc: Vec<f32>,
    /// Bounding box (min, max) of each run of [`BOX_SEGMENTS`] segments, so that
    /// [`Curve::distance`] passes over the runs that cannot hold the nearest point.
    boxes: Vec<[Vec2; 2]>,
}

/// Segments per bounding box of a [`Curve`].
const BOX_SEGMENTS: usize = 8;

/// Bounding boxes of the runs of [`BOX_SEGMENTS`] segments of `points`.
fn segment_boxes(points: &[Vec2]) -> Vec<[Vec2; 2]> {
    points
        .windows(2)
        .collect::<Vec<_>>()
        .chunks(BOX_SEGMENTS)
        .map(|run| {
            run.iter()
                .fold([Vec2::INFINITY, Vec2::NEG_INFINITY], |b, w| {
                    [b[0].min(w[0]).min(w[1]), b[1].max(w[0]).max(w[1])]
                })
        })
        .collect()
}

/// The layout of `curve.json`: `{"points": [[u, v], ...]}` (a polyline) or
/// `{"bezier": [[u, v], ...]}` (cubic Bézier control points, `3k + 1` of them).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CurveFile {
    points: Option<Vec<[f32; 2]>>,
    bezier: Option<Vec<[f32; 2]>>,
}

impl Curve {
    /// A polyline of at least two distinct, finite points (repeated points are dropped).
    pub fn new(points: &[Vec2]) -> Result<Curve> {
        if let Some(i) = points.iter().position(|p| !p.is_finite()) {
            return Err(Error::invalid(format!("curve point {i}"), "is not finite"));
        }
        let mut pts: Vec<Vec2> = Vec::with_capacity(points.len());
        for &p in points {
            if pts.last().is_none_or(|&l: &Vec2| (p - l).length() > 0.0) {
                pts.push(p);
            }
        }
        if pts.len() < 2 {
            return Err(Error::invalid(
                "curve",
                "needs at least two distinct points",
            ));
        }
        let mut arc = vec![0.0f32; pts.len()];
        for i in 1..pts.len() {
            arc[i] = arc[i - 1] + (pts[i] - pts[i - 1]).length();
        }
        let boxes = segment_boxes(&pts);
        Ok(Curve {
            points: pts,
            arc,
            boxes,
        })
    }

    /// A cubic Bézier spline from `3k + 1` control points, sampled 32 times per segment.
    pub fn from_bezier(control: &[Vec2]) -> Result<Curve> {
        if control.len() < 4 || !(control.len() - 1).is_multiple_of(3) {
            return Err(Error::invalid(
                "bezier curve",
                format!("{} control points (expected 3k + 1, k >= 1)", control.len()),
            ));
        }
        let mut pts = vec![control[0]];
        for seg in control.windows(4).step_by(3) {
            for k in 1..=32 {
                let t = k as f32 / 32.0;
                let r = 1.0 - t;
                pts.push(
                    seg[0] * (r * r * r)
                        + seg[1] * (3.0 * r * r * t)
                        + seg[2] * (3.0 * r * t * t)
                        + seg[3] * (t * t * t),
                );
            }
        }
        Curve::new(&pts)
    }

    /// Reads `curve.json` text.
    pub fn from_json(text: &str) -> Result<Curve> {
        let f: CurveFile =
            serde_json::from_str(text).map_err(|e| Error::invalid("curve json", e.to_string()))?;
        let to = |v: Vec<[f32; 2]>| v.into_iter().map(Vec2::from).collect::<Vec<_>>();
        match (f.points, f.bezier) {
            (Some(p), None) => Curve::new(&to(p)),
            (None, Some(b)) => Curve::from_bezier(&to(b)),
            _ => Err(Error::invalid(
                "curve json",
                "give exactly one of \"points\" or \"bezier\"",
            )),
        }
    }

    /// The polyline's points.
    pub fn points(&self) -> &[Vec2] {
        &self.points
    }

    /// Total length.
    pub fn length(&self) -> f32 {
        self.arc[self.arc.len() - 1]
    }

    /// The point at arc length `s` (clamped).
    pub fn at(&self, s: f32) -> Vec2 {
        let s = s.clamp(0.0, self.length());
        let i = self
            .arc
            .partition_point(|&a| a < s)
            .clamp(1, self.points.len() - 1);
        let (a0, a1) = (self.arc[i - 1], self.arc[i]);
        let u = if a1 > a0 { (s - a0) / (a1 - a0) } else { 0.0 };
        self.points[i - 1].lerp(self.points[i], u)
    }

    /// Distance from `p` to the polyline (the nearest of its segments; runs of segments whose
    /// bounding box is farther than the nearest found so far are passed over, starting from
    /// the run whose box is nearest).
    pub fn distance(&self, p: Vec2) -> f32 {
        let box_d2 = |b: &[Vec2; 2]| (b[0] - p).max(p - b[1]).max(Vec2::ZERO).length_squared();
        let run_d2 = |r: usize, best: f32| {
            let end = ((r + 1) * BOX_SEGMENTS).min(self.points.len() - 1);
            (r * BOX_SEGMENTS..end).fold(best, |best, i| {
                let (a, d) = (self.points[i], self.points[i + 1] - self.points[i]);
                let t = ((p - a).dot(d) / d.length_squared()).clamp(0.0, 1.0);
                best.min((a + d * t - p).length_squared())
            })
        };
        let first = (0..self.boxes.len())
            .min_by(|&a, &b| box_d2(&self.boxes[a]).total_cmp(&box_d2(&self.boxes[b])))
            .unwrap_or(0);
        let mut best = run_d2(first, f32::INFINITY);
        for (r, b) in self.boxes.iter().enumerate() {
            if r != first && box_d2(b) <= best {
                best = run_d2(r, best);
            }
        }
        best.sqrt()
    }

    /// The curve moved so that it starts at `start` and scaled about it to `length`.
    pub fn placed(&self, start: Vec2, length: f32) -> Curve {
        self.mapped(self.points[0], start, length / self.length())
    }

    /// The curve scaled by `k` (> 0) about `from`, then moved so that `from` lands on `to`.
    pub fn mapped(&self, from: Vec2, to: Vec2, k: f32) -> Curve {
        let map = |q: Vec2| to + (q - from) * k;
        Curve {
            points: self.points.iter().map(|&q| map(q)).collect(),
            arc: self.arc.iter().map(|a| a * k).collect(),
            boxes: self
                .boxes
                .iter()
                .map(|b| [map(b[0]).min(map(b[1])), map(b[0]).max(map(b[1]))])
                .collect(),
        }
    }

    /// The curve cut at arc length `s` (strictly inside it) into the part before and after.
    pub fn split_at(&self, s: f32) -> Result<(Curve, Curve)> {
        let i = self.arc.partition_point(|&a| a < s);
        let mid = self.at(s);
        let mut a = self.points[..i.min(self.points.len())].to_vec();
        a.push(mid);
        let mut b = vec![mid];
        b.extend(self.points[i.min(self.points.len())..].iter().copied());
        Ok((Curve::new(&a)?, Curve::new(&b)?))
    }

    /// The same curve traversed from its end.
    pub fn reversed(&self) -> Curve {
        let mut p = self.points.clone();
        p.reverse();
        Curve::new(&p).unwrap_or_else(|_| self.clone())
    }
}

/// A default limit for line-of-action posing: a swing cone of `swing` radians about the
/// joint's rest bone direction (the rest offset of `child`, the joint's child in the chain) and
/// a twist of ±`twist` about it, relative to the rest rotation.
pub fn cone_limit(skeleton: &Skeleton, child: usize, swing: f32, twist: f32) -> Result<Limit> {
    let axis = skeleton.rest_pose()[child].translation;
    let axis = axis.try_normalize().unwrap_or(Vec3::Y);
    Limit::swing_twist(axis, swing, -twist, twist)
}

/// How a solve went.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fit {
    /// Mean distance of the chain's projected joints (below the root) to their curve targets.
    pub mean_target_error: f32,
    /// Mean distance of the chain's projected joints to the placed curve.
    pub mean_curve_distance: f32,
    /// Mean distance to the placed curve of 8 points along each projected bone (the whole
    /// line, not only its joints: a bone is a chord of the curve's arc).
    pub mean_line_distance: f32,
    /// Solver sweeps used (for a line through the hips, the sweeps of one solve times the
    /// number of poses tried: the first and each candidate of the hips' search).
    pub sweeps: u32,
}

/// A chain posed onto curves: joints, limits and scratch, sized once.
#[derive(Clone, Debug)]
pub struct LineOfAction {
    chain_joints: Vec<usize>,
    /// Limit of each chain joint (relative to the rest rotation), or none.
    pub limits: Vec<Option<Limit>>,
    rest: Vec<Quat>,
    /// Arc-length fraction of each joint along the chain (0 at the root).
    fraction: Vec<f32>,
    model: Vec<Affine3A>,
    chain_model: Vec<Affine3A>,
    chain_targets: Vec<Vec2>,
    /// Scratch of the tridiagonal least-squares solve (diagonal, off-diagonal, right side).
    diag: Vec<f32>,
    off: Vec<f32>,
    rhs: Vec<Vec2>,
    on_curve: Vec<Vec2>,
    /// Fit the whole projected line to the curve by arc length (the default); when false each
    /// joint aims at the curve point at its arc-length fraction.
    pub whole_line: bool,
    /// Sweeps of the coordinate descent (the first places every bone; later ones recover from
    /// clamped limits).
    pub sweeps: u32,
    /// For a line through the hips (two branches from a common joint): the second branch, from
    /// the common joint's child toward the line's end; `self` is then the branch from the
    /// common joint to the line's start, posed on the first part of the curve reversed.
    branch: Option<Box<LineOfAction>>,
    /// The line's joints in arc-length order (for one chain, `joints`).
    line: Vec<usize>,
    /// The line's targets in the order of `line`.
    line_targets: Vec<Vec2>,
    /// For a line through the hips: choose the hips' rotation by a search over both branches
    /// (the default, see [`LineOfAction::solve`]); when false it is the one that aims the
    /// spine, and the leg makes do from wherever that puts the thigh.
    pub search_hips: bool,
    /// Scratch of a line through the hips: the projected line, the best rotations and
    /// targets so far (line order).
    line_uv: Vec<Vec2>,
    best_rotations: Vec<Quat>,
    best_targets: Vec<Vec2>,
}

impl LineOfAction {
    /// The line from `root` to `end`, without limits: the chain from `root` down to `end` (at
    /// least two joints), or, when neither is below the other, a line through their common
    /// ancestor (head to foot through the hips): the chain from that joint up to `root`, then
    /// the chain from its child toward `end` down to `end` (see [`LineOfAction::solve`]).
    pub fn new(skeleton: &Skeleton, root: usize, end: usize) -> Result<LineOfAction> {
        let n = skeleton.len();
        if root < n && end < n && root != end {
            let up = ancestors(skeleton, root);
            let down = ancestors(skeleton, end);
            if let (Some(up), Some(down)) = (up, down) {
                if !up.contains(&end) && !down.contains(&root) {
                    if let Some(k) = (0..up.len().min(down.len()))
                        .take_while(|&k| up[k] == down[k])
                        .last()
                    {
                        let common = up[k];
                        let upper = LineOfAction::chain(skeleton, common, root)?;
                        let lower = LineOfAction::chain(skeleton, down[k + 1], end)?;
                        let mut l = upper;
                        l.line = l
                            .chain_joints
                            .iter()
                            .rev()
                            .chain(&lower.chain_joints)
                            .copied()
                            .collect();
                        let m = l.line.len();
                        l.line_targets = vec![Vec2::ZERO; m];
                        l.line_uv = vec![Vec2::ZERO; m];
                        l.best_rotations = vec![Quat::IDENTITY; m];
                        l.best_targets = vec![Vec2::ZERO; m];
                        l.branch = Some(Box::new(lower));
                        return Ok(l);
                    }
                }
            }
        }
        LineOfAction::chain(skeleton, root, end)
    }

    /// The chain from `root` down to `end` (at least two joints), without limits.
    fn chain(skeleton: &Skeleton, root: usize, end: usize) -> Result<LineOfAction> {
        let joints = skeleton
            .chain(root, end)
            .filter(|c| c.len() >= 2)
            .ok_or_else(|| {
                Error::invalid(
                    "line of action",
                    format!(
                        "'{}' is not below '{}' (or they are the same joint)",
                        skeleton.name(end.min(skeleton.len().saturating_sub(1))),
                        skeleton.name(root.min(skeleton.len().saturating_sub(1)))
                    ),
                )
            })?;
        let n = joints.len();
        Ok(LineOfAction {
            rest: joints
                .iter()
                .map(|&j| skeleton.rest_pose()[j].rotation)
                .collect(),
            limits: vec![None; n],
            fraction: vec![0.0; n],
            model: vec![Affine3A::IDENTITY; skeleton.len()],
            chain_model: vec![Affine3A::IDENTITY; n],
            chain_targets: vec![Vec2::ZERO; n],
            diag: vec![0.0; n],
            off: vec![0.0; n],
            rhs: vec![Vec2::ZERO; n],
            on_curve: vec![Vec2::ZERO; n],
            whole_line: true,
            line: joints.clone(),
            line_targets: vec![Vec2::ZERO; n],
            chain_joints: joints,
            sweeps: 4,
            branch: None,
            search_hips: true,
            line_uv: Vec::new(),
            best_rotations: Vec::new(),
            best_targets: Vec::new(),
        })
    }

    /// The chain with [`cone_limit`]s on every joint that has a child in the chain.
    pub fn with_cone_limits(
        skeleton: &Skeleton,
        root: usize,
        end: usize,
        swing: f32,
        twist: f32,
    ) -> Result<LineOfAction> {
        let mut l = LineOfAction::new(skeleton, root, end)?;
        for i in 0..l.chain_joints.len() - 1 {
            l.limits[i] = Some(cone_limit(skeleton, l.chain_joints[i + 1], swing, twist)?);
        }
        if let Some(b) = l.branch.as_mut() {
            for i in 0..b.chain_joints.len() - 1 {
                b.limits[i] = Some(cone_limit(skeleton, b.chain_joints[i + 1], swing, twist)?);
            }
        }
        Ok(l)
    }

    /// Skeleton joints of the line in arc-length order, root first (for a line through the
    /// hips: the start's chain from its end up to the hips, then the other branch down).
    pub fn joints(&self) -> &[usize] {
        &self.line
    }

    /// The joints whose local rotations a solve changes.
    pub fn posed_joints(&self) -> impl Iterator<Item = usize> + '_ {
        let own = &self.chain_joints[..self.chain_joints.len() - 1];
        let other = self
            .branch
            .as_ref()
            .map(|b| &b.chain_joints[..b.chain_joints.len() - 1])
            .unwrap_or(&[]);
        own.iter().chain(other).copied()
    }

    /// `true` for a line through the hips (two branches from a common joint).
    pub fn is_two_branch(&self) -> bool {
        self.branch.is_some()
    }

    /// The view-plane target of each line joint from the last solve, in the order of
    /// [`LineOfAction::joints`] (the root's is its own projection).
    pub fn targets(&self) -> &[Vec2] {
        &self.line_targets
    }

    /// The curve as [`LineOfAction::solve`] places it on the line in `pose`: what the line is
    /// fitted to and measured against (draw this one). It depends only on the line root's
    /// position and the bone lengths, which a solve keeps, so the pose before or after the solve
    /// gives the same curve.
    pub fn placed_curve(
        &self,
        skeleton: &Skeleton,
        pose: &[Transform],
        curve: &Curve,
        view: View,
    ) -> Result<Curve> {
        let mut model = vec![Affine3A::IDENTITY; skeleton.len()];
        local_to_model(skeleton, pose, &mut model)?;
        place(
            &self.chain_joints,
            self.branch.as_ref().map(|b| &b.chain_joints[..]),
            &model,
            curve,
            view,
        )
    }

    /// Poses the line in `pose` (local transforms; only the chain's rotations change) so that
    /// its projection in `view` follows `curve` (placed on the chain first, see the module doc
    /// and [`LineOfAction::placed_curve`]).
    ///
    /// A line through the hips (head to foot): the curve is scaled to the length of the two
    /// branches and moved so that the point at the hips' arc-length fraction lands on the hips'
    /// projection (the hips' translation is kept). The bone from the hips to the thigh (the
    /// pelvis) takes no arc length: from the front it runs across the curve, from the side it
    /// nearly vanishes. The first branch (hips up to the head) is posed on the part of the curve
    /// before the hips, traversed from them; the second (thigh down to the foot) on the rest,
    /// from the hips' point on: the leg starts off the curve by the pelvis and comes back to it.
    /// The hips' rotation is shared by both (it sets the spine's first bone and where the thigh
    /// is), so with [`LineOfAction::search_hips`] it is chosen by a pattern search over small
    /// turns about the three axes (steps 0.25 rad halving to 1/32, at most 48 candidates,
    /// within its limit), each candidate re-posing both branches, keeping the one whose whole
    /// projected line (pelvis included) is nearest the curve. The fit is measured on that whole
    /// line against the one placed curve.
    pub fn solve(
        &mut self,
        skeleton: &Skeleton,
        pose: &mut [Transform],
        curve: &Curve,
        view: View,
    ) -> Result<Fit> {
        local_to_model(skeleton, pose, &mut self.model)?;
        let Some(mut branch) = self.branch.take() else {
            let placed = place(&self.chain_joints, None, &self.model, curve, view)?;
            self.solve_chain(skeleton, pose, &placed, view, 0)?;
            let fit = self.chain_fit(&placed, view);
            let n = self.chain_joints.len();
            self.line_targets[..n].copy_from_slice(&self.chain_targets[..n]);
            return Ok(fit);
        };
        let r = self.solve_two(&mut branch, skeleton, pose, curve, view);
        self.branch = Some(branch);
        r
    }

    fn solve_two(
        &mut self,
        branch: &mut LineOfAction,
        skeleton: &Skeleton,
        pose: &mut [Transform],
        curve: &Curve,
        view: View,
    ) -> Result<Fit> {
        let placed = place(
            &self.chain_joints,
            Some(&branch.chain_joints),
            &self.model,
            curve,
            view,
        )?;
        let upper: f32 = self
            .chain_joints
            .windows(2)
            .map(|w| (self.model[w[1]].translation - self.model[w[0]].translation).length())
            .sum();
        let (first, rest) = placed.split_at(upper)?;
        let first = first.reversed();
        branch.whole_line = self.whole_line;
        branch.sweeps = self.sweeps;
        self.solve_chain(skeleton, pose, &first, view, 0)?;
        branch.solve_chain(skeleton, pose, &rest, view, 0)?;
        let (nu, nl) = (self.chain_joints.len(), branch.chain_joints.len());
        let mut best = self.line_cost(branch, &placed, view);
        self.keep_best(branch, pose);
        let mut evaluations = 0;
        if self.search_hips {
            let hips = self.chain_joints[0];
            let mut step = 0.25f32;
            while step >= 1.0 / 32.0 && evaluations < 48 {
                let mut improved = false;
                for axis in [Vec3::X, Vec3::Y, Vec3::Z] {
                    for sign in [1.0f32, -1.0] {
                        self.restore_best(branch, pose);
                        let mut q = (pose[hips].rotation
                            * Quat::from_axis_angle(axis, sign * step))
                        .normalize();
                        if let Some(limit) = &self.limits[0] {
                            let r = self.rest[0];
                            q = (r * limit.clamp(r.conjugate() * q)).normalize();
                        }
                        pose[hips].rotation = q;
                        self.solve_chain(skeleton, pose, &first, view, 1)?;
                        branch.solve_chain(skeleton, pose, &rest, view, 0)?;
                        evaluations += 1;
                        let cost = self.line_cost(branch, &placed, view);
                        if cost < best {
                            best = cost;
                            self.keep_best(branch, pose);
                            improved = true;
                        }
                    }
                }
                if !improved {
                    step *= 0.5;
                }
            }
            self.restore_best(branch, pose);
        }
        for i in 0..nu + nl {
            self.line_targets[i] = self.best_targets[i];
        }
        // The measure: the whole projected line of the pose kept, against the placed curve.
        local_to_model(skeleton, pose, &mut self.model)?;
        for (k, &j) in self.line.iter().enumerate() {
            self.line_uv[k] = view.project(Vec3::from(self.model[j].translation));
        }
        let hips = nu - 1;
        let (mut err, mut dist) = (0.0, 0.0);
        for k in (0..nu + nl).filter(|&k| k != hips) {
            err += (self.line_uv[k] - self.line_targets[k]).length();
            dist += placed.distance(self.line_uv[k]);
        }
        let m = (nu + nl - 1) as f32;
        Ok(Fit {
            mean_target_error: err / m,
            mean_curve_distance: dist / m,
            mean_line_distance: line_distance(&placed, &self.line_uv[..nu + nl]),
            sweeps: self.sweeps.max(1) * (1 + evaluations),
        })
    }

    /// Mean distance to `placed` of the whole projected line (both branches and the pelvis
    /// between them) as the two chains' last solves left it.
    fn line_cost(&mut self, branch: &LineOfAction, placed: &Curve, view: View) -> f32 {
        let nu = self.chain_joints.len();
        for i in 0..nu {
            self.line_uv[i] = view.project(Vec3::from(self.chain_model[nu - 1 - i].translation));
        }
        for (i, m) in branch.chain_model.iter().enumerate() {
            self.line_uv[nu + i] = view.project(Vec3::from(m.translation));
        }
        line_distance(placed, &self.line_uv)
    }

    /// Saves both branches' rotations and targets (line order) as the best so far.
    fn keep_best(&mut self, branch: &LineOfAction, pose: &[Transform]) {
        let nu = self.chain_joints.len();
        for (i, &j) in self
            .chain_joints
            .iter()
            .chain(&branch.chain_joints)
            .enumerate()
        {
            self.best_rotations[i] = pose[j].rotation;
        }
        for i in 0..nu {
            self.best_targets[i] = self.chain_targets[nu - 1 - i];
        }
        self.best_targets[nu..nu + branch.chain_joints.len()]
            .copy_from_slice(&branch.chain_targets);
    }

    /// Puts the best rotations back into `pose`.
    fn restore_best(&self, branch: &LineOfAction, pose: &mut [Transform]) {
        for (i, &j) in self
            .chain_joints
            .iter()
            .chain(&branch.chain_joints)
            .enumerate()
        {
            pose[j].rotation = self.best_rotations[i];
        }
    }

    /// Poses the one chain `joints` onto `placed` (the module doc). The root's target is its
    /// own projection, which need not be the curve's start (the leg of a line through the hips
    /// starts beside it). With `first` 1 the root's rotation is kept and so are the targets of
    /// the last solve (they depend only on the root's position, which then stays).
    fn solve_chain(
        &mut self,
        skeleton: &Skeleton,
        pose: &mut [Transform],
        placed: &Curve,
        view: View,
        first: usize,
    ) -> Result<()> {
        local_to_model(skeleton, pose, &mut self.model)?;
        for (i, &j) in self.chain_joints.iter().enumerate() {
            self.chain_model[i] = self.model[j];
        }
        if first == 0 {
            self.aim_targets(placed, view)?;
        }
        self.sweep(skeleton, pose, view, first);
        Ok(())
    }

    /// The chain's targets on `placed` (the module doc) from its model transforms, the root's
    /// being its own projection.
    fn aim_targets(&mut self, placed: &Curve, view: View) -> Result<()> {
        let n = self.chain_joints.len();
        // Arc-length fractions from the current bone lengths (model space).
        let mut total = 0.0;
        self.fraction[0] = 0.0;
        for i in 1..n {
            total +=
                (self.chain_model[i].translation - self.chain_model[i - 1].translation).length();
            self.fraction[i] = total;
        }
        if total <= 0.0 {
            return Err(Error::invalid(
                "line of action",
                "the chain has zero length",
            ));
        }
        self.chain_targets[0] = view.project(Vec3::from(self.chain_model[0].translation));
        self.fraction[0] = 0.0;
        for i in 1..n {
            self.fraction[i] /= total;
            self.chain_targets[i] = placed.at(self.fraction[i] * total);
        }
        if self.whole_line {
            // Least squares by arc length is not the nearest-point distance the fit is
            // measured by: keep the joints on the curve where they follow it better.
            self.on_curve[..n].copy_from_slice(&self.chain_targets[..n]);
            self.fit_whole_line(placed, total);
            if line_distance(placed, &self.on_curve[..n])
                < line_distance(placed, &self.chain_targets[..n])
            {
                self.chain_targets[..n].copy_from_slice(&self.on_curve[..n]);
            }
        }
        Ok(())
    }

    /// The coordinate descent toward the targets, joints `first..` (the module doc).
    fn sweep(&mut self, skeleton: &Skeleton, pose: &mut [Transform], view: View, first: usize) {
        let n = self.chain_joints.len();
        let base = match skeleton.parent(self.chain_joints[0]) {
            Some(p) => self.model[p],
            None => Affine3A::IDENTITY,
        };
        for _ in 0..self.sweeps.max(1) {
            for i in first..n - 1 {
                let j = self.chain_joints[i];
                let parent = if i == 0 {
                    base
                } else {
                    self.chain_model[i - 1]
                };
                self.chain_model[i] = parent * pose[j].to_affine();
                let here = Vec3::from(self.chain_model[i].translation);
                let child_local = pose[self.chain_joints[i + 1]].to_affine();
                let child = Vec3::from((self.chain_model[i] * child_local).translation);
                let bone = child - here;
                let len = bone.length();
                let d2 = self.chain_targets[i + 1] - view.project(here);
                let chord = d2.length();
                let want = if chord < len {
                    let side = view.depth(bone);
                    let dz =
                        (len * len - chord * chord).sqrt() * if side < 0.0 { -1.0 } else { 1.0 };
                    view.unproject(d2, dz)
                } else {
                    view.unproject(d2, 0.0).normalize_or_zero() * len
                };
                if let (Some(from), Some(to)) = (bone.try_normalize(), want.try_normalize()) {
                    let delta = Quat::from_rotation_arc(from, to);
                    let parent_rot = parent.to_scale_rotation_translation().1.normalize();
                    let mut local =
                        (parent_rot.conjugate() * delta * parent_rot * pose[j].rotation)
                            .normalize();
                    if let Some(limit) = &self.limits[i] {
                        let rest = self.rest[i];
                        local = (rest * limit.clamp(rest.conjugate() * local)).normalize();
                    }
                    pose[j].rotation = local;
                    self.chain_model[i] = parent * pose[j].to_affine();
                }
            }
            let last = n - 1;
            self.chain_model[last] =
                self.chain_model[last - 1] * pose[self.chain_joints[last]].to_affine();
        }
    }

    /// The fit of the one chain as its last solve left it, against `placed`.
    fn chain_fit(&self, placed: &Curve, view: View) -> Fit {
        let n = self.chain_joints.len();
        let mut err = 0.0;
        let mut dist = 0.0;
        let mut line = 0.0;
        for i in 1..n {
            let uv = view.project(Vec3::from(self.chain_model[i].translation));
            let prev = view.project(Vec3::from(self.chain_model[i - 1].translation));
            err += (uv - self.chain_targets[i]).length();
            dist += placed.distance(uv);
            for k in 0..8 {
                line += placed.distance(prev.lerp(uv, (k as f32 + 0.5) / 8.0));
            }
        }
        Fit {
            mean_target_error: err / (n - 1) as f32,
            mean_curve_distance: dist / (n - 1) as f32,
            mean_line_distance: line / (8 * (n - 1)) as f32,
            sweeps: self.sweeps.max(1),
        }
    }

    /// Replaces the joint targets `1..n` by the least-squares polyline matched to `placed` by
    /// arc length (the module doc), `targets[0]` (the root's projection) fixed, then shortens
    /// projected bones longer than their bone.
    fn fit_whole_line(&mut self, placed: &Curve, total: f32) {
        const SAMPLES: usize = 16;
        let n = self.chain_joints.len();
        // Unknown k (0-based) is joint k + 1; bone i joins joints i - 1 and i.
        let m = n - 1;
        self.diag[..m].fill(0.0);
        self.off[..m].fill(0.0);
        self.rhs[..m].fill(Vec2::ZERO);
        for i in 1..n {
            let (s0, s1) = (self.fraction[i - 1] * total, self.fraction[i] * total);
            let w = (s1 - s0) / SAMPLES as f32;
            if w <= 0.0 {
                continue;
            }
            let (mut aa, mut ab, mut bb) = (0.0f32, 0.0f32, 0.0f32);
            let (mut ra, mut rb) = (Vec2::ZERO, Vec2::ZERO);
            for k in 0..SAMPLES {
                let t = (k as f32 + 0.5) / SAMPLES as f32;
                let c = placed.at(s0 + t * (s1 - s0));
                aa += (1.0 - t) * (1.0 - t);
                ab += (1.0 - t) * t;
                bb += t * t;
                ra += c * (1.0 - t);
                rb += c * t;
            }
            let b = i - 1;
            self.diag[b] += w * bb;
            self.rhs[b] += rb * w;
            if i == 1 {
                self.rhs[b] -= self.chain_targets[0] * (w * ab);
            } else {
                let a = i - 2;
                self.diag[a] += w * aa;
                self.off[a] += w * ab;
                self.rhs[a] += ra * w;
            }
        }
        // Thomas algorithm on the symmetric tridiagonal system (diag, off): forward sweep.
        for k in 1..m {
            if self.diag[k - 1] <= 0.0 {
                return;
            }
            let f = self.off[k - 1] / self.diag[k - 1];
            self.diag[k] -= f * self.off[k - 1];
            let r = self.rhs[k - 1];
            self.rhs[k] -= r * f;
        }
        if self.diag[m - 1] <= 0.0 {
            return;
        }
        let mut next = self.rhs[m - 1] / self.diag[m - 1];
        self.chain_targets[m] = next;
        for k in (0..m - 1).rev() {
            next = (self.rhs[k] - next * self.off[k]) / self.diag[k];
            self.chain_targets[k + 1] = next;
        }
        // A projected bone is at most as long as the bone.
        for i in 1..n {
            let len = (self.fraction[i] - self.fraction[i - 1]) * total;
            let d = self.chain_targets[i] - self.chain_targets[i - 1];
            if d.length() > len {
                self.chain_targets[i] = self.chain_targets[i - 1] + d.normalize_or_zero() * len;
            }
        }
    }

    /// The largest limit violation (radians) of the chain in `pose` (0 when all hold).
    pub fn worst_violation(&self, pose: &[Transform]) -> f32 {
        let other = self
            .branch
            .as_ref()
            .map_or(0.0, |b| b.worst_violation(pose));
        self.chain_joints
            .iter()
            .zip(&self.limits)
            .zip(&self.rest)
            .filter_map(|((&j, l), &r)| l.map(|l| l.violation(r.conjugate() * pose[j].rotation)))
            .fold(other, f32::max)
    }
}

/// The curve placed on a line (the module doc): for one chain, started at the root's
/// projection and scaled to the chain's length; for two branches (`chain` from the hips up,
/// `branch` from the thigh down), scaled to their summed length and moved so that the point at
/// the hips' arc-length fraction lands on the hips' projection.
fn place(
    chain: &[usize],
    branch: Option<&[usize]>,
    model: &[Affine3A],
    curve: &Curve,
    view: View,
) -> Result<Curve> {
    let length = |j: &[usize]| -> f32 {
        j.windows(2)
            .map(|w| (model[w[1]].translation - model[w[0]].translation).length())
            .sum()
    };
    let upper = length(chain);
    let root = view.project(Vec3::from(model[chain[0]].translation));
    let lower = branch.map_or(0.0, length);
    if upper <= 0.0 || (branch.is_some() && lower <= 0.0) {
        return Err(Error::invalid(
            "line of action",
            "a chain of the line has zero length",
        ));
    }
    match branch {
        None => Ok(curve.placed(root, upper)),
        Some(_) => {
            let total = upper + lower;
            let split = curve.at(curve.length() * upper / total);
            Ok(curve.mapped(split, root, total / curve.length()))
        }
    }
}

/// `joint` and its ancestors, the skeleton's root first.
fn ancestors(skeleton: &Skeleton, joint: usize) -> Option<Vec<usize>> {
    let mut up = vec![joint];
    let mut j = joint;
    while let Some(p) = skeleton.parent(j) {
        if up.len() > skeleton.len() {
            return None;
        }
        up.push(p);
        j = p;
    }
    up.reverse();
    Some(up)
}

/// Mean distance to `curve` of 8 points along each segment of the polyline `joints` (what
/// [`Fit::mean_line_distance`] measures).
fn line_distance(curve: &Curve, joints: &[Vec2]) -> f32 {
    let mut sum = 0.0;
    for w in joints.windows(2) {
        for k in 0..8 {
            sum += curve.distance(w[0].lerp(w[1], (k as f32 + 0.5) / 8.0));
        }
    }
    sum / (8 * joints.len().saturating_sub(1)).max(1) as f32
}

/// The joint a body's lines start from, the hips or pelvis where the legs and the spine part:
/// the first joint, going down from the skeleton's root (the root with the most joints below
/// it) into the child with the most joints, with two children of at least three joints whose
/// subtrees reach a fifth of the body's height below it in the rest pose (the legs). Mesh
/// nodes, IK targets and props beside the body are passed by. Without such a joint, the root.
pub fn body_root(skeleton: &Skeleton) -> usize {
    let n = skeleton.len();
    let rest = crate::pose::rest_model_pose(skeleton);
    let y: Vec<f32> = rest.iter().map(|m| m.translation.y).collect();
    let mut below = vec![1usize; n];
    let mut lowest = y.clone();
    // Parents come before their children, so one reverse sweep sums every subtree.
    for j in (0..n).rev() {
        if let Some(p) = skeleton.parent(j) {
            below[p] += below[j];
            lowest[p] = lowest[p].min(lowest[j]);
        }
    }
    let height = y.iter().copied().fold(f32::NEG_INFINITY, f32::max)
        - y.iter().copied().fold(f32::INFINITY, f32::min);
    let top = (0..n)
        .filter(|&j| skeleton.parent(j).is_none())
        .max_by_key(|&j| (below[j], std::cmp::Reverse(j)))
        .unwrap_or(0);
    let mut j = top;
    loop {
        let children: Vec<usize> = (j + 1..n)
            .filter(|&c| skeleton.parent(c) == Some(j))
            .collect();
        let legs = children
            .iter()
            .filter(|&&c| below[c] >= 3 && lowest[c] < y[j] - 0.2 * height)
            .count();
        if legs >= 2 {
            return j;
        }
        match children
            .iter()
            .max_by_key(|&&c| (below[c], std::cmp::Reverse(c)))
        {
            Some(&c) => j = c,
            None => return top,
        }
    }
}

/// Picks the body line for a curve, among the lines the issue and Guay et al. pose: from the
/// [`body_root`] along the spine or a limb to an extremity (head, hand, foot: a joint without
/// children, at least three joints from the root), the one whose ends project nearest the
/// curve's ends, in either direction (so a stroke may be drawn head first). Returns `(root,
/// end, reversed)`: when `reversed`, the curve was drawn from the end toward the root and
/// should be traversed backwards. A stroke spanning most of the body's projected height (60%
/// or more) may also take the body line, from one extremity to another through the body root
/// (head to foot; then `root` is the stroke's first extremity, not an ancestor of `end`, and
/// [`LineOfAction::new`] makes the two-branch line), whichever of all these has the nearest
/// ends. A partial chain (chest to neck, an arm alone) is not chosen; name it with `--chain`
/// instead.
pub fn choose_chain(
    skeleton: &Skeleton,
    pose: &[Transform],
    curve: &Curve,
    view: View,
) -> Result<(usize, usize, bool)> {
    let mut model = vec![Affine3A::IDENTITY; skeleton.len()];
    local_to_model(skeleton, pose, &mut model)?;
    let uv: Vec<Vec2> = model
        .iter()
        .map(|m| view.project(Vec3::from(m.translation)))
        .collect();
    let (c0, c1) = (curve.points()[0], curve.points()[curve.points().len() - 1]);
    let root = body_root(skeleton);
    let mut has_child = vec![false; skeleton.len()];
    for j in 0..skeleton.len() {
        if let Some(p) = skeleton.parent(j) {
            has_child[p] = true;
        }
    }
    let mut best: Option<(f32, usize, usize, bool)> = None;
    let ends: Vec<usize> = (0..skeleton.len())
        .filter(|&e| !has_child[e] && skeleton.chain(root, e).is_some_and(|c| c.len() >= 3))
        .collect();
    for &end in &ends {
        for rev in [false, true] {
            let (s, e) = if rev { (c1, c0) } else { (c0, c1) };
            let cost = (uv[root] - s).length() + (uv[end] - e).length();
            if best.is_none_or(|b| cost < b.0) {
                best = Some((cost, root, end, rev));
            }
        }
    }
    // The body line (Guay et al.): a stroke over most of the body's height runs from one
    // extremity to another through the hips, e.g. head to foot.
    let (lo, hi) = uv
        .iter()
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), p| {
            (a.min(p.y), b.max(p.y))
        });
    let (slo, shi) = curve
        .points()
        .iter()
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), p| {
            (a.min(p.y), b.max(p.y))
        });
    if shi - slo >= 0.6 * (hi - lo) {
        // The root's child each extremity's chain goes through.
        let branch = |e: usize| skeleton.chain(root, e).map(|c| c[1]);
        for &a in &ends {
            for &b in &ends {
                if branch(a) == branch(b) {
                    continue;
                }
                let cost = (uv[a] - c0).length() + (uv[b] - c1).length();
                if best.is_none_or(|x| cost < x.0) {
                    best = Some((cost, a, b, false));
                }
            }
        }
    }
    best.map(|b| (b.1, b.2, b.3)).ok_or_else(|| {
        Error::invalid(
            "line of action",
            format!(
                "no extremity three joints below the body root '{}'",
                skeleton.name(root)
            ),
        )
    })
}

/// Space-time line of action: poses `frames` (in place, warm-starting from the previous
/// frame's solution) so that at frame `k` the chain follows `curves[k]`.
pub fn space_time(
    skeleton: &Skeleton,
    frames: &mut Frames,
    solver: &mut LineOfAction,
    curves: &[Curve],
    view: View,
) -> Result<Vec<Fit>> {
    if curves.len() != frames.len() {
        return Err(Error::invalid(
            "space-time line of action",
            format!("{} curves for {} frames", curves.len(), frames.len()),
        ));
    }
    let mut fits = Vec::with_capacity(curves.len());
    for (k, curve) in curves.iter().enumerate() {
        if k > 0 {
            let chain: Vec<(usize, Quat)> = solver
                .joints()
                .iter()
                .map(|&j| (j, frames.pose(k - 1)[j].rotation))
                .collect();
            let pose = frames.pose_mut(k);
            for (j, q) in chain {
                pose[j].rotation = q;
            }
        }
        fits.push(solver.solve(skeleton, frames.pose_mut(k), curve, view)?);
    }
    Ok(fits)
}

/// A curve between two curves: both resampled at `count` points by arc length, blended by `t`.
pub fn blend_curves(a: &Curve, b: &Curve, t: f32, count: usize) -> Result<Curve> {
    let count = count.max(2);
    let pts: Vec<Vec2> = (0..count)
        .map(|i| {
            let u = i as f32 / (count - 1) as f32;
            a.at(u * a.length()).lerp(b.at(u * b.length()), t)
        })
        .collect();
    Curve::new(&pts)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::JointDef;

    fn rod(n: usize) -> Skeleton {
        Skeleton::new(
            (0..n)
                .map(|i| JointDef {
                    name: format!("j{i}"),
                    parent: i.checked_sub(1),
                    rest: Transform::from_translation(if i == 0 {
                        Vec3::ZERO
                    } else {
                        Vec3::Y * 0.2
                    }),
                })
                .collect(),
        )
        .unwrap()
    }

    #[test]
    fn a_rod_follows_a_c_curve() {
        let s = rod(8);
        let mut pose = s.rest_pose().to_vec();
        let pts: Vec<Vec2> = (0..=40)
            .map(|i| {
                let a = std::f32::consts::PI * i as f32 / 40.0;
                Vec2::new(
                    0.45 * (1.0 - a.cos()) * 0.0 + 0.3 * a.sin(),
                    0.45 * (1.0 - a.cos()),
                )
            })
            .collect();
        let curve = Curve::new(&pts).unwrap();
        let mut l = LineOfAction::new(&s, 0, 7).unwrap();
        let fit = l.solve(&s, &mut pose, &curve, View::Front).unwrap();
        assert!(fit.mean_target_error < 1e-4, "{fit:?}");
        // Bone lengths kept.
        let mut m = vec![Affine3A::IDENTITY; 8];
        local_to_model(&s, &pose, &mut m).unwrap();
        for i in 1..8 {
            assert!(((m[i].translation - m[i - 1].translation).length() - 0.2).abs() < 1e-5);
        }
        assert!(Curve::new(&[Vec2::ZERO, Vec2::ZERO]).is_err());
        assert!(Curve::from_json(r#"{"points": [[0, 0], [1, 1]]}"#).is_ok());
        assert!(Curve::from_json(r#"{"bezier": [[0, 0], [1, 1]]}"#).is_err());
    }

    #[test]
    fn space_time_follows_a_moving_line() {
        let s = rod(6);
        let rest = s.rest_pose().to_vec();
        let n = 10;
        let mut frames = Frames {
            joint_count: 6,
            frame_time: 0.1,
            start: 0.0,
            poses: (0..n).flat_map(|_| rest.clone()).collect(),
        };
        let straight = Curve::new(&[Vec2::ZERO, Vec2::new(0.0, 1.0)]).unwrap();
        let bent = Curve::new(&[Vec2::ZERO, Vec2::new(0.3, 0.5), Vec2::new(0.0, 1.0)]).unwrap();
        let curves: Vec<Curve> = (0..n)
            .map(|k| blend_curves(&straight, &bent, k as f32 / (n - 1) as f32, 32).unwrap())
            .collect();
        let mut l = LineOfAction::new(&s, 0, 5).unwrap();
        let fits = space_time(&s, &mut frames, &mut l, &curves, View::Front).unwrap();
        assert!(fits.iter().all(|f| f.mean_target_error < 1e-4), "{fits:?}");
        // The first frame stays straight, the last bends toward +x.
        let mut m = vec![Affine3A::IDENTITY; 6];
        local_to_model(&s, frames.pose(0), &mut m).unwrap();
        assert!(m[3].translation.x.abs() < 1e-4);
        local_to_model(&s, frames.pose(n - 1), &mut m).unwrap();
        assert!(m[3].translation.x > 0.1);
        assert!(space_time(&s, &mut frames, &mut l, &curves[..3], View::Front).is_err());
    }
}
