//! `rigkit view`: the server answers only its own files and the one named on the command line,
//! and listens on 127.0.0.1 unless `--host` says otherwise. Requests go over raw TCP so that the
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
    let addr = line.split("http://").nth(1).unwrap().split('/').next().unwrap().to_string();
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
    assert!(String::from_utf8_lossy(&body).contains("<"), "index is HTML");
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
        assert!(!body.windows(6).any(|w| w == b"secret"), "{target} leaked the secret");
    }
    let _ = std::fs::remove_dir_all(&dir);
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
        assert_eq!(listening_address(port(&server.addr)).as_deref(), Some("0100007F"));
    }
    // Without a file the index is still served, and /model/ names nothing.
    assert_eq!(get(&server.addr, "/").0, 200);
    assert_eq!(get(&server.addr, "/model/").0, 404);

    let any = serve(&["--host", "0.0.0.0"]);
    assert!(any.addr.starts_with("0.0.0.0:"), "{}", any.addr);
    if Path::new("/proc/net/tcp").exists() {
        assert_eq!(listening_address(port(&any.addr)).as_deref(), Some("00000000"));
    }
}

#[test]
fn a_missing_file_is_an_error_not_a_server() {
    let out = Command::new(env!("CARGO_BIN_EXE_rigkit"))
        .args(["view", "/nonexistent/x.glb"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("rigkit: error:"));
}
