//! BVH import: HIERARCHY into a [`Skeleton`], MOTION into one [`Clip`] and a [`BvhLayout`].

use std::collections::HashMap;
use std::path::Path;

use glam::{DQuat, Vec3};

use super::euler::axis_rotation;
use super::{BvhLayout, Channel};
use crate::anim::{Clip, Interpolation, Track};
use crate::error::{Error, Result};
use crate::io::Asset;
use crate::math::Transform;
use crate::skeleton::{JointDef, Skeleton};

/// Reads a BVH file; offsets and positions are multiplied by `scale` (BVH has no unit).
pub fn load(path: &Path, scale: f32) -> Result<Asset> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    parse(&text, &path.display().to_string(), scale)
}

/// Parses BVH text. `name` is the file name used in errors; its stem names the clip.
pub fn parse(text: &str, name: &str, scale: f32) -> Result<Asset> {
    if !(scale.is_finite() && scale > 0.0) {
        return Err(Error::invalid(
            "BVH scale",
            format!("{scale} is not a positive number"),
        ));
    }
    let mut lexer = Lexer::new(text, name);
    let mut joints = read_hierarchy(&mut lexer)?;
    name_end_sites(&mut joints);
    let frames = read_motion(lexer, &joints)?;
    build(name, joints, frames, scale).map_err(|e| e.in_file(name))
}

/// A joint as the HIERARCHY section gives it.
struct RawJoint {
    name: String,
    parent: Option<usize>,
    offset: Option<Vec3>,
    channels: Vec<Channel>,
    end_site: bool,
    /// Line of its ROOT / JOINT / End Site keyword.
    line: usize,
}

/// The MOTION section: timing and `frame_count * channel_count` values, frame-major.
struct Frames {
    frame_time: f32,
    frame_count: usize,
    values: Vec<f32>,
}

/// Whitespace-separated tokens with their line numbers; `{` and `}` are tokens on their own.
struct Lexer<'a> {
    file: &'a str,
    lines: std::iter::Enumerate<std::str::Lines<'a>>,
    /// Number (1-based) of the line `pending` came from.
    line: usize,
    pending: std::collections::VecDeque<&'a str>,
}

impl<'a> Lexer<'a> {
    fn new(text: &'a str, file: &'a str) -> Self {
        Lexer {
            file,
            lines: text.lines().enumerate(),
            line: 0,
            pending: Default::default(),
        }
    }

    fn error(&self, line: usize, problem: impl Into<String>) -> Error {
        Error::format(self.file, format!("line {line}"), problem)
    }

    /// Loads the next line with tokens; `false` at the end of the text.
    fn fill(&mut self) -> bool {
        while self.pending.is_empty() {
            let Some((i, line)) = self.lines.next() else {
                return false;
            };
            self.line = i + 1;
            for word in line.split_ascii_whitespace() {
                let mut rest = word;
                while let Some(b) = rest.find(['{', '}']) {
                    if b > 0 {
                        self.pending.push_back(&rest[..b]);
                    }
                    self.pending.push_back(&rest[b..b + 1]);
                    rest = &rest[b + 1..];
                }
                if !rest.is_empty() {
                    self.pending.push_back(rest);
                }
            }
        }
        true
    }

    fn next(&mut self) -> Option<(usize, &'a str)> {
        if !self.fill() {
            return None;
        }
        self.pending.pop_front().map(|t| (self.line, t))
    }

    /// The next token, or an error saying what was expected instead of the end of the file.
    fn expect(&mut self, what: &str) -> Result<(usize, &'a str)> {
        let last = self.line;
        self.next()
            .ok_or_else(|| self.error(last, format!("file ends where {what} was expected")))
    }

