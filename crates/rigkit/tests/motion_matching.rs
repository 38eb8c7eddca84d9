//! Motion matching on the shared CMU clips: the database, its file, features, the box search
//! against brute force, inertialization against the closed form, and the named errors.

mod common;

use std::time::Instant;

use rigkit::io::{self, Asset, LoadOptions};
use rigkit::motion::database::{tags_from_name, BuildOptions, ClipSource, Database};
use rigkit::motion::search::{brute_force, BoxIndex};
use rigkit::motion::{rkm, FeatureSet, Features};
use rigkit::rng::Rng;

const CMU_SCALE: f32 = 0.056444;

fn cmu_assets() -> Option<Vec<(String, Asset)>> {
    let dir = common::data_dir()?.join("bvh");
    let mut paths: Vec<_> = std::fs::read_dir(&dir)
        .ok()?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "bvh"))
        .collect();
    paths.sort();
    let opts = LoadOptions {
        bvh_scale: CMU_SCALE,
        ..Default::default()
    };
    Some(
        paths
            .iter()
            .map(|p| {
                let stem = p.file_stem().unwrap().to_string_lossy().to_string();
                (stem, io::load(p, &opts).unwrap())
            })
            .collect(),
    )
}

fn build(assets: &[(String, Asset)], mirror: bool) -> Database {
    let tags: Vec<Vec<String>> = assets.iter().map(|(n, _)| tags_from_name(n)).collect();
    let sources: Vec<ClipSource> = assets
        .iter()
        .zip(&tags)
        .map(|((name, a), t)| ClipSource {
            name,
            skeleton: &a.skeleton,
            clip: &a.clips[0],
            tags: t,
        })
        .collect();
    Database::build(
        &sources,
        &BuildOptions {
            mirror,
            ..Default::default()
        },
    )
    .unwrap()
}

#[test]
fn database_of_the_cmu_clips() {
    let Some(assets) = cmu_assets() else {
        println!("SKIP: no CMU clips");
        return;
    };
    let t = Instant::now();
    let db = build(&assets, true);
    let took = t.elapsed();
    println!(
        "database: {} frames, {} joints, {} ranges, built in {:?}",
        db.frames(),
        db.joints(),
        db.ranges.len(),
        took
    );
    assert_eq!(db.ranges.len(), 20);
    assert!(db.frames() > 7000);
    // The round trip through the file is exact.
    let bytes = rkm::to_bytes(&db);
    let back = rkm::from_bytes(&bytes, "memory").unwrap();
    assert_eq!(back.frames(), db.frames());
    assert_eq!(back.ranges, db.ranges);
    assert_eq!(back.roles, db.roles);
    assert!(back.local.iter().zip(&db.local).all(|(a, b)| a == b));
    assert!(
        back.positions == db.positions
            && back.velocities == db.velocities
            && back.contacts == db.contacts
    );
    // Contacts: walking feet touch the ground a good part of the time, not always.
    let on = db.contacts.iter().filter(|c| c[0]).count() as f32 / db.frames() as f32;
    println!("left contact fraction {on:.2}");
    assert!(on > 0.2 && on < 0.8, "left contact fraction {on}");
    // The simulation bone stays on the ground, under the hips (within 0.35 m horizontally).
    let n = db.joints();
    let worst = (0..db.frames())
        .map(|f| {
            let s = db.positions[f * n];
            let h = db.positions[f * n + db.roles.hips];
            assert_eq!(s.y, 0.0);
            ((h.x - s.x).powi(2) + (h.z - s.z).powi(2)).sqrt()
        })
        .fold(0.0f32, f32::max);
    println!("worst simulation-bone distance from the hips: {worst:.3} m");
    assert!(worst < 0.35);
    // Mirroring: the mirrored range's left foot is the original's right foot reflected.
    let (r0, r1) = (&db.ranges[0], &db.ranges[1]);
    assert!(r1.mirrored && r0.len() == r1.len());
    let [l, r] = [db.roles.legs[0][2], db.roles.legs[1][2]];
    for k in [0, r0.len() / 2] {
        let a = db.positions[(r0.start + k) * n + r];
        let b = db.positions[(r1.start + k) * n + l];
        assert!(
            (a.x + b.x).abs() < 1e-3 && (a.y - b.y).abs() < 1e-3 && (a.z - b.z).abs() < 1e-3,
            "{a} vs {b}"
        );
    }
}

