//! Embeds the built web viewer (`viewer/dist`, made by `make viewer`) into the binary for
//! `rigkit view`. Without a built viewer the binary still builds and `rigkit view` serves a page
//! saying how to build it, so a plain `cargo build` never needs npm.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

fn main() {
    let viewer = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../viewer");
    let dist = viewer.join("dist");
    // A missing path would count as changed on every build: without a dist, watch the viewer
    // folder instead, whose modification time changes when the dist appears.
    let watched = if dist.is_dir() { &dist } else { &viewer };
    println!("cargo:rerun-if-changed={}", watched.display());
    let mut files = Vec::new();
    collect(&dist, &dist, &mut files);
    files.sort();
    if files.is_empty() {
        println!("cargo:warning=viewer/dist is not built: `rigkit view` will serve a page asking for `make viewer`");
    }
    let mut code = String::from(
        "/// The viewer's files: URL path (without the leading `/`) and contents.\npub static FILES: &[(&str, &[u8])] = &[\n",
    );
    for (url, path) in &files {
        let _ = writeln!(
            code,
            "    ({url:?}, include_bytes!({:?})),",
            path.display().to_string()
        );
    }
    code.push_str("];\n");
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR"))
        .join("viewer_files.rs");
    std::fs::write(out, code).expect("OUT_DIR is writable");
}

/// Regular files under `dir` only: symbolic links are skipped, so nothing outside the dist can be
/// embedded through one.
fn collect(root: &Path, dir: &Path, out: &mut Vec<(String, PathBuf)>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let Ok(kind) = entry.file_type() else {
            continue;
        };
        let path = entry.path();
        if kind.is_dir() {
            collect(root, &path, out);
        } else if kind.is_file() {
            let Ok(rel) = path.strip_prefix(root) else {
                continue;
            };
            let url = rel
                .components()
                .map(|c| c.as_os_str().to_string_lossy())
                .collect::<Vec<_>>()
                .join("/");
            let abs = path.canonicalize().unwrap_or(path);
            out.push((url, abs));
        }
    }
}
