//! `rigkit`: the command-line front of the rigkit library. No algorithm lives here: each
//! subcommand parses its arguments, calls the library and writes what it returns.

mod cmd;
mod plot;
mod render;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Character animation from the command line: inspect, sample, skin and benchmark.
#[derive(Parser)]
#[command(name = "rigkit", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// FBX only: metres per file unit, instead of the file's UnitScaleFactor (0.01 = centimetres).
    #[arg(long, global = true, value_name = "METRES")]
    units: Option<f32>,
    /// FBX only: the file's up axis (y or z), instead of the file's UpAxis.
    #[arg(long, global = true, value_name = "AXIS")]
    up: Option<rigkit::io::fbx::UpAxis>,
    /// Load clips compressed, playback only, within this error in metres, measured on points
    /// --clip-shell from each joint (ACL's metric; 0.0001 = ACL's default 0.01 cm). Without it
    /// clips keep the file's keys exactly. BVH files need --scale (file units to metres).
    #[arg(long, global = true, value_name = "METRES")]
    clip_error: Option<f32>,
    /// Distance from each joint of the points where --clip-error is measured, metres (a skinned
    /// vertex's distance from its bone; ACL's default 3 cm).
    #[arg(long, global = true, value_name = "METRES", default_value_t = 0.03)]
    clip_shell: f32,
}

#[derive(Subcommand)]
enum Command {
    /// Skins, joints, meshes and clips of a glTF/GLB, BVH, Collada or FBX file.
    Info(cmd::info::Args),
    /// Build a procedural character, walk it, skin it with LBS and DQS, write meshes and pictures.
    Demo(cmd::demo::Args),
    /// World positions of every joint at one time or frame of a clip, as JSON.
    Fk(cmd::fk::Args),
    /// Deformed vertices of every skinned mesh at a time of a clip, as JSON or OBJ.
    Skin(cmd::skin::Args),
    /// Convert any readable file to glTF (.glb/.gltf) or BVH.
    Convert(cmd::convert::Args),
    /// Move a clip onto another character (joint mapping, rest-pose alignment, scaled root).
    Retarget(cmd::retarget::Args),
    /// Times skinning, FK and sampling against issue 2's targets and prints a table.
    Bench(cmd::bench::Args),
    /// Inverse kinematics on one chain of a model's pose; writes the solved pose and error as JSON.
    Ik(cmd::ik::Args),
    /// PNG comparing the IK solvers' error per iteration on a reference chain.
    IkPlot(cmd::ik_plot::Args),
    /// Blend or crossfade clips of one file into a new clip, written as BVH or JSON.
    Blend(cmd::blend::Args),
    /// PNG of a joint's curves before and after key reduction or root-motion extraction.
    Curves(cmd::curves::Args),
    /// Runs a crowd scenario: trajectories (CSV), metrics (JSON), a picture (PNG).
    Crowd(cmd::crowd::Args),
    /// The animator's principles on a clip: cartoon filter, squash, jiggle, exaggerate, retime, arcs.
    Expressive(cmd::expressive::Args),
    /// Poses a chain so that its projection follows a drawn curve (line of action).
    Pose(cmd::pose::Args),
    /// Ragdolls: fit one to a model (describe), drop and push it (ragdoll), track a clip (track).
    Physics(cmd::physics::Args),
    /// Motion matching and motion graphs: build a database, drive a character by a stick or a path.
    #[command(subcommand_value_name = "db|match|graph")]
    Motion(cmd::motion::Args),
    /// Recompute skin weights (bone heat or distance) of every skinned mesh; write glTF and PNGs.
    Weights(cmd::weights::Args),
    /// Batch processing of many files, locally or on Dask/Ray (runs `python3 -m rigkit.batch`).
    Batch(cmd::batch::Args),
    /// Serves the web viewer (and FILE, if given) on 127.0.0.1 and prints its URL.
    View(cmd::view::Args),
}

fn main() -> ExitCode {
    restore_sigpipe();
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return usage_error(e),
    };
    let _ = cmd::FBX_OPTIONS.set(rigkit::io::fbx::FbxOptions {
        unit_meters: cli.units,
        up: cli.up,
    });
    if let Some(error) = cli.clip_error {
        let positive = |x: f32| x.is_finite() && x > 0.0;
        for (name, x) in [("--clip-error", error), ("--clip-shell", cli.clip_shell)] {
            if !positive(x) {
                eprintln!("rigkit: command line: {name} {x}: must be a positive number of metres");
                return ExitCode::FAILURE;
            }
        }
        let _ = cmd::CLIP_ERROR.set((error, cli.clip_shell));
    }
    let result = match cli.command {
        Command::Info(args) => cmd::info::run(args),
        Command::Demo(args) => cmd::demo::run(args),
        Command::Fk(args) => cmd::fk::run(args),
        Command::Skin(args) => cmd::skin::run(args),
        Command::Convert(args) => cmd::convert::run(args),
        Command::Retarget(args) => cmd::retarget::run(args),
        Command::Bench(args) => cmd::bench::run(args),
        Command::Ik(args) => cmd::ik::run(args),
        Command::IkPlot(args) => cmd::ik_plot::run(args),
        Command::Blend(args) => cmd::blend::run(args),
        Command::Curves(args) => cmd::curves::run(args),
        Command::Crowd(args) => cmd::crowd::run(args),
        Command::Motion(args) => cmd::motion::run(args),
        Command::View(args) => cmd::view::run(args),
        Command::Expressive(args) => cmd::expressive::run(args),
        Command::Pose(args) => cmd::pose::run(args),
        Command::Physics(args) => cmd::physics::run(args),
        Command::Weights(args) => cmd::weights::run(args),
        Command::Batch(args) => return cmd::batch::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("rigkit: {e}");
            ExitCode::FAILURE
        }
    }
}

/// Help and version go to standard output (exit 0); any other parse failure is a usage error,
/// printed as every error is (`rigkit: command line: ELEMENT: problem`) with exit 1.
fn usage_error(e: clap::Error) -> ExitCode {
    use clap::error::ErrorKind;
    if matches!(
        e.kind(),
        ErrorKind::DisplayHelp
            | ErrorKind::DisplayVersion
            | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
    ) {
        let _ = e.print();
        return if e.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand {
            ExitCode::FAILURE
        } else {
            ExitCode::SUCCESS
        };
    }
    let text = e.render().to_string();
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    let first = lines
        .next()
        .unwrap_or("invalid arguments")
        .trim_start_matches("error: ")
        .to_string();
    let element = match e.get(clap::error::ContextKind::InvalidArg) {
        Some(clap::error::ContextValue::String(a)) => a.clone(),
        _ => "arguments".to_string(),
    };
    eprintln!("rigkit: command line: {element}: {first}");
    for l in lines.filter(|l| !l.starts_with("For more information")) {
        eprintln!("  {}", l.trim());
    }
    ExitCode::FAILURE
}

/// Rust ignores SIGPIPE, so printing into a closed pipe (`rigkit info x.glb | head`) would panic;
/// restore the default so the process ends quietly, as command-line tools do.
fn restore_sigpipe() {
    #[cfg(unix)]
    // SAFETY: called first thing in main, before any other thread exists.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}
