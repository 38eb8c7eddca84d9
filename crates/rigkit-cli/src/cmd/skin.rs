//! `rigkit skin MODEL --out FILE`: deformed vertices of every skinned primitive at one time of a
//! clip (or at each frame of a range, or in the rest pose), as JSON or OBJ.

use std::io::Write;
use std::path::PathBuf;

use rigkit::anim::SamplingCache;
use rigkit::io::obj::ObjMesh;
use rigkit::io::{Asset, SkinnedOutput};
use rigkit::skin::Method;
use rigkit::Error;

use super::clip_time::{self, ClipTime, FrameRange};
use super::CmdResult;

#[derive(clap::Args)]
pub struct Args {
    #[arg(help = super::MODEL_FILE_HELP)]
    model: PathBuf,
    /// Clip name or index; without it, the rest pose (and `"time": null`).
    #[arg(long)]
    clip: Option<String>,
    /// Seconds from the clip's start (default 0, its first key, whatever time the file gives
    /// that key); needs --clip; outside 0..duration it is refused, unless --loop. The JSON's
    /// "time" is the time sampled.
    #[arg(long, conflicts_with = "frames", allow_negative_numbers = true)]
    time: Option<f32>,
    /// Frames A..B of --clip, both included, frame i at i / --fps seconds from the clip's start
    /// (a BVH's own frame time for .bvh files): one file per frame, named after --out with the
    /// frame number before the extension (--out walk.obj --frames 0..2 writes walk_0000.obj,
    /// walk_0001.obj, walk_0002.obj: an OBJ sequence).
    #[arg(long, value_parser = clip_time::parse_frames, value_name = "A..B")]
    frames: Option<FrameRange>,
    /// Frames per second of --frames for files without their own frame time (glTF, Collada, FBX).
    #[arg(long, default_value_t = 30.0)]
    fps: f32,
    #[arg(long = "loop", help = clip_time::LOOP_HELP)]
    looped: bool,
    /// lbs, dqs, cor (centre of rotation) or rigid.
    #[arg(long, default_value = "lbs")]
    method: Method,
    /// Output file: .json or .obj.
    #[arg(long)]
    out: PathBuf,
}

pub fn run(args: Args) -> CmdResult {
    super::check_extension(&args.out, &["json", "obj"])?;
    let json = args
        .out
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("json"));
    let asset = super::load(&args.model, None)?;
    if !asset.meshes.iter().any(|m| m.skin.is_some()) {
        return Err(Error::format(
            &asset.source,
            "meshes",
            "the file has no skinned mesh (nothing to skin; `rigkit fk` gives joint positions)",
        )
        .into());
    }
    if !(args.fps.is_finite() && args.fps > 0.0) {
        return Err(
            Error::invalid(format!("--fps {}", args.fps), "must be a positive number").into(),
        );
    }
    // (frame number, clip name, time) of each output; one output without --frames.
    let samples: Vec<(Option<usize>, Option<&rigkit::anim::Clip>, Option<ClipTime>)> =
        match (&args.clip, args.time, args.frames) {
            (Some(name), time, frames) => {
                let clip = super::find_clip(&asset, name)?;
                match frames {
                    Some(range) => {
                        let frame_time =
                            asset.bvh.as_ref().map_or(1.0 / args.fps, |l| l.frame_time);
                        clip_time::frame_times(&asset.source, clip, range, frame_time, args.looped)?
                            .into_iter()
                            .map(|(f, t)| (Some(f), Some(clip), Some(t)))
                            .collect()
                    }
                    None => vec![(
                        None,
                        Some(clip),
                        Some(clip_time::resolve(
                            &asset.source,
                            clip,
                            time.unwrap_or(0.0),
                            args.looped,
                        )?),
                    )],
                }
            }
            (None, Some(time), _) => {
                return Err(Error::format(
                    &asset.source,
                    format!("--time {time}"),
                    "needs --clip NAME (without --clip the rest pose is written)",
                )
                .into())
            }
            (None, None, Some(_)) => {
                return Err(Error::format(&asset.source, "--frames", "needs --clip NAME").into())
            }
            (None, None, None) => vec![(None, None, None)],
        };
    // Every file is written to a temporary name first: a failure leaves none of them.
    let mut staged = super::staged::Staged::default();
    let mut cache: Option<SamplingCache> = None;
    let mut written = Vec::with_capacity(samples.len());
    for (frame, clip, time) in samples {
        let mut pose = asset.skeleton.rest_pose().to_vec();
        if let (Some(clip), Some(t)) = (clip, time) {
            let cache = cache.get_or_insert_with(|| SamplingCache::new(clip));
            clip.sample(t.key, cache, &mut pose)?;
        }
        let skinned = if args.method == Method::Cor {
            rigkit::skin::cor::skin_asset(&asset, &pose)?
        } else {
            asset.skin_meshes(&pose, args.method)?
        };
        let out = match frame {
            Some(f) => clip_time::numbered_path(&args.out, f),
            None => args.out.clone(),
        };
        let clip_name = clip.map(|c| c.name.clone());
        staged.write(&out, |path| {
            let file = std::fs::File::create(path).map_err(|e| Error::io(path, e))?;
            let mut w = std::io::BufWriter::new(file);
            if json {
                write_json(
                    &mut w,
                    &asset,
                    &skinned,
                    clip_name,
                    time.map(|t| t.relative),
                    args.method,
                )?;
            } else {
                write_obj(&mut w, &asset, &skinned)?;
            }
            w.flush().map_err(|e| Error::io(path, e))?;
            Ok(())
        })?;
        written.push(out);
    }
    staged.commit()?;
    if written.len() > 1 {
        eprintln!(
            "wrote {} files: {} .. {}",
            written.len(),
            written[0].display(),
            written[written.len() - 1].display()
        );
    }
    Ok(())
}

