//! `rigkit motion`: build a motion database (`db`), drive a character through it by motion
//! matching (`match`), or by a motion graph (`graph`).

use std::path::{Path, PathBuf};
use std::time::Instant;

use glam::{Quat, Vec2, Vec3};
use plotters::prelude::*;
use rigkit::anim::{Clip, Interpolation, Track};
use rigkit::io::Asset;
use rigkit::motion::controller::{ControllerSettings, Input, Matcher, RunReport};
use rigkit::motion::database::Database;
use rigkit::motion::{quality, rkm, BoxIndex, FeatureSet, Features};
use rigkit::Error;

use super::CmdResult;

#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    command: Sub,
}

#[derive(clap::Subcommand)]
enum Sub {
    /// Build a motion database (.rkm) from clips of one skeleton.
    Db(DbArgs),
    /// Drive a character by motion matching from a stick script or a path; write the motion
    /// (.glb or .bvh), a PNG of the desired and achieved root paths, and quality figures (JSON).
    Match(MatchArgs),
    /// Build a motion graph from clips and follow a path through it; write the motion, a PNG
    /// and figures (JSON).
    Graph(GraphArgs),
}

#[derive(clap::Args)]
struct GraphArgs {
    /// Clip files (.bvh, .glb, .gltf, .dae) of one skeleton.
    #[arg(long, num_args = 1.., required = true)]
    clips: Vec<PathBuf>,
    /// BVH only: metres per file unit (CMU: 0.056444).
    #[arg(long)]
    scale: Option<f32>,
    /// Also use each clip mirrored.
    #[arg(long)]
    mirror: bool,
    /// Path: {"points": [[x, z], ...], "speed": 1.3}.
    #[arg(long)]
    path: PathBuf,
    /// Largest RMS point distance of a transition, m.
    #[arg(long, default_value_t = 0.06)]
    threshold: f32,
    /// Extra tags, FILE_STEM=tag (repeatable); tags are also read from file names.
    #[arg(long)]
    tag: Vec<String>,
    /// Build the graph from the clips carrying one of these tags only (comma-separated, e.g.
    /// walk): the others get no transition and are never played.
    #[arg(long, value_delimiter = ',')]
    tags: Vec<String>,
    /// Output motion, .glb/.gltf or .bvh (on the clips' skeleton, the simulation bone as its
    /// root), or with --onto the character.
    #[arg(long)]
    out: PathBuf,
    /// PNG of the path (default: the output's name with .png).
    #[arg(long)]
    png: Option<PathBuf>,
    /// Retarget the motion onto this character (.glb, .gltf, .dae): --out is then the
    /// character with the motion as its one animation (.glb or .gltf).
    #[arg(long)]
    onto: Option<PathBuf>,
    /// With --onto: write the result even when its first frame does not stand upright.
    #[arg(long, requires = "onto")]
    allow_any_pose: bool,
}

#[derive(clap::Args)]
struct DbArgs {
    /// Clip files (.bvh, .glb, .gltf, .dae); every clip of each file is used.
    #[arg(long, num_args = 1.., required = true)]
    clips: Vec<PathBuf>,
    /// Also store each clip mirrored left to right.
    #[arg(long)]
    mirror: bool,
    /// BVH only: metres per file unit (CMU: 0.056444).
    #[arg(long)]
    scale: Option<f32>,
    /// Extra tags, FILE_STEM=tag (repeatable); tags are also read from file names.
    #[arg(long)]
    tag: Vec<String>,
    /// Frames per second of the database.
    #[arg(long, default_value_t = 60.0)]
    rate: f32,
    /// Output .rkm file.
    #[arg(long)]
    out: PathBuf,
}

