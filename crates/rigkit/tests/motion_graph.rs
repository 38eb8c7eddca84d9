//! Motion graph on the shared CMU clips: build time, strongly connected after pruning, a
//! 10-minute random walk without joint jumps, and a 30 m path followed by A* over the graph.

mod common;

use std::time::Instant;

use glam::{Affine3A, Vec2, Vec3};
use rigkit::io::{self, LoadOptions};
use rigkit::motion::controller::{closest_on_path, Input};
use rigkit::motion::database::{tags_from_name, BuildOptions, ClipSource, Database};
use rigkit::motion::graph::{Graph, GraphOptions};
use rigkit::pose::local_to_model;

fn cmu_db() -> Option<Database> {
    cmu_db_of(|_| true)
}

/// The shared CMU clips whose file names pass `keep`, mirrored, at 60 Hz.
fn cmu_db_of(keep: impl Fn(&str) -> bool) -> Option<Database> {
    let dir = common::data_dir()?.join("bvh");
    let mut paths: Vec<_> = std::fs::read_dir(&dir)
        .ok()?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| keep(&p.file_name().unwrap_or_default().to_string_lossy()))
        .collect();
    paths.sort();
    let assets: Vec<_> = paths
        .iter()
        .map(|p| {
            io::load(
                p,
                &LoadOptions {
                    bvh_scale: 0.056444,
                    ..Default::default()
                },
            )
            .unwrap()
        })
        .collect();
    let names: Vec<String> = paths
        .iter()
        .map(|p| p.file_stem().unwrap().to_string_lossy().to_string())
        .collect();
    let tags: Vec<Vec<String>> = names.iter().map(|n| tags_from_name(n)).collect();
    let sources: Vec<ClipSource> = assets
        .iter()
        .zip(&names)
        .zip(&tags)
        .map(|((a, n), t)| ClipSource {
            name: n,
            skeleton: &a.skeleton,
            clip: &a.clips[0],
            tags: t,
        })
        .collect();
    Some(
        Database::build(
            &sources,
            &BuildOptions {
                mirror: true,
                ..Default::default()
            },
        )
        .unwrap(),
    )
}

fn world(db: &Database, poses: &[rigkit::Transform]) -> Vec<Vec3> {
    let n = db.joints();
    let mut model = vec![Affine3A::IDENTITY; n];
    let mut out = Vec::with_capacity(poses.len());
    for p in poses.chunks_exact(n) {
        local_to_model(&db.skeleton, p, &mut model).unwrap();
        out.extend(model.iter().map(|m| Vec3::from(m.translation)));
    }
    out
}

