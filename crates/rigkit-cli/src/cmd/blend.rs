//! `rigkit blend FILE --clip A --clip B ... --out OUT`: a weighted blend of looping clips at
//! matching phase, or with `--crossfade SECONDS` a crossfade from the first clip to the second,
//! baked at `--fps` and written as BVH (`.bvh`) or as JSON of the sampled local poses (`.json`).

use std::path::PathBuf;

use rigkit::anim::{
    bake, blend, Clip, Crossfade, CrossfadeOptions, Easing, Layer, PhaseMap, SamplingCache,
    DEFAULT_THRESHOLD,
};
use rigkit::io::bvh::{self, BvhLayout};
use rigkit::Transform;

use super::CmdResult;

#[derive(clap::Args)]
pub struct Args {
    #[arg(help = super::MODEL_FILE_HELP)]
    file: PathBuf,
    /// Clip names or indices (two or more; exactly two with --crossfade).
    #[arg(long = "clip", required = true)]
    clips: Vec<String>,
    /// Blend weight per clip (default: equal).
    #[arg(long = "weight")]
    weights: Vec<f32>,
    /// Crossfade from the first clip to the second over this many seconds instead of blending.
    #[arg(long)]
    crossfade: Option<f32>,
    /// Seconds of the first clip before the crossfade starts.
    #[arg(long, default_value_t = 0.0)]
    at: f32,
    /// Start the second clip at the first one's phase and warp both during the crossfade.
    #[arg(long)]
    sync: bool,
    /// Frames per second of the output.
    #[arg(long, default_value_t = 30.0)]
    fps: f32,
    /// Factor for BVH offsets and positions.
    #[arg(long)]
    scale: Option<f32>,
    /// Output file: .bvh or .json.
    #[arg(long)]
    out: PathBuf,
}

