//! `rigkit physics walk`: the built-in humanoid (or MODEL) walking under SIMBICON (Yin, Loken &
//! van de Panne 2007) with pushes; the motion as a clip (glb) and a PNG of the centre of mass and
//! feet with the pushes drawn. A fall is detected, reported, and makes the command fail.

use std::path::PathBuf;

use rigkit_physics::push::Push;
use rigkit_physics::simbicon::{walk, walker_desc, Gait};
use rigkit_physics::track::frames_to_clip;
use rigkit_physics::{fit, FitOptions, SimSettings};

use super::{check_ext, plot};
use crate::cmd::CmdResult;

#[derive(clap::Args)]
pub struct WalkArgs {
    /// A .glb/.gltf, .bvh or .dae humanoid, or `procedural` (the built-in humanoid).
    #[arg(default_value = "procedural")]
    model: String,
    /// A gait written by `rigkit physics optimise` or edited by hand (.json); default: the
    /// shipped walk.
    #[arg(long)]
    controller: Option<PathBuf>,
    /// MAGNITUDE@TIME:DIRECTION[,DURATION][,BONE], e.g. 350N@4s:front,0.2s (on the pelvis by
    /// default); may repeat.
    #[arg(long)]
    push: Vec<String>,
    /// Simulated seconds.
    #[arg(long, default_value_t = 24.0)]
    seconds: f32,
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

pub fn walk_cmd(a: WalkArgs) -> CmdResult {
    check_ext(&a.out, &["glb", "gltf"], "the output")?;
    if let Some(p) = &a.plot {
        check_ext(p, &["png"], "the plot")?;
    }
    if let Some(p) = &a.report {
        check_ext(p, &["json"], "the report")?;
    }
    if let Some(p) = &a.controller {
        check_ext(p, &["json"], "the controller")?;
    }
    if !(a.seconds.is_finite() && a.seconds > 0.1 && a.seconds <= 600.0) {
        return Err(rigkit::Error::invalid(
            "--seconds",
            format!("{} is not in (0.1, 600]", a.seconds),
        )
        .into());
    }
    let pushes: Vec<Push> = a
        .push
        .iter()
        .map(|p| Push::parse(p))
        .collect::<Result<_, _>>()?;
    let gait = match &a.controller {
        Some(p) => load_gait(p)?,
        None => Gait::default(),
    };
    let mut asset = if a.model == "procedural" {
        rigkit::procedural::humanoid(Default::default())?.into_asset("procedural")
    } else {
        super::super::load(std::path::Path::new(&a.model), None)?
    };
    let desc = walker_desc(&fit(&asset, None, &FitOptions::default())?)
        .map_err(|e| rigkit::Error::invalid(a.model.clone(), e.to_string()))?;
    let sim = SimSettings::default();
    let report = walk(
        &desc,
        &asset.skeleton,
        &gait,
        &sim,
        &pushes,
        a.seconds,
        Some(30.0),
    )?;
    let clip = frames_to_clip("walk", &asset.skeleton, &report.frames)?;
    asset.clips = vec![clip];
    rigkit::io::save(&a.out, &asset, Some(0), 1.0 / 30.0)?;
    if let Some(p) = &a.plot {
        plot(p, &report.frames, &pushes)?;
    }
    if let Some(p) = &a.report {
        let text = serde_json::to_string_pretty(&report)?;
        rigkit_physics::description::write_atomic(p, text.as_bytes())
            .map_err(|e| rigkit::Error::io(p, e))?;
    }
    println!(
        "'{}' walked {:.2} s: {:.2} m forwards, mean speed {:.2} m/s after 2 s, {} steps ({:.2} s each), sideways drift {:.2} m, {} push(es) -> {}",
        gait.name,
        report.seconds,
        report.distance,
        report.mean_speed,
        report.steps,
        report.mean_step_seconds,
        report.drift,
        report.pushes,
        a.out.display()
    );
    if let Some(t) = report.fell_at {
        return Err(rigkit::Error::invalid(
            a.model.clone(),
            format!(
                "the walker FELL at {t:.2} s ({}); the motion up to the fall is in {}",
                report.fall_reason.as_deref().unwrap_or("?"),
                a.out.display()
            ),
        )
        .into());
    }
    Ok(())
}

fn load_gait(path: &std::path::Path) -> Result<Gait, rigkit::Error> {
    let text = std::fs::read_to_string(path).map_err(|e| rigkit::Error::io(path, e))?;
    let gait: Gait = serde_json::from_str(&text)
        .map_err(|e| rigkit::Error::format(path.display().to_string(), "gait", e.to_string()))?;
    gait.validate(&path.display().to_string())?;
    Ok(gait)
}
