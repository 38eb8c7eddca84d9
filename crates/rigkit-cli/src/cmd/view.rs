//! `rigkit view [FILE]`: serves the embedded web viewer, the file named on the command line and,
//! for a `.gltf`, the files its buffers and images name by relative URI, over HTTP, on 127.0.0.1
//! unless `--host` says otherwise.
//!
//! Requests are answered from a fixed table made at start-up (the viewer's embedded files,
//! `/model/<name>` and `/model/<URI>` for each relative URI of the `.gltf`); no other URL is
//! ever mapped onto the file system. A URI is served only if, with dot segments removed, it
//! stays inside the `.gltf`'s directory, and its file, with symbolic links resolved, does too;
//! whatever is not in the table is a 404.
//!
//! FBX: the WebAssembly viewer has no FBX reader (ufbx is C, and the wasm32 build has no C
//! toolchain), so this server reads it. A `.fbx` named on the command line is converted to GLB
//! at start-up (its errors end the command) and served from memory as `/model/<name>.glb`; a
//! `.fbx` dropped on the page is sent with `POST /convert/fbx?name=<name>` and answered with the
//! GLB, or with rigkit's error (422). That request must carry `X-Rigkit-Convert: fbx`, which a
//! page from another site cannot send without a CORS preflight, which this server never grants.
//!
//! Physics: with `--physics ragdoll|track` the server simulates FILE's ragdoll as `rigkit physics
//! ragdoll|track` does and serves the motion as `/model/<name>.physics.glb`; `GET /physics/bones`
//! lists the bones that have a body, and `POST /physics/push` (header `X-Rigkit-Physics: push`, a
//! JSON body `{"pushes": [{"bone", "direction": [x, y, z], "at", "newtons", "seconds"}]}`)
//! simulates again with those pushes and answers the new GLB, or rigkit's error (422) naming the
//! push that is wrong. The page sends every push made so far, so the server keeps no state.

use std::io::{Read as _, Write as _};
use std::path::{Path, PathBuf};

use tiny_http::{Header, Method, Request, Response, Server};

use super::CmdResult;

mod embedded {
    include!(concat!(env!("OUT_DIR"), "/viewer_files.rs"));
}

#[derive(clap::Args)]
pub struct Args {
    /// glTF/GLB, BVH or FBX file to open in the viewer (an FBX is converted to GLB first).
    file: Option<PathBuf>,
    /// TCP port (0 picks a free one).
    #[arg(long, default_value_t = 8765)]
    port: u16,
    /// Address to listen on. The default keeps the server on this machine.
    #[arg(long, default_value = "127.0.0.1")]
    host: String,
    /// Simulate FILE's ragdoll (or `procedural`'s) and serve its motion: `ragdoll` drops it from
    /// its rest pose, `track` follows --clip (a push of 500 N or more makes it limp). A click on
    /// the character pushes it: the server simulates again with the push.
    #[arg(long, value_parser = ["ragdoll", "track"])]
    physics: Option<String>,
    /// The clip to track (--physics track), by name or index.
    #[arg(long)]
    clip: Option<String>,
    /// Scale of BVH units to metres (--physics; CMU: 0.056444).
    #[arg(long)]
    bvh_scale: Option<f32>,
    /// Simulated seconds (--physics).
    #[arg(long, default_value_t = 6.0)]
    seconds: f32,
}

const FALLBACK: &str =
    "<!doctype html><title>rigkit viewer</title><h1>The viewer is not built</h1>\
<p>This rigkit binary was built without <code>viewer/dist</code>. Run <code>make viewer</code> \
(needs npm and wasm-bindgen-cli), then rebuild rigkit.</p>";

/// The file named on the command line, its URL, and the files a `.gltf` refers to.
struct Model {
    url: String,
    file: PathBuf,
    /// The `.gltf`'s directory, in which `references` are resolved.
    dir: PathBuf,
    /// Relative URIs of the `.gltf`'s buffers and images, percent-decoded, dot segments removed.
    references: Vec<String>,
    /// For a `.fbx`: the GLB it was converted to at start-up, served instead of the file.
    converted: Option<Vec<u8>>,
}

/// Where the page sends a dropped `.fbx` to have it converted to GLB.
const CONVERT_FBX: &str = "/convert/fbx";

/// The header a conversion request must carry (see the module documentation).
const CONVERT_HEADER: &str = "X-Rigkit-Convert";

/// Where the page sends its pushes to have the motion simulated again, and the header it carries.
const PHYSICS_PUSH: &str = "/physics/push";
const PHYSICS_HEADER: &str = "X-Rigkit-Physics";

/// The largest push request read: 1 MiB.
const MAX_PUSH_BYTES: u64 = 1 << 20;