/// The JSON document, fields in the order they are written.
#[derive(serde::Serialize)]
struct JsonDoc<'a> {
    clip: Option<String>,
    time: Option<f32>,
    method: &'static str,
    meshes: Vec<JsonMesh<'a>>,
}

#[derive(serde::Serialize)]
struct JsonMesh<'a> {
    node: &'a str,
    mesh: usize,
    primitive: usize,
    positions: Vec<[f32; 3]>,
    normals: Vec<[f32; 3]>,
}

fn write_json(
    w: &mut impl Write,
    asset: &Asset,
    skinned: &[SkinnedOutput],
    clip: Option<String>,
    time: Option<f32>,
    method: Method,
) -> CmdResult {
    let xyz = |v: &[glam::Vec3]| v.iter().map(|p| p.to_array()).collect::<Vec<_>>();
    let meshes = skinned
        .iter()
        .map(|s| {
            let m = &asset.meshes[s.mesh];
            JsonMesh {
                node: &m.name,
                mesh: m.mesh,
                primitive: m.primitive,
                positions: xyz(&s.positions),
                normals: xyz(&s.normals),
            }
        })
        .collect();
    serde_json::to_writer(
        &mut *w,
        &JsonDoc {
            clip,
            time,
            method: method.name(),
            meshes,
        },
    )?;
    writeln!(w)?;
    Ok(())
}

/// One OBJ object per primitive.
fn write_obj(w: &mut impl Write, asset: &Asset, skinned: &[SkinnedOutput]) -> CmdResult {
    writeln!(w, "# rigkit skin: {}", asset.source)?;
    let names: Vec<String> = skinned
        .iter()
        .map(|s| {
            let m = &asset.meshes[s.mesh];
            format!(
                "{}_mesh{}_primitive{}",
                m.name.replace(char::is_whitespace, "_"),
                m.mesh,
                m.primitive
            )
        })
        .collect();
    let meshes: Vec<ObjMesh> = skinned
        .iter()
        .zip(&names)
        .map(|(s, name)| {
            (
                name.as_str(),
                s.positions.as_slice(),
                s.normals.as_slice(),
                asset.meshes[s.mesh].indices.as_slice(),
            )
        })
        .collect();
    rigkit::io::obj::write_to(w, &meshes)?;
    Ok(())
}
