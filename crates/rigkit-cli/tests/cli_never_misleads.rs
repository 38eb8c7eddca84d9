//! Issue 27 point 4, "a command never misleads": each test here failed before its fix. Errors are
//! `rigkit: FILE: ELEMENT: problem` with exit 1, refused requests leave no output file, and clip
//! names are found in any case with a "did you mean".

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn repo(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel)
}

fn cylinder() -> PathBuf {
    repo("reference/blender/cylinder_twist.glb")
}

fn bvh() -> PathBuf {
    repo("reference/bvhio/synthetic.bvh")
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("rigkit-never-misleads-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    let _ = std::fs::remove_file(&p);
    p
}

fn rigkit(args: &[&dyn AsRef<std::ffi::OsStr>]) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_rigkit"));
    for a in args {
        c.arg(a);
    }
    c.output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Exit 1, one `rigkit: ...` line containing every one of `words`, and `out` not written.
fn refused(o: &Output, words: &[&str], out: &Path) {
    let e = stderr(o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.starts_with("rigkit: "), "{e}");
    for w in words {
        assert!(e.contains(w), "'{w}' not in: {e}");
    }
    assert!(!out.exists(), "{} was written", out.display());
}

#[test]
fn skin_refuses_a_file_without_a_skinned_mesh() {
    for ext in ["obj", "json"] {
        let out = tmp(&format!("bvh_skin.{ext}"));
        let o = rigkit(&[&"skin", &bvh(), &"--out", &out]);
        refused(&o, &["synthetic.bvh", "no skinned mesh"], &out);
    }
}

#[test]
fn skin_time_needs_a_clip_and_lies_within_it() {
    let out = tmp("time.json");
    let o = rigkit(&[&"skin", &cylinder(), &"--time", &"0.5", &"--out", &out]);
    refused(&o, &["--time 0.5", "--clip"], &out);
    let o = rigkit(&[
        &"skin",
        &cylinder(),
        &"--clip",
        &"0",
        &"--time",
        &"1000",
        &"--out",
        &out,
    ]);
    refused(&o, &["--time 1000", "bend_twist", "runs from"], &out);
    // Inside the range: the time recorded is the time given.
    let o = rigkit(&[
        &"skin",
        &cylinder(),
        &"--clip",
        &"0",
        &"--time",
        &"0.25",
        &"--out",
        &out,
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(doc["time"].as_f64(), Some(0.25));
}

#[test]
fn clip_names_are_found_in_any_case_with_did_you_mean() {
    let cyl = cylinder();
    let json = tmp("clip.json");
    let png = tmp("clip.png");
    let bvh_out = tmp("clip.bvh");
    let ik: [&dyn AsRef<std::ffi::OsStr>; 8] = [
        &"ik",
        &cyl,
        &"--root",
        &"a",
        &"--end",
        &"b",
        &"--target",
        &"0,1,0",
    ];
    let cases: Vec<(Vec<&dyn AsRef<std::ffi::OsStr>>, &Path)> = vec![
        (vec![&"skin", &cyl, &"--out", &json], &json),
        (vec![&"fk", &cyl, &"--out", &json], &json),
        (
            ik.iter()
                .copied()
                .chain([&"--out" as _, &json as _])
                .collect(),
            &json,
        ),
        (
            vec![
                &"curves",
                &cyl,
                &"--joint",
                &"0",
                &"--op",
                &"root-motion",
                &"--out",
                &png,
            ],
            &png,
        ),
        (
            vec![&"blend", &cyl, &"--clip", &"bend_twist", &"--out", &bvh_out],
            &bvh_out,
        ),
    ];
    for (args, out) in cases {
        let mut a = args.clone();
        a.extend([&"--clip" as &dyn AsRef<std::ffi::OsStr>, &"bend_twst"]);
        let o = rigkit(&a);
        refused(&o, &["clip 'bend_twst'", "did you mean 'bend_twist'"], out);
    }
    // Upper case finds the clip.
    let o = rigkit(&[&"fk", &cyl, &"--clip", &"BEND_TWIST", &"--out", &json]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(json.exists());
}

#[test]
fn outputs_are_checked_before_work() {
    let cyl = cylinder();
    for (cmd, out) in [("fk", tmp("fk.txt")), ("skin", tmp("skin.png"))] {
        let o = rigkit(&[&cmd, &cyl, &"--out", &out]);
        refused(&o, &["file name", "output must end in"], &out);
    }
    let out = tmp("curves.json");
    let o = rigkit(&[
        &"curves",
        &cyl,
        &"--clip",
        &"0",
        &"--joint",
        &"0",
        &"--op",
        &"root-motion",
        &"--out",
        &out,
    ]);
    refused(&o, &["output must end in .png"], &out);
}

#[test]
fn input_help_names_every_readable_format() {
    for cmd in ["info", "fk", "skin", "ik", "blend", "convert"] {
        let o = rigkit(&[&cmd, &"--help"]);
        let text = String::from_utf8_lossy(&o.stdout);
        for ext in [".gltf", ".glb", ".bvh", ".dae", ".fbx"] {
            assert!(
                text.contains(ext),
                "rigkit {cmd} --help lacks {ext}:\n{text}"
            );
        }
    }
}

#[test]
fn info_joints_prints_the_tree() {
    let o = rigkit(&[&"info", &cylinder(), &"--joints"]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(text.contains("joint tree:"), "{text}");
    assert!(text.contains("(root)"), "{text}");
    assert!(text.contains("skin joint, weighted"), "{text}");
    // A BVH file: joints, no skin.
    let o = rigkit(&[&"info", &bvh(), &"--joints"]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("not in a skin, no weights"), "{text}");
    assert!(!text.contains("skin joint"), "{text}");
}

#[test]
fn view_answers_only_its_own_host_name() {
    use std::io::{BufRead, Read, Write};
    let mut child = Command::new(env!("CARGO_BIN_EXE_rigkit"))
        .args(["view", "--port", "0"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut line = String::new();
    let mut stdout = std::io::BufReader::new(child.stdout.take().unwrap());
    stdout.read_line(&mut line).unwrap();
    let addr = line
        .split("http://")
        .nth(1)
        .unwrap()
        .split('/')
        .next()
        .unwrap()
        .to_string();
    let port = addr.rsplit(':').next().unwrap().to_string();
    let status = |host: &str| -> u16 {
        let mut s = std::net::TcpStream::connect(&addr).unwrap();
        let req = format!("GET / HTTP/1.1\r\nHost: {host}\r\nConnection: close\r\n\r\n");
        s.write_all(req.as_bytes()).unwrap();
        let mut raw = String::new();
        let _ = s.read_to_string(&mut raw);
        raw.split_whitespace().nth(1).unwrap().parse().unwrap()
    };
    let evil = status(&format!("evil.example:{port}"));
    let local = status(&format!("localhost:{port}"));
    let ip = status(&format!("127.0.0.1:{port}"));
    let _ = child.kill();
    let _ = child.wait();
    assert_eq!((evil, local, ip), (403, 200, 200));
}