    /// The tokens left on the current line before a `{` (a joint name may contain spaces).
    fn rest_of_line(&mut self) -> Vec<&'a str> {
        let n = self
            .pending
            .iter()
            .position(|&t| t == "{")
            .unwrap_or(self.pending.len());
        self.pending.drain(..n).collect()
    }

    fn number(&mut self, what: &str) -> Result<(usize, f32)> {
        let (line, token) = self.expect(what)?;
        parse_number(token)
            .map(|v| (line, v))
            .ok_or_else(|| self.error(line, format!("{what}: '{token}' is not a number")))
    }

    /// Remaining lines after the current one, with their numbers.
    fn remaining_lines(self) -> impl Iterator<Item = (usize, &'a str)> {
        self.lines.map(|(i, l)| (i + 1, l))
    }
}

/// A finite decimal number (`nan` and `inf`, which Rust would accept, are not BVH).
fn parse_number(token: &str) -> Option<f32> {
    token.parse::<f32>().ok().filter(|v| v.is_finite())
}

fn read_hierarchy(lx: &mut Lexer) -> Result<Vec<RawJoint>> {
    match lx.next() {
        Some((_, "HIERARCHY")) => {}
        Some((line, t)) => return Err(lx.error(line, format!("expected HIERARCHY, found '{t}'"))),
        None => return Err(lx.error(1, "empty file (expected HIERARCHY)")),
    }
    let mut joints: Vec<RawJoint> = Vec::new();
    let mut open: Vec<usize> = Vec::new();
    let mut names: HashMap<String, usize> = HashMap::new();
    loop {
        let Some((line, token)) = lx.next() else {
            return Err(match open.last() {
                Some(&j) => lx.error(
                    joints[j].line,
                    format!("joint '{}' is never closed with '}}'", joints[j].name),
                ),
                None if joints.is_empty() => lx.error(lx.line, "file ends before any ROOT"),
                None => lx.error(lx.line, "file ends without a MOTION section"),
            });
        };
        match token {
            "ROOT" | "JOINT" | "End" => {
                let (parent, end_site) = match (token, open.last()) {
                    ("ROOT", None) => (None, false),
                    ("ROOT", Some(&p)) => {
                        return Err(lx.error(
                            line,
                            format!("ROOT inside joint '{}' (missing '}}'?)", joints[p].name),
                        ))
                    }
                    (_, None) => return Err(lx.error(line, format!("{token} outside any ROOT"))),
                    ("End", Some(&p)) => (Some(p), true),
                    (_, Some(&p)) => (Some(p), false),
                };
                let words = lx.rest_of_line();
                let name = if end_site {
                    if words.len() != 1 || !words[0].eq_ignore_ascii_case("site") {
                        return Err(lx.error(line, "expected 'End Site'"));
                    }
                    String::new()
                } else {
                    let name = words.join(" ");
                    if name.is_empty() {
                        return Err(lx.error(line, format!("{token} without a name")));
                    }
                    if let Some(first) = names.insert(name.clone(), line) {
                        return Err(lx.error(
                            line,
                            format!("duplicate joint name '{name}' (also on line {first})"),
                        ));
                    }
                    name
                };
                match lx.expect("'{'")? {
                    (_, "{") => {}
                    (l, t) => {
                        return Err(lx.error(l, format!("expected '{{' after {token}, found '{t}'")))
                    }
                }
                open.push(joints.len());
                joints.push(RawJoint {
                    name,
                    parent,
                    offset: None,
                    channels: Vec::new(),
                    end_site,
                    line,
                });
            }
            "OFFSET" | "CHANNELS" => {
                let Some(&j) = open.last() else {
                    return Err(lx.error(line, format!("{token} outside any joint")));
                };
                if token == "OFFSET" {
                    if joints[j].offset.is_some() {
                        return Err(lx.error(
                            line,
                            format!("second OFFSET for joint '{}'", joints[j].name),
                        ));
                    }
                    let mut v = [0.0; 3];
                    for x in &mut v {
                        *x = lx.number("OFFSET value")?.1;
                    }
                    joints[j].offset = Some(Vec3::from(v));
                } else {
                    if joints[j].end_site {
                        return Err(lx.error(line, "an End Site has no CHANNELS"));
                    }
                    if !joints[j].channels.is_empty() {
                        return Err(lx.error(
                            line,
                            format!("second CHANNELS for joint '{}'", joints[j].name),
                        ));
                    }
                    let (l, t) = lx.expect("channel count")?;
                    let count: usize = t.parse().map_err(|_| {
                        lx.error(l, format!("channel count '{t}' is not a whole number"))
                    })?;
                    for _ in 0..count {
                        let (l, t) = lx.expect("a channel name")?;
                        let c = Channel::from_name(t).ok_or_else(|| {
                            lx.error(
                                l,
                                format!(
                                    "unknown channel '{t}' (CHANNELS {count} lists too few names?)"
                                ),
                            )
                        })?;
                        joints[j].channels.push(c);
                    }
                }
            }
            "}" => {
                let Some(j) = open.pop() else {
                    return Err(lx.error(line, "'}' without a matching '{'"));
                };
                if joints[j].offset.is_none() {
                    let what = match joints[j].parent {
                        Some(p) if joints[j].end_site => {
                            format!("End Site of joint '{}'", joints[p].name)
                        }
                        _ => format!("joint '{}'", joints[j].name),
                    };
                    return Err(lx.error(joints[j].line, format!("{what} has no OFFSET")));
                }
            }
            "MOTION" => {
                if let Some(&j) = open.last() {
                    return Err(lx.error(
                        line,
                        format!(
                            "MOTION before joint '{}' is closed with '}}'",
                            joints[j].name
                        ),
                    ));
                }
                if joints.is_empty() {
                    return Err(lx.error(line, "MOTION before any ROOT"));
                }
                return Ok(joints);
            }
            "{" => return Err(lx.error(line, "'{' without ROOT, JOINT or End Site before it")),
            other => return Err(lx.error(line, format!("unexpected '{other}' in HIERARCHY"))),
        }
    }
}

