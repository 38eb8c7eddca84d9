//! `rigkit batch MANIFEST [--cluster URL] [--workers N] [--resume]` and
//! `rigkit batch convert --to glb|bvh --out DIR [...] INPUTS...`: the front of the Python
//! package's `rigkit.batch` (docs/batch.md). The batch layer (manifest, executors local/Dask/Ray,
//! results table, resume) exists once, in Python, because Dask and Ray are Python; this command
//! runs `PYTHON -m rigkit.batch ARGS...` with the same arguments and exits with its status.
//! PYTHON is `$RIGKIT_PYTHON`, else `python3`.

use std::ffi::OsString;
use std::process::Command;

/// What the CLI parses: nothing; every argument goes to `python -m rigkit.batch`.
#[derive(clap::Args)]
#[command(disable_help_flag = true)]
pub struct Args {
    /// MANIFEST [--cluster URL] [--workers N] [--resume] [--results FILE.csv], or
    /// convert --to glb|bvh --out DIR [--scale S] [...] INPUTS... (`rigkit batch --help` for all).
    #[arg(trailing_var_arg = true, allow_hyphen_values = true, num_args = 0..)]
    args: Vec<OsString>,
}

/// Runs the batch and exits with the status of `python -m rigkit.batch` (1 when any input
/// failed); a missing Python package is reported as every error is, with status 1.
pub fn run(args: Args) -> std::process::ExitCode {
    match status(args) {
        Ok(code) => std::process::ExitCode::from(code),
        Err(e) => {
            eprintln!("rigkit: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}

fn status(args: Args) -> Result<u8, Box<dyn std::error::Error>> {
    let python = std::env::var_os("RIGKIT_PYTHON").unwrap_or_else(|| "python3".into());
    let shown = python.to_string_lossy().into_owned();
    let probe = Command::new(&python)
        .args(["-c", "import rigkit.batch"])
        .output();
    let problem = match &probe {
        Err(e) => Some(format!("cannot run it ({e})")),
        Ok(out) if !out.status.success() => {
            let err = String::from_utf8_lossy(&out.stderr);
            Some(
                err.lines()
                    .last()
                    .unwrap_or("import rigkit.batch failed")
                    .to_string(),
            )
        }
        Ok(_) => None,
    };
    if let Some(problem) = problem {
        return Err(rigkit::Error::invalid(
            format!("batch: {shown}"),
            format!(
                "the rigkit Python package is needed ({problem}); install it with \
                 `pip install ./crates/rigkit-python` (add [dask] or [ray] for clusters), or set \
                 RIGKIT_PYTHON to a python that has it"
            ),
        )
        .into());
    }
    let status = Command::new(&python)
        .args(["-m", "rigkit.batch"])
        .args(&args.args)
        .status()
        .map_err(|e| rigkit::Error::invalid(format!("batch: {shown}"), e.to_string()))?;
    Ok(match status.code() {
        Some(0) => 0,
        Some(c) => u8::try_from(c).unwrap_or(1),
        None => 1, // killed by a signal
    })
}
