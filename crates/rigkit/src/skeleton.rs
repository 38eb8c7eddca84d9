//! Joint hierarchies stored parents-first, so that forward kinematics is one linear pass.

use crate::error::{Error, Result};
use crate::math::Transform;

/// A joint as a loader reads it, in the file's own order.
#[derive(Clone, Debug)]
pub struct JointDef {
    /// Name of the joint.
    pub name: String,
    /// Index of the parent in the same (file-order) list.
    pub parent: Option<usize>,
    /// Rest (bind) local transform.
    pub rest: Transform,
}

/// A joint hierarchy: names, parents and rest pose.
///
/// Invariant: `parent(i) < i` for every joint, so a forward loop visits parents before children.
/// [`Skeleton::new`] reorders joints to establish it and keeps the map back to the caller's order.
#[derive(Clone, Debug)]
pub struct Skeleton {
    names: Vec<String>,
    parents: Vec<u32>,
    rest: Vec<Transform>,
    source_index: Vec<u32>,
    joint_of_source: Vec<u32>,
}

impl Skeleton {
    /// Parent value of a root joint in [`Skeleton::parents`].
    pub const NO_PARENT: u32 = u32::MAX;

    /// Builds a skeleton from joints in any order. Errors name the joint for a dangling parent,
    /// a cycle, a duplicate name or a non-finite rest transform.
    pub fn new(joints: Vec<JointDef>) -> Result<Skeleton> {
        let n = joints.len();
        if n >= Self::NO_PARENT as usize {
            return Err(Error::invalid(
                "skeleton",
                format!("{n} joints is more than supported"),
            ));
        }
        let mut by_name = std::collections::HashMap::with_capacity(n);
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); n];
        let mut roots = Vec::new();
        for (i, j) in joints.iter().enumerate() {
            if let Some(first) = by_name.insert(j.name.as_str(), i) {
                return Err(Error::invalid(
                    format!("joint {i} '{}'", j.name),
                    format!("duplicate name (joint {first} has it too)"),
                ));
            }
            if !j.rest.is_finite() {
                return Err(Error::invalid(
                    format!("joint {i} '{}'", j.name),
                    "rest transform is not finite",
                ));
            }
            match j.parent {
                None => roots.push(i),
                Some(p) if p >= n => {
                    return Err(Error::invalid(
                        format!("joint {i} '{}'", j.name),
                        format!("parent index {p} is out of range (there are {n} joints)"),
                    ))
                }
                Some(p) if p == i => {
                    return Err(Error::invalid(
                        format!("joint {i} '{}'", j.name),
                        "is its own parent",
                    ))
                }
                Some(p) => children[p].push(i),
            }
        }
        // Keep the caller's order when it is already parents-first; otherwise depth-first pre-order.
        let already_sorted = joints
            .iter()
            .enumerate()
            .all(|(i, j)| j.parent.is_none_or(|p| p < i));
        let order: Vec<usize> = if already_sorted {
            (0..n).collect()
        } else {
            let mut order = Vec::with_capacity(n);
            let mut stack: Vec<usize> = roots.iter().rev().copied().collect();
            while let Some(i) = stack.pop() {
                order.push(i);
                stack.extend(children[i].iter().rev());
            }
            if order.len() != n {
                let mut seen = vec![false; n];
                order.iter().for_each(|&i| seen[i] = true);
                let i = (0..n).find(|&i| !seen[i]).unwrap_or(0);
                return Err(Error::invalid(
                    format!("joint {i} '{}'", joints[i].name),
                    "is part of a parent cycle (no root above it)",
                ));
            }
            order
        };
        let mut joint_of_source = vec![0u32; n];
        for (new, &old) in order.iter().enumerate() {
            joint_of_source[old] = new as u32;
        }
        let mut names = Vec::with_capacity(n);
        let mut parents = Vec::with_capacity(n);
        let mut rest = Vec::with_capacity(n);
        for &old in &order {
            let j = &joints[old];
            names.push(j.name.clone());
            parents.push(j.parent.map_or(Self::NO_PARENT, |p| joint_of_source[p]));
            rest.push(j.rest);
        }
        Ok(Skeleton {
            names,
            parents,
            rest,
            source_index: order.iter().map(|&i| i as u32).collect(),
            joint_of_source,
        })
    }

    /// Number of joints.
    pub fn len(&self) -> usize {
        self.names.len()
    }

    /// Whether the skeleton has no joints.
    pub fn is_empty(&self) -> bool {
        self.names.is_empty()
    }

    /// Joint names, by index.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Name of `joint`.
    pub fn name(&self, joint: usize) -> &str {
        &self.names[joint]
    }

    /// Parent indices, [`Skeleton::NO_PARENT`] for roots; always `parents[i] < i` otherwise.
    pub fn parents(&self) -> &[u32] {
        &self.parents
    }

    /// Parent of `joint`, `None` for a root.
    pub fn parent(&self, joint: usize) -> Option<usize> {
        let p = self.parents[joint];
        (p != Self::NO_PARENT).then_some(p as usize)
    }

    /// Rest local transforms, by joint.
    pub fn rest_pose(&self) -> &[Transform] {
        &self.rest
    }

    /// Index of a joint by exact name.
    pub fn find(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// Resolves a joint given by name or by index (as typed on a command line), or says why not.
    pub fn resolve(&self, name_or_index: &str) -> Result<usize> {
        if let Some(i) = self.find(name_or_index) {
            return Ok(i);
        }
        match name_or_index.parse::<usize>() {
            Ok(i) if i < self.len() => Ok(i),
            _ => Err(Error::invalid(
                format!("joint '{name_or_index}'"),
                "no joint has this name or index",
            )),
        }
    }

    /// Index of this joint in the order the joints were given to [`Skeleton::new`].
    pub fn source_index(&self, joint: usize) -> usize {
        self.source_index[joint] as usize
    }

    /// The joint built from the caller's `source`-th joint.
    pub fn joint_of_source(&self, source: usize) -> usize {
        self.joint_of_source[source] as usize
    }

    /// Joints on the path from `root` down to `end`, root first, or `None` if `end` is not below
    /// `root` (inclusive).
    pub fn chain(&self, root: usize, end: usize) -> Option<Vec<usize>> {
        let mut chain = vec![end];
        let mut j = end;
        while j != root {
            j = self.parent(j)?;
            chain.push(j);
        }
        chain.reverse();
        Some(chain)
    }

    /// `true` for `joint` and every joint below it.
    pub fn subtree_mask(&self, joint: usize) -> Vec<bool> {
        let mut mask = vec![false; self.len()];
        mask[joint] = true;
        for i in joint + 1..self.len() {
            if let Some(p) = self.parent(i) {
                mask[i] = mask[p];
            }
        }
        mask
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn def(name: &str, parent: Option<usize>) -> JointDef {
        JointDef {
            name: name.into(),
            parent,
            rest: Transform::IDENTITY,
        }
    }

    #[test]
    fn reorders_children_before_parents_and_keeps_the_map() {
        let s = Skeleton::new(vec![
            def("hand", Some(2)),
            def("root", None),
            def("arm", Some(1)),
        ])
        .unwrap();
        assert_eq!(s.names(), ["root", "arm", "hand"]);
        assert_eq!(s.parents(), [Skeleton::NO_PARENT, 0, 1]);
        assert_eq!(s.source_index(0), 1);
        assert_eq!(s.joint_of_source(0), 2);
        assert_eq!(s.chain(0, 2), Some(vec![0, 1, 2]));
        assert_eq!(s.subtree_mask(1), vec![false, true, true]);
    }

    #[test]
    fn rejects_cycles_dangling_parents_and_duplicates() {
        let cycle =
            Skeleton::new(vec![def("r", None), def("a", Some(2)), def("b", Some(1))]).unwrap_err();
        assert!(cycle.to_string().contains("cycle"), "{cycle}");
        let dangling = Skeleton::new(vec![def("r", None), def("a", Some(7))]).unwrap_err();
        assert!(dangling.to_string().contains("out of range"), "{dangling}");
        let dup = Skeleton::new(vec![def("r", None), def("r", Some(0))]).unwrap_err();
        assert!(dup.to_string().contains("duplicate"), "{dup}");
    }
}