/// Names End Sites `<parent>_End`, adding a number where that is taken.
fn name_end_sites(joints: &mut [RawJoint]) {
    let mut taken: std::collections::HashSet<String> = joints
        .iter()
        .filter(|j| !j.end_site)
        .map(|j| j.name.clone())
        .collect();
    for i in 0..joints.len() {
        if !joints[i].end_site {
            continue;
        }
        // End Sites always have a parent (checked by the reader).
        let base = format!("{}_End", joints[joints[i].parent.unwrap_or(i)].name);
        let mut name = base.clone();
        let mut k = 2;
        while taken.contains(&name) {
            name = format!("{base}{k}");
            k += 1;
        }
        taken.insert(name.clone());
        joints[i].name = name;
    }
}

fn read_motion(mut lx: Lexer, joints: &[RawJoint]) -> Result<Frames> {
    let (line, t) = lx.expect("'Frames:'")?;
    let t = if t == "Frames" {
        lx.expect("':'")
            .map(|(_, c)| if c == ":" { "Frames:" } else { c })?
    } else {
        t
    };
    if t != "Frames:" {
        return Err(lx.error(
            line,
            format!("expected 'Frames:' after MOTION, found '{t}'"),
        ));
    }
    let (frames_line, t) = lx.expect("frame count")?;
    let declared: usize = t.parse().map_err(|_| {
        lx.error(
            frames_line,
            format!("frame count '{t}' is not a whole number"),
        )
    })?;
    let (line, t) = lx.expect("'Frame Time:'")?;
    let (_, t2) = lx.expect("'Frame Time:'")?;
    if t != "Frame" || t2 != "Time:" {
        return Err(lx.error(line, format!("expected 'Frame Time:', found '{t} {t2}'")));
    }
    let (time_line, frame_time) = lx.number("frame time")?;
    if frame_time <= 0.0 {
        return Err(lx.error(
            time_line,
            format!("frame time {frame_time} is not positive"),
        ));
    }
    if let Some(&extra) = lx.pending.front() {
        return Err(lx.error(
            time_line,
            format!("unexpected '{extra}' after the frame time"),
        ));
    }
    let file = lx.file;
    let width: usize = joints.iter().map(|j| j.channels.len()).sum();
    let mut values = Vec::with_capacity(width.saturating_mul(declared.min(1 << 16)));
    let mut frame_count = 0;
    let err = |line: usize, problem: String| Error::format(file, format!("line {line}"), problem);
    for (line, text) in lx.remaining_lines() {
        let start = values.len();
        for (k, token) in text.split_ascii_whitespace().enumerate() {
            let v = parse_number(token)
                .ok_or_else(|| err(line, format!("value {} '{token}' is not a number", k + 1)))?;
            values.push(v);
        }
        let got = values.len() - start;
        // Blank lines are frames only when frames have no values at all.
        if got == 0 && width > 0 || width == 0 && frame_count == declared && got == 0 {
            continue;
        }
        if frame_count == declared {
            return Err(err(
                line,
                format!("more frame lines than 'Frames: {declared}' (line {frames_line})"),
            ));
        }
        if got != width {
            return Err(err(
                line,
                format!("frame {frame_count} has {got} values, but the joints' CHANNELS add up to {width}"),
            ));
        }
        frame_count += 1;
    }
    if frame_count != declared {
        return Err(err(
            frames_line,
            format!("'Frames: {declared}' but the file has {frame_count} frame lines"),
        ));
    }
    Ok(Frames {
        frame_time,
        frame_count,
        values,
    })
}

