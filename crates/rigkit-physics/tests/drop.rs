//! Drop test on every shared humanoid and the Fox: fitted ragdolls fall 0.5 m, land and come to
//! rest without exploding (no point faster than 20 m/s, no joint past its limit by more than 5°),
//! and the trajectories are bit-identical at 1 and 2 threads and across runs.

mod common;

use rayon::prelude::*;
use rigkit_physics::drop_test::{drop_test, DropReport, DropSetup};
use rigkit_physics::{fit, FitOptions, SimSettings};

/// The default settings, with `LIMIT_JOINTS=0|1`, `LIMIT_SWEEPS=n`, `PROJECT=0|1` and
/// `ITER=n` (solver iterations) from the environment for the probes of docs/bench/physics.md.
fn settings() -> SimSettings {
    let env = |k: &str| std::env::var(k).ok();
    let mut sim = SimSettings::default();
    if let Some(v) = env("LIMIT_JOINTS") {
        sim.limit_joints = v != "0";
    }
    if let Some(v) = env("LIMIT_SWEEPS") {
        sim.limit_sweeps = v.parse().expect("LIMIT_SWEEPS");
    }
    if let Some(v) = env("PROJECT") {
        sim.limit_projection = v != "0";
    }
    if let Some(v) = env("ITER") {
        sim.solver_iterations = v.parse().expect("ITER");
    }
    sim
}

fn drop_all(models: &[(String, rigkit::io::Asset)], threads: usize) -> Vec<DropReport> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("pool");
    pool.install(|| {
        models
            .par_iter()
            .map(|(name, asset)| {
                let desc = fit(asset, None, &FitOptions::default())
                    .unwrap_or_else(|e| panic!("{name}: {e}"));
                drop_test(&desc, &asset.skeleton, &settings(), &DropSetup::default())
                    .unwrap_or_else(|e| panic!("{name}: {e}"))
            })
            .collect()
    })
}

#[test]
fn every_humanoid_and_the_fox_drop_and_rest_deterministically() {
    let models = common::models();
    let one = drop_all(&models, 1);
    for ((name, asset), r) in models.iter().zip(&one) {
        // Gravity is along the model's -Y; a Z-up file is still a fair drop (it lands on its side).
        println!(
            "{name}: {} bodies of {} joints, {:.1} kg, ground at {:?} s, rest at {:?} s, fastest {:.2} m/s, worst limit excess {:.2}° ({}) during the fall (largest projection {:.2}°), {:.2}° at rest, {} steps",
            r.bodies,
            asset.skeleton.len(),
            r.mass,
            r.contact_time,
            r.rest_time,
            r.max_speed,
            r.worst_limit_excess_deg,
            r.worst_limit_bone,
            r.worst_projection_deg,
            r.final_limit_excess_deg,
            r.steps
        );
        assert!(r.bodies >= 5, "{name}: only {} bodies", r.bodies);
        assert!(r.contact_time.is_some(), "{name}: never reached the ground");
        assert!(r.rest_time.is_some(), "{name}: did not come to rest in 8 s");
        assert!(
            r.max_speed < 20.0,
            "{name}: a point moved at {} m/s",
            r.max_speed
        );
        // The 5° during the fall: the state after each step (the limit projection puts
        // joints back on their limits), and how far the solved step had carried a joint past
        // them before that (3.6° at most, the Fox's hand at impact; docs/bench/physics.md).
        assert!(
            r.worst_limit_excess_deg < 5.0,
            "{name}: a joint went {:.1}° past its limit during the fall",
            r.worst_limit_excess_deg
        );
        assert!(
            r.worst_projection_deg < 5.0,
            "{name}: a step carried a joint {:.1}° past its limit",
            r.worst_projection_deg
        );
        assert!(
            r.final_limit_excess_deg < 5.0,
            "{name}: a joint rests {:.1}° past its limit",
            r.final_limit_excess_deg
        );
    }
    let two = drop_all(&models, 2);
    let again = drop_all(&models, 1);
    for (((name, _), a), (b, c)) in models.iter().zip(&one).zip(two.iter().zip(&again)) {
        assert_eq!(
            a.trajectory_hash, b.trajectory_hash,
            "{name}: 1 vs 2 threads differ"
        );
        assert_eq!(
            a.trajectory_hash, c.trajectory_hash,
            "{name}: two runs differ"
        );
        assert_eq!(a.steps, b.steps, "{name}");
    }
}

