//! Crowds of animated characters (`crowd::characters`): KayKit_Knight's walk measured, and
//! played on the agents of the circle with stride matching and foot locks: planted feet slide
//! at most 2 cm a frame on average, the body stays within 5 cm of its agent, the animation of
//! 1,000 characters costs what it costs (printed), and the same bits come out of runs at 1 and
//! 2 threads of the crowd.

mod common;

use glam::Vec2;
use rigkit::asset::Asset;
use rigkit::crowd::characters::{
    AnimatorSettings, CrowdAnimator, Gait, Recording, SlideStats, Variation,
};
use rigkit::crowd::scenarios::{self, ModelKind, Options, Scenario};

fn knight() -> Option<(Asset, usize)> {
    let path = common::data_file("gltf/KayKit_Knight.glb")?;
    let asset = rigkit::io::gltf::load(&path).unwrap();
    let walk = asset
        .clips
        .iter()
        .position(|c| c.name == "Walking_A")
        .expect("KayKit_Knight has Walking_A");
    Some((asset, walk))
}

/// The walk clip's own numbers: a gait that touches the ground with each foot a little over
/// half the cycle, walks forward along the model's +Z (KayKit characters face +Z), at a speed
/// of about a stride per cycle.
#[test]
fn knight_walk_gait_measured() {
    let Some((asset, walk)) = knight() else {
        return;
    };
    let g = Gait::measure(&asset, walk).unwrap();
    eprintln!(
        "Walking_A: {:.3} s, speed {:.3} units/s, forward {:?}, hip height {:.3}, duty {:.2} / {:.2}",
        g.duration(),
        g.speed,
        g.forward,
        g.hip_height,
        g.duty(0),
        g.duty(1)
    );
    assert!(g.forward.z > 0.95, "faces {:?}", g.forward);
    for leg in 0..2 {
        assert!((0.35..0.8).contains(&g.duty(leg)), "duty {}", g.duty(leg));
    }
    // A walking step is 0.6-1.0 hip heights; two steps a cycle.
    let stride = g.speed * g.duration() / g.hip_height;
    assert!((1.0..2.4).contains(&stride), "stride {stride} hip heights");
    // The feet alternate: never both up for long.
    let both_up = (0..100)
        .filter(|&k| {
            let t = k as f32 / 100.0 * g.duration();
            !g.contact(0, t) && !g.contact(1, t)
        })
        .count();
    assert!(both_up < 15, "both feet up {both_up}% of the cycle");
}

/// The circle's agents (radius 1.5) are this many pedestrians (0.3 m) across.
const PEDESTRIANS_PER_AGENT: f32 = 5.0;

fn circle(agents: usize, model: ModelKind, threads: usize) -> Scenario {
    scenarios::build(
        "circle",
        &Options {
            agents,
            model: Some(model),
            seed: 0,
            threads,
        },
    )
    .unwrap()
}

/// Runs `steps` crowd steps, animating `frames` frames per step on positions interpolated
/// between steps: the stats, and the seconds the animator took per frame (median).
fn animate(
    sc: &mut Scenario,
    asset: &Asset,
    walk: usize,
    steps: u64,
    frames: usize,
    settings: AnimatorSettings,
    mut recording: Option<&mut Recording>,
) -> (SlideStats, f64, Vec<u32>) {
    let gait = Gait::measure(asset, walk).unwrap();
    let n = sc.sim.agents.len();
    let variations: Vec<Variation> = (0..n)
        .map(|i| Variation {
            scale: gait.scale_for(sc.sim.agents.radius[i]),
            offset: gait.duration() * ((i * 37 % 101) as f32 / 101.0),
        })
        .collect();
    let facing: Vec<Vec2> = (0..n)
        .map(|i| (sc.sim.agents.goal[i] - sc.sim.agents.position[i]).normalize_or_zero())
        .collect();
    let mut anim = CrowdAnimator::new(asset, gait, settings, variations, &facing).unwrap();
    let dt = sc.sim.params().dt;
    let frame_dt = dt / frames as f32;
    let mut stats = SlideStats::default();
    let mut times = Vec::new();
    let mut bits = Vec::new();
    let mut p = vec![Vec2::ZERO; n];
    for _ in 0..steps {
        let before = sc.sim.agents.position.clone();
        sc.sim.step().unwrap();
        let after = &sc.sim.agents.position;
        let v: Vec<Vec2> = before
            .iter()
            .zip(after)
            .map(|(a, b)| (*b - *a) / dt)
            .collect();
        for f in 1..=frames {
            let u = f as f32 / frames as f32;
            for i in 0..n {
                p[i] = before[i].lerp(after[i], u);
            }
            let t0 = std::time::Instant::now();
            anim.update(frame_dt, &p, &v).unwrap();
            times.push(t0.elapsed().as_secs_f64());
            stats.observe(&anim.frame, &p);
            if let Some(r) = recording.as_deref_mut() {
                r.push(&anim.frame);
            }
        }
        let fr = &anim.frame;
        bits.extend(
            fr.palettes
                .iter()
                .step_by(7)
                .flat_map(|m| m.to_cols_array().map(f32::to_bits)),
        );
    }
    times.sort_by(f64::total_cmp);
    (stats, times[times.len() / 2], bits)
}

