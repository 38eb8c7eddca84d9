//! `rigkit physics walk`: the built-in humanoid (or MODEL) walking under SIMBICON (Yin, Loken &
//! van de Panne 2007) with pushes; the motion as a clip (glb) and a PNG of the centre of mass and
//! feet with the pushes drawn. A fall is detected, reported, and makes the command fail.

use std::path::PathBuf;

use rigkit_physics::simbicon::{walk, walker_desc, Gait};
use rigkit_physics::track::frames_to_clip;
use rigkit_physics::{fit, FitOptions, SimSettings};

use super::{check_ext, check_outputs, parse_pushes, plot};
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
    check_outputs(&a.out, a.plot.as_deref(), a.report.as_deref())?;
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
    let pushes = parse_pushes(&a.push)?;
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
        plot(p, &report.frames, &pushes, report.fell_at)?;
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

#[derive(clap::Args)]
pub struct OptimiseArgs {
    /// Target mean speed, m/s.
    #[arg(long, default_value_t = 1.2)]
    speed: f32,
    /// A gait to start from (.json); default: the shipped walk.
    #[arg(long)]
    controller: Option<PathBuf>,
    /// Seconds of each rollout.
    #[arg(long, default_value_t = 10.0)]
    seconds: f32,
    /// CMA-ES generations.
    #[arg(long, default_value_t = 20)]
    generations: usize,
    /// CMA-ES population (default 4 + 3 ln 13 = 11).
    #[arg(long)]
    population: Option<usize>,
    /// Seed of the search.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Also judge each gait by pushed rollouts: this many 350 N × 0.2 s pushes on the torso per
    /// direction (front, back, left, right), each at 3 s + U(0, 0.8 s) drawn from --seed.
    #[arg(long, default_value_t = 0)]
    pushes: usize,
    /// Seconds of each pushed rollout.
    #[arg(long, default_value_t = 6.0)]
    push_seconds: f32,
    /// The optimised gait (.json), for `physics walk --controller`.
    #[arg(long)]
    out: PathBuf,
}

pub fn optimise_cmd(a: OptimiseArgs) -> CmdResult {
    use rigkit_physics::optimise::{optimise, random_pushes, Objective};
    check_ext(&a.out, &["json"], "the preset")?;
    if let Some(p) = &a.controller {
        check_ext(p, &["json"], "the controller")?;
    }
    if !(a.speed.is_finite() && (0.2..=3.0).contains(&a.speed)) {
        return Err(rigkit::Error::invalid(
            "--speed",
            format!("{} is not in [0.2, 3] m/s", a.speed),
        )
        .into());
    }
    if !(a.seconds.is_finite() && (3.0..=120.0).contains(&a.seconds)) {
        return Err(rigkit::Error::invalid(
            "--seconds",
            format!("{} is not in [3, 120]", a.seconds),
        )
        .into());
    }
    if a.generations == 0 || a.generations > 1000 {
        return Err(rigkit::Error::invalid(
            "--generations",
            format!("{} is not in [1, 1000]", a.generations),
        )
        .into());
    }
    if a.population.is_some_and(|p| !(4..=200).contains(&p)) {
        return Err(rigkit::Error::invalid("--population", "must be in [4, 200]").into());
    }
    let base = match &a.controller {
        Some(p) => load_gait(p)?,
        None => Gait::default(),
    };
    let asset = rigkit::procedural::humanoid(Default::default())?.into_asset("procedural");
    let desc = walker_desc(&fit(&asset, None, &FitOptions::default())?)?;
    if a.pushes > 20 {
        return Err(
            rigkit::Error::invalid("--pushes", format!("{} is not in [0, 20]", a.pushes)).into(),
        );
    }
    if !(a.push_seconds.is_finite() && (4.5..=60.0).contains(&a.push_seconds)) {
        return Err(rigkit::Error::invalid(
            "--push-seconds",
            format!(
                "{} is not in [4.5, 60] (the pushes start by 3.8 s)",
                a.push_seconds
            ),
        )
        .into());
    }
    let objective = Objective {
        speed: a.speed,
        seconds: a.seconds,
        pushed: random_pushes(350.0, 0.2, 3.0, 0.8, a.pushes, a.seed),
        push_seconds: a.push_seconds,
    };
    let start = std::time::Instant::now();
    let generations = a.generations;
    let out = optimise(
        &desc,
        &asset.skeleton,
        &base,
        &SimSettings::default(),
        &objective,
        generations,
        a.population,
        a.seed,
        |g, rollouts| {
            let s = start.elapsed().as_secs_f64();
            let flat = rollouts / (1 + objective.pushed.len());
            let pushed = rollouts - flat;
            let simulated = flat as f64 * a.seconds as f64 + pushed as f64 * a.push_seconds as f64;
            eprintln!(
                "generation {:>3}/{generations}  best cost {:.4} (this generation {:.4})  σ {:.3}  {} rollouts ({flat} of {} s flat, {pushed} of {} s pushed), {:.1} rollouts/s, {:.0} simulated s/s",
                g.generation,
                g.best_ever,
                g.best,
                g.sigma,
                rollouts,
                a.seconds,
                a.push_seconds,
                rollouts as f64 / s.max(1e-9),
                simulated / s.max(1e-9)
            );
        },
    )?;
    let text = serde_json::to_string_pretty(&out.gait)?;
    rigkit_physics::description::write_atomic(&a.out, text.as_bytes())
        .map_err(|e| rigkit::Error::io(&a.out, e))?;
    println!(
        "'{}': cost {:.4}, flat-ground speed {:.2} m/s (target {:.2}), {} of {} rollouts fell ({} of {} pushed); {} rollouts in {:.0} s -> {}",
        out.gait.name,
        out.score.cost,
        out.score.speed,
        a.speed,
        out.score.falls,
        1 + objective.pushed.len(),
        out.score.push_falls,
        objective.pushed.len(),
        out.rollouts,
        start.elapsed().as_secs_f64(),
        a.out.display()
    );
    Ok(())
}
