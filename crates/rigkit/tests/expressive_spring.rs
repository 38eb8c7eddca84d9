//! Spring chains against the analytic damped oscillator, across frame rates, coming to rest, and
//! on the Fox's tail.

mod common;

use glam::Vec3;
use rigkit::expressive::spring_chain::{self, Spring, SpringChain};
use rigkit::expressive::Frames;
use rigkit::{JointDef, Skeleton, Transform};

/// A root joint and one child `length` above it; the chain is the root alone, its bone the tip.
fn stick(length: f32) -> Skeleton {
    Skeleton::new(vec![JointDef {
        name: "root".into(),
        parent: None,
        rest: Transform::from_translation(Vec3::new(0.0, length, 0.0)),
    }])
    .unwrap()
}

/// The tip's sideways offset from the root while the root moves along x as `path(t)`.
fn run(spring: Spring, rate: f32, seconds: f32, path: &dyn Fn(f32) -> f32) -> Vec<(f32, f32)> {
    let s = stick(1.0);
    let mut chain = SpringChain::new(&s, 0, 0, spring).unwrap();
    let n = (seconds * rate).round() as usize;
    (0..=n)
        .map(|k| {
            let t = k as f32 / rate;
            let mut pose = s.rest_pose().to_vec();
            pose[0].translation.x = path(t);
            chain.step(&s, &mut pose, 1.0 / rate).unwrap();
            let tip = chain.points()[1];
            (t, tip.x - pose[0].translation.x)
        })
        .collect()
}

/// Times and values of the extrema of a sampled signal (parabolic refinement).
fn extrema(y: &[(f32, f32)]) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    for i in 1..y.len() - 1 {
        let (a, b, c) = (y[i - 1].1 as f64, y[i].1 as f64, y[i + 1].1 as f64);
        if (b > a && b >= c) || (b < a && b <= c) {
            let d = a - 2.0 * b + c;
            let off = if d != 0.0 { 0.5 * (a - c) / d } else { 0.0 };
            let h = (y[i + 1].0 - y[i].0) as f64;
            out.push((y[i].0 as f64 + off * h, b - 0.25 * (a - c) * off));
        }
    }
    out
}

#[test]
fn one_joint_is_the_damped_oscillator() {
    // The root starts moving at u = 0.02 units/s: relative to it the tip obeys
    // y = -(u/ω_d) e^{-ζωt} sin(ω_d t).
    let spring = Spring {
        frequency: 2.0,
        damping_ratio: 0.1,
    };
    let u = 0.02;
    let y = run(spring, 240.0, 4.0, &|t| u * t);
    let ext = extrema(&y);
    assert!(ext.len() >= 6);
    let omega = 2.0 * std::f64::consts::PI * 2.0;
    let wd = omega * (1.0f64 - 0.01).sqrt();
    // Frequency from the spacing of extrema (half periods), decay from their magnitudes.
    let n = ext.len() - 1;
    let half = (ext[n].0 - ext[0].0) / n as f64;
    let f_meas = 1.0 / (2.0 * half);
    let f_want = wd / (2.0 * std::f64::consts::PI);
    let decay = (ext[0].1.abs() / ext[n].1.abs()).ln() / (ext[n].0 - ext[0].0);
    let decay_want = 0.1 * omega;
    eprintln!("frequency {f_meas:.4} Hz (analytic {f_want:.4}), decay {decay:.4}/s (analytic {decay_want:.4})");
    assert!((f_meas / f_want - 1.0).abs() < 0.02);
    assert!((decay / decay_want - 1.0).abs() < 0.02);
    // And the curve itself.
    for &(t, v) in y.iter().step_by(7) {
        let t = t as f64;
        let want = -(u as f64 / wd) * (-0.1 * omega * t).exp() * (wd * t).sin();
        assert!(
            (v as f64 - want).abs() < 0.02 * u as f64 / wd,
            "t = {t}: {v} vs {want}"
        );
    }
}

#[test]
fn frame_rates_agree_and_the_chain_comes_to_rest() {
    let spring = Spring {
        frequency: 1.5,
        damping_ratio: 0.3,
    };
    let path = |t: f32| {
        if t < 2.0 {
            0.1 * (std::f32::consts::PI * 0.7 * t).sin().powi(2)
        } else {
            0.1 * (std::f32::consts::PI * 1.4).sin().powi(2)
        }
    };
    let fine = run(spring, 240.0, 8.0, &path);
    let amplitude = fine.iter().map(|p| p.1.abs()).fold(0.0f32, f32::max);
    assert!(amplitude > 1e-3);
    for rate in [24.0f32, 30.0, 60.0, 120.0] {
        let coarse = run(spring, rate, 8.0, &path);
        let step = (240.0 / rate).round() as usize;
        let worst = coarse
            .iter()
            .enumerate()
            .map(|(k, c)| (c.1 - fine[k * step].1).abs())
            .fold(0.0f32, f32::max);
        eprintln!(
            "{rate} Hz vs 240 Hz: worst difference {:.2}% of the amplitude",
            100.0 * worst / amplitude
        );
        assert!(
            worst <= 0.02 * amplitude,
            "{rate} Hz differs by {worst} (amplitude {amplitude})"
        );
    }
    // At rest: the last second barely moves.
    let last: Vec<f32> = fine[fine.len() - 240..].iter().map(|p| p.1).collect();
    let spread = last.iter().fold(0.0f32, |m, v| m.max((v - last[0]).abs()));
    assert!(spread < 1e-3 * amplitude, "still moving: {spread}");
}

#[test]
fn fox_tail_follows_through() {
    let Some(path) = common::data_file("gltf/Fox.glb") else {
        return;
    };
    let asset = rigkit::io::load(&path, &Default::default()).unwrap();
    let s = &asset.skeleton;
    let clip = asset.clip("Walk").unwrap();
    let mut frames = Frames::from_clip(s, clip, 60.0).unwrap();
    // Three loops of the walk, so that the spring settles into its cycle.
    let one = frames.len();
    let base = frames.poses.clone();
    for _ in 0..2 {
        frames.poses.extend_from_slice(&base);
    }
    let before = frames.clone();
    let root = s.find("b_Tail01_012").unwrap();
    let end = s.find("b_Tail03_014").unwrap();
    let mut chain = SpringChain::new(
        s,
        root,
        end,
        Spring {
            frequency: 2.0,
            damping_ratio: 0.25,
        },
    )
    .unwrap();
    spring_chain::apply(&mut frames, s, &mut chain).unwrap();
    let m0 = before.model(s).unwrap();
    let m1 = frames.model(s).unwrap();
    let j = s.len();
    let mut deviation: f32 = 0.0;
    for k in 2 * one..3 * one {
        let tip0 = Vec3::from(m0[k * j + end].translation);
        let tip1 = Vec3::from(m1[k * j + end].translation);
        deviation = deviation.max((tip1 - tip0).length());
        // Bone lengths kept.
        for w in chain.joints().windows(2) {
            let l0 = (Vec3::from(m0[k * j + w[1]].translation)
                - Vec3::from(m0[k * j + w[0]].translation))
            .length();
            let l1 = (Vec3::from(m1[k * j + w[1]].translation)
                - Vec3::from(m1[k * j + w[0]].translation))
            .length();
            assert!((l0 - l1).abs() < 1e-3 * l0);
        }
    }
    let tail = (Vec3::from(m0[end].translation) - Vec3::from(m0[root].translation)).length();
    eprintln!("fox tail tip: up to {deviation:.2} units from the animation (tail {tail:.1} units)");
    assert!(deviation > 0.05 * tail && deviation < 2.0 * tail);
}
