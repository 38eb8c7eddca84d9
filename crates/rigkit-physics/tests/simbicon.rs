//! SIMBICON on the procedural humanoid: it walks, and a fall is detected.

mod common;

use rigkit_physics::push::Push;
use rigkit_physics::simbicon::{walk, walker_desc, Gait};
use rigkit_physics::{fit, FitOptions, SimSettings};

fn setup() -> (rigkit_physics::RagdollDesc, rigkit::io::Asset) {
    let asset = common::procedural();
    let desc = fit(&asset, None, &FitOptions::default()).expect("fit");
    (walker_desc(&desc).expect("walker"), asset)
}

#[test]
#[ignore]
fn probe() {
    let (desc, asset) = setup();
    let gait: Gait = match std::env::var("GAIT") {
        Ok(p) => serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap(),
        Err(_) => Gait::default(),
    };
    let secs: f32 = std::env::var("SECS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(10.0);
    let pushes: Vec<Push> = std::env::var("PUSH")
        .ok()
        .map(|s| s.split(';').map(|p| Push::parse(p).unwrap()).collect())
        .unwrap_or_default();
    let t = std::time::Instant::now();
    let r = walk(
        &desc,
        &asset.skeleton,
        &gait,
        &SimSettings::default(),
        &pushes,
        secs,
        Some(10.0),
    )
    .unwrap();
    println!(
        "{:?} in {:.2}s",
        serde_json::to_string(&r).unwrap(),
        t.elapsed().as_secs_f32()
    );
    for f in r.frames.iter().step_by(5) {
        println!(
            "t {:.1} com {:.2} {:.2} {:.2} feet {:.2?} {:.2?}",
            f.time, f.com.x, f.com.y, f.com.z, f.feet[0], f.feet[1]
        );
    }
}

#[test]
#[ignore]
fn trace() {
    use rigkit_physics::simbicon::{FallBounds, Walker};
    let (desc, asset) = setup();
    let gait: Gait = match std::env::var("GAIT") {
        Ok(p) => serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap(),
        Err(_) => Gait::default(),
    };
    std::fs::write(
        "/tmp/gait_default.json",
        serde_json::to_string_pretty(&Gait::default()).unwrap(),
    )
    .unwrap();
    let v0: f32 = std::env::var("V0")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0.0);
    let mut w = Walker::new(&desc, &asset.skeleton, &gait, &SimSettings::default(), v0).unwrap();
    for i in 0..2000 {
        if i % 50 == 0 {
            let rd = w.ragdoll();
            let (r, t) = rd.body_frame(0);
            let (ex, ey, ez) = r.to_euler(glam::EulerRot::YXZ);
            let v = rd.com_velocity();
            println!(
                "t {:.2} st {} pelvis y {:.2} yaw {:5.1} pitch {:5.1} roll {:5.1} com {:.2?} v {:.2?} feet h {:.3} {:.3} ankles {:.2?} {:.2?}",
                i as f32 * 0.002, w.state(), t.y, ex.to_degrees(), ey.to_degrees(), ez.to_degrees(), rd.com(), v,
                w.foot_height(0), w.foot_height(1), w.foot_point(0), w.foot_point(1)
            );
            let a: Vec<String> = (0..rd.desc().joints.len())
                .map(|k| {
                    let a = rd.joint_angles(k);
                    format!(
                        "{}:{:.0},{:.0},{:.0}",
                        rd.desc().bodies[rd.desc().joints[k].body].bone,
                        a[0].to_degrees(),
                        a[1].to_degrees(),
                        a[2].to_degrees()
                    )
                })
                .filter(|s| s.contains("shin") || s.contains("thigh") || s.contains("foot"))
                .collect();
            println!("   {}", a.join(" "));
        }
        w.step(0, glam::Vec3::ZERO);
        if let Some(r) = w.fallen(&FallBounds::default()) {
            println!("fell {r} at {}", i as f32 * 0.002);
            break;
        }
    }
}
