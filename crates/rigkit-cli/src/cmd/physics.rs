//! `rigkit physics`: ragdolls fitted to any model (describe), dropped and pushed (ragdoll), or
//! tracking a clip with PD servos and an active ragdoll (track). The simulated motion is written
//! as a clip on the character (glb) with a PNG of the centre of mass and feet over time.

use std::path::{Path, PathBuf};

use plotters::prelude::*;
use rigkit::io::Asset;
use rigkit_physics::drop_test::{passive, DropSetup};
use rigkit_physics::mjcf::lying_drop_mjcf;
use rigkit_physics::push::Push;
use rigkit_physics::servo::ServoLaw;
use rigkit_physics::track::{frames_to_clip, track, Frame, Phase, TrackSettings};
use rigkit_physics::{fit, FitOptions, RagdollDesc, SimSettings};

use super::CmdResult;

#[path = "physics_walk.rs"]
mod walk;

#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    action: Action,
}

#[derive(clap::Subcommand)]
enum Action {
    /// Fit a ragdoll to MODEL and write its description (JSON), optionally as MJCF too.
    Describe(DescribeArgs),
    /// Drop MODEL's ragdoll from its rest pose (with pushes) and write the motion.
    Ragdoll(RunArgs),
    /// Track a clip with PD servos (pushes, active ragdoll) and write the motion.
    Track(RunArgs),
    /// Walk the built-in humanoid with SIMBICON (pushes; a fall is reported) and write the motion.
    Walk(walk::WalkArgs),
    /// Find a SIMBICON gait for a target speed by CMA-ES over simulated walks; writes it as JSON.
    Optimise(walk::OptimiseArgs),
}

#[derive(clap::Args)]
struct Common {
    /// A .glb/.gltf, .bvh or .dae model, or `procedural` for the built-in humanoid.
    model: String,
    /// Clip by name or index (limits from its range of motion in `describe`; the tracked clip).
    #[arg(long)]
    clip: Option<String>,
    /// Scale of BVH units to metres (CMU: 0.056444).
    #[arg(long)]
    bvh_scale: Option<f32>,
    /// Density of the bodies, kg/m³.
    #[arg(long, default_value_t = 1000.0)]
    density: f32,
}

#[derive(clap::Args)]
struct DescribeArgs {
    #[command(flatten)]
    common: Common,
    /// The description (.json).
    #[arg(long)]
    out: PathBuf,
    /// Also the MJCF (.xml) of the ragdoll in its rest pose lying on its back 0.3 m above the
    /// ground (the drop of the MuJoCo comparison).
    #[arg(long)]
    mjcf: Option<PathBuf>,
}

#[derive(clap::Args)]
struct RunArgs {
    #[command(flatten)]
    common: Common,
    /// A description written by `describe` (and perhaps edited) instead of fitting anew.
    #[arg(long)]
    ragdoll: Option<PathBuf>,
    /// MAGNITUDE@TIME:DIRECTION[,DURATION][,BONE], e.g. 350N@2.0s:front,0.2s or 20Ns@1s:left.
    #[arg(long)]
    push: Vec<String>,
    #[arg(long, default_value_t = 20.0)]
    seconds: f32,
    /// Drop height above the ground, metres (ragdoll).
    #[arg(long, default_value_t = 0.5)]
    height: f32,
    /// Turn off the root balance help (track).
    #[arg(long)]
    no_help: bool,
    /// Explicit PD instead of stable PD (track).
    #[arg(long)]
    pd: bool,
    /// Active ragdoll: a push at least this strong (N) makes the character limp (track).
    #[arg(long)]
    limp_threshold: Option<f32>,
    /// The simulated motion (.glb/.gltf).
    #[arg(long)]
    out: PathBuf,
    /// PNG of the centre of mass and feet over time with the pushes.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// JSON report of the run.
    #[arg(long)]
    report: Option<PathBuf>,
}