/// 1,000 knights on the circle (radius 1.5, 1 m/s: the knight scaled 5× a pedestrian) for 40
/// steps (10 s at 32 frames/s), vision-gradient steering: planted feet slide under 2 cm a
/// frame, the pelvis within 5 cm of the agent; the time per frame printed.
#[test]
#[cfg_attr(debug_assertions, ignore = "release only")]
fn circle_1000_knights_feet_planted_body_on_agent() {
    let Some((asset, walk)) = knight() else {
        return;
    };
    let mut sc = circle(1000, ModelKind::VisionGradient, 1);
    let (s, per_frame, _) = animate(
        &mut sc,
        &asset,
        walk,
        40,
        8,
        AnimatorSettings::default(),
        None,
    );
    eprintln!(
        "1000 knights: slide mean {:.4} m/frame (max {:.4}) over {} foot-frames, pelvis offset mean {:.4} max {:.4} m, {:.2} ms/frame (sample + FK + foot IK + FK + palette, 1 thread)",
        s.slide_mean(),
        s.slide_max,
        s.contact_frames,
        s.body_offset_mean(),
        s.body_offset_max,
        per_frame * 1e3
    );
    assert!(s.contact_frames > 100_000);
    assert!(s.slide_mean() <= 0.02, "slide {}", s.slide_mean());
    assert!(
        s.body_offset_max <= 0.05,
        "pelvis {} m off",
        s.body_offset_max
    );
}

/// Through the middle of the circle (avoidance, the contact pass's pushes, arrivals): the foot
/// locks reduce sliding, and the mean slide is under 2 cm a frame at a pedestrian's size. The
/// circle is in RVO2's units (radius 1.5 for a pedestrian's 0.3), so the knight stands 5× a
/// pedestrian and its slides are 5× a pedestrian's: the bar is on the slide ÷ 5 (raw printed).
#[test]
#[cfg_attr(debug_assertions, ignore = "release only")]
fn circle_100_through_the_middle_locks_reduce_sliding() {
    let Some((asset, walk)) = knight() else {
        return;
    };
    let run = |lock| {
        let mut sc = circle(100, ModelKind::VisionGradient, 1);
        let settings = AnimatorSettings {
            foot_lock: lock,
            ..Default::default()
        };
        // The ring is 80 m: the agents meet in the middle after ~320 steps.
        let (s, _, _) = animate(&mut sc, &asset, walk, 480, 4, settings, None);
        eprintln!(
            "circle 100, locks {lock}: slide mean {:.4} m/frame (max {:.4}) = {:.4} at a pedestrian's size, pelvis max {:.4} m",
            s.slide_mean(),
            s.slide_max,
            s.slide_mean() / PEDESTRIANS_PER_AGENT,
            s.body_offset_max
        );
        s
    };
    let (locked, free) = (run(true), run(false));
    assert!(locked.slide_mean() / PEDESTRIANS_PER_AGENT <= 0.02);
    assert!(locked.slide_mean() < free.slide_mean());
    assert!(locked.body_offset_max <= 0.05);
}

