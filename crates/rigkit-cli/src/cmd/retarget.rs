//! `rigkit retarget --motion M --onto CHARACTER --out OUT.glb`: a clip moved onto another
//! skeleton (rigkit::retarget), written as the character with that one animation; the
//! joint mapping report goes to standard output, and `--strip` draws frames side by side.
//! The result must stand upright on its first frame (unless `--allow-any-pose`); otherwise
//! nothing is written and the command exits 1 with what is wrong and the map it used.

use std::path::PathBuf;

use glam::{Affine3A, Quat, Vec3};
use rigkit::io::Asset;
use rigkit::pose::local_to_model;
use rigkit::retarget::{map_json, JointMap, Options, Rig, RootTranslation};

use super::CmdResult;
use crate::render::{Canvas, View};

#[derive(Clone, Copy, clap::ValueEnum)]
#[value(rename_all = "kebab-case")]
enum Root {
    /// Source root path times the leg-length ratio (or --scale).
    Scaled,
    /// Source root path unscaled (source in target units).
    Full,
    /// Hips keep their rest translation.
    RotationOnly,
}

#[derive(clap::Args)]
pub struct Args {
    /// The motion: .bvh, .glb, .gltf or .dae.
    #[arg(long)]
    motion: PathBuf,
    /// The character to animate: .glb, .gltf or .dae.
    #[arg(long)]
    onto: PathBuf,
    /// JSON object {"TARGET_JOINT": "SOURCE_JOINT" | null} that overrides the automatic mapping
    /// (as --print-map writes it).
    #[arg(long)]
    map: Option<PathBuf>,
    /// Print the joint map that would be used, as JSON for --map, and stop.
    #[arg(long)]
    print_map: bool,
    /// Write the result even when its first frame does not stand upright on the ground.
    #[arg(long)]
    allow_any_pose: bool,
    /// Source-to-target units factor for the root path (default: leg-length ratio).
    #[arg(long)]
    scale: Option<f32>,
    /// What the root translation does.
    #[arg(long, value_enum, ignore_case = true, default_value_t = Root::Scaled)]
    root: Root,
    /// Clip of the motion file (name or index; default the first).
    #[arg(long)]
    clip: Option<String>,
    /// Skip the two-bone IK foot clean-up.
    #[arg(long)]
    no_foot_ik: bool,
    /// Output .glb or .gltf (not needed with --print-map).
    #[arg(long, required_unless_present = "print_map")]
    out: Option<PathBuf>,
    /// PNG with a few frames: source skeleton (top) and retargeted character (bottom).
    #[arg(long)]
    strip: Option<PathBuf>,
}