pub fn run(args: Args) -> CmdResult {
    match args.action {
        Action::Describe(a) => describe(a),
        Action::Ragdoll(a) => simulate(a, false),
        Action::Track(a) => simulate(a, true),
        Action::Walk(a) => walk::walk_cmd(a),
        Action::Optimise(a) => walk::optimise_cmd(a),
    }
}

fn check_ext(path: &Path, exts: &[&str], what: &str) -> Result<(), rigkit::Error> {
    let ok = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| exts.iter().any(|x| e.eq_ignore_ascii_case(x)));
    if ok {
        Ok(())
    } else {
        Err(rigkit::Error::format(
            path.display().to_string(),
            "file name",
            format!("{what} must end in .{}", exts.join(" or .")),
        ))
    }
}

fn load_model(common: &Common) -> Result<Asset, rigkit::Error> {
    if common.model == "procedural" {
        let c = rigkit::procedural::humanoid(Default::default())?;
        return Ok(c.into_asset("procedural"));
    }
    super::load(Path::new(&common.model), common.bvh_scale)
}

fn fit_options(common: &Common) -> Result<FitOptions, rigkit::Error> {
    if !(common.density.is_finite() && common.density > 0.0) {
        return Err(rigkit::Error::invalid(
            "--density",
            format!("{} is not positive", common.density),
        ));
    }
    Ok(FitOptions {
        density: common.density,
        ..FitOptions::default()
    })
}

fn describe(a: DescribeArgs) -> CmdResult {
    check_ext(&a.out, &["json"], "the description")?;
    if let Some(m) = &a.mjcf {
        check_ext(m, &["xml"], "the MJCF")?;
    }
    let asset = load_model(&a.common)?;
    let clip = a
        .common
        .clip
        .as_deref()
        .map(|c| asset.clip(c))
        .transpose()?;
    let desc = fit(&asset, clip, &fit_options(&a.common)?)?;
    desc.save(&a.out)?;
    if let Some(path) = &a.mjcf {
        let xml = lying_drop_mjcf(&desc, &asset.skeleton, &SimSettings::default())?;
        rigkit_physics::description::write_atomic(path, xml.as_bytes())
            .map_err(|e| rigkit::Error::io(path, e))?;
    }
    println!(
        "{}: {} bodies, {} joints, {:.1} kg -> {}",
        asset.source,
        desc.bodies.len(),
        desc.joints.len(),
        desc.total_mass(),
        a.out.display()
    );
    Ok(())
}

/// The outputs of a simulation command checked before any work: the clip (`.glb`/`.gltf`), the
/// picture (`.png`) and the report (`.json`).
fn check_outputs(out: &Path, plot: Option<&Path>, report: Option<&Path>) -> CmdResult {
    check_ext(out, &["glb", "gltf"], "the output")?;
    if let Some(p) = plot {
        check_ext(p, &["png"], "the plot")?;
    }
    if let Some(p) = report {
        check_ext(p, &["json"], "the report")?;
    }
    Ok(())
}

/// Every `--push` parsed, in order.
fn parse_pushes(pushes: &[String]) -> Result<Vec<Push>, rigkit::Error> {
    pushes.iter().map(|p| Push::parse(p)).collect()
}

fn simulate(a: RunArgs, tracking: bool) -> CmdResult {
    check_outputs(&a.out, a.plot.as_deref(), a.report.as_deref())?;
    let pushes = parse_pushes(&a.push)?;
    let settings = TrackSettings {
        law: if a.pd {
            ServoLaw::Pd
        } else {
            ServoLaw::StablePd
        },
        root_help: !a.no_help,
        limp_threshold: a.limp_threshold,
        ..TrackSettings::default()
    };
    let simulation = Simulation::new(
        &a.common,
        a.ragdoll.as_deref(),
        tracking,
        a.seconds,
        a.height,
        settings,
    )?;
    let (frames, summary, line) = simulation.run(&pushes)?;
    println!("{line}");
    rigkit::io::save(
        &a.out,
        &simulation.with_motion(&frames)?,
        Some(0),
        1.0 / 30.0,
    )?;
    if let Some(p) = &a.plot {
        plot(p, &frames, &pushes, None)?;
    }
    if let Some(p) = &a.report {
        let text = serde_json::to_string_pretty(&summary)?;
        rigkit_physics::description::write_atomic(p, text.as_bytes())
            .map_err(|e| rigkit::Error::io(p, e))?;
    }
    Ok(())
}