/// The palettes and the crowd.glb of a crowd run at 1 and 2 threads are the same bits.
#[test]
fn knights_same_bits_at_1_and_2_threads() {
    let Some((asset, walk)) = knight() else {
        return;
    };
    let run = |threads| {
        let mut sc = circle(600, ModelKind::VisionGradient, threads);
        let mut rec = Recording::new(&asset, walk);
        let (_, _, bits) = animate(
            &mut sc,
            &asset,
            walk,
            4,
            2,
            AnimatorSettings::default(),
            Some(&mut rec),
        );
        let dt = sc.sim.params().dt / 2.0;
        (
            bits,
            rigkit::io::gltf::crowd_to_glb(&asset, &rec.bake(dt)).unwrap(),
        )
    };
    let (one, two) = (run(1), run(2));
    assert!(one.1.len() > 100_000);
    assert!(one == two, "palettes or glb differ between 1 and 2 threads");
}

/// crowd.glb read back by rigkit's glTF loader: one copy of the character per agent under its
/// `agent{i}` node, one skin each, and the "crowd" animation that puts every character's hips
/// and ankles, at every frame, where the animator had them (FK of the loaded file, not the
/// animator's matrices). three.js plays the same file in reference/threejs/crowd_compare.mjs.
#[test]
fn crowd_glb_plays_back_the_animated_crowd() {
    let Some((asset, walk)) = knight() else {
        return;
    };
    let agents = 50;
    let mut sc = circle(agents, ModelKind::VisionGradient, 1);
    let mut rec = Recording::new(&asset, walk);
    let gait = Gait::measure(&asset, walk).unwrap();
    let (hips, feet) = (gait.pelvis, [gait.legs[0].ankle, gait.legs[1].ankle]);
    // The animator's own positions of those joints, per frame and agent.
    let mut expected = Vec::new();
    let steps = 6;
    let frames = 3;
    {
        let n = sc.sim.agents.len();
        let variations: Vec<Variation> = (0..n)
            .map(|i| Variation {
                scale: gait.scale_for(sc.sim.agents.radius[i]),
                offset: 0.1 * i as f32,
            })
            .collect();
        let facing: Vec<Vec2> = (0..n)
            .map(|i| (sc.sim.agents.goal[i] - sc.sim.agents.position[i]).normalize_or_zero())
            .collect();
        let mut anim = CrowdAnimator::new(
            &asset,
            gait.clone(),
            AnimatorSettings::default(),
            variations,
            &facing,
        )
        .unwrap();
        let dt = sc.sim.params().dt;
        for _ in 0..steps {
            let before = sc.sim.agents.position.clone();
            sc.sim.step().unwrap();
            anim.follow_step(&before, &sc.sim.agents.position, dt, frames, |f, _| {
                rec.push(f);
                for i in 0..n {
                    expected.push([f.pelvis[i], f.feet[i][0], f.feet[i][1]]);
                }
            })
            .unwrap();
        }
    }
    let frame_time = sc.sim.params().dt / frames as f32;
    let bytes = rigkit::io::gltf::crowd_to_glb(&asset, &rec.bake(frame_time)).unwrap();
    let back = rigkit::io::gltf::load_slice(&bytes, "crowd.glb", None).unwrap();
    let per = asset.skeleton.len();
    assert_eq!(back.skeleton.len(), agents * per + agents);
    assert_eq!(back.skins.len(), agents * asset.skins.len());
    assert_eq!(back.meshes.len(), agents * asset.meshes.len());
    let clip = back
        .clips
        .iter()
        .find(|c| c.name == "crowd")
        .expect("crowd animation");
    let sk = &back.skeleton;
    let node = |i: usize, j: usize| sk.joint_of_source(i * per + asset.skeleton.source_index(j));
    let mut worst = 0.0f32;
    let mut model = vec![glam::Affine3A::IDENTITY; sk.len()];
    for f in 0..steps as usize * frames {
        let pose = clip
            .sample_pose(sk.rest_pose(), f as f32 * frame_time)
            .unwrap();
        rigkit::pose::local_to_model(sk, &pose, &mut model).unwrap();
        for i in 0..agents {
            for (k, j) in [hips, feet[0], feet[1]].into_iter().enumerate() {
                let p = glam::Vec3::from(model[node(i, j)].translation);
                worst = worst.max(p.distance(expected[f * agents + i][k]));
            }
        }
    }
    eprintln!(
        "crowd.glb: {} bytes, {agents} knights x {} frames; hips and ankles from the file within {worst:.2e} of the animator",
        bytes.len(),
        steps as usize * frames
    );
    // 0.1 mm on a character 5x a pedestrian: float rounding of the chained transforms.
    assert!(worst < 1e-4 * 5.0, "{worst}");
}
