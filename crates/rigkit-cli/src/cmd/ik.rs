//! `rigkit ik MODEL --root J --end J --target x,y,z`: solve one chain, write the pose as JSON.

use std::path::PathBuf;

use glam::{Affine3A, Vec3};
use rigkit::ik::{self, Chain, Settings, Solver, Target, TwoBoneSettings};
use rigkit::pose::local_to_model;

use super::clip_time;
use super::CmdResult;

#[derive(clap::Args)]
pub struct Args {
    #[arg(help = super::MODEL_FILE_HELP)]
    file: PathBuf,
    /// First joint of the chain (name or index).
    #[arg(long)]
    root: String,
    /// Last joint of the chain, the one put on the target (name or index).
    #[arg(long)]
    end: String,
    /// Model-space target position "x,y,z", in the file's units (a BVH's offsets are often
    /// centimetres or inches: see `rigkit info`; --scale converts them).
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true)]
    target: Vec3,
    /// two-bone, ccd, fabrik, jt, pinv, dls or sdls.
    #[arg(long, default_value = "fabrik")]
    solver: Solver,
    /// Model-space pole point "x,y,z" the middle joint bends toward (two-bone).
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true)]
    pole: Option<Vec3>,
    /// Distance at which the target counts as reached (model units).
    #[arg(long, default_value_t = 1e-3)]
    tolerance: f32,
    #[arg(long, default_value_t = 100)]
    max_iterations: u32,
    /// Start from this clip (name or index) at --time instead of the rest pose.
    #[arg(long)]
    clip: Option<String>,
    #[arg(long, allow_negative_numbers = true, help = clip_time::TIME_HELP)]
    time: Option<f32>,
    #[arg(long = "loop", help = clip_time::LOOP_HELP)]
    looped: bool,
    /// Factor for BVH offsets and positions.
    #[arg(long)]
    scale: Option<f32>,
    /// Output JSON file (`-` for standard output).
    #[arg(long)]
    out: PathBuf,
}

fn parse_vec3(s: &str) -> Result<Vec3, String> {
    let v: Vec<f32> = s
        .split(',')
        .map(|x| x.trim().parse::<f32>())
        .collect::<Result<_, _>>()
        .map_err(|e| format!("'{s}': {e}"))?;
    match v[..] {
        [x, y, z] if v.iter().all(|c| c.is_finite()) => Ok(Vec3::new(x, y, z)),
        _ => Err(format!("'{s}': expected three finite numbers x,y,z")),
    }
}

pub fn run(args: Args) -> CmdResult {
    if args.out.as_os_str() != "-" {
        super::check_extension(&args.out, &["json"])?;
    }
    let asset = super::load(&args.file, args.scale)?;
    let skeleton = &asset.skeleton;
    let (mut pose, sampled) =
        clip_time::start_pose(&asset, args.clip.as_deref(), args.time, args.looped)?;
    let mut chain = Chain::between(skeleton, &args.root, &args.end)?;
    let settings = Settings {
        tolerance: args.tolerance,
        max_iterations: args.max_iterations,
        two_bone: TwoBoneSettings {
            pole: args.pole,
            ..TwoBoneSettings::default()
        },
        ..Settings::default()
    };
    let report = ik::solve(
        &mut chain,
        skeleton,
        &mut pose,
        &Target::position(args.target),
        args.solver,
        &settings,
    )?;
    let mut model = vec![Affine3A::IDENTITY; skeleton.len()];
    local_to_model(skeleton, &pose, &mut model)?;
    let end = model[*chain.joints().last().unwrap_or(&0)].translation;
    let joints: Vec<serde_json::Value> = skeleton
        .names()
        .iter()
        .zip(&pose)
        .map(|(name, t)| {
            serde_json::json!({
                "name": name,
                "translation": t.translation.to_array(),
                "rotation": t.rotation.to_array(),
                "scale": t.scale.to_array(),
            })
        })
        .collect();
    let json = serde_json::json!({
        "solver": args.solver.name(),
        "clip": sampled.as_ref().map(|(name, _)| name),
        "time": sampled.as_ref().map(|(_, t)| t.relative),
        "chain": chain.joints().iter().map(|&j| skeleton.name(j)).collect::<Vec<_>>(),
        "target": args.target.to_array(),
        "end_position": end.to_array(),
        "error": report.error,
        "iterations": report.iterations,
        "reached": report.reached,
        "unreachable": report.unreachable,
        "local_pose": joints,
    });
    let text = serde_json::to_string_pretty(&json)? + "\n";
    if args.out.as_os_str() == "-" {
        print!("{text}");
    } else {
        super::write_atomic(&args.out, |path| {
            std::fs::write(path, text).map_err(|e| rigkit::Error::io(path, e))?;
            Ok(())
        })?;
    }
    eprintln!(
        "{}: error {:.3e} after {} iterations{}",
        args.solver.name(),
        report.error,
        report.iterations,
        if report.unreachable {
            " (target out of reach: chain stretched toward it)"
        } else {
            ""
        }
    );
    Ok(())
}