/// A model and its ragdoll, ready to be simulated with any pushes: what `physics ragdoll|track`
/// runs once, and `rigkit view --physics` again at every push from the page.
pub(super) struct Simulation {
    asset: Asset,
    desc: RagdollDesc,
    /// The clip `track` follows; `None` for a passive ragdoll.
    tracked: Option<rigkit::anim::Clip>,
    seconds: f32,
    height: f32,
    settings: TrackSettings,
}

impl Simulation {
    /// Loads the model (and the clip, which `track` needs) and fits its ragdoll, or loads the
    /// description `ragdoll`.
    fn new(
        common: &Common,
        ragdoll: Option<&Path>,
        tracking: bool,
        seconds: f32,
        height: f32,
        settings: TrackSettings,
    ) -> Result<Simulation, rigkit::Error> {
        if !(seconds.is_finite() && seconds > 0.0 && seconds <= 600.0) {
            return Err(rigkit::Error::invalid(
                "--seconds",
                format!("{seconds} is not in (0, 600]"),
            ));
        }
        let asset = load_model(common)?;
        let clip = common
            .clip
            .as_deref()
            .map(|c| asset.clip(c).cloned())
            .transpose()?;
        if tracking && clip.is_none() {
            return Err(rigkit::Error::invalid(
                "--clip",
                "track needs a clip to follow",
            ));
        }
        let desc = match ragdoll {
            Some(p) => RagdollDesc::load(p)?,
            // Tracking: limits from the tracked clip's range of motion (a table's limits would
            // fight the clip where a rig's axes differ from the table's guess).
            None => fit(
                &asset,
                clip.as_ref().filter(|_| tracking),
                &fit_options(common)?,
            )?,
        };
        Ok(Simulation {
            asset,
            desc,
            tracked: clip.filter(|_| tracking),
            seconds,
            height,
            settings,
        })
    }

    /// The model and its settings from `rigkit view`'s arguments.
    pub(super) fn for_view(
        model: &str,
        clip: Option<String>,
        bvh_scale: Option<f32>,
        tracking: bool,
        seconds: f32,
    ) -> Result<Simulation, rigkit::Error> {
        let common = Common {
            model: model.to_string(),
            clip,
            bvh_scale,
            density: 1000.0,
        };
        let settings = TrackSettings {
            limp_threshold: Some(500.0),
            ..TrackSettings::default()
        };
        Simulation::new(&common, None, tracking, seconds, 0.5, settings)
    }

    /// The bones that have a body (those a push may name).
    pub(super) fn bones(&self) -> Vec<&str> {
        self.desc.bodies.iter().map(|b| b.bone.as_str()).collect()
    }

