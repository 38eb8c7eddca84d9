//! `rigkit bench characters`: issue 23's animation cost, 1,000 KayKit knights on RVO2's circle
//! (sample + FK + foot IK + FK again + skinning palette per character, one thread) against its
//! bar of 8 ms a frame. The issue names no anchor for this figure; the same frames animated
//! without the foot locks (sample + FK + palette) are timed in the same run, in turns, so that
//! the IK's share is measured rather than assumed.
//!
//! The crowd (vision-gradient steering, the same as `rigkit crowd --character`) is stepped once
//! and its positions kept; every round replays those frames through a fresh animator, so each
//! round does the same work. Only `CrowdAnimator::update` is timed.

use std::path::Path;
use std::time::Instant;

use glam::Vec2;
use rigkit::crowd::characters::{AnimatorSettings, CrowdAnimator, Gait, Variation};
use rigkit::crowd::scenarios::{self, ModelKind, Options};

use super::CmdResult;

/// CPU time of the calling thread (Linux `schedstat`, s); `None` elsewhere.
fn thread_cpu_seconds() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    Some(text.split_whitespace().next()?.parse::<f64>().ok()? * 1e-9)
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(0.0)
}

/// The crowd's positions and velocities at every animation frame.
struct Frames {
    positions: Vec<Vec<Vec2>>,
    velocities: Vec<Vec<Vec2>>,
    frame_dt: f32,
}

/// Steps the circle of `agents` for `steps` steps and keeps `per_step` frames a step, on
/// positions interpolated between the steps (as `CrowdAnimator::follow_step` animates them).
fn crowd_frames(agents: usize, steps: u64, per_step: usize) -> rigkit::Result<(Frames, Vec<f32>)> {
    let mut sc = scenarios::build(
        "circle",
        &Options {
            agents,
            model: Some(ModelKind::VisionGradient),
            seed: 0,
            threads: 1,
        },
    )?;
    let dt = sc.sim.params().dt;
    let radius = sc.sim.agents.radius.clone();
    let mut f = Frames {
        positions: Vec::new(),
        velocities: Vec::new(),
        frame_dt: dt / per_step as f32,
    };
    for _ in 0..steps {
        let before = sc.sim.agents.position.clone();
        sc.sim.step()?;
        let after = &sc.sim.agents.position;
        let v: Vec<Vec2> = before
            .iter()
            .zip(after)
            .map(|(a, b)| (*b - *a) / dt)
            .collect();
        for k in 1..=per_step {
            let u = k as f32 / per_step as f32;
            f.positions.push(
                before
                    .iter()
                    .zip(after)
                    .map(|(a, b)| a.lerp(*b, u))
                    .collect(),
            );
            f.velocities.push(v.clone());
        }
    }
    Ok((f, radius))
}

/// Seconds per frame of one replay of `frames` (wall, each frame) and its thread CPU time in
/// all.
fn replay(
    asset: &rigkit::Asset,
    gait: &Gait,
    variations: &[Variation],
    facing: &[Vec2],
    frames: &Frames,
    foot_lock: bool,
) -> rigkit::Result<(Vec<f64>, Option<f64>)> {
    let settings = AnimatorSettings {
        foot_lock,
        ..Default::default()
    };
    let mut anim = CrowdAnimator::new(asset, gait.clone(), settings, variations.to_vec(), facing)?;
    let mut times = Vec::with_capacity(frames.positions.len());
    let c0 = thread_cpu_seconds();
    for (p, v) in frames.positions.iter().zip(&frames.velocities) {
        let t = Instant::now();
        anim.update(frames.frame_dt, p, v)?;
        times.push(t.elapsed().as_secs_f64());
    }
    let cpu = match (c0, thread_cpu_seconds()) {
        (Some(a), Some(b)) => Some((b - a) / frames.positions.len() as f64),
        _ => None,
    };
    std::hint::black_box(&anim.frame.palettes);
    Ok((times, cpu))
}

/// Prints the table: `agents` knights (1,000 by default), `rounds` replays of each kind in
/// turns.
pub fn run(data: &Path, agents: &[usize], rounds: usize) -> CmdResult {
    let n = agents.first().copied().unwrap_or(1000);
    let rounds = rounds.clamp(1, 21);
    let path = data.join("gltf/KayKit_Knight.glb");
    let asset = rigkit::io::gltf::load(&path)?;
    let walk = asset
        .clips
        .iter()
        .position(|c| c.name == "Walking_A")
        .ok_or_else(|| {
            rigkit::Error::format(path.display().to_string(), "clips", "no clip 'Walking_A'")
        })?;
    let gait = Gait::measure(&asset, walk)?;
    // 40 steps of 0.25 s at 8 frames a step: 320 frames, 10 s of the crowd walking out of its ring.
    let (steps, per_step) = (40, 8);
    let (frames, radius) = crowd_frames(n, steps, per_step)?;
    let variations: Vec<Variation> = (0..n)
        .map(|i| Variation {
            scale: gait.scale_for(radius[i]),
            offset: gait.duration() * ((i * 37 % 101) as f32 / 101.0),
        })
        .collect();
    let start = &frames.positions[0];
    let facing: Vec<Vec2> = start.iter().map(|p| (-*p).normalize_or_zero()).collect();
    println!(
        "rigkit bench characters: {n} KayKit_Knight ({} joints, {} in the skin) playing Walking_A on \
         the circle, {} frames ({steps} crowd steps x {per_step}), one thread, {rounds} rounds in turns",
        asset.skeleton.len(),
        asset.skins[0].len(),
        frames.positions.len()
    );
    println!(
        "{:<52} {:>12} {:>12} {:>12} {:>8}",
        "case", "median ms", "best ms", "cpu ms", "bar"
    );
    let (mut locked, mut free) = ((vec![], vec![], vec![]), (vec![], vec![], vec![]));
    for _ in 0..rounds {
        for (lock, acc) in [(true, &mut locked), (false, &mut free)] {
            let (mut t, cpu) = replay(&asset, &gait, &variations, &facing, &frames, lock)?;
            let best = t.iter().copied().fold(f64::INFINITY, f64::min);
            acc.0.push(median(&mut t));
            acc.1.push(best);
            acc.2.push(cpu.unwrap_or(f64::NAN));
        }
    }
    for (name, bar, acc) in [
        (
            "sample + FK + foot IK + FK + palette, a frame",
            "8",
            &mut locked,
        ),
        (
            "sample + FK + palette (no foot locks), a frame",
            "",
            &mut free,
        ),
    ] {
        let best = acc.1.iter().copied().fold(f64::INFINITY, f64::min);
        println!(
            "{name:<52} {:>12.3} {:>12.3} {:>12.3} {bar:>8}",
            median(&mut acc.0) * 1e3,
            best * 1e3,
            median(&mut acc.2) * 1e3
        );
    }
    println!(
        "(median over rounds of each round's median frame; best: fastest single frame; cpu: the \
         thread's CPU time per frame, median over rounds. No anchor is named by issue 23.)"
    );
    Ok(())
}
