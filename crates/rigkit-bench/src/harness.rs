//! Running an anchor's harness (`reference/acl`, `reference/ozz`): one process per call, its
//! standard output returned as text.

use std::path::Path;
use std::process::Command;

/// Runs `harness WORKLOADS ARGS...` and returns what it printed. `what` names the harness in
/// the errors (`"ACL harness"`): `HARNESS: cannot run the WHAT: ...` when it does not start,
/// `HARNESS: WHAT: STATUS STDERR` when it fails.
pub fn output(
    harness: &Path,
    workloads: &Path,
    args: &[String],
    what: &str,
) -> std::result::Result<String, String> {
    let shown = harness.display();
    let out = Command::new(harness)
        .arg(workloads)
        .args(args)
        .output()
        .map_err(|e| format!("{shown}: cannot run the {what}: {e}"))?;
    if !out.status.success() {
        return Err(format!(
            "{shown}: {what}: {} {}",
            out.status,
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    Ok(String::from_utf8_lossy(&out.stdout).into_owned())
}
