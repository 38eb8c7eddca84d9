//! Motion graphs (Kovar, Gleicher & Pighin, SIGGRAPH 2002) over a motion [`Database`]: the
//! point-cloud distance between windows of frames under the best rotation about Y and ground
//! translation, transitions at its local minima below a threshold, pruning to the largest
//! strongly connected component (Tarjan), inertialized transitions with the root carried on in
//! world space, random walks and path synthesis by A* over the graph ([`Graph::plan_path`],
//! played and measured by [`Graph::synthesize_path`]).

use glam::{Vec2, Vec3};
use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::math::Transform;
use crate::motion::controller::{closest_on_path, path_length};
use crate::motion::database::Database;
use crate::motion::inertialize::{Inertializer, PoseState};
use crate::motion::spring::angular_velocity;
use crate::rng::Rng;

/// How [`Graph::build`] finds transitions.
#[derive(Clone, Debug)]
pub struct GraphOptions {
    /// Frames in a compared window.
    pub window: usize,
    /// Frames between compared window starts (the distance grid's step).
    pub stride: usize,
    /// Largest root-mean-square point distance of a transition, m.
    pub threshold: f32,
    /// Halflife of the inertialized transitions, s.
    pub halflife: f32,
    /// Use only the ranges carrying one of these tags ([`Database::tagged_ranges`]; all when
    /// empty): the other frames get no transition and are not kept.
    pub tags: Vec<String>,
}

impl Default for GraphOptions {
    fn default() -> Self {
        GraphOptions {
            window: 20,
            stride: 4,
            threshold: 0.06,
            halflife: 0.1,
            tags: Vec::new(),
        }
    }
}

/// A motion graph: frame `f` plays on to `f + 1` inside its range, and may jump by a transition.
#[derive(Clone, Debug)]
pub struct Graph {
    /// Transitions out of each frame (destination frames), after pruning.
    pub transitions: Vec<Vec<usize>>,
    /// Whether each frame is in the kept (largest strongly connected) component.
    pub kept: Vec<bool>,
    /// Candidate transitions found before pruning.
    pub candidates: usize,
    halflife: f32,
}

/// Kovar's distance between the windows starting at `a` and `b`: RMS over the window's joint
/// positions after the best rotation about Y and translation on the ground aligning `b` to `a`.
pub fn window_distance(db: &Database, a: usize, b: usize, window: usize) -> f32 {
    // One pass of sums; the optimum over angle and translation is closed-form (Kovar's): with
    // centred sums A = Σ p·q and B = Σ p×q on the ground, the best rotation leaves
    // Σ|p|² + Σ|q|² - 2 sqrt(A² + B²), plus the heights' squared differences.
    let n = db.joints();
    let (mut sx, mut sz, mut qx, mut qz) = (0.0f64, 0.0, 0.0, 0.0);
    let (mut cross, mut dot, mut pp, mut qq, mut dy) = (0.0f64, 0.0, 0.0, 0.0, 0.0);
    for k in 0..window {
        let pa = &db.positions[(a + k) * n + 1..(a + k + 1) * n];
        let pb = &db.positions[(b + k) * n + 1..(b + k + 1) * n];
        for (p, q) in pa.iter().zip(pb) {
            sx += p.x as f64;
            sz += p.z as f64;
            qx += q.x as f64;
            qz += q.z as f64;
            cross += (p.x * q.z - p.z * q.x) as f64;
            dot += (p.x * q.x + p.z * q.z) as f64;
            pp += (p.x * p.x + p.z * p.z) as f64;
            qq += (q.x * q.x + q.z * q.z) as f64;
            dy += ((p.y - q.y) * (p.y - q.y)) as f64;
        }
    }
    let count = (window * (n - 1)) as f64;
    let a_ = dot - (sx * qx + sz * qz) / count;
    let b_ = cross - (sx * qz - sz * qx) / count;
    let sp = pp - (sx * sx + sz * sz) / count;
    let sq = qq - (qx * qx + qz * qz) / count;
    let d = (sp + sq - 2.0 * (a_ * a_ + b_ * b_).sqrt() + dy).max(0.0);
    (d / count).sqrt() as f32
}

