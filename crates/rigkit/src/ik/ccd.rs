//! Cyclic coordinate descent: from the joint nearest the end to the root, turn each joint so that
//! the end joint swings toward the target (about the hinge axis for hinges), clamping each move
//! to the joint's limit.

use glam::{Quat, Vec3};

use crate::ik::{align_end, Chain};

/// One sweep over the chain.
pub(crate) fn iterate(chain: &mut Chain, target: Vec3, orientation: Option<Quat>) {
    let end = chain.len() - 1;
    for i in (0..end).rev() {
        // Only the end's position is needed by the next joint up: move it rigidly with joint i.
        let before = chain.local[i];
        chain.turn_toward(i, chain.pos[end], target);
        let p = chain.parent_rot(i);
        let turn = p * chain.local[i] * before.conjugate() * p.conjugate();
        chain.pos[end] = chain.pos[i] + turn * (chain.pos[end] - chain.pos[i]);
    }
    chain.fk();
    align_end(chain, orientation);
}
