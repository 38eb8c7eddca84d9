//! FABRIK (Aristidou & Lasenby 2011) with joint limits.
//!
//! The backward pass pins the end on the target and walks to the root, placing each joint on the
//! line back toward its current position, keeping bone lengths. It carries each bone's frame
//! along, so that a joint's limit can be enforced in reverse: the rotation joining bone `i` to
//! bone `i + 1` is projected onto joint `i + 1`'s limit before bone `i` is placed (for a hinge,
//! bone `i` stays in the hinge's plane). The forward pass re-anchors the root and turns each
//! joint, root first, toward its backward-pass position, clamped to its limit. A hinge has one
//! degree of freedom that sets both its bone's direction and the plane of the next hinge, so it
//! turns the joint two ahead toward that joint's backward position instead: aiming only its own
//! bone makes alternating-axis hinge chains converge like 1/k (8 hinges: 0 of 100 random targets
//! to 1 mm in 100 iterations, against 100 of 100 with the look-ahead).

use glam::{Quat, Vec3};

use crate::error::{check_len, Error, Result};
use crate::ik::chain::arc;
use crate::ik::{align_end, Chain, Limit, Settings};
use crate::math::Transform;
use crate::skeleton::Skeleton;

/// One backward and forward pass.
pub(crate) fn iterate(chain: &mut Chain, target: Vec3, orientation: Option<Quat>) {
    let n = chain.len();
    // Backward: `points` are positions, `saved` the bones' frames (base space).
    chain.points[n - 1] = target;
    let last = n - 2;
    let old = chain.pos[n - 1] - chain.pos[last];
    let new = target - chain.pos[last];
    let turn = match (old.try_normalize(), new.try_normalize()) {
        (Some(a), Some(b)) => arc(a, b),
        _ => Quat::IDENTITY,
    };
    chain.saved[last] = (turn * chain.rot[last]).normalize();
    chain.points[last] = target - chain.saved[last] * chain.offset[n - 1];
    for i in (0..last).rev() {
        let child = chain.saved[i + 1];
        let Some(d) = (chain.points[i + 1] - chain.pos[i]).try_normalize() else {
            chain.saved[i] = (child * chain.local[i + 1].conjugate()).normalize();
            chain.points[i] = chain.points[i + 1] - chain.saved[i] * chain.offset[i + 1];
            continue;
        };
        // Joint i+1's local rotation that makes bone i point along d, projected on its limit.
        let d_child = child.conjugate() * d;
        let local = chain.local[i + 1];
        let local = match chain.offset[i + 1].try_normalize() {
            Some(o) => (arc((local * d_child).normalize(), o) * local).normalize(),
            None => local,
        };
        let local = chain.limited(i + 1, local);
        chain.saved[i] = (child * local.conjugate()).normalize();
        chain.points[i] = chain.points[i + 1] - chain.saved[i] * chain.offset[i + 1];
    }
    // Forward: root back in place, each joint turned toward the next backward position.
    for i in 0..n - 1 {
        let k = if chain.is_hinge(i) {
            (i + 2).min(n - 1)
        } else {
            i + 1
        };
        chain.turn_toward(i, chain.pos[k], chain.points[k]);
        // The next joints look at most two ahead: update those. Joint k last moves at step
        // min(k, n - 2), whose update reaches k, so after the loop every joint is up to date.
        chain.fk_range(i, (i + 4).min(n));
    }
    align_end(chain, orientation);
}

/// Several end effectors on one root (a spine with two arms, a hand's fingers): the joints on the
/// paths from `root` to each end, solved together by FABRIK with sub-bases (Aristidou & Lasenby
/// 2011, §4). In the backward pass a joint where branches meet takes the centroid of the positions
/// its branches ask for; in the forward pass it turns by the rotation that best maps its children
/// onto their backward positions (Kabsch, by nalgebra's 3×3 SVD). Limits are clamped as in [`Chain`].
#[derive(Clone, Debug)]
pub struct Tree {
    /// Skeleton joints, parents first; `parent[i]` indexes this list (`None` for the root).
    joints: Vec<usize>,
    parent: Vec<Option<usize>>,
    /// Tree index of each effector's joint.
    ends: Vec<usize>,
    limits: Vec<Option<Limit>>,
    rest: Vec<Quat>,
    offset: Vec<Vec3>,
    local: Vec<Quat>,
    rot: Vec<Quat>,
    pos: Vec<Vec3>,
    points: Vec<Vec3>,
    /// Base space (the root's parent) relative to model space, rigid part only.
    base: Transform,
}

