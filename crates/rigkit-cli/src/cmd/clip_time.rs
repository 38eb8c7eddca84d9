//! `--time`, `--loop` and `--frames` as every sampling subcommand (fk, skin, ik, pose) reads
//! them: times count from the clip's start (a clip whose first key is at 1.5 s has `--time 0`
//! there), a time outside the clip is refused unless `--loop` wraps it, and what is recorded in
//! an output is the time actually sampled.

use std::path::{Path, PathBuf};

use rigkit::anim::Clip;
use rigkit::Error;

/// Help text of `--time`, shared by the subcommands.
pub const TIME_HELP: &str = "Seconds from the clip's start (0 = its first key, whatever time \
     the file gives that key); outside 0..duration it is refused, unless --loop";

/// Help text of `--loop`.
pub const LOOP_HELP: &str = "Wrap --time (and --frames) around the clip's duration instead of \
     refusing times past its end or before its start";

/// Slack for a time that lands on the clip's end up to float rounding (e.g. a BVH's last frame).
const END_SLACK: f32 = 1e-5;

/// A time of a clip, as asked and as sampled.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClipTime {
    /// Seconds from the clip's start, after wrapping: what outputs record as `time`.
    pub relative: f32,
    /// The same instant on the clip's own key axis: what is passed to `Clip::sample`.
    pub key: f32,
}

/// The instant `time` seconds after the clip's start; refused (naming the clip's range) when it
/// is not within the clip, unless `looped`, which wraps it.
pub fn resolve(source: &str, clip: &Clip, time: f32, looped: bool) -> Result<ClipTime, Error> {
    let duration = clip.duration();
    if !time.is_finite() {
        return Err(Error::format(
            source,
            format!("--time {time}"),
            "is not a number of seconds",
        ));
    }
    let relative = if looped && duration > 0.0 {
        let t = time.rem_euclid(duration);
        // rem_euclid can round up to `duration` itself for tiny negative times.
        if t >= duration {
            0.0
        } else {
            t
        }
    } else if (0.0..=duration + END_SLACK).contains(&time) {
        time.min(duration)
    } else {
        return Err(Error::format(
            source,
            format!("--time {time}"),
            format!(
                "clip '{}' runs from 0 to {} s (its keys are at {} s to {} s in the file); \
                 --time counts from the clip's start{}",
                clip.name,
                duration,
                clip.start(),
                clip.end(),
                if duration > 0.0 { "; --loop wraps" } else { "" }
            ),
        ));
    };
    Ok(ClipTime {
        relative,
        key: clip.start() + relative,
    })
}

/// Frames `first..=last` of `--frames A..B`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FrameRange {
    pub first: usize,
    pub last: usize,
}

/// Parses `A..B` (both included; `A..=B` is accepted too) for clap.
pub fn parse_frames(s: &str) -> Result<FrameRange, String> {
    let (a, b) = s
        .split_once("..")
        .ok_or_else(|| format!("'{s}': expected A..B, e.g. 0..10 (both frames included)"))?;
    let b = b.strip_prefix('=').unwrap_or(b);
    let first: usize = a
        .trim()
        .parse()
        .map_err(|e| format!("'{s}': first frame '{a}': {e}"))?;
    let last: usize = b
        .trim()
        .parse()
        .map_err(|e| format!("'{s}': last frame '{b}': {e}"))?;
    if last < first {
        return Err(format!(
            "'{s}': last frame {last} is before first frame {first}"
        ));
    }
    Ok(FrameRange { first, last })
}

/// The instant of each frame of `range`, frame `i` at `i * frame_time` from the clip's start;
/// frames past the clip's end are refused unless `looped`.
pub fn frame_times(
    source: &str,
    clip: &Clip,
    range: FrameRange,
    frame_time: f32,
    looped: bool,
) -> Result<Vec<(usize, ClipTime)>, Error> {
    let count = frame_count(clip, frame_time);
    if !looped && range.last >= count {
        let fps = format!("{:.3}", 1.0 / frame_time as f64);
        let fps = fps.trim_end_matches('0').trim_end_matches('.');
        return Err(Error::format(
            source,
            format!("--frames {}..{}", range.first, range.last),
            format!(
                "clip '{}' has frames 0..{} ({} s at {fps} frames per second); --loop wraps",
                clip.name,
                count.saturating_sub(1),
                clip.duration(),
            ),
        ));
    }
    (range.first..=range.last)
        .map(|f| {
            let t = (f as f64 * frame_time as f64) as f32;
            resolve(source, clip, t, looped).map(|ct| (f, ct))
        })
        .collect()
}

/// Number of frames `0, frame_time, 2 frame_time, ...` that lie within the clip.
pub fn frame_count(clip: &Clip, frame_time: f32) -> usize {
    (clip.duration() / frame_time + 1e-3).floor() as usize + 1
}

/// `out` with the frame number before its extension: `pose.json`, frame 7 → `pose_0007.json`.
pub fn numbered_path(out: &Path, frame: usize) -> PathBuf {
    let stem = out
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let name = match out.extension() {
        Some(e) => format!("{stem}_{frame:04}.{}", e.to_string_lossy()),
        None => format!("{stem}_{frame:04}"),
    };
    out.with_file_name(name)
}

/// A clip's name and the time sampled of it.
pub type Sampled = (String, ClipTime);

/// The pose to start from (ik, pose): `--clip` at `--time` (default 0, the clip's start), or the
/// rest pose; `--time` without `--clip` is refused. Also returns the clip's name and the time
/// sampled, for the output to record.
pub fn start_pose(
    asset: &rigkit::io::Asset,
    clip: Option<&str>,
    time: Option<f32>,
    looped: bool,
) -> Result<(Vec<rigkit::Transform>, Option<Sampled>), Error> {
    let rest = asset.skeleton.rest_pose();
    match (clip, time) {
        (Some(name), time) => {
            let clip = super::find_clip(asset, name)?;
            let t = resolve(&asset.source, clip, time.unwrap_or(0.0), looped)?;
            Ok((clip.sample_pose(rest, t.key)?, Some((clip.name.clone(), t))))
        }
        (None, Some(time)) => Err(Error::format(
            &asset.source,
            format!("--time {time}"),
            "needs --clip NAME (without --clip the rest pose is used)",
        )),
        (None, None) => Ok((rest.to_vec(), None)),
    }
}
