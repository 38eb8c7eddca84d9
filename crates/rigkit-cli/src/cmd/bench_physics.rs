//! `rigkit bench physics`: issue 19's speed targets. A 15-body humanoid with stable-PD servos at
//! 500 Hz (target ≥ 3,000 steps/s on one thread), 100 ragdolls stepped together (≥ 50 steps of
//! all of them per second, on 1 and 2 threads), and the 19-body procedural ragdoll's passive drop
//! timed here and in MuJoCo (reference/mujoco/physics_reference.py --time) in the same run.

use std::path::{Path, PathBuf};
use std::time::Instant;

use glam::{Quat, Vec3};
use rayon::prelude::*;
use rigkit_physics::drop_test::release_pose;
use rigkit_physics::mjcf::{lying_turn, LYING_DROP_HEIGHT};
use rigkit_physics::servo::{ServoLaw, Servos};
use rigkit_physics::{fit, FitOptions, Ragdoll, RagdollDesc, SimSettings};

use super::CmdResult;

/// Median of `runs` timings of `f` (each returning steps done and seconds taken) as steps/s.
fn rate(runs: usize, mut f: impl FnMut() -> (usize, f64)) -> f64 {
    let mut r: Vec<f64> = (0..runs)
        .map(|_| {
            let (n, s) = f();
            n as f64 / s
        })
        .collect();
    r.sort_by(f64::total_cmp);
    r[r.len() / 2]
}

/// The procedural humanoid without its hands and toes: 15 bodies.
fn humanoid15(asset: &rigkit::io::Asset) -> Result<RagdollDesc, rigkit::Error> {
    let full = fit(asset, None, &FitOptions::default())?;
    Ok(full.without_bodies(|b| b.bone.contains("hand") || b.bone.contains("toe")))
}

fn mujoco_python() -> Option<PathBuf> {
    let candidates = [
        std::env::var("RIGKIT_MUJOCO_PYTHON").unwrap_or_default(),
        "/tmp/mjvenv/bin/python".into(),
        "reference/mujoco/.venv/bin/python".into(),
    ];
    candidates
        .iter()
        .filter(|p| !p.is_empty())
        .map(PathBuf::from)
        .find(|p| p.is_file())
}

fn mujoco_steps_per_second(python: &Path, model: &Path, seconds: f32) -> Result<f64, String> {
    let out = std::process::Command::new(python)
        .arg("reference/mujoco/physics_reference.py")
        .arg("--time")
        .arg(model)
        .arg(seconds.to_string())
        .output()
        .map_err(|e| format!("{}: {e}", python.display()))?;
    if !out.status.success() {
        return Err(String::from_utf8_lossy(&out.stderr).into_owned());
    }
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).map_err(|e| e.to_string())?;
    v["steps_per_second"]
        .as_f64()
        .ok_or_else(|| "no steps_per_second".into())
}

