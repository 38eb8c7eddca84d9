//! `rigkit ik` and `rigkit ik-plot`: the written pose, put through the library's forward
//! kinematics, has the end joint on the target; errors exit with status 1.

#[path = "../../rigkit/tests/common/mod.rs"]
mod common;
mod support;

use support::{rigkit, temp};

use glam::{Affine3A, Quat, Vec3};

#[test]
fn ik_writes_a_pose_that_puts_the_ankle_on_the_target() {
    let Some(path) = common::data_file("bvh/cmu_131_01_start_walk_stop.bvh") else {
        return;
    };
    let file = path.to_str().unwrap();
    let asset = rigkit::io::load(&path, &Default::default()).unwrap();
    let s = &asset.skeleton;
    let hip = s.find("LeftHip").unwrap();
    let ankle = s.find("LeftAnkle").unwrap();
    let rest = rigkit::pose::rest_model_pose(s);
    let target = Vec3::from(rest[hip].translation) + Vec3::new(1.0, -11.0, 4.0);
    let target_arg = format!("{},{},{}", target.x, target.y, target.z);
    for solver in ["two-bone", "fabrik", "sdls"] {
        let out = temp(&format!("{solver}.json"));
        let run = rigkit(&[
            "ik",
            file,
            "--root",
            "LeftHip",
            "--end",
            "LeftAnkle",
            "--target",
            &target_arg,
            "--solver",
            solver,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
        let mut pose = s.rest_pose().to_vec();
        for (t, j) in pose.iter_mut().zip(json["local_pose"].as_array().unwrap()) {
            let r: Vec<f32> = j["rotation"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap() as f32)
                .collect();
            t.rotation = Quat::from_xyzw(r[0], r[1], r[2], r[3]);
        }
        let mut model = vec![Affine3A::IDENTITY; s.len()];
        rigkit::pose::local_to_model(s, &pose, &mut model).unwrap();
        let error = (Vec3::from(model[ankle].translation) - target).length();
        assert!(error < 1e-3, "{solver}: ankle {error} from the target");
        assert!((json["error"].as_f64().unwrap() as f32 - error).abs() < 1e-4);
    }
    let bad = rigkit(&[
        "ik", file, "--root", "LeftHip", "--end", "Nope", "--target", "0,0,0", "--out", "-",
    ]);
    assert_eq!(bad.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("Nope"));
}

#[test]
fn ik_plot_writes_a_png() {
    let out = temp("ik.png");
    let run = rigkit(&[
        "ik-plot",
        "--targets",
        "5",
        "--iterations",
        "30",
        "--out",
        out.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&run.stderr);
    if stderr.contains("no TrueType font") {
        eprintln!("SKIP: {stderr}");
        return;
    }
    assert!(run.status.success(), "{stderr}");
    assert!(std::fs::read(&out).unwrap().starts_with(b"\x89PNG"));
}
