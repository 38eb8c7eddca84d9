//! `<library_animations>` and `<library_animation_clips>` to clips of TRS tracks.
//!
//! Collada animates the numbers of a node's transform elements (a whole `<matrix>`, one of its
//! entries, `location.X`, `rotationZ.ANGLE`, ...). Each animated node is therefore evaluated as a
//! whole: at every key time of every channel that targets it, the node's elements are rebuilt with
//! the animated numbers, multiplied in document order, converted to Y-up metres and decomposed into
//! translation, rotation and scale keys (shear is dropped). Tracks are LINEAR (slerp for rotations),
//! or STEP when every key of the node is STEP. Between keys this is the TRS interpolation glTF
//! uses, not Collada's element-wise one; at the keys the two agree.
//!
//! - STEP segments inside a LINEAR track get a holding key just before the next key.
//! - BEZIER segments are sampled into LINEAR keys at most 1/60 s apart (at most 256 per segment),
//!   the curve evaluated exactly (2-D control points solved for time; 1-D tangents placed at
//!   thirds). HERMITE, CARDINAL and BSPLINE keys are read as LINEAR.
//! - Channels whose target does not resolve to a transform element of a scene node are skipped,
//!   as other importers do (Blender writes object channels such as `Armature/location.X` for nodes
//!   that only have a `<matrix>`); a malformed sampler or source is an error.
//! - Without `<animation_clip>`s, everything is one clip named after the file. A clip's
//!   `start`/`end` limit its keys (with keys added at both ends).

use std::collections::BTreeMap;

use glam::{Quat, Vec3};
use roxmltree::Node;

use super::doc::{child, children, Doc, Source};
use super::frame::Frame;
use super::scene::{local_matrix, Op, Scene};
use crate::anim::{Clip, Interpolation, Track};
use crate::error::Result;
use crate::math::Transform;
use crate::skeleton::Skeleton;

/// Most keys one node's tracks may get after BEZIER sampling, and most channel evaluations for
/// one node (key times × channels): bounds on the work a small malicious file can ask for.
const MAX_KEYS: usize = 1 << 20;
const MAX_EVALUATIONS: usize = 1 << 26;
/// BEZIER sampling: at most this many seconds between keys, at most this many keys per segment.
const BEZIER_STEP: f32 = 1.0 / 60.0;
const BEZIER_MAX_SUBDIVISIONS: usize = 256;

#[derive(Clone, Copy, PartialEq, Eq)]
enum Interp {
    Linear,
    Step,
    Bezier,
}

struct Sampler {
    times: Vec<f32>,
    values: Source<f32>,
    /// One per key.
    interp: Vec<Interp>,
    /// (in, out) control points, present when a key is BEZIER.
    tangents: Option<(Source<f32>, Source<f32>)>,
}

/// One resolved `<channel>`.
pub(super) struct Channel<'a> {
    xml: Node<'a, 'a>,
    node: usize,
    /// Index into the node's transform elements.
    op: usize,
    /// The single number animated, or `None` for the whole element.
    component: Option<usize>,
    sampler: Sampler,
}

/// Every channel of the document whose target resolves, in document order.
pub(super) fn read_channels<'a>(
    doc: &Doc<'a, 'a>,
    root: Node<'a, 'a>,
    scene: &Scene<'a, 'a>,
) -> Result<Vec<Channel<'a>>> {
    let mut out = Vec::new();
    let Some(lib) = child(root, "library_animations") else {
        return Ok(out);
    };
    for xml in lib
        .descendants()
        .filter(|n| n.tag_name().name() == "channel")
    {
        let target = doc.attr(xml, "target")?;
        let Some((node, op, component)) = resolve_target(doc, scene, target) else {
            continue;
        };
        let sampler_node = doc.resolve_tag(xml, doc.attr(xml, "source")?, "sampler")?;
        let sampler = read_sampler(doc, sampler_node)?;
        let width = component.map_or(scene.nodes[node].ops[op].op.len(), |_| 1);
        if sampler.values.stride != width {
            return Err(doc.err(
                xml,
                format!(
                    "target '{target}' takes {width} numbers per key, the sampler's OUTPUT has {}",
                    sampler.values.stride
                ),
            ));
        }
        out.push(Channel {
            xml,
            node,
            op,
            component,
            sampler,
        });
    }
    Ok(out)
}