#[test]
fn box_search_equals_brute_force_on_10000_queries() {
    let Some(assets) = cmu_assets() else {
        println!("SKIP: no CMU clips");
        return;
    };
    let db = build(&assets, true);
    let f = Features::new(&db, FeatureSet::holden(&db), 20).unwrap();
    assert_eq!(f.dims, 27);
    let ix = BoxIndex::new(&f);
    let mut rng = Rng(7);
    let mut q = vec![0.0f32; f.dims];
    for i in 0..10_000 {
        // Half near recorded frames, half anywhere in the normalised range.
        if i % 2 == 0 {
            let frame = (rng.next_u64() % f.frames() as u64) as usize;
            for (k, x) in q.iter_mut().enumerate() {
                *x = f.row(frame)[k] + 0.3 * rng.symmetric();
            }
        } else {
            for x in q.iter_mut() {
                *x = 3.0 * rng.symmetric();
            }
        }
        let a = brute_force(&f, &q, None).unwrap().unwrap();
        let b = ix.search(&f, &q, None).unwrap().unwrap();
        assert_eq!(a, b, "query {i}");
    }
}

/// Features of `frames` rows drawn from a few distinct rows, so that many frames cost the same.
fn repeated(frames: usize, dims: usize, distinct: usize, spans: Vec<(usize, usize)>) -> Features {
    let mut rng = Rng(3);
    let rows: Vec<Vec<f32>> = (0..distinct)
        .map(|_| (0..dims).map(|_| rng.symmetric()).collect())
        .collect();
    let data = (0..frames)
        .flat_map(|i| rows[(i * 7 + i / 5) % distinct].clone())
        .collect();
    Features {
        set: FeatureSet { terms: Vec::new() },
        dims,
        data,
        mean: vec![0.0; dims],
        scale: vec![1.0; dims],
        spans,
    }
}

#[test]
fn box_search_breaks_ties_and_keeps_the_frame_to_beat_as_brute_force() {
    use rigkit::motion::search::{cost, Match};
    // Uneven spans (partial boxes), dimensions not a multiple of 4 or 8, exact ties everywhere,
    // and a frame to beat a third of the time (kept unless a frame costs strictly less).
    let mut checked = 0;
    for dims in [3, 9, 27] {
        let f = repeated(
            900,
            dims,
            6,
            vec![(0, 37), (40, 300), (301, 302), (310, 900)],
        );
        let ix = BoxIndex::new(&f);
        let mut rng = Rng(5);
        for i in 0..400 {
            let q: Vec<f32> = if i % 2 == 0 {
                f.row(1 + (i * 13) % 899).to_vec()
            } else {
                (0..dims).map(|_| 1.5 * rng.symmetric()).collect()
            };
            let playing = (i % 3 == 0).then(|| {
                let fr = 50 + i % 200;
                Match {
                    frame: fr,
                    cost: cost(f.row(fr), &q),
                }
            });
            let a = brute_force(&f, &q, playing).unwrap();
            let b = ix.search(&f, &q, playing).unwrap();
            assert_eq!(a, b, "dims {dims} query {i}");
            checked += 1;
        }
    }
    assert_eq!(checked, 1200);
}

/// The offset after a transition: `x(t) = e^{-yt} (x0 + (v0 + y x0) t)`, `y = 2 ln 2 / halflife`.
fn closed_form(x0: f64, v0: f64, halflife: f64, t: f64) -> (f64, f64) {
    let y = 4.0 * std::f64::consts::LN_2 / (halflife + 1e-5) / 2.0;
    let j1 = v0 + y * x0;
    let e = (-y * t).exp();
    (e * (x0 + j1 * t), e * (v0 - j1 * y * t))
}

