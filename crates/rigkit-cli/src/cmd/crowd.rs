//! `rigkit crowd`: runs a built-in crowd scenario and writes its trajectories (CSV), its
//! metrics (JSON) and a picture of the trajectories (PNG).

use std::io::Write;
use std::ops::ControlFlow;
use std::path::PathBuf;

use glam::Vec2;
use indicatif::{ProgressBar, ProgressStyle};
use plotters::prelude::*;
use rigkit::crowd::scenarios::{self, ModelKind, Options};
use rigkit::crowd::Report;
use rigkit::crowd::{MetricParams, Metrics};

use super::CmdResult;

/// An agent has started avoiding once it is this fraction of its radius off its straight path.
const ONSET_FRACTION: f32 = 0.1;

#[derive(clap::Args)]
pub struct Args {
    /// circle, blocks, corridor, bottleneck, flock, swarm, jam, crossing or field.
    #[arg(long)]
    scenario: String,
    #[arg(long, default_value_t = 250)]
    agents: usize,
    /// orca, boids, forces, vision or vision-gradient (default: the scenario's own).
    #[arg(long)]
    model: Option<String>,
    /// Stop after this many steps (default: when all arrive, or the scenario's limit).
    #[arg(long)]
    steps: Option<u64>,
    #[arg(long, default_value_t = 1)]
    threads: usize,
    /// Jitters the start positions (0: exactly the textbook layout).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Output directory (created).
    #[arg(long)]
    out: PathBuf,
    /// A skinned character (glTF) to put on every agent, playing its walk at the agent's speed
    /// with planted feet: also writes DIR/crowd.glb (the first --glb-frames frames),
    /// DIR/characters.csv (pelvis and ankles of those frames, world frame) and foot sliding and
    /// the animation cost under "characters" in metrics.json.
    #[arg(long)]
    character: Option<PathBuf>,
    /// The character's walk clip (default: the first whose name contains "walk").
    #[arg(long, requires = "character")]
    clip: Option<String>,
    /// Animation frames per crowd step.
    #[arg(long, default_value_t = 2, requires = "character")]
    frames_per_step: usize,
    /// crowd.glb holds the first this many animation frames of the run.
    #[arg(long, default_value_t = 120, requires = "character")]
    glb_frames: usize,
}

/// The character on every agent, and what its animation keeps and measures.
struct Characters<'a> {
    animator: rigkit::crowd::characters::CrowdAnimator<'a>,
    recording: rigkit::crowd::characters::Recording,
    stats: rigkit::crowd::characters::SlideStats,
    before: Vec<Vec2>,
    /// Rows of characters.csv: the recorded frames' pelvis and ankles, per character.
    rows: String,
    seconds: f64,
    frames: usize,
}

/// One recorded frame's rows of characters.csv (world frame, Y up).
fn character_rows(
    rows: &mut String,
    frame: usize,
    time: f32,
    f: &rigkit::crowd::characters::CrowdFrame,
) {
    for i in 0..f.roots.len() {
        let (b, [l, r]) = (f.pelvis[i], f.feet[i]);
        rows.push_str(&format!(
            "{frame},{time},{i},{},{},{},{},{},{},{},{},{}\n",
            b.x, b.y, b.z, l.x, l.y, l.z, r.x, r.y, r.z
        ));
    }
}

fn load_character(
    path: &std::path::Path,
    clip: Option<&str>,
) -> Result<(rigkit::Asset, usize), rigkit::Error> {
    let asset = rigkit::io::gltf::load(path)?;
    let found = match clip {
        Some(name) => asset.clips.iter().position(|c| c.name == name),
        None => asset
            .clips
            .iter()
            .position(|c| c.name.to_ascii_lowercase().contains("walk")),
    };
    let walk = found.ok_or_else(|| {
        rigkit::Error::format(
            path.display().to_string(),
            "clips",
            match clip {
                Some(name) => format!("no clip named '{name}'"),
                None => "no clip whose name contains 'walk' (choose one with --clip)".into(),
            },
        )
    })?;
    Ok((asset, walk))
}