    /// Simulates with `pushes`: the recorded frames (30 per second), the report as JSON and the
    /// line the command prints.
    fn run(
        &self,
        pushes: &[Push],
    ) -> Result<(Vec<Frame>, serde_json::Value, String), rigkit::Error> {
        let sim = SimSettings::default();
        let skeleton = &self.asset.skeleton;
        let (frames, summary, line) = if let Some(clip) = &self.tracked {
            let report = track(
                &self.desc,
                skeleton,
                clip,
                &sim,
                &self.settings,
                pushes,
                self.seconds,
            )?;
            let summary = serde_json::to_value(&report).map_err(json_error)?;
            let line = format!(
                "tracked '{}' for {:.1} s: mean joint error {:.2}° (max {:.1}°), {}{}",
                clip.name,
                self.seconds,
                report.mean_error_deg,
                report.max_error_deg,
                match report.fell_at {
                    Some(t) => format!("FELL at {t:.2} s"),
                    None => "no fall".into(),
                },
                match (report.limp_at, report.rest_at, report.recovered_at) {
                    (Some(l), Some(r), Some(b)) => format!(
                        "; limp at {l:.2} s, rest at {r:.2} s, back on the clip at {b:.2} s (blend step {:.1}° vs clip step {:.1}°)",
                        report.blend_step_deg, report.clip_step_deg
                    ),
                    (Some(l), _, _) => format!("; limp at {l:.2} s, did not come back"),
                    _ => String::new(),
                }
            );
            (report.frames, summary, line)
        } else {
            let setup = DropSetup {
                height: self.height,
                seconds: self.seconds,
                ..DropSetup::default()
            };
            let (report, frames) = passive(&self.desc, skeleton, &sim, &setup, pushes, Some(30.0))?;
            let line = format!(
                "dropped {} bodies ({:.1} kg): ground at {}, rest at {}, fastest point {:.2} m/s, worst limit excess {:.1}°",
                report.bodies,
                report.mass,
                report.contact_time.map_or("never".into(), |t| format!("{t:.3} s")),
                report.rest_time.map_or("never".into(), |t| format!("{t:.2} s")),
                report.max_speed,
                report.worst_limit_excess_deg
            );
            (
                frames,
                serde_json::to_value(&report).map_err(json_error)?,
                line,
            )
        };
        if frames.len() < 2 {
            return Err(rigkit::Error::invalid(
                "--seconds",
                "too short to record two frames",
            ));
        }
        Ok((frames, summary, line))
    }

    /// The character with the simulated motion as its one clip.
    fn with_motion(&self, frames: &[Frame]) -> Result<Asset, rigkit::Error> {
        let mut asset = self.asset.clone();
        asset.clips = vec![frames_to_clip("physics", &asset.skeleton, frames)?];
        Ok(asset)
    }

    /// The simulated motion with `pushes` as a GLB (what `--out sim.glb` writes).
    pub(super) fn glb(&self, pushes: &[Push]) -> Result<Vec<u8>, rigkit::Error> {
        let (frames, _, _) = self.run(pushes)?;
        rigkit::io::gltf::to_glb(&self.with_motion(&frames)?)
    }
}

fn json_error(e: serde_json::Error) -> rigkit::Error {
    rigkit::Error::invalid("report", e.to_string())
}