#[test]
fn motion_graph_of_the_cmu_clips() {
    let Some(db) = cmu_db() else {
        println!("SKIP: no CMU clips");
        return;
    };
    let n = db.joints();
    let t = Instant::now();
    let g = Graph::build(&db, &GraphOptions::default()).unwrap();
    let took = t.elapsed();
    let kept = g.kept.iter().filter(|&&k| k).count();
    let edges: usize = g.transitions.iter().map(Vec::len).sum();
    println!("graph: {} candidate transitions, {edges} kept, {kept} of {} frames in the largest SCC, built in {took:?}", g.candidates, db.frames());
    assert!(kept > db.frames() / 4 && edges > 20);
    // Strongly connected: every kept frame reaches, and is reached from, the first kept one.
    let succ: Vec<Vec<usize>> = (0..db.frames())
        .map(|f| {
            if g.kept[f] {
                g.successors(&db, f)
            } else {
                vec![]
            }
        })
        .collect();
    let mut pred = vec![Vec::new(); db.frames()];
    for (f, s) in succ.iter().enumerate() {
        for &h in s {
            assert!(g.kept[h]);
            pred[h].push(f);
        }
    }
    let first = g.kept.iter().position(|&k| k).unwrap();
    for adj in [&succ, &pred] {
        let mut seen = vec![false; db.frames()];
        let mut stack = vec![first];
        seen[first] = true;
        while let Some(v) = stack.pop() {
            for &w in &adj[v] {
                if !seen[w] {
                    seen[w] = true;
                    stack.push(w);
                }
            }
        }
        assert_eq!(
            seen.iter().zip(&g.kept).filter(|(s, k)| **s && **k).count(),
            kept
        );
    }
    // The source's largest per-frame joint step.
    let mut source_step = 0.0f32;
    for r in &db.ranges {
        for f in r.start + 1..r.end {
            for j in 1..n {
                source_step = source_step
                    .max((db.positions[f * n + j] - db.positions[(f - 1) * n + j]).length());
            }
        }
    }
    // A 10-minute random walk.
    let walk = g.random_walk(&db, 36_000, 0.2, 5).unwrap();
    let jumps = walk.windows(2).filter(|w| w[1] != w[0] + 1).count();
    let poses = g.play(&db, &walk, rigkit::Transform::IDENTITY).unwrap();
    let w = world(&db, &poses);
    let mut worst = 0.0f32;
    for f in 1..walk.len() {
        for j in 1..n {
            worst = worst.max((w[f * n + j] - w[(f - 1) * n + j]).length());
        }
    }
    println!("random walk: 600 s, {jumps} transitions, largest joint step {worst:.3} m (source {source_step:.3} m)");
    assert!(jumps > 50);
    assert!(worst <= 1.5 * source_step);
    // Follow the 30 m path.
    let text = std::fs::read_to_string(
        common::project_root().join("reference/motion/inputs/path_30m.json"),
    )
    .unwrap();
    let Input::Path { points, .. } = Input::from_json(&text, "path_30m.json").unwrap() else {
        panic!()
    };
    // Path synthesis by A* over the graph (receding horizon), played and measured.
    let t = Instant::now();
    let opts = rigkit::motion::graph::PlanOptions::default();
    let run = g.synthesize_path(&db, &points, 60 * 120, &opts).unwrap();
    let plan_time = t.elapsed().as_secs_f64();
    // The figures again from the plan and the played poses, here.
    let (frames, _) = g.plan_path(&db, &points, 60 * 120, &opts).unwrap();
    assert_eq!(frames, run.frames);
    let start = {
        let d = (points[1] - points[0]).normalize();
        rigkit::Transform::from_translation_rotation(
            Vec3::new(points[0].x, 0.0, points[0].y),
            glam::Quat::from_rotation_y(d.x.atan2(d.y)),
        )
    };
    let poses = g.play(&db, &frames, start).unwrap();
    assert_eq!(poses, run.poses);
    let roots: Vec<Vec2> = poses
        .chunks_exact(n)
        .map(|p| Vec2::new(p[0].translation.x, p[0].translation.z))
        .collect();
    let a_mean = roots
        .iter()
        .map(|&p| closest_on_path(&points, p).1)
        .sum::<f32>()
        / roots.len() as f32;
    let a_reached = closest_on_path(&points, *roots.last().unwrap()).0;
    assert_eq!((a_mean, a_reached), (run.mean_distance, run.reached));
    assert_eq!(
        run.transitions.len(),
        frames.windows(2).filter(|w| w[1] != w[0] + 1).count()
    );
    // Every step of the walk is an edge of the pruned graph.
    for w in frames.windows(2) {
        assert!(
            g.successors(&db, w[0]).contains(&w[1]),
            "{} -> {}",
            w[0],
            w[1]
        );
    }
    println!(
        "path by A*: {} frames, {} transitions, mean distance {a_mean:.3} m, reached {a_reached:.1} m of {:.1}, planned and played in {plan_time:.2} s",
        frames.len(),
        run.transitions.len(),
        run.path_length
    );
    assert!(a_mean <= 0.5);
    assert!(a_reached > 25.0);
    // The played motion on the clips' own skeleton (what `--onto` retargets): the same world
    // joint positions without the simulation bone.
    let (source, local) = db.source_motion(&run.poses).unwrap();
    assert_eq!(source.len(), n - 1);
    let w = world(&db, &run.poses);
    let mut model = vec![Affine3A::IDENTITY; n - 1];
    let mut worst = 0.0f32;
    for (f, p) in local.chunks_exact(n - 1).enumerate() {
        local_to_model(&source, p, &mut model).unwrap();
        for j in 0..n - 1 {
            worst = worst.max((Vec3::from(model[j].translation) - w[f * n + j + 1]).length());
        }
    }
    assert!(worst < 1e-4, "source_motion moved a joint by {worst} m");
}

#[test]
fn the_30m_path_by_walking_clips_only() {
    // On all ten clips the graph's largest component at 0.06 m is the jumps clip and its mirror
    // (the walks fall out), so the path above is followed by that clip's motion. From the six
    // walking clips, mirrored, it is followed by walking.
    let Some(db) = cmu_db_of(|name| name.contains("walk")) else {
        println!("SKIP: no CMU clips");
        return;
    };
    let g = Graph::build(&db, &GraphOptions::default()).unwrap();
    let text = std::fs::read_to_string(
        common::project_root().join("reference/motion/inputs/path_30m.json"),
    )
    .unwrap();
    let Input::Path { points, .. } = Input::from_json(&text, "path_30m.json").unwrap() else {
        panic!()
    };
    let run = g
        .synthesize_path(
            &db,
            &points,
            60 * 120,
            &rigkit::motion::graph::PlanOptions::default(),
        )
        .unwrap();
    for &f in &run.frames {
        let r = &db.ranges[db.range_of(f).unwrap()];
        assert!(r.name.contains("walk"), "{}", r.name);
    }
    let speed = run.reached / (run.frames.len() as f32 / 60.0);
    println!(
        "walks only: {} of {} frames kept, mean distance {:.3} m, reached {:.2} of {:.2} m in {:.1} s ({speed:.2} m/s), {} transitions",
        g.kept.iter().filter(|&&k| k).count(),
        db.frames(),
        run.mean_distance,
        run.reached,
        run.path_length,
        run.frames.len() as f32 / 60.0,
        run.transitions.len()
    );
    assert!(run.mean_distance <= 0.5);
    assert!(run.reached > 30.0);
    assert!((0.8..2.0).contains(&speed), "{speed} m/s is not a walk");
}