/// What a tree solve did: iterations and the largest end-to-target distance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TreeReport {
    /// Iterations used.
    pub iterations: u32,
    /// Largest distance from an end joint to its target, model units.
    pub max_error: f32,
    /// Whether every end joint reached its target within the tolerance.
    pub reached: bool,
}

impl Tree {
    /// The joints from `root` to each of `ends` (skeleton indices).
    pub fn new(skeleton: &Skeleton, root: usize, ends: &[usize]) -> Result<Tree> {
        if ends.is_empty() {
            return Err(Error::invalid("ik tree", "needs at least one end joint"));
        }
        let mut member = vec![false; skeleton.len()];
        for &e in ends {
            let chain = Chain::new(skeleton, root, e)?;
            chain.joints().iter().for_each(|&j| member[j] = true);
        }
        let joints: Vec<usize> = (0..skeleton.len()).filter(|&j| member[j]).collect();
        let index = |j: usize| joints.iter().position(|&k| k == j);
        let parent: Vec<Option<usize>> = joints
            .iter()
            .map(|&j| {
                if j == root {
                    None
                } else {
                    skeleton.parent(j).and_then(index)
                }
            })
            .collect();
        let ends = ends.iter().filter_map(|&e| index(e)).collect();
        let n = joints.len();
        Ok(Tree {
            rest: joints
                .iter()
                .map(|&j| skeleton.rest_pose()[j].rotation)
                .collect(),
            joints,
            parent,
            ends,
            limits: vec![None; n],
            offset: vec![Vec3::ZERO; n],
            local: vec![Quat::IDENTITY; n],
            rot: vec![Quat::IDENTITY; n],
            pos: vec![Vec3::ZERO; n],
            points: vec![Vec3::ZERO; n],
            base: Transform::IDENTITY,
        })
    }

    /// Skeleton joints of the tree, parents first.
    pub fn joints(&self) -> &[usize] {
        &self.joints
    }

    /// Sets the limit of skeleton joint `joint` (which must be in the tree).
    pub fn set_limit(&mut self, joint: usize, limit: Option<Limit>) -> Result<()> {
        let i = self.joints.iter().position(|&j| j == joint);
        let i = i.ok_or_else(|| {
            Error::invalid("ik tree limit", format!("joint {joint} is not in the tree"))
        })?;
        self.limits[i] = limit;
        Ok(())
    }

    fn fk(&mut self) {
        for i in 0..self.joints.len() {
            match self.parent[i] {
                None => {
                    self.rot[i] = self.local[i];
                    self.pos[i] = self.offset[i];
                }
                Some(p) => {
                    self.rot[i] = (self.rot[p] * self.local[i]).normalize();
                    self.pos[i] = self.pos[p] + self.rot[p] * self.offset[i];
                }
            }
        }
    }

    fn parent_rot(&self, i: usize) -> Quat {
        self.parent[i].map_or(Quat::IDENTITY, |p| self.rot[p])
    }

    /// Turns joint `i` by the base-space rotation `delta`, within its limit.
    fn rotate(&mut self, i: usize, delta: Quat) {
        let p = self.parent_rot(i);
        let local = (p.conjugate() * delta * p * self.local[i]).normalize();
        self.local[i] = match &self.limits[i] {
            Some(l) => (self.rest[i] * l.clamp(self.rest[i].conjugate() * local)).normalize(),
            None => local,
        };
    }

