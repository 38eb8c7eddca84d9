//! `rigkit fk FILE`: world positions of every joint at one time of a clip (or at each frame of a
//! range), as JSON.

use std::path::PathBuf;

use glam::Affine3A;
use rigkit::pose::local_to_model;

use super::clip_time::{self, ClipTime, FrameRange};
use super::CmdResult;

#[derive(clap::Args)]
pub struct Args {
    #[arg(help = super::MODEL_FILE_HELP)]
    file: PathBuf,
    /// Clip name or index (default: the first clip when a time or frame is given).
    #[arg(long)]
    clip: Option<String>,
    #[arg(long, conflicts_with_all = ["frame", "frames"], allow_negative_numbers = true,
          help = clip_time::TIME_HELP)]
    time: Option<f32>,
    /// Frame number of the BVH file (BVH files only; frame 0 is the first).
    #[arg(long, conflicts_with = "frames")]
    frame: Option<usize>,
    /// Frames A..B, both included, frame i at i / --fps seconds from the clip's start (a BVH's
    /// own frame time for .bvh files): one JSON per frame, named after --out with the frame
    /// number before the extension (--out joints.json --frames 3..5 writes joints_0003.json,
    /// joints_0004.json, joints_0005.json).
    #[arg(long, value_parser = clip_time::parse_frames, value_name = "A..B")]
    frames: Option<FrameRange>,
    /// Frames per second of --frames for files without their own frame time (glTF, Collada, FBX).
    #[arg(long, default_value_t = 30.0)]
    fps: f32,
    #[arg(long = "loop", help = clip_time::LOOP_HELP)]
    looped: bool,
    /// Factor for BVH offsets and positions (default 1: the file's own units).
    #[arg(long)]
    scale: Option<f32>,
    /// Output JSON file (`-` for standard output):
    /// {"clip": NAME, "time": SECONDS, "joints": {NAME: [x, y, z], ...}}; "time" is the time
    /// sampled, from the clip's start (null with "clip" null for the rest pose).
    #[arg(long)]
    out: PathBuf,
}

pub fn run(args: Args) -> CmdResult {
    let stdout = args.out.as_os_str() == "-";
    if !stdout {
        super::check_extension(&args.out, &["json"])?;
    } else if args.frames.is_some() {
        return Err(rigkit::Error::invalid(
            "--out -",
            "--frames writes one file per frame: give a file name",
        )
        .into());
    }
    if !(args.fps.is_finite() && args.fps > 0.0) {
        return Err(rigkit::Error::invalid(
            format!("--fps {}", args.fps),
            "must be a positive number",
        )
        .into());
    }
    let asset = super::load(&args.file, args.scale)?;
    let skeleton = &asset.skeleton;
    let file = args.file.display().to_string();
    let wants_clip = args.time.is_some() || args.frame.is_some() || args.frames.is_some();
    let clip = match (&args.clip, wants_clip) {
        (Some(c), _) => Some(super::find_clip(&asset, c)?),
        (None, true) => Some(asset.clips.first().ok_or_else(|| {
            rigkit::Error::format(&file, "clips", "the file has no clip to sample")
        })?),
        (None, false) => None,
    };
    let Some(clip) = clip else {
        let json = joints_json(&asset, None, None, skeleton.rest_pose())?;
        return write(&args.out, json);
    };
    let frame_time = asset.bvh.as_ref().map_or(1.0 / args.fps, |l| l.frame_time);
    let times: Vec<(Option<usize>, ClipTime)> = if let Some(range) = args.frames {
        clip_time::frame_times(&asset.source, clip, range, frame_time, args.looped)?
            .into_iter()
            .map(|(f, t)| (Some(f), t))
            .collect()
    } else {
        let time = match (args.frame, &asset.bvh) {
            (Some(f), Some(layout)) if f < layout.frame_count => layout.time_of_frame(f),
            (Some(f), Some(layout)) => {
                return Err(rigkit::Error::format(
                    &file,
                    format!("frame {f}"),
                    format!(
                        "the file has {} frames (0..{})",
                        layout.frame_count,
                        layout.frame_count.saturating_sub(1)
                    ),
                )
                .into())
            }
            (Some(_), None) => {
                return Err(rigkit::Error::invalid(
                    "--frame",
                    format!("needs a BVH file ({file} is not one): use --time or --frames"),
                )
                .into())
            }
            (None, _) => args.time.unwrap_or(0.0),
        };
        vec![(
            None,
            clip_time::resolve(&asset.source, clip, time, args.looped)?,
        )]
    };
    // Every file is written to a temporary name first: a failure leaves none of them.
    let mut staged = super::staged::Staged::default();
    for (frame, t) in &times {
        let pose = clip.sample_pose(skeleton.rest_pose(), t.key)?;
        let json = joints_json(&asset, Some(&clip.name), Some(t.relative), &pose)?;
        match frame {
            Some(f) => {
                let out = clip_time::numbered_path(&args.out, *f);
                staged.write(&out, |path| {
                    std::fs::write(path, json).map_err(|e| rigkit::Error::io(path, e))?;
                    Ok(())
                })?;
            }
            None => write(&args.out, json)?,
        }
    }
    staged.commit()?;
    if let Some(r) = args.frames {
        eprintln!(
            "wrote {} files: {} .. {}",
            r.last - r.first + 1,
            clip_time::numbered_path(&args.out, r.first).display(),
            clip_time::numbered_path(&args.out, r.last).display()
        );
    }
    Ok(())
}

/// The JSON document, written by hand to keep the skeleton's joint order (a JSON map would sort
/// the names).
fn joints_json(
    asset: &rigkit::io::Asset,
    clip: Option<&str>,
    time: Option<f32>,
    pose: &[rigkit::Transform],
) -> Result<String, Box<dyn std::error::Error>> {
    let skeleton = &asset.skeleton;
    let mut model = vec![Affine3A::IDENTITY; skeleton.len()];
    local_to_model(skeleton, pose, &mut model)?;
    let mut json = format!(
        "{{\"clip\": {}, \"time\": {}, \"joints\": {{",
        serde_json::to_string(&clip)?,
        serde_json::to_string(&time)?
    );
    for (i, (name, m)) in skeleton.names().iter().zip(&model).enumerate() {
        let p = m.translation;
        let sep = if i == 0 { "\n" } else { ",\n" };
        json += &format!(
            "{sep}  {}: [{}, {}, {}]",
            serde_json::to_string(name)?,
            p.x,
            p.y,
            p.z
        );
    }
    json += "\n}}\n";
    Ok(json)
}

fn write(out: &std::path::Path, json: String) -> CmdResult {
    if out.as_os_str() == "-" {
        print!("{json}");
        return Ok(());
    }
    super::write_atomic(out, |path| {
        std::fs::write(path, json).map_err(|e| rigkit::Error::io(path, e))?;
        Ok(())
    })
}