pub fn run(args: Args) -> CmdResult {
    super::check_extension(&args.out, &["bvh", "json"])?;
    let asset = super::load(&args.file, args.scale)?;
    let clips: Vec<&Clip> = args
        .clips
        .iter()
        .map(|c| super::find_clip(&asset, c))
        .collect::<Result<_, _>>()?;
    if clips.len() < 2 {
        return Err("give at least two --clip".into());
    }
    if !(args.fps.is_finite() && args.fps > 0.0 && args.fps <= 1000.0) {
        return Err(format!("--fps {} is not in (0, 1000]", args.fps).into());
    }
    let rest = asset.skeleton.rest_pose();
    let n = rest.len();
    let dt = 1.0 / args.fps;
    let mut frames: Vec<Transform> = Vec::new();
    let mut caches: Vec<SamplingCache> = clips.iter().map(|c| SamplingCache::new(c)).collect();
    let mut poses = vec![rest.to_vec(); clips.len()];
    let mut out = rest.to_vec();
    let mut sample = |i: usize, t: f32, poses: &mut Vec<Vec<Transform>>| -> rigkit::Result<()> {
        poses[i].copy_from_slice(rest);
        clips[i].sample(clips[i].wrap_time(t), &mut caches[i], &mut poses[i])
    };
    let name;
    if let Some(duration) = args.crossfade {
        if !(duration.is_finite()
            && (0.0..=3600.0).contains(&duration)
            && args.at.is_finite()
            && args.at <= 3600.0)
        {
            return Err(format!(
                "--crossfade {duration} / --at {} must be finite and at most an hour",
                args.at
            )
            .into());
        }
        if clips.len() != 2 {
            return Err("--crossfade takes exactly two --clip".into());
        }
        let (a, b) = (clips[0], clips[1]);
        name = format!("{} to {}", a.name, b.name);
        let options = CrossfadeOptions {
            duration,
            sync: args.sync,
            warp: args.sync,
            easing: Easing::SlowInSlowOut,
        };
        let mut fade: Option<Crossfade> = None;
        let total = args.at.max(0.0) + duration + b.duration();
        let count = (total * args.fps).ceil() as usize + 1;
        for k in 0..count {
            let t = k as f32 * dt;
            if t < args.at {
                sample(0, a.start() + t, &mut poses)?;
                frames.extend_from_slice(&poses[0]);
                continue;
            }
            let x = match &mut fade {
                Some(x) => {
                    x.advance(dt);
                    x
                }
                None => fade.insert(Crossfade::new(
                    PhaseMap::normalized(a),
                    (a.start() + t) as f64,
                    PhaseMap::normalized(b),
                    options,
                )?),
            };
            let (ta, tb) = x.times();
            sample(0, ta, &mut poses)?;
            sample(1, tb, &mut poses)?;
            let w = x.weight();
            blend(
                rest,
                &[Layer::new(&poses[0], 1.0 - w), Layer::new(&poses[1], w)],
                DEFAULT_THRESHOLD,
                &mut out,
            )?;
            frames.extend_from_slice(&out);
        }
    } else {
        let weights = if args.weights.is_empty() {
            vec![1.0; clips.len()]
        } else {
            args.weights.clone()
        };
        if weights.len() != clips.len() {
            return Err(format!("{} --weight for {} --clip", weights.len(), clips.len()).into());
        }
        name = args.clips.join(" + ");
        // One cycle of the blend: all clips at the same normalised phase, cycle length blended.
        let total: f32 = weights.iter().map(|w| w.max(0.0)).sum();
        let cycle: f32 = clips
            .iter()
            .zip(&weights)
            .map(|(c, w)| c.duration() * w.max(0.0))
            .sum::<f32>()
            / total.max(f32::MIN_POSITIVE);
        let count = (cycle * args.fps).round().max(1.0) as usize + 1;
        for k in 0..count {
            let phase = k as f32 / (count - 1) as f32;
            for (i, c) in clips.iter().enumerate() {
                sample(i, c.start() + phase * c.duration(), &mut poses)?;
            }
            let layers: Vec<Layer> = poses
                .iter()
                .zip(&weights)
                .map(|(p, &w)| Layer::new(p, w))
                .collect();
            blend(rest, &layers, DEFAULT_THRESHOLD, &mut out)?;
            frames.extend_from_slice(&out);
        }
    }
    let clip = bake(&name, dt, n, &frames)?;
    let ext = args
        .out
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("bvh") => {
            let layout = match &asset.bvh {
                Some(l) => BvhLayout {
                    frame_time: dt,
                    frame_count: frames.len() / n,
                    ..l.clone()
                },
                None => BvhLayout::for_skeleton(&asset.skeleton, Some(&clip), dt)?,
            };
            super::write_atomic(&args.out, |path| {
                bvh::save(path, &asset.skeleton, Some(&clip), &layout)?;
                Ok(())
            })?;
        }
        Some("json") => {
            let frames_json: Vec<Vec<[f32; 10]>> = frames
                .chunks(n)
                .map(|f| {
                    f.iter()
                        .map(|t| {
                            let (p, q, s) = (t.translation, t.rotation, t.scale);
                            [p.x, p.y, p.z, q.x, q.y, q.z, q.w, s.x, s.y, s.z]
                        })
                        .collect()
                })
                .collect();
            let doc = serde_json::json!({
                "clip": name,
                "fps": args.fps,
                "joints": asset.skeleton.names(),
                "layout": "per frame, per joint: translation xyz, rotation quaternion xyzw, scale xyz (local)",
                "frames": frames_json,
            });
            super::write_atomic(&args.out, |path| {
                let file = std::fs::File::create(path).map_err(|e| rigkit::Error::io(path, e))?;
                let mut w = std::io::BufWriter::new(file);
                serde_json::to_writer(&mut w, &doc)?;
                std::io::Write::flush(&mut w).map_err(|e| rigkit::Error::io(path, e))?;
                Ok(())
            })?;
        }
        _ => {
            return Err(format!(
                "{}: the output must end in .bvh or .json",
                args.out.display()
            )
            .into())
        }
    }
    println!(
        "wrote {} ({} frames at {} fps, '{name}')",
        args.out.display(),
        frames.len() / n,
        args.fps
    );
    Ok(())
}
