//! `rigkit view [FILE]`: serves the embedded web viewer and the one file named on the command
//! line over HTTP, on 127.0.0.1 unless `--host` says otherwise.
//!
//! Requests are answered from a fixed table (the viewer's embedded files and `/model/<name>`);
//! no URL is ever mapped onto the file system, so `..`, encoded separators, absolute paths and
//! symbolic links cannot reach anything else: whatever is not in the table is a 404.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use tiny_http::{Header, Method, Request, Response, Server};

use super::CmdResult;

mod embedded {
    include!(concat!(env!("OUT_DIR"), "/viewer_files.rs"));
}

#[derive(clap::Args)]
pub struct Args {
    /// glTF/GLB or BVH file to open in the viewer.
    file: Option<PathBuf>,
    /// TCP port (0 picks a free one).
    #[arg(long, default_value_t = 8765)]
    port: u16,
    /// Address to listen on. The default keeps the server on this machine.
    #[arg(long, default_value = "127.0.0.1")]
    host: String,
}

const FALLBACK: &str = "<!doctype html><title>rigkit viewer</title><h1>The viewer is not built</h1>\
<p>This rigkit binary was built without <code>viewer/dist</code>. Run <code>make viewer</code> \
(needs npm and wasm-bindgen-cli), then rebuild rigkit.</p>";

pub fn run(args: Args) -> CmdResult {
    let model = match &args.file {
        Some(path) => {
            let meta = std::fs::metadata(path).map_err(|e| rigkit::Error::io(path, e))?;
            if !meta.is_file() {
                return Err(rigkit::Error::invalid(path.display().to_string(), "is not a regular file").into());
            }
            let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
            Some((format!("/model/{}", encode(&name)), path.clone()))
        }
        None => None,
    };
    let server = Server::http((args.host.as_str(), args.port))
        .map_err(|e| rigkit::Error::invalid(format!("address {}:{}", args.host, args.port), e.to_string()))?;
    let addr = server.server_addr().to_ip().ok_or("the server has no IP address")?;
    let query = model
        .as_ref()
        .map(|(url, _)| format!("?file={}", &url[1..]))
        .unwrap_or_default();
    let mut out = std::io::stdout();
    writeln!(out, "rigkit view: serving http://{addr}/{query} (Ctrl-C stops)")?;
    out.flush()?;
    for request in server.incoming_requests() {
        let _ = answer(request, model.as_ref());
    }
    Ok(())
}

fn answer(request: Request, model: Option<&(String, PathBuf)>) -> std::io::Result<()> {
    if !matches!(request.method(), Method::Get | Method::Head) {
        return request.respond(Response::from_string("method not allowed").with_status_code(405));
    }
    let path = request.url().split(['?', '#']).next().unwrap_or("").to_string();
    match lookup(&path, model) {
        Some((bytes, kind)) => {
            let mut response = Response::from_data(bytes);
            for (name, value) in [
                ("Content-Type", kind),
                ("Cache-Control", "no-store"),
                ("X-Content-Type-Options", "nosniff"),
            ] {
                if let Ok(h) = Header::from_bytes(name, value) {
                    response.add_header(h);
                }
            }
            request.respond(response)
        }
        None => request.respond(Response::from_string("not found").with_status_code(404)),
    }
}

/// The bytes and media type for a request path, from the fixed table only (a model file that
/// can no longer be read is a 404 too).
fn lookup(path: &str, model: Option<&(String, PathBuf)>) -> Option<(Vec<u8>, &'static str)> {
    if let Some((url, file)) = model {
        if path == url {
            return std::fs::read(file).ok().map(|b| (b, media_type(file)));
        }
    }
    let key = if path == "/" { "index.html" } else { path.strip_prefix('/')? };
    if embedded::FILES.is_empty() && key == "index.html" {
        return Some((FALLBACK.as_bytes().to_vec(), "text/html; charset=utf-8"));
    }
    let (name, bytes) = embedded::FILES.iter().find(|(name, _)| *name == key)?;
    Some((bytes.to_vec(), media_type(Path::new(name))))
}

fn media_type(path: &Path) -> &'static str {
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("html") => "text/html; charset=utf-8",
        Some("js" | "mjs") => "text/javascript; charset=utf-8",
        Some("css") => "text/css; charset=utf-8",
        Some("wasm") => "application/wasm",
        Some("json") => "application/json",
        Some("svg") => "image/svg+xml",
        Some("png") => "image/png",
        Some("glb") => "model/gltf-binary",
        Some("gltf") => "model/gltf+json",
        _ => "application/octet-stream",
    }
}

/// Percent-encodes every byte of a file name outside `[A-Za-z0-9._-]`, so that the URL is plain.
fn encode(name: &str) -> String {
    name.bytes()
        .map(|b| match b {
            b'A'..=b'Z' | b'a'..=b'z' | b'0'..=b'9' | b'.' | b'_' | b'-' => (b as char).to_string(),
            _ => format!("%{b:02X}"),
        })
        .collect()
}
