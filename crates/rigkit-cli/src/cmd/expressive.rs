//! `rigkit expressive FILE --clip C --op cartoon|squash|jiggle|exaggerate|arcs|retime --out
//! out.glb`: one of the animator's principles applied to a clip (see `rigkit::expressive`; the
//! set-up steps are `rigkit::expressive::principles`'s, shared with the viewer's sliders),
//! written as glTF or BVH, with a picture of a joint's path before and after (`--plot`) and a
//! filmstrip of the two clips (`--filmstrip`).
//!
//! A BVH file is read in metres (`--scale`), so every length and gain here is in metres.

use std::path::{Path, PathBuf};

use glam::{Affine3A, Quat, Vec3};
use plotters::coord::types::RangedCoordf32;
use plotters::prelude::*;
use rigkit::anim::Easing;
use rigkit::expressive::cartoon_filter::{self, CartoonFilter, Selection};
use rigkit::expressive::principles::{follow_through, motion_root, squash_on_ground};
use rigkit::expressive::spring_chain::Spring;
use rigkit::expressive::{arcs, exaggerate, retime, Frames};
use rigkit::io::Asset;
use rigkit::pose::local_to_model;
use rigkit::Error;

use super::CmdResult;
use crate::render::{Canvas, View};

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum Op {
    /// The cartoon animation filter: anticipation and follow-through (--sigma, --amplitude).
    Cartoon,
    /// Squash and stretch on a joint from its motion (--joint, --axis, --stretch, --squash).
    Squash,
    /// A spring chain following the animation (--chain ROOT..END, --frequency, --damping).
    Jiggle,
    /// Scale the deviation from a smoothed clip (--factor, --sigma).
    Exaggerate,
    /// Pull --joint's path onto circular arcs (--window, --strength); --plot draws the paths.
    Arcs,
    /// Play --from..--to in --duration seconds with --easing.
    Retime,
}

#[derive(clap::Args)]
pub struct Args {
    /// A .gltf, .glb or .bvh file.
    file: PathBuf,
    /// Clip name or index.
    #[arg(long)]
    clip: String,
    #[arg(long, value_enum)]
    op: Op,
    /// Output: .glb or .bvh.
    #[arg(long)]
    out: PathBuf,
    /// Metres per BVH file unit (CMU captures: 0.056444); required for BVH input.
    #[arg(long)]
    scale: Option<f32>,
    /// Frames per second the operators sample the clip at.
    #[arg(long, default_value_t = 60.0)]
    fps: f32,
    /// Cartoon / exaggerate: Gaussian width, seconds.
    #[arg(long, default_value_t = 0.1)]
    sigma: f32,
    /// Cartoon: strength A (no unit).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    amplitude: f32,
    /// Cartoon: take A from a jump of this height (model units, metres for BVH) instead
    /// (A = amplitude·(1 + h/leg)).
    #[arg(long)]
    jump_height: Option<f32>,
    /// Cartoon: take A and sigma from a load (load mass / body mass).
    #[arg(long)]
    load: Option<f32>,
    /// Cartoon / exaggerate: only these joints' rotations (comma-separated names); default all.
    #[arg(long)]
    joints: Option<String>,
    /// Squash, arcs: the joint (default: the root of the animation, e.g. Hips). Cartoon /
    /// exaggerate: the joint whose translation is filtered too. Plots: the joint drawn.
    #[arg(long)]
    joint: Option<String>,
    /// Squash: local axis of the stretch.
    #[arg(long, default_value = "y")]
    axis: String,
    /// Squash: stretch per unit of speed (s/m).
    #[arg(long, default_value_t = 0.1)]
    stretch: f32,
    /// Squash: squash per unit of upward acceleration near the ground (s²/m).
    #[arg(long, default_value_t = 0.02)]
    squash: f32,
    /// Jiggle: ROOT..END joints of the chain.
    #[arg(long)]
    chain: Option<String>,
    /// Jiggle: spring frequency, Hz.
    #[arg(long, default_value_t = 2.0)]
    frequency: f32,
    /// Jiggle: damping ratio (1 = critical).
    #[arg(long, default_value_t = 0.3)]
    damping: f32,
    /// Jiggle: gravity in model units per s² (m/s² for BVH and metre-sized glTF).
    #[arg(long, default_value_t = 0.0)]
    gravity: f32,
    /// Exaggerate: factor k (1 = unchanged).
    #[arg(long, default_value_t = 1.5)]
    factor: f32,
    /// Arcs: half-width of the window each point's circle is fitted to, frames.
    #[arg(long, default_value_t = 8)]
    window: usize,
    /// Arcs: how far each point moves toward its circle, 0..1.
    #[arg(long, default_value_t = 1.0)]
    strength: f32,
    /// Retime: range start and end (clip time, seconds; default the whole clip).
    #[arg(long)]
    from: Option<f32>,
    #[arg(long)]
    to: Option<f32>,
    /// Retime: new duration of the range (default: unchanged, i.e. only re-spaced).
    #[arg(long)]
    duration: Option<f32>,
    /// Retime: linear, ease-in, ease-out, ease-in-out, slow-in-slow-out.
    #[arg(long, default_value = "slow-in-slow-out")]
    easing: String,
    /// PNG of the joint's model-space path over time, before and after.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// PNG filmstrip: the clip before (top) and after (bottom).
    #[arg(long)]
    filmstrip: Option<PathBuf>,
}

