//! BVH export: a skeleton and a clip, sampled frame by frame into a [`BvhLayout`]'s channels.
//!
//! OFFSET is each joint's rest translation; position channels carry the local translation and
//! rotation channels the local rotation (rest rotation included), decomposed into the joint's
//! axis order. BVH cannot hold scale: rest and animated scale are not written. Values are in the
//! skeleton's units (whatever scale it was imported with).

use std::fmt::Write as _;
use std::io::Write;
use std::path::Path;

use glam::{DQuat, Vec3};

use super::euler::{decompose, twist};
use super::{BvhLayout, Channel};
use crate::anim::{Clip, SamplingCache};
use crate::error::{Error, Result};
use crate::io::Asset;
use crate::skeleton::Skeleton;

/// Writes clip `clip` of `asset` (`None`: its rest pose) to a file, with the asset's own BVH
/// layout or, for assets from other formats, [`BvhLayout::for_skeleton`] at `frame_time` seconds.
pub fn save_asset(path: &Path, asset: &Asset, clip: Option<usize>, frame_time: f32) -> Result<()> {
    let clip = match clip {
        Some(i) => Some(asset.clips.get(i).ok_or_else(|| {
            Error::invalid(
                format!("clip {i}"),
                format!("no such clip ({} in {})", asset.clips.len(), asset.source),
            )
        })?),
        None => None,
    };
    let layout = match &asset.bvh {
        Some(layout) => layout.clone(),
        None => BvhLayout::for_skeleton(&asset.skeleton, clip, frame_time)?,
    };
    let (keep, names) = skeleton_joints(asset);
    let file = std::fs::File::create(path).map_err(|e| Error::io(path, e))?;
    let mut out = std::io::BufWriter::new(file);
    let relabel = |e: Error| match e {
        Error::Io { source, .. } => Error::io(path, source),
        other => other,
    };
    write_joints(&asset.skeleton, clip, &layout, &keep, &names, &mut out).map_err(relabel)?;
    out.flush().map_err(|e| Error::io(path, e))
}

/// The joints of an asset that a BVH holds, and their names. With skins: every skin joint and
/// its ancestors (so world positions are unchanged), not the nodes that only carry meshes or
/// nothing (a glTF makes every node a joint). Names are the file's own where the import kept
/// them (glTF allows duplicates: a bone `Head` and the mesh node `Head` under it), the
/// skeleton's unique ones only where two kept joints would share a name.
fn skeleton_joints(asset: &Asset) -> (Vec<bool>, Vec<String>) {
    let sk = &asset.skeleton;
    let n = sk.len();
    let mut keep = vec![asset.skins.is_empty(); n];
    for skin in &asset.skins {
        for &j in &skin.joints {
            let mut at = Some(j as usize);
            while let Some(a) = at.filter(|&a| a < n && !keep[a]) {
                keep[a] = true;
                at = sk.parent(a);
            }
        }
    }
    let file = asset
        .extras
        .as_ref()
        .map_or_else(|| vec![None; n], |e| e.file_joint_names(sk));
    let mut count = std::collections::HashMap::<&str, usize>::new();
    for j in (0..n).filter(|&j| keep[j]) {
        *count
            .entry(file[j].as_deref().unwrap_or(sk.name(j)))
            .or_default() += 1;
    }
    let names = (0..n)
        .map(|j| match file[j].as_deref() {
            Some(f) if count.get(f) == Some(&1) => f.to_string(),
            _ => sk.name(j).to_string(),
        })
        .collect();
    (keep, names)
}

/// [`write()`] to a file.
pub fn save(
    path: &Path,
    skeleton: &Skeleton,
    clip: Option<&Clip>,
    layout: &BvhLayout,
) -> Result<()> {
    let file = std::fs::File::create(path).map_err(|e| Error::io(path, e))?;
    let mut out = std::io::BufWriter::new(file);
    let relabel = |e: Error| match e {
        Error::Io { source, .. } => Error::io(path, source),
        other => other,
    };
    write(skeleton, clip, layout, &mut out).map_err(relabel)?;
    out.flush().map_err(|e| Error::io(path, e))
}

