//! `rigkit skin` end to end on the committed Blender reference cylinder: the JSON layout, the OBJ
//! counts, and errors for bad arguments. (The values are checked against three.js by
//! `make test-threejs` and against Blender by the library's `blender_reference` test.)

use std::path::PathBuf;
use std::process::Command;

fn cylinder() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../reference/blender/cylinder_twist.glb")
}

fn skin(args: &[&str], out: &PathBuf) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_rigkit"))
        .arg("skin")
        .arg(cylinder())
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

#[test]
fn json_and_obj_outputs_have_the_documented_layout() {
    let dir = std::env::temp_dir().join(format!("rigkit-skin-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let json = dir.join("out.json");
    let out = skin(&["--clip", "0", "--time", "0.5", "--method", "dqs"], &json);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&json).unwrap();
    assert!(
        text.starts_with(r#"{"clip":"bend_twist","time":0.5,"method":"dqs","meshes":[{"node":"#),
        "{}",
        &text[..80]
    );
    let doc: serde_json::Value = serde_json::from_str(&text).unwrap();
    let mesh = &doc["meshes"][0];
    assert_eq!(mesh["positions"].as_array().unwrap().len(), 10_000);
    assert_eq!(mesh["normals"].as_array().unwrap().len(), 10_000);
    assert_eq!(
        (mesh["mesh"].as_u64(), mesh["primitive"].as_u64()),
        (Some(0), Some(0))
    );

    // Rest pose: no clip, no time.
    let out = skin(&[], &json);
    assert!(out.status.success());
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert!(doc["clip"].is_null() && doc["time"].is_null() && doc["method"] == "lbs");

    let obj = dir.join("out.obj");
    assert!(skin(&["--clip", "bend_twist", "--method", "rigid"], &obj)
        .status
        .success());
    let text = std::fs::read_to_string(&obj).unwrap();
    let count = |p: &str| text.lines().filter(|l| l.starts_with(p)).count();
    assert_eq!(
        (count("o "), count("v "), count("vn ")),
        (1, 10_000, 10_000)
    );
    assert!(count("f ") > 0);
    let max_index = text
        .lines()
        .filter(|l| l.starts_with("f "))
        .flat_map(|l| l[2..].split([' ', '/']))
        .filter_map(|i| i.parse::<usize>().ok())
        .max();
    assert_eq!(max_index, Some(10_000));

    // Bad arguments are errors with exit status 1, not panics.
    for (args, file, message) in [
        (&["--method", "xyz"][..], "out.json", "xyz"),
        (&["--clip", "nope"][..], "out.json", "clip 'nope'"),
        (&[][..], "out.txt", "output must end in .json or .obj"),
    ] {
        let out = skin(args, &dir.join(file));
        let stderr = String::from_utf8_lossy(&out.stderr);
        // Usage errors too exit 1 (issue 27: one error format, one status).
        assert_eq!(out.status.code(), Some(1), "{stderr}");
        assert!(stderr.contains(message), "{stderr}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
