//! `rigkit`: the command-line front of the rigkit library. No algorithm lives here: each
//! subcommand parses its arguments, calls the library and writes what it returns.

mod cmd;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Character animation from the command line: inspect, sample, skin and benchmark.
#[derive(Parser)]
#[command(name = "rigkit", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Skins, joints, meshes and clips of a glTF/GLB or BVH file.
    Info(cmd::info::Args),
    /// Runs a crowd scenario: trajectories (CSV), metrics (JSON), a picture (PNG).
    Crowd(cmd::crowd::Args),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Info(args) => cmd::info::run(args),
        Command::Crowd(args) => cmd::crowd::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("rigkit: error: {e}");
            ExitCode::FAILURE
        }
    }
}