/// Writes HIERARCHY and MOTION. Frame `f` samples `clip` at `clip.start() + layout.time_of_frame(f)`
/// (the rest pose without a clip). Joints are written depth-first, so the file's order may differ
/// from the skeleton's when that is not depth-first. Rotation channels may name one, two or three
/// different axes; other combinations are refused.
pub fn write(
    skeleton: &Skeleton,
    clip: Option<&Clip>,
    layout: &BvhLayout,
    out: &mut impl Write,
) -> Result<()> {
    let keep = vec![true; skeleton.len()];
    let names: Vec<String> = skeleton.names().to_vec();
    write_joints(skeleton, clip, layout, &keep, &names, out)
}

/// [`write`] of the joints `keep` marks (every kept joint's parent must be kept too), each
/// named `names[joint]`.
fn write_joints(
    skeleton: &Skeleton,
    clip: Option<&Clip>,
    layout: &BvhLayout,
    keep: &[bool],
    names: &[String],
    out: &mut impl Write,
) -> Result<()> {
    layout.check(skeleton)?;
    if let Some(c) = clip {
        c.check_joint_count(skeleton.len())?;
    }
    let order: Vec<usize> = depth_first(skeleton)
        .into_iter()
        .filter(|&j| keep[j])
        .collect();
    let plans = order
        .iter()
        .map(|&j| JointPlan::new(skeleton, layout, j))
        .collect::<Result<Vec<_>>>()?;
    let io = |e| Error::io("BVH output", e);

    let mut text = String::from("HIERARCHY\n");
    let mut depth = 0;
    for (k, &j) in order.iter().enumerate() {
        // Indentation stops growing at 32 levels so that output stays linear in the joint count.
        let indent = |n: usize| "\t".repeat(n.min(32));
        let o = skeleton.rest_pose()[j].translation;
        if layout.end_sites[j] {
            let _ = writeln!(
                text,
                "{0}End Site\n{0}{{\n{0}\tOFFSET {1} {2} {3}",
                indent(depth),
                o.x,
                o.y,
                o.z
            );
        } else {
            let keyword = if skeleton.parent(j).is_none() {
                "ROOT"
            } else {
                "JOINT"
            };
            let channels: Vec<&str> = layout.channels[j].iter().map(|c| c.name()).collect();
            let _ = writeln!(
                text,
                "{0}{keyword} {1}\n{0}{{\n{0}\tOFFSET {2} {3} {4}",
                indent(depth),
                names[j],
                o.x,
                o.y,
                o.z
            );
            let _ = writeln!(
                text,
                "{}\tCHANNELS {} {}",
                indent(depth),
                channels.len(),
                channels.join(" ")
            );
        }
        // Close this joint and every ancestor that the next joint in the order is not below.
        depth += 1;
        let next_parent = order.get(k + 1).and_then(|&n| skeleton.parent(n));
        let mut at = Some(j);
        while at.is_some() && at != next_parent {
            depth -= 1;
            let _ = writeln!(text, "{}}}", indent(depth));
            at = at.and_then(|a| skeleton.parent(a));
        }
    }
    let _ = writeln!(
        text,
        "MOTION\nFrames: {}\nFrame Time: {}",
        layout.frame_count, layout.frame_time
    );
    out.write_all(text.as_bytes()).map_err(io)?;

    let mut pose = skeleton.rest_pose().to_vec();
    let mut cache = clip.map(SamplingCache::new).unwrap_or_default();
    let mut previous: Vec<Option<[f64; 3]>> = vec![None; order.len()];
    for f in 0..layout.frame_count {
        if let Some(c) = clip {
            c.sample(c.start() + layout.time_of_frame(f), &mut cache, &mut pose)?;
        }
        text.clear();
        for ((plan, &j), prev) in plans.iter().zip(&order).zip(&mut previous) {
            plan.write_values(
                pose[j].translation,
                pose[j].rotation.as_dquat(),
                prev,
                &mut text,
            );
        }
        text.pop(); // the last separator
        text.push('\n');
        out.write_all(text.as_bytes()).map_err(io)?;
    }
    Ok(())
}

