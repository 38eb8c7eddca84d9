//! `rigkit fk FILE`: world positions of every joint at one time of a clip, as JSON.

use std::path::PathBuf;

use glam::Affine3A;
use rigkit::pose::local_to_model;

use super::CmdResult;

#[derive(clap::Args)]
pub struct Args {
    /// A .gltf, .glb, .bvh, .dae or .fbx file.
    file: PathBuf,
    /// Clip name or index (default: the first clip when a time or frame is given).
    #[arg(long)]
    clip: Option<String>,
    /// Time in seconds on the clip's own key axis (clamped to its range).
    #[arg(long, conflicts_with = "frame", allow_negative_numbers = true)]
    time: Option<f32>,
    /// Frame number (BVH files only).
    #[arg(long)]
    frame: Option<usize>,
    /// Factor for BVH offsets and positions (default 1: the file's own units).
    #[arg(long)]
    scale: Option<f32>,
    /// Output JSON file (`-` for standard output): {"joints": {NAME: [x, y, z], ...}}.
    #[arg(long)]
    out: PathBuf,
}

pub fn run(args: Args) -> CmdResult {
    if args.out.as_os_str() != "-" {
        super::check_extension(&args.out, &["json"])?;
    }
    let asset = super::load(&args.file, args.scale)?;
    let skeleton = &asset.skeleton;
    let file = args.file.display();
    let clip = match (&args.clip, args.time.is_some() || args.frame.is_some()) {
        (Some(c), _) => Some(super::find_clip(&asset, c)?),
        (None, true) => Some(
            asset
                .clips
                .first()
                .ok_or_else(|| format!("{file}: has no clip to sample"))?,
        ),
        (None, false) => None,
    };
    let mut pose = skeleton.rest_pose().to_vec();
    if let Some(clip) = clip {
        let time = match (args.frame, &asset.bvh) {
            (Some(f), Some(layout)) if f < layout.frame_count => {
                clip.start() + layout.time_of_frame(f)
            }
            (Some(f), Some(layout)) => {
                return Err(format!(
                    "{file}: frame {f}: the file has {} frames",
                    layout.frame_count
                )
                .into())
            }
            (Some(_), None) => {
                return Err(format!("{file}: --frame needs a BVH file (use --time)").into())
            }
            (None, _) => args.time.unwrap_or(clip.start()),
        };
        if !time.is_finite() {
            return Err(format!("--time {time} is not a number of seconds").into());
        }
        pose = clip.sample_pose(skeleton.rest_pose(), time)?;
    }
    let mut model = vec![Affine3A::IDENTITY; skeleton.len()];
    local_to_model(skeleton, &pose, &mut model)?;

    // Written by hand to keep the skeleton's joint order (a JSON map would sort the names).
    let mut json = String::from("{\"joints\": {");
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
    if args.out.as_os_str() == "-" {
        print!("{json}");
    } else {
        super::write_atomic(&args.out, |path| {
            std::fs::write(path, json).map_err(|e| rigkit::Error::io(path, e))?;
            Ok(())
        })?;
    }
    Ok(())
}
