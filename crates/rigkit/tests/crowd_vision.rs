//! Vision-based steering (`crowd::vision`, `crowd::vision_steer`): everyone home without
//! penetration on the circle and the 90° crossing, the pair at 90° avoiding earlier than ORCA
//! (same radius and speed, measured), and the same bits at 1 and 2 threads.

use rigkit::crowd::scenarios::{self, ModelKind, Options, Scenario};
use rigkit::crowd::{Metrics, Onset, Report};

const VISION: [ModelKind; 2] = [ModelKind::Vision, ModelKind::VisionGradient];

fn build(name: &str, agents: usize, model: ModelKind, threads: usize) -> Scenario {
    scenarios::build(
        name,
        &Options {
            agents,
            model: Some(model),
            seed: 0,
            threads,
        },
    )
    .unwrap()
}

/// Runs until all arrive or the scenario's step limit: the report and the avoidance onsets.
fn run(name: &str, agents: usize, model: ModelKind) -> (Report, Onset) {
    run_with(name, agents, model, |_| {})
}

/// [`run`], calling `each` after every step.
fn run_with(
    name: &str,
    agents: usize,
    model: ModelKind,
    mut each: impl FnMut(&rigkit::crowd::Sim),
) -> (Report, Onset) {
    let mut sc = build(name, agents, model, 1);
    let mut m = Metrics::new(&sc.sim, sc.metrics);
    let mut onset = Onset::new(&sc.sim, 0.1);
    while sc.sim.step_count() < sc.max_steps && !m.all_arrived() {
        sc.sim.step().unwrap();
        m.observe(&sc.sim);
        onset.observe(&sc.sim);
        each(&sc.sim);
    }
    (m.report(&sc.sim), onset)
}

/// Lane formation in the corridor: over the steps with at least `least` agents in its middle
/// 10 m, the mean share of them walking on their own right-hand half (as in tests/crowd.rs's
/// corridor test: walking towards +x, an agent's right is -y), and the number of such steps.
fn corridor_lanes(agents: usize, model: ModelKind, least: usize) -> (Report, f64, usize) {
    let start = build("corridor", agents, model, 1);
    let rightward: Vec<bool> = start
        .sim
        .agents
        .position
        .iter()
        .map(|p| p.x < 0.0)
        .collect();
    let (mut share, mut steps) = (0.0, 0);
    let (r, _) = run_with("corridor", agents, model, |sim| {
        let (mut centre, mut on_right) = (0, 0);
        for (i, p) in sim.agents.position.iter().enumerate() {
            if p.x.abs() < 5.0 {
                centre += 1;
                on_right += usize::from((p.y < 0.0) == rightward[i]);
            }
        }
        if centre >= least {
            share += on_right as f64 / centre as f64;
            steps += 1;
        }
    });
    (r, share / steps.max(1) as f64, steps)
}

fn assert_home_and_apart(what: &str, r: &Report) {
    eprintln!("{what}: {r:?}");
    assert!(
        r.all_arrived.is_some(),
        "{what}: {} of {} home",
        r.arrived,
        r.agents
    );
    assert_eq!(
        r.overlap_pair_steps[1], 0,
        "{what}: pair-steps above 5% penetration (deepest {:.3})",
        r.max_penetration
    );
}

#[test]
#[cfg_attr(debug_assertions, ignore = "release only")]
fn vision_circle_100_all_home_without_penetration() {
    std::thread::scope(|s| {
        for model in VISION {
            s.spawn(move || {
                let (r, _) = run("circle", 100, model);
                assert_home_and_apart(&format!("circle 100 {model:?}"), &r);
            });
        }
    });
}

#[test]
#[cfg_attr(debug_assertions, ignore = "release only")]
fn vision_crossing_all_home_without_penetration() {
    for model in VISION {
        let (r, _) = run("crossing", 40, model);
        assert_home_and_apart(&format!("crossing 40 {model:?}"), &r);
    }
}

/// Two pedestrians (0.3 m, 1.3 m/s) crossing at 90°: the distance between them when the first
/// of them leaves its straight line by 3 cm (a tenth of its radius). Vision anticipates
/// (Ondřej's threshold grows with ttca); ORCA moves only once the velocity obstacle of its
/// 2 s horizon is entered.
#[test]
fn vision_pair_at_90_degrees_avoids_earlier_than_orca() {
    let onset_distance = |model| {
        let (r, onset) = run("crossing", 2, model);
        assert_home_and_apart(&format!("pair {model:?}"), &r);
        let d = (0..2)
            .filter_map(|id| onset.onset(id))
            .map(|o| o.nearest)
            .fold(0.0f32, f32::max);
        let offsets = [onset.max_offset(0), onset.max_offset(1)];
        eprintln!("{model:?}: avoidance starts {d:.2} m apart, largest offsets {offsets:?} m");
        d
    };
    let orca = onset_distance(ModelKind::Orca);
    for model in VISION {
        let d = onset_distance(model);
        assert!(
            d > orca,
            "{model:?} starts avoiding {d:.2} m apart, ORCA {orca:.2} m apart"
        );
    }
}