pub fn run(runs: usize) -> CmdResult {
    let runs = runs.clamp(1, 9);
    let asset = rigkit::procedural::humanoid(Default::default())?.into_asset("procedural");
    let sk = &asset.skeleton;
    let sim = SimSettings::default();
    println!(
        "rigkit bench physics: rapier3d 0.36, dt {} s, {} solver iterations, median of {runs} runs",
        sim.dt, sim.solver_iterations
    );
    println!(
        "{:<58} {:>12} {:>10} {:>8}",
        "case", "steps/s", "target", ""
    );

    // 1. 15-body humanoid, stable PD holding the rest pose, standing on the ground.
    let desc15 = humanoid15(&asset)?;
    let servos = Servos::from_frequency(&desc15, ServoLaw::StablePd, 8.0, 1.0, 400.0);
    let targets = vec![Quat::IDENTITY; desc15.joints.len()];
    let mut scratch = vec![Vec3::ZERO; desc15.joints.len()];
    let steps = 2000;
    let pd = rate(runs, || {
        let mut r = Ragdoll::new(&desc15, sk, &sim).expect("ragdoll");
        release_pose(&mut r, sk, sk.rest_pose(), Quat::IDENTITY, 0.0).expect("pose");
        let t = Instant::now();
        for _ in 0..steps {
            servos.drive(&mut r, &targets, &mut scratch);
            r.step();
        }
        (steps, t.elapsed().as_secs_f64())
    });
    let ok = |v: f64, t: f64| if v >= t { "ok" } else { "BELOW" };
    println!(
        "{:<58} {:>12.0} {:>10} {:>8}",
        format!(
            "{}-body humanoid, stable PD, 500 Hz, 1 thread",
            desc15.bodies.len()
        ),
        pd,
        "3,000",
        ok(pd, 3000.0)
    );

    // 2. 100 ragdolls (the 19-body procedural one, dropped on their backs), each in its world.
    let desc = fit(&asset, None, &FitOptions::default())?;
    let make = || -> Vec<Ragdoll> {
        (0..100)
            .map(|i| {
                let mut r = Ragdoll::new(&desc, sk, &sim).expect("ragdoll");
                let turn = Quat::from_rotation_y(i as f32 * 0.1) * lying_turn();
                release_pose(&mut r, sk, sk.rest_pose(), turn, LYING_DROP_HEIGHT).expect("pose");
                r
            })
            .collect()
    };
    for threads in [1usize, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()?;
        let many = rate(runs, || {
            let mut rs = make();
            let steps = 100;
            let t = Instant::now();
            pool.install(|| {
                for _ in 0..steps {
                    rs.par_iter_mut().for_each(|r| r.step());
                }
            });
            (steps, t.elapsed().as_secs_f64())
        });
        println!(
            "{:<58} {:>12.1} {:>10} {:>8}",
            format!(
                "100 x {}-body ragdolls (all stepped), {threads} thread(s)",
                desc.bodies.len()
            ),
            many,
            "50",
            ok(many, 50.0)
        );
    }

    // 2b. Issue 20: the SIMBICON walker (box feet, 17 bodies), controller and step together, on
    // one thread, against the same ragdoll stepped without the controller in this run (no
    // external anchor: MuJoCo has no SIMBICON, so the passive step is the only fair one here).
    walker_rows(runs, &asset, &sim)?;

    // 3. The same passive drop as MuJoCo's model, timed here and by MuJoCo now.
    let ours = rate(runs, || {
        let mut r = Ragdoll::new(&desc, sk, &sim).expect("ragdoll");
        release_pose(&mut r, sk, sk.rest_pose(), lying_turn(), LYING_DROP_HEIGHT).expect("pose");
        let t = Instant::now();
        for _ in 0..steps {
            r.step();
        }
        (steps, t.elapsed().as_secs_f64())
    });
    let model = Path::new("reference/mujoco/models/drop_procedural.xml");
    match mujoco_python() {
        Some(py) if model.is_file() => {
            let mut mj: Vec<f64> = (0..runs.min(3))
                .map(|_| mujoco_steps_per_second(&py, model, 1.0))
                .collect::<Result<_, _>>()?;
            mj.sort_by(f64::total_cmp);
            let mj = mj[mj.len() / 2];
            println!(
                "{:<58} {:>12.0}",
                format!(
                    "{}-body passive drop, rigkit-physics (rapier)",
                    desc.bodies.len()
                ),
                ours
            );
            println!(
                "{:<58} {:>12.0} {:>10} {:>8}",
                "same model in MuJoCo (Euler), this run", mj, "", ""
            );
            println!(
                "{:<58} {:>12.2}",
                "speed rapier / MuJoCo (steps/s; >1 = rigkit faster)",
                ours / mj
            );
        }
        _ => {
            println!(
                "{:<58} {:>12.0}",
                format!(
                    "{}-body passive drop, rigkit-physics (rapier)",
                    desc.bodies.len()
                ),
                ours
            );
            println!("MuJoCo: no anchor (no venv with mujoco: set RIGKIT_MUJOCO_PYTHON, or run from the workspace root)");
        }
    }
    Ok(())
}

/// The SIMBICON rows: walking steps/s (controller + physics), the passive step of the same
/// ragdoll, their ratio, and what that makes of 10 s rollouts per minute on 1 thread.
fn walker_rows(runs: usize, asset: &rigkit::io::Asset, sim: &SimSettings) -> CmdResult {
    use rigkit_physics::simbicon::{walker_desc, Gait, Walker};
    let sk = &asset.skeleton;
    let desc = walker_desc(&fit(asset, None, &FitOptions::default())?)?;
    let gait = Gait::default();
    let steps = 2000;
    let walking = rate(runs, || {
        let mut w = Walker::new(&desc, sk, &gait, sim, 0.0).expect("walker");
        let t = Instant::now();
        for _ in 0..steps {
            w.step(0, Vec3::ZERO);
        }
        (steps, t.elapsed().as_secs_f64())
    });
    let passive = rate(runs, || {
        let mut r = Ragdoll::new(&desc, sk, sim).expect("ragdoll");
        release_pose(&mut r, sk, sk.rest_pose(), Quat::IDENTITY, 0.0).expect("pose");
        let t = Instant::now();
        for _ in 0..steps {
            r.step();
        }
        (steps, t.elapsed().as_secs_f64())
    });
    let per_rollout = 10.0 / sim.dt as f64;
    println!(
        "{:<58} {:>12.0} {:>10} {:>8}",
        format!(
            "SIMBICON walk, {}-body walker, controller + step, 1 thread",
            desc.bodies.len()
        ),
        walking,
        "",
        ""
    );
    println!(
        "{:<58} {:>12.0}",
        "same ragdoll, passive step (no controller), this run", passive
    );
    println!(
        "{:<58} {:>12.2}",
        "walking / passive (steps/s; the controller's share)",
        walking / passive
    );
    println!(
        "{:<58} {:>12.1} {:>10} {:>8}",
        "10 s walk rollouts per minute, 1 thread (from the above)",
        walking * 60.0 / per_rollout,
        "25",
        if walking * 60.0 / per_rollout >= 25.0 {
            "ok"
        } else {
            "BELOW"
        }
    );
    println!(
        "SIMBICON walk: no external anchor (MuJoCo and the others ship no SIMBICON controller)"
    );
    Ok(())
}