#[derive(clap::Args)]
struct MatchArgs {
    /// A database written by `rigkit motion db`.
    #[arg(long)]
    db: PathBuf,
    /// Stick script: {"dt": 0.1, "velocity": [[vx, vz], ...]} (m/s, world).
    #[arg(long, conflicts_with = "path", required_unless_present = "path")]
    input: Option<PathBuf>,
    /// Path: {"points": [[x, z], ...], "speed": 1.3} (m, followed from the first point).
    #[arg(long)]
    path: Option<PathBuf>,
    #[arg(long, default_value_t = 60.0)]
    seconds: f32,
    /// Search only the ranges carrying one of these tags (comma-separated, e.g. walk,run; see
    /// `motion db --tag`): frames of other ranges are never played.
    #[arg(long, value_delimiter = ',')]
    tags: Vec<String>,
    /// Output motion, .glb/.gltf or .bvh (on the database skeleton, the simulation bone as its
    /// root), or with --onto the character.
    #[arg(long)]
    out: PathBuf,
    /// PNG of the paths (default: the output's name with .png).
    #[arg(long)]
    png: Option<PathBuf>,
    /// Quality figures as JSON (default: printed only).
    #[arg(long)]
    report: Option<PathBuf>,
    /// Turn foot locking off.
    #[arg(long)]
    no_foot_lock: bool,
    /// Retarget the motion onto this character (.glb, .gltf, .dae): --out is then the
    /// character with the motion as its one animation (.glb or .gltf).
    #[arg(long)]
    onto: Option<PathBuf>,
    /// With --onto: write the result even when its first frame does not stand upright.
    #[arg(long, requires = "onto")]
    allow_any_pose: bool,
}

pub fn run(args: Args) -> CmdResult {
    match args.command {
        Sub::Db(a) => db(a),
        Sub::Match(a) => match_(a),
        Sub::Graph(a) => graph(a),
    }
}

fn check_ext(path: &Path, allowed: &[&str]) -> Result<(), Error> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    if ext.as_deref().is_some_and(|e| allowed.contains(&e)) {
        Ok(())
    } else {
        Err(Error::format(
            path.display().to_string(),
            "file name",
            format!("unknown extension (expected .{})", allowed.join(", .")),
        ))
    }
}

/// Loads clip files and builds a database ([`rigkit::convert::motion_db`]).
pub fn build_database(
    clips: &[PathBuf],
    scale: Option<f32>,
    tags: &[String],
    mirror: bool,
    rate: f32,
) -> Result<Database, Box<dyn std::error::Error>> {
    let assets: Vec<Asset> = clips
        .iter()
        .map(|p| super::load(p, scale))
        .collect::<Result<_, _>>()?;
    Ok(rigkit::convert::motion_db(
        &assets, clips, tags, mirror, rate,
    )?)
}

fn db(a: DbArgs) -> CmdResult {
    check_ext(&a.out, &["rkm"])?;
    let t = Instant::now();
    let db = build_database(&a.clips, a.scale, &a.tag, a.mirror, a.rate)?;
    let took = t.elapsed().as_secs_f64();
    rkm::save(&a.out, &db)?;
    println!(
        "{}: {} frames at {} Hz, {} joints, {} ranges; loaded and built in {:.3} s",
        a.out.display(),
        db.frames(),
        db.frame_rate,
        db.joints(),
        db.ranges.len(),
        took
    );
    Ok(())
}

fn match_(a: MatchArgs) -> CmdResult {
    check_out(&a.out, a.onto.as_deref())?;
    let png = a.png.clone().unwrap_or_else(|| a.out.with_extension("png"));
    check_ext(&png, &["png"])?;
    if let Some(r) = &a.report {
        check_ext(r, &["json"])?;
    }
    let input_path = a
        .input
        .as_ref()
        .or(a.path.as_ref())
        .ok_or("give --input or --path")?;
    let text = std::fs::read_to_string(input_path).map_err(|e| Error::io(input_path, e))?;
    let input = Input::from_json(&text, &input_path.display().to_string())?;
    let db = rkm::load(&a.db)?;
    let mut features = Features::new(&db, FeatureSet::holden(&db), 20)?;
    features
        .restrict_to_tags(&db, &a.tags)
        .map_err(|e| e.in_file(&a.db.display().to_string()))?;
    let index = BoxIndex::new(&features);
    let matcher = Matcher {
        db: &db,
        features: &features,
        index: &index,
    };
    let settings = ControllerSettings {
        foot_lock: !a.no_foot_lock,
        ..Default::default()
    };
    let run = matcher.run(&input, a.seconds, &settings)?;
    let q = quality::measure(&db, &input, &run)?;
    let source = a.db.display().to_string();
    let output = Output::new(
        &db,
        &run.poses,
        &source,
        a.onto.as_deref(),
        a.allow_any_pose,
    )?;
    plot_paths(&png, &input, &run, &q, false)?;
    let mut report = serde_json::to_value(&q)?;
    if let Some(r) = output.save(&a.out, &db)? {
        report["retarget"] = r;
    }
    let json = serde_json::to_string_pretty(&report)?;
    if let Some(r) = &a.report {
        write_atomic(r, json.as_bytes())?;
    }
    println!("{json}");
    Ok(())
}