#[test]
fn inertialization_against_the_closed_form() {
    use glam::{Quat, Vec3};
    use rigkit::math::Transform;
    use rigkit::motion::inertialize::{Inertializer, PoseState};
    let h = 0.1f32;
    let n = 2;
    let src = [
        Transform::IDENTITY,
        Transform::from_translation_rotation(
            Vec3::new(1.0, -0.5, 0.25),
            Quat::from_rotation_z(0.8),
        ),
    ];
    let dst = [Transform::IDENTITY, Transform::IDENTITY];
    let src_v = [Vec3::ZERO, Vec3::new(0.5, 0.0, -1.0)];
    let src_w = [Vec3::ZERO, Vec3::new(0.0, 0.0, 2.0)];
    let zero = [Vec3::ZERO; 2];
    let mut inert = Inertializer::new(n, h, Transform::IDENTITY, Transform::IDENTITY);
    inert
        .transition(
            &PoseState {
                local: &src,
                velocity: &src_v,
                angular: &src_w,
            },
            &PoseState {
                local: &dst,
                velocity: &zero,
                angular: &zero,
            },
            &src,
            Vec3::ZERO,
            Vec3::ZERO,
        )
        .unwrap();
    // Continuity at the transition: output = source, output velocity = source velocity.
    let (p, r) = inert.offset(1);
    let (v, w) = inert.offset_velocity(1);
    assert!((p - src[1].translation).length() < 1e-5);
    assert!((v - src_v[1]).length() < 1e-5);
    assert!((r - Vec3::new(0.0, 0.0, 0.8)).length() < 1e-5, "{r}");
    assert!((w - src_w[1]).length() < 1e-5);
    // Every step against the closed form, per axis.
    let dt = 1.0 / 60.0;
    let mut out = dst;
    let mut worst = 0.0f64;
    for step in 1..=120 {
        inert.update(&dst, dt, &mut out).unwrap();
        let t = step as f64 * dt as f64;
        let (x0, v0) = (src[1].translation.to_array(), src_v[1].to_array());
        for axis in 0..3 {
            let (x, _) = closed_form(x0[axis] as f64, v0[axis] as f64, h as f64, t);
            worst = worst.max((out[1].translation[axis] as f64 - x).abs());
        }
        let (angle, _) = closed_form(0.8, 2.0, h as f64, t);
        let got = 2.0 * (out[1].rotation.z as f64).atan2(out[1].rotation.w as f64);
        worst = worst.max((got - angle).abs());
    }
    println!("largest difference from the closed form over 2 s: {worst:.2e}");
    assert!(worst < 1e-5);
    // Converged to the destination pose.
    assert!(
        out[1].translation.length() < 1e-5 && out[1].rotation.angle_between(Quat::IDENTITY) < 1e-4
    );
    // Holden's halflife: with no initial velocity the offset after one halflife is
    // (1 + 2 ln 2) / 4 = 0.5966 of itself (the damping term e^{-yt} quarters it); after each
    // further halflife the ratio falls. Checked to 1% against that closed form.
    let mut inert = Inertializer::new(n, h, Transform::IDENTITY, Transform::IDENTITY);
    let still = [Vec3::ZERO; 2];
    inert
        .transition(
            &PoseState {
                local: &src,
                velocity: &still,
                angular: &still,
            },
            &PoseState {
                local: &dst,
                velocity: &still,
                angular: &still,
            },
            &src,
            Vec3::ZERO,
            Vec3::ZERO,
        )
        .unwrap();
    let steps = 6; // halflife = 6 steps of 1/60 s
    for _ in 0..steps {
        inert.update(&dst, h / steps as f32, &mut out).unwrap();
    }
    let ratio = out[1].translation.x / src[1].translation.x;
    let expected = (1.0 + 2.0 * std::f32::consts::LN_2) / 4.0;
    println!("offset after one halflife: {ratio:.4} of itself (closed form {expected:.4})");
    assert!((ratio / expected - 1.0).abs() < 0.01);
}