fn characters<'a>(
    asset: &'a rigkit::Asset,
    walk: usize,
    sim: &rigkit::crowd::Sim,
) -> Result<Characters<'a>, rigkit::Error> {
    use rigkit::crowd::characters::{AnimatorSettings, CrowdAnimator, Gait, Recording, Variation};
    let gait = Gait::measure(asset, walk)?;
    let a = &sim.agents;
    let n = a.len();
    // Each character starts at its own point of the cycle (a fixed sequence, not random).
    let variations: Vec<Variation> = (0..n)
        .map(|i| Variation {
            scale: gait.scale_for(a.radius[i]),
            offset: gait.duration() * ((i * 37 % 101) as f32 / 101.0),
        })
        .collect();
    let facing: Vec<Vec2> = (0..n)
        .map(|i| (a.goal[i] - a.position[i]).normalize_or_zero())
        .collect();
    let animator = CrowdAnimator::new(
        asset,
        gait,
        AnimatorSettings::default(),
        variations,
        &facing,
    )?;
    Ok(Characters {
        animator,
        recording: Recording::new(asset, walk),
        stats: Default::default(),
        before: a.position.clone(),
        rows: String::from("frame,time,agent,pelvis_x,pelvis_y,pelvis_z,foot0_x,foot0_y,foot0_z,foot1_x,foot1_y,foot1_z\n"),
        seconds: 0.0,
        frames: 0,
    })
}

