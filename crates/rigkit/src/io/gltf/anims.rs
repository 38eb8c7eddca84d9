//! Animations as clips: translation, rotation and scale channels with STEP, LINEAR and
//! CUBICSPLINE samplers (values for CUBICSPLINE are kept as `[in, value, out]` per key).

use std::collections::HashSet;
use std::fmt::{self, Display};

use glam::{Quat, Vec3};
use gltf::json::accessor::Type;
use gltf::json::animation::{Interpolation as GltfInterpolation, Property};
use gltf::json::validation::Checked;

use super::accessor::Floats;
use super::Doc;
use crate::anim::{Clip, Interpolation, Track};
use crate::error::Result;
use crate::skeleton::Skeleton;

/// "animation 2 channel 5 output", formatted only when an error needs it.
#[derive(Clone, Copy)]
struct ChannelName {
    a: usize,
    c: usize,
    part: &'static str,
}

impl Display for ChannelName {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "animation {} channel {}{}", self.a, self.c, self.part)
    }
}

pub(super) fn clips(doc: &Doc, skeleton: &Skeleton) -> Result<Vec<Clip>> {
    let mut clips = Vec::with_capacity(doc.root.animations.len());
    for (a, anim) in doc.root.animations.iter().enumerate() {
        let (mut translations, mut rotations, mut scales) = (Vec::new(), Vec::new(), Vec::new());
        let mut targets = HashSet::new();
        for (c, channel) in anim.channels.iter().enumerate() {
            let element = ChannelName { a, c, part: "" };
            let node = channel.target.node.value();
            if node >= skeleton.len() {
                return Err(doc.err(
                    element,
                    format!(
                        "target node {node} is out of range (the file has {})",
                        skeleton.len()
                    ),
                ));
            }
            let path = match channel.target.path {
                Checked::Valid(Property::MorphTargetWeights) => continue, // Morph targets are not supported.
                Checked::Valid(p) => p,
                Checked::Invalid => return Err(doc.err(element, "invalid target path")),
            };
            if !targets.insert((node, path as u8)) {
                return Err(doc.err(
                    element,
                    format!("targets node {node} {path:?} a second time in the same animation"),
                ));
            }
            let s = channel.sampler.value();
            let sampler = anim.samplers.get(s).ok_or_else(|| {
                doc.err(
                    element,
                    format!(
                        "sampler {s} is out of range (the animation has {})",
                        anim.samplers.len()
                    ),
                )
            })?;
            let interpolation = match sampler.interpolation {
                Checked::Valid(GltfInterpolation::Step) => Interpolation::Step,
                Checked::Valid(GltfInterpolation::Linear) => Interpolation::Linear,
                Checked::Valid(GltfInterpolation::CubicSpline) => Interpolation::CubicSpline,
                Checked::Invalid => {
                    return Err(doc.err(
                        format!("animation {a} sampler {s}"),
                        "invalid interpolation",
                    ))
                }
            };
            let times = doc.read_f32(
                sampler.input.value(),
                &ChannelName {
                    part: " input",
                    ..element
                },
                Type::Scalar,
                Floats::F32,
            )?;
            let per_key = if interpolation == Interpolation::CubicSpline {
                3
            } else {
                1
            };
            let out_what = ChannelName {
                part: " output",
                ..element
            };
            let (ty, accept) = match path {
                Property::Rotation => (Type::Vec4, Floats::Normalized),
                _ => (Type::Vec3, Floats::Any),
            };
            let output_count = doc.count(sampler.output.value(), &out_what)?;
            if output_count != times.len() * per_key {
                return Err(doc.err(
                    element,
                    format!(
                        "sampler {s} has {output_count} output values for {} keys (expected {} for {interpolation:?})",
                        times.len(),
                        times.len() * per_key
                    ),
                ));
            }
            let values = doc.read_f32(sampler.output.value(), &out_what, ty, accept)?;
            let joint = skeleton.joint_of_source(node) as u32;
            let within = |e| doc.within(element, e);
            match path {
                Property::Translation => translations
                    .push(Track::new(joint, interpolation, times, vec3s(&values)).map_err(within)?),
                Property::Scale => scales
                    .push(Track::new(joint, interpolation, times, vec3s(&values)).map_err(within)?),
                _ => {
                    let quats = quats(doc, &element, &values, per_key)?;
                    rotations.push(Track::new(joint, interpolation, times, quats).map_err(within)?);
                }
            }
        }
        let name = anim.name.clone().unwrap_or_else(|| format!("animation{a}"));
        let clip = Clip::new(name, skeleton.len(), translations, rotations, scales)
            .map_err(|e| doc.within(format!("animation {a}"), e))?;
        clips.push(
            doc.clips
                .store(clip, skeleton)
                .map_err(|e| doc.within(format!("animation {a}"), e))?,
        );
    }
    Ok(clips)
}

fn vec3s(flat: &[f32]) -> Vec<Vec3> {
    flat.chunks_exact(3)
        .map(|c| Vec3::new(c[0], c[1], c[2]))
        .collect()
}

/// Rotation keys normalised (cubic-spline tangents are left as they are: they are not rotations).
fn quats(doc: &Doc, element: &dyn Display, flat: &[f32], per_key: usize) -> Result<Vec<Quat>> {
    let mut out: Vec<Quat> = flat
        .chunks_exact(4)
        .map(|c| Quat::from_xyzw(c[0], c[1], c[2], c[3]))
        .collect();
    let value_slot = per_key / 2; // 0 for step/linear, 1 (the middle of in/value/out) for cubic.
    for (k, q) in out.iter_mut().skip(value_slot).step_by(per_key).enumerate() {
        *q = crate::math::unit_quat(*q).ok_or_else(|| {
            doc.err(
                format!("{element} key {k}"),
                format!("rotation {q:?} is not a finite non-zero quaternion"),
            )
        })?;
    }
    Ok(out)
}
