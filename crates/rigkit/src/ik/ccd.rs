//! Cyclic coordinate descent: from the joint nearest the end to the root, turn each joint so that
//! the end joint swings toward the target (about the hinge axis for hinges), clamping each move
//! to the joint's limit.

use glam::{Quat, Vec3};

use crate::ik::{align_end, Chain};

/// One sweep over the chain.
pub(crate) fn iterate(chain: &mut Chain, target: Vec3, orientation: Option<Quat>) {
    for i in (0..chain.len() - 1).rev() {
        chain.turn_toward(i, chain.end(), target);
        chain.fk_from(i);
    }
    align_end(chain, orientation);
}
