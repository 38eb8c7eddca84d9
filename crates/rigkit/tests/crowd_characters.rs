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

/// RVO2's circle at a pedestrian's size: `agents` people (radius 0.3 m, 1.3 m/s preferred,
/// 1.8 at most) on a ring a fifth of RVO2's (16 m for 100), each to its antipode, steered by
/// vision-gradient scaled to them, at the pedestrian scenes' step of 0.1 s. The knight on each
/// stands 0.9 m at the hips, a person's height: its slides are a person's, not a 5x giant's.
fn pedestrian_circle(agents: usize) -> Scenario {
    use rigkit::crowd::{AgentDef, MetricParams, Model, Sim, SimParams, VisionParams, VisionRule};
    let model = VisionParams::for_agents(VisionRule::Gradient, 64, 0.3, 1.3).unwrap();
    let mut sim = Sim::new(SimParams {
        dt: 0.1,
        model: Model::Vision(model),
        threads: 1,
        keep_right: 0.02,
        jitter: 1e-4,
        contact_sweeps: 24,
        ..Default::default()
    })
    .unwrap();
    let ring = 200.0 * agents as f32 / 250.0 / 5.0;
    for i in 0..agents {
        let p = Vec2::from_angle(i as f32 * std::f32::consts::TAU / agents as f32) * ring;
        sim.agents
            .add(&AgentDef {
                position: p,
                goal: -p,
                radius: 0.3,
                pref_speed: 1.3,
                max_speed: 1.8,
                ..Default::default()
            })
            .unwrap();
    }
    Scenario {
        sim,
        metrics: MetricParams {
            goal_tolerance: Some(0.5),
            ..Default::default()
        },
        max_steps: 1000,
    }
}

/// The largest move of an ankle in one frame when one knight of `radius` walks a straight line
/// at `speed` for three cycles, `frame_dt` s a frame, no locks: the clip's own largest step.
fn straight_walk_step_max(
    asset: &Asset,
    walk: usize,
    radius: f32,
    speed: f32,
    frame_dt: f32,
) -> f32 {
    let gait = Gait::measure(asset, walk).unwrap();
    let frames =
        (3.0 * gait.duration() * gait.speed * gait.scale_for(radius) / speed / frame_dt) as usize;
    let variation = Variation {
        scale: gait.scale_for(radius),
        offset: 0.0,
    };
    let settings = AnimatorSettings {
        foot_lock: false,
        ..Default::default()
    };
    let mut anim = CrowdAnimator::new(asset, gait, settings, vec![variation], &[Vec2::X]).unwrap();
    let mut stats = SlideStats::default();
    for f in 1..=frames {
        let p = [Vec2::new(speed * f as f32 * frame_dt, 0.0)];
        anim.update(frame_dt, &p, &[Vec2::new(speed, 0.0)]).unwrap();
        stats.observe(&anim.frame, &p);
    }
    stats.step_max
}

/// Through the middle of the circle at a pedestrian's size (avoidance, the contact pass's
/// pushes, arrivals), 30 frames a second: the foot locks reduce sliding, planted feet slide
/// under 2 cm a frame on average, measured in metres on a knight 0.9 m at the hips, and a foot
/// let go by its lock (lifted by the clip, or re-planted because the leg could not reach)
/// moves back to the animated foot without a jump: no ankle moves in one frame more than
/// twice the most the clip itself moves one, walking straight at the preferred speed.
#[test]
#[cfg_attr(debug_assertions, ignore = "release only")]
fn pedestrian_circle_100_through_the_middle_feet_planted() {
    let Some((asset, walk)) = knight() else {
        return;
    };
    let frame_dt = 0.1 / 3.0;
    let clip_step = straight_walk_step_max(&asset, walk, 0.3, 1.3, frame_dt);
    let clip_step_fast = straight_walk_step_max(&asset, walk, 0.3, 1.8, frame_dt);
    eprintln!(
        "the clip's own largest ankle step, straight at 1.3 m/s: {clip_step:.4} m/frame (at 1.8 m/s: {clip_step_fast:.4})"
    );
    let run = |lock, release_halflife| {
        let mut sc = pedestrian_circle(100);
        let settings = AnimatorSettings {
            foot_lock: lock,
            release_halflife,
            ..Default::default()
        };
        // The ring is 16 m: the agents meet in the middle after ~120 steps; 450 steps (45 s)
        // take them through the middle and most of them home.
        let (s, _, _) = animate(&mut sc, &asset, walk, 450, 3, settings, None);
        eprintln!(
            "pedestrian circle 100, locks {lock}, release halflife {release_halflife} s: slide mean {:.4} m/frame (max {:.4}) over {} foot-frames, largest ankle step {:.4} m/frame, pelvis max {:.4} m",
            s.slide_mean(),
            s.slide_max,
            s.contact_frames,
            s.step_max,
            s.body_offset_max
        );
        s
    };
    let halflife = AnimatorSettings::default().release_halflife;
    let (locked, free) = (run(true, halflife), run(false, halflife));
    // A let-go foot snapped to the animation in one frame (as before the re-plant).
    let snapped = run(true, 1e-6);
    assert!(locked.contact_frames > 50_000, "{}", locked.contact_frames);
    assert!(locked.slide_mean() <= 0.02, "slide {}", locked.slide_mean());
    assert!(locked.slide_mean() < free.slide_mean());
    assert!(locked.body_offset_max <= 0.05);
    assert!(
        locked.step_max <= 2.0 * clip_step,
        "an ankle moved {} m in one frame, the clip's largest step is {clip_step} m",
        locked.step_max
    );
    assert!(snapped.step_max > 2.0 * clip_step, "{}", snapped.step_max);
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
    // The joints' rotations are 16-bit normalised integers: within 0.5/32767 per component, a
    // quaternion within 3.1e-5, a rotation within 6.2e-5 rad. Each joint above an ankle moves
    // it by at most that times its distance to it, at most twice the hip height (4.5 m here,
    // the knight 5x a pedestrian): the bound sums that over the ankle's ancestors.
    let depth = {
        let (mut d, mut j) = (0usize, Some(feet[0]));
        while let Some(k) = j {
            d += 1;
            j = asset.skeleton.parent(k);
        }
        d
    };
    let hip = gait.hip_height * gait.scale_for(sc.sim.agents.radius[0]);
    let bound = 6.2e-5 * depth as f32 * 2.0 * hip;
    eprintln!("quantisation bound {bound:.2e} ({depth} joints, hips {hip:.2} m)");
    assert!(worst < bound, "{worst} (bound {bound})");
}
