//! SIMBICON on the procedural humanoid: it walks at about 1 m/s, survives the paper's 350 N ×
//! 0.2 s push from behind and the sides, a fall is detected, and a walk is the same at 1 and 2
//! threads. `probe` (ignored) runs a walk from GAIT (a gait JSON), SECS and PUSH (`;`-separated).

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

/// The gait of the JSON file named by GAIT, or the default gait (for the ignored probes).
fn gait_from_env() -> Gait {
    match std::env::var("GAIT") {
        Ok(p) => serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap(),
        Err(_) => Gait::default(),
    }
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

#[test]
fn survives_a_350_newton_push_from_behind_and_the_sides() {
    for dir in ["back", "left", "right"] {
        let push = format!("350N@4s:{dir},0.2s");
        let r = run(&[&push], 7.0);
        eprintln!("{push}: fell {:?}, {:.2} m", r.fell_at, r.distance);
        assert_eq!(r.fell_at, None, "{push}: {r:?}");
    }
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

#[test]
#[ignore]
fn probe() {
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
fn optimisation_is_the_same_at_one_and_two_threads() {
    use rigkit_physics::optimise::{optimise, Objective};
    let (desc, asset) = setup();
    let objective = Objective {
        speed: 1.2,
        seconds: 1.5,
        pushed: Vec::new(),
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

/// The paper's push test: 350 N × 0.2 s on the pelvis from each side at 10 seeded random phases
/// of the gait cycle (start 4 s + U(0, 0.8 s)), 8 s walks. Prints survivors; GAIT picks the gait.
#[test]
#[ignore]
fn push_phases() {
    let (desc, asset) = setup();
    let gait = gait_from_env();
    let mut rng = rigkit_physics::cma_es::Rng::new(2007);
    for dir in ["front", "back", "left", "right"] {
        let mut ok = 0;
        let mut fell = Vec::new();
        for _ in 0..10 {
            let at = 4.0 + 0.8 * rng.uniform();
            let p = Push::parse(&format!("350N@{at:.3}s:{dir},0.2s")).unwrap();
            let sim = SimSettings::default();
            let r = walk(&desc, &asset.skeleton, &gait, &sim, &[p], 8.0, None).unwrap();
            match r.fell_at {
                None => ok += 1,
                Some(t) => fell.push(format!("{at:.2}s->fell {t:.2}s")),
            }
        }
        println!("{dir}: {ok}/10 survived {fell:?}");
    }
}
