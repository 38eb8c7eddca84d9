//! SIMBICON on the procedural humanoid: it walks at about 1 m/s (and 0.5 m/s, pushed, with its
//! preset), turns, walks backwards, survives the paper's 350 N × 0.2 s push from behind and the
//! sides, a fall is detected, and a walk is the same at 1 and 2 threads. `probe` (ignored) runs a
//! walk from GAIT (a gait JSON), SECS, PUSH (`;`-separated), LIMIT_JOINTS and LIMIT_SWEEPS.

mod common;

use rigkit_physics::push::Push;
use rigkit_physics::simbicon::{walk, walker_desc, Gait};
use rigkit_physics::{fit, FitOptions, SimSettings};

fn setup() -> (rigkit_physics::RagdollDesc, rigkit::io::Asset) {
    let asset = common::procedural();
    let desc = fit(&asset, None, &FitOptions::default()).expect("fit");
    (walker_desc(&desc).expect("walker"), asset)
}

fn run(pushes: &[&str], seconds: f32) -> rigkit_physics::simbicon::WalkReport {
    let (desc, asset) = setup();
    let pushes: Vec<Push> = pushes
        .iter()
        .map(|p| Push::parse(p).expect("push"))
        .collect();
    walk(
        &desc,
        &asset.skeleton,
        &Gait::default(),
        &SimSettings::default(),
        &pushes,
        seconds,
        None,
    )
    .expect("walk")
}

/// `f` run on a rayon pool of `threads` threads.
fn at_threads<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

/// The gait of the JSON file named by GAIT (`paper`: [`Gait::paper_walk`], `backwards`:
/// [`Gait::backwards`]), or the default gait,
/// with TURN (rad/s) as its turn rate when given (for the ignored probes).
fn gait_from_env() -> Gait {
    let mut g = match std::env::var("GAIT").as_deref() {
        Ok("paper") => Gait::paper_walk(),
        Ok("backwards") => Gait::backwards(),
        Ok(p) => serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap(),
        Err(_) => Gait::default(),
    };
    if let Ok(t) = std::env::var("TURN") {
        g.turn_rate = t.parse().unwrap();
    }
    g
}

#[test]
fn walks_forwards_at_about_a_metre_per_second() {
    let r = run(&[], 12.0);
    eprintln!("12 s walk: {}", serde_json::to_string(&r).unwrap());
    assert_eq!(r.fell_at, None, "{r:?}");
    assert!(
        (0.8..=1.5).contains(&r.mean_speed),
        "mean speed {}",
        r.mean_speed
    );
    assert!(r.steps >= 20, "{} steps", r.steps);
}

/// The shipped 0.5 m/s preset (`rigkit physics optimise --speed 0.5 --controller
/// presets/simbicon_walk_push.json --pushes 1 --generations 6`, seed 1) walks 30 s on flat ground
/// without a fall at a mean speed within 0.1 m/s of 0.5 (the target-speed criterion; it
/// walked 0.477 m/s when found), and survives the paper's push from each side at one seeded
/// phase (`push_phases` with GAIT=this preset: 40 of 40).
#[test]
fn the_half_metre_per_second_preset_walks_at_its_speed() {
    let (desc, asset) = setup();
    let gait: Gait =
        serde_json::from_str(include_str!("../presets/simbicon_walk_0.5.json")).unwrap();
    let r = walk(
        &desc,
        &asset.skeleton,
        &gait,
        &SimSettings::default(),
        &[],
        30.0,
        None,
    )
    .unwrap();
    eprintln!("30 s walk at 0.5: {}", serde_json::to_string(&r).unwrap());
    assert_eq!(r.fell_at, None, "{r:?}");
    assert!(
        (r.mean_speed - 0.5).abs() <= 0.1,
        "mean speed {}",
        r.mean_speed
    );
    let (ok, fell) = push_survival(&gait, 4.0, 1, 8.0, 2007, &SimSettings::default());
    assert_eq!(ok, [1; 4], "front/back/left/right survivors of 1; {fell:?}");
}

