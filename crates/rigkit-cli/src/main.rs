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
    /// World positions of every joint at one time or frame of a clip, as JSON.
    Fk(cmd::fk::Args),
    /// Blend or crossfade clips of one file into a new clip, written as BVH or JSON.
    Blend(cmd::blend::Args),
    /// PNG of a joint's curves before and after key reduction or root-motion extraction.
    Curves(cmd::curves::Args),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Info(args) => cmd::info::run(args),
        Command::Fk(args) => cmd::fk::run(args),
        Command::Blend(args) => cmd::blend::run(args),
        Command::Curves(args) => cmd::curves::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("rigkit: error: {e}");
            ExitCode::FAILURE
        }
    }
}
