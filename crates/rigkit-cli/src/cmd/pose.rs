//! `rigkit pose FILE --line-of-action curve.json --view front|side [--chain ROOT..END] --out
//! pose.json`: poses a chain so that its projection follows a 2D curve (line-of-action posing,
//! `rigkit::expressive::line_of_action`); writes the pose in `rigkit ik`'s layout and, with
//! `--picture`, a PNG of the curve over the posed skeleton.

use std::path::PathBuf;

use glam::{Affine3A, Vec2, Vec3};
use plotters::prelude::*;
use rigkit::expressive::line_of_action::{choose_chain, Curve, LineOfAction, View};
use rigkit::pose::local_to_model;
use rigkit::Error;

use super::CmdResult;

#[derive(clap::Args)]
pub struct Args {
    /// A .gltf, .glb or .bvh file.
    file: PathBuf,
    /// `{"points": [[u, v], ...]}` (polyline) or `{"bezier": [...]}` (3k + 1 control points), in
    /// model units: front u = x, v = y; side u = z, v = y.
    #[arg(long)]
    line_of_action: PathBuf,
    /// front or side.
    #[arg(long, default_value = "front")]
    view: String,
    /// ROOT..END joints (names or indices): END below ROOT, or two extremities (head..toe.l)
    /// for the line through their common ancestor (the hips); default: the line whose ends lie
    /// nearest the curve's ends.
    #[arg(long)]
    chain: Option<String>,
    /// Start from this clip at --time instead of the rest pose.
    #[arg(long)]
    clip: Option<String>,
    #[arg(long, allow_negative_numbers = true, help = super::clip_time::TIME_HELP)]
    time: Option<f32>,
    #[arg(long = "loop", help = super::clip_time::LOOP_HELP)]
    looped: bool,
    /// Swing limit of every chain joint, radians from its rest direction.
    #[arg(long, default_value_t = 1.75)]
    swing: f32,
    /// Twist limit of every chain joint, ± radians.
    #[arg(long, default_value_t = 0.5)]
    twist: f32,
    /// Factor for BVH offsets and positions.
    #[arg(long)]
    scale: Option<f32>,
    /// Output JSON file (`-` for standard output).
    #[arg(long)]
    out: PathBuf,
    /// PNG of the curve and the posed skeleton in the view.
    #[arg(long)]
    picture: Option<PathBuf>,
}

pub fn run(args: Args) -> CmdResult {
    let view: View = args.view.parse()?;
    if let Some(p) = &args.picture {
        if !p.extension().is_some_and(|e| e.eq_ignore_ascii_case("png")) {
            return Err(
                Error::invalid(p.display().to_string(), "pictures are written as .png").into(),
            );
        }
    }
    if args.out.as_os_str() != "-"
        && !args
            .out
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("json"))
    {
        return Err(Error::invalid(
            args.out.display().to_string(),
            "the pose is written as .json",
        )
        .into());
    }
    let text = std::fs::read_to_string(&args.line_of_action)
        .map_err(|e| Error::io(&args.line_of_action, e))?;
    let curve = Curve::from_json(&text).map_err(|e| {
        Error::format(
            args.line_of_action.display().to_string(),
            "curve",
            e.to_string(),
        )
    })?;
    let asset = super::load(&args.file, args.scale)?;
    let s = &asset.skeleton;
    let (mut pose, sampled) =
        super::clip_time::start_pose(&asset, args.clip.as_deref(), args.time, args.looped)?;
    let (root, end, curve) = match &args.chain {
        Some(spec) => {
            let (a, b) = spec
                .split_once("..")
                .ok_or_else(|| Error::invalid(format!("--chain {spec}"), "expected ROOT..END"))?;
            (s.resolve(a)?, s.resolve(b)?, curve)
        }
        None => {
            let (r, e, reversed) = choose_chain(s, &pose, &curve, view)?;
            (r, e, if reversed { curve.reversed() } else { curve })
        }
    };
    let mut solver = LineOfAction::with_cone_limits(s, root, end, args.swing, args.twist)?;
    let fit = solver.solve(s, &mut pose, &curve, view)?;
    let joints: Vec<serde_json::Value> = s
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
        "solver": "line-of-action",
        "clip": sampled.as_ref().map(|(name, _)| name),
        "time": sampled.as_ref().map(|(_, t)| t.relative),
        "view": args.view,
        "chain": solver.joints().iter().map(|&j| s.name(j)).collect::<Vec<_>>(),
        "mean_joint_distance": fit.mean_curve_distance,
        "mean_bone_distance": fit.mean_line_distance,
        "worst_limit_violation": solver.worst_violation(&pose),
        "local_pose": joints,
    });
    let text = serde_json::to_string_pretty(&json)? + "\n";
    if args.out.as_os_str() == "-" {
        print!("{text}");
    } else {
        let tmp = args.out.with_extension("json.partial");
        std::fs::write(&tmp, text).map_err(|e| Error::io(&tmp, e))?;
        std::fs::rename(&tmp, &args.out).map_err(|e| Error::io(&args.out, e))?;
    }
    if let Some(p) = &args.picture {
        picture(p, s, &pose, &solver, &curve, view)?;
    }
    eprintln!(
        "line of action on {}..{}: joints {:.4} and bones {:.4} model units from the curve (mean)",
        s.name(root),
        s.name(end),
        fit.mean_curve_distance,
        fit.mean_line_distance
    );
    Ok(())
}