fn invalid(element: impl Into<String>, problem: impl Into<String>) -> Box<dyn std::error::Error> {
    Box::new(Error::invalid(element.into(), problem.into()))
}

fn ext_is(p: &Path, exts: &[&str]) -> bool {
    p.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| exts.iter().any(|x| e.eq_ignore_ascii_case(x)))
}

fn easing(name: &str) -> Result<Easing, Box<dyn std::error::Error>> {
    serde_json::from_value(serde_json::Value::String(name.into())).map_err(|_| {
        invalid(
            format!("--easing {name}"),
            "unknown (expected linear, ease-in, ease-out, ease-in-out, slow-in-slow-out)",
        )
    })
}

pub fn run(args: Args) -> CmdResult {
    let file = args.file.display().to_string();
    if !ext_is(&args.out, &["glb", "bvh"]) {
        return Err(invalid(
            args.out.display().to_string(),
            "unknown output extension (expected .glb or .bvh)",
        ));
    }
    for p in [&args.plot, &args.filmstrip].into_iter().flatten() {
        if !ext_is(p, &["png"]) {
            return Err(invalid(
                p.display().to_string(),
                "pictures are written as .png",
            ));
        }
    }
    let bvh = ext_is(&args.file, &["bvh"]);
    if bvh && args.scale.is_none() {
        return Err(invalid(
            file,
            "a BVH file has no unit: pass --scale (metres per file unit; the CMU captures use 0.056444)",
        ));
    }
    let mut asset = super::load(&args.file, args.scale)?;
    let s = asset.skeleton.clone();
    let clip_index = resolve_clip(&asset, &args.clip)?;
    let clip = asset.clips[clip_index].clone();
    let root = motion_root(&clip);
    let joint = match &args.joint {
        Some(j) => s.resolve(j)?,
        None => root,
    };
    let mut frames = Frames::from_clip(&s, &clip, args.fps)?;
    let before = frames.clone();
    let selection = |translate: usize| -> Result<Selection, Box<dyn std::error::Error>> {
        let rotations = match &args.joints {
            Some(list) => list
                .split(',')
                .map(|n| s.resolve(n.trim()))
                .collect::<Result<Vec<_>, _>>()?,
            None => (0..s.len()).collect(),
        };
        Ok(Selection {
            rotations,
            translations: vec![translate],
        })
    };
    let mut arc_paths = None;
    let (new_clip, summary) = match args.op {
        Op::Cartoon => {
            let mut filter = CartoonFilter {
                sigma: args.sigma,
                amplitude: args.amplitude,
            };
            if let Some(h) = args.jump_height {
                filter = CartoonFilter::for_jump(filter, h, leg_length(&s))?;
            }
            if let Some(l) = args.load {
                filter = CartoonFilter::for_load(filter, l)?;
            }
            cartoon_filter::apply(&mut frames, &selection(joint)?, &filter)?;
            let summary = format!(
                "cartoon filter sigma {:.3} s, A {:.2} on {}",
                filter.sigma,
                filter.amplitude,
                args.joints.as_deref().unwrap_or("every rotation")
            );
            (frames.to_clip(&clip.name)?, summary)
        }
        Op::Exaggerate => {
            exaggerate::apply(&mut frames, &selection(joint)?, args.sigma, args.factor)?;
            let summary = format!(
                "exaggerated x{} around a {:.2} s smoothing",
                args.factor, args.sigma
            );
            (frames.to_clip(&clip.name)?, summary)
        }
        Op::Squash => {
            let axis = match args.axis.as_str() {
                "x" => 0,
                "y" => 1,
                "z" => 2,
                a => return Err(invalid(format!("--axis {a}"), "expected x, y or z")),
            };
            let f = squash_on_ground(&mut frames, &s, joint, axis, args.stretch, args.squash)?;
            let (lo, hi) = f
                .iter()
                .fold((f32::INFINITY, 0.0f32), |(a, b), &x| (a.min(x), b.max(x)));
            let summary = format!(
                "squash & stretch on '{}': s from {lo:.3} to {hi:.3}",
                s.name(joint)
            );
            (frames.to_clip(&clip.name)?, summary)
        }
        Op::Jiggle => {
            let spec = args
                .chain
                .as_deref()
                .ok_or_else(|| invalid("--op jiggle", "needs --chain ROOT..END"))?;
            let (a, b) = spec
                .split_once("..")
                .ok_or_else(|| invalid(format!("--chain {spec}"), "expected ROOT..END"))?;
            let spring = Spring {
                frequency: args.frequency,
                damping_ratio: args.damping,
            };
            let gravity = Vec3::new(0.0, -args.gravity, 0.0);
            follow_through(
                &mut frames,
                &s,
                s.resolve(a)?,
                s.resolve(b)?,
                spring,
                gravity,
            )?;
            let summary = format!(
                "spring chain {a}..{b}: {} Hz, damping ratio {}",
                args.frequency, args.damping
            );
            (frames.to_clip(&clip.name)?, summary)
        }
        Op::Arcs => {
            let moved = arcs::apply_to_joint(&mut frames, &s, joint, args.window, args.strength)?;
            let (b, a) = (
                arcs::arc_deviation(&moved.before, args.window),
                arcs::arc_deviation(&moved.after, args.window),
            );
            let shift = moved
                .before
                .iter()
                .zip(&moved.after)
                .map(|(p, q)| p.distance(*q))
                .fold(0.0f32, f32::max);
            let summary = format!(
                "arcs on '{}' ({}, window ±{} frames): off its local arcs by {:.2} -> {:.2} mm (mean), moved up to {:.1} mm",
                s.name(joint),
                if moved.by_translation {
                    "by its translation"
                } else {
                    "by two-bone IK"
                },
                args.window,
                1e3 * b,
                1e3 * a,
                1e3 * shift
            );
            arc_paths = Some(moved);
            (frames.to_clip(&clip.name)?, summary)
        }
        Op::Retime => {
            let from = args.from.unwrap_or(clip.start());
            let to = args.to.unwrap_or(clip.end());
            let duration = args.duration.unwrap_or(to - from);
            let e = easing(&args.easing)?;
            let c = retime::retime(&clip, from, to, duration, e, args.fps)?;
            let summary = format!(
                "retimed {from:.3}..{to:.3} s to {duration:.3} s with {}: clip {:.3} -> {:.3} s",
                args.easing,
                clip.duration(),
                c.duration()
            );
            (c, summary)
        }
    };
    asset.clips[clip_index] = new_clip.clone();
    if let Some(layout) = asset.bvh.as_mut() {
        layout.frame_count = ((new_clip.duration() / layout.frame_time).round() as usize) + 1;
    }
    write_atomic(&args.out, &asset, clip_index, 1.0 / args.fps)?;
    let after = Frames::from_clip(&s, &new_clip, args.fps)?;
    if let Some(p) = &args.plot {
        let title = format!("{}: {summary}", clip.name);
        match &arc_paths {
            Some(moved) => plot_arcs(p, moved, after.frame_time, &title)?,
            None => plot_paths(p, &s, &before, &after, joint, &title)?,
        }
    }
    if let Some(p) = &args.filmstrip {
        filmstrip(p, &asset, &before, &after)?;
    }
    println!("wrote {}: {summary}", args.out.display());
    Ok(())
}

