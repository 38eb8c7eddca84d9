//! `rigkit retarget --motion M --onto CHARACTER --out OUT.glb`: a clip moved onto another
//! skeleton (rigkit::synth::retarget), written as the character with that one animation; the
//! joint mapping report goes to standard output, and `--strip` draws frames side by side.

use std::path::PathBuf;

use glam::{Affine3A, Quat, Vec3};
use rigkit::io::Asset;
use rigkit::pose::local_to_model;
use rigkit::skin::Method;
use rigkit::synth::retarget::{retarget_onto, JointMap, Options, RootMotion};

use super::CmdResult;
use crate::render::{Canvas, View};

#[derive(Clone, Copy, clap::ValueEnum)]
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
    /// The motion: .bvh, .glb or .gltf.
    #[arg(long)]
    motion: PathBuf,
    /// The character to animate: .glb or .gltf.
    #[arg(long)]
    onto: PathBuf,
    /// JSON object {"TARGET_JOINT": "SOURCE_JOINT" | null} that overrides the automatic mapping.
    #[arg(long)]
    map: Option<PathBuf>,
    /// Source-to-target units factor for the root path (default: leg-length ratio).
    #[arg(long)]
    scale: Option<f32>,
    #[arg(long, value_enum, default_value_t = Root::Scaled)]
    root: Root,
    /// Clip of the motion file (name or index; default the first).
    #[arg(long)]
    clip: Option<String>,
    /// Skip the two-bone IK foot clean-up.
    #[arg(long)]
    no_foot_ik: bool,
    /// Output .glb or .gltf.
    #[arg(long)]
    out: PathBuf,
    /// PNG with a few frames: source skeleton (top) and retargeted character (bottom).
    #[arg(long)]
    strip: Option<PathBuf>,
}