/// `nodeId/sid`, `nodeId/sid.X`, `nodeId/sid.ANGLE`, `nodeId/sid(3)` or `nodeId/sid(1)(2)` (row, column).
fn resolve_target(doc: &Doc, scene: &Scene, target: &str) -> Option<(usize, usize, Option<usize>)> {
    let (id, rest) = target.split_once('/')?;
    let node = scene.of_xml(doc.by_id(id)?)?;
    let split = rest.find(['.', '(']).unwrap_or(rest.len());
    let (sid, selector) = rest.split_at(split);
    let ops = &scene.nodes[node].ops;
    let op = ops.iter().position(|o| o.sid == Some(sid))?;
    let kind = ops[op].op;
    let component = if selector.is_empty() {
        None
    } else if let Some(member) = selector.strip_prefix('.') {
        let k = match (kind, member) {
            (Op::Translate | Op::Scale | Op::Rotate, "X") => 0,
            (Op::Translate | Op::Scale | Op::Rotate, "Y") => 1,
            (Op::Translate | Op::Scale | Op::Rotate, "Z") => 2,
            (Op::Rotate, "ANGLE") => 3,
            _ => return None,
        };
        Some(k)
    } else {
        let indices: Vec<usize> = selector
            .strip_prefix('(')?
            .strip_suffix(')')?
            .split(")(")
            .map(|s| s.parse().ok())
            .collect::<Option<_>>()?;
        let k = match (kind, indices.as_slice()) {
            (Op::Matrix, &[row, col]) if row < 4 && col < 4 => row * 4 + col,
            (_, &[k]) if k < kind.len() => k,
            _ => return None,
        };
        Some(k)
    };
    Some((node, op, component))
}

fn read_sampler<'a>(doc: &Doc<'a, 'a>, sampler: Node<'a, 'a>) -> Result<Sampler> {
    let inputs = doc.inputs(sampler)?;
    let get = |s: &str| inputs.iter().find(|i| i.semantic == s).map(|i| i.source);
    let input = get("INPUT").ok_or_else(|| doc.err(sampler, "has no INPUT"))?;
    let output = get("OUTPUT").ok_or_else(|| doc.err(sampler, "has no OUTPUT"))?;
    let time_source = doc.float_source(input)?;
    let times: Vec<f32> = time_source
        .values
        .iter()
        .step_by(time_source.stride)
        .copied()
        .collect();
    if times.is_empty() {
        return Err(doc.err(input, "has no key times"));
    }
    if let Some(k) = times.iter().position(|t| !t.is_finite()) {
        return Err(doc.err(input, format!("key {k} has a non-finite time")));
    }
    if let Some(k) = times.windows(2).position(|w| w[1] < w[0]) {
        return Err(doc.err(
            input,
            format!(
                "key times decrease at key {} ({} then {})",
                k + 1,
                times[k],
                times[k + 1]
            ),
        ));
    }
    let values = doc.float_source(output)?;
    if values.count() != times.len() {
        return Err(doc.err(
            output,
            format!(
                "has {} values for {} key times",
                values.count(),
                times.len()
            ),
        ));
    }
    if let Some(k) = values.values.iter().position(|v| !v.is_finite()) {
        return Err(doc.err(output, format!("value {k} is not finite")));
    }
    let interp = match get("INTERPOLATION") {
        None => vec![Interp::Linear; times.len()],
        Some(n) => {
            let names = doc.name_source(n)?;
            if names.count() != times.len() {
                return Err(doc.err(
                    n,
                    format!(
                        "has {} interpolations for {} keys",
                        names.count(),
                        times.len()
                    ),
                ));
            }
            names
                .values
                .iter()
                .map(|s| match *s {
                    "LINEAR" | "HERMITE" | "CARDINAL" | "BSPLINE" => Ok(Interp::Linear),
                    "STEP" => Ok(Interp::Step),
                    "BEZIER" => Ok(Interp::Bezier),
                    other => Err(doc.err(n, format!("unknown interpolation '{other}'"))),
                })
                .collect::<Result<_>>()?
        }
    };
    let tangents = if interp.contains(&Interp::Bezier) {
        let read = |semantic: &str| -> Result<Source<f32>> {
            let n = get(semantic)
                .ok_or_else(|| doc.err(sampler, format!("has BEZIER keys but no {semantic}")))?;
            let s = doc.float_source(n)?;
            let w = values.stride;
            if s.count() != times.len() || (s.stride != w && s.stride != 2 * w) {
                return Err(doc.err(
                    n,
                    format!(
                        "has {} tangents of stride {}, expected {} of stride {w} or {}",
                        s.count(),
                        s.stride,
                        times.len(),
                        2 * w
                    ),
                ));
            }
            if s.values.iter().any(|v| !v.is_finite()) {
                return Err(doc.err(n, "has a non-finite tangent"));
            }
            Ok(s)
        };
        Some((read("IN_TANGENT")?, read("OUT_TANGENT")?))
    } else {
        None
    };
    Ok(Sampler {
        times,
        values,
        interp,
        tangents,
    })
}