fn picture(
    path: &std::path::Path,
    s: &rigkit::Skeleton,
    pose: &[rigkit::Transform],
    solver: &LineOfAction,
    curve: &Curve,
    view: View,
) -> CmdResult {
    let mut model = vec![Affine3A::IDENTITY; s.len()];
    local_to_model(s, pose, &mut model)?;
    let uv: Vec<Vec2> = model
        .iter()
        .map(|m| view.project(Vec3::from(m.translation)))
        .collect();
    // The curve the line was fitted to and measured against (for a line through the hips, the
    // whole curve moved to the hips' projection and scaled to both branches).
    let placed = solver.placed_curve(s, pose, curve, view)?;
    let all: Vec<Vec2> = uv
        .iter()
        .chain(curve.points())
        .chain(placed.points())
        .copied()
        .collect();
    let (lo, hi) = all
        .iter()
        .fold((Vec2::INFINITY, Vec2::NEG_INFINITY), |(a, b), p| {
            (a.min(*p), b.max(*p))
        });
    let pad = (hi - lo).max_element() * 0.08 + 1e-3;
    let side = (hi - lo).max_element() + 2.0 * pad;
    let c = (lo + hi) * 0.5;
    crate::plot::register_font()?;
    let root = BitMapBackend::new(path, (800, 800)).into_drawing_area();
    root.fill(&WHITE)?;
    let (u, v) = match view {
        View::Front => ("x", "y"),
        View::Side => ("z", "y"),
    };
    let caption = format!(
        "line of action ({:?} view): {}..{}",
        view,
        s.name(solver.joints()[0]),
        s.name(*solver.joints().last().unwrap_or(&0))
    );
    let size = crate::plot::fit_size(&caption, 18, root.dim_in_pixel().0 - 20);
    let mut chart = ChartBuilder::on(&root)
        .caption(caption, ("sans-serif", size))
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(50)
        .build_cartesian_2d(
            (c.x - side / 2.0)..(c.x + side / 2.0),
            (c.y - side / 2.0)..(c.y + side / 2.0),
        )?;
    chart.configure_mesh().x_desc(u).y_desc(v).draw()?;
    chart
        .draw_series(LineSeries::new(
            curve.points().iter().map(|p| (p.x, p.y)),
            BLACK.mix(0.25).stroke_width(2),
        ))?
        .label("drawn curve")
        .legend(|(x, y)| {
            PathElement::new(vec![(x, y), (x + 20, y)], BLACK.mix(0.25).stroke_width(2))
        });
    chart
        .draw_series(LineSeries::new(
            placed.points().iter().map(|p| (p.x, p.y)),
            RED.mix(0.5).stroke_width(5),
        ))?
        .label("curve as fitted (placed on the line)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED.mix(0.5).stroke_width(5)));
    for j in 0..s.len() {
        if let Some(p) = s.parent(j) {
            let in_chain = solver.joints().contains(&j) && solver.joints().contains(&p);
            let style = if in_chain {
                BLUE.stroke_width(3)
            } else {
                RGBColor(120, 120, 120).stroke_width(1)
            };
            chart.draw_series(LineSeries::new(
                [(uv[p].x, uv[p].y), (uv[j].x, uv[j].y)],
                style,
            ))?;
        }
    }
    chart
        .draw_series(
            solver
                .joints()
                .iter()
                .map(|&j| Circle::new((uv[j].x, uv[j].y), 4, BLUE.filled())),
        )?
        .label("posed chain")
        .legend(|(x, y)| Circle::new((x + 10, y), 4, BLUE.filled()));
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}
