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
    let mut sc = build(name, agents, model, 1);
    let mut m = Metrics::new(&sc.sim, sc.metrics);
    let mut onset = Onset::new(&sc.sim, 0.1);
    while sc.sim.step_count() < sc.max_steps && !m.all_arrived() {
        sc.sim.step().unwrap();
        m.observe(&sc.sim);
        onset.observe(&sc.sim);
    }
    (m.report(&sc.sim), onset)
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