#[test]
fn description_round_trips_through_json_and_edits_take_effect() {
    let asset = common::procedural();
    let desc = fit(&asset, None, &FitOptions::default()).expect("fit");
    let dir = std::env::temp_dir().join(format!("rigkit-physics-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("tmp");
    let path = dir.join("ragdoll.json");
    desc.save(&path).expect("save");
    let back = rigkit_physics::RagdollDesc::load(&path).expect("load");
    assert_eq!(back, desc);
    // An edit that breaks a rule is refused with the element named.
    let text = std::fs::read_to_string(&path).expect("read");
    let broken = text.replacen("\"mass\": ", "\"mass\": -", 1);
    std::fs::write(&path, broken).expect("write");
    let e = rigkit_physics::RagdollDesc::load(&path)
        .unwrap_err()
        .to_string();
    assert!(e.contains("bodies[0]") && e.contains("not positive"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

/// Where the worst limit overruns of the drop happen: per model, the five worst (joint, axis)
/// peaks with their time, angle, limits, the relative angular rate, and whether the child body
/// touched the ground then. `cargo test --release -p rigkit-physics --test integration
/// drop::where_limits_overrun -- --ignored --nocapture`.
#[test]
#[ignore]
fn where_limits_overrun() {
    use rigkit_physics::drop_test::release_pose;
    let env = |k: &str| std::env::var(k).ok();
    for (name, asset) in common::models() {
        if let Some(only) = env("ONLY") {
            if !name.contains(&only) {
                continue;
            }
        }
        let desc = fit(&asset, None, &FitOptions::default()).expect("fit");
        let sim = settings();
        let mut r = rigkit_physics::Ragdoll::new(&desc, &asset.skeleton, &sim).expect("ragdoll");
        release_pose(
            &mut r,
            &asset.skeleton,
            asset.skeleton.rest_pose(),
            glam::Quat::IDENTITY,
            0.5,
        )
        .expect("pose");
        // per (joint, axis): worst excess, time, angle, rate
        let mut peaks: Vec<(f32, usize, usize, f64, f32, f32)> = Vec::new();
        let mut first_contact = None;
        for _ in 0..4000 {
            r.step();
            if first_contact.is_none() && r.lowest_point() <= 1e-3 * desc.units_per_metre {
                first_contact = Some(r.time());
            }
            for (k, j) in desc.joints.iter().enumerate() {
                let axes = match j.kind {
                    rigkit_physics::JointKind::Spherical => 3,
                    rigkit_physics::JointKind::Revolute => 1,
                    rigkit_physics::JointKind::Fixed => 0,
                };
                let a = r.joint_angles(k);
                for (i, (angle, l)) in a.iter().zip(j.limits_deg).enumerate().take(axes) {
                    let d = angle.to_degrees();
                    let ex = (l[0] - d).max(d - l[1]);
                    if ex > 1.0 {
                        let (_, wc) = r.body_velocity(j.body);
                        let (_, wp) = r.body_velocity(j.parent);
                        let rate = (wc - wp).length();
                        match peaks.iter_mut().find(|p| p.1 == k && p.2 == i) {
                            Some(p) if p.0 < ex => *p = (ex, k, i, r.time(), d, rate),
                            Some(_) => {}
                            None => peaks.push((ex, k, i, r.time(), d, rate)),
                        }
                    }
                }
            }
        }
        peaks.sort_by(|a, b| b.0.total_cmp(&a.0));
        println!("{name}: first contact {first_contact:?}");
        for p in peaks.iter().take(6) {
            let j = &desc.joints[p.1];
            println!(
                "  {:>5.2}° {} ({} kg, parent {} {} kg) axis {} at {:.3} s: angle {:.1}° limits {:?}, |Δω| {:.1} rad/s, angles {:?}",
                p.0,
                desc.bodies[j.body].bone,
                desc.bodies[j.body].mass,
                desc.bodies[j.parent].bone,
                desc.bodies[j.parent].mass,
                p.2,
                p.3,
                p.4,
                j.limits_deg[p.2],
                p.5,
                j.limits_deg
            );
        }
    }
}

/// The 100-ragdoll row of `rigkit bench physics` (the procedural ragdoll lying 0.3 m above the
/// ground, 100 steps), timed here with the limit settings of the environment (`settings()`), in
/// turns with the default settings and with every limit off, for the cost split of
/// docs/bench/physics.md. `cargo test --release -p rigkit-physics --test integration
/// drop::limit_cost -- --ignored --nocapture`.
#[test]
#[ignore]
fn limit_cost() {
    use rigkit_physics::drop_test::release_pose;
    use rigkit_physics::mjcf::{lying_turn, LYING_DROP_HEIGHT};
    let asset = common::procedural();
    let sk = &asset.skeleton;
    let desc = fit(&asset, None, &FitOptions::default()).expect("fit");
    let off = SimSettings {
        limit_joints: false,
        limit_sweeps: 0,
        limit_projection: false,
        ..SimSettings::default()
    };
    let cases = [
        ("default", SimSettings::default()),
        ("environment", settings()),
        ("limits off", off),
    ];
    let steps: usize = std::env::var("STEPS").map_or(100, |v| v.parse().expect("STEPS"));
    let count: usize = std::env::var("RAGDOLLS").map_or(100, |v| v.parse().expect("RAGDOLLS"));
    // ONCE=NAME: that case once (for instruction counts under callgrind).
    let once = std::env::var("ONCE").ok();
    for round in 0..if once.is_some() { 1 } else { 3 } {
        for (name, sim) in &cases {
            if once.as_deref().is_some_and(|o| o != *name) {
                continue;
            }
            let mut rs: Vec<_> = (0..count)
                .map(|i| {
                    let mut r = rigkit_physics::Ragdoll::new(&desc, sk, sim).expect("ragdoll");
                    let turn = glam::Quat::from_rotation_y(i as f32 * 0.1) * lying_turn();
                    release_pose(&mut r, sk, sk.rest_pose(), turn, LYING_DROP_HEIGHT)
                        .expect("pose");
                    r
                })
                .collect();
            let t = std::time::Instant::now();
            for _ in 0..steps {
                for r in &mut rs {
                    r.step();
                }
            }
            let s = t.elapsed().as_secs_f64();
            println!(
                "round {round} {name:<12} {:.1} steps/s of {count} ragdolls",
                steps as f64 / s
            );
        }
    }
}