impl Sampler {
    /// The value at `t` into `out` (`stride` numbers), holding the end keys outside the range.
    fn eval(&self, t: f32, out: &mut [f32]) {
        let (times, w) = (&self.times, self.values.stride);
        let key = |k: usize| &self.values.values[k * w..(k + 1) * w];
        let last = times.len() - 1;
        if t <= times[0] {
            return out.copy_from_slice(key(0));
        }
        if t >= times[last] {
            return out.copy_from_slice(key(last));
        }
        let k = times.partition_point(|&x| x <= t) - 1;
        let (t0, t1) = (times[k], times[k + 1]);
        let u = (t - t0) / (t1 - t0);
        match self.interp[k] {
            Interp::Step => out.copy_from_slice(key(k)),
            Interp::Linear => {
                for (o, (a, b)) in out.iter_mut().zip(key(k).iter().zip(key(k + 1))) {
                    *o = a + (b - a) * u;
                }
            }
            Interp::Bezier => {
                // `tangents` is present whenever a key is BEZIER (checked when read).
                let Some((inn, outt)) = &self.tangents else {
                    return;
                };
                for (c, o) in out.iter_mut().enumerate() {
                    let (v0, v1) = (key(k)[c], key(k + 1)[c]);
                    let control = |s: &Source<f32>, k: usize, third: f32| -> (f32, f32) {
                        if s.stride == 2 * w {
                            (s.values[k * 2 * w + 2 * c], s.values[k * 2 * w + 2 * c + 1])
                        } else {
                            (t0 + (t1 - t0) * third, s.values[k * w + c])
                        }
                    };
                    *o = bezier(
                        t0,
                        v0,
                        control(outt, k, 1.0 / 3.0),
                        control(inn, k + 1, 2.0 / 3.0),
                        t1,
                        v1,
                        t,
                    );
                }
            }
        }
    }