/// Strongly connected components by Tarjan's algorithm (iterative); returns each node's component.
pub fn tarjan(succ: &[Vec<usize>]) -> Vec<usize> {
    let n = succ.len();
    let (mut index, mut low, mut on) = (vec![usize::MAX; n], vec![0; n], vec![false; n]);
    let mut comp = vec![usize::MAX; n];
    let (mut stack, mut next, mut comps) = (Vec::new(), 0, 0);
    for root in 0..n {
        if index[root] != usize::MAX {
            continue;
        }
        let mut call = vec![(root, 0usize)];
        index[root] = next;
        low[root] = next;
        next += 1;
        stack.push(root);
        on[root] = true;
        while let Some(&mut (v, ref mut i)) = call.last_mut() {
            if *i < succ[v].len() {
                let w = succ[v][*i];
                *i += 1;
                if index[w] == usize::MAX {
                    index[w] = next;
                    low[w] = next;
                    next += 1;
                    stack.push(w);
                    on[w] = true;
                    call.push((w, 0));
                } else if on[w] {
                    low[v] = low[v].min(index[w]);
                }
            } else {
                call.pop();
                if let Some(&(u, _)) = call.last() {
                    low[u] = low[u].min(low[v]);
                }
                if low[v] == index[v] {
                    while let Some(w) = stack.pop() {
                        on[w] = false;
                        comp[w] = comps;
                        if w == v {
                            break;
                        }
                    }
                    comps += 1;
                }
            }
        }
    }
    comp
}

impl Graph {
    /// Builds the graph: distances on a grid of window starts (in parallel), local minima
    /// below the threshold as transitions `a + window - 1 -> b + window - 1` (the end of `a`'s
    /// window continues as the end of `b`'s), pruned to the largest strongly connected component.
    pub fn build(db: &Database, o: &GraphOptions) -> Result<Graph> {
        if db.frames() == 0 {
            return Err(Error::invalid("motion database", "is empty"));
        }
        if o.window < 2 || o.stride == 0 || !o.threshold.is_finite() || o.threshold <= 0.0 {
            return Err(Error::invalid(
                "motion graph options",
                "window >= 2, stride >= 1 and a positive threshold",
            ));
        }
        let tagged = db.tagged_ranges(&o.tags)?;
        // Grid of window starts inside the (tagged) ranges.
        let starts: Vec<usize> = db
            .ranges
            .iter()
            .zip(&tagged)
            .filter(|(_, &t)| t)
            .map(|(r, _)| r)
            .flat_map(|r| (r.start..r.end.saturating_sub(o.window)).step_by(o.stride))
            .collect();
        let m = starts.len();
        // The distance is symmetric: compute the upper triangle, rows in parallel.
        let upper: Vec<Vec<f32>> = (0..m)
            .into_par_iter()
            .map(|i| {
                (i + 1..m)
                    .map(|j| window_distance(db, starts[i], starts[j], o.window))
                    .collect()
            })
            .collect();
        let mut dist = vec![f32::INFINITY; m * m];
        for (i, row) in upper.iter().enumerate() {
            for (k, &d) in row.iter().enumerate() {
                let j = i + 1 + k;
                dist[i * m + j] = d;
                dist[j * m + i] = d;
            }
        }
        let mut transitions = vec![Vec::new(); db.frames()];
        let mut candidates = 0;
        for i in 0..m {
            for j in 0..m {
                let d = dist[i * m + j];
                if d.is_nan() || d >= o.threshold || starts[i].abs_diff(starts[j]) < o.window {
                    continue;
                }
                let minimum = (i.saturating_sub(1)..=(i + 1).min(m - 1)).all(|a| {
                    (j.saturating_sub(1)..=(j + 1).min(m - 1))
                        .all(|b| (a, b) == (i, j) || dist[a * m + b] >= d)
                });
                if minimum {
                    transitions[starts[i] + o.window - 1].push(starts[j] + o.window - 1);
                    candidates += 1;
                }
            }
        }
        // Frame graph: successor inside the range, plus transitions; keep the largest SCC
        // (of the tagged frames: the others have no successor).
        let in_tags: Vec<bool> = (0..db.frames())
            .map(|f| db.range_of(f).is_some_and(|r| tagged[r]))
            .collect();
        let succ: Vec<Vec<usize>> = (0..db.frames())
            .map(|f| {
                if !in_tags[f] {
                    return Vec::new();
                }
                let mut s = transitions[f].clone();
                if db.range_of(f).is_some_and(|r| f + 1 < db.ranges[r].end) {
                    s.push(f + 1);
                }
                s
            })
            .collect();
        let comp = tarjan(&succ);
        let mut sizes = std::collections::HashMap::new();
        for (&c, _) in comp.iter().zip(&in_tags).filter(|(_, &t)| t) {
            *sizes.entry(c).or_insert(0usize) += 1;
        }
        let (&largest, _) = sizes
            .iter()
            .max_by_key(|(c, s)| (**s, usize::MAX - **c))
            .ok_or_else(|| Error::invalid("motion graph", "no frames"))?;
        let kept: Vec<bool> = comp.iter().map(|&c| c == largest).collect();
        for (f, t) in transitions.iter_mut().enumerate() {
            if kept[f] {
                t.retain(|&g| kept[g]);
            } else {
                t.clear();
            }
        }
        Ok(Graph {
            transitions,
            kept,
            candidates,
            halflife: o.halflife,
        })
    }