/// Writes bytes through a temporary file renamed into place.
fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), Error> {
    let tmp = path.with_extension("partial");
    std::fs::write(&tmp, bytes)
        .and_then(|_| std::fs::rename(&tmp, path))
        .map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            Error::io(path, e)
        })
}

/// Checks the output's name before anything is computed: a motion (.glb, .gltf, .bvh), or with
/// `--onto` a character (.glb, .gltf).
fn check_out(out: &Path, onto: Option<&Path>) -> Result<(), Error> {
    if onto.is_some() {
        check_ext(out, &["glb", "gltf"])
    } else {
        check_ext(out, &["glb", "gltf", "bvh"])
    }
}

/// `frames * joints` local poses as one linearly interpolated clip at `dt` per frame.
fn clip_of(name: &str, poses: &[rigkit::Transform], n: usize, dt: f32) -> Result<Clip, Error> {
    let frames = poses.len() / n;
    let times: Vec<f32> = (0..frames).map(|f| f as f32 * dt).collect();
    let mut translations = Vec::with_capacity(n);
    let mut rotations = Vec::with_capacity(n);
    for j in 0..n {
        let t: Vec<Vec3> = (0..frames).map(|f| poses[f * n + j].translation).collect();
        let mut r: Vec<Quat> = (0..frames).map(|f| poses[f * n + j].rotation).collect();
        for f in 1..r.len() {
            if r[f].dot(r[f - 1]) < 0.0 {
                r[f] = -r[f];
            }
        }
        translations.push(Track::new(
            j as u32,
            Interpolation::Linear,
            times.clone(),
            t,
        )?);
        rotations.push(Track::new(
            j as u32,
            Interpolation::Linear,
            times.clone(),
            r,
        )?);
    }
    Clip::new(name, n, translations, rotations, Vec::new())
}

/// What a run writes: its poses on the database skeleton, or retargeted onto a character.
/// Made before anything is written, so that a refused retarget writes nothing.
enum Output {
    Motion(Box<Asset>),
    Onto(Box<rigkit::convert::Retarget>, serde_json::Value),
}

impl Output {
    /// `poses` (`frames * joints`, the database skeleton) as an asset; with `onto`, the clips'
    /// own skeleton (the simulation bone folded into the roots) retargeted onto that character
    /// (automatic joint map, root path scaled by the leg lengths, foot IK), refused unless its
    /// first frame stands upright (or `allow_any_pose`). `source` names the motion in errors.
    fn new(
        db: &Database,
        poses: &[rigkit::Transform],
        source: &str,
        onto: Option<&Path>,
        allow_any_pose: bool,
    ) -> Result<Output, Box<dyn std::error::Error>> {
        let dt = 1.0 / db.frame_rate;
        let Some(onto) = onto else {
            let clip = clip_of("motion", poses, db.joints(), dt)?;
            return Ok(Output::Motion(Box::new(Asset {
                source: source.to_string(),
                skeleton: db.skeleton.clone(),
                skins: Vec::new(),
                meshes: Vec::new(),
                clips: vec![clip],
                bvh: None,
                extras: None,
            })));
        };
        let (skeleton, local) = db.source_motion(poses)?;
        let clip = clip_of("motion", &local, skeleton.len(), dt)?;
        let motion = Asset {
            source: source.to_string(),
            skeleton,
            skins: Vec::new(),
            meshes: Vec::new(),
            clips: vec![clip],
            bvh: None,
            extras: None,
        };
        let character = super::load(onto, None)?;
        let source_rig = rigkit::retarget::Rig::of_asset(&motion)?;
        let target_rig = rigkit::retarget::Rig::of_asset(&character)?;
        let clip = &motion.clips[0];
        let r = rigkit::convert::retarget(
            (&motion, &source_rig),
            clip,
            (&character, &target_rig),
            &rigkit::retarget::JointMap::default(),
            &rigkit::retarget::Options::default(),
        )?;
        let wrong = r.not_upright(&source_rig, &target_rig, clip)?;
        if !allow_any_pose {
            r.refuse_unless_upright(&wrong, "retargeted motion", "--allow-any-pose", String::new)?;
        }
        let mut report = r.result.report(&motion.skeleton, &character.skeleton);
        report["character"] = onto.display().to_string().into();
        report["upright"] = wrong.is_empty().into();
        if !wrong.is_empty() {
            report["not_upright"] = wrong.into();
        }
        Ok(Output::Onto(Box::new(r), report))
    }