pub fn run(args: Args) -> CmdResult {
    let model = args
        .model
        .as_deref()
        .map(str::parse::<ModelKind>)
        .transpose()?;
    let options = Options {
        agents: args.agents,
        model,
        seed: args.seed,
        threads: args.threads,
    };
    let mut scenario = scenarios::build(&args.scenario, &options)?;
    let character = match &args.character {
        Some(path) => Some(load_character(path, args.clip.as_deref())?),
        None => None,
    };
    if args.character.is_some() && (args.frames_per_step == 0 || args.glb_frames == 0) {
        return Err(rigkit::Error::invalid(
            "--frames-per-step and --glb-frames",
            "must be at least 1",
        )
        .into());
    }
    let sim = &mut scenario.sim;
    let mut chars = match &character {
        Some((asset, walk)) => Some(characters(asset, *walk, sim)?),
        None => None,
    };
    let dt = sim.params().dt;
    let mut animated = Ok(());
    let limit = args.steps.unwrap_or(scenario.max_steps);
    std::fs::create_dir_all(&args.out).map_err(|e| rigkit::Error::io(&args.out, e))?;

    // Keep at most ~2,000 samples per agent in the CSV and the plot.
    let every = (limit / 2000).max(1);
    let n = sim.agents.len();
    let mut paths: Vec<Vec<Vec2>> = sim.agents.position.iter().map(|&p| vec![p]).collect();
    let csv_path = args.out.join("trajectories.csv");
    let file = std::fs::File::create(&csv_path).map_err(|e| rigkit::Error::io(&csv_path, e))?;
    let mut csv = std::io::BufWriter::new(file);
    let io = |e| rigkit::Error::io(&csv_path, e);
    writeln!(csv, "step,time,agent,x,y,vx,vy").map_err(io)?;
    let write_rows = |csv: &mut std::io::BufWriter<std::fs::File>,
                      sim: &rigkit::crowd::Sim|
     -> std::io::Result<()> {
        let a = &sim.agents;
        for i in 0..a.len() {
            let (p, v) = (a.position[i], a.velocity[i]);
            writeln!(
                csv,
                "{},{},{},{},{},{},{}",
                sim.step_count(),
                sim.time(),
                a.id[i],
                p.x,
                p.y,
                v.x,
                v.y
            )?;
        }
        Ok(())
    };
    write_rows(&mut csv, sim).map_err(io)?;

    let mut metrics = Metrics::new(sim, scenario.metrics);
    let mut onset = rigkit::crowd::Onset::new(sim, ONSET_FRACTION);
    let bar = ProgressBar::new(limit);
    bar.set_style(
        ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {bar:40} {pos}/{len} steps {msg}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let started = std::time::Instant::now();
    let flock = matches!(args.scenario.as_str(), "flock" | "swarm");
    let mut written = Ok(());
    sim.run(limit.saturating_sub(sim.step_count()), |sim| {
        metrics.observe(sim);
        onset.observe(sim);
        if let Some(c) = chars.as_mut() {
            let t0 = std::time::Instant::now();
            let after = &sim.agents.position;
            let (rec, stats, rows) = (&mut c.recording, &mut c.stats, &mut c.rows);
            let frame_time = dt / args.frames_per_step as f32;
            animated =
                c.animator
                    .follow_step(&c.before, after, dt, args.frames_per_step, |f, p| {
                        stats.observe(f, p);
                        if rec.frames < args.glb_frames {
                            character_rows(rows, rec.frames, rec.frames as f32 * frame_time, f);
                            rec.push(f);
                        }
                    });
            c.seconds += t0.elapsed().as_secs_f64();
            c.frames += args.frames_per_step;
            c.before.clone_from(after);
            if animated.is_err() {
                return ControlFlow::Break(());
            }
        }
        let s = sim.step_count();
        let done = !flock && args.steps.is_none() && metrics.all_arrived();
        // Every `every` steps, and the last step whatever it is: the CSV ends where the run did.
        if s % every == 0 || s == limit || done {
            written = write_rows(&mut csv, sim);
        }
        if s % every == 0 {
            for (path, &p) in paths.iter_mut().zip(&sim.agents.position) {
                path.push(p);
            }
        }
        if s % 64 == 0 {
            bar.set_position(s);
        }
        if done || written.is_err() {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    })?;
    written.map_err(io)?;
    animated?;
    bar.finish_and_clear();
    let seconds = started.elapsed().as_secs_f64();
    csv.flush().map_err(io)?;
    for (path, &p) in paths.iter_mut().zip(&sim.agents.position) {
        path.push(p);
    }
    let report = metrics.report(sim);
    let polarisation = rigkit::crowd::polarisation(&sim.agents.velocity);
    let mut json = report_json(&args, &report, polarisation, seconds);
    let o = onset.summary();
    json["avoidance"] = serde_json::json!({
        "offset_threshold_of_radius": ONSET_FRACTION,
        "deviated_agents": o.deviated,
        "median_nearest_at_onset_m": if o.median_nearest.is_finite() { Some(o.median_nearest) } else { None },
        "mean_max_offset_m": o.mean_max_offset,
    });
    let mut extra = Vec::new();
    if let (Some(c), Some((asset, _))) = (&chars, &character) {
        let s = &c.stats;
        let glb_path = args.out.join("crowd.glb");
        let frame_time = dt / args.frames_per_step as f32;
        let bytes = rigkit::io::gltf::crowd_to_glb(asset, &c.recording.bake(frame_time))?;
        std::fs::write(&glb_path, bytes).map_err(|e| rigkit::Error::io(&glb_path, e))?;
        let rows_path = args.out.join("characters.csv");
        std::fs::write(&rows_path, &c.rows).map_err(|e| rigkit::Error::io(&rows_path, e))?;
        extra.push(rows_path);
        json["characters"] = serde_json::json!({
            "file": args.character.as_ref().map(|p| p.display().to_string()),
            "clip": asset.clips[c.animator.gait().clip].name,
            "frames": c.frames,
            "frame_time": frame_time,
            "glb_frames": c.recording.frames,
            "foot_slide_mean_per_frame": s.slide_mean(),
            "foot_slide_max_per_frame": s.slide_max,
            "foot_step_max_per_frame": s.step_max,
            "contact_foot_frames": s.contact_frames,
            "pelvis_offset_mean": s.body_offset_mean(),
            "pelvis_offset_max": s.body_offset_max,
            "animation_ms_per_frame": 1e3 * c.seconds / c.frames.max(1) as f64,
        });
        extra.push(glb_path);
    }
    let json_path = args.out.join("metrics.json");
    std::fs::write(&json_path, serde_json::to_string_pretty(&json)? + "\n")
        .map_err(|e| rigkit::Error::io(&json_path, e))?;
    let png_path = args.out.join("trajectories.png");
    let title = format!(
        "{} — {} agents, {} steps",
        args.scenario,
        n,
        sim.step_count()
    );
    let outcome = outcome(&report, &scenario.metrics, polarisation, flock);
    let (lo, hi) = draw(&png_path, &paths, sim, &title, &outcome, None)?;
    // A wide scene hides its crowded middle: draw the central eighth as well, when agents pass
    // through it (a swarm drifts away from its bounding box's centre: then it is not drawn).
    let extent = (hi - lo).max_element();
    let zoom_path = args.out.join("trajectories_centre.png");
    let mut zoom_written = false;
    // A zoom left by an earlier run in this directory would now describe another run.
    let _ = std::fs::remove_file(&zoom_path);
    if extent > 150.0 && flock {
        eprintln!(
            "{} not written: a flock drifts as one group, so the middle of its bounding box is \
             not where it crowds",
            zoom_path.display()
        );
    } else if extent > 150.0 {
        let centre = (lo + hi) * 0.5;
        let half = Vec2::splat(extent / 16.0);
        let (zlo, zhi) = (centre - half, centre + half);
        let total = paths.iter().map(Vec::len).sum::<usize>().max(1);
        let inside = paths
            .iter()
            .flatten()
            .filter(|p| p.cmpge(zlo).all() && p.cmple(zhi).all())
            .count();
        if inside * 100 >= total {
            draw(
                &zoom_path,
                &paths,
                sim,
                &format!("{title} (centre)"),
                &outcome,
                Some((zlo, zhi)),
            )?;
            zoom_written = true;
        } else {
            eprintln!(
                "{} not written: only {:.1}% of the trajectory samples pass through the central eighth of the scene",
                zoom_path.display(),
                100.0 * inside as f64 / total as f64
            );
        }
    }
    println!("{}", serde_json::to_string_pretty(&json)?);
    println!(
        "wrote {}, {}, {}{}{}",
        csv_path.display(),
        json_path.display(),
        png_path.display(),
        if zoom_written {
            format!(", {}", zoom_path.display())
        } else {
            String::new()
        },
        extra
            .iter()
            .map(|p| format!(", {}", p.display()))
            .collect::<String>()
    );
    Ok(())
}

/// The run's outcome in one line, printed under the title: who got home and when, how straight
/// they walked, how deep they overlapped, how many were held up on the way (a flock: how
/// aligned it ended).
fn outcome(r: &Report, m: &MetricParams, polarisation: f32, flock: bool) -> String {
    let overlap = format!(
        "max overlap {:.1}% of 2r, {} pair-steps above 5%",
        100.0 * r.max_penetration,
        r.overlap_pair_steps[1]
    );
    if flock {
        return format!("polarisation at the end {polarisation:.2}; {overlap}");
    }
    let home = match r.all_arrived {
        Some(step) => format!("all home at step {step}"),
        None => format!("{} of {} home", r.arrived, r.agents),
    };
    format!(
        "{home}; path efficiency {:.3}; {overlap}; {} stalled (< {} m/s to goal over {} s)",
        r.mean_path_efficiency, r.stalled, m.stall_speed, m.stall_time
    )
}

fn report_json(args: &Args, r: &Report, polarisation: f32, seconds: f64) -> serde_json::Value {
    serde_json::json!({
        "scenario": args.scenario,
        "model": args.model.clone().unwrap_or_else(|| "default".into()),
        "seed": args.seed,
        "threads": args.threads,
        "agents": r.agents,
        "steps": r.steps,
        "all_arrived_step": r.all_arrived,
        "arrived_50_step": r.arrived_50,
        "arrived_90_step": r.arrived_90,
        "arrived_99_step": r.arrived_99,
        "arrived": r.arrived,
        "mean_path_efficiency": r.mean_path_efficiency,
        "min_path_efficiency": r.min_path_efficiency,
        "mean_time_ratio": r.mean_time_ratio,
        "max_time_ratio": r.max_time_ratio,
        "overlap_pair_steps": {"above_0": r.overlap_pair_steps[0], "above_5pct": r.overlap_pair_steps[1], "above_10pct": r.overlap_pair_steps[2]},
        "max_penetration": r.max_penetration,
        "stalled_agents": r.stalled,
        "final_polarisation": polarisation,
        "wall_seconds": seconds,
        "agent_steps_per_second": (r.agents as f64 * r.steps as f64) / seconds.max(1e-9),
    })
}

/// Registers DejaVu Sans for the captions when the system has it; without it the plot has none.
fn font() -> bool {
    static FONT: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *FONT.get_or_init(|| {
        let path = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";
        match std::fs::read(path) {
            Ok(bytes) => plotters::style::register_font(
                "sans-serif",
                FontStyle::Normal,
                Box::leak(bytes.into_boxed_slice()),
            )
            .is_ok(),
            Err(_) => false,
        }
    })
}

/// Trajectories coloured by starting angle around the scene's centre (a ring at the start, a dot
/// at the end), obstacles in grey, the legend and `outcome` under the title.
/// Returns the bounds drawn (`bounds`, or the whole scene).
fn draw(
    path: &std::path::Path,
    paths: &[Vec<Vec2>],
    sim: &rigkit::crowd::Sim,
    title: &str,
    outcome: &str,
    bounds: Option<(Vec2, Vec2)>,
) -> Result<(Vec2, Vec2), Box<dyn std::error::Error>> {
    let mut lo = Vec2::splat(f32::INFINITY);
    let mut hi = Vec2::splat(f32::NEG_INFINITY);
    for p in paths.iter().flatten() {
        lo = lo.min(*p);
        hi = hi.max(*p);
    }
    for (shape, _) in &sim.obstacles.shapes {
        for p in shape {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
    }
    if !lo.is_finite() || !hi.is_finite() {
        lo = Vec2::splat(-1.0);
        hi = Vec2::splat(1.0);
    }
    let pad = (hi - lo).max_element() * 0.03 + 1.0;
    let (lo, hi) = bounds.unwrap_or((lo - pad, hi + pad));
    let aspect = ((hi.y - lo.y) / (hi.x - lo.x)).clamp(0.1, 10.0);
    let (w, h) = if aspect >= 1.0 {
        ((1200.0 / aspect) as u32, 1200)
    } else {
        (1600, (1600.0 * aspect).max(300.0) as u32)
    };
    let has_font = font();
    // Title, key and outcome on their own lines, each shrunk until its measured width fits.
    let legend = if has_font { 44 } else { 0 };
    let root = BitMapBackend::new(path, (w.max(300), h + legend)).into_drawing_area();
    root.fill(&WHITE)?;
    let (top, plot) = root.split_vertically(legend + if has_font { 34 } else { 0 });
    if has_font {
        let width = w.max(300) - 24;
        let fitted = |text: &str, size: u32| -> Result<u32, Box<dyn std::error::Error>> {
            Ok(crate::plot::fit_size(text, size, width))
        };
        let key = "colour: where an agent started (angle about the centre), ring: start, dot: end";
        top.draw(&Text::new(
            title,
            (12, 6),
            ("sans-serif", fitted(title, 22)?),
        ))?;
        top.draw(&Text::new(key, (12, 36), ("sans-serif", fitted(key, 15)?)))?;
        top.draw(&Text::new(
            outcome,
            (12, 56),
            ("sans-serif", fitted(outcome, 15)?),
        ))?;
    }
    let mut builder = ChartBuilder::on(&plot);
    builder.margin(10);
    if has_font {
        builder.x_label_area_size(30).y_label_area_size(40);
    }
    let mut chart = builder.build_cartesian_2d(lo.x..hi.x, lo.y..hi.y)?;
    if has_font {
        chart.configure_mesh().disable_mesh().draw()?;
    }
    for (shape, closed) in &sim.obstacles.shapes {
        let pts: Vec<(f32, f32)> = shape.iter().map(|p| (p.x, p.y)).collect();
        if *closed {
            chart.draw_series(std::iter::once(Polygon::new(
                pts,
                RGBColor(150, 150, 150).filled(),
            )))?;
        } else {
            chart.draw_series(std::iter::once(PathElement::new(
                pts,
                RGBColor(90, 90, 90).stroke_width(4),
            )))?;
        }
    }
    let centre = (lo + hi) * 0.5;
    let stride = (paths.len() / 600).max(1);
    for path in paths.iter().step_by(stride) {
        let Some(&start) = path.first() else { continue };
        let angle = (start - centre).to_angle();
        let hue = (angle as f64 / std::f64::consts::TAU).rem_euclid(1.0);
        let color = HSLColor(hue, 0.8, 0.45);
        let pts: Vec<(f32, f32)> = path.iter().map(|p| (p.x, p.y)).collect();
        chart.draw_series(std::iter::once(PathElement::new(
            pts,
            color.mix(0.6).stroke_width(1),
        )))?;
        if start.cmpge(lo).all() && start.cmple(hi).all() {
            chart.draw_series(std::iter::once(Circle::new(
                (start.x, start.y),
                3,
                color.stroke_width(1),
            )))?;
        }
        if let Some(end) = path
            .last()
            .filter(|e| e.cmpge(lo).all() && e.cmple(hi).all())
        {
            chart.draw_series(std::iter::once(Circle::new(
                (end.x, end.y),
                2,
                color.filled(),
            )))?;
        }
    }
    root.present()?;
    Ok((lo, hi))
}
