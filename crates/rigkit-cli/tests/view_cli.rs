//! `rigkit view`: the server answers only its own files, the one named on the command line and
//! the files a `.gltf` names by relative URI inside its directory, and listens on 127.0.0.1 unless `--host` says otherwise. Requests go over raw TCP so that the
//! paths reach the server exactly as written (no client-side normalisation).

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::path::Path;
use std::process::{Child, Command, Stdio};

/// The server process, ended when the test ends. Its stdout stays open: a closed pipe would
/// end the server with SIGPIPE at its next print.
struct Served {
    child: Child,
    _stdout: BufReader<std::process::ChildStdout>,
    addr: String,
}

impl Drop for Served {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn serve(args: &[&str]) -> Served {
    let mut child = Command::new(env!("CARGO_BIN_EXE_rigkit"))
        .arg("view")
        .args(args)
        .args(["--port", "0"])
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut line = String::new();
    let mut stdout = BufReader::new(child.stdout.take().unwrap());
    stdout.read_line(&mut line).unwrap();
    let addr = line
        .split("http://")
        .nth(1)
        .unwrap()
        .split('/')
        .next()
        .unwrap()
        .to_string();
    Served {
        child,
        _stdout: stdout,
        addr,
    }
}

/// Status code and body of `GET target` sent verbatim.
fn get(addr: &str, target: &str) -> (u16, Vec<u8>) {
    let mut s = TcpStream::connect(addr.replace("0.0.0.0", "127.0.0.1")).unwrap();
    // One write: a request split over several packets could be answered (and the socket closed)
    // before its last piece arrives, which resets the connection.
    let request = format!("GET {target} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n\r\n");
    s.write_all(request.as_bytes()).unwrap();
    let mut raw = Vec::new();
    s.read_to_end(&mut raw).unwrap();
    response(&raw)
}

/// Status code and body of a raw HTTP/1.1 response; a chunked body (tiny_http sends large ones
/// so) is joined.
fn response(raw: &[u8]) -> (u16, Vec<u8>) {
    let split = raw.windows(4).position(|w| w == b"\r\n\r\n").unwrap();
    let head = String::from_utf8_lossy(&raw[..split]).to_ascii_lowercase();
    let status = head.split_whitespace().nth(1).unwrap().parse().unwrap();
    let mut body = &raw[split + 4..];
    if !head.contains("transfer-encoding: chunked") {
        return (status, body.to_vec());
    }
    let mut joined = Vec::new();
    loop {
        let end = body.windows(2).position(|w| w == b"\r\n").unwrap();
        let size = std::str::from_utf8(&body[..end]).unwrap();
        let size = usize::from_str_radix(size.split(';').next().unwrap().trim(), 16).unwrap();
        if size == 0 {
            return (status, joined);
        }
        joined.extend_from_slice(&body[end + 2..end + 2 + size]);
        body = &body[end + 4 + size..];
    }
}

fn fixture() -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("rigkit-view-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("sub")).unwrap();
    std::fs::write(dir.join("model.bvh"), b"HIERARCHY\n").unwrap();
    std::fs::write(dir.join("secret.txt"), b"secret").unwrap();
    std::fs::write(dir.join("sub/inner.bvh"), b"inner").unwrap();
    #[cfg(unix)]
    std::os::unix::fs::symlink(dir.join("secret.txt"), dir.join("link.bvh")).unwrap();
    dir
}

#[test]
fn serves_the_viewer_and_the_named_file_and_nothing_else() {
    let dir = fixture();
    let server = serve(&[dir.join("model.bvh").to_str().unwrap()]);
    let a = &server.addr;
    let (status, body) = get(a, "/");
    assert_eq!(status, 200);
    assert!(
        String::from_utf8_lossy(&body).contains("<"),
        "index is HTML"
    );
    assert_eq!(get(a, "/model/model.bvh"), (200, b"HIERARCHY\n".to_vec()));
    assert_eq!(get(a, "/model/model.bvh?x=1").0, 200);

    let secret = dir.join("secret.txt");
    let refused = [
        "/model/secret.txt".to_string(),
        "/model/link.bvh".into(),
        "/model/sub/inner.bvh".into(),
        "/model/../secret.txt".into(),
        "/../secret.txt".into(),
        "/model/%2e%2e/secret.txt".into(),
        "/%2e%2e/%2e%2e/etc/passwd".into(),
        "/model%2fmodel.bvh".into(),
        "/model/..%2fsecret.txt".into(),
        "/..%2f..%2f..%2fetc%2fpasswd".into(),
        "/%2fetc%2fpasswd".into(),
        "//etc/passwd".into(),
        "/etc/passwd".into(),
        secret.display().to_string(),
        format!("/{}", secret.display()),
        format!("http://{a}{}", secret.display()),
        "/index.html/../../secret.txt".into(),
        "/.%2e/secret.txt".into(),
    ];
    for target in &refused {
        let (status, body) = get(a, target);
        assert_eq!(status, 404, "{target} must be refused");
        assert!(
            !body.windows(6).any(|w| w == b"secret"),
            "{target} leaked the secret"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A `.gltf` whose buffers and images name files by URI: some inside its directory, some that
/// try to get out (`..`, absolute, a symbolic link out), a `data:` URI; plus files beside it
/// that it does not name.
fn split_fixture() -> std::path::PathBuf {
    let root = std::env::temp_dir().join(format!("rigkit-view-split-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    let dir = root.join("model");
    std::fs::create_dir_all(dir.join("sub")).unwrap();
    std::fs::write(root.join("secret.bin"), b"secret outside").unwrap();
    std::fs::write(dir.join("mesh.bin"), b"mesh bytes").unwrap();
    std::fs::write(dir.join("two words.bin"), b"two words").unwrap();
    std::fs::write(dir.join("sub/deep.bin"), b"deep bytes").unwrap();
    std::fs::write(dir.join("tex.png"), b"png bytes").unwrap();
    std::fs::write(dir.join("unnamed.bin"), b"secret unnamed").unwrap();
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink(root.join("secret.bin"), dir.join("out.bin")).unwrap();
        std::os::unix::fs::symlink(&root, dir.join("up")).unwrap();
        std::os::unix::fs::symlink(dir.join("mesh.bin"), dir.join("alias.bin")).unwrap();
    }
    let abs = root.join("secret.bin");
    let gltf = serde_json::json!({
        "asset": {"version": "2.0"},
        "buffers": [
            {"uri": "mesh.bin", "byteLength": 10},
            {"uri": "sub/../two%20words.bin", "byteLength": 9},
            {"uri": "./sub/deep.bin", "byteLength": 10},
            {"uri": "../secret.bin", "byteLength": 14},
            {"uri": "sub/../../secret.bin", "byteLength": 14},
            {"uri": "%2E%2E/secret.bin", "byteLength": 14},
            {"uri": abs.display().to_string(), "byteLength": 14},
            {"uri": format!("file://{}", abs.display()), "byteLength": 14},
            {"uri": "out.bin", "byteLength": 14},
            {"uri": "up/secret.bin", "byteLength": 14},
            {"uri": "alias.bin", "byteLength": 10},
            {"uri": "data:application/octet-stream;base64,AAAA", "byteLength": 3}
        ],
        "images": [{"uri": "tex.png"}]
    });
    std::fs::write(dir.join("scene.gltf"), serde_json::to_vec(&gltf).unwrap()).unwrap();
    root
}

#[test]
fn serves_the_files_a_gltf_names_inside_its_directory_only() {
    let root = split_fixture();
    let server = serve(&[root.join("model/scene.gltf").to_str().unwrap()]);
    let a = &server.addr;
    assert_eq!(get(a, "/model/scene.gltf").0, 200);
    // What a browser requests for each URI, resolved against /model/scene.gltf.
    assert_eq!(get(a, "/model/mesh.bin"), (200, b"mesh bytes".to_vec()));
    assert_eq!(
        get(a, "/model/two%20words.bin"),
        (200, b"two words".to_vec())
    );
    assert_eq!(get(a, "/model/sub/deep.bin"), (200, b"deep bytes".to_vec()));
    assert_eq!(get(a, "/model/tex.png"), (200, b"png bytes".to_vec()));
    #[cfg(unix)]
    assert_eq!(
        get(a, "/model/alias.bin"),
        (200, b"mesh bytes".to_vec()),
        "a link that stays inside"
    );

    let abs = root.join("secret.bin");
    let refused = [
        "/secret.bin".to_string(),
        "/model/../secret.bin".into(),
        "/model/%2e%2e/secret.bin".into(),
        "/model/..%2fsecret.bin".into(),
        "/model/sub/../../secret.bin".into(),
        "/model/out.bin".into(),
        "/model/up/secret.bin".into(),
        "/model/unnamed.bin".into(),
        "/model/sub/".into(),
        "/model/".into(),
        format!("/model{}", abs.display()),
        format!("/model/{}", abs.display()),
        format!("/model/file://{}", abs.display()),
        abs.display().to_string(),
    ];
    for target in &refused {
        let (status, body) = get(a, target);
        assert_eq!(status, 404, "{target} must be refused");
        assert!(
            !body.windows(6).any(|w| w == b"secret"),
            "{target} leaked a file"
        );
    }
    let _ = std::fs::remove_dir_all(&root);
}

/// Local address of the listening TCP socket on `port`, from the kernel's table (hex, as there).
fn listening_address(port: u16) -> Option<String> {
    let table = std::fs::read_to_string("/proc/net/tcp").ok()?;
    table.lines().skip(1).find_map(|line| {
        let f: Vec<&str> = line.split_whitespace().collect();
        let (ip, p) = f.get(1)?.split_once(':')?;
        (u16::from_str_radix(p, 16).ok()? == port && f.get(3)? == &"0A").then(|| ip.to_string())
    })
}

fn port(addr: &str) -> u16 {
    addr.rsplit(':').next().unwrap().parse().unwrap()
}

#[test]
fn listens_on_loopback_by_default_and_where_host_says() {
    let server = serve(&[]);
    assert!(server.addr.starts_with("127.0.0.1:"), "{}", server.addr);
    if Path::new("/proc/net/tcp").exists() {
        assert_eq!(
            listening_address(port(&server.addr)).as_deref(),
            Some("0100007F")
        );
    }
    // Without a file the index is still served, and /model/ names nothing.
    assert_eq!(get(&server.addr, "/").0, 200);
    assert_eq!(get(&server.addr, "/model/").0, 404);

    let any = serve(&["--host", "0.0.0.0"]);
    assert!(any.addr.starts_with("0.0.0.0:"), "{}", any.addr);
    if Path::new("/proc/net/tcp").exists() {
        assert_eq!(
            listening_address(port(&any.addr)).as_deref(),
            Some("00000000")
        );
    }
}

#[test]
fn a_missing_file_is_an_error_not_a_server() {
    let out = Command::new(env!("CARGO_BIN_EXE_rigkit"))
        .args(["view", "/nonexistent/x.glb"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).starts_with("rigkit: "));
}

/// Status code and body of `POST target` with `headers` (each `Name: value`) and `body`.
fn post(addr: &str, target: &str, headers: &[&str], body: &[u8]) -> (u16, Vec<u8>) {
    let mut s = TcpStream::connect(addr.replace("0.0.0.0", "127.0.0.1")).unwrap();
    let mut request = format!(
        "POST {target} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\nContent-Length: {}\r\n",
        body.len()
    );
    for h in headers {
        request.push_str(h);
        request.push_str("\r\n");
    }
    request.push_str("\r\n");
    let mut bytes = request.into_bytes();
    bytes.extend_from_slice(body);
    s.write_all(&bytes).unwrap();
    let mut raw = Vec::new();
    s.read_to_end(&mut raw).unwrap();
    response(&raw)
}

/// The shared data file `relative`, or None (SKIP) where the data is absent outside CI.
fn shared(relative: &str) -> Option<std::path::PathBuf> {
    let dir = match std::env::var_os("RIGKIT_DATA") {
        Some(d) => std::path::PathBuf::from(d),
        None => Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data"),
    };
    if dir.is_dir() {
        return Some(dir.join(relative));
    }
    assert!(
        std::env::var("CI").map_or(true, |v| v != "true"),
        "RIGKIT_DATA {} is missing and CI=true requires it",
        dir.display()
    );
    println!("SKIP: no data folder at {}", dir.display());
    None
}

/// `rigkit view x.fbx` serves the GLB `rigkit convert x.fbx x.glb` writes (byte for byte), and
/// `POST /convert/fbx` (what the page does with a dropped `.fbx`) answers the same bytes, or
/// rigkit's error naming the file; without its header the request is refused.
#[test]
fn converts_fbx_to_the_glb_convert_writes() {
    let Some(fbx) = shared("fbx/assimp_animation_with_skeleton_fbx7400_binary.fbx") else {
        return;
    };
    let dir = std::env::temp_dir().join(format!("rigkit-view-fbx-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let glb = dir.join("converted.glb");
    let out = Command::new(env!("CARGO_BIN_EXE_rigkit"))
        .args(["convert", fbx.to_str().unwrap(), glb.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let expected = std::fs::read(&glb).unwrap();
    assert_eq!(&expected[..4], b"glTF");

    let server = serve(&[fbx.to_str().unwrap()]);
    let a = &server.addr;
    let name = fbx.file_name().unwrap().to_str().unwrap();
    assert_eq!(
        get(a, &format!("/model/{name}.glb")),
        (200, expected.clone())
    );
    assert_eq!(
        get(a, &format!("/model/{name}")).0,
        404,
        "the FBX itself is not served"
    );

    let bytes = std::fs::read(&fbx).unwrap();
    let mark = "X-Rigkit-Convert: fbx";
    let target = format!("/convert/fbx?name={name}");
    assert_eq!(post(a, &target, &[mark], &bytes), (200, expected));
    assert_eq!(
        post(a, &target, &[], &bytes).0,
        403,
        "no header, no conversion"
    );
    let (status, body) = post(
        a,
        "/convert/fbx?name=bad%20one.fbx",
        &[mark],
        b"Kaydara FBX",
    );
    let body = String::from_utf8_lossy(&body).to_string();
    assert_eq!(status, 422, "{body}");
    assert!(body.starts_with("bad one.fbx: "), "{body}");
    let (status, body) = post(a, "/convert/fbx?name=x.glb", &[mark], &bytes);
    assert_eq!(status, 422);
    assert!(String::from_utf8_lossy(&body).starts_with("x.glb: file name: "));
    assert_eq!(get(a, "/convert/fbx").0, 404, "conversion is POST only");

    // A broken .fbx on the command line is an error, not a server.
    let broken = dir.join("broken.fbx");
    std::fs::write(&broken, b"Kaydara FBX Binary  \0\x1a\0").unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_rigkit"))
        .args(["view", broken.to_str().unwrap(), "--port", "0"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.starts_with("rigkit: ") && stderr.contains("broken.fbx"),
        "{stderr}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// `rigkit view procedural --physics ragdoll` serves the motion `rigkit physics ragdoll` writes
/// (byte for byte), lists the bones that have a body, and `POST /physics/push` (what a click in
/// the page sends) answers the motion `rigkit physics ragdoll --push` writes for the same push;
/// a bone without a body is refused with the push and the bone named, as is a request without
/// its header.
#[test]
fn physics_pushes_simulate_again_as_the_cli_does() {
    let dir = std::env::temp_dir().join(format!("rigkit-view-physics-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cli = |name: &str, push: Option<&str>| {
        let out_file = dir.join(name);
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_rigkit"));
        cmd.args(["physics", "ragdoll", "procedural", "--seconds", "1.5"])
            .args(["--out", out_file.to_str().unwrap()]);
        if let Some(p) = push {
            cmd.args(["--push", p]);
        }
        let out = cmd.output().unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        std::fs::read(&out_file).unwrap()
    };
    let server = serve(&["procedural", "--physics", "ragdoll", "--seconds", "1.5"]);
    let a = &server.addr;
    let unpushed = cli("still.glb", None);
    assert_eq!(
        get(a, "/model/procedural.physics.glb"),
        (200, unpushed.clone())
    );

    let (status, body) = get(a, "/physics/bones");
    assert_eq!(status, 200);
    let bones: serde_json::Value = serde_json::from_slice(&body).unwrap();
    let bones: Vec<&str> = bones["bones"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| b.as_str().unwrap())
        .collect();
    assert!(bones.len() >= 10, "{bones:?}");
    let bone = bones[1];

    let mark = "X-Rigkit-Physics: push";
    let request = |bone: &str, newtons: f32| {
        format!(
            r#"{{"pushes": [{{"bone": "{bone}", "direction": [0, 0, 1], "at": 0.3, "newtons": {newtons}, "seconds": 0.2}}]}}"#
        )
    };
    let pushed = cli("pushed.glb", Some(&format!("600N@0.3s:front,0.2s,{bone}")));
    assert_ne!(pushed, unpushed);
    assert_eq!(
        post(a, "/physics/push", &[mark], request(bone, 600.0).as_bytes()),
        (200, pushed)
    );

    let (status, body) = post(
        a,
        "/physics/push",
        &[mark],
        request("NoSuchBone", 600.0).as_bytes(),
    );
    let body = String::from_utf8_lossy(&body).to_string();
    assert_eq!(status, 422, "{body}");
    assert!(
        body.contains("pushes[0] bone 'NoSuchBone'") && body.contains("no body of the ragdoll"),
        "{body}"
    );
    let (status, body) = post(a, "/physics/push", &[mark], request(bone, -5.0).as_bytes());
    let body = String::from_utf8_lossy(&body).to_string();
    assert_eq!(status, 422, "{body}");
    assert!(body.contains("pushes[0] newtons"), "{body}");
    let (status, body) = post(a, "/physics/push", &[mark], b"{\"pushes\": 3}");
    assert_eq!(status, 422, "{}", String::from_utf8_lossy(&body));
    assert!(String::from_utf8_lossy(&body).starts_with("push request: "));
    assert_eq!(
        post(a, "/physics/push", &[], request(bone, 600.0).as_bytes()).0,
        403,
        "no header, no simulation"
    );
    // Without --physics there is no push endpoint.
    let plain = serve(&[]);
    assert_eq!(post(&plain.addr, "/physics/push", &[mark], b"{}").0, 405);
    let _ = std::fs::remove_dir_all(&dir);
}