    /// Writes the output (through a temporary file renamed into place); the retarget report
    /// when it was retargeted.
    fn save(self, path: &Path, db: &Database) -> Result<Option<serde_json::Value>, Error> {
        match self {
            Output::Motion(asset) => {
                rigkit::convert::save(path, &asset, Some(0), 1.0 / db.frame_rate)?;
                Ok(None)
            }
            Output::Onto(r, report) => {
                r.save(path)?;
                Ok(Some(report))
            }
        }
    }
}

/// PNG: the desired path (the path, or the stick's integral), the spring-simulated root, the
/// character's root, transitions as dots.
pub fn plot_paths(
    path: &Path,
    input: &Input,
    run: &RunReport,
    q: &quality::Quality,
    graph: bool,
) -> Result<(), Box<dyn std::error::Error>> {
    let dt = if run.root.len() > 1 { 1.0 / 60.0 } else { 0.0 };
    let desired: Vec<Vec2> = match input {
        Input::Path { points, .. } => points.clone(),
        Input::Stick { .. } => {
            let mut p = input.start().0;
            run.desired_velocity
                .iter()
                .map(|v| {
                    let here = p;
                    p += *v * dt;
                    here
                })
                .collect()
        }
    };
    let mut lo = Vec2::splat(f32::INFINITY);
    let mut hi = Vec2::splat(f32::NEG_INFINITY);
    for p in desired.iter().chain(&run.root) {
        lo = lo.min(*p);
        hi = hi.max(*p);
    }
    let c = (lo + hi) * 0.5;
    let half = (hi - lo).max_element() * 0.5 + 0.5;
    let (lo, hi) = (c - half, c + half);
    let has_font = crate::plot::register_font().is_ok();
    let tmp = path.with_file_name(format!(
        ".{}.partial.png",
        path.file_stem()
            .map_or("plot".into(), |s| s.to_string_lossy())
    ));
    {
        let root = BitMapBackend::new(&tmp, (900, 960)).into_drawing_area();
        root.fill(&WHITE)?;
        let (top, plot) = root.split_vertically(60);
        if has_font {
            let title = format!(
                "{}: root path (x, z in m), {} transitions (dots)",
                if graph {
                    "motion graph"
                } else {
                    "motion matching"
                },
                q.transitions
            );
            let size = crate::plot::fit_size(&title, 20, 876);
            top.draw(&Text::new(title, (12, 6), ("sans-serif", size)))?;
            let line = if graph {
                format!("mean distance to the path {:.2} m", q.desired_distance_mean)
            } else {
                format!(
                    "mean distance to desired {:.2} m, to simulated {:.2} m, facing error median {:.1} deg, sliding {:.2} cm/frame",
                    q.desired_distance_mean, q.simulated_distance_mean, q.facing_error_median_deg, q.foot_sliding_mean * 100.0
                )
            };
            let size = crate::plot::fit_size(&line, 14, 876);
            top.draw(&Text::new(line, (12, 34), ("sans-serif", size)))?;
        }
        let mut builder = ChartBuilder::on(&plot);
        builder.margin(12);
        if has_font {
            builder.x_label_area_size(30).y_label_area_size(40);
        }
        let mut chart = builder.build_cartesian_2d(lo.x..hi.x, lo.y..hi.y)?;
        if has_font {
            chart
                .configure_mesh()
                .disable_mesh()
                .x_desc("x (m)")
                .y_desc("z (m)")
                .draw()?;
        }
        let line = |pts: &[Vec2]| pts.iter().map(|p| (p.x, p.y)).collect::<Vec<_>>();
        let blue = RGBColor(40, 90, 200);
        let grey = RGBColor(150, 150, 150);
        let red = RGBColor(210, 50, 40);
        chart
            .draw_series(std::iter::once(PathElement::new(
                line(&desired),
                blue.stroke_width(4),
            )))?
            .label("desired")
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], blue.stroke_width(4))
            });
        // A graph has no spring-simulated root.
        if !graph {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    line(&run.simulated),
                    grey.stroke_width(1),
                )))?
                .label("simulated (spring)")
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], grey.stroke_width(1))
                });
        }
        chart
            .draw_series(std::iter::once(PathElement::new(
                line(&run.root),
                red.stroke_width(2),
            )))?
            .label("achieved root")
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], red.stroke_width(2)));
        chart
            .draw_series(
                run.transitions
                    .iter()
                    .map(|&f| Circle::new((run.root[f].x, run.root[f].y), 3, BLACK.filled())),
            )?
            .label("transition")
            .legend(|(x, y)| Circle::new((x + 10, y), 3, BLACK.filled()));
        if has_font {
            chart
                .configure_series_labels()
                .position(if graph {
                    SeriesLabelPosition::UpperLeft
                } else {
                    SeriesLabelPosition::MiddleRight
                })
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .draw()?;
        }
        root.present()?;
    }
    std::fs::rename(&tmp, path).map_err(|e| Error::io(path, e))?;
    Ok(())
}