/// The largest `.fbx` the server converts: 512 MiB.
const MAX_FBX_BYTES: u64 = 512 << 20;

fn is_fbx(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("fbx"))
}

/// An FBX file's bytes as a GLB, through the same conversion as `rigkit convert x.fbx x.glb`,
/// with the command line's `--units` / `--up`.
fn fbx_to_glb(name: &str, bytes: &[u8]) -> Result<Vec<u8>, rigkit::Error> {
    let options = super::FBX_OPTIONS.get().copied().unwrap_or_default();
    let import = rigkit::io::fbx::parse(name, bytes, &options)?;
    rigkit::io::gltf::to_glb(&import.asset)
}

pub fn run(args: Args) -> CmdResult {
    let physics = match (&args.physics, &args.file) {
        (None, _) => None,
        (Some(_), None) => {
            return Err(rigkit::Error::invalid("--physics", "needs a FILE (or procedural)").into())
        }
        (Some(mode), Some(file)) => Some(super::physics::Simulation::for_view(
            &file.display().to_string(),
            args.clip.clone(),
            args.bvh_scale,
            mode == "track",
            args.seconds,
        )?),
    };
    let model = match (&args.file, &physics) {
        (Some(path), Some(sim)) => {
            let name = path
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            let glb = sim.glb(&[])?;
            Some(Model {
                url: format!("/model/{}.physics.glb", encode(&name)),
                file: path.clone(),
                dir: PathBuf::from("."),
                references: Vec::new(),
                converted: Some(glb),
            })
        }
        (Some(path), None) => {
            let meta = std::fs::metadata(path).map_err(|e| rigkit::Error::io(path, e))?;
            if !meta.is_file() {
                return Err(rigkit::Error::invalid(
                    path.display().to_string(),
                    "is not a regular file",
                )
                .into());
            }
            let name = path
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            let dir = match path.parent() {
                Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
                _ => PathBuf::from("."),
            };
            if is_fbx(path) {
                let bytes = std::fs::read(path).map_err(|e| rigkit::Error::io(path, e))?;
                let glb = fbx_to_glb(&path.display().to_string(), &bytes)?;
                Some(Model {
                    url: format!("/model/{}.glb", encode(&name)),
                    file: path.clone(),
                    dir,
                    references: Vec::new(),
                    converted: Some(glb),
                })
            } else {
                Some(Model {
                    url: format!("/model/{}", encode(&name)),
                    file: path.clone(),
                    dir,
                    references: references(path),
                    converted: None,
                })
            }
        }
        (None, _) => None,
    };
    let server = Server::http((args.host.as_str(), args.port)).map_err(|e| {
        rigkit::Error::invalid(
            format!("address {}:{}", args.host, args.port),
            e.to_string(),
        )
    })?;
    let addr = server
        .server_addr()
        .to_ip()
        .ok_or("the server has no IP address")?;
    let query = model
        .as_ref()
        .map(|m| format!("?file={}", &m.url[1..]))
        .unwrap_or_default()
        + if physics.is_some() { "&physics=1" } else { "" };
    let mut out = std::io::stdout();
    writeln!(
        out,
        "rigkit view: serving http://{addr}/{query} (Ctrl-C stops)"
    )?;
    out.flush()?;
    if embedded::FILES.is_empty() {
        eprintln!(
            "rigkit view: the viewer is not built into this binary (run `make viewer`, then \
             rebuild rigkit); the page only says so"
        );
    }
    // DNS rebinding: a page from another site whose name resolves to 127.0.0.1 sends its own
    // host name; only requests naming this server are answered.
    let port = addr.port();
    let allowed = [
        format!("127.0.0.1:{port}"),
        format!("localhost:{port}"),
        format!("{}:{port}", args.host),
    ];
    for request in server.incoming_requests() {
        let host_ok = request
            .headers()
            .iter()
            .find(|h| h.field.equiv("Host"))
            .is_some_and(|h| {
                allowed
                    .iter()
                    .any(|a| a.eq_ignore_ascii_case(h.value.as_str()))
            });
        if !host_ok {
            let _ = request.respond(
                Response::from_string("forbidden: unexpected Host header").with_status_code(403),
            );
            continue;
        }
        let _ = answer(request, model.as_ref(), physics.as_ref());
    }
    Ok(())
}