fn resolve_clip(asset: &Asset, name: &str) -> Result<usize, Box<dyn std::error::Error>> {
    let c = asset.clip(name)?;
    Ok(asset
        .clips
        .iter()
        .position(|x| std::ptr::eq(x, c))
        .unwrap_or(0))
}

/// Writes beside the output under a temporary name, then renames (no partial files).
fn write_atomic(out: &Path, asset: &Asset, clip: usize, frame_time: f32) -> CmdResult {
    let ext = out.extension().and_then(|e| e.to_str()).unwrap_or("glb");
    let name = out.file_name().and_then(|n| n.to_str()).unwrap_or("out");
    let tmp = out.with_file_name(format!(".{name}.partial.{ext}"));
    let result = rigkit::io::save(&tmp, asset, Some(clip), frame_time);
    if let Err(e) = result {
        std::fs::remove_file(&tmp).ok();
        return Err(e.into());
    }
    std::fs::rename(&tmp, out).map_err(|e| Error::io(out, e))?;
    Ok(())
}

fn rest_heights(s: &rigkit::Skeleton) -> Vec<Affine3A> {
    rigkit::pose::rest_model_pose(s)
}

/// Hip height of the rest pose above its lowest joint (a leg length for the jump rule).
fn leg_length(s: &rigkit::Skeleton) -> f32 {
    let m = rest_heights(s);
    let lo = m
        .iter()
        .map(|m| m.translation.y)
        .fold(f32::INFINITY, f32::min);
    let hi = m
        .iter()
        .map(|m| m.translation.y)
        .fold(f32::NEG_INFINITY, f32::max);
    (0.5 * (hi - lo)).max(1e-3)
}