    /// Times at which the node must be evaluated for this sampler's shape to survive TRS keys.
    /// Stops early once `out` holds more than [`MAX_KEYS`] times.
    fn sample_times(&self, all_step: bool, out: &mut Vec<f32>) {
        out.extend_from_slice(&self.times);
        for (k, w) in self.times.windows(2).enumerate() {
            if out.len() > MAX_KEYS {
                return;
            }
            let (t0, t1) = (w[0], w[1]);
            match self.interp[k] {
                Interp::Step if !all_step => {
                    let hold = prev_float(t1);
                    if hold > t0 {
                        out.push(hold);
                    }
                }
                Interp::Bezier => {
                    let n = (((t1 - t0) / BEZIER_STEP).ceil() as usize)
                        .clamp(1, BEZIER_MAX_SUBDIVISIONS);
                    out.extend((1..n).map(|i| t0 + (t1 - t0) * (i as f32 / n as f32)));
                }
                _ => {}
            }
        }
    }
}

/// The cubic Bézier through (t0, v0), control points c0, c1, and (t1, v1), at time `t`: the
/// curve parameter is found by bisection on its (monotone, once controls are clamped) time.
fn bezier(t0: f32, v0: f32, c0: (f32, f32), c1: (f32, f32), t1: f32, v1: f32, t: f32) -> f32 {
    let (t0, t1, t) = (t0 as f64, t1 as f64, t as f64);
    let (x1, x2) = ((c0.0 as f64).clamp(t0, t1), (c1.0 as f64).clamp(t0, t1));
    let cubic = |a: f64, b: f64, c: f64, d: f64, s: f64| {
        let r = 1.0 - s;
        r * r * r * a + 3.0 * r * r * s * b + 3.0 * r * s * s * c + s * s * s * d
    };
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for _ in 0..50 {
        let mid = 0.5 * (lo + hi);
        if cubic(t0, x1, x2, t1, mid) < t {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    cubic(
        v0 as f64,
        c0.1 as f64,
        c1.1 as f64,
        v1 as f64,
        0.5 * (lo + hi),
    ) as f32
}

/// The largest f32 below `t` (finite `t`).
fn prev_float(t: f32) -> f32 {
    if t == 0.0 {
        -f32::from_bits(1)
    } else if t > 0.0 {
        f32::from_bits(t.to_bits() - 1)
    } else {
        f32::from_bits(t.to_bits() + 1)
    }
}

/// What the clips are built from: the document, its scene, the skeleton made of it and the
/// frame conversion.
pub(super) struct Context<'d, 'a> {
    pub(super) doc: &'d Doc<'a, 'a>,
    pub(super) scene: &'d Scene<'a, 'a>,
    pub(super) skeleton: &'d Skeleton,
    pub(super) frame: &'d Frame,
}

/// The clips of the document: one per `<animation_clip>`, or one of every channel named `fallback`.
pub(super) fn build_clips<'a>(
    cx: &Context<'_, 'a>,
    root: Node<'a, 'a>,
    channels: &[Channel<'a>],
    fallback: &str,
) -> Result<Vec<Clip>> {
    let doc = cx.doc;
    let clip_nodes: Vec<Node> = child(root, "library_animation_clips")
        .map(|l| children(l, "animation_clip").collect())
        .unwrap_or_default();
    if clip_nodes.is_empty() {
        if channels.is_empty() {
            return Ok(Vec::new());
        }
        let all: Vec<&Channel> = channels.iter().collect();
        return Ok(vec![build_clip(cx, fallback, &all, None)?]);
    }
    let mut clips = Vec::new();
    for (i, clip) in clip_nodes.into_iter().enumerate() {
        let name = clip
            .attribute("name")
            .or(clip.attribute("id"))
            .map_or_else(|| format!("clip{i}"), str::to_string);
        let time = |a: &str| -> Result<Option<f32>> {
            match clip.attribute(a) {
                None => Ok(None),
                Some(s) => match s.trim().parse::<f32>() {
                    Ok(t) if t.is_finite() => Ok(Some(t)),
                    _ => Err(doc.err(clip, format!("{a}='{s}' is not a finite number"))),
                },
            }
        };
        let start = time("start")?.unwrap_or(0.0);
        let range = match time("end")? {
            Some(end) if end < start => {
                return Err(doc.err(clip, format!("end {end} is before start {start}")))
            }
            Some(end) => Some((start, end)),
            None => None,
        };
        let mut animations = Vec::new();
        for inst in children(clip, "instance_animation") {
            animations.push(doc.resolve_tag(inst, doc.attr(inst, "url")?, "animation")?);
        }
        let chosen: Vec<&Channel> = channels
            .iter()
            .filter(|c| c.xml.ancestors().any(|a| animations.contains(&a)))
            .collect();
        clips.push(build_clip(cx, &name, &chosen, range)?);
    }
    Ok(clips)
}

fn build_clip(
    cx: &Context,
    name: &str,
    channels: &[&Channel],
    range: Option<(f32, f32)>,
) -> Result<Clip> {
    let Context {
        doc,
        scene,
        skeleton,
        frame,
    } = *cx;
    let mut by_node: BTreeMap<usize, Vec<&Channel>> = BTreeMap::new();
    for c in channels {
        by_node.entry(c.node).or_default().push(c);
    }
    let (mut translations, mut rotations, mut scales) = (Vec::new(), Vec::new(), Vec::new());
    for (node, chans) in by_node {
        let all_step = chans
            .iter()
            .all(|c| c.sampler.interp.iter().all(|&i| i == Interp::Step));
        let too_many = |what: String| {
            doc.err(
                chans[0].xml,
                format!("node '{}' {what}", scene.nodes[node].name),
            )
        };
        let mut times = Vec::new();
        for c in &chans {
            c.sampler.sample_times(all_step, &mut times);
            if times.len() > MAX_KEYS {
                return Err(too_many(format!("would get more than {MAX_KEYS} keys")));
            }
        }
        if let Some((start, end)) = range {
            times.retain(|&t| t >= start && t <= end);
            times.extend([start, end]);
        }
        times.sort_by(f32::total_cmp);
        times.dedup();
        if times.len().saturating_mul(chans.len()) > MAX_EVALUATIONS {
            return Err(too_many(format!(
                "has {} channels over {} key times, more than supported",
                chans.len(),
                times.len()
            )));
        }
        let mut ops = scene.nodes[node].ops.clone();
        let (mut t_keys, mut r_keys, mut s_keys) = (Vec::new(), Vec::<Quat>::new(), Vec::new());
        let mut buf = [0.0f32; 16];
        for &t in &times {
            for c in &chans {
                let values = &mut ops[c.op].values;
                match c.component {
                    Some(k) => {
                        c.sampler.eval(t, &mut buf[..1]);
                        values[k] = buf[0];
                    }
                    None => c.sampler.eval(t, values),
                }
            }
            let local = Transform::from_matrix(frame.matrix(local_matrix(&ops)));
            let mut q = local.rotation;
            if r_keys.last().is_some_and(|p| p.dot(q) < 0.0) {
                q = -q;
            }
            t_keys.push(local.translation);
            r_keys.push(q);
            s_keys.push(local.scale);
        }
        let joint = skeleton.joint_of_source(node) as u32;
        let interpolation = if all_step {
            Interpolation::Step
        } else {
            Interpolation::Linear
        };
        let in_file = |e: crate::Error| match e {
            crate::Error::Invalid { problem, .. } => doc.err(
                chans[0].xml,
                format!("node '{}': {problem}", scene.nodes[node].name),
            ),
            other => other,
        };
        translations.push(
            Track::<Vec3>::new(joint, interpolation, times.clone(), t_keys).map_err(in_file)?,
        );
        rotations.push(
            Track::<Quat>::new(joint, interpolation, times.clone(), r_keys).map_err(in_file)?,
        );
        scales.push(Track::<Vec3>::new(joint, interpolation, times, s_keys).map_err(in_file)?);
    }
    Clip::new(name, skeleton.len(), translations, rotations, scales)
        .map_err(|e| e.in_file(doc.file))
}
