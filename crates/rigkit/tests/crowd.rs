//! Crowd simulation: what each model and behaviour must do, checked against geometry and
//! closed forms (intercept times, conservation of the straight-line distance), and the circle
//! quality bar measured against RVO2 2.0.3's figures on this machine.

use glam::Vec2;
use rigkit::crowd::scenarios::{self, Options};
use rigkit::crowd::Obstacles;
use rigkit::crowd::OrcaParams;
use rigkit::crowd::{connected_groups, group_polarisation, polarisation, MetricParams, Metrics};
use rigkit::crowd::{AgentDef, Model, Report, Sim, SimParams};
use rigkit::crowd::{Behaviour, Steering};

fn orca_sim(params: OrcaParams, dt: f32) -> Sim {
    Sim::new(SimParams {
        dt,
        model: Model::Orca(params),
        keep_right: 0.02,
        jitter: 1e-4,
        contact_sweeps: 16,
        ..Default::default()
    })
    .unwrap()
}

/// A built-in scenario with the default model.
fn scenario(name: &str, agents: usize, seed: u64, threads: usize) -> scenarios::Scenario {
    scenarios::build(
        name,
        &Options {
            agents,
            model: None,
            seed,
            threads,
        },
    )
    .unwrap()
}

/// Runs until all arrive or `max_steps`; the report.
fn run(sim: &mut Sim, metrics: MetricParams, max_steps: u64) -> Report {
    let mut m = Metrics::new(sim, metrics);
    while sim.step_count() < max_steps && !m.all_arrived() {
        sim.step().unwrap();
        m.observe(sim);
    }
    m.report(sim)
}