/// Joints in depth-first pre-order, roots in skeleton order, children in skeleton order.
fn depth_first(skeleton: &Skeleton) -> Vec<usize> {
    let n = skeleton.len();
    let mut children = vec![Vec::new(); n];
    let mut stack = Vec::new();
    for j in (0..n).rev() {
        match skeleton.parent(j) {
            Some(p) => children[p].push(j),
            None => stack.push(j),
        }
    }
    // Children were pushed in reverse order, so popping the stack yields them in order.
    let mut order = Vec::with_capacity(n);
    while let Some(j) = stack.pop() {
        order.push(j);
        stack.extend(children[j].iter().copied());
    }
    order
}

/// How one joint's values are produced from its local transform.
struct JointPlan<'a> {
    channels: &'a [Channel],
    /// Distinct rotation axes in channel order, completed to three (the extra ones are not written).
    axes: [usize; 3],
    rotation_count: usize,
}

impl<'a> JointPlan<'a> {
    fn new(skeleton: &Skeleton, layout: &'a BvhLayout, joint: usize) -> Result<Self> {
        let channels = &layout.channels[joint];
        let rot: Vec<usize> = channels
            .iter()
            .filter(|c| c.is_rotation())
            .map(|c| c.axis())
            .collect();
        let distinct = rot.iter().enumerate().all(|(i, a)| !rot[..i].contains(a));
        if !distinct {
            let names: Vec<&str> = channels
                .iter()
                .filter(|c| c.is_rotation())
                .map(|c| c.name())
                .collect();
            return Err(Error::invalid(
                format!("BVH layout: joint '{}'", skeleton.name(joint)),
                format!(
                    "cannot write rotation channels {} (export needs up to three different axes)",
                    names.join(" ")
                ),
            ));
        }
        let mut axes = [0; 3];
        axes[..rot.len()].copy_from_slice(&rot);
        for k in rot.len()..3 {
            axes[k] = (0..3).find(|a| !axes[..k].contains(a)).unwrap_or(0);
        }
        Ok(JointPlan {
            channels,
            axes,
            rotation_count: rot.len(),
        })
    }

    /// Appends this joint's channel values, each followed by a space.
    fn write_values(
        &self,
        translation: Vec3,
        rotation: DQuat,
        previous: &mut Option<[f64; 3]>,
        text: &mut String,
    ) {
        let angles = match self.rotation_count {
            0 => [0.0; 3],
            1 => [
                twist(rotation, self.axes[0], previous.map(|p| p[0])),
                0.0,
                0.0,
            ],
            // With two axes the third angle is dropped: prefer solutions where it is zero.
            2 => decompose(
                rotation,
                self.axes,
                previous.map(|p| [p[0], p[1], 0.0]).or(Some([0.0; 3])),
            ),
            _ => decompose(rotation, self.axes, *previous),
        };
        *previous = Some(angles);
        let mut next_angle = angles.iter();
        for c in self.channels {
            if c.is_rotation() {
                push_angle(text, next_angle.next().copied().unwrap_or(0.0));
            } else {
                let _ = write!(text, "{}", translation[c.axis()]);
            }
            text.push(' ');
        }
    }
}

/// Degrees to six decimals (1.7e-8 rad, below f32 resolution), without trailing zeros.
fn push_angle(text: &mut String, degrees: f64) {
    let start = text.len();
    let _ = write!(text, "{degrees:.6}");
    let trimmed = text[start..]
        .trim_end_matches('0')
        .trim_end_matches('.')
        .len();
    text.truncate(start + trimmed);
    if &text[start..] == "-0" {
        text.truncate(start);
        text.push('0');
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn angles_are_short_and_exact_to_six_decimals() {
        let mut s = String::new();
        for v in [0.0, -0.0000001, 12.5, -90.0, 1.0 / 3.0] {
            push_angle(&mut s, v);
            s.push(' ');
        }
        assert_eq!(s, "0 0 12.5 -90 0.333333 ");
    }
}