pub fn run(args: Args) -> CmdResult {
    // Output names first: nothing is computed for a file that could not be written.
    if let Some(out) = &args.out {
        super::check_extension(out, &["glb", "gltf"])?;
    }
    if let Some(strip) = &args.strip {
        super::check_extension(strip, &["png"])?;
    }
    let motion = super::load(&args.motion, None)?;
    let character = super::load(&args.onto, None)?;
    let clip = match &args.clip {
        Some(c) => super::find_clip(&motion, c)?,
        None => rigkit::convert::first_clip(&motion)?,
    };
    let map = match &args.map {
        Some(p) => JointMap::from_json(
            &std::fs::read_to_string(p).map_err(|e| rigkit::Error::io(p, e))?,
            &p.display().to_string(),
        )?,
        None => JointMap::default(),
    };
    let root = match args.root {
        Root::Scaled => RootTranslation::Scaled,
        Root::Full => RootTranslation::Full,
        Root::RotationOnly => RootTranslation::RotationOnly,
    };
    let options = Options {
        root,
        scale: args.scale,
        foot_ik: !args.no_foot_ik,
    };
    let onto = args.onto.display().to_string();
    let map_of = |pairs: &[rigkit::retarget::Pair], candidates: &[bool]| {
        map_json(pairs, &motion.skeleton, &character.skeleton, candidates)
    };
    let source_rig = Rig::of_asset(&motion)?;
    let target_rig = Rig::of_asset(&character)?;
    if args.print_map {
        let pairs = rigkit::retarget::auto_map(
            &motion.skeleton,
            &source_rig.candidates,
            &character.skeleton,
            &target_rig.candidates,
            &map,
        )
        .map_err(|e| e.in_file(&onto))?;
        println!(
            "{}",
            serde_json::to_string_pretty(&map_of(&pairs, &target_rig.candidates))?
        );
        return Ok(());
    }
    let started = std::time::Instant::now();
    let retargeted = rigkit::convert::retarget(
        (&motion, &source_rig),
        clip,
        (&character, &target_rig),
        &map,
        &options,
    )?;
    let elapsed = started.elapsed();
    let Some(out_path) = &args.out else {
        return Err("--out is required".into());
    };
    let (out, result) = (&retargeted.asset, &retargeted.result);
    let frames = result.clip.rotations().first().map_or(0, |t| t.times.len());
    let wrong = retargeted.not_upright(&source_rig, &target_rig, clip)?;
    if !args.allow_any_pose {
        retargeted.refuse_unless_upright(
            &wrong,
            &format!("retargeted clip '{}'", clip.name),
            "--allow-any-pose",
            || {
                let map = retargeted.map_json(&motion.skeleton, &target_rig);
                let text = serde_json::to_string_pretty(&map).unwrap_or_default();
                format!(". The map used, for --map:\n{text}")
            },
        )?;
    }
    let mut report = result.report(&motion.skeleton, &character.skeleton);
    report["frames"] = frames.into();
    report["seconds"] = elapsed.as_secs_f64().into();
    report["upright"] = wrong.is_empty().into();
    if !wrong.is_empty() {
        report["not_upright"] = wrong.into();
    }
    println!("{}", serde_json::to_string_pretty(&report)?);
    retargeted.save(out_path)?;
    eprintln!(
        "wrote {} ({frames} frames, {:.1} µs per frame)",
        out_path.display(),
        elapsed.as_secs_f64() * 1e6 / frames.max(1) as f64
    );
    if let Some(path) = &args.strip {
        super::write_atomic(path, |tmp| strip(&motion, clip, out, result.scale, tmp))?;
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}

/// A thin box along each bone of `skeleton` posed at `world`, scaled by `scale`, for drawing.
fn bones(
    skeleton: &rigkit::Skeleton,
    drawn: &[bool],
    world: &[Affine3A],
    scale: f32,
    width: f32,
) -> (Vec<Vec3>, Vec<Vec3>, Vec<u32>) {
    let (mut p, mut n, mut idx) = (Vec::new(), Vec::new(), Vec::new());
    for j in 0..skeleton.len() {
        let Some(parent) = skeleton.parent(j) else {
            continue;
        };
        if !drawn[j] || !drawn[parent] {
            continue;
        }
        let (a, b) = (
            Vec3::from(world[parent].translation) * scale,
            Vec3::from(world[j].translation) * scale,
        );
        let d = b - a;
        if d.length() < 1e-6 {
            continue;
        }
        let u = d.any_orthonormal_vector() * width;
        let v = d.normalize().cross(u);
        for (e, f) in [(u, v), (v, -u), (-u, -v), (-v, u)] {
            let base = p.len() as u32;
            let normal = (e + f).normalize();
            p.extend([a + e, a + f, b + f, b + e]);
            n.extend([normal; 4]);
            idx.extend([base, base + 1, base + 2, base, base + 2, base + 3]);
        }
    }
    (p, n, idx)
}

/// Six frames over the clip: the source skeleton (top, scaled into target units) and the
/// retargeted character (bottom). Each figure is framed on itself (its rest height, centred
/// on its own posed points) with the ground drawn at its own ground height, so a figure
/// that floats, sinks or tips shows it; labels name the files and the frame times (from the
/// clip's start, as `--time` counts).
fn strip(
    motion: &Asset,
    clip: &rigkit::anim::Clip,
    target: &Asset,
    scale: f32,
    path: &std::path::Path,
) -> CmdResult {
    let frames = 6;
    let (cw, ch, top_margin, label) = (220usize, 300usize, 26usize, 22usize);
    let row = ch + label;
    let mut canvas = Canvas::new(cw * frames, top_margin + 2 * row, [245, 245, 240]);
    canvas.fill_rect(0, top_margin + row - 1, cw * frames, 2, [60, 60, 60]);
    let tclip = &target.clips[0];
    let source_rig = Rig::of_asset(motion)?;
    let target_rig = Rig::of_asset(target)?;
    let mut world = vec![Affine3A::IDENTITY; motion.skeleton.len()];
    let mut tworld = vec![Affine3A::IDENTITY; target.skeleton.len()];
    let source_height = source_rig.height() * scale;
    let rest_t = rigkit::pose::rest_model_pose(&target.skeleton);
    let rest_points = crate::render::posed_meshes(target, target.skeleton.rest_pose(), &rest_t)?;
    let (tlo, thi) = rest_points
        .iter()
        .flat_map(|s| &s.1)
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), p| {
            (a.min(p.y), b.max(p.y))
        });
    let target_height = if tlo.is_finite() {
        (thi - tlo).max(1e-3)
    } else {
        target_rig.height()
    };
    let view_rot = Quat::from_rotation_x(0.25) * Quat::from_rotation_y(-0.8);
    for k in 0..frames {
        let t = clip.start() + clip.duration() * k as f32 / (frames - 1) as f32;
        let pose = clip.sample_pose(motion.skeleton.rest_pose(), t)?;
        local_to_model(&motion.skeleton, &pose, &mut world)?;
        let (bp, bn, bi) = bones(
            &motion.skeleton,
            &source_rig.candidates,
            &world,
            scale,
            0.012 * source_height,
        );
        let tt = tclip.start() + tclip.duration() * k as f32 / (frames - 1) as f32;
        let tpose = tclip.sample_pose(target.skeleton.rest_pose(), tt)?;
        local_to_model(&target.skeleton, &tpose, &mut tworld)?;
        let meshes = crate::render::posed_meshes(target, &tpose, &tworld)?;
        let panel = |r: usize| {
            (
                (k * cw) as f32,
                (top_margin + r * row) as f32,
                cw as f32,
                ch as f32,
            )
        };
        let centre = |pts: &mut dyn Iterator<Item = Vec3>| {
            let (lo, hi) = pts.fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(a, b), p| {
                (a.min(p), b.max(p))
            });
            if lo.is_finite() {
                (lo + hi) * 0.5
            } else {
                Vec3::ZERO
            }
        };
        let centre_s = centre(&mut bp.iter().copied());
        let centre_t = centre(&mut meshes.iter().flat_map(|m| m.1.iter().copied()));
        let (ground_s, ground_t) = (source_rig.ground * scale, target_rig.ground);
        let frame = |c: Vec3, h: f32, ground: f32, r: usize| {
            let half = Vec3::new(0.4 * h, 0.0, 0.4 * h);
            View::fit(
                view_rot,
                Vec3::new(c.x, ground - 0.1 * h, c.z) - half,
                Vec3::new(c.x, ground + 1.15 * h, c.z) + half,
                panel(r),
            )
        };
        let views = [
            (
                frame(centre_s, source_height, ground_s, 0),
                centre_s,
                source_height,
                ground_s,
            ),
            (
                frame(centre_t, target_height, ground_t, 1),
                centre_t,
                target_height,
                ground_t,
            ),
        ];
        for (view, c, h, ground) in &views {
            let r = 0.4 * h;
            let g = [
                Vec3::new(c.x - r, *ground, c.z - r),
                Vec3::new(c.x + r, *ground, c.z - r),
                Vec3::new(c.x + r, *ground, c.z + r),
                Vec3::new(c.x - r, *ground, c.z + r),
            ];
            canvas.draw_mesh(
                view,
                &g,
                &[Vec3::Y; 4],
                &[Vec3::splat(0.8); 4],
                &[0, 2, 1, 0, 3, 2, 0, 1, 2, 0, 2, 3],
            );
        }
        canvas.draw_mesh(
            &views[0].0,
            &bp,
            &bn,
            &vec![Vec3::new(0.3, 0.45, 0.8); bp.len()],
            &bi,
        );
        for (mesh, positions, normals) in &meshes {
            let m = &target.meshes[*mesh];
            let normals = if normals.len() == positions.len() {
                normals.clone()
            } else {
                vec![Vec3::Y; positions.len()]
            };
            canvas.draw_mesh(
                &views[1].0,
                positions,
                &normals,
                &vec![Vec3::new(0.85, 0.6, 0.4); positions.len()],
                &m.indices,
            );
        }
        for r in 0..2 {
            let y = (top_margin + r * row + ch) as i32;
            // Time from the clip's start, as `--time` counts it (not the file's key time).
            let time = if r == 0 {
                t - clip.start()
            } else {
                tt - tclip.start()
            };
            canvas.text((k * cw) as i32 + 8, y, 16, &format!("t = {time:.2} s"));
        }
    }
    let name = |a: &Asset| {
        std::path::Path::new(&a.source)
            .file_name()
            .map_or(a.source.clone(), |n| n.to_string_lossy().into_owned())
    };
    canvas.text(
        8,
        4,
        17,
        &format!(
            "source: {} clip '{}' (skeleton, scaled {scale:.3}; t from clip start)",
            name(motion),
            clip.name
        ),
    );
    canvas.text(
        8,
        (top_margin + row - 2) as i32 + 4,
        17,
        &format!("target: {}", name(target)),
    );
    canvas.save_png(path)?;
    Ok(())
}