#[test]
fn survives_a_350_newton_push_from_behind_and_the_sides() {
    for dir in ["back", "left", "right"] {
        let push = format!("350N@4s:{dir},0.2s");
        let r = run(&[&push], 7.0);
        eprintln!("{push}: fell {:?}, {:.2} m", r.fell_at, r.distance);
        assert_eq!(r.fell_at, None, "{push}: {r:?}");
    }
}

/// The paper's turning: the heading the world-frame targets follow turns at 0.3 rad/s; over 12 s
/// the pelvis turns the commanded 206° (within 20°) without a fall, still walking.
#[test]
fn turns_at_the_commanded_rate() {
    let (desc, asset) = setup();
    let gait = Gait {
        turn_rate: 0.3,
        ..Gait::default()
    };
    let sim = SimSettings::default();
    let r = walk(&desc, &asset.skeleton, &gait, &sim, &[], 12.0, None).unwrap();
    eprintln!(
        "turning 0.3 rad/s, 12 s: {}",
        serde_json::to_string(&r).unwrap()
    );
    assert_eq!(r.fell_at, None, "{r:?}");
    let want = (0.3f32 * 12.0).to_degrees();
    assert!(
        (r.turned_deg - want).abs() < 20.0,
        "turned {} deg, want {want}",
        r.turned_deg
    );
    assert!(r.mean_speed > 0.5, "mean speed {}", r.mean_speed);
}

/// The backwards gait walks backwards (negative speed along the heading) for 12 s, no fall.
#[test]
fn walks_backwards() {
    let (desc, asset) = setup();
    let sim = SimSettings::default();
    let r = walk(
        &desc,
        &asset.skeleton,
        &Gait::backwards(),
        &sim,
        &[],
        12.0,
        None,
    )
    .unwrap();
    eprintln!("backwards, 12 s: {}", serde_json::to_string(&r).unwrap());
    assert_eq!(r.fell_at, None, "{r:?}");
    assert!(r.mean_speed < -0.4, "mean speed {}", r.mean_speed);
    assert!(r.steps >= 20, "{} steps", r.steps);
}

#[test]
fn a_fall_is_detected_and_reported() {
    let r = run(&["1500N@3s:front,0.2s"], 8.0);
    let t = r.fell_at.expect("a 1500 N shove must topple the walker");
    assert!(t > 3.0 && t < 8.0, "fell at {t}");
    assert!(r.fall_reason.is_some());
    assert!((r.seconds - t).abs() < 1e-3, "the walk stops at the fall");
}

#[test]
fn same_walk_at_one_and_two_threads() {
    let go = |threads: usize| {
        at_threads(threads, || {
            let (desc, asset) = setup();
            let r = walk(
                &desc,
                &asset.skeleton,
                &Gait::default(),
                &SimSettings::default(),
                &[],
                2.0,
                Some(30.0),
            )
            .unwrap();
            r.frames
                .iter()
                .flat_map(|f| f.pose.iter().flat_map(|t| t.rotation.to_array()))
                .map(f32::to_bits)
                .collect::<Vec<u32>>()
        })
    };
    assert_eq!(go(1), go(2));
}

/// The default settings, with LIMIT_JOINTS (0/1) and LIMIT_SWEEPS overriding
/// [`SimSettings::limit_joints`] and [`SimSettings::limit_sweeps`] (for the ignored probes).
fn sim_from_env() -> SimSettings {
    let mut sim = SimSettings::default();
    if let Ok(v) = std::env::var("LIMIT_JOINTS") {
        sim.limit_joints = v != "0";
    }
    if let Ok(v) = std::env::var("LIMIT_SWEEPS") {
        sim.limit_sweeps = v.parse().unwrap();
    }
    println!(
        "limit_joints {} limit_sweeps {}",
        sim.limit_joints, sim.limit_sweeps
    );
    sim
}