    /// The successors of `f` in the pruned graph (its next frame when kept, then its transitions).
    pub fn successors(&self, db: &Database, f: usize) -> Vec<usize> {
        let mut s = Vec::new();
        if db.range_of(f).is_some_and(|r| f + 1 < db.ranges[r].end) && self.kept[f + 1] {
            s.push(f + 1);
        }
        s.extend_from_slice(&self.transitions[f]);
        s
    }

    /// Plays a sequence of database frames as poses: each jump inertialized, the root carried
    /// on in world space from `start` (world root of the first frame).
    pub fn play(
        &self,
        db: &Database,
        frames: &[usize],
        start: Transform,
    ) -> Result<Vec<Transform>> {
        let n = db.joints();
        let dt = 1.0 / db.frame_rate;
        let first = *frames
            .first()
            .ok_or_else(|| Error::invalid("frames", "empty"))?;
        let mut inert = Inertializer::new(n, self.halflife, start, db.pose(first)[0]);
        let mut out = db.pose(first).to_vec();
        out[0] = start;
        let mut poses = Vec::with_capacity(frames.len() * n);
        poses.extend_from_slice(&out);
        let mut prev_root = out[0];
        let state = |f: usize, l: &mut Vec<Transform>, v: &mut Vec<Vec3>, w: &mut Vec<Vec3>| {
            let g = if db.range_of(f).is_some_and(|r| f + 1 < db.ranges[r].end) {
                f + 1
            } else {
                f
            };
            let h = if g == f { f.saturating_sub(1) } else { f };
            l.clear();
            l.extend_from_slice(db.pose(f));
            v.clear();
            w.clear();
            for j in 0..n {
                let (a, b) = (db.local[h * n + j], db.local[g * n + j]);
                let s = if g == h {
                    1.0
                } else {
                    1.0 / (((g - h) as f32) * dt)
                };
                v.push((b.translation - a.translation) * s);
                w.push(if g == h {
                    Vec3::ZERO
                } else {
                    angular_velocity(a.rotation, b.rotation, (g - h) as f32 * dt)
                });
            }
        };
        let (mut sl, mut sv, mut sw) = (Vec::new(), Vec::new(), Vec::new());
        let (mut dl, mut dv, mut dw) = (Vec::new(), Vec::new(), Vec::new());
        for k in 1..frames.len() {
            let (a, b) = (frames[k - 1], frames[k]);
            if b != a + 1 {
                // Jump: from the frame that would have come next to the destination.
                state(a, &mut sl, &mut sv, &mut sw);
                state(
                    b.saturating_sub(1)
                        .max(db.range_of(b).map_or(b, |r| db.ranges[r].start)),
                    &mut dl,
                    &mut dv,
                    &mut dw,
                );
                let rv = (out[0].translation - prev_root.translation) / dt;
                let rw = angular_velocity(prev_root.rotation, out[0].rotation, dt);
                inert.transition(
                    &PoseState {
                        local: &sl,
                        velocity: &sv,
                        angular: &sw,
                    },
                    &PoseState {
                        local: &dl,
                        velocity: &dv,
                        angular: &dw,
                    },
                    &out,
                    rv,
                    rw,
                )?;
            }
            prev_root = out[0];
            inert.update(db.pose(b), dt, &mut out)?;
            poses.extend_from_slice(&out);
        }
        Ok(poses)
    }

