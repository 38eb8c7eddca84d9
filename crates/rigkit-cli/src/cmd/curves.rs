//! `rigkit curves FILE --clip C --joint J --op reduce|root-motion --out plot.png`: a joint's local
//! translation and rotation curves before (wide, pale) and after (thin, dark) an operation.

use std::path::PathBuf;

use plotters::prelude::*;
use rigkit::anim::{reduce, Clip, Fit, RootMotion};
use rigkit::Transform;

use super::CmdResult;

#[derive(Clone, Copy, clap::ValueEnum)]
enum Op {
    /// Key reduction at --tolerance metres (cubic Hermite fit); with --clip-error, the clip
    /// compressed within that bound instead (see `rigkit --help`).
    Reduce,
    /// Root-motion extraction: the joint becomes the in-place root.
    RootMotion,
}

#[derive(clap::Args)]
pub struct Args {
    file: PathBuf,
    #[arg(long)]
    clip: String,
    /// Joint name or index.
    #[arg(long)]
    joint: String,
    #[arg(long, value_enum)]
    op: Op,
    /// Key reduction tolerance, metres of joint position.
    #[arg(long, default_value_t = 0.001)]
    tolerance: f32,
    /// Metres per BVH file unit (CMU captures: 0.056444, i.e. 1/0.45 inch). BVH files carry no
    /// unit, so `--op reduce` on a BVH file requires it.
    #[arg(long)]
    scale: Option<f32>,
    #[arg(long)]
    out: PathBuf,
}

/// The largest distance, over `b`'s samples and every joint, between where `a` and `b` put the
/// points `shell` along each joint's axes in object space (the metric compression bounds).
fn shell_error(skeleton: &rigkit::Skeleton, a: &Clip, b: &Clip, shell: f32) -> rigkit::Result<f32> {
    let rest = skeleton.rest_pose();
    let n = b.compressed().map_or(2, |c| c.sample_count()).max(2);
    let mut worst = 0.0f32;
    let (mut ma, mut mb) = (Vec::new(), Vec::new());
    for k in 0..n {
        let t = a.start() + a.duration() * k as f32 / (n - 1) as f32;
        ma.resize(rest.len(), glam::Affine3A::IDENTITY);
        mb.resize(rest.len(), glam::Affine3A::IDENTITY);
        rigkit::pose::local_to_model(skeleton, &a.sample_pose(rest, t)?, &mut ma)?;
        rigkit::pose::local_to_model(skeleton, &b.sample_pose(rest, t)?, &mut mb)?;
        for (x, y) in ma.iter().zip(&mb) {
            for axis in [glam::Vec3::X, glam::Vec3::Y, glam::Vec3::Z] {
                let p = axis * shell;
                worst = worst.max(x.transform_point3(p).distance(y.transform_point3(p)));
            }
        }
    }
    Ok(worst)
}

fn samples(clip: &Clip, rest: &[Transform], joint: usize) -> rigkit::Result<Vec<(f32, Transform)>> {
    let n = ((clip.duration() * 240.0).round() as usize).max(1);
    (0..=n)
        .map(|k| {
            let t = clip.start() + clip.duration() * k as f32 / n as f32;
            Ok((t, clip.sample_pose(rest, t)?[joint]))
        })
        .collect()
}

