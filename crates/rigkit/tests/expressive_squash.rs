//! Squash and stretch: the product of the axis scales is 1, and a closed mesh keeps its enclosed
//! volume within 1% on the bouncing ball and on a jump (the procedural humanoid, skinned, carried
//! along the hips path of CMU 01_01's jumps); joint scales survive a glTF round trip.

mod common;

use glam::Vec3;
use rigkit::expressive::squash_stretch::{
    apply_to_joint, bouncing_ball_path, signed_volume, squash_mesh, uv_sphere, MeshSquash,
    SquashStretch,
};
use rigkit::expressive::Frames;
use rigkit::io::{load, LoadOptions};

#[test]
fn bouncing_ball_keeps_its_volume() {
    let dt = 1.0 / 60.0;
    let r = 0.25;
    let path = bouncing_ball_path(1.5, r, 0.7, dt, 240);
    let settings = SquashStretch {
        stretch_per_speed: 0.12,
        squash_per_acceleration: 0.004,
        contact_height: 0.05,
        ground: r,
        ..SquashStretch::default()
    };
    let s = settings.factors(&path, dt).unwrap();
    let (sphere, idx) = uv_sphere(Vec3::ZERO, r, 24, 48);
    let v_rest = signed_volume(&sphere, &idx);
    let (mut lo, mut hi, mut worst) = (f32::INFINITY, 0.0f32, 0.0f64);
    for (p, &sk) in path.iter().zip(&s) {
        let mut mesh: Vec<Vec3> = sphere.iter().map(|&q| q + *p).collect();
        let job = MeshSquash {
            center: *p,
            axis: Vec3::Y,
            s: sk,
            ground: Some(0.0),
        };
        let (_, after) = squash_mesh(&mut mesh, &idx, &job).unwrap();
        worst = worst.max((after - v_rest).abs() / v_rest);
        assert!(mesh.iter().all(|q| q.y >= 0.0));
        lo = lo.min(sk);
        hi = hi.max(sk);
    }
    eprintln!(
        "ball: s in [{lo:.3}, {hi:.3}], worst volume change {:.2e}",
        worst
    );
    assert!(
        lo < 0.9 && hi > 1.2,
        "the ball should squash and stretch: {lo} {hi}"
    );
    assert!(worst < 0.01);
}

#[test]
fn jumping_humanoid_keeps_its_volume() {
    let Some(path) = common::data_file("bvh/cmu_01_01_jumps_turn_around.bvh") else {
        return;
    };
    let jump = load(
        &path,
        &LoadOptions {
            bvh_scale: 0.056444,
            ..Default::default()
        },
    )
    .unwrap();
    let frames = Frames::from_clip(&jump.skeleton, &jump.clips[0], 60.0).unwrap();
    let hips = jump.skeleton.find("Hips").unwrap();
    let model = frames.model(&jump.skeleton).unwrap();
    let j = jump.skeleton.len();
    let hips_path: Vec<Vec3> = (0..frames.len())
        .map(|k| Vec3::from(model[k * j + hips].translation))
        .collect();
    let floor = hips_path.iter().map(|p| p.y).fold(f32::INFINITY, f32::min);
    let settings = SquashStretch {
        stretch_per_speed: 0.15,
        squash_per_acceleration: 0.01,
        ground: floor,
        contact_height: 0.05,
        ..SquashStretch::default()
    };
    let s = settings.factors(&hips_path, frames.frame_time).unwrap();

    let body = rigkit::procedural::humanoid(Default::default()).unwrap();
    let mesh = &body.mesh;
    let v_rest = signed_volume(&mesh.positions, &mesh.indices);
    assert!(v_rest > 0.0);
    let lowest = mesh
        .positions
        .iter()
        .map(|p| p.y)
        .fold(f32::INFINITY, f32::min);
    let (mut worst, mut lo, mut hi) = (0.0f64, f32::INFINITY, 0.0f32);
    for (k, (&p, &sk)) in hips_path.iter().zip(&s).enumerate().step_by(4) {
        // The body's feet at the floor when the hips are at their lowest.
        let offset = Vec3::new(p.x, p.y - floor - lowest, p.z);
        let mut v: Vec<Vec3> = mesh.positions.iter().map(|&q| q + offset).collect();
        let job = MeshSquash {
            center: offset + Vec3::Y * 0.9,
            axis: Vec3::Y,
            s: sk,
            ground: Some(0.0),
        };
        squash_mesh(&mut v, &mesh.indices, &job).unwrap();
        let change = (signed_volume(&v, &mesh.indices) - v_rest).abs() / v_rest;
        assert!(change < 0.01, "frame {k}: volume changes by {change}");
        worst = worst.max(change);
        lo = lo.min(sk);
        hi = hi.max(sk);
    }
    eprintln!("jump: s in [{lo:.3}, {hi:.3}], worst volume change {worst:.2e}");
    assert!(lo < 0.95 && hi > 1.05);
}

#[test]
fn joint_scales_multiply_to_one_and_export() {
    let Some(path) = common::data_file("gltf/KayKit_Knight.glb") else {
        return;
    };
    let mut asset = load(&path, &LoadOptions::default()).unwrap();
    let clip = asset.clip("Jump_Full_Short").unwrap().clone();
    let s = &asset.skeleton;
    let root = s.find("hips").or_else(|| s.find("Hips")).unwrap_or(0);
    let mut frames = Frames::from_clip(s, &clip, 30.0).unwrap();
    let before = frames.clone();
    let settings = SquashStretch {
        stretch_per_speed: 0.3,
        squash_per_acceleration: 0.02,
        ..SquashStretch::default()
    };
    let f = apply_to_joint(&mut frames, s, root, 1, &settings).unwrap();
    assert!(
        f.iter().any(|&x| (x - 1.0).abs() > 0.02),
        "no squash or stretch at all"
    );
    for k in 0..frames.len() {
        let a = frames.pose(k)[root].scale.as_dvec3() / before.pose(k)[root].scale.as_dvec3();
        assert!((a.x * a.y * a.z - 1.0).abs() < 1e-6, "frame {k}: {a}");
    }
    let out_clip = frames.to_clip("Jump_Full_Short_squash").unwrap();
    asset.clips = vec![out_clip];
    let dir = std::env::temp_dir().join(format!("rigkit-squash-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("knight_squash.glb");
    rigkit::io::save(&file, &asset, None, 1.0 / 30.0).unwrap();
    let back = load(&file, &LoadOptions::default()).unwrap();
    let k = frames.len() / 2;
    let t = k as f32 * frames.frame_time;
    let pose = back.clips[0]
        .sample_pose(back.skeleton.rest_pose(), t)
        .unwrap();
    let j = back.skeleton.find(s.name(root)).unwrap();
    assert!((pose[j].scale - frames.pose(k)[root].scale).length() < 1e-5);
    std::fs::remove_dir_all(&dir).ok();
}