/// RVO2 2.0.3 on this machine (circle, 1,000 agents): 10,690 steps, efficiency 0.930,
/// 11,148 pair-steps above 10% penetration, 22% at most. The bar: no pair-step above 5%,
/// all home within 10,120 steps, efficiency at least 0.945, over five jittered starts.
#[test]
#[cfg_attr(debug_assertions, ignore = "release only: 5 × 10⁷ agent-steps")]
fn circle_1000_beats_rvo2() {
    let reports: Vec<Report> = std::thread::scope(|s| {
        let handles: Vec<_> = (1..=5u64)
            .map(|seed| {
                s.spawn(move || {
                    let mut sc = scenario("circle", 1000, seed, 1);
                    run(&mut sc.sim, sc.metrics, 10_120)
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for (seed, r) in reports.iter().enumerate() {
        eprintln!("seed {}: {r:?}", seed + 1);
        assert_eq!(
            r.overlap_pair_steps[1],
            0,
            "seed {}: pair-steps above 5% penetration",
            seed + 1
        );
        assert!(
            r.all_arrived.is_some_and(|s| s <= 10_120),
            "seed {}: not all arrived",
            seed + 1
        );
        assert!(
            r.mean_path_efficiency >= 0.945,
            "seed {}: efficiency {}",
            seed + 1,
            r.mean_path_efficiency
        );
    }
}

/// A smaller circle in debug builds: same properties.
#[test]
fn circle_100_arrives_without_overlap() {
    let mut sc = scenario("circle", 100, 3, 1);
    let r = run(&mut sc.sim, sc.metrics, 3000);
    assert_eq!(r.arrived, 100);
    assert_eq!(r.overlap_pair_steps[1], 0, "{r:?}");
    assert!(r.mean_path_efficiency > 0.92, "{r:?}");
}

fn add(sim: &mut Sim, p: Vec2, goal: Vec2) {
    sim.agents
        .add(&AgentDef {
            position: p,
            goal,
            radius: 0.5,
            pref_speed: 1.0,
            max_speed: 1.5,
            ..Default::default()
        })
        .unwrap();
}

/// Perfectly symmetric set-ups where plain velocity obstacles can freeze: all must arrive,
/// within twice the ideal time, and never overlap by more than 5%.
#[test]
fn symmetric_encounters_never_deadlock() {
    let params = OrcaParams {
        neighbour_dist: 10.0,
        max_neighbours: 10,
        time_horizon: 3.0,
        time_horizon_obst: 2.0,
    };
    let tol = MetricParams {
        goal_tolerance: Some(0.2),
        ..Default::default()
    };
    // Head-on pair.
    let mut sim = orca_sim(params, 0.1);
    add(&mut sim, Vec2::new(-5.0, 0.0), Vec2::new(5.0, 0.0));
    add(&mut sim, Vec2::new(5.0, 0.0), Vec2::new(-5.0, 0.0));
    let r = run(&mut sim, tol, 400);
    assert_eq!(r.arrived, 2, "head-on: {r:?}");
    assert!(
        r.max_time_ratio < 2.0 && r.overlap_pair_steps[1] == 0,
        "head-on: {r:?}"
    );

    // Four-way crossing: three agents from each side, all through the centre.
    let mut sim = orca_sim(params, 0.1);
    for k in 0..4 {
        let d = Vec2::from_angle(k as f32 * std::f32::consts::FRAC_PI_2);
        for lane in -1..=1 {
            let off = d.perp() * lane as f32 * 1.2;
            add(&mut sim, -d * 8.0 + off, d * 8.0 + off);
        }
    }
    let r = run(&mut sim, tol, 800);
    assert_eq!(r.arrived, 12, "crossing: {r:?}");
    assert!(
        r.max_time_ratio < 2.0 && r.overlap_pair_steps[1] == 0,
        "crossing: {r:?}"
    );

    // A convex obstacle exactly in the way, and a pair meeting behind it.
    let mut sim = orca_sim(params, 0.1);
    sim.obstacles
        .add_polygon(&[
            Vec2::new(-1.0, -1.0),
            Vec2::new(1.0, -1.0),
            Vec2::new(1.0, 1.0),
            Vec2::new(-1.0, 1.0),
        ])
        .unwrap();
    sim.steering = vec![Steering {
        terms: vec![(Behaviour::GoalAround { slowing: 1.0 }, 1.0)],
    }];
    add(&mut sim, Vec2::new(-6.0, 0.0), Vec2::new(6.0, 0.0));
    add(&mut sim, Vec2::new(6.0, 0.0), Vec2::new(-6.0, 0.0));
    let mut m = Metrics::new(&sim, tol);
    while sim.step_count() < 600 && !m.all_arrived() {
        sim.step().unwrap();
        m.observe(&sim);
        for &p in &sim.agents.position {
            assert!(
                sim.obstacles.distance(p) >= 0.5 - 1e-3 && !sim.obstacles.contains(p),
                "entered the obstacle at {p}"
            );
        }
    }
    let r = m.report(&sim);
    assert_eq!(r.arrived, 2, "obstacle: {r:?}");
}

/// RVO2's blocks example and the pedestrian scenarios: everyone gets through.
#[test]
fn scenarios_complete() {
    for (name, agents) in [("blocks", 100), ("corridor", 60), ("bottleneck", 40)] {
        let mut sc = scenario(name, agents, 1, 1);
        let r = run(&mut sc.sim, sc.metrics, sc.max_steps);
        assert_eq!(r.arrived, agents, "{name}: {r:?}");
        assert_eq!(r.overlap_pair_steps[2], 0, "{name}: {r:?}");
        let sim = &sc.sim;
        for i in 0..sim.agents.len() {
            assert!(
                sim.obstacles.distance(sim.agents.position[i]) > 0.9 * sim.agents.radius[i],
                "{name}: agent in a wall"
            );
        }
    }
}

/// Two streams of 200 in the corridor keep to their right and pass in lanes: in the crossing
/// (the middle 10 m, while 40 agents or more are in it) over 85% of them walk on their own
/// right-hand half. With the tie-breaking bias alone the fronts locked (0 of 300 home at
/// 600 s). Pushed back past their starts, agents stay between the walls and the closed ends
/// (with open ends, 5 of 200 ended up behind a wall), and everyone gets home.
#[test]
#[cfg_attr(debug_assertions, ignore = "release only: 400 agents, ~1,700 steps")]
fn corridor_streams_form_lanes_and_stay_inside() {
    let mut sc = scenario("corridor", 400, 0, 1);
    let (lo, hi) = sc.sim.obstacles.point.iter().fold(
        (Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    );
    // Walking towards +x (started at x < 0), an agent's right is -y.
    let rightward: Vec<bool> = sc.sim.agents.position.iter().map(|p| p.x < 0.0).collect();
    let mut m = Metrics::new(&sc.sim, sc.metrics);
    let (mut lane_share, mut crossing_steps) = (0.0, 0);
    while sc.sim.step_count() < sc.max_steps && !m.all_arrived() {
        sc.sim.step().unwrap();
        m.observe(&sc.sim);
        let (mut centre, mut on_right) = (0, 0);
        for (i, &p) in sc.sim.agents.position.iter().enumerate() {
            let r = sc.sim.agents.radius[i];
            assert!(
                p.cmpge(lo + 0.9 * r).all() && p.cmple(hi - 0.9 * r).all(),
                "step {}: agent {i} at {p} is outside the corridor",
                sc.sim.step_count()
            );
            if p.x.abs() < 5.0 {
                centre += 1;
                on_right += usize::from((p.y < 0.0) == rightward[i]);
            }
        }
        if centre >= 40 {
            lane_share += on_right as f64 / centre as f64;
            crossing_steps += 1;
        }
    }
    let r = m.report(&sc.sim);
    assert_eq!(r.arrived, 400, "{r:?}");
    assert_eq!(r.overlap_pair_steps[2], 0, "{r:?}");
    assert!(
        crossing_steps > 20,
        "the streams never met: {crossing_steps} steps"
    );
    let lanes = lane_share / crossing_steps as f64;
    assert!(lanes > 0.85, "{lanes:.3} of the crossing on its right");
    println!(
        "corridor 400: home at step {}, {lanes:.3} on their right over {crossing_steps} steps",
        r.steps
    );
}

/// Same input, same bits, whatever the thread count, for each model.
#[test]
fn deterministic_across_threads() {
    for (name, model) in [
        ("circle", None),
        ("flock", None),
        ("jam", None),
        ("corridor", Some(scenarios::ModelKind::Forces)),
    ] {
        let state = |threads| {
            let mut sc = scenarios::build(
                name,
                &Options {
                    agents: 600,
                    model,
                    seed: 2,
                    threads,
                },
            )
            .unwrap();
            for _ in 0..60 {
                sc.sim.step().unwrap();
            }
            (
                sc.sim.agents.position.clone(),
                sc.sim.agents.velocity.clone(),
            )
        };
        let (a, b) = (state(1), state(2));
        assert!(
            a.0.iter()
                .zip(&b.0)
                .all(|(x, y)| x.x.to_bits() == y.x.to_bits() && x.y.to_bits() == y.y.to_bits()),
            "{name}"
        );
        assert!(
            a.1.iter()
                .zip(&b.1)
                .all(|(x, y)| x.x.to_bits() == y.x.to_bits() && x.y.to_bits() == y.y.to_bits()),
            "{name}"
        );
    }
}

/// A flock of 1,000 boids with headings spread over a half-turn aligns (polarisation > 0.9) and stays aligned,
/// and no two boids ever overlap.
#[test]
#[cfg_attr(debug_assertions, ignore = "release only")]
fn flock_aligns_without_overlap() {
    let mut sc = scenario("flock", 1000, 4, 1);
    let start = polarisation(&sc.sim.agents.velocity);
    assert!(start < 0.7, "starts loose: {start}");
    let mut m = Metrics::new(&sc.sim, sc.metrics);
    for step in 1..=1200 {
        sc.sim.step().unwrap();
        m.observe(&sc.sim);
        if step >= 300 && step % 50 == 0 {
            let p = polarisation(&sc.sim.agents.velocity);
            assert!(p > 0.9, "step {step}: polarisation {p}");
        }
    }
    let r = m.report(&sc.sim);
    assert_eq!(r.overlap_pair_steps[0], 0, "{r:?}");
}

/// Brute-force groups for the check of `connected_groups`: every pair within `radius` merged,
/// groups as sorted index sets, in any order.
fn brute_groups(p: &[Vec2], radius: f32) -> Vec<Vec<usize>> {
    let mut label: Vec<usize> = (0..p.len()).collect();
    let mut changed = true;
    while changed {
        changed = false;
        for i in 0..p.len() {
            for j in 0..p.len() {
                if (p[i] - p[j]).length() <= radius && label[j] < label[i] {
                    label[i] = label[j];
                    changed = true;
                }
            }
        }
    }
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for l in 0..p.len() {
        let g: Vec<usize> = (0..p.len()).filter(|&i| label[i] == l).collect();
        if !g.is_empty() {
            groups.push(g);
        }
    }
    groups.sort();
    groups
}

/// 1,000 boids from random positions in a square and headings uniform over the circle
/// (polarisation ~0): they split into two to seven flocks heading different ways (the plain
/// polarisation of the whole swarm then means little), so alignment is measured per connected
/// flock (boids linked by chains within the alignment radius), weighted by flock size. From
/// 20 s to 75 s it stays above 0.9 (0.95–0.99 once formed) for five seeds, and no two boids
/// ever overlap. Not every start is this quick: with seed 6 the largest group stays at 0.4–0.7
/// until ~40 s and passes 0.9 at ~50 s.
#[test]
#[cfg_attr(debug_assertions, ignore = "release only")]
fn swarm_from_random_start_forms_aligned_flocks() {
    for seed in 1..=5 {
        let mut sc = scenario("swarm", 1000, seed, 1);
        let link = match sc.sim.params().model {
            Model::Boids(b) => b.alignment.radius,
            _ => unreachable!("the swarm is boids"),
        };
        let start = polarisation(&sc.sim.agents.velocity);
        assert!(start < 0.15, "seed {seed}: starts disordered: {start}");
        let mut m = Metrics::new(&sc.sim, sc.metrics);
        m.observe(&sc.sim);
        let mut flocks = 0;
        for step in 1..=1500 {
            sc.sim.step().unwrap();
            m.observe(&sc.sim);
            if step >= 400 && step % 50 == 0 {
                let groups = connected_groups(&sc.sim.agents.position, link);
                let p = group_polarisation(&sc.sim.agents.velocity, &groups);
                assert!(
                    p > 0.9,
                    "seed {seed} step {step}: polarisation within flocks {p}"
                );
                flocks = groups.len();
                if step % 500 == 0 {
                    let mut sorted = groups.clone();
                    sorted.sort();
                    assert_eq!(
                        sorted,
                        brute_groups(&sc.sim.agents.position, link),
                        "seed {seed}"
                    );
                }
            }
        }
        assert!(flocks <= 8, "seed {seed}: {flocks} flocks");
        let r = m.report(&sc.sim);
        assert_eq!(r.overlap_pair_steps[0], 0, "seed {seed}: {r:?}");
        println!("seed {seed}: {flocks} flocks at 75 s, start polarisation {start:.3}");
    }
}

/// The swarm scenario's boids moved to a start drawn with SplitMix64 ([`rigkit::rng::Rng`]), not
/// the scenario's own generator: positions uniform in the same square by random sequential
/// addition (no two touching), headings uniform over the circle at 1 m/s.
fn splitmix_start(sim: &mut Sim, seed: u64) {
    let mut rng = rigkit::rng::Rng(seed);
    let n = sim.agents.len();
    let side = (n as f32).sqrt() * 2.2;
    let clearance = 2.0 * 0.5 * 1.1;
    let mut placed: Vec<Vec2> = Vec::with_capacity(n);
    while placed.len() < n {
        let p = Vec2::new(rng.symmetric(), rng.symmetric()) * side * 0.5;
        if placed
            .iter()
            .all(|q| (*q - p).length_squared() > clearance * clearance)
        {
            placed.push(p);
        }
    }
    for (i, p) in placed.into_iter().enumerate() {
        sim.agents.position[i] = p;
        sim.agents.goal[i] = p;
        sim.agents.velocity[i] = Vec2::from_angle(rng.next_f32() * std::f32::consts::TAU);
    }
}

/// 1,000 boids from random positions in a square and headings uniform over the circle
/// (polarisation ~0), drawn with SplitMix64 for seeds 1 to 5 (the library's generator, not the
/// scenario's, so the bar is not tuned to one generator's starts). They split into a few
/// flocks heading different ways (the plain polarisation of the whole swarm then means
/// little), so alignment is measured per connected flock (boids linked by chains within the
/// alignment radius), weighted by flock size. What is checked, and why it holds: alignment,
/// cohesion and separation make each connected group settle to one heading, but how long that
/// takes depends on the start (patches heading opposite ways inside one group take longest to
/// resolve: with the scenario's own seed 6 the largest group stays at 0.4–0.7 until ~40 s).
/// So the test asks for the end state, not a speed: from 50 s to 75 s the polarisation
/// within flocks stays above 0.9 for every seed, at most eight flocks remain, and no two
/// boids ever overlap. The step at which each seed first stays above 0.9 is printed (24 Dec
/// 2026: steps 600, 200, 350, 500, 350 for seeds 1–5, with 4–6 flocks at 75 s; 19 s release).
#[test]
#[cfg_attr(debug_assertions, ignore = "release only")]
fn swarm_from_splitmix64_starts_forms_aligned_flocks() {
    for seed in 1..=5 {
        let mut sc = scenario("swarm", 1000, seed, 1);
        splitmix_start(&mut sc.sim, seed);
        let link = match sc.sim.params().model {
            Model::Boids(b) => b.alignment.radius,
            _ => unreachable!("the swarm is boids"),
        };
        let start = polarisation(&sc.sim.agents.velocity);
        assert!(start < 0.15, "seed {seed}: starts disordered: {start}");
        let mut m = Metrics::new(&sc.sim, sc.metrics);
        m.observe(&sc.sim);
        let (mut flocks, mut settled) = (0, None);
        for step in 1..=1500 {
            sc.sim.step().unwrap();
            m.observe(&sc.sim);
            if step % 50 == 0 {
                let groups = connected_groups(&sc.sim.agents.position, link);
                let p = group_polarisation(&sc.sim.agents.velocity, &groups);
                match (p > 0.9, settled) {
                    (true, None) => settled = Some(step),
                    (false, _) => settled = None,
                    _ => {}
                }
                assert!(
                    step < 1000 || p > 0.9,
                    "seed {seed} step {step}: polarisation within flocks {p}"
                );
                flocks = groups.len();
                if step % 500 == 0 {
                    let mut sorted = groups.clone();
                    sorted.sort();
                    assert_eq!(
                        sorted,
                        brute_groups(&sc.sim.agents.position, link),
                        "seed {seed}"
                    );
                }
            }
        }
        assert!(flocks <= 8, "seed {seed}: {flocks} flocks");
        let r = m.report(&sc.sim);
        assert_eq!(r.overlap_pair_steps[0], 0, "seed {seed}: {r:?}");
        println!(
            "seed {seed}: {flocks} flocks at 75 s, start polarisation {start:.3}, above 0.9 from step {settled:?}"
        );
    }
}

fn lone(behaviour: Behaviour, p: Vec2, v: Vec2) -> Sim {
    let mut sim = Sim::new(SimParams {
        dt: 0.05,
        ..Default::default()
    })
    .unwrap();
    sim.steering = vec![Steering {
        terms: vec![(behaviour, 1.0)],
    }];
    sim.agents
        .add(&AgentDef {
            position: p,
            velocity: v,
            goal: p,
            radius: 0.3,
            pref_speed: 1.5,
            max_speed: 1.5,
            ..Default::default()
        })
        .unwrap();
    sim
}

/// Pursuit intercepts a target walking a straight line, no later than 10% after the optimal
/// interception time t* (|q0 + u t* − p0| = s t*, closed form), and sooner than plain seek.
#[test]
fn pursuit_intercepts() {
    let (p0, q0, u, s) = (
        Vec2::ZERO,
        Vec2::new(10.0, 0.0),
        Vec2::new(0.0, 1.0),
        1.5f32,
    );
    // (u·u − s²) t² + 2 (d·u) t + d·d = 0 with d = q0 − p0.
    let d = q0 - p0;
    let (a, b, c) = (u.dot(u) - s * s, 2.0 * d.dot(u), d.dot(d));
    let t_star = (-b - (b * b - 4.0 * a * c).sqrt()) / (2.0 * a);
    let chase = |behaviour: Behaviour| {
        let mut sim = lone(behaviour, p0, Vec2::ZERO);
        sim.steering.push(Steering { terms: vec![] });
        // The target: a moving obstacle (responsibility 0) walking at `u`.
        let id = sim
            .agents
            .add(&AgentDef {
                position: q0,
                velocity: u,
                goal: q0,
                radius: 0.3,
                pref_speed: 1.0,
                max_speed: 1.0,
                responsibility: 0.0,
                steering: 1,
            })
            .unwrap();
        sim.steering[1] = Steering {
            terms: vec![(Behaviour::Seek(q0 + u * 1e4), 1.0)],
        };
        let target = sim.agents.index_of(id).unwrap();
        while sim.step_count() < 2000 {
            sim.step().unwrap();
            // Contact (ORCA keeps the two discs, 0.6 m together, from overlapping).
            if (sim.agents.position[0] - sim.agents.position[target]).length() < 0.7 {
                return sim.time();
            }
        }
        f32::INFINITY
    };
    let pursue = chase(Behaviour::Pursue {
        target: 1,
        max_prediction: 20.0,
    });
    let seek_time = {
        // Seek the target's current position each step: a pursuit without prediction.
        let mut sim = lone(Behaviour::Seek(q0), p0, Vec2::ZERO);
        let mut q = q0;
        while sim.step_count() < 4000 && (sim.agents.position[0] - q).length() >= 0.7 {
            sim.steering[0] = Steering {
                terms: vec![(Behaviour::Seek(q), 1.0)],
            };
            sim.step().unwrap();
            q += u * sim.params().dt;
        }
        sim.time()
    };
    assert!(
        pursue <= t_star * 1.1,
        "pursuit {pursue} s vs optimal {t_star} s"
    );
    assert!(pursue < seek_time, "pursuit {pursue} s, seek {seek_time} s");
}

#[test]
fn arrive_stops_at_target() {
    let target = Vec2::new(6.0, -3.0);
    let mut sim = lone(
        Behaviour::Arrive {
            target,
            slowing: 2.0,
        },
        Vec2::ZERO,
        Vec2::ZERO,
    );
    for _ in 0..400 {
        sim.step().unwrap();
    }
    assert!((sim.agents.position[0] - target).length() < 0.02);
    assert!(sim.agents.velocity[0].length() < 0.02);
}

#[test]
fn flee_and_evade_increase_distance() {
    let from = Vec2::new(1.0, 0.5);
    let mut sim = lone(
        Behaviour::Flee { from, panic: 20.0 },
        Vec2::ZERO,
        Vec2::ZERO,
    );
    let mut last = (sim.agents.position[0] - from).length();
    for _ in 0..100 {
        sim.step().unwrap();
        let d = (sim.agents.position[0] - from).length();
        assert!(d > last, "flee got closer");
        last = d;
    }
    assert!(last > 7.0);
}

/// Reynolds' feeler alone (no ORCA obstacle half-planes, no contact projection, a force model
/// that ignores obstacles) keeps the agent out of a box lying across its way.
#[test]
fn obstacle_avoidance_never_enters() {
    for offset in [0.0f32, 0.3, -0.7] {
        let mut sim = Sim::new(SimParams {
            dt: 0.05,
            model: Model::Forces(Default::default()),
            ..Default::default()
        })
        .unwrap();
        let mut obstacles = Obstacles::default();
        obstacles
            .add_polygon(&[
                Vec2::new(4.0, -1.5),
                Vec2::new(6.0, -1.5),
                Vec2::new(6.0, 1.5),
                Vec2::new(4.0, 1.5),
            ])
            .unwrap();
        sim.obstacles = obstacles;
        let goal = Vec2::new(12.0, offset);
        sim.steering = vec![Steering {
            terms: vec![
                (Behaviour::Goal { slowing: 1.0 }, 0.5),
                (Behaviour::AvoidObstacles { lookahead: 2.0 }, 1.0),
            ],
        }];
        sim.agents
            .add(&AgentDef {
                position: Vec2::new(0.0, offset),
                goal,
                radius: 0.3,
                pref_speed: 1.3,
                max_speed: 1.8,
                ..Default::default()
            })
            .unwrap();
        for _ in 0..600 {
            sim.step().unwrap();
            let p = sim.agents.position[0];
            assert!(
                sim.obstacles.distance(p) > 0.3 && !sim.obstacles.contains(p),
                "entered at {p} (offset {offset})"
            );
        }
        assert!(
            (sim.agents.position[0] - goal).length() < 0.5,
            "offset {offset}: stuck at {}",
            sim.agents.position[0]
        );
    }
}

#[test]
fn path_following_stays_on_path_and_reaches_its_end() {
    let path = vec![
        Vec2::ZERO,
        Vec2::new(10.0, 0.0),
        Vec2::new(10.0, 8.0),
        Vec2::new(0.0, 8.0),
    ];
    let mut sim = lone(
        Behaviour::FollowPath {
            path: path.clone(),
            carrot: 1.0,
        },
        Vec2::ZERO,
        Vec2::ZERO,
    );
    for _ in 0..800 {
        sim.step().unwrap();
        let p = sim.agents.position[0];
        let off = (0..3)
            .map(|k| rigkit::crowd::segment_distance_sq(p, path[k], path[k + 1]))
            .fold(f32::MAX, f32::min);
        assert!(off.sqrt() < 0.8, "left the path at {p}");
    }
    assert!((sim.agents.position[0] - path[3]).length() < 0.05);
}

#[test]
fn leader_following_and_wander() {
    let mut sim = lone(
        Behaviour::FollowLeader {
            leader: 1,
            behind: 2.0,
            slowing: 1.0,
        },
        Vec2::new(-5.0, 3.0),
        Vec2::ZERO,
    );
    sim.steering.push(Steering {
        terms: vec![(Behaviour::Seek(Vec2::new(1e4, 0.0)), 1.0)],
    });
    sim.agents
        .add(&AgentDef {
            position: Vec2::ZERO,
            goal: Vec2::ZERO,
            radius: 0.3,
            pref_speed: 1.0,
            max_speed: 1.0,
            responsibility: 0.0,
            steering: 1,
            ..Default::default()
        })
        .unwrap();
    for _ in 0..600 {
        sim.step().unwrap();
    }
    let behind = sim.agents.position[1] - Vec2::new(2.0, 0.0);
    assert!(
        (sim.agents.position[0] - behind).length() < 0.3,
        "follower at {}, slot {behind}",
        sim.agents.position[0]
    );

    // Wander: keeps the preferred speed and turns, by bounded amounts.
    let mut sim = lone(
        Behaviour::Wander {
            strength: 0.5,
            rate: 1.0,
        },
        Vec2::ZERO,
        Vec2::new(1.5, 0.0),
    );
    let mut headings = Vec::new();
    for _ in 0..400 {
        sim.step().unwrap();
        headings.push(sim.agents.velocity[0].to_angle());
    }
    let turns: Vec<f32> = headings
        .windows(2)
        .map(|w| {
            (w[1] - w[0] + std::f32::consts::PI).rem_euclid(std::f32::consts::TAU)
                - std::f32::consts::PI
        })
        .collect();
    assert!(turns.iter().any(|t| t.abs() > 1e-3) && turns.iter().all(|t| t.abs() < 0.2));
    assert!((sim.agents.velocity[0].length() - 1.5).abs() < 0.05);
}

/// A moving obstacle (responsibility 0) walks straight through a line of agents, who yield.
#[test]
fn agents_yield_to_moving_obstacles_and_can_be_removed() {
    let params = OrcaParams {
        neighbour_dist: 10.0,
        max_neighbours: 10,
        time_horizon: 3.0,
        time_horizon_obst: 2.0,
    };
    let mut sim = orca_sim(params, 0.1);
    sim.steering.push(Steering {
        terms: vec![(Behaviour::Seek(Vec2::new(0.0, 100.0)), 1.0)],
    });
    let bulldozer = sim
        .agents
        .add(&AgentDef {
            position: Vec2::new(0.0, -8.0),
            goal: Vec2::ZERO,
            radius: 1.0,
            pref_speed: 1.0,
            max_speed: 1.0,
            responsibility: 0.0,
            steering: 1,
            ..Default::default()
        })
        .unwrap();
    for k in -3..=3 {
        add(
            &mut sim,
            Vec2::new(k as f32 * 1.2, 0.0),
            Vec2::new(k as f32 * 1.2, 0.0),
        );
    }
    for step in 0..200 {
        if step == 100 {
            let i = sim.agents.index_of(3).unwrap();
            sim.agents.remove(i).unwrap();
        }
        sim.step().unwrap();
        let b = sim.agents.index_of(bulldozer).unwrap();
        assert!(
            (sim.agents.velocity[b] - Vec2::new(0.0, 1.0)).length() < 1e-4,
            "the obstacle kept its course"
        );
        for i in 0..sim.agents.len() {
            if i != b {
                let d = (sim.agents.position[i] - sim.agents.position[b]).length();
                assert!(
                    d > (1.5) * 0.95,
                    "step {step}: agent {i} overlapped the moving obstacle ({d})"
                );
            }
        }
    }
    assert_eq!(sim.agents.len(), 7);
}

#[test]
fn bad_input_is_an_error() {
    let o = Options {
        agents: 10,
        model: None,
        seed: 0,
        threads: 1,
    };
    assert!(scenarios::build("nowhere", &o).is_err());
    assert!(scenarios::build("circle", &Options { agents: 0, ..o }).is_err());
    assert!(Sim::new(SimParams {
        dt: 0.0,
        ..Default::default()
    })
    .is_err());
    assert!(Sim::new(SimParams {
        threads: 0,
        ..Default::default()
    })
    .is_err());
    let mut sim = Sim::new(SimParams::default()).unwrap();
    sim.agents
        .add(&AgentDef {
            steering: 9,
            ..Default::default()
        })
        .unwrap();
    assert!(sim.step().is_err());
    assert!(
        "boids".parse::<scenarios::ModelKind>().is_ok()
            && "rvo".parse::<scenarios::ModelKind>().is_err()
    );
}
