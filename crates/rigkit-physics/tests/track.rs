//! PD tracking of CMU walks (shared data, `bvh/cmu_16_15_walk.bvh`, `bvh/cmu_35_01_walk.bvh`) on
//! a ragdoll fitted to the BVH skeleton, limits from the clip's range of motion: the mean
//! joint-angle error (geodesic angle between each simulated joint rotation and the clip's) with
//! the root help on, and the fall detected with it off.
//!
//! Probes for trying settings (unset in `make test`, so the verdict is fixed): `HZ` (servo
//! frequency, 12), `FIT_RATIO` (mass ratio without a mesh, 1.5), `SWEEPS` (limit impulse sweeps,
//! 2), `ITERS` (solver iterations, 8); `TRACK_DESC=1` prints the fitted bodies and limits.

mod common;

use rigkit::io::LoadOptions;
use rigkit_physics::track::{track, TrackSettings};
use rigkit_physics::{fit, FitOptions, SimSettings};

/// CMU's BVH unit in metres.
const CMU_SCALE: f32 = 0.056444;

fn clip(name: &str) -> Option<rigkit::io::Asset> {
    let Some(dir) = common::data_dir() else {
        println!("SKIP: no data folder (RIGKIT_DATA) for {name}");
        return None;
    };
    let path = dir.join("bvh").join(name);
    Some(
        rigkit::io::load(
            &path,
            &LoadOptions {
                bvh_scale: CMU_SCALE,
                ..Default::default()
            },
        )
        .unwrap_or_else(|e| panic!("{}: {e}", path.display())),
    )
}

fn run(name: &str, help: bool, seconds: f32) -> Option<rigkit_physics::track::TrackReport> {
    let asset = clip(name)?;
    let c = &asset.clips[0];
    let env = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<f32>().ok());
    let mut options = FitOptions::default();
    if let Some(r) = env("FIT_RATIO") {
        options.max_mass_ratio_without_mesh = r;
    }
    let desc = fit(&asset, Some(c), &options).expect("fit");
    if std::env::var("TRACK_DESC").is_ok() {
        for (i, b) in desc.bodies.iter().enumerate() {
            println!(
                "body {i} {} parent {:?} mass {:.2} inertia {:?} shape {:?}",
                b.bone, b.parent, b.mass, b.inertia, b.shape
            );
        }
        for j in &desc.joints {
            println!(
                "joint {} limits {:?}",
                desc.bodies[j.body].bone, j.limits_deg
            );
        }
    }
    let settings = TrackSettings {
        root_help: help,
        hz: env("HZ").unwrap_or(12.0),
        ..TrackSettings::default()
    };
    let r = track(
        &desc,
        &asset.skeleton,
        c,
        &SimSettings {
            limit_sweeps: env("SWEEPS").map_or(2, |v| v as usize),
            solver_iterations: env("ITERS").map_or(8, |v| v as usize),
            ..SimSettings::default()
        },
        &settings,
        &[],
        seconds,
    )
    .expect("track");
    println!(
        "{name}: help {help}: mean joint error {:.2}° (max {:.1}°), fell at {:?}, fastest point {:.2} m/s",
        r.mean_error_deg, r.max_error_deg, r.fell_at, r.max_speed
    );
    let mut worst = r.joint_error_deg.clone();
    worst.sort_by(|a, b| b.1.total_cmp(&a.1));
    let list: Vec<String> = worst
        .iter()
        .take(6)
        .map(|(n, e)| format!("{n} {e:.1}°"))
        .collect();
    println!("  worst joints: {}", list.join(", "));
    Some(r)
}

#[test]
fn walks_are_tracked_within_five_degrees_with_help() {
    for name in ["cmu_16_15_walk.bvh", "cmu_35_01_walk.bvh"] {
        let Some(r) = run(name, true, 8.0) else {
            return;
        };
        assert!(r.fell_at.is_none(), "{name}: fell at {:?}", r.fell_at);
        assert!(
            r.mean_error_deg <= 5.0,
            "{name}: mean joint error {:.2}°",
            r.mean_error_deg
        );
    }
}

#[test]
fn without_help_the_fall_is_detected() {
    for name in ["cmu_16_15_walk.bvh", "cmu_35_01_walk.bvh"] {
        let Some(r) = run(name, false, 8.0) else {
            return;
        };
        assert!(r.fell_at.is_some(), "{name}: no fall without help");
    }
}