    /// A random walk of `frames` frames from the first kept frame: at each frame with
    /// transitions, one is taken with probability `p` (always at a dead end).
    pub fn random_walk(
        &self,
        db: &Database,
        frames: usize,
        p: f32,
        seed: u64,
    ) -> Result<Vec<usize>> {
        let mut rng = Rng(seed);
        let mut f = self
            .kept
            .iter()
            .position(|&k| k)
            .ok_or_else(|| Error::invalid("motion graph", "is empty"))?;
        let mut walk = vec![f];
        let mut since = 0;
        while walk.len() < frames {
            let s = self.successors(db, f);
            let natural = s.first().copied().filter(|&g| g == f + 1);
            let jumps: Vec<usize> = s.iter().copied().filter(|&g| Some(g) != natural).collect();
            f = match natural {
                Some(g) if jumps.is_empty() || since < 30 || rng.next_f32() >= p => g,
                _ if !jumps.is_empty() => {
                    since = 0;
                    jumps[(rng.next_u64() % jumps.len() as u64) as usize]
                }
                Some(g) => g,
                None => {
                    return Err(Error::invalid(
                        "motion graph",
                        format!("frame {f} has no successor"),
                    ))
                }
            };
            since += 1;
            walk.push(f);
        }
        Ok(walk)
    }
}

/// How [`Graph::plan_path`] searches.
#[derive(Clone, Debug)]
pub struct PlanOptions {
    /// Arc length (m) of path each A* search must cover beyond where the character is.
    pub lookahead: f32,
    /// Frames of each plan that are played before planning again.
    pub commit: usize,
    /// Cost per frame played (m): with the root's distance to the path per frame, what A*
    /// minimises; it makes slow progress cost.
    pub time_cost: f32,
    /// Fewest frames played between two transitions.
    pub min_gap: usize,
    /// Node expansions per search; past it the plan is the expanded node furthest along.
    pub max_expansions: usize,
    /// Weight on the heuristic (weighted A*: a plan costs at most this times the best).
    pub heuristic_weight: f32,
    /// Frames played without getting 0.1 m further along the path after which the path is
    /// refused as one the graph cannot follow (rather than walking on away from it).
    pub stall_frames: usize,
}

impl Default for PlanOptions {
    fn default() -> Self {
        PlanOptions {
            lookahead: 4.0,
            commit: 60,
            time_cost: 0.2,
            min_gap: 20,
            max_expansions: 1500,
            heuristic_weight: 3.0,
            stall_frames: 600,
        }
    }
}

/// One node of the A* search: the character at frame `frame` (just played) with root `root`.
struct PlanNode {
    frame: usize,
    root: Transform,
    /// Cost so far: per frame, distance to the path plus the time cost.
    g: f32,
    /// Arc length of the root's closest path point.
    s: f32,
    parent: usize,
    /// Frames played from the parent to here (the first is the parent's choice).
    segment: Vec<usize>,
}

impl Graph {
    /// The root after playing frame `b` following frame `a`: a natural step moves it by the
    /// local root's step; a jump by the destination's own last step (as [`Graph::play`] does).
    fn root_step(db: &Database, root: &Transform, a: usize, b: usize) -> Transform {
        let n = db.joints();
        if b == a + 1 {
            let (la, lb) = (db.local[a * n], db.local[b * n]);
            root.mul_transform(&la.inverse().mul_transform(&lb))
        } else if db.range_of(b).is_some_and(|r| b > db.ranges[r].start) {
            // A jump moves the root by the destination's own last step (as `play` does).
            let (la, lb) = (db.local[(b - 1) * n], db.local[b * n]);
            root.mul_transform(&la.inverse().mul_transform(&lb))
        } else {
            *root
        }
    }

    /// Where a walk along `points` starts: the root on the first point, facing the first
    /// segment, and the first kept frame of the graph.
    fn start_on_path(&self, points: &[Vec2]) -> Result<(Transform, usize)> {
        let dir = (points[1] - points[0]).normalize_or(Vec2::Y);
        let root = Transform::from_translation_rotation(
            Vec3::new(points[0].x, 0.0, points[0].y),
            glam::Quat::from_rotation_y(dir.x.atan2(dir.y)),
        );
        let f = self
            .kept
            .iter()
            .position(|&k| k)
            .ok_or_else(|| Error::invalid("motion graph", "is empty"))?;
        Ok((root, f))
    }