fn graph(a: GraphArgs) -> CmdResult {
    use rigkit::motion::graph::{Graph, GraphOptions, PlanOptions};
    check_out(&a.out, a.onto.as_deref())?;
    let png = a.png.clone().unwrap_or_else(|| a.out.with_extension("png"));
    check_ext(&png, &["png"])?;
    let text = std::fs::read_to_string(&a.path).map_err(|e| Error::io(&a.path, e))?;
    let input = Input::from_json(&text, &a.path.display().to_string())?;
    let Input::Path { points, .. } = &input else {
        return Err(Error::format(
            a.path.display().to_string(),
            "JSON",
            "expected a path (\"points\")",
        )
        .into());
    };
    let db = build_database(&a.clips, a.scale, &a.tag, a.mirror, 60.0)?;
    let t = Instant::now();
    let g = Graph::build(
        &db,
        &GraphOptions {
            threshold: a.threshold,
            tags: a.tags.clone(),
            ..Default::default()
        },
    )
    .map_err(|e| e.in_file("motion graph"))?;
    let build = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let p = g.synthesize_path(&db, points, 60 * 600, &PlanOptions::default())?;
    let plan = t.elapsed().as_secs_f64();
    let source = a
        .clips
        .first()
        .map_or(String::new(), |c| c.display().to_string());
    let output = Output::new(&db, &p.poses, &source, a.onto.as_deref(), a.allow_any_pose)?;
    let run = RunReport {
        played: p.frames.clone(),
        simulated: p.root.clone(),
        desired_velocity: vec![Vec2::ZERO; p.root.len()],
        facing: vec![Vec2::Y; p.root.len()],
        contacts: vec![[false; 2]; p.root.len()],
        transitions: p.transitions.clone(),
        root: p.root.clone(),
        ..Default::default()
    };
    let q = quality::Quality {
        desired_distance_mean: p.mean_distance,
        simulated_distance_mean: 0.0,
        transitions: p.transitions.len(),
        ..Default::default()
    };
    plot_paths(&png, &input, &run, &q, true)?;
    let kept = g.kept.iter().filter(|&&k| k).count();
    let mut report = serde_json::json!({
        "graph_build_seconds": build,
        "plan_seconds": plan,
        "candidate_transitions": g.candidates,
        "kept_transitions": g.transitions.iter().map(Vec::len).sum::<usize>(),
        "frames_in_largest_scc": kept,
        "frames": db.frames(),
        "path_length": p.path_length,
        "reached": p.reached,
        "mean_distance_to_path": p.mean_distance,
        "seconds": p.frames.len() as f32 / db.frame_rate,
        "transitions": p.transitions.len(),
    });
    if let Some(r) = output.save(&a.out, &db)? {
        report["retarget"] = r;
    }
    println!("{}", serde_json::to_string_pretty(&report)?);
    Ok(())
}