#[test]
fn vision_same_bits_at_1_and_2_threads() {
    for model in VISION {
        // More agents than a chunk of the team (256), so that both threads work.
        for (name, agents, steps) in [("circle", 600, 40), ("field", 600, 60)] {
            let mut one = build(name, agents, model, 1);
            let mut two = build(name, agents, model, 2);
            for _ in 0..steps {
                one.sim.step().unwrap();
                two.sim.step().unwrap();
            }
            let bits = |sc: &Scenario| -> Vec<u32> {
                let a = &sc.sim.agents;
                a.position
                    .iter()
                    .chain(&a.velocity)
                    .flat_map(|p| [p.x.to_bits(), p.y.to_bits()])
                    .collect()
            };
            assert_eq!(bits(&one), bits(&two), "{name} {model:?}");
            // Moving, not frozen: the comparison is of a live run.
            assert!(one.sim.agents.velocity.iter().any(|v| v.length() > 0.5));
        }
    }
}

/// The dense scenes that jam a model without reciprocity: corridor counter-flow, the door of
/// the bottleneck and the pillar field, 100 agents each. Both vision models get everyone home
/// within the scenario's step limit (no jam, no deadlock) with no pair-step above 10%
/// penetration, Ondřej's none above 5% (its walkers at rest on their spots give way,
/// `VisionParams::give_way`); the gradient model's pair-steps above 5% (one at the door) are
/// printed beside ORCA's, not asserted.
#[test]
#[cfg_attr(debug_assertions, ignore = "release only")]
fn vision_dense_scenes_do_not_jam() {
    for name in ["corridor", "bottleneck", "field"] {
        std::thread::scope(|s| {
            let orca = s.spawn(move || run(name, 100, ModelKind::Orca).0);
            let runs: Vec<_> = VISION
                .into_iter()
                .map(|model| s.spawn(move || (model, run(name, 100, model).0)))
                .collect();
            let orca = orca.join().unwrap();
            eprintln!("{name} 100 Orca: {orca:?}");
            for h in runs {
                let (model, r) = h.join().unwrap();
                eprintln!(
                    "{name} 100 {model:?}: {} of 100 home, at step {:?} (ORCA {:?}), path efficiency {:.3} (ORCA {:.3}), time ratio {:.3} (ORCA {:.3}), pair-steps above 5% {} (ORCA {}), deepest {:.3} (ORCA {:.3}); {r:?}",
                    r.arrived,
                    r.all_arrived,
                    orca.all_arrived,
                    r.mean_path_efficiency,
                    orca.mean_path_efficiency,
                    r.mean_time_ratio,
                    orca.mean_time_ratio,
                    r.overlap_pair_steps[1],
                    orca.overlap_pair_steps[1],
                    r.max_penetration,
                    orca.max_penetration
                );
                assert_eq!(r.overlap_pair_steps[2], 0, "{name} {model:?}: above 10%");
                assert!(
                    r.all_arrived.is_some(),
                    "{name} {model:?}: {} of 100 home",
                    r.arrived
                );
                if model == ModelKind::Vision {
                    assert_eq!(r.overlap_pair_steps[1], 0, "{name} {model:?}: above 5%");
                }
            }
        });
    }
}

/// The circle of 1,000 (RVO2's circle parameters, everyone through the middle): both vision
/// models get everyone home; Ondřej's with no pair-step above 5% penetration. The gradient
/// model's are printed, not asserted: in the 2026-12-25 run it had 1,058 pair-steps above 5%
/// (deepest 11.8%) in the middle's crush, where ORCA and Ondřej had none (docs/bench/crowd.md).
#[test]
#[ignore = "about 25 min on 2 cores: run with --ignored (docs/bench/crowd.md)"]
fn vision_circle_1000_all_home() {
    std::thread::scope(|s| {
        let orca = s.spawn(|| run("circle", 1000, ModelKind::Orca).0);
        let vision: Vec<_> = VISION
            .into_iter()
            .map(|model| s.spawn(move || (model, run("circle", 1000, model).0)))
            .collect();
        let orca = orca.join().unwrap();
        eprintln!("circle 1000 Orca: {orca:?}");
        for h in vision {
            let (model, r) = h.join().unwrap();
            eprintln!(
                "circle 1000 {model:?}: home at step {:?} (ORCA {:?}), path efficiency {:.3} (ORCA {:.3}), time ratio {:.3} (ORCA {:.3}), pair-steps above 5% {} (ORCA {}); {r:?}",
                r.all_arrived, orca.all_arrived, r.mean_path_efficiency, orca.mean_path_efficiency, r.mean_time_ratio, orca.mean_time_ratio, r.overlap_pair_steps[1], orca.overlap_pair_steps[1]
            );
            if model == ModelKind::Vision {
                assert_home_and_apart(&format!("circle 1000 {model:?}"), &r);
            } else {
                assert!(r.all_arrived.is_some(), "circle 1000 {model:?}: {r:?}");
            }
        }
    });
}

/// Lanes in the corridor's counter-flow (100 agents): where the streams cross, most agents of
/// each vision model walk on their own right-hand half, as ORCA's do (printed beside). Whether
/// they all get home is `vision_dense_scenes_do_not_jam`'s question.
#[test]
#[cfg_attr(debug_assertions, ignore = "release only")]
fn vision_corridor_forms_lanes() {
    let (_, orca, orca_steps) = corridor_lanes(100, ModelKind::Orca, 20);
    eprintln!("corridor 100 Orca: {orca:.3} on their right over {orca_steps} steps");
    for model in VISION {
        let (r, lanes, steps) = corridor_lanes(100, model, 20);
        eprintln!(
            "corridor 100 {model:?}: {lanes:.3} on their right over {steps} steps (ORCA {orca:.3}), {} of 100 home",
            r.arrived
        );
        assert!(
            steps > 20,
            "{model:?}: the streams never met ({steps} steps)"
        );
        assert!(
            lanes > 0.8,
            "{model:?}: {lanes:.3} of the crossing on its right"
        );
    }
}
