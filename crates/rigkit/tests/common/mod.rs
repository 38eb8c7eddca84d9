//! Shared by the integration tests: where the real data lives (`RIGKIT_DATA`).
#![allow(dead_code)]

// The one `RIGKIT_DATA` lookup of the workspace, shared with the benches and rigkit-physics.
#[path = "../../../rigkit-bench/src/data.rs"]
mod data;
#[allow(unused_imports)] // each test uses some of them
pub use data::{data_dir, data_file, project_root};

use std::collections::HashMap;

use rigkit::retarget::{Pair, Role, Side};

/// Upper and lower arms and legs, both sides, whose joint and child joint have a role in both
/// maps: ((source joint, source child), (target joint, target child)).
pub fn limb_bones(
    source: &HashMap<Role, usize>,
    target: &HashMap<Role, usize>,
) -> Vec<((usize, usize), (usize, usize))> {
    [
        Role::UpperArm,
        Role::LowerArm,
        Role::UpperLeg,
        Role::LowerLeg,
    ]
    .iter()
    .flat_map(|f| [f(Side::Left), f(Side::Right)])
    .filter_map(|role| {
        let child = match role {
            Role::UpperLeg(s) => Role::LowerLeg(s),
            Role::LowerLeg(s) => Role::Foot(s),
            Role::UpperArm(s) => Role::LowerArm(s),
            Role::LowerArm(s) => Role::Hand(s),
            _ => unreachable!(),
        };
        Some((
            (*source.get(&role)?, *source.get(&child)?),
            (*target.get(&role)?, *target.get(&child)?),
        ))
    })
    .collect()
}

/// Asserts that the hips, a thigh, a foot, a forearm and the head are mapped source to target
/// by `pairs`, as the role maps `source` and `target` name them.
pub fn assert_core_roles_mapped(
    name: &str,
    pairs: &[Pair],
    source: &HashMap<Role, usize>,
    target: &HashMap<Role, usize>,
) {
    for role in [
        Role::Hips,
        Role::UpperLeg(Side::Left),
        Role::Foot(Side::Right),
        Role::LowerArm(Side::Left),
        Role::Head,
    ] {
        assert!(
            pairs
                .iter()
                .any(|p| Some(&p.target) == target.get(&role)
                    && Some(&p.source) == source.get(&role)),
            "{name}: {role:?} not mapped"
        );
    }
}