#[test]
fn window_distance_is_the_aligned_minimum() {
    // Brute force over angles (0.01 rad steps) with the best translation for each angle.
    let Some(db) = cmu_db() else {
        println!("SKIP: no CMU clips");
        return;
    };
    let n = db.joints();
    for (a, b) in [(100, 1500), (40, 3000), (2000, 6000)] {
        let got = rigkit::motion::graph::window_distance(&db, a, b, 10);
        let mut best = f64::INFINITY;
        for step in 0..629 {
            let th = step as f64 * 0.01;
            let (s, c) = th.sin_cos();
            let mut pts = Vec::new();
            for k in 0..10 {
                for j in 1..n {
                    let p = db.positions[(a + k) * n + j].as_dvec3();
                    let q = db.positions[(b + k) * n + j].as_dvec3();
                    pts.push((
                        p,
                        glam::DVec3::new(c * q.x + s * q.z, q.y, -s * q.x + c * q.z),
                    ));
                }
            }
            let cnt = pts.len() as f64;
            let t = pts
                .iter()
                .fold(glam::DVec3::ZERO, |acc, (p, r)| acc + (*p - *r))
                / cnt;
            let t = glam::DVec3::new(t.x, 0.0, t.z);
            let d = pts
                .iter()
                .map(|(p, r)| (*p - *r - t).length_squared())
                .sum::<f64>()
                / cnt;
            best = best.min(d.sqrt());
        }
        assert!(
            got as f64 <= best + 1e-4 && got as f64 >= best - 2e-3,
            "{got} vs {best}"
        );
    }
}

#[test]
fn the_30m_path_by_the_walk_tag_of_all_ten_clips() {
    // The graph of all ten clips restricted to the ranges tagged walk (from the file names:
    // the six walking clips) is the graph of those clips alone, frames renumbered: it walks
    // the 30 m path with walk frames only, as `the_30m_path_by_walking_clips_only` does.
    let (Some(all), Some(walks)) = (cmu_db(), cmu_db_of(|name| name.contains("walk"))) else {
        println!("SKIP: no CMU clips");
        return;
    };
    let text = std::fs::read_to_string(
        common::project_root().join("reference/motion/inputs/path_30m.json"),
    )
    .unwrap();
    let Input::Path { points, .. } = Input::from_json(&text, "path_30m.json").unwrap() else {
        panic!()
    };
    let tagged = Graph::build(
        &all,
        &GraphOptions {
            tags: vec!["walk".to_string()],
            ..Default::default()
        },
    )
    .unwrap();
    let alone = Graph::build(&walks, &GraphOptions::default()).unwrap();
    let kept = |g: &Graph| g.kept.iter().filter(|&&k| k).count();
    assert_eq!(kept(&tagged), kept(&alone));
    for (f, &k) in tagged.kept.iter().enumerate() {
        let r = &all.ranges[all.range_of(f).unwrap()];
        assert!(!k || r.tags.iter().any(|t| t == "walk"), "{} kept", r.name);
    }
    let plan = rigkit::motion::graph::PlanOptions::default();
    let run = tagged
        .synthesize_path(&all, &points, 60 * 120, &plan)
        .unwrap();
    let reference = alone
        .synthesize_path(&walks, &points, 60 * 120, &plan)
        .unwrap();
    for &f in &run.frames {
        let r = &all.ranges[all.range_of(f).unwrap()];
        assert!(r.tags.iter().any(|t| t == "walk"), "{} played", r.name);
    }
    println!(
        "--tags walk of all ten: {} of {} frames kept, mean distance {:.4} m (walk clips alone {:.4} m), reached {:.2} m, {} transitions ({})",
        kept(&tagged),
        all.frames(),
        run.mean_distance,
        reference.mean_distance,
        run.reached,
        run.transitions.len(),
        reference.transitions.len()
    );
    assert!(run.mean_distance <= 0.5);
    assert!(run.reached > 30.0);
    assert_eq!(run.frames.len(), reference.frames.len());
    assert!((run.mean_distance - reference.mean_distance).abs() < 1e-5);
    // An unknown tag is refused by name.
    let e = Graph::build(
        &all,
        &GraphOptions {
            tags: vec!["dance".to_string()],
            ..Default::default()
        },
    )
    .unwrap_err()
    .to_string();
    assert!(e.starts_with("tags: no range is tagged 'dance'"), "{e}");
}