/// One chart: its title and its named, coloured (time, value) lines.
type Panel<'a> = (&'a str, Vec<(&'a str, RGBColor, Vec<(f32, f32)>)>);

/// Heights and horizontal travel of the centre of mass and the feet, pushes as shaded spans, and
/// a fall (when given, seconds) as a black line.
fn plot(path: &Path, frames: &[Frame], pushes: &[Push], fall: Option<f32>) -> CmdResult {
    crate::plot::register_font()?;
    let tmp = path.with_extension("png.tmp.png");
    {
        let root = BitMapBackend::new(&tmp, (1000, 640)).into_drawing_area();
        root.fill(&WHITE)?;
        let (top, bottom) = root.split_vertically(320);
        let t_end = frames.last().map_or(1.0, |f| f.time);
        let series = |f: &dyn Fn(&Frame) -> Option<f32>| -> Vec<(f32, f32)> {
            frames
                .iter()
                .filter_map(|fr| f(fr).map(|v| (fr.time, v)))
                .collect()
        };
        let start = frames[0].com;
        let panels: [Panel; 2] = [
            (
                "height (m)",
                vec![
                    ("centre of mass", BLUE, series(&|f| Some(f.com.y))),
                    (
                        "left foot",
                        RGBColor(0, 150, 0),
                        series(&|f| f.feet[0].map(|p| p.y)),
                    ),
                    (
                        "right foot",
                        RGBColor(220, 120, 0),
                        series(&|f| f.feet[1].map(|p| p.y)),
                    ),
                ],
            ),
            (
                "horizontal distance from start (m)",
                vec![
                    (
                        "centre of mass",
                        BLUE,
                        series(&|f| {
                            Some(((f.com - start) * glam::Vec3::new(1.0, 0.0, 1.0)).length())
                        }),
                    ),
                    (
                        "left foot",
                        RGBColor(0, 150, 0),
                        series(&|f| {
                            f.feet[0]
                                .map(|p| ((p - start) * glam::Vec3::new(1.0, 0.0, 1.0)).length())
                        }),
                    ),
                    (
                        "right foot",
                        RGBColor(220, 120, 0),
                        series(&|f| {
                            f.feet[1]
                                .map(|p| ((p - start) * glam::Vec3::new(1.0, 0.0, 1.0)).length())
                        }),
                    ),
                ],
            ),
        ];
        for (area, (label, lines)) in [top, bottom].iter().zip(panels) {
            let (lo, hi) = lines
                .iter()
                .flat_map(|l| l.2.iter().map(|p| p.1))
                .fold((f32::MAX, f32::MIN), |(a, b), v| (a.min(v), b.max(v)));
            let pad = ((hi - lo) * 0.1).max(0.05);
            let mut chart = ChartBuilder::on(area)
                .margin(12)
                .x_label_area_size(36)
                .y_label_area_size(56)
                .caption(label, ("sans-serif", 18))
                .build_cartesian_2d(0f32..t_end, (lo - pad)..(hi + pad))?;
            chart
                .configure_mesh()
                .x_desc("time (s)")
                .label_style(("sans-serif", 13))
                .draw()?;
            for p in pushes {
                let end = p.at + p.duration.max(0.02);
                chart.draw_series(std::iter::once(Rectangle::new(
                    [(p.at, lo - pad), (end, hi + pad)],
                    RGBColor(255, 80, 80).mix(0.35).filled(),
                )))?;
                chart.draw_series(std::iter::once(Text::new(
                    format!(
                        "{} {:?}",
                        if p.duration > 0.0 {
                            format!("{}N", p.magnitude)
                        } else {
                            format!("{}Ns", p.magnitude)
                        },
                        p.direction
                    )
                    .to_lowercase(),
                    (end, hi + pad * 0.5),
                    ("sans-serif", 13).into_font().color(&RED),
                )))?;
            }
            if let Some(t) = fall {
                chart.draw_series(std::iter::once(PathElement::new(
                    vec![(t, lo - pad), (t, hi + pad)],
                    BLACK.stroke_width(2),
                )))?;
                chart.draw_series(std::iter::once(Text::new(
                    format!("FELL {t:.2} s"),
                    (t * 0.9, lo - pad * 0.5),
                    ("sans-serif", 14).into_font().color(&BLACK),
                )))?;
            }
            // Shade the limp and blending spans lightly.
            let mut span: Option<(f32, Phase)> = None;
            for f in frames
                .iter()
                .chain(std::iter::once(frames.last().expect("two frames")))
            {
                let cur = if f.phase == Phase::Tracking {
                    None
                } else {
                    Some(f.phase)
                };
                if let Some((s, ph)) = span {
                    if cur != Some(ph) || std::ptr::eq(f, frames.last().expect("two frames")) {
                        let color = if ph == Phase::Limp {
                            RGBColor(120, 120, 120)
                        } else {
                            RGBColor(150, 100, 220)
                        };
                        if frames.iter().any(|x| x.phase == Phase::Tracking) {
                            chart.draw_series(std::iter::once(Rectangle::new(
                                [(s, lo - pad), (f.time, lo - pad * 0.4)],
                                color.filled(),
                            )))?;
                        }
                        span = None;
                    }
                }
                if span.is_none() {
                    if let Some(ph) = cur {
                        span = Some((f.time, ph));
                    }
                }
            }
            for (name, color, pts) in lines {
                if pts.is_empty() {
                    continue;
                }
                chart
                    .draw_series(LineSeries::new(pts, color.stroke_width(2)))?
                    .label(name)
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2))
                    });
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .label_font(("sans-serif", 13))
                .position(SeriesLabelPosition::UpperRight)
                .draw()?;
        }
        root.present()?;
    }
    std::fs::rename(&tmp, path).map_err(|e| rigkit::Error::io(path, e))?;
    Ok(())
}