fn build(name: &str, joints: Vec<RawJoint>, frames: Frames, scale: f32) -> Result<Asset> {
    let layout = BvhLayout {
        frame_time: frames.frame_time,
        frame_count: frames.frame_count,
        channels: joints.iter().map(|j| j.channels.clone()).collect(),
        end_sites: joints.iter().map(|j| j.end_site).collect(),
    };
    let offsets: Vec<Vec3> = joints
        .iter()
        .map(|j| j.offset.unwrap_or(Vec3::ZERO) * scale)
        .collect();
    let defs = joints
        .into_iter()
        .zip(&offsets)
        .map(|(j, &o)| JointDef {
            name: j.name,
            parent: j.parent,
            rest: Transform::from_translation(o),
        })
        .collect();
    let skeleton = Skeleton::new(defs)?;
    let times: Vec<f32> = (0..frames.frame_count)
        .map(|f| layout.time_of_frame(f))
        .collect();
    let width = layout.channel_count();
    let rows = || frames.values.chunks_exact(width.max(1));
    let (mut translations, mut rotations) = (Vec::new(), Vec::new());
    let mut column = 0;
    for (j, channels) in layout.channels.iter().enumerate() {
        let has_position = channels.iter().any(|c| !c.is_rotation());
        if has_position && frames.frame_count > 0 {
            let values = rows()
                .map(|row| {
                    let mut t = offsets[j];
                    for (c, &v) in channels.iter().zip(&row[column..]) {
                        if !c.is_rotation() {
                            t[c.axis()] = v * scale;
                        }
                    }
                    t
                })
                .collect();
            translations.push(Track::new(
                j as u32,
                Interpolation::Linear,
                times.clone(),
                values,
            )?);
        }
        if channels.iter().any(|c| c.is_rotation()) && frames.frame_count > 0 {
            let values = rows()
                .map(|row| {
                    let mut q = DQuat::IDENTITY;
                    for (c, &v) in channels.iter().zip(&row[column..]) {
                        if c.is_rotation() {
                            q *= axis_rotation(c.axis(), v as f64);
                        }
                    }
                    q.normalize().as_quat()
                })
                .collect();
            rotations.push(Track::new(
                j as u32,
                Interpolation::Linear,
                times.clone(),
                values,
            )?);
        }
        column += channels.len();
    }
    let stem = Path::new(name)
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or(name);
    let clip = Clip::new(stem, skeleton.len(), translations, rotations, Vec::new())?;
    Ok(Asset {
        source: name.to_string(),
        skeleton,
        skins: Vec::new(),
        meshes: Vec::new(),
        clips: vec![clip],
        bvh: Some(layout),
        extras: None,
    })
}