#[test]
#[ignore]
fn probe() {
    let sim = sim_from_env();
    let (desc, asset) = setup();
    let gait = gait_from_env();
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
        &sim,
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
fn optimisation_is_the_same_at_one_and_two_threads() {
    use rigkit_physics::optimise::{optimise, Objective};
    let (desc, asset) = setup();
    let objective = Objective {
        speed: 1.2,
        seconds: 1.5,
        pushed: Vec::new(),
        push_seconds: 1.5,
    };
    let go = |threads: usize| {
        at_threads(threads, || {
            optimise(
                &desc,
                &asset.skeleton,
                &Gait::default(),
                &SimSettings::default(),
                &objective,
                1,
                Some(6),
                5,
                |_, _| {},
            )
            .unwrap()
        })
    };
    let (a, b) = (go(1), go(2));
    assert_eq!(a.score.cost.to_bits(), b.score.cost.to_bits());
    assert_eq!(a.gait, b.gait);
}

/// Survivors per direction (front, back, left, right) of the paper's push, 350 N × 0.2 s on the
/// torso (pelvis), at `per_direction` seeded random phases from `start` + U(0, 0.8 s) (the gait
/// cycle is about 0.8 s), each walk `seconds` long; the walks run in parallel. Also the fall
/// times, for messages.
fn push_survival(
    gait: &Gait,
    start: f32,
    per_direction: usize,
    seconds: f32,
    seed: u64,
    sim: &SimSettings,
) -> ([usize; 4], Vec<String>) {
    use rayon::prelude::*;
    use rigkit_physics::optimise::random_pushes;
    let (desc, asset) = setup();
    let pushes = random_pushes(350.0, 0.2, start, 0.8, per_direction, seed);
    let fell: Vec<Option<f32>> = pushes
        .par_iter()
        .map(|p| {
            walk(&desc, &asset.skeleton, gait, sim, p, seconds, None)
                .unwrap()
                .fell_at
        })
        .collect();
    let mut ok = [0; 4];
    let mut notes = Vec::new();
    for (i, (p, f)) in pushes.iter().zip(&fell).enumerate() {
        match f {
            None => ok[i / per_direction] += 1,
            Some(t) => notes.push(format!(
                "{:?} at {:.2}s fell {t:.2}s",
                p[0].direction, p[0].at
            )),
        }
    }
    (ok, notes)
}

/// The shipped push-robust preset (found by `rigkit physics optimise --pushes 1`) survives the
/// paper's 350 N × 0.2 s push on the torso from the front, back, left and right, each at 3 seeded
/// random phases of the gait (4 s + U(0, 0.8 s), seed 2007), walking 8 s. (`push_phases` runs 10
/// per side.)
#[test]
fn push_preset_survives_the_papers_push_from_every_side() {
    let gait: Gait =
        serde_json::from_str(include_str!("../presets/simbicon_walk_push.json")).unwrap();
    let (ok, fell) = push_survival(&gait, 4.0, 3, 8.0, 2007, &SimSettings::default());
    assert_eq!(ok, [3; 4], "front/back/left/right survivors of 3; {fell:?}");
}

/// The paper's push test at 10 seeded random phases per side (4 s + U(0, 0.8 s), seed 2007), 8 s
/// walks. Prints survivors; GAIT picks the gait, LIMIT_JOINTS and LIMIT_SWEEPS the limit
/// settings ([`sim_from_env`]).
#[test]
#[ignore]
fn push_phases() {
    let gait = gait_from_env();
    let per: usize = std::env::var("PER").map_or(10, |s| s.parse().unwrap());
    let sim = sim_from_env();
    let (ok, fell) = push_survival(&gait, 4.0, per, 8.0, 2007, &sim);
    println!("front/back/left/right survived of {per}: {ok:?}; {fell:?}");
}