pub fn run(args: Args) -> CmdResult {
    let motion = super::load(&args.motion, None)?;
    let character = super::load(&args.onto, None)?;
    let clip = match &args.clip {
        Some(c) => motion.clip(c)?,
        None => motion
            .clips
            .first()
            .ok_or_else(|| format!("{}: has no clip", args.motion.display()))?,
    };
    let map = match &args.map {
        Some(p) => JointMap::from_json(
            &std::fs::read_to_string(p).map_err(|e| format!("{}: {e}", p.display()))?,
            &p.display().to_string(),
        )?,
        None => JointMap::default(),
    };
    let root = match args.root {
        Root::Scaled => RootMotion::Scaled,
        Root::Full => RootMotion::Full,
        Root::RotationOnly => RootMotion::RotationOnly,
    };
    let started = std::time::Instant::now();
    let options = Options {
        root,
        scale: args.scale,
        foot_ik: !args.no_foot_ik,
    };
    let (out, result) = retarget_onto(&motion, clip, &character, &map, &options)?;
    let elapsed = started.elapsed();
    let frames = result.clip.rotations().first().map_or(0, |t| t.times.len());
    let mut report = result.report(&motion.skeleton, &character.skeleton);
    report["frames"] = frames.into();
    report["seconds"] = elapsed.as_secs_f64().into();
    println!("{}", serde_json::to_string_pretty(&report)?);
    rigkit::io::gltf::save(&args.out, &out)?;
    eprintln!(
        "wrote {} ({frames} frames, {:.1} µs per frame)",
        args.out.display(),
        elapsed.as_secs_f64() * 1e6 / frames.max(1) as f64
    );
    if let Some(path) = &args.strip {
        strip(&motion, clip, &out, result.scale, path)?;
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}

/// A thin box along each bone of `skeleton` posed at `world`, scaled by `scale`, for drawing.
fn bones(
    skeleton: &rigkit::Skeleton,
    world: &[Affine3A],
    scale: f32,
    width: f32,
) -> (Vec<Vec3>, Vec<Vec3>, Vec<u32>) {
    let (mut p, mut n, mut idx) = (Vec::new(), Vec::new(), Vec::new());
    for j in 0..skeleton.len() {
        let Some(parent) = skeleton.parent(j) else {
            continue;
        };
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

fn strip(
    motion: &Asset,
    clip: &rigkit::anim::Clip,
    target: &Asset,
    scale: f32,
    path: &std::path::Path,
) -> CmdResult {
    let frames = 6;
    let (cw, ch) = (220usize, 300usize);
    let mut canvas = Canvas::new(cw * frames, 2 * ch, [245, 245, 240]);
    canvas.fill_rect(0, ch - 1, cw * frames, 2, [60, 60, 60]);
    let tclip = &target.clips[0];
    let mut world = vec![Affine3A::IDENTITY; motion.skeleton.len()];
    let mut tworld = vec![Affine3A::IDENTITY; target.skeleton.len()];
    // Each row is framed on its own figure (heights from the rest poses), centred on the hips.
    let height = |lo: f32, hi: f32| (hi - lo).max(1e-3);
    let rest_s = rigkit::pose::rest_model_pose(&motion.skeleton);
    let (slo, shi) = rest_s
        .iter()
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), m| {
            (a.min(m.translation.y), b.max(m.translation.y))
        });
    let source_height = height(slo, shi) * scale;
    let rest_mesh = target.skin_meshes(target.skeleton.rest_pose(), Method::Linear)?;
    let (tlo, thi) = rest_mesh
        .iter()
        .flat_map(|s| &s.positions)
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), p| {
            (a.min(p.y), b.max(p.y))
        });
    let target_height = height(tlo, thi);
    let hips_s = motion
        .skeleton
        .names()
        .iter()
        .position(|n| n.eq_ignore_ascii_case("hips"))
        .unwrap_or(0);
    let view_rot = Quat::from_rotation_x(0.25) * Quat::from_rotation_y(-0.8);
    for k in 0..frames {
        let t = clip.start() + clip.duration() * k as f32 / (frames - 1) as f32;
        let pose = clip.sample_pose(motion.skeleton.rest_pose(), t)?;
        local_to_model(&motion.skeleton, &pose, &mut world)?;
        let (bp, bn, bi) = bones(&motion.skeleton, &world, scale, 0.012 * source_height);
        let tpose = tclip.sample_pose(target.skeleton.rest_pose(), t)?;
        local_to_model(&target.skeleton, &tpose, &mut tworld)?;
        let skinned = target.skin_meshes(&tpose, Method::Linear)?;
        let panel = |row: usize| ((k * cw) as f32, (row * ch) as f32, cw as f32, ch as f32);
        let frame = |c: Vec3, h: f32, row: usize| {
            let half = Vec3::new(0.35 * h, 0.0, 0.35 * h);
            View::fit(
                view_rot,
                Vec3::new(c.x, 0.0, c.z) - half,
                Vec3::new(c.x, h, c.z) + half,
                panel(row),
            )
        };
        let centre_s = Vec3::from(world[hips_s].translation) * scale;
        let centre_t = skinned
            .iter()
            .flat_map(|s| &s.positions)
            .fold(Vec3::ZERO, |a, p| a + *p)
            / skinned
                .iter()
                .map(|s| s.positions.len())
                .sum::<usize>()
                .max(1) as f32;
        let (top, bottom) = (
            frame(centre_s, source_height, 0),
            frame(centre_t, target_height, 1),
        );
        // A ground square at y = 0 under each figure.
        for (view, c, h) in [
            (&top, centre_s, source_height),
            (&bottom, centre_t, target_height),
        ] {
            let r = 0.4 * h;
            let g = [
                Vec3::new(c.x - r, 0.0, c.z - r),
                Vec3::new(c.x + r, 0.0, c.z - r),
                Vec3::new(c.x + r, 0.0, c.z + r),
                Vec3::new(c.x - r, 0.0, c.z + r),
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
            &top,
            &bp,
            &bn,
            &vec![Vec3::new(0.3, 0.45, 0.8); bp.len()],
            &bi,
        );
        for s in &skinned {
            let m = &target.meshes[s.mesh];
            canvas.draw_mesh(
                &bottom,
                &s.positions,
                &s.normals,
                &vec![Vec3::new(0.85, 0.6, 0.4); s.positions.len()],
                &m.indices,
            );
        }
    }
    canvas.save_png(path)?;
    Ok(())
}