fn plot_paths(
    path: &Path,
    s: &rigkit::Skeleton,
    before: &Frames,
    after: &Frames,
    joint: usize,
    title: &str,
) -> CmdResult {
    let series = |f: &Frames| -> Result<Vec<(f32, Vec3)>, rigkit::Error> {
        let m = f.model(s)?;
        let j = s.len();
        Ok((0..f.len())
            .map(|k| {
                (
                    f.start + k as f32 * f.frame_time,
                    Vec3::from(m[k * j + joint].translation),
                )
            })
            .collect())
    };
    let (b, a) = (series(before)?, series(after)?);
    crate::plot::register_font()?;
    let root = BitMapBackend::new(path, (1200, 900)).into_drawing_area();
    root.fill(&WHITE)?;
    let size = crate::plot::fit_size(title, 18, 1180);
    let root = root.titled(title, ("sans-serif", size))?;
    let panels = root.split_evenly((3, 1));
    let t1 = b
        .iter()
        .chain(&a)
        .map(|p| p.0)
        .fold(0.0f32, f32::max)
        .max(1e-3);
    let t0 = b
        .iter()
        .chain(&a)
        .map(|p| p.0)
        .fold(f32::INFINITY, f32::min)
        .min(t1 - 1e-3);
    for (c, area) in panels.iter().enumerate() {
        let (lo, hi) = b
            .iter()
            .chain(&a)
            .fold((f32::INFINITY, f32::NEG_INFINITY), |(l, h), p| {
                (l.min(p.1[c]), h.max(p.1[c]))
            });
        let pad = ((hi - lo) * 0.05).max(1e-3);
        let axis = ["x", "y", "z"][c];
        let mut chart = ChartBuilder::on(area)
            .caption(
                format!("'{}' model {axis} (m)", s.name(joint)),
                ("sans-serif", 15),
            )
            .margin(8)
            .x_label_area_size(28)
            .y_label_area_size(60)
            .build_cartesian_2d(t0..t1, (lo - pad)..(hi + pad))?;
        chart.configure_mesh().x_desc("time (s)").draw()?;
        chart
            .draw_series(LineSeries::new(
                b.iter().map(|p| (p.0, p.1[c])),
                BLUE.mix(0.3).stroke_width(5),
            ))?
            .label("before")
            .legend(|(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], BLUE.mix(0.3).stroke_width(5))
            });
        chart
            .draw_series(LineSeries::new(
                a.iter().map(|p| (p.0, p.1[c])),
                RED.stroke_width(1),
            ))?
            .label("after")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED.stroke_width(1)));
        legend(&mut chart)?;
    }
    root.present()?;
    Ok(())
}