    /// Path synthesis by A* over the graph (receding horizon): from the character's state, a
    /// best-first search over walks whose edges are "take this successor, then play on to the
    /// next frame with transitions at least `min_gap` frames later", minimising the summed
    /// per-frame distance to the path plus `time_cost` per frame, until the walk's root is
    /// `lookahead` metres further along the path. The heuristic is `time_cost` times the frames
    /// the remaining arc takes at the database's top root speed (which alone would never
    /// overestimate, up to corner effects), times `heuristic_weight` (weighted A*, so that the
    /// search reaches the goal within its budget; past the budget the plan is the expanded node
    /// furthest along). The first `commit` frames of the plan are kept and the search repeats
    /// from there. Deterministic. A path it makes no progress along for `stall_frames` frames is
    /// refused with an error.
    pub fn plan_path(
        &self,
        db: &Database,
        points: &[Vec2],
        frames: usize,
        o: &PlanOptions,
    ) -> Result<(Vec<usize>, Vec<Vec2>)> {
        use std::cmp::Ordering;
        use std::collections::{BinaryHeap, HashSet};
        if points.len() < 2 {
            return Err(Error::invalid("path", "needs at least two points"));
        }
        if !(o.lookahead > 0.0 && o.time_cost > 0.0 && o.commit > 0) {
            return Err(Error::invalid(
                "plan options",
                "lookahead, time cost and commit must be positive",
            ));
        }
        let n = db.joints();
        let total = path_length(points);
        let ground = |t: &Transform| Vec2::new(t.translation.x, t.translation.z);
        // The top root speed, m per frame, over the kept frames.
        let mut vmax = 1e-3f32;
        for f in 0..db.frames() {
            if self.kept[f] && db.range_of(f).is_some_and(|r| f + 1 < db.ranges[r].end) {
                let (a, b) = (
                    db.local[f * n].translation,
                    db.local[(f + 1) * n].translation,
                );
                vmax = vmax.max(Vec2::new(b.x - a.x, b.z - a.z).length());
            }
        }
        let (mut root, mut f) = self.start_on_path(points)?;
        let mut walk = vec![f];
        let mut path = vec![ground(&root)];
        let mut since = 0usize;

        #[derive(PartialEq)]
        struct Open(f32, usize);
        impl Eq for Open {}
        impl PartialOrd for Open {
            fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
                Some(self.cmp(o))
            }
        }
        impl Ord for Open {
            // Least estimate first; among equal estimates, the older node.
            fn cmp(&self, o: &Self) -> Ordering {
                o.0.total_cmp(&self.0).then(o.1.cmp(&self.1))
            }
        }