fn answer(
    request: Request,
    model: Option<&Model>,
    physics: Option<&super::physics::Simulation>,
) -> std::io::Result<()> {
    let path = request
        .url()
        .split(['?', '#'])
        .next()
        .unwrap_or("")
        .to_string();
    if request.method() == &Method::Post && path == CONVERT_FBX {
        return convert(request);
    }
    if let Some(sim) = physics {
        if request.method() == &Method::Post && path == PHYSICS_PUSH {
            return push(request, sim);
        }
        if request.method() == &Method::Get && path == "/physics/bones" {
            let body = serde_json::json!({ "bones": sim.bones() }).to_string();
            let mut r = Response::from_string(body);
            if let Ok(h) = Header::from_bytes("Content-Type", "application/json") {
                r.add_header(h);
            }
            return request.respond(r);
        }
    }
    if !matches!(request.method(), Method::Get | Method::Head) {
        return request.respond(Response::from_string("method not allowed").with_status_code(405));
    }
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
fn lookup(path: &str, model: Option<&Model>) -> Option<(Vec<u8>, &'static str)> {
    if let Some(m) = model {
        if path == m.url {
            if let Some(glb) = &m.converted {
                return Some((glb.clone(), "model/gltf-binary"));
            }
            return std::fs::read(&m.file)
                .ok()
                .map(|b| (b, media_type(&m.file)));
        }
        if let Some(uri) = path
            .strip_prefix("/model/")
            .and_then(rigkit::io::gltf::percent_decode)
        {
            if m.references.contains(&uri) {
                let file = inside(&m.dir, &uri)?;
                return std::fs::read(&file).ok().map(|b| (b, media_type(&file)));
            }
        }
    }
    let key = if path == "/" {
        "index.html"
    } else {
        path.strip_prefix('/')?
    };
    if embedded::FILES.is_empty() && key == "index.html" {
        return Some((FALLBACK.as_bytes().to_vec(), "text/html; charset=utf-8"));
    }
    let (name, bytes) = embedded::FILES.iter().find(|(name, _)| *name == key)?;
    Some((bytes.to_vec(), media_type(Path::new(name))))
}

/// A plain-text answer with `status`: what the POST endpoints say when they refuse.
fn text(status: u16, body: String) -> Response<std::io::Cursor<Vec<u8>>> {
    let mut r = Response::from_string(body).with_status_code(status);
    if let Ok(h) = Header::from_bytes("Content-Type", "text/plain; charset=utf-8") {
        r.add_header(h);
    }
    r
}

/// Whether `request` carries the header `field` with `value` (any case): what a page of another
/// site cannot send without asking, so the POST endpoints require it.
fn carries(request: &Request, field: &'static str, value: &str) -> bool {
    request
        .headers()
        .iter()
        .any(|h| h.field.equiv(field) && h.value.as_str().eq_ignore_ascii_case(value))
}

/// A GLB answer, never cached, with the `extra` headers.
fn glb_response(glb: Vec<u8>, extra: &[(&str, &str)]) -> Response<std::io::Cursor<Vec<u8>>> {
    let mut r = Response::from_data(glb);
    for &(field, value) in [
        ("Content-Type", "model/gltf-binary"),
        ("Cache-Control", "no-store"),
    ]
    .iter()
    .chain(extra)
    {
        if let Ok(h) = Header::from_bytes(field, value) {
            r.add_header(h);
        }
    }
    r
}

/// Answers `POST /convert/fbx?name=NAME`: the body, an FBX file called NAME, as a GLB (200), or
/// rigkit's error naming NAME (422); 403 without the [`CONVERT_HEADER`], 413 beyond
/// [`MAX_FBX_BYTES`].
fn convert(mut request: Request) -> std::io::Result<()> {
    if !carries(&request, CONVERT_HEADER, "fbx") {
        let body = format!("forbidden: a conversion request carries {CONVERT_HEADER}: fbx");
        return request.respond(text(403, body));
    }
    let name = request
        .url()
        .split_once('?')
        .and_then(|(_, q)| q.split('&').find_map(|kv| kv.strip_prefix("name=")))
        .and_then(rigkit::io::gltf::percent_decode)
        .filter(|n| !n.is_empty())
        .unwrap_or_else(|| "dropped.fbx".to_string());
    if !is_fbx(Path::new(&name)) {
        let e = rigkit::Error::format(&name, "file name", "expected a .fbx extension");
        return request.respond(text(422, e.to_string()));
    }
    let mut bytes = Vec::new();
    if let Err(e) = request
        .as_reader()
        .take(MAX_FBX_BYTES + 1)
        .read_to_end(&mut bytes)
    {
        return request.respond(text(400, format!("{name}: request body: {e}")));
    }
    if bytes.len() as u64 > MAX_FBX_BYTES {
        let body = format!("{name}: larger than the {MAX_FBX_BYTES} bytes this server converts");
        return request.respond(text(413, body));
    }
    match fbx_to_glb(&name, &bytes) {
        Ok(glb) => request.respond(glb_response(glb, &[("X-Content-Type-Options", "nosniff")])),
        Err(e) => request.respond(text(422, e.to_string())),
    }
}

/// One push as the page sends it: a force of `newtons` for `seconds` from time `at` on the body
/// of `bone`, along the world `direction`.
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct PagePush {
    bone: String,
    direction: [f32; 3],
    at: f32,
    newtons: f32,
    seconds: f32,
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct PushRequest {
    pushes: Vec<PagePush>,
}

/// The page's pushes checked and made [`Push`]es; errors name the push and its field.
fn page_pushes(
    body: &[u8],
    sim: &super::physics::Simulation,
) -> Result<Vec<rigkit_physics::push::Push>, rigkit::Error> {
    let request: PushRequest = serde_json::from_slice(body)
        .map_err(|e| rigkit::Error::invalid("push request", e.to_string()))?;
    let bones = sim.bones();
    request
        .pushes
        .into_iter()
        .enumerate()
        .map(|(i, p)| {
            let bad = |field: &str, problem: String| {
                Err(rigkit::Error::invalid(
                    format!("pushes[{i}] {field}"),
                    problem,
                ))
            };
            if !bones.contains(&p.bone.as_str()) {
                return bad(
                    &format!("bone '{}'", p.bone),
                    "no body of the ragdoll drives that bone".into(),
                );
            }
            let d = glam::Vec3::from_array(p.direction);
            if !(d.is_finite() && d.length() > 1e-6) {
                return bad("direction", format!("{:?} is not a direction", p.direction));
            }
            if !(p.newtons.is_finite() && p.newtons > 0.0 && p.newtons <= 1e5) {
                return bad("newtons", format!("{} is not in (0, 100000]", p.newtons));
            }
            if !(p.seconds.is_finite() && p.seconds > 0.0 && p.seconds <= 10.0) {
                return bad("seconds", format!("{} is not in (0, 10]", p.seconds));
            }
            if !(p.at.is_finite() && p.at >= 0.0) {
                return bad("at", format!("{} is not a time (s)", p.at));
            }
            Ok(rigkit_physics::push::Push {
                magnitude: p.newtons,
                at: p.at,
                direction: rigkit_physics::push::Direction::Along(p.direction),
                duration: p.seconds,
                bone: Some(p.bone),
            })
        })
        .collect()
}

/// Answers `POST /physics/push`: the motion simulated again with the request's pushes as a GLB
/// (200), or rigkit's error naming the wrong push (422); 403 without the [`PHYSICS_HEADER`].
fn push(mut request: Request, sim: &super::physics::Simulation) -> std::io::Result<()> {
    if !carries(&request, PHYSICS_HEADER, "push") {
        let body = format!("forbidden: a push request carries {PHYSICS_HEADER}: push");
        return request.respond(text(403, body));
    }
    let mut bytes = Vec::new();
    if let Err(e) = request
        .as_reader()
        .take(MAX_PUSH_BYTES + 1)
        .read_to_end(&mut bytes)
    {
        return request.respond(text(400, format!("push request body: {e}")));
    }
    if bytes.len() as u64 > MAX_PUSH_BYTES {
        return request.respond(text(413, "push request: too large".into()));
    }
    match page_pushes(&bytes, sim).and_then(|p| sim.glb(&p)) {
        Ok(glb) => request.respond(glb_response(glb, &[])),
        Err(e) => request.respond(text(422, e.to_string())),
    }
}

/// The relative URIs a `.gltf`'s buffers and images name ([`rigkit::io::gltf::external_uris`]).
/// Anything but a readable `.gltf` names none: the viewer then shows rigkit's error.
fn references(gltf: &Path) -> Vec<String> {
    let is_gltf = gltf
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("gltf"));
    match is_gltf.then(|| std::fs::read(gltf).ok()).flatten() {
        Some(bytes) => rigkit::io::gltf::external_uris(&bytes),
        None => Vec::new(),
    }
}

/// The regular file `dir/uri` with symbolic links resolved, if it is inside `dir` (resolved
/// the same way), checked at each request so that a link changed since start-up cannot lead out.
fn inside(dir: &Path, uri: &str) -> Option<PathBuf> {
    let dir = dir.canonicalize().ok()?;
    let file = dir.join(uri).canonicalize().ok()?;
    (file.starts_with(&dir) && file.is_file()).then_some(file)
}

fn media_type(path: &Path) -> &'static str {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("html") => "text/html; charset=utf-8",
        Some("js" | "mjs") => "text/javascript; charset=utf-8",
        Some("css") => "text/css; charset=utf-8",
        Some("wasm") => "application/wasm",
        Some("json") => "application/json",
        Some("svg") => "image/svg+xml",
        Some("png") => "image/png",
        Some("jpg" | "jpeg") => "image/jpeg",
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