/// The arcs operator's picture: the joint's path seen from the front (x–y) and the side (z–y),
/// before and after, and its curvature over time below.
fn plot_arcs(path: &Path, moved: &arcs::JointArcs, dt: f32, title: &str) -> CmdResult {
    crate::plot::register_font()?;
    let root = BitMapBackend::new(path, (1200, 900)).into_drawing_area();
    root.fill(&WHITE)?;
    let size = crate::plot::fit_size(title, 18, 1180);
    let root = root.titled(title, ("sans-serif", size))?;
    let (top, bottom) = root.split_vertically(560);
    let views = top.split_evenly((1, 2));
    for (v, area) in views.iter().enumerate() {
        let (cu, name) = if v == 0 {
            (0, "front: x")
        } else {
            (2, "side: z")
        };
        let pts = |p: &[Vec3]| p.iter().map(|q| (q[cu], q.y)).collect::<Vec<_>>();
        let (b, a) = (pts(&moved.before), pts(&moved.after));
        let (lo, hi) = b.iter().chain(&a).fold(
            (
                (f32::INFINITY, f32::INFINITY),
                (f32::NEG_INFINITY, f32::NEG_INFINITY),
            ),
            |(l, h), p| ((l.0.min(p.0), l.1.min(p.1)), (h.0.max(p.0), h.1.max(p.1))),
        );
        // Equal scales on both axes, so that an arc looks like one.
        let span = (hi.0 - lo.0).max(hi.1 - lo.1).max(1e-3) * 0.55;
        let c = ((lo.0 + hi.0) / 2.0, (lo.1 + hi.1) / 2.0);
        let mut chart = ChartBuilder::on(area)
            .caption(format!("path, {name} (m) vs y (m)"), ("sans-serif", 15))
            .margin(10)
            .x_label_area_size(28)
            .y_label_area_size(55)
            .build_cartesian_2d((c.0 - span)..(c.0 + span), (c.1 - span)..(c.1 + span))?;
        chart.configure_mesh().draw()?;
        before_after(&mut chart, b, a, "after (on arcs)")?;
    }
    let (kb, ka) = (
        arcs::curvature(&moved.before, dt),
        arcs::curvature(&moved.after, dt),
    );
    // Curvature spikes where the joint nearly stops; the axis shows up to the 95th percentile.
    let mut sorted: Vec<f32> = kb.iter().chain(&ka).copied().collect();
    sorted.sort_by(f32::total_cmp);
    let top_k = sorted
        .get(sorted.len() * 95 / 100)
        .copied()
        .unwrap_or(1.0)
        .max(1e-3);
    let t1 = (kb.len().max(2) - 1) as f32 * dt;
    let mut chart = ChartBuilder::on(&bottom)
        .caption(
            "curvature (1/m), clipped at its 95th percentile",
            ("sans-serif", 15),
        )
        .margin(10)
        .x_label_area_size(28)
        .y_label_area_size(55)
        .build_cartesian_2d(0.0..t1, 0.0..top_k * 1.05)?;
    chart.configure_mesh().x_desc("time (s)").draw()?;
    let series = |k: &[f32]| {
        k.iter()
            .enumerate()
            .map(|(i, &v)| (i as f32 * dt, v.min(top_k * 1.05)))
            .collect::<Vec<_>>()
    };
    before_after(&mut chart, series(&kb), series(&ka), "after")?;
    root.present()?;
    Ok(())
}

/// A chart of the arcs picture: f32 axes on a bitmap.
type Chart<'a, 'b> =
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf32, RangedCoordf32>>;

/// Draws `before` as dots and `after` as a thin line on `chart`, and their legend. "Before"
/// is dots: a wide polyline's mitred joins spike across the picture where a path turns
/// sharply (a joint stopping and going back).
fn before_after<'a, 'b: 'a>(
    chart: &mut Chart<'a, 'b>,
    before: Vec<(f32, f32)>,
    after: Vec<(f32, f32)>,
    after_label: &str,
) -> CmdResult {
    let before_style = BLUE.mix(0.35).filled();
    let after_style = RED.stroke_width(1);
    chart
        .draw_series(before.into_iter().map(|p| Circle::new(p, 2, before_style)))?
        .label("before")
        .legend(move |(x, y)| Circle::new((x + 10, y), 3, before_style));
    chart
        .draw_series(LineSeries::new(after, after_style))?
        .label(after_label)
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], after_style));
    legend(chart)
}

/// The legend box of a chart's labelled series.
fn legend<'a, 'b: 'a>(chart: &mut Chart<'a, 'b>) -> CmdResult {
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    Ok(())
}