        let (mut furthest, mut furthest_at) = (f32::NEG_INFINITY, 0usize);
        while walk.len() < frames {
            let here = closest_on_path(points, ground(&root)).0;
            if here >= total - 0.1 {
                break;
            }
            if here >= furthest + 0.1 {
                (furthest, furthest_at) = (here, walk.len());
            } else if walk.len() - furthest_at > o.stall_frames {
                return Err(Error::invalid(
                    "motion graph",
                    format!(
                        "cannot follow the path: no progress past {furthest:.1} m of {total:.1} m in {} frames (the clips need motion that turns that way: more clips, mirrored ones or a larger threshold may help)",
                        o.stall_frames
                    ),
                ));
            }
            let target = (here + o.lookahead).min(total - 0.05);
            let h = |s: f32| o.heuristic_weight * o.time_cost * ((target - s).max(0.0) / vmax);
            let mut nodes = vec![PlanNode {
                frame: f,
                root,
                g: 0.0,
                s: here,
                parent: usize::MAX,
                segment: Vec::new(),
            }];
            let mut open = BinaryHeap::new();
            open.push(Open(h(here), 0));
            let mut closed = HashSet::new();
            let mut expansions = 0;
            let mut best_partial = (f32::INFINITY, 0usize);
            let mut goal = None;
            while let Some(Open(_, i)) = open.pop() {
                if nodes[i].s >= target {
                    goal = Some(i);
                    break;
                }
                let key = {
                    let p = ground(&nodes[i].root);
                    let fwd = nodes[i].root.rotation * Vec3::Z;
                    (
                        nodes[i].frame,
                        (p.x / 0.1).round() as i64,
                        (p.y / 0.1).round() as i64,
                        (fwd.x.atan2(fwd.z) / (std::f32::consts::PI / 16.0)).round() as i64,
                    )
                };
                if !closed.insert(key) {
                    continue;
                }
                if i != 0 && (best_partial.1 == 0 || -nodes[i].s < best_partial.0) {
                    best_partial = (-nodes[i].s, i);
                }
                expansions += 1;
                if expansions > o.max_expansions {
                    break;
                }
                // The first choice of the search must respect the gap already played.
                let gap_left = if i == 0 {
                    o.min_gap.saturating_sub(since)
                } else {
                    0
                };
                let succ = self.successors(db, nodes[i].frame);
                for &c in &succ {
                    let natural = c == nodes[i].frame + 1;
                    if !natural && gap_left > 0 {
                        continue;
                    }
                    // Play c, then on until a frame with transitions at least `min_gap` frames
                    // later (or `min_gap` frames when the choice was to play on).
                    let (mut r, mut a, mut b) = (nodes[i].root, nodes[i].frame, c);
                    let mut g = nodes[i].g;
                    let mut seg = Vec::new();
                    let need = if natural { gap_left.max(1) } else { o.min_gap };
                    let mut s;
                    loop {
                        r = Self::root_step(db, &r, a, b);
                        let (arc, d) = closest_on_path(points, ground(&r));
                        s = arc;
                        g += d + o.time_cost;
                        seg.push(b);
                        a = b;
                        let next = self.successors(db, b);
                        if (seg.len() >= need && next.len() > 1) || s >= target {
                            break;
                        }
                        match next.first() {
                            Some(&x) if x == b + 1 => b = x,
                            // A range ends: only transitions leave; stop here to branch.
                            Some(_) if seg.len() >= need => break,
                            Some(&x) => b = x,
                            None => break,
                        }
                        if seg.len() > 600 {
                            break;
                        }
                    }
                    nodes.push(PlanNode {
                        frame: a,
                        root: r,
                        g,
                        s,
                        parent: i,
                        segment: seg,
                    });
                    open.push(Open(g + h(s), nodes.len() - 1));
                }
            }
            let end = goal.unwrap_or(best_partial.1);
            if end == 0 {
                return Err(Error::invalid(
                    "motion graph",
                    format!("frame {f} has no way forward along the path"),
                ));
            }
            // The plan's frames, root node to `end`.
            let mut chain = Vec::new();
            let mut i = end;
            while i != 0 {
                chain.push(i);
                i = nodes[i].parent;
            }
            let mut kept = 0;
            'commit: for &i in chain.iter().rev() {
                for &b in &nodes[i].segment {
                    let a = f;
                    root = Self::root_step(db, &root, a, b);
                    since = if b == a + 1 { since + 1 } else { 1 };
                    f = b;
                    walk.push(f);
                    path.push(ground(&root));
                    kept += 1;
                    if kept >= o.commit || walk.len() >= frames {
                        break 'commit;
                    }
                }
            }
        }
        Ok((walk, path))
    }
}

/// A path followed through the graph ([`Graph::synthesize_path`]).
#[derive(Clone, Debug)]
pub struct PathRun {
    /// The database frames played, one per output frame.
    pub frames: Vec<usize>,
    /// The played local poses (`frames * joints`, joint 0 in world space), inertialized.
    pub poses: Vec<Transform>,
    /// The played root (x, z) per frame.
    pub root: Vec<Vec2>,
    /// Output frames a transition lands on (where `frames` jumps).
    pub transitions: Vec<usize>,
    /// Mean distance of the played root to the path, m.
    pub mean_distance: f32,
    /// Arc length of the path point closest to the last root, m.
    pub reached: f32,
    /// Length of the path, m.
    pub path_length: f32,
}

impl Graph {
    /// Path synthesis: [`Graph::plan_path`] for at most `frames` frames, the plan played by
    /// [`Graph::play`] from the path's first point (facing its first segment), and measured on
    /// the played root.
    pub fn synthesize_path(
        &self,
        db: &Database,
        points: &[Vec2],
        frames: usize,
        o: &PlanOptions,
    ) -> Result<PathRun> {
        let (walk, _) = self.plan_path(db, points, frames, o)?;
        let (start, _) = self.start_on_path(points)?;
        let poses = self.play(db, &walk, start)?;
        let n = db.joints();
        let root: Vec<Vec2> = poses
            .chunks_exact(n)
            .map(|p| Vec2::new(p[0].translation.x, p[0].translation.z))
            .collect();
        let transitions: Vec<usize> = walk
            .windows(2)
            .enumerate()
            .filter(|(_, w)| w[1] != w[0] + 1)
            .map(|(i, _)| i + 1)
            .collect();
        let mean_distance = root
            .iter()
            .map(|&p| closest_on_path(points, p).1)
            .sum::<f32>()
            / root.len() as f32;
        let reached = closest_on_path(points, *root.last().unwrap_or(&points[0])).0;
        Ok(PathRun {
            frames: walk,
            poses,
            root,
            transitions,
            mean_distance,
            reached,
            path_length: path_length(points),
        })
    }
}