#[test]
fn bad_input_gives_named_errors() {
    use rigkit::motion::Input;
    // Empty database.
    let e = Database::build(&[], &BuildOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("empty database"), "{e}");
    // NaN in a stick script.
    let e = Input::from_json(
        r#"{"dt": 0.1, "velocity": [[0, 1.3], [NaN, 1.3]]}"#,
        "stick.json",
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("stick.json") && e.contains("NaN"), "{e}");
    let e = Input::from_json(
        r#"{"dt": 0.1, "velocity": [[0, 1.3], [null, 1.3]]}"#,
        "stick.json",
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("velocity[1]"), "{e}");
    let e = Input::from_json(r#"{"points": [[0, 0]], "speed": 1.3}"#, "path.json")
        .unwrap_err()
        .to_string();
    assert!(e.contains("two points"), "{e}");
    // Different skeletons without a map.
    let Some(assets) = cmu_assets() else {
        println!("SKIP: no CMU clips");
        return;
    };
    let Some(fox) = common::data_file("gltf/Fox.glb") else {
        return;
    };
    let fox = io::load(&fox, &LoadOptions::default()).unwrap();
    let (name, cmu) = &assets[1];
    let sources = [
        ClipSource {
            name,
            skeleton: &cmu.skeleton,
            clip: &cmu.clips[0],
            tags: &[],
        },
        ClipSource {
            name: "Fox",
            skeleton: &fox.skeleton,
            clip: &fox.clips[0],
            tags: &[],
        },
    ];
    let e = Database::build(&sources, &BuildOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("Fox: skeleton:") && e.contains("joint map"),
        "{e}"
    );
}

#[test]
fn controlled_runs_match_exactly_and_stay_continuous() {
    use rigkit::motion::controller::{ControllerSettings, Input, Matcher};
    use rigkit::motion::quality;
    let Some(assets) = cmu_assets() else {
        println!("SKIP: no CMU clips");
        return;
    };
    let db = build(&assets, true);
    let f = Features::new(&db, FeatureSet::holden(&db), 20).unwrap();
    let ix = BoxIndex::new(&f);
    let m = Matcher {
        db: &db,
        features: &f,
        index: &ix,
    };
    let inputs = common::project_root().join("reference/motion/inputs");
    // The six scripted inputs of the issue (60 s each): every query exact, transitions spaced
    // and continuous, and the root within 0.3 m of the stick's integral on average.
    let mut far = Vec::new();
    for name in [
        "straight",
        "turns_90",
        "figure_eight",
        "zigzag",
        "stop_and_go",
        "speed_ramp",
    ] {
        let text = std::fs::read_to_string(inputs.join(format!("{name}.json"))).unwrap();
        let input = Input::from_json(&text, name).unwrap();
        let run = m.run(&input, 60.0, &ControllerSettings::default()).unwrap();
        let q = quality::measure(&db, &input, &run).unwrap();
        println!(
            "{name}: to desired {:.3} m, to simulated {:.3} m, facing {:.1} deg, sliding {:.4} m/frame, accel {:.0} / {:.0}, gap {:.2} s, {} transitions, {} searches",
            q.desired_distance_mean,
            q.simulated_distance_mean,
            q.facing_error_median_deg,
            q.foot_sliding_mean,
            q.max_acceleration,
            q.source_max_acceleration,
            q.min_transition_interval,
            q.transitions,
            q.searches
        );
        // Every query of the run (one every 0.1 s, more on sharp input changes): box search =
        // brute force.
        assert!(run.searches >= 600, "{name}: {} searches", run.searches);
        assert_eq!(run.mismatches, 0, "{name}");
        assert!(q.min_transition_interval >= 0.1 - 1e-4, "{name}");
        assert!(
            q.max_acceleration <= 2.0 * q.source_max_acceleration,
            "{name}"
        );
        assert!(q.simulated_distance_mean < 0.3, "{name}");
        assert!(q.facing_error_median_deg < 15.0, "{name}");
        assert!(q.foot_sliding_mean < 0.01, "{name}");
        if q.desired_distance_mean > 0.3 {
            far.push((name, q.desired_distance_mean));
        }
    }
    assert!(
        far.is_empty(),
        "mean distance to the desired trajectory above 0.3 m: {far:?}"
    );
}

#[test]
fn a_tag_filter_plays_only_tagged_frames() {
    use rigkit::motion::controller::{ControllerSettings, Input, Matcher};
    use rigkit::motion::quality;
    let Some(assets) = cmu_assets() else {
        println!("SKIP: no CMU clips");
        return;
    };
    let db = build(&assets, true);
    let all = Features::new(&db, FeatureSet::holden(&db), 20).unwrap();
    let mut f = all.clone();
    f.restrict_to_tags(&db, &["walk".to_string()]).unwrap();
    // The walks by name (tags from file names): 6 clips, 12 ranges with the mirrors.
    let walk: Vec<bool> = db.ranges.iter().map(|r| r.name.contains("walk")).collect();
    assert_eq!(walk.iter().filter(|&&w| w).count(), 12);
    let expected: Vec<(usize, usize)> = all
        .spans
        .iter()
        .zip(&walk)
        .filter(|(_, &w)| w)
        .map(|(s, _)| *s)
        .collect();
    assert_eq!(f.spans, expected);
    // The normalisation is the whole database's: the rows are unchanged.
    assert_eq!(f.data, all.data);
    let ix = BoxIndex::new(&f);
    let m = Matcher {
        db: &db,
        features: &f,
        index: &ix,
    };
    let inputs = common::project_root().join("reference/motion/inputs");
    for name in ["turns_90", "speed_ramp"] {
        let text = std::fs::read_to_string(inputs.join(format!("{name}.json"))).unwrap();
        let input = Input::from_json(&text, name).unwrap();
        let run = m.run(&input, 60.0, &ControllerSettings::default()).unwrap();
        let untagged = run
            .played
            .iter()
            .filter(|&&p| !walk[db.range_of(p).unwrap()])
            .count();
        let q = quality::measure(&db, &input, &run).unwrap();
        println!(
            "{name}, --tags walk: {} frames, {untagged} untagged, to desired {:.3} m, {} transitions, {} mismatches",
            run.played.len(),
            q.desired_distance_mean,
            q.transitions,
            run.mismatches
        );
        assert_eq!(untagged, 0, "{name}");
        assert_eq!(run.mismatches, 0, "{name}");
    }
    // Unknown tags and tags holding no frame are refused by name.
    let mut g = all.clone();
    let e = g
        .restrict_to_tags(&db, &["walk".to_string(), "dance".to_string()])
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("tags:") && e.contains("'dance'"), "{e}");
    let mut empty = db.clone();
    for r in &mut empty.ranges {
        r.tags.clear();
    }
    let e = empty
        .tagged_ranges(&["walk".to_string()])
        .unwrap_err()
        .to_string();
    assert!(e.contains("tags: no range is tagged 'walk'"), "{e}");
}