/// Boxes along every bone (for skeletons without meshes).
pub(crate) fn bone_sticks(
    s: &rigkit::Skeleton,
    world: &[Affine3A],
    scale: f32,
    width: f32,
) -> (Vec<Vec3>, Vec<Vec3>, Vec<u32>) {
    let (mut p, mut n, mut idx) = (Vec::new(), Vec::new(), Vec::new());
    for j in 0..s.len() {
        let Some(parent) = s.parent(j) else { continue };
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

/// Eight frames of each clip, before on top and after below, each panel framed on the body.
fn filmstrip(path: &Path, asset: &Asset, before: &Frames, after: &Frames) -> CmdResult {
    let s = &asset.skeleton;
    let count = 8;
    let (cw, ch) = (200usize, 280usize);
    let mut canvas = Canvas::new(cw * count, 2 * ch, [245, 245, 240]);
    canvas.fill_rect(0, ch - 1, cw * count, 2, [60, 60, 60]);
    let rest = rigkit::pose::rest_model_pose(s);
    let meshes = !asset.meshes.is_empty();
    let rest_pts: Vec<Vec3> = if meshes {
        crate::render::posed_meshes(asset, s.rest_pose(), &rest)?
            .into_iter()
            .flat_map(|(_, positions, _)| positions)
            .collect()
    } else {
        rest.iter().map(|m| Vec3::from(m.translation)).collect()
    };
    let (lo, hi) = rest_pts
        .iter()
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), p| {
            (a.min(p.y), b.max(p.y))
        });
    let (blo, bhi) = rest_pts
        .iter()
        .fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(a, b), p| {
            (a.min(*p), b.max(*p))
        });
    // Framed on the body's largest extent (a fox is longer than it is tall).
    let h = (hi - lo).max((bhi - blo).max_element() * 0.8).max(1e-3);
    let view_rot = Quat::from_rotation_x(0.2) * Quat::from_rotation_y(-0.7);
    let mut world = vec![Affine3A::IDENTITY; s.len()];
    for (row, frames) in [before, after].into_iter().enumerate() {
        // The row's frames first: the row is framed on where its bodies are (a clip whose root
        // moves up, or whose rest pose is elsewhere, stays in the picture), one scale for all.
        let mut panels = Vec::with_capacity(count);
        for k in 0..count {
            let f = ((frames.len() - 1) * k) / (count - 1).max(1);
            let pose = frames.pose(f);
            local_to_model(s, pose, &mut world)?;
            panels.push(if meshes {
                // Skinned meshes and rigid ones under bones (a kit character's helmet, sword).
                let posed = crate::render::posed_meshes(asset, pose, &world)?;
                let (mut p, mut n, mut i) = (Vec::new(), Vec::new(), Vec::new());
                for (mesh, positions, normals) in &posed {
                    let base = p.len() as u32;
                    p.extend_from_slice(positions);
                    n.extend_from_slice(normals);
                    i.extend(asset.meshes[*mesh].indices.iter().map(|x| x + base));
                }
                (p, n, i, Vec3::new(0.85, 0.6, 0.4))
            } else {
                let (p, n, i) = bone_sticks(s, &world, 1.0, 0.012 * h);
                (p, n, i, Vec3::new(0.3, 0.45, 0.8))
            });
        }
        let (row_lo, row_hi) = panels
            .iter()
            .flat_map(|(p, ..)| p.iter())
            .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), p| {
                (a.min(p.y), b.max(p.y))
            });
        let (row_lo, row_h) = if row_lo.is_finite() {
            (row_lo, h.max((row_hi - row_lo) / 1.2))
        } else {
            (lo, h)
        };
        for (k, (pts, nrm, idx, colour)) in panels.into_iter().enumerate() {
            let c = pts.iter().fold(Vec3::ZERO, |a, p| a + *p) / pts.len().max(1) as f32;
            let half = Vec3::new(0.4 * row_h, 0.0, 0.4 * row_h);
            let panel = ((k * cw) as f32, (row * ch) as f32, cw as f32, ch as f32);
            let view = View::fit(
                view_rot,
                Vec3::new(c.x, row_lo - 0.05 * row_h, c.z) - half,
                Vec3::new(c.x, row_lo + 1.25 * row_h, c.z) + half,
                panel,
            );
            let colours = vec![colour; pts.len()];
            canvas.draw_mesh(&view, &pts, &nrm, &colours, &idx);
        }
    }
    canvas.text(8, 4, 16, "before: the clip as read");
    canvas.text(8, ch as i32 + 4, 16, "after: the clip with the effect");
    canvas.save_png(path)?;
    Ok(())
}