pub fn run(args: Args) -> CmdResult {
    let bvh = args
        .file
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("bvh"));
    if bvh && args.scale.is_none() && matches!(args.op, Op::Reduce) {
        return Err(rigkit::Error::invalid(
            format!("{}", args.file.display()),
            "--op reduce measures its tolerance in metres and a BVH file has no unit: pass \
             --scale (metres per file unit; the CMU captures use 0.056444)",
        )
        .into());
    }
    super::check_extension(&args.out, &["png"])?;
    // The clip as the file has it; --clip-error is applied below, as the operation.
    let compress = super::clip_storage(&args.file, args.scale)?;
    let asset = super::load_keys(&args.file, args.scale)?;
    let clip = super::find_clip(&asset, &args.clip)?;
    let joint = asset.skeleton.resolve(&args.joint)?;
    let rest = asset.skeleton.rest_pose();
    let (after, title) = match (args.op, compress) {
        (Op::Reduce, rigkit::io::ClipStorage::Compressed(options)) => {
            let c = clip.compress(&asset.skeleton, options)?;
            let error = shell_error(&asset.skeleton, clip, &c, options.shell_distance)?;
            let title = format!(
                "{} '{}': compressed within {:.3} mm at {:.1} mm: {} -> {} bytes ({:.1}x), max shell error {:.4} mm",
                clip.name,
                args.joint,
                options.precision * 1000.0,
                options.shell_distance * 1000.0,
                clip.byte_size(),
                c.byte_size(),
                clip.byte_size() as f32 / c.byte_size() as f32,
                error * 1000.0
            );
            (c, title)
        }
        (Op::Reduce, _) => {
            let r = reduce(&asset.skeleton, clip, args.tolerance, 0.0, Fit::Hermite)?;
            let unit = args
                .scale
                .filter(|_| bvh)
                .map_or(String::new(), |s| format!(" (file unit = {s} m)"));
            let title = format!(
                "{} '{}': key reduction at {} mm{unit}: {} -> {} keys ({:.1}x), max joint error {:.3} mm",
                clip.name,
                args.joint,
                args.tolerance * 1000.0,
                r.keys_before,
                r.keys_after,
                r.keys_before as f32 / r.keys_after as f32,
                r.max_error * 1000.0
            );
            (r.clip, title)
        }
        (Op::RootMotion, _) => {
            let (in_place, motion) = RootMotion::extract(clip, rest, joint, 120.0)?;
            let d = motion.loop_delta();
            let title = format!(
                "{} '{}': root motion out, {:.2} m and {:.0} deg per loop",
                clip.name,
                args.joint,
                d.position.length(),
                d.yaw.to_degrees()
            );
            (in_place, title)
        }
    };
    let before = samples(clip, rest, joint)?;
    let after = samples(&after, rest, joint)?;
    crate::plot::register_font()?;
    super::write_atomic(&args.out, |path| {
        let root = BitMapBackend::new(path, (1200, 800)).into_drawing_area();
        root.fill(&WHITE)?;
        let size = crate::plot::fit_size(&title, 20, 1180);
        let root = root.titled(&title, ("sans-serif", size))?;
        let panels = root.split_evenly((2, 1));
        let (t0, t1) = (clip.start(), clip.end().max(clip.start() + 1e-3));
        let colours = [RED, GREEN, BLUE, BLACK];
        let translation = |s: &(f32, Transform), c: usize| s.1.translation[c];
        let rotation = |s: &(f32, Transform), c: usize| {
            let q = s.1.rotation;
            let q = if q.w < 0.0 { -q } else { q };
            [q.x, q.y, q.z, q.w][c]
        };
        type Get<'a> = &'a dyn Fn(&(f32, Transform), usize) -> f32;
        let series: [(&str, usize, Get, [&str; 4]); 2] = [
            ("local translation", 3, &translation, ["x", "y", "z", ""]),
            (
                "local rotation (quaternion, w >= 0)",
                4,
                &rotation,
                ["x", "y", "z", "w"],
            ),
        ];
        for (area, (label, components, get, names)) in panels.iter().zip(series) {
            let all = before
                .iter()
                .chain(&after)
                .flat_map(|s| (0..components).map(|c| get(s, c)));
            let (lo, hi) = all.fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            });
            let pad = ((hi - lo) * 0.05).max(1e-3);
            let mut chart = ChartBuilder::on(area)
                .caption(label, ("sans-serif", 16))
                .margin(10)
                .x_label_area_size(30)
                .y_label_area_size(60)
                .build_cartesian_2d(t0..t1, (lo - pad)..(hi + pad))?;
            chart.configure_mesh().x_desc("time (s)").draw()?;
            for c in 0..components {
                let colour = colours[c];
                chart
                    .draw_series(LineSeries::new(
                        before.iter().map(|s| (s.0, get(s, c))),
                        colour.mix(0.3).stroke_width(6),
                    ))?
                    .label(format!("{} before", names[c]))
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], colour.mix(0.3).stroke_width(6))
                    });
                chart
                    .draw_series(LineSeries::new(
                        after.iter().map(|s| (s.0, get(s, c))),
                        colour.stroke_width(1),
                    ))?
                    .label(format!("{} after", names[c]))
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(1))
                    });
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .draw()?;
        }
        root.present()?;
        Ok(())
    })?;
    println!("wrote {}: {title}", args.out.display());
    Ok(())
}