    /// Solves for model-space `targets` (one per end joint given to [`Tree::new`]) and writes the
    /// local rotations back into `pose`.
    pub fn solve(
        &mut self,
        skeleton: &Skeleton,
        pose: &mut [Transform],
        targets: &[Vec3],
        settings: &Settings,
    ) -> Result<TreeReport> {
        check_len("ik tree pose", pose.len(), skeleton.len())?;
        check_len("ik tree targets", targets.len(), self.ends.len())?;
        if self.joints.iter().any(|&j| j >= skeleton.len()) {
            return Err(Error::invalid(
                "ik tree",
                "was built for a larger skeleton than this one",
            ));
        }
        if targets.iter().any(|t| !t.is_finite()) {
            return Err(Error::invalid("ik tree targets", "a target is not finite"));
        }
        // Base: the root's ancestors (rigid part).
        let mut base = Transform::IDENTITY;
        let mut j = self.joints[0];
        while let Some(p) = skeleton.parent(j) {
            base = pose[p] * base;
            j = p;
        }
        self.base = base;
        let inv = base.inverse();
        for (i, &j) in self.joints.iter().enumerate() {
            let scale = self.parent[i].map_or(Vec3::ONE, |p| pose[self.joints[p]].scale);
            self.offset[i] = scale * pose[j].translation;
            self.local[i] = pose[j].rotation.normalize();
        }
        self.fk();
        let goal: Vec<Vec3> = targets.iter().map(|&t| inv.transform_point(t)).collect();
        let tol = settings.tolerance / base.scale.max_element().max(1e-12);
        let error = |tree: &Tree| {
            tree.ends
                .iter()
                .zip(&goal)
                .map(|(&e, g)| (tree.pos[e] - *g).length())
                .fold(0.0, f32::max)
        };
        let mut iterations = 0;
        let n = self.joints.len();
        let mut count = vec![0u32; n];
        while error(self) > tol && iterations < settings.max_iterations {
            // Backward: ends on their targets; each parent at the centroid its children ask for.
            self.points.iter_mut().for_each(|p| *p = Vec3::ZERO);
            count.iter_mut().for_each(|c| *c = 0);
            let mut pinned = vec![false; n];
            for (&e, &g) in self.ends.iter().zip(&goal) {
                self.points[e] = g;
                pinned[e] = true;
            }
            for i in (1..n).rev() {
                if !pinned[i] && count[i] > 0 {
                    self.points[i] /= count[i] as f32;
                }
                let p = self.parent[i].unwrap_or(0);
                if pinned[p] {
                    continue;
                }
                let dir = (self.pos[p] - self.points[i])
                    .try_normalize()
                    .unwrap_or(Vec3::Y);
                let ask = self.points[i] + dir * self.offset[i].length();
                self.points[p] += ask;
                count[p] += 1;
            }
            // Forward: from the root, turn each joint to map its children onto their points.
            for i in 0..n {
                let mut h = nalgebra::Matrix3::<f64>::zeros();
                let mut children = 0;
                let mut single = None;
                for c in (i + 1..n).filter(|&c| self.parent[c] == Some(i)) {
                    let (Some(a), Some(b)) = (
                        (self.pos[c] - self.pos[i]).try_normalize(),
                        (self.points[c] - self.pos[i]).try_normalize(),
                    ) else {
                        continue;
                    };
                    h += nalgebra::Vector3::new(b.x as f64, b.y as f64, b.z as f64)
                        * nalgebra::RowVector3::new(a.x as f64, a.y as f64, a.z as f64);
                    single = Some((a, b));
                    children += 1;
                }
                let delta = match (children, single) {
                    (0, _) | (_, None) => continue,
                    (1, Some((a, b))) => arc(a, b),
                    _ => kabsch(&h),
                };
                self.rotate(i, delta);
                self.fk();
            }
            iterations += 1;
        }
        for (&j, &q) in self.joints.iter().zip(&self.local) {
            pose[j].rotation = q;
        }
        let max_error = error(self) * base.scale.max_element();
        Ok(TreeReport {
            iterations,
            max_error,
            reached: max_error <= settings.tolerance,
        })
    }
}

/// The rotation `R` maximising `Σ bᵢ·R aᵢ` for `h = Σ bᵢ aᵢᵀ`: `R = U diag(1, 1, det) Vᵀ`.
fn kabsch(h: &nalgebra::Matrix3<f64>) -> Quat {
    let svd = h.svd(true, true);
    let (Some(u), Some(vt)) = (svd.u, svd.v_t) else {
        return Quat::IDENTITY;
    };
    let d = (u * vt).determinant().signum();
    let r = u * nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(1.0, 1.0, d)) * vt;
    let m = glam::Mat3::from_cols_array(&std::array::from_fn(|k| r[(k % 3, k / 3)] as f32));
    Quat::from_mat3(&m).normalize()
}
