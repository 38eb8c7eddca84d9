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

use crate::ik::chain::arc;
use crate::ik::{align_end, Chain};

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
        let k = if chain.hinge_axis(i).is_some() {
            (i + 2).min(n - 1)
        } else {
            i + 1
        };
        chain.turn_toward(i, chain.pos[k], chain.points[k]);
        chain.fk_from(i);
    }
    align_end(chain, orientation);
}
