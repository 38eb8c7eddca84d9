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
    let split = raw.windows(4).position(|w| w == b"\r\n\r\n").unwrap();
    let head = String::from_utf8_lossy(&raw[..split]).to_string();
    let status = head.split_whitespace().nth(1).unwrap().parse().unwrap();
    (status, raw[split + 4..].to_vec())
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
